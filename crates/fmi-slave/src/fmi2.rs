#![allow(non_upper_case_globals)]
// bindgen names the fmi2Status constants Status::Ok etc.
// Each unsafe fn here is the body of the fmi2* function of its name: its safety contract is the FMI
// 2.0 standard's for that call (valid component, arrays of the given lengths), stated there once;
// the argument lists are the C signatures.
#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

//! The C side: every fmi2* function of a Co-Simulation slave and of a Model Exchange model, as
//! safe-as-possible wrappers that check pointers, catch panics, log, and dispatch to an [`Instance`]. [`export_fmi2!`](crate::export_fmi2)
//! turns them into the binary's exported symbols.

use crate::boundary::{self, input, out, output, text};
use crate::instance::{Instance, IntegerAccess, Outcome, Sink, Status, FMI2, FMI2_ME};
use crate::slave::ModelFactory;
use fmi_sys::fmi2::*;
use std::ffi::c_char;
use std::path::PathBuf;

pub use crate::boundary::report_panics_through_the_logger;

/// Runs `body` on the instance behind `c` ([`crate::boundary::with_instance`]) with FMI 2.0's status.
#[inline]
pub unsafe fn with_instance(c: fmi2Component, function: &str, body: impl FnOnce(&mut Instance) -> Outcome) -> fmi2Status {
    unsafe { crate::boundary::with_instance(c, function, body) }.fmi2()
}

/// Parses `fmuResourceLocation` (a file URI) into a folder.
fn resource_dir(uri: &str) -> Result<PathBuf, String> {
    let url = url::Url::parse(uri).map_err(|e| format!("fmuResourceLocation '{uri}' is not a URI: {e}"))?;
    if url.scheme() != "file" {
        return Err(format!("fmuResourceLocation '{uri}' is not a file URI"));
    }
    url.to_file_path().map_err(|_| format!("fmuResourceLocation '{uri}' does not name a local folder"))
}

pub unsafe fn instantiate(
    registry: &[ModelFactory],
    instance_name: fmi2String,
    kind: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: non-null pointer to the importer's callback struct.
    let callbacks = unsafe { *functions };
    if callbacks.logger.is_none() {
        // Nobody to tell: FMI 2.0 requires a logger.
        return std::ptr::null_mut();
    }
    let name = unsafe { text(instance_name) }.unwrap_or_default();
    let precondition = if name.is_empty() {
        Err("instanceName must be a non-empty string".to_string())
    } else if kind != fmi2Type_fmi2CoSimulation && kind != fmi2Type_fmi2ModelExchange {
        Err(format!("fmuType = {kind}: allowed fmi2ModelExchange (0) or fmi2CoSimulation (1)"))
    } else {
        Ok(())
    };
    // Whether the model offers Model Exchange is the model's to say, once it is created.
    boundary::instantiate(boundary::Request {
        api: if kind == fmi2Type_fmi2ModelExchange { &FMI2_ME } else { &FMI2 },
        registry,
        sink: Sink::Fmi2 { callback: callbacks.logger, environment: callbacks.componentEnvironment },
        name,
        precondition,
        token: unsafe { text(guid) },
        resources: unsafe { text(resource_location) }.map(|uri| resource_dir(&uri)),
        logging_on: logging_on != 0,
    })
}

pub unsafe fn free_instance(c: fmi2Component) {
    unsafe { boundary::free_instance(c) }
}

pub unsafe fn set_debug_logging(c: fmi2Component, on: fmi2Boolean, n: usize, categories: *const fmi2String) -> fmi2Status {
    unsafe { boundary::set_debug_logging(c, on != 0, n, categories) }.fmi2()
}

pub unsafe fn setup_experiment(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: f64,
    start: f64,
    stop_defined: fmi2Boolean,
    stop: f64,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SetupExperiment", |i| {
            i.setup_experiment((tolerance_defined != 0).then_some(tolerance), start, (stop_defined != 0).then_some(stop))
        })
    }
}

pub unsafe fn enter_initialization_mode(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance(c, "fmi2EnterInitializationMode", |i| i.enter_initialization_mode()) }
}

pub unsafe fn exit_initialization_mode(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance(c, "fmi2ExitInitializationMode", |i| i.exit_initialization_mode()) }
}

pub unsafe fn terminate(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance(c, "fmi2Terminate", |i| i.terminate()) }
}

pub unsafe fn reset(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance(c, "fmi2Reset", |i| i.reset()) }
}

macro_rules! getter {
    ($fn:ident, $ty:ty, $name:literal, |$i:ident, $f:ident, $vr:ident, $v:ident| $call:expr) => {
        #[inline]
        pub unsafe fn $fn(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, values: *mut $ty) -> fmi2Status {
            unsafe {
                with_instance(c, $name, |$i| {
                    let $vr = input(vr, n, "vr")?;
                    let $v = output(values, n, "value")?;
                    let $f = $name;
                    $call
                })
            }
        }
    };
}

macro_rules! setter {
    ($fn:ident, $ty:ty, $name:literal, |$i:ident, $f:ident, $vr:ident, $v:ident| $call:expr) => {
        #[inline]
        pub unsafe fn $fn(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, values: *const $ty) -> fmi2Status {
            unsafe {
                with_instance(c, $name, |$i| {
                    let $vr = input(vr, n, "vr")?;
                    let $v = input(values, n, "value")?;
                    let $f = $name;
                    $call
                })
            }
        }
    };
}

getter!(get_real, fmi2Real, "fmi2GetReal", |i, f, vr, v| i.get_reals(f, vr, v));
getter!(get_integer, fmi2Integer, "fmi2GetInteger", |i, f, vr, v| i.get_integers(f, IntegerAccess::Any, vr, v));
getter!(get_boolean, fmi2Boolean, "fmi2GetBoolean", |i, f, vr, v| i.get_booleans(f, vr, v));
setter!(set_real, fmi2Real, "fmi2SetReal", |i, f, vr, v| i.set_reals(f, vr, v));
setter!(set_integer, fmi2Integer, "fmi2SetInteger", |i, f, vr, v| i.set_integers(f, IntegerAccess::Any, vr, v));
setter!(set_boolean, fmi2Boolean, "fmi2SetBoolean", |i, f, vr, v| i.set_booleans(f, vr, v));

/// The model has no String variables: every value reference is unknown.
pub unsafe fn get_string(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, values: *mut fmi2String) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetString", |i| {
            i.check_state("fmi2GetString", i.api.allowed.get)?;
            let vr = input(vr, n, "vr")?;
            output(values, n, "value")?;
            match vr.first() {
                Some(v) => Err((Status::Error, format!("unknown String value reference {v}: the model has no String variables"))),
                None => Ok(Status::Ok),
            }
        })
    }
}

pub unsafe fn set_string(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, values: *const fmi2String) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SetString", |i| {
            i.check_state("fmi2SetString", i.api.allowed.set_discrete)?;
            let vr = input(vr, n, "vr")?;
            input(values, n, "value")?;
            match vr.first() {
                Some(v) => Err((Status::Error, format!("unknown String value reference {v}: the model has no String variables"))),
                None => Ok(Status::Ok),
            }
        })
    }
}

pub unsafe fn get_fmu_state(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetFMUstate", |i| {
            let slot = output(state, 1, "FMUstate")?;
            i.get_fmu_state(&mut slot[0])
        })
    }
}

pub unsafe fn set_fmu_state(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    unsafe { with_instance(c, "fmi2SetFMUstate", |i| i.set_fmu_state(state)) }
}

pub unsafe fn free_fmu_state(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2FreeFMUstate", |i| {
            let slot = output(state, 1, "FMUstate")?;
            i.free_fmu_state(&mut slot[0])
        })
    }
}

pub unsafe fn serialized_fmu_state_size(c: fmi2Component, state: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SerializedFMUstateSize", |i| {
            let out = output(size, 1, "size")?;
            out[0] = i.serialized_size(state)?;
            Ok(Status::Ok)
        })
    }
}

pub unsafe fn serialize_fmu_state(c: fmi2Component, state: fmi2FMUstate, buffer: *mut fmi2Byte, size: usize) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SerializeFMUstate", |i| {
            let out = output(buffer as *mut u8, size, "serializedState")?;
            i.serialize(state, out)
        })
    }
}

pub unsafe fn deserialize_fmu_state(c: fmi2Component, buffer: *const fmi2Byte, size: usize, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2DeSerializeFMUstate", |i| {
            let bytes = input(buffer as *const u8, size, "serializedState")?;
            let slot = output(state, 1, "FMUstate")?;
            i.deserialize(bytes, &mut slot[0])
        })
    }
}

pub unsafe fn get_directional_derivative(
    c: fmi2Component,
    unknowns: *const fmi2ValueReference,
    n_unknowns: usize,
    knowns: *const fmi2ValueReference,
    n_knowns: usize,
    seed: *const fmi2Real,
    sensitivity: *mut fmi2Real,
) -> fmi2Status {
    const NAME: &str = "fmi2GetDirectionalDerivative";
    unsafe {
        with_instance(c, NAME, |i| {
            // A Co-Simulation instance answers as before: it does not provide them.
            if !i.api.model_exchange {
                i.check_state(NAME, i.api.allowed.get)?;
                return Err((Status::Error, "not provided (providesDirectionalDerivative = false)".into()));
            }
            let (unknowns, knowns) = (input(unknowns, n_unknowns, "vUnknown_ref")?, input(knowns, n_knowns, "vKnown_ref")?);
            let (seed, sensitivity) = (input(seed, n_knowns, "dvKnown")?, output(sensitivity, n_unknowns, "dvUnknown")?);
            i.get_directional_derivative(NAME, unknowns, knowns, seed, sensitivity)
        })
    }
}

#[inline]
pub unsafe fn set_real_input_derivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    order: *const fmi2Integer,
    values: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SetRealInputDerivatives", |i| {
            let vr = input(vr, n, "vr")?;
            let order = input(order, n, "order")?;
            let values = input(values, n, "value")?;
            i.set_real_input_derivatives(vr, order, values)
        })
    }
}

pub unsafe fn get_real_output_derivatives(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetRealOutputDerivatives", |i| {
            i.check_state("fmi2GetRealOutputDerivatives", i.api.allowed.output_derivatives)?;
            Err((Status::Error, "not provided (maxOutputDerivativeOrder = 0)".into()))
        })
    }
}

#[inline]
pub unsafe fn do_step(c: fmi2Component, t: f64, h: f64, _no_prior_state: fmi2Boolean) -> fmi2Status {
    unsafe { with_instance(c, "fmi2DoStep", |i| i.do_step(t, h)) }
}

pub unsafe fn cancel_step(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2CancelStep", |i| {
            i.check_state("fmi2CancelStep", 0)?;
            Ok(Status::Ok)
        })
    }
}

fn no_async(kind: fmi2StatusKind) -> (Status, String) {
    (Status::Discard, format!("status kind {kind} is not available: this slave never runs asynchronously (fmi2Pending is never returned)"))
}

pub unsafe fn get_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetStatus", |i| {
            i.check_state("fmi2GetStatus", i.api.allowed.status)?;
            output(value, 1, "value")?;
            Err(no_async(kind))
        })
    }
}

pub unsafe fn get_real_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetRealStatus", |i| {
            i.check_state("fmi2GetRealStatus", i.api.allowed.status)?;
            let out = output(value, 1, "value")?;
            if kind == fmi2StatusKind_fmi2LastSuccessfulTime {
                out[0] = i.last_successful_time();
                Ok(Status::Ok)
            } else {
                Err(no_async(kind))
            }
        })
    }
}

pub unsafe fn get_integer_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetIntegerStatus", |i| {
            i.check_state("fmi2GetIntegerStatus", i.api.allowed.status)?;
            output(value, 1, "value")?;
            Err(no_async(kind))
        })
    }
}

pub unsafe fn get_boolean_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetBooleanStatus", |i| {
            i.check_state("fmi2GetBooleanStatus", i.api.allowed.status)?;
            let out = output(value, 1, "value")?;
            if kind == fmi2StatusKind_fmi2Terminated {
                // The slave never asks to end the simulation early.
                out[0] = fmi2False as fmi2Boolean;
                Ok(Status::Ok)
            } else {
                Err(no_async(kind))
            }
        })
    }
}

pub unsafe fn get_string_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetStringStatus", |i| {
            i.check_state("fmi2GetStringStatus", i.api.allowed.status)?;
            output(value, 1, "value")?;
            Err(no_async(kind))
        })
    }
}

/// "default", the only types platform of this binary.
pub fn types_platform() -> *const c_char {
    fmi2TypesPlatform.as_ptr() as *const c_char
}

pub fn version() -> *const c_char {
    fmi2Version.as_ptr() as *const c_char
}

/// Defines every exported fmi2* function of a Co-Simulation binary, hosting the models of `$registry`
/// (an expression of type `&'static [ModelFactory]`).
#[macro_export]
macro_rules! export_fmi2 {
    ($registry:expr) => {
        mod fmi2_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            use super::*;
            use $crate::fmi2 as ffi;
            use $crate::fmi_sys::fmi2::*;

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
                ffi::types_platform()
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
                ffi::version()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                on: fmi2Boolean,
                n: usize,
                categories: *const fmi2String,
            ) -> fmi2Status {
                unsafe { ffi::set_debug_logging(c, on, n, categories) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                kind: fmi2Type,
                guid: fmi2String,
                resources: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                ffi::report_panics_through_the_logger();
                unsafe { ffi::instantiate($registry, name, kind, guid, resources, functions, visible, logging_on) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                unsafe { ffi::free_instance(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tolerance_defined: fmi2Boolean,
                tolerance: fmi2Real,
                start: fmi2Real,
                stop_defined: fmi2Boolean,
                stop: fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::setup_experiment(c, tolerance_defined, tolerance, start, stop_defined, stop) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::enter_initialization_mode(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::exit_initialization_mode(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::terminate(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::reset(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::get_real(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { ffi::get_integer(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { ffi::get_boolean(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { ffi::get_string(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::set_real(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Integer,
            ) -> fmi2Status {
                unsafe { ffi::set_integer(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Boolean,
            ) -> fmi2Status {
                unsafe { ffi::set_boolean(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2String,
            ) -> fmi2Status {
                unsafe { ffi::set_string(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
                unsafe { ffi::get_fmu_state(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status {
                unsafe { ffi::set_fmu_state(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
                unsafe { ffi::free_fmu_state(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: fmi2Component, s: fmi2FMUstate, size: *mut usize) -> fmi2Status {
                unsafe { ffi::serialized_fmu_state_size(c, s, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
                buffer: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                unsafe { ffi::serialize_fmu_state(c, s, buffer, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                buffer: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { ffi::deserialize_fmu_state(c, buffer, size, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                unknowns: *const fmi2ValueReference,
                n_unknowns: usize,
                knowns: *const fmi2ValueReference,
                n_knowns: usize,
                seed: *const fmi2Real,
                sensitivity: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::get_directional_derivative(c, unknowns, n_unknowns, knowns, n_knowns, seed, sensitivity) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                order: *const fmi2Integer,
                v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::set_real_input_derivatives(c, vr, n, order, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::get_real_output_derivatives(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(c: fmi2Component, t: fmi2Real, h: fmi2Real, no_prior: fmi2Boolean) -> fmi2Status {
                unsafe { ffi::do_step(c, t, h, no_prior) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::cancel_step(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2Status) -> fmi2Status {
                unsafe { ffi::get_status(c, kind, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2Real) -> fmi2Status {
                unsafe { ffi::get_real_status(c, kind, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2Integer) -> fmi2Status {
                unsafe { ffi::get_integer_status(c, kind, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2Boolean) -> fmi2Status {
                unsafe { ffi::get_boolean_status(c, kind, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2String) -> fmi2Status {
                unsafe { ffi::get_string_status(c, kind, v) }
            }

            // Model Exchange: exported by every binary; an instance made for Co-Simulation refuses them.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::enter_event_mode(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(c: fmi2Component, info: *mut fmi2EventInfo) -> fmi2Status {
                unsafe { ffi::new_discrete_states(c, info) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::enter_continuous_time_mode(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: fmi2Component,
                no_set_fmu_state_prior: fmi2Boolean,
                enter_event_mode: *mut fmi2Boolean,
                terminate_simulation: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { ffi::completed_integrator_step(c, no_set_fmu_state_prior, enter_event_mode, terminate_simulation) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
                unsafe { ffi::set_time(c, time) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetContinuousStates(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status {
                unsafe { ffi::set_continuous_states(c, x, nx) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDerivatives(c: fmi2Component, derivatives: *mut fmi2Real, nx: usize) -> fmi2Status {
                unsafe { ffi::get_derivatives(c, derivatives, nx) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetEventIndicators(c: fmi2Component, indicators: *mut fmi2Real, ni: usize) -> fmi2Status {
                unsafe { ffi::get_event_indicators(c, indicators, ni) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
                unsafe { ffi::get_continuous_states(c, x, nx) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(c: fmi2Component, nominals: *mut fmi2Real, nx: usize) -> fmi2Status {
                unsafe { ffi::get_nominals_of_continuous_states(c, nominals, nx) }
            }
        }
    };
}

// Model Exchange.

pub unsafe fn enter_event_mode(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance(c, "fmi2EnterEventMode", |i| i.enter_event_mode("fmi2EnterEventMode")) }
}

pub unsafe fn new_discrete_states(c: fmi2Component, info: *mut fmi2EventInfo) -> fmi2Status {
    const NAME: &str = "fmi2NewDiscreteStates";
    unsafe {
        with_instance(c, NAME, |i| {
            let info = out(info, "eventInfo")?;
            let update = i.update_discrete_states(NAME)?;
            info.write(fmi2EventInfo {
                newDiscreteStatesNeeded: fmi2False as fmi2Boolean,
                terminateSimulation: update.terminate_simulation as fmi2Boolean,
                nominalsOfContinuousStatesChanged: update.nominals_of_continuous_states_changed as fmi2Boolean,
                valuesOfContinuousStatesChanged: update.values_of_continuous_states_changed as fmi2Boolean,
                nextEventTimeDefined: update.next_time_event_s.is_some() as fmi2Boolean,
                nextEventTime: update.next_time_event_s.unwrap_or(0.0),
            });
            Ok(Status::Ok)
        })
    }
}

pub unsafe fn enter_continuous_time_mode(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance(c, "fmi2EnterContinuousTimeMode", |i| i.enter_continuous_time_mode("fmi2EnterContinuousTimeMode")) }
}

pub unsafe fn completed_integrator_step(
    c: fmi2Component,
    _no_set_fmu_state_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    const NAME: &str = "fmi2CompletedIntegratorStep";
    unsafe {
        with_instance(c, NAME, |i| {
            let (enter, terminate) = (out(enter_event_mode, "enterEventMode")?, out(terminate_simulation, "terminateSimulation")?);
            let (e, t) = i.completed_integrator_step(NAME)?;
            enter.write(e as fmi2Boolean);
            terminate.write(t as fmi2Boolean);
            Ok(Status::Ok)
        })
    }
}

pub unsafe fn set_time(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    unsafe { with_instance(c, "fmi2SetTime", |i| i.set_time("fmi2SetTime", time)) }
}

pub unsafe fn set_continuous_states(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status {
    const NAME: &str = "fmi2SetContinuousStates";
    unsafe { with_instance(c, NAME, |i| i.set_continuous_states(NAME, input(x, nx, "x")?)) }
}

pub unsafe fn get_derivatives(c: fmi2Component, derivatives: *mut fmi2Real, nx: usize) -> fmi2Status {
    const NAME: &str = "fmi2GetDerivatives";
    unsafe { with_instance(c, NAME, |i| i.get_derivatives(NAME, output(derivatives, nx, "derivatives")?)) }
}

pub unsafe fn get_event_indicators(c: fmi2Component, indicators: *mut fmi2Real, ni: usize) -> fmi2Status {
    const NAME: &str = "fmi2GetEventIndicators";
    unsafe { with_instance(c, NAME, |i| i.get_event_indicators(NAME, output(indicators, ni, "eventIndicators")?)) }
}

pub unsafe fn get_continuous_states(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
    const NAME: &str = "fmi2GetContinuousStates";
    unsafe { with_instance(c, NAME, |i| i.get_continuous_states(NAME, output(x, nx, "x")?)) }
}

pub unsafe fn get_nominals_of_continuous_states(c: fmi2Component, nominals: *mut fmi2Real, nx: usize) -> fmi2Status {
    const NAME: &str = "fmi2GetNominalsOfContinuousStates";
    unsafe { with_instance(c, NAME, |i| i.get_nominals(NAME, output(nominals, nx, "x_nominal")?)) }
}
