//! Fuzz harnesses for the FMI surface of the slave layer, driven through the functions the
//! exported fmi2* symbols forward to (`fmi_slave::fmi2`): the C ABI path without dlsym, so that
//! coverage instrumentation sees the layer and the models.
//!
//! - [`call_sequence()`]: bytes as a sequence of fmi2* calls with arguments good and bad, on up to
//!   three instances of the project's models (see [`sequence`] for the encoding);
//! - [`state_bytes()`]: bytes as a serialized FMU state (see [`state_bytes`](mod@state_bytes));
//! - [`fmi3_sequence()`]: bytes as a sequence of fmi3* calls on up to two instances, checked against
//!   FMI 3.0's calling sequence (see [`fmi3_sequence`](mod@fmi3_sequence)).
//!
//! Both check every answer with the [`oracle`]: a status of a synchronous slave, never fmi2Fatal,
//! the standard's state table (`fmi2_host::standard`) followed, invalid arguments refused, a message
//! for every status but fmi2OK, Reals finite and every value within its declared bounds. A failed
//! check panics; that is a finding. The harnesses are deterministic and free every instance (and
//! with it its FMU states) on every path, a panic's included.
//!
//! `fuzz/` at the workspace root holds the cargo-fuzz targets calling them (`scripts/fuzz.sh` runs
//! them), the corpus, which `tests/corpus.rs` replays, and the seeds of [`seeds`]. To read what an
//! input does: `FMU_FUZZ_TRACE=1 cargo run -p fmu-fuzz --example replay -- <target> <file>`.

pub mod capture;
pub mod exchange_sequence;
pub mod fmi3_sequence;
pub mod input;
pub mod models;
pub mod oracle;
pub mod seeds;
pub mod sequence;
pub mod state_bytes;

/// Interprets `data` as fmi2* calls (see [`sequence`]) and checks every answer.
pub fn call_sequence(data: &[u8]) {
    capture::install();
    sequence::World::new().run(&mut input::Input::new(data));
}

/// Interprets `data` as fmi3* calls (see [`fmi3_sequence`]) and checks every answer against FMI 3.0.
pub fn fmi3_sequence(data: &[u8]) {
    capture::install();
    fmi3_sequence::World::new().run(&mut input::Input::new(data));
}

/// Interprets `data` as fmi2* calls on a Model Exchange instance (see [`exchange_sequence`]) and
/// checks every answer against FMI 2.0's Model Exchange calling sequence.
pub fn exchange_sequence(data: &[u8]) {
    capture::install();
    exchange_sequence::World::new().run(&mut input::Input::new(data));
}

/// Interprets `data` as a serialized FMU state (see [`state_bytes`](mod@state_bytes)) and checks
/// what the slave makes of it.
pub fn state_bytes(data: &[u8]) {
    capture::install();
    state_bytes::run(data);
}
