//! The aarch64 Linux binary every FMU carries: cross-built here with Debian's gcc-aarch64-linux-gnu
//! and LLD (`scripts/cross.sh aarch64-linux`), packaged by `shutter-fmu package` without flags, and
//! run under QEMU's user-mode emulation (`qemu-aarch64`, with Debian's arm64 C library) by the
//! project's own importer (`fmu-run` of `crates/fmi2-host`) cross-built for aarch64, the way an
//! importer on an arm64 Linux machine loads it: from the unzipped FMU, with dlopen. Its outputs must
//! agree with the linux64 binary's at every communication point, within the bounds the Wine test
//! holds win64 to.
//!
//! Needs the cross toolchain and qemu-user (`scripts/deps.sh` installs both); without them these
//! tests fail, as a release without aarch64-linux is a failed release.

mod cross_platform;

use cross_platform::{assert_within, cross_build, entry, native_programs, package_as_a_user, run_both, Packaged, Run};
use fmi2_host::find_artifact;
use object::elf::DT_NEEDED;
use object::read::elf::{Dyn, ElfFile64};
use object::{Architecture, Endianness, Object, ObjectKind};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const WORKSPACE: &str = env!("CARGO_MANIFEST_DIR");

/// Where Debian's libc6-arm64-cross puts the arm64 C library and its dynamic loader: QEMU looks up
/// the programs' absolute library paths (/lib/ld-linux-aarch64.so.1) under it.
const ARM64_SYSROOT: &str = "/usr/aarch64-linux-gnu";

/// The libraries the aarch64 binary may need: glibc's, and libgcc_s for unwinding, as linux64's.
const LINUX_SYSTEM_LIBRARIES: [&str; 4] = ["ld-linux-aarch64.so.1", "libc.so.6", "libgcc_s.so.1", "libm.so.6"];

struct Build {
    /// The cross-built FMU binary, target/aarch64-unknown-linux-gnu/release/libfmu_models.so.
    library: PathBuf,
    /// The test-only binary whose model panics where `fault.site` says, built for aarch64.
    faulty_library: PathBuf,
    /// fmu-run and panic-sites built for aarch64.
    runner: PathBuf,
    panic_sites: PathBuf,
    /// fmu-run built for this machine.
    native_runner: PathBuf,
    /// The FMUs, packaged by `shutter-fmu package --chain` without flags.
    packaged: PathBuf,
    /// The FMI 3.0 FMUs, packaged by `shutter-fmu package --fmi 3`.
    packaged_fmi3: PathBuf,
    scratch: tempfile::TempDir,
}

fn build() -> &'static Build {
    static BUILD: OnceLock<Build> = OnceLock::new();
    BUILD.get_or_init(|| {
        let (cli, native_runner) = native_programs();
        let arm = cross_build("aarch64-linux");
        let library = find_artifact(&arm, "fmu_models", "cdylib").unwrap().path.clone();
        let faulty_library = find_artifact(&arm, "fmu_faults", "cdylib").unwrap().path.clone();
        let runner = find_artifact(&arm, "fmu-run", "bin").unwrap().path.clone();
        let panic_sites = find_artifact(&arm, "panic-sites", "bin").unwrap().path.clone();
        assert!(library.starts_with(Path::new(WORKSPACE).join("target/aarch64-unknown-linux-gnu")), "{library:?}");

        let scratch = tempfile::tempdir().unwrap();
        let Packaged { chain: packaged, chain_said, fmi3: packaged_fmi3, fmi3_said, .. } = package_as_a_user(&cli, scratch.path());
        assert!(chain_said.contains("aarch64-linux"), "package did not take the cross-built library by itself:\n{chain_said}");
        assert!(fmi3_said.contains("aarch64-linux"), "package --fmi 3 did not take it:\n{fmi3_said}");

        let build = Build { library, faulty_library, runner, panic_sites, native_runner, packaged, packaged_fmi3, scratch };
        let first = qemu(&build.runner).arg("--help").output().expect("qemu-aarch64 (scripts/deps.sh installs Debian's qemu-user)");
        assert!(first.status.success(), "fmu-run --help under qemu-aarch64: {}", String::from_utf8_lossy(&first.stderr));
        build
    })
}

/// `program`, an aarch64 executable, run under QEMU's user-mode emulation.
fn qemu(program: &Path) -> Command {
    let mut command = Command::new("qemu-aarch64");
    command.env("QEMU_LD_PREFIX", ARM64_SYSROOT).arg(program);
    command
}

#[test]
fn every_packaged_fmu_carries_the_aarch64_library_in_the_platform_tuples_folder() {
    // FMI 2.0 names no folder for aarch64 Linux; FMI 2.0.4 §2.3 says to use FMI 3.0's tuple.
    let b = build();
    let library = std::fs::read(&b.library).unwrap();
    for model in ["ShutterMicrovibration", "TelescopePointing"] {
        let fmu = b.packaged.join(format!("{model}.fmu"));
        assert_eq!(entry(&fmu, &format!("binaries/aarch64-linux/{model}.so")).as_deref(), Some(library.as_slice()), "{model}.fmu");
        assert_ne!(entry(&fmu, &format!("binaries/linux64/{model}.so")).as_deref(), Some(library.as_slice()), "{model}.fmu: linux64");
        let inner = entry(&b.packaged.join("ShutterPointing.ssp"), &format!("resources/{model}.fmu")).unwrap();
        assert_eq!(inner, std::fs::read(&fmu).unwrap(), "the SSP's copy of {model}.fmu");
    }
    let fmi3 = b.packaged_fmi3.join("ShutterMicrovibration-fmi3.fmu");
    assert_eq!(entry(&fmi3, "binaries/aarch64-linux/ShutterMicrovibration.so").as_deref(), Some(library.as_slice()));
}

#[test]
fn the_library_exports_exactly_the_fmi_functions_and_needs_only_the_c_library() {
    let bytes = std::fs::read(&build().library).unwrap();
    let elf = ElfFile64::<Endianness>::parse(&*bytes).expect("a 64-bit ELF file");
    assert_eq!((elf.architecture(), elf.kind()), (Architecture::Aarch64, ObjectKind::Dynamic));
    let exports: BTreeSet<String> = elf.exports().unwrap().iter().map(|e| String::from_utf8_lossy(e.name()).into_owned()).collect();
    let expected: BTreeSet<String> = fmi2_host::standard::CO_SIMULATION_FUNCTIONS
        .iter()
        .chain(&fmi2_host::standard::MODEL_EXCHANGE_FUNCTIONS)
        .chain(&fmi2_host::standard::FMI3_FUNCTIONS)
        .map(|s| s.to_string())
        .collect();
    assert_eq!(exports, expected, "the library's dynamic exports");

    let endian = elf.endian();
    let sections = elf.elf_section_table();
    let (dynamic, strings_index) = sections.dynamic(endian, &*bytes).unwrap().expect("a dynamic section");
    let strings = sections.strings(endian, &*bytes, strings_index).unwrap();
    let needed: BTreeSet<String> = dynamic
        .iter()
        .filter(|d| d.tag32(endian) == Some(DT_NEEDED as i32))
        .map(|d| String::from_utf8_lossy(d.string(endian, strings).unwrap()).into_owned())
        .collect();
    let foreign: Vec<&String> = needed.iter().filter(|l| !LINUX_SYSTEM_LIBRARIES.contains(&l.as_str())).collect();
    assert!(foreign.is_empty(), "the library needs {foreign:?}, which are not part of glibc (all: {needed:?})");
    assert!(needed.contains("libc.so.6"), "{needed:?}");
}

/// Runs `fmu` with fmu-run on linux64 (natively) and on aarch64-linux (under QEMU).
fn both_platforms(fmu: &str, settings: &[&str], options: &[&str], tag: &str) -> (Run, Run) {
    let b = build();
    let mut args: Vec<String> = vec!["--fmu".into(), b.packaged.join(fmu).display().to_string(), "--step".into(), "1e-3".into()];
    args.extend(options.iter().map(|o| o.to_string()));
    for s in settings {
        args.extend(["--set".to_string(), s.to_string()]);
    }
    run_both(&b.native_runner, qemu(&b.runner), &args, &b.scratch.path().join(tag), "aarch64-linux")
}

#[test]
fn the_default_stroke_with_rk4_agrees_with_linux64_at_round_off() {
    // Fixed steps: the same arithmetic on both machines, with each glibc's libm.
    let (linux, arm) = both_platforms("ShutterMicrovibration.fmu", &["solver.method=1", "solver.max_step=1e-4"], &[], "rk4");
    assert_eq!(linux.rows.len(), 2421, "the default experiment, 2.42 s at 1 ms, and the start point");
    assert!(arm.summary.contains("on aarch64-linux"), "the importer loaded another platform's binary: {}", arm.summary);
    assert_within(&linux, &arm, 1e-12, "rk4, h = 1e-4 s", "aarch64-linux");
}

#[test]
fn the_default_stroke_with_the_default_solver_agrees_with_linux64_to_the_tolerance() {
    // The step-size controllers turn last-bit differences into ones of the order of the tolerance.
    let (linux, arm) = both_platforms("ShutterMicrovibration.fmu", &[], &[], "default");
    assert_within(&linux, &arm, 1e-6, "default (automatic, tol 1e-9)", "aarch64-linux");
}

#[test]
fn the_model_exchange_interface_under_the_importers_rk4_agrees_with_linux64_at_round_off() {
    let (linux, arm) = both_platforms("ShutterMicrovibration.fmu", &[], &["--interface", "model-exchange"], "model-exchange");
    assert!(arm.summary.contains("(Model Exchange"), "{}", arm.summary);
    assert_within(&linux, &arm, 1e-12, "Model Exchange, RK4 at h ≤ 1e-5 s", "aarch64-linux");
}

#[test]
fn the_pointing_model_agrees_with_linux64_at_round_off() {
    let (linux, arm) = both_platforms("TelescopePointing.fmu", &["Fy=0.5", "My=0.2", "Mz=-0.1"], &[], "pointing");
    let peak_los = linux.rows.iter().map(|r| r[1].abs()).fold(0.0, f64::max);
    assert!(peak_los > 1e-6, "the loads must move the line of sight (peak {peak_los} arcsec)");
    assert_within(&linux, &arm, 1e-12, "TelescopePointing", "aarch64-linux");
}

#[test]
fn a_panic_in_the_aarch64_build_is_caught_at_the_fmi_boundary() {
    // Unwinding through aarch64's own DWARF tables: every site's panic must end as fmi2Fatal with
    // the message in the log and a bystander instance unharmed, as on x86_64.
    let b = build();
    let run = qemu(&b.panic_sites).arg(&b.faulty_library).output().unwrap();
    let (stdout, stderr) = (String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
    assert!(run.status.success(), "panic-sites under qemu-aarch64: {stderr}");
    assert!(stdout.contains("14 panic sites"), "{stdout}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
