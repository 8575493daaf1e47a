//! The shared library inside every FMU of this project, FMI 2.0 and 3.0 alike: it exports both
//! versions' functions and hosts all models; fmi2Instantiate or fmi3InstantiateCoSimulation picks one
//! by the GUID in the FMU's modelDescription.xml, and each FMU ships this file under its own
//! modelIdentifier.

fmi_slave::export_fmi2!(shutter_fmi::MODELS);
fmi_slave::export_fmi3!(shutter_fmi::MODELS);
