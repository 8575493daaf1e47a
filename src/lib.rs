//! The `shutter-fmu` command's library: its subcommands, plots, the files it exports (FMUs, SSP and
//! OSP systems) and the atomic writing of every output. The model itself is the `shutter-model`
//! crate and its FMI face the `shutter-fmi` crate; this crate only runs, draws and packages them.

pub mod cli;
pub mod error;
pub mod export;
pub mod io;
pub mod plot;
pub mod study;

pub use error::{Error, Result};
