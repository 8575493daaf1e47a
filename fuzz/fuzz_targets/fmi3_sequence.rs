#![no_main]
// Random fmi3* call sequences with random arguments: see fmu_fuzz::fmi3_sequence.
libfuzzer_sys::fuzz_target!(|data: &[u8]| fmu_fuzz::fmi3_sequence(data));
