//! What leaves the program as files for other tools: the `.fmu` archive (the shared library with its
//! generated modelDescription.xml and documentation, the library checked first) and the
//! co-simulation system files (SSP, OSP) that connect FMUs. Knows FMI's file formats, through the
//! models' `ModelInfo`; nothing of physics.

pub mod cosim;
pub mod fmu;
pub mod library;
