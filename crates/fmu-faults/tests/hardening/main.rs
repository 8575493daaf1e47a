//! The FMI surface under misuse, through the C functions of the real binaries loaded with dlopen:
//! the product's `libfmu_models.so` and the test-only `libfmu_faults.so` (the same model with a
//! panic injected where `fault.site` says). Every check states the standard's answer and asserts
//! that the answer came with a log message and left the instance in the prescribed state.

#![allow(non_upper_case_globals)]

mod bad_values;
mod common;
mod fmu_state;
mod matrix;
mod model_exchange_matrix;
mod numerics;
mod panics;
mod resources;
