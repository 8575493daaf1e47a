//! A generic FMI Co-Simulation slave layer for FMI 2.0 and FMI 3.0. It knows the standards (the
//! calling sequences, status semantics, logging, FMU states, `modelDescription.xml`) and nothing of any
//! model: a model supplies a [`ModelInfo`] and a [`Slave`], and a binary exports the C functions of
//! either version or both with [`export_fmi2!`] and [`export_fmi3!`]. One [`instance::Instance`]
//! serves both; what differs between them is an [`instance::Api`].

mod boundary;
pub mod description;
pub mod fmi2;
pub mod fmi3;
pub mod instance;
mod lookup;
pub mod slave;
pub mod state;

pub use description::*;
pub use fmi_sys;
pub use slave::{
    Configured, ConfiguredBy, CreateSlave, EventUpdate, Exchange, InstantiateContext, ModelFactory, Slave, Snapshot, StepFailure,
};
