//! The library's error: every failure a caller can cause, each with a message that names the value
//! and its allowed range.

use crate::analysis::spectrum::SpectrumError;
use crate::numerics::solver::SolverError;
use crate::rotor::drive::ProfileError;
use crate::rotor::dynamics::ModelError;
use crate::rotor::parameters::ParameterError;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Solver(#[from] SolverError),
    #[error(transparent)]
    Profile(#[from] ProfileError),
    #[error(transparent)]
    Spectrum(#[from] SpectrumError),
    #[error("{0}")]
    Input(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
