#![no_main]
// Random fmi2* call sequences on a Model Exchange instance: see fmu_fuzz::exchange_sequence.
libfuzzer_sys::fuzz_target!(|data: &[u8]| fmu_fuzz::exchange_sequence(data));
