//! Micro-vibration model of the CSST survey-camera shutter (docs/model.md): a rigid 5-DOF shaft on a preloaded
//! pair of angular-contact ball bearings with Hertzian contacts, driven by a prescribed speed profile and
//! excited by blade and cage imbalance; solvers, linearised modes, spectra, waterfalls and plots.
//!
//! Nothing in this library knows about FMI: the FMU layer wraps it from outside.

pub mod bearing;
pub mod chain;
pub mod cli;
pub mod drive;
pub mod dynamics;
pub mod error;
pub mod excitation;
pub mod fmu;
pub mod io;
pub mod modes;
pub mod outputs;
pub mod package;
pub mod parameters;
pub mod plot;
pub mod pointing;
pub mod simulation;
pub mod solver;
pub mod spectrum;
pub mod system;
pub mod waterfall;

pub use error::{Error, Result};
pub use parameters::Parameters;
pub use simulation::{Simulation, TimeSeries};
