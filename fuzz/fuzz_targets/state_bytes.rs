#![no_main]
// Random bytes as a serialized FMU state: see fmu_fuzz::state_bytes.
libfuzzer_sys::fuzz_target!(|data: &[u8]| fmu_fuzz::state_bytes(data));
