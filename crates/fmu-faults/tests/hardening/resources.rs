//! Resources: 10 000 instantiate/step/free cycles (`fmu-cycles`: initialisation, steps, outputs, FMU
//! states taken, serialized, restored, freed and one left for the instance to free, an illegal call,
//! a reset) with no growth of the resident set, and the same under valgrind's memcheck with no
//! block lost. The checks are shown to catch a leak: the faulty binary leaking 1 KiB per step fails
//! both.

use crate::common::*;
use std::path::Path;
use std::process::{Command, Output};

const CYCLES: usize = 10_000;

fn output_vrs() -> String {
    ["Fx", "Fy", "Fz", "Mx", "My"].map(|n| vr(n).to_string()).join(",")
}

fn cycles(wrapper: &[&str], library: &Path, guid: &str, count: usize, extra: &[String]) -> Output {
    let mut command = if let Some((program, args)) = wrapper.split_first() {
        let mut c = Command::new(program);
        c.args(args).arg(&binaries().cycles);
        c
    } else {
        Command::new(&binaries().cycles)
    };
    command.arg("--library").arg(library).args(["--guid", guid, "--cycles", &count.to_string()]).args(extra);
    command.output().unwrap_or_else(|e| panic!("running {:?}: {e}", wrapper.first().map_or("fmu-cycles", |p| p)))
}

fn text(output: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&output.stdout), String::from_utf8_lossy(&output.stderr))
}

/// memcheck: every leak kind but "still reachable" (one-time statics) counts as an error.
const MEMCHECK: [&str; 6] = [
    "valgrind",
    "--quiet",
    "--leak-check=full",
    "--show-leak-kinds=definite,indirect,possible",
    "--errors-for-leak-kinds=definite,indirect,possible",
    "--error-exitcode=97",
];

fn leak_site() -> Vec<String> {
    vec!["--set-integer".into(), format!("{}={}", fmu_faults::site_value_reference(), fmu_faults::Site::LeakInDoStep as i32)]
}

#[test]
fn ten_thousand_cycles_do_not_grow_the_resident_set() {
    let product = binaries().product.path();
    let mut limits = vec!["--max-growth-kib".to_string(), "1024".into(), "--reals".into(), output_vrs()];
    let run = cycles(&[], product, shutter_fmi::shutter::guid(), CYCLES, &limits);
    assert!(run.status.success(), "ShutterMicrovibration: {}", text(&run));
    let run = cycles(&[], product, shutter_fmi::pointing::guid(), CYCLES, &limits[..2]);
    assert!(run.status.success(), "TelescopePointing: {}", text(&run));
    // 1 KiB per step, 4 steps per cycle: 36 MiB over the measured 9 000 cycles.
    limits.extend(leak_site());
    let run = cycles(&[], binaries().faulty.path(), fmu_faults::guid(), CYCLES, &limits);
    assert!(!run.status.success() && text(&run).contains("grew by"), "the growth check sees a leak: {}", text(&run));
}

#[test]
fn ten_thousand_cycles_under_memcheck_lose_no_block() {
    let version = Command::new("valgrind").arg("--version").output();
    assert!(version.is_ok_and(|v| v.status.success()), "valgrind is needed (scripts/deps.sh installs it from Debian)");
    let run = cycles(&MEMCHECK, binaries().product.path(), shutter_fmi::shutter::guid(), CYCLES, &["--reals".into(), output_vrs()]);
    assert!(run.status.success(), "memcheck over {CYCLES} ShutterMicrovibration cycles:\n{}", text(&run));
    assert!(text(&run).contains(&format!("cycles: {CYCLES}")), "{}", text(&run));
    let run = cycles(&MEMCHECK, binaries().product.path(), shutter_fmi::pointing::guid(), CYCLES / 5, &[]);
    assert!(run.status.success(), "memcheck over TelescopePointing cycles:\n{}", text(&run));
    // Model Exchange: the importer's RK4 host (ten steps of 10 µs per 0.1 ms) instead of fmi2DoStep.
    let exchange = ["--model-exchange", "11", "--step", "1e-4", "--reals"].map(String::from);
    let exchange = [exchange.as_slice(), &[output_vrs()]].concat();
    let run = cycles(&MEMCHECK, binaries().product.path(), shutter_fmi::shutter::guid(), CYCLES / 10, &exchange);
    assert!(run.status.success(), "memcheck over ShutterMicrovibration Model Exchange cycles:\n{}", text(&run));
    assert!(text(&run).contains(&format!("cycles: {}", CYCLES / 10)), "{}", text(&run));
    let run = cycles(&MEMCHECK, binaries().faulty.path(), fmu_faults::guid(), 20, &leak_site());
    assert_eq!(run.status.code(), Some(97), "memcheck sees a leak of 1 KiB per step: {}", text(&run));
    assert!(text(&run).contains("definitely lost"), "{}", text(&run));
}
