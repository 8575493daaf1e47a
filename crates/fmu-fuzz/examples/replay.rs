//! Runs inputs through a harness outside libFuzzer, e.g. to trace a finding:
//! `FMU_FUZZ_TRACE=1 cargo run -p fmu-fuzz --example replay -- call_sequence FILE...`.

fn main() {
    let mut args = std::env::args().skip(1);
    let harness = match args.next().as_deref() {
        Some("call_sequence") => fmu_fuzz::call_sequence,
        Some("state_bytes") => fmu_fuzz::state_bytes,
        Some("fmi3_sequence") => fmu_fuzz::fmi3_sequence,
        Some("exchange_sequence") => fmu_fuzz::exchange_sequence,
        _ => {
            eprintln!("usage: replay call_sequence|state_bytes|fmi3_sequence|exchange_sequence FILE...");
            std::process::exit(2);
        }
    };
    for path in args {
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        eprintln!("== {path}");
        harness(&bytes);
    }
}
