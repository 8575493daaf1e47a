//! The command's error: the library's, or one of a picture or a file, each with a message that names
//! the value or the path.

use crate::io::FileError;
use crate::plot::PlotError;
use shutter_model::analysis::spectrum::SpectrumError;
use shutter_model::numerics::solver::SolverError;
use shutter_model::rotor::drive::ProfileError;
use shutter_model::rotor::dynamics::ModelError;
use shutter_model::rotor::parameters::ParameterError;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Model(#[from] shutter_model::Error),
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error(transparent)]
    File(#[from] FileError),
    #[error("{0}")]
    Input(String),
}

/// The library's own errors convert through its `Error`, so `?` works on them here too.
macro_rules! through_model_error {
    ($($error:ty),*) => {$(
        impl From<$error> for Error {
            fn from(e: $error) -> Self {
                Error::Model(e.into())
            }
        }
    )*};
}
through_model_error!(ParameterError, ModelError, SolverError, ProfileError, SpectrumError);

pub type Result<T, E = Error> = std::result::Result<T, E>;
