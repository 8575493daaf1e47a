//! The micro-vibration model of the CSST survey-camera shutter (docs/model.md) and what is computed
//! from it: a rigid 5-DOF shaft on a preloaded pair of angular-contact ball bearings with Hertzian
//! contacts, driven by a prescribed speed profile and excited by blade and cage imbalance; the
//! solvers that integrate it, its linearised modes, spectra and waterfalls; and the telescope
//! pointing model that its mount loads drive.
//!
//! The layers, each importing only those listed before it:
//! - [`numerics`]: the integrators, generic over the system they integrate;
//! - [`rotor`]: parameters, bearings, drive, excitation, equations of motion, outputs, and the
//!   simulation that runs them with the integrators;
//! - [`analysis`]: modes, amplitude spectra, waterfalls;
//! - [`pointing`]: the line-of-sight model and the shutter → pointing chain.
//!
//! Nothing here knows of FMI (the `shutter-fmi` crate adapts these models to it), of pictures or of
//! terminals (the `shutter-fmu` command).

// Comparisons like `!(x > 0.0)` are deliberate: unlike `x <= 0.0` they reject NaN too, so clippy's
// simplifications would change what is refused.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::nonminimal_bool)]

pub mod analysis;
pub mod error;
pub mod numerics;
pub mod pointing;
pub mod rotor;

pub use error::{Error, Result};
pub use rotor::parameters::Parameters;
pub use rotor::simulation::{Simulation, TimeSeries};
