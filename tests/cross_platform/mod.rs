//! What the tests of a cross-built binary share: the project's importer (`fmu-run`) run on linux64
//! and, cross-built, on the other platform (win64 under Wine, aarch64-linux under QEMU), and the
//! two runs compared channel by channel at every communication point.

use std::path::Path;
use std::process::Command;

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
