//! The shared library inside every FMU of this project. It hosts all models; fmi2Instantiate picks one
//! by the GUID in the FMU's modelDescription.xml, and each FMU ships this file under its own
//! modelIdentifier.

fmi2_slave::export_fmi2!(shutter_fmi::MODELS);
