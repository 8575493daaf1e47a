#![no_main]
// Random fmi2* call sequences with random arguments: see fmu_fuzz::sequence.
libfuzzer_sys::fuzz_target!(|data: &[u8]| fmu_fuzz::call_sequence(data));
