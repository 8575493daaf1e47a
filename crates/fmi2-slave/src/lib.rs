//! A generic FMI 2.0 Co-Simulation slave layer. It knows the standard (the calling sequence, status
//! semantics, logging, FMU states, `modelDescription.xml`) and nothing of any model: a model supplies
//! a [`ModelInfo`] and a [`Slave`], and a binary exports the C functions with [`export_fmi2!`].

pub mod description;
pub mod ffi;
pub mod instance;
mod lookup;
pub mod slave;
pub mod state;

pub use description::*;
pub use fmi_sys;
pub use slave::{InstantiateContext, ModelFactory, Slave, Snapshot, StepFailure};
