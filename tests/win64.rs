//! The Windows binary every FMU carries: cross-built here with mingw-w64 (`scripts/cross.sh win64`),
//! packaged by `shutter-fmu package` without flags, and run under Wine by the project's own importer
//! (`fmu-run` of `crates/fmi2-host`) cross-compiled for Windows, the way an importer on Windows loads
//! it: from the unzipped FMU, with LoadLibrary. Its outputs must agree with the linux64 binary's at
//! every communication point.
//!
//! Needs the cross toolchain and Wine (`scripts/deps.sh` installs both); without them these tests
//! fail, as a release without win64 is a failed release.

mod cross_platform;

use cross_platform::{
    assert_within, cross_build, entry, native_programs, package_as_a_user, relative_differences, run_both, Packaged, Run,
};
use fmi2_host::find_artifact;
use object::read::pe::PeFile64;
use object::{LittleEndian, Object};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const WORKSPACE: &str = env!("CARGO_MANIFEST_DIR");

/// The DLLs the Windows binary may import: all ship with Windows (10 and 11; the api-ms-win-core
/// set is an API set Windows resolves itself). No C or C++ runtime DLL of mingw (libgcc_s_seh-1,
/// libwinpthread-1, libstdc++-6): those are linked statically, as an FMU must run on a machine that
/// has none of them.
const WINDOWS_SYSTEM_DLLS: [&str; 7] = [
    "api-ms-win-core-synch-l1-2-0.dll", // WaitOnAddress, WakeByAddress* (std's futex-like parking)
    "bcryptprimitives.dll",             // ProcessPrng (std's random HashMap seeds)
    "kernel32.dll",
    "msvcrt.dll", // the C runtime mingw-w64 targets, part of every Windows
    "ntdll.dll",
    "userenv.dll", // GetUserProfileDirectoryW (std::env::home_dir)
    "ws2_32.dll",  // Winsock, linked by std's networking
];

struct Build {
    /// The cross-built FMU binary, target/x86_64-pc-windows-gnu/release/fmu_models.dll.
    dll: PathBuf,
    /// The test-only binary whose model panics where `fault.site` says, built for Windows.
    faulty_dll: PathBuf,
    /// A folder with fmu-run.exe, panic-sites.exe and Wine's stand-in bcryptprimitives.dll beside it.
    windows_bin: PathBuf,
    /// fmu-run built for this machine.
    native_runner: PathBuf,
    /// The FMUs, packaged by `shutter-fmu package --chain` without flags.
    packaged: PathBuf,
    /// The FMI 3.0 FMUs, packaged by `shutter-fmu package --fmi 3`.
    packaged_fmi3: PathBuf,
    wine: PathBuf,
    scratch: tempfile::TempDir,
}

fn wine_binary() -> PathBuf {
    for candidate in ["/usr/lib/wine/wine64", "/usr/bin/wine64", "/usr/bin/wine"] {
        if Path::new(candidate).is_file() {
            return candidate.into();
        }
    }
    panic!("Wine is needed to run the win64 binary: scripts/deps.sh installs Debian's wine64");
}

fn build() -> &'static Build {
    static BUILD: OnceLock<Build> = OnceLock::new();
    BUILD.get_or_init(|| {
        let (cli, native_runner) = native_programs();
        let windows = cross_build("win64");
        let dll = find_artifact(&windows, "fmu_models", "cdylib").unwrap().path.clone();
        let runner = find_artifact(&windows, "fmu-run", "bin").unwrap().path.clone();
        let faulty_dll = find_artifact(&windows, "fmu_faults", "cdylib").unwrap().path.clone();
        let panic_sites = find_artifact(&windows, "panic-sites", "bin").unwrap().path.clone();
        assert!(dll.extension().is_some_and(|e| e == "dll") && runner.extension().is_some_and(|e| e == "exe"), "{dll:?} {runner:?}");

        let scratch = tempfile::tempdir().unwrap();
        let windows_bin = scratch.path().join("bin");
        std::fs::create_dir(&windows_bin).unwrap();
        std::fs::copy(&runner, windows_bin.join("fmu-run.exe")).unwrap();
        std::fs::copy(&panic_sites, windows_bin.join("panic-sites.exe")).unwrap();
        // Wine 8 lacks bcryptprimitives.dll; Windows resolves an executable's imports from its own
        // folder first, so the stand-in sits beside the importer (and serves the FMU's DLL too).
        let shim = Command::new("x86_64-w64-mingw32-gcc")
            .args(["-shared", "-O2", "-o"])
            .arg(windows_bin.join("bcryptprimitives.dll"))
            .arg(Path::new(WORKSPACE).join("tests/wine/bcryptprimitives.c"))
            .arg("-ladvapi32")
            .output()
            .expect("mingw-w64's gcc (scripts/deps.sh installs gcc-mingw-w64-x86-64)");
        assert!(shim.status.success(), "building the Wine stand-in: {}", String::from_utf8_lossy(&shim.stderr));

        let Packaged { chain: packaged, chain_said, fmi3: packaged_fmi3, fmi3_said, .. } = package_as_a_user(&cli, scratch.path());
        assert!(chain_said.contains("platforms linux64, win64"), "package did not take the cross-built DLL by itself:\n{chain_said}");
        assert!(fmi3_said.contains("platforms x86_64-linux, x86_64-windows"), "package --fmi 3 did not take the DLL:\n{fmi3_said}");

        // The chain with a user's structure: TelescopePointing reads resources/structure.json at
        // instantiation, which on Windows comes as a file URI of a drive path.
        let structure = Path::new(WORKSPACE).join("docs/examples/camera-mount.toml");
        let package = Command::new(&cli)
            .args(["package", "--chain", "--structure"])
            .arg(&structure)
            .arg("--out")
            .arg(scratch.path().join("structure"))
            .output()
            .unwrap();
        assert!(package.status.success(), "package --chain --structure: {}", String::from_utf8_lossy(&package.stderr));

        let wine = wine_binary();
        let build = Build { dll, faulty_dll, windows_bin, native_runner, packaged, packaged_fmi3, wine, scratch };
        // One process creates the Wine prefix before the tests run in parallel.
        let first = wine_command(&build).arg(build.windows_bin.join("fmu-run.exe")).arg("--help").output().unwrap();
        assert!(first.status.success(), "fmu-run.exe --help under Wine: {}", String::from_utf8_lossy(&first.stderr));
        build
    })
}

fn wine_command(build: &Build) -> Command {
    let mut command = Command::new(&build.wine);
    let prefix = Path::new(WORKSPACE).join("target/wine-prefix");
    command.env("WINEPREFIX", prefix).env("WINEDEBUG", "-all").env("WINEDLLOVERRIDES", "mscoree,mshtml=");
    command
}

#[test]
fn every_packaged_fmu_carries_the_cross_built_dll_beside_the_linux_library() {
    let b = build();
    let dll = std::fs::read(&b.dll).unwrap();
    for model in ["ShutterMicrovibration", "TelescopePointing"] {
        let fmu = b.packaged.join(format!("{model}.fmu"));
        assert_eq!(entry(&fmu, &format!("binaries/win64/{model}.dll")).as_deref(), Some(dll.as_slice()), "{model}.fmu: win64");
        assert!(entry(&fmu, &format!("binaries/linux64/{model}.so")).is_some(), "{model}.fmu: linux64");
        // The SSP carries these same FMUs.
        let inner = entry(&b.packaged.join("ShutterPointing.ssp"), &format!("resources/{model}.fmu")).unwrap();
        assert_eq!(inner, std::fs::read(&fmu).unwrap(), "the SSP's copy of {model}.fmu");
    }
}

#[test]
fn the_fmi3_fmu_carries_the_same_dll_in_fmi3s_platform_folder() {
    let b = build();
    let fmu = b.packaged_fmi3.join("ShutterMicrovibration-fmi3.fmu");
    let dll = std::fs::read(&b.dll).unwrap();
    assert_eq!(entry(&fmu, "binaries/x86_64-windows/ShutterMicrovibration.dll").as_deref(), Some(dll.as_slice()));
    assert!(entry(&fmu, "binaries/x86_64-linux/ShutterMicrovibration.so").is_some());
    assert!(entry(&fmu, "binaries/win64/ShutterMicrovibration.dll").is_none(), "FMI 2.0's folder names have no place in FMI 3.0");
}

#[test]
fn the_dll_exports_exactly_the_fmi2_and_fmi3_functions_and_imports_only_windows_system_dlls() {
    let bytes = std::fs::read(&build().dll).unwrap();
    let pe = PeFile64::parse(&*bytes).expect("a PE32+ image");
    let exports: BTreeSet<String> = pe.exports().unwrap().iter().map(|e| String::from_utf8_lossy(e.name()).into_owned()).collect();
    let expected: BTreeSet<String> = fmi2_host::standard::CO_SIMULATION_FUNCTIONS
        .iter()
        .chain(&fmi2_host::standard::MODEL_EXCHANGE_FUNCTIONS)
        .chain(&fmi2_host::standard::FMI3_FUNCTIONS)
        .map(|s| s.to_string())
        .collect();
    assert_eq!(exports, expected, "the DLL's export table");

    let imported: BTreeSet<String> =
        pe.imports().unwrap().iter().map(|i| String::from_utf8_lossy(i.library()).to_ascii_lowercase()).collect();
    let foreign: Vec<&String> = imported.iter().filter(|dll| !WINDOWS_SYSTEM_DLLS.contains(&dll.as_str())).collect();
    assert!(foreign.is_empty(), "the DLL imports {foreign:?}, which are not Windows system DLLs (all imports: {imported:?})");
    // The runtime the FMU's panics and threads need is inside it, not beside it.
    assert!(imported.contains("kernel32.dll") && imported.contains("msvcrt.dll"), "{imported:?}");

    // No link time in the header: the same sources give the same DLL, and so the same FMU bytes.
    let stamp = pe.nt_headers().file_header.time_date_stamp.get(LittleEndian);
    assert_eq!(stamp, 0, "the COFF header carries a time stamp");
}

/// Runs `fmu` with fmu-run on linux64 (natively) and on win64 (under Wine).
fn both_platforms(fmu: &str, settings: &[&str], tag: &str) -> (Run, Run) {
    both_platforms_with(fmu, settings, &[], tag)
}

/// The same with more of fmu-run's options.
fn both_platforms_with(fmu: &str, settings: &[&str], options: &[&str], tag: &str) -> (Run, Run) {
    let b = build();
    let fmu = b.packaged.join(fmu);
    let out = b.scratch.path().join(tag);
    let mut args: Vec<String> = vec!["--fmu".into(), fmu.display().to_string(), "--step".into(), "1e-3".into()];
    args.extend(options.iter().map(|o| o.to_string()));
    for s in settings {
        args.extend(["--set".to_string(), s.to_string()]);
    }
    let mut wine = wine_command(b);
    wine.arg(b.windows_bin.join("fmu-run.exe"));
    run_both(&b.native_runner, wine, &args, &out, "win64")
}

#[test]
fn the_default_stroke_with_rk4_agrees_with_linux64_at_round_off() {
    // Fixed steps: the two builds do the same arithmetic; only the C runtimes' libm (sin, cos) differ
    // in the last bit, and RK4 carries that forward without amplifying it through step decisions.
    let (linux, windows) = both_platforms("ShutterMicrovibration.fmu", &["solver.method=1", "solver.max_step=1e-4"], "rk4");
    assert_eq!(linux.rows.len(), 2421, "the default experiment, 2.42 s at 1 ms, and the start point");
    assert_within(&linux, &windows, 1e-12, "rk4, h = 1e-4 s", "win64");
}

#[test]
fn the_model_exchange_interface_under_the_importers_rk4_agrees_with_linux64_at_round_off() {
    // The importer's own host integrates the DLL's Model Exchange interface (fixed RK4 steps of
    // 10 µs, stopping at the stroke's corners): the same arithmetic on both builds, as for RK4 in
    // Co-Simulation; the FMU state round trip and the illegal call are made in continuous-time mode.
    let (linux, windows) = both_platforms_with("ShutterMicrovibration.fmu", &[], &["--interface", "model-exchange"], "model-exchange");
    assert_eq!(linux.rows.len(), 2421, "the default experiment, 2.42 s at 1 ms, and the start point");
    assert!(linux.summary.contains("(Model Exchange"), "{}", linux.summary);
    assert_within(&linux, &windows, 1e-12, "Model Exchange, RK4 at h ≤ 1e-5 s", "win64");
}

#[test]
fn the_default_stroke_with_the_default_solver_agrees_with_linux64_to_the_tolerance() {
    // The step-size controllers' accept/reject decisions, and the automatic method's hand-overs
    // between Dormand–Prince and RODAS4, turn last-bit differences of libm into differences of the
    // order of the local error tolerance (1e-9 on states scaled by δ₀).
    let (linux, windows) = both_platforms("ShutterMicrovibration.fmu", &[], "default");
    assert_within(&linux, &windows, 1e-6, "default (automatic, tol 1e-9)", "win64");
}

#[test]
fn the_pointing_model_agrees_with_linux64_at_round_off() {
    // Constant loads held over the run: the modal response of the exact discretisation.
    pointing_agrees_at_round_off("TelescopePointing.fmu", "pointing", "TelescopePointing");
}

/// A pointing FMU under constant loads (Fy, My, Mz) on both platforms: the loads move the line of
/// sight, and the two agree at round-off.
fn pointing_agrees_at_round_off(fmu: &str, label: &str, what: &str) {
    let (linux, windows) = both_platforms(fmu, &["Fy=0.5", "My=0.2", "Mz=-0.1"], label);
    let peak_los = linux.rows.iter().map(|r| r[1].abs()).fold(0.0, f64::max);
    assert!(peak_los > 1e-6, "the loads must move the line of sight (peak {peak_los} arcsec)");
    assert_within(&linux, &windows, 1e-12, what, "win64");
}

#[test]
fn the_pointing_model_in_model_exchange_agrees_with_linux64_and_with_co_simulation() {
    // The importer's RK4 host on the pointing model's Model Exchange interface, under constant
    // loads: the two builds agree at round-off, and the integrated figures are the exact
    // Co-Simulation stepping's to 1e-9 of each figure's peak (RK4 at 10 µs on modes up to 300 Hz).
    let loads = ["Fy=0.5", "My=0.2", "Mz=-0.1"];
    let (linux, windows) = both_platforms_with("TelescopePointing.fmu", &loads, &["--interface", "model-exchange"], "pointing-me");
    assert!(linux.summary.contains("(Model Exchange"), "{}", linux.summary);
    assert_within(&linux, &windows, 1e-12, "TelescopePointing, Model Exchange", "win64");
    let (stepped, _) = both_platforms("TelescopePointing.fmu", &loads, "pointing-cs");
    for (name, r) in relative_differences(&stepped, &linux) {
        assert!(r <= 1e-9, "{name}: Model Exchange differs from Co-Simulation by {r:.2e} of its peak");
    }
}

#[test]
fn a_packaged_structure_is_read_from_its_resources_on_win64_and_agrees_with_linux64() {
    // The FMU is refused at instantiation unless its binary reads resources/structure.json and
    // builds the interface of the modelDescription: running at all shows the resource was read.
    pointing_agrees_at_round_off("../structure/TelescopePointing.fmu", "structure", "TelescopePointing with a structure");
}

#[test]
fn a_panic_in_the_win64_build_is_caught_at_the_fmi_boundary() {
    // Unwinding on Windows is SEH-based, not DWARF as on Linux: the layer's catch_unwind must hold
    // there too, for every site, with the message in the log and a bystander instance unharmed.
    let b = build();
    let run = wine_command(b).arg(b.windows_bin.join("panic-sites.exe")).arg(&b.faulty_dll).output().unwrap();
    let (stdout, stderr) = (String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
    assert!(run.status.success(), "panic-sites.exe under Wine: {stderr}");
    assert!(stdout.contains("14 panic sites"), "{stdout}");
    // Reported through the logger only: nothing on the process's stderr.
    assert!(!stderr.contains("panicked"), "{stderr}");
}
