#![allow(non_upper_case_globals)]
// bindgen names the fmi2Status constants fmi2Status_fmi2OK etc.
// Each unsafe fn here is the body of the fmi2* function of its name: its safety contract is the FMI
// 2.0 standard's for that call (valid component, arrays of the given lengths), stated there once;
// the argument lists are the C signatures.
#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

//! The C side: every fmi2* function of a Co-Simulation slave, as safe-as-possible wrappers that check
//! pointers, catch panics, log, and dispatch to an [`Instance`]. [`export_fmi2!`](crate::export_fmi2)
//! turns them into the binary's exported symbols.

use crate::instance::{allowed, FsmState, Instance, Logger, Outcome};
use crate::slave::{InstantiateContext, ModelFactory};
use fmi_sys::fmi2::*;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

/// Largest array length accepted from an importer: beyond this a length is a corrupted argument.
const MAX_ARRAY: usize = 1 << 24;

thread_local! {
    /// The message and source location of the last panic on this thread, left by the hook that
    /// [`report_panics_through_the_logger`] installs, for the FMI logger instead of stderr.
    static LAST_PANIC: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

fn payload_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    LAST_PANIC.with(|last| last.borrow_mut().take()).unwrap_or_else(|| payload_text(payload))
}

/// Makes panics of this binary silent on stderr: their message and location go to the FMI logger
/// of the instance, with fmi2Fatal. A shared library links its own copy of std, so the hook sees only
/// the FMU's panics, never the host's; `export_fmi2!` calls this from fmi2Instantiate.
pub fn report_panics_through_the_logger() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            let location = info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
            let text = format!("{}{location}", payload_text(info.payload()));
            LAST_PANIC.with(|last| *last.borrow_mut() = Some(text));
        }));
    });
}

/// Reads a C string argument; None for NULL.
unsafe fn text(p: fmi2String) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: the importer passes NUL-terminated strings (FMI 2.0 §2.1.2).
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

/// An input array of `n` elements; NULL is allowed only for n = 0.
unsafe fn input<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], (fmi2Status, String)> {
    if n == 0 {
        return Ok(&[]);
    }
    if n > MAX_ARRAY {
        return Err((fmi2Status_fmi2Error, format!("{what}: length {n} is implausible (allowed ≤ {MAX_ARRAY})")));
    }
    if p.is_null() {
        return Err((fmi2Status_fmi2Error, format!("{what} is NULL for {n} elements")));
    }
    // SAFETY: non-null, and the importer promises n elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

unsafe fn output<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], (fmi2Status, String)> {
    if n == 0 {
        return Ok(&mut []);
    }
    if n > MAX_ARRAY {
        return Err((fmi2Status_fmi2Error, format!("{what}: length {n} is implausible (allowed ≤ {MAX_ARRAY})")));
    }
    if p.is_null() {
        return Err((fmi2Status_fmi2Error, format!("{what} is NULL for {n} elements")));
    }
    // SAFETY: non-null, and the importer promises n writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// Runs `body` on the instance behind `c`: panics become fmi2Fatal, errors are logged.
pub unsafe fn with_instance(c: fmi2Component, function: &str, body: impl FnOnce(&mut Instance) -> Outcome) -> fmi2Status {
    if c.is_null() {
        return fmi2Status_fmi2Error;
    }
    // SAFETY: a non-null component is one that fmi2Instantiate returned and that is not yet freed.
    let instance = unsafe { &mut *(c as *mut Instance) };
    if instance.state == FsmState::Fatal {
        instance
            .logger
            .log(fmi2Status_fmi2Fatal, &format!("{function}: the instance is in the fatal state; only fmi2FreeInstance is allowed"));
        return fmi2Status_fmi2Fatal;
    }
    match catch_unwind(AssertUnwindSafe(|| body(&mut *instance))) {
        Ok(outcome) => instance.finish(function, outcome),
        Err(payload) => {
            let message = format!("internal error (panic caught at the FMI boundary): {}", panic_text(&*payload));
            instance.finish(function, Err((fmi2Status_fmi2Fatal, message)))
        }
    }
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
    let name = unsafe { text(instance_name) }.unwrap_or_default();
    let result = catch_unwind(AssertUnwindSafe(|| {
        let early = |message: &str| {
            let logger = Logger::new(callbacks.logger, callbacks.componentEnvironment, &name, &[], true);
            logger.log(fmi2Status_fmi2Error, &format!("fmi2Instantiate: {message}"));
            std::ptr::null_mut()
        };
        if callbacks.logger.is_none() {
            // Nobody to tell: FMI 2.0 requires a logger.
            return std::ptr::null_mut();
        }
        if name.is_empty() {
            return early("instanceName must be a non-empty string");
        }
        if kind != fmi2Type_fmi2CoSimulation {
            return early("this FMU implements Co-Simulation only (fmuType must be fmi2CoSimulation)");
        }
        let Some(guid) = (unsafe { text(guid) }) else {
            return early("fmuGUID is NULL");
        };
        let Some(factory) = registry.iter().find(|f| (f.guid)() == guid) else {
            let known: Vec<String> = registry.iter().map(|f| format!("{} {}", (f.info)().model_identifier, (f.guid)())).collect();
            return early(&format!("fmuGUID {guid} does not match this binary's models ({})", known.join(", ")));
        };
        let info = (factory.info)();
        let logger = Logger::new(callbacks.logger, callbacks.componentEnvironment, &name, &info.log_categories, logging_on != 0);
        let resource_dir = match unsafe { text(resource_location) } {
            None => None,
            Some(uri) => match resource_dir(&uri) {
                Ok(dir) => Some(dir),
                Err(message) => {
                    logger.log(fmi2Status_fmi2Warning, &format!("fmi2Instantiate: {message}; continuing without resources"));
                    None
                }
            },
        };
        let context = InstantiateContext { instance_name: name.clone(), resource_dir };
        match (factory.create)(&context) {
            Ok(slave) => {
                let instance = Box::new(Instance::new(info, (factory.guid)(), logger, slave));
                if instance.logger.is_on(fmi2Status_fmi2OK) {
                    instance.logger.log(fmi2Status_fmi2OK, &format!("fmi2Instantiate: {} instance '{name}'", info.model_identifier));
                }
                Box::into_raw(instance) as fmi2Component
            }
            Err(message) => {
                logger.log(fmi2Status_fmi2Error, &format!("fmi2Instantiate: {message}"));
                std::ptr::null_mut()
            }
        }
    }));
    result.unwrap_or_else(|payload| {
        let logger = Logger::new(callbacks.logger, callbacks.componentEnvironment, &name, &[], true);
        let message = format!("fmi2Instantiate: internal error (panic caught at the FMI boundary): {}", panic_text(&*payload));
        logger.log(fmi2Status_fmi2Fatal, &message);
        std::ptr::null_mut()
    })
}

pub unsafe fn free_instance(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: the component came from Box::into_raw in instantiate; the importer frees it once.
    let instance = unsafe { Box::from_raw(c as *mut Instance) };
    let logger = instance.logger.clone();
    logger.log(fmi2Status_fmi2OK, "fmi2FreeInstance");
    // A model whose destructor panics is still freed: unwinding drops the remaining fields.
    if let Err(payload) = catch_unwind(AssertUnwindSafe(|| drop(instance))) {
        let message = format!("fmi2FreeInstance: internal error (panic caught at the FMI boundary): {}", panic_text(&*payload));
        logger.log(fmi2Status_fmi2Fatal, &message);
    }
}

pub unsafe fn set_debug_logging(c: fmi2Component, on: fmi2Boolean, n: usize, categories: *const fmi2String) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SetDebugLogging", |i| {
            i.check_state("fmi2SetDebugLogging", allowed::NOT_FATAL)?;
            let pointers = input(categories, n, "categories")?;
            let mut names = Vec::with_capacity(n);
            for p in pointers {
                names.push(text(*p).ok_or((fmi2Status_fmi2Error, "a category name is NULL".to_string()))?);
            }
            i.logger.set_debug_logging(on != 0, &names).map_err(|m| (fmi2Status_fmi2Error, m))?;
            Ok(fmi2Status_fmi2OK)
        })
    }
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
    ($fn:ident, $ty:ty, $name:literal, $method:ident) => {
        pub unsafe fn $fn(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, values: *mut $ty) -> fmi2Status {
            unsafe {
                with_instance(c, $name, |i| {
                    let vr = input(vr, n, "vr")?;
                    let values = output(values, n, "value")?;
                    i.$method(vr, values)
                })
            }
        }
    };
}

macro_rules! setter {
    ($fn:ident, $ty:ty, $name:literal, $method:ident) => {
        pub unsafe fn $fn(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, values: *const $ty) -> fmi2Status {
            unsafe {
                with_instance(c, $name, |i| {
                    let vr = input(vr, n, "vr")?;
                    let values = input(values, n, "value")?;
                    i.$method(vr, values)
                })
            }
        }
    };
}

getter!(get_real, fmi2Real, "fmi2GetReal", get_reals);
getter!(get_integer, fmi2Integer, "fmi2GetInteger", get_integers);
getter!(get_boolean, fmi2Boolean, "fmi2GetBoolean", get_booleans);
setter!(set_real, fmi2Real, "fmi2SetReal", set_reals);
setter!(set_integer, fmi2Integer, "fmi2SetInteger", set_integers);
setter!(set_boolean, fmi2Boolean, "fmi2SetBoolean", set_booleans);

/// The model has no String variables: every value reference is unknown.
pub unsafe fn get_string(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, values: *mut fmi2String) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetString", |i| {
            i.check_state("fmi2GetString", allowed::GET)?;
            let vr = input(vr, n, "vr")?;
            output(values, n, "value")?;
            match vr.first() {
                Some(v) => Err((fmi2Status_fmi2Error, format!("unknown String value reference {v}: the model has no String variables"))),
                None => Ok(fmi2Status_fmi2OK),
            }
        })
    }
}

pub unsafe fn set_string(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, values: *const fmi2String) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2SetString", |i| {
            i.check_state("fmi2SetString", allowed::SET)?;
            let vr = input(vr, n, "vr")?;
            input(values, n, "value")?;
            match vr.first() {
                Some(v) => Err((fmi2Status_fmi2Error, format!("unknown String value reference {v}: the model has no String variables"))),
                None => Ok(fmi2Status_fmi2OK),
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
            Ok(fmi2Status_fmi2OK)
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

pub unsafe fn get_directional_derivative(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetDirectionalDerivative", |i| {
            i.check_state("fmi2GetDirectionalDerivative", allowed::GET)?;
            Err((fmi2Status_fmi2Error, "not provided (providesDirectionalDerivative = false)".into()))
        })
    }
}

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
            i.check_state("fmi2GetRealOutputDerivatives", allowed::OUTPUT_DERIVATIVES)?;
            Err((fmi2Status_fmi2Error, "not provided (maxOutputDerivativeOrder = 0)".into()))
        })
    }
}

pub unsafe fn do_step(c: fmi2Component, t: f64, h: f64, _no_prior_state: fmi2Boolean) -> fmi2Status {
    unsafe { with_instance(c, "fmi2DoStep", |i| i.do_step(t, h)) }
}

pub unsafe fn cancel_step(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2CancelStep", |i| {
            i.check_state("fmi2CancelStep", allowed::NONE)?;
            Ok(fmi2Status_fmi2OK)
        })
    }
}

fn no_async(kind: fmi2StatusKind) -> (fmi2Status, String) {
    (
        fmi2Status_fmi2Discard,
        format!("status kind {kind} is not available: this slave never runs asynchronously (fmi2Pending is never returned)"),
    )
}

pub unsafe fn get_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetStatus", |i| {
            i.check_state("fmi2GetStatus", allowed::STATUS)?;
            output(value, 1, "value")?;
            Err(no_async(kind))
        })
    }
}

pub unsafe fn get_real_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetRealStatus", |i| {
            i.check_state("fmi2GetRealStatus", allowed::STATUS)?;
            let out = output(value, 1, "value")?;
            if kind == fmi2StatusKind_fmi2LastSuccessfulTime {
                out[0] = i.last_successful_time();
                Ok(fmi2Status_fmi2OK)
            } else {
                Err(no_async(kind))
            }
        })
    }
}

pub unsafe fn get_integer_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetIntegerStatus", |i| {
            i.check_state("fmi2GetIntegerStatus", allowed::STATUS)?;
            output(value, 1, "value")?;
            Err(no_async(kind))
        })
    }
}

pub unsafe fn get_boolean_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetBooleanStatus", |i| {
            i.check_state("fmi2GetBooleanStatus", allowed::STATUS)?;
            let out = output(value, 1, "value")?;
            if kind == fmi2StatusKind_fmi2Terminated {
                // The slave never asks to end the simulation early.
                out[0] = fmi2False as fmi2Boolean;
                Ok(fmi2Status_fmi2OK)
            } else {
                Err(no_async(kind))
            }
        })
    }
}

pub unsafe fn get_string_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
    unsafe {
        with_instance(c, "fmi2GetStringStatus", |i| {
            i.check_state("fmi2GetStringStatus", allowed::STATUS)?;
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
            use $crate::ffi;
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
                _u: *const fmi2ValueReference,
                _nu: usize,
                _z: *const fmi2ValueReference,
                _nz: usize,
                _dv: *const fmi2Real,
                _dz: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::get_directional_derivative(c) }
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
        }
    };
}
