//! Replays the committed fuzz corpus and seeds through the harnesses, so that every input a
//! campaign found interesting stays checked by `cargo test`, without cargo-fuzz.

use std::path::{Path, PathBuf};
use std::time::Duration;

/// Most model work one input may cost: right-hand-side evaluations of the shutter (about 100 ns
/// each in a release build) plus pointing steps. The harness's step budget keeps inputs small (the
/// heaviest of today's corpora costs 158); 100 000 is 10 ms of work, room for the corpus to grow,
/// and far below what the step-size holes the fuzzer found would have cost (hours). Counted, not
/// timed, so the limit is the same on any machine and under any load.
const WORK_LIMIT: u64 = 100_000;

/// Only so that an input that never returns is reported instead of stalling the test: far above
/// what WORK_LIMIT allows on any machine.
const BACKSTOP: Duration = Duration::from_secs(600);

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz")
}

/// The files of `fuzz/<kind>/<target>/`, sorted.
fn inputs(kind: &str, target: &str) -> Vec<PathBuf> {
    let dir = fuzz_dir().join(kind).join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.expect("a readable directory entry").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

/// Runs every input of the target's corpus and seeds; fails naming each one that fails the
/// oracle or hangs.
fn replay(target: &str, harness: fn(&[u8])) {
    let corpus = inputs("corpus", target);
    assert!(!corpus.is_empty(), "fuzz/corpus/{target} is empty");
    let all: Vec<PathBuf> = corpus.into_iter().chain(inputs("seeds", target)).collect();
    let mut failures = Vec::new();
    let mut heaviest = 0;
    for path in &all {
        let name = path.strip_prefix(fuzz_dir()).unwrap_or(path).display().to_string();
        let bytes = std::fs::read(path).expect("a readable input");
        // On a thread of its own, so that a hang is reported instead of stalling the test.
        let (done, outcome) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let passed = std::panic::catch_unwind(|| harness(&bytes)).is_ok();
            let _ = done.send((passed, fmu_fuzz::oracle::work_done()));
        });
        match outcome.recv_timeout(BACKSTOP) {
            Ok((true, work)) if work <= WORK_LIMIT => heaviest = heaviest.max(work),
            Ok((true, work)) => failures.push(format!("fuzz/{name} costs {work} units of model work, more than {WORK_LIMIT}")),
            Ok((false, _)) => failures.push(format!("fuzz/{name} fails the oracle (its panic is printed above)")),
            Err(_) => failures.push(format!("fuzz/{name} has not returned after {BACKSTOP:?}: a hang")),
        }
    }
    assert!(failures.is_empty(), "{} of {} inputs fail:\n{}", failures.len(), all.len(), failures.join("\n"));
    eprintln!("{target}: {} inputs, the heaviest cost {heaviest} units of model work (limit {WORK_LIMIT})", all.len());
    // The count is live: a corpus whose inputs step the models must register work.
    assert!(heaviest > 0, "no input of fuzz/corpus/{target} did any model work: the count is broken");
}

#[test]
fn call_sequence_corpus() {
    replay("call_sequence", fmu_fuzz::call_sequence);
}

#[test]
fn state_bytes_corpus() {
    replay("state_bytes", fmu_fuzz::state_bytes);
}

#[test]
fn exchange_sequence_corpus() {
    replay("exchange_sequence", fmu_fuzz::exchange_sequence);
}

#[test]
fn fmi3_sequence_corpus() {
    replay("fmi3_sequence", fmu_fuzz::fmi3_sequence);
}

/// The call-sequence seeds are what `fmu_fuzz::seeds` makes of the current encoding: regenerate
/// them with `cargo run -p fmu-fuzz --example write_seeds` after changing it. (The state seeds hold
/// the models' states and change with the models; a stale one is merely a less useful seed.)
#[test]
fn call_sequence_seeds_are_current() {
    for (target, seeds) in [("call_sequence", fmu_fuzz::seeds::call_sequence()), ("fmi3_sequence", fmu_fuzz::seeds::fmi3_sequence())] {
        assert_eq!(inputs("seeds", target).len(), seeds.len(), "fuzz/seeds/{target} has other files than the generator writes");
        for (name, bytes) in seeds {
            let path = fuzz_dir().join("seeds").join(target).join(&name);
            let stored = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(stored == bytes, "{} is stale", path.display());
        }
    }
}
