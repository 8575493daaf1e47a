//! What the tests of a cross-built binary share: the project's importer (`fmu-run`) run on linux64
//! and, cross-built, on the other platform (win64 under Wine, aarch64-linux under QEMU), and the
//! two runs compared channel by channel at every communication point; and the builds and packages
//! those tests and the macOS ones start from.

use fmi2_host::{cargo_artifacts, find_artifact, Artifact};
use std::path::{Path, PathBuf};
use std::process::Command;

const WORKSPACE: &str = env!("CARGO_MANIFEST_DIR");

/// This machine's build of the command line and of fmu-run: (shutter-fmu, fmu-run).
pub fn native_programs() -> (PathBuf, PathBuf) {
    let native = fmi2_host::build_release(Path::new(WORKSPACE), &[]).unwrap_or_else(|e| panic!("{e}"));
    let program = |name: &str| find_artifact(&native, name, "bin").unwrap().path.clone();
    (program("shutter-fmu"), program("fmu-run"))
}

/// The cross build the run tests need for `platform` (win64 or aarch64-linux): the FMU library, the
/// fault-injection one, fmu-run and panic-sites, as scripts/test.sh builds them, so cargo finds
/// them fresh.
pub fn cross_build(platform: &str) -> Vec<Artifact> {
    let mut cross = Command::new("bash");
    cross.current_dir(WORKSPACE).args(["scripts/cross.sh", platform, "build", "-p", "fmu-binary", "-p", "fmi2-host", "-p", "fmu-faults"]);
    cross.args(["--lib", "--bin", "fmu-run", "--bin", "panic-sites"]);
    cargo_artifacts(cross).unwrap_or_else(|e| panic!("the {platform} cross build failed: {e}"))
}

/// What `package` wrote and printed, run the way a user runs it, without flags.
pub struct Packaged {
    /// `package --chain`: both FMUs, the SSP and the OSP file.
    pub chain: PathBuf,
    /// Its report (stdout) and its warnings (stderr).
    pub chain_said: String,
    #[allow(dead_code)] // read where a warning is expected or ruled out: the macOS tests
    pub chain_warned: String,
    /// `package --fmi 3`, and its report.
    pub fmi3: PathBuf,
    pub fmi3_said: String,
}

/// Packages into `dir`/fmu and `dir`/fmi3 with `cli`.
pub fn package_as_a_user(cli: &Path, dir: &Path) -> Packaged {
    let run = |args: &[&str], out: &Path| {
        let package = Command::new(cli).arg("package").args(args).arg("--out").arg(out).output().unwrap();
        assert!(package.status.success(), "package {args:?}: {}", String::from_utf8_lossy(&package.stderr));
        (String::from_utf8_lossy(&package.stdout).into_owned(), String::from_utf8_lossy(&package.stderr).into_owned())
    };
    let (chain, fmi3) = (dir.join("fmu"), dir.join("fmi3"));
    let (chain_said, chain_warned) = run(&["--chain"], &chain);
    let (fmi3_said, _) = run(&["--fmi", "3"], &fmi3);
    Packaged { chain, chain_said, chain_warned, fmi3, fmi3_said }
}

/// One file of an FMU or an SSP.
pub fn entry(archive: &Path, name: &str) -> Option<Vec<u8>> {
    fmi2_host::unpacked::archive_entry(archive, name).unwrap()
}

/// One run of fmu-run: its CSV (time first) and the summary it printed.
pub struct Run {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
    pub summary: String,
}

fn read_run(csv: &Path, summary: String) -> Run {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(str::to_string).collect();
    let rows = lines.map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect()).collect();
    Run { header, rows, summary }
}

/// fmu-run with `args` on linux64 (`native`) and on `platform` (`foreign`, the command that runs
/// that platform's fmu-run), each writing its CSV into `out`: (linux64, platform).
pub fn run_both(native: &Path, mut foreign: Command, args: &[String], out: &Path, platform: &str) -> (Run, Run) {
    std::fs::create_dir_all(out).unwrap();
    let linux_csv = out.join("linux64.csv");
    let native = Command::new(native).args(args).arg("--out").arg(&linux_csv).output().unwrap();
    assert!(native.status.success(), "fmu-run on linux64: {}", String::from_utf8_lossy(&native.stderr));
    let foreign_csv = out.join(format!("{platform}.csv"));
    let run = foreign.args(args).arg("--out").arg(&foreign_csv).output().unwrap();
    assert!(run.status.success(), "fmu-run on {platform}: {}", String::from_utf8_lossy(&run.stderr));
    (
        read_run(&linux_csv, String::from_utf8_lossy(&native.stdout).into_owned()),
        read_run(&foreign_csv, String::from_utf8_lossy(&run.stdout).into_owned()),
    )
}

/// The largest difference of each channel over the run, relative to the channel's peak on linux64.
pub fn relative_differences(linux: &Run, other: &Run) -> Vec<(String, f64)> {
    assert_eq!(linux.header, other.header);
    assert_eq!(linux.rows.len(), other.rows.len(), "communication points");
    let mut worst = Vec::new();
    for (j, name) in linux.header.iter().enumerate().skip(1) {
        let peak = linux.rows.iter().map(|r| r[j].abs()).fold(0.0, f64::max);
        let difference = linux.rows.iter().zip(&other.rows).map(|(a, b)| (a[j] - b[j]).abs()).fold(0.0, f64::max);
        assert!(peak > 0.0 || difference == 0.0, "{name} is zero on linux64 and not on the other platform");
        worst.push((name.clone(), if peak > 0.0 { difference / peak } else { 0.0 }));
    }
    for (a, b) in linux.rows.iter().zip(&other.rows) {
        assert_eq!(a[0].to_bits(), b[0].to_bits(), "communication times");
    }
    worst
}

/// Both runs made fmu-run's own checks, and every channel agrees within `limit` of its peak.
pub fn assert_within(linux: &Run, other: &Run, limit: f64, what: &str, platform: &str) {
    for run in [linux, other] {
        // fmu-run's own checks: FMU states replayed bit-identically, the illegal call refused.
        assert!(run.summary.contains("bit-identically") && run.summary.contains("answered fmi2Error"), "{}", run.summary);
    }
    let worst = relative_differences(linux, other);
    let (name, largest) = worst.iter().cloned().fold((String::new(), 0.0), |a, b| if b.1 > a.1 { b } else { a });
    eprintln!("{what}: {platform} vs linux64 over {} points, largest difference {largest:.2e} of peak ({name})", linux.rows.len());
    for (name, r) in &worst {
        assert!(*r <= limit, "{what}: {name} differs by {r:.3e} of its peak, more than {limit:e}; all: {worst:?}");
    }
}
