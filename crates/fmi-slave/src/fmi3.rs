// Each unsafe fn here is the body of the fmi3* function of its name: its safety contract is the FMI
// 3.0 standard's for that call (valid instance, arrays of the given lengths), stated there once; the
// argument lists are the C signatures.
#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

//! The C side of FMI 3.0 Co-Simulation and Model Exchange: the same [`Instance`] as FMI 2.0's,
//! driven through the fmi3* functions. [`export_fmi3!`](crate::export_fmi3) turns them into the binary's exported symbols,
//! all 75 of `fmi3Functions.h` (the standard asks for every one, and importers such as fmpy bind
//! them all at load): what a Co-Simulation FMU without event mode, clocks, intermediate update,
//! directional derivatives or structural parameters does not do is refused with fmi3Error and a
//! message naming the capability that is not declared.

use crate::boundary::{self, input, out, output, text};
use crate::instance::{Instance, IntegerAccess, Outcome, Sink, Status, FMI3, FMI3_ME};
use crate::slave::ModelFactory;
use fmi_sys::fmi3::*;
use std::ffi::c_char;
use std::path::PathBuf;

pub use crate::boundary::report_panics_through_the_logger;

/// Runs `body` on the instance ([`crate::boundary::with_instance`]) with FMI 3.0's status.
pub unsafe fn with_instance(c: fmi3Instance, function: &str, body: impl FnOnce(&mut Instance) -> Outcome) -> fmi3Status {
    unsafe { crate::boundary::with_instance(c, function, body) }.fmi3()
}

/// `resourcePath`: an absolute native path to `resources/`, with a trailing separator (FMI 3.0
/// §2.3.1). A folder that does not exist is no error (importers pass the path whether or not the
/// FMU has resources); one that is not absolute is.
fn resource_dir(path: &str) -> Result<PathBuf, String> {
    let dir = PathBuf::from(path);
    if dir.is_absolute() {
        Ok(dir)
    } else {
        Err(format!("resourcePath '{path}' is not an absolute path"))
    }
}

pub unsafe fn instantiate_co_simulation(
    registry: &[ModelFactory],
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required_intermediate: *const fmi3ValueReference,
    n_required_intermediate: usize,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let name = unsafe { text(instance_name) }.unwrap_or_default();
    // Early return needs nothing of the FMU when it never returns early, so it is no refusal.
    let precondition = if name.is_empty() {
        Err("instanceName must be a non-empty string".to_string())
    } else if event_mode_used {
        Err("eventModeUsed = true, but the FMU has no event mode (hasEventMode = false)".to_string())
    } else if n_required_intermediate > 0 {
        Err(format!(
            "{n_required_intermediate} requiredIntermediateVariables, but the FMU provides no intermediate update (providesIntermediateUpdate = false)"
        ))
    } else {
        Ok(())
    };
    boundary::instantiate(boundary::Request {
        api: &FMI3,
        registry,
        sink: Sink::Fmi3 { callback: log_message, environment },
        name,
        precondition,
        token: unsafe { text(token) },
        resources: unsafe { text(resource_path) }.map(|path| resource_dir(&path)),
        logging_on,
    })
}

pub unsafe fn instantiate_model_exchange(
    registry: &[ModelFactory],
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let name = unsafe { text(instance_name) }.unwrap_or_default();
    let precondition = if name.is_empty() { Err("instanceName must be a non-empty string".to_string()) } else { Ok(()) };
    // Whether the model offers Model Exchange is the model's to say, once it is created.
    boundary::instantiate(boundary::Request {
        api: &FMI3_ME,
        registry,
        sink: Sink::Fmi3 { callback: log_message, environment },
        name,
        precondition,
        token: unsafe { text(token) },
        resources: unsafe { text(resource_path) }.map(|path| resource_dir(&path)),
        logging_on,
    })
}

/// fmi3InstantiateScheduledExecution: an interface the FMU does not implement. NULL, with the
/// reason logged.
pub unsafe fn instantiate_other(
    function: &str,
    instance_name: fmi3String,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let name = unsafe { text(instance_name) }.unwrap_or_default();
    let logger = crate::instance::Logger::new(Sink::Fmi3 { callback: log_message, environment }, &name, &[], true);
    logger.log(Status::Error, &format!("{function}: Scheduled Execution is not implemented (the FMU's interfaces are Co-Simulation and, where its model offers it, Model Exchange)"));
    std::ptr::null_mut()
}

pub unsafe fn free_instance(c: fmi3Instance) {
    unsafe { boundary::free_instance(c) }
}

pub unsafe fn set_debug_logging(c: fmi3Instance, on: fmi3Boolean, n: usize, categories: *const fmi3String) -> fmi3Status {
    unsafe { boundary::set_debug_logging(c, on, n, categories) }.fmi3()
}

pub unsafe fn enter_initialization_mode(
    c: fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: f64,
    start: f64,
    stop_defined: fmi3Boolean,
    stop: f64,
) -> fmi3Status {
    unsafe {
        with_instance(c, "fmi3EnterInitializationMode", |i| {
            i.begin_initialization(tolerance_defined.then_some(tolerance), start, stop_defined.then_some(stop))
        })
    }
}

pub unsafe fn exit_initialization_mode(c: fmi3Instance) -> fmi3Status {
    unsafe { with_instance(c, "fmi3ExitInitializationMode", |i| i.exit_initialization_mode()) }
}

pub unsafe fn terminate(c: fmi3Instance) -> fmi3Status {
    unsafe { with_instance(c, "fmi3Terminate", |i| i.terminate()) }
}

pub unsafe fn reset(c: fmi3Instance) -> fmi3Status {
    unsafe { with_instance(c, "fmi3Reset", |i| i.reset()) }
}

/// The value array of a call on scalars: as many values as value references (FMI 3.0 counts both
/// because arrays have several values per reference; these models have none).
fn scalar_count(n_vr: usize, n_values: usize) -> Result<(), (Status, String)> {
    if n_values == n_vr {
        Ok(())
    } else {
        Err((Status::Error, format!("nValues = {n_values} for {n_vr} value references: every variable of the model is a scalar")))
    }
}

macro_rules! getter {
    ($fn:ident, $ty:ty, $name:literal, |$i:ident, $f:ident, $vr:ident, $v:ident| $call:expr) => {
        pub unsafe fn $fn(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, values: *mut $ty, n_values: usize) -> fmi3Status {
            unsafe {
                with_instance(c, $name, |$i| {
                    scalar_count(n, n_values)?;
                    let $vr = input(vr, n, "valueReferences")?;
                    let $v = output(values, n, "values")?;
                    let $f = $name;
                    $call
                })
            }
        }
    };
}

macro_rules! setter {
    ($fn:ident, $ty:ty, $name:literal, |$i:ident, $f:ident, $vr:ident, $v:ident| $call:expr) => {
        pub unsafe fn $fn(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, values: *const $ty, n_values: usize) -> fmi3Status {
            unsafe {
                with_instance(c, $name, |$i| {
                    scalar_count(n, n_values)?;
                    let $vr = input(vr, n, "valueReferences")?;
                    let $v = input(values, n, "values")?;
                    let $f = $name;
                    $call
                })
            }
        }
    };
}

getter!(get_float64, fmi3Float64, "fmi3GetFloat64", |i, f, vr, v| i.get_reals(f, vr, v));
getter!(get_int32, fmi3Int32, "fmi3GetInt32", |i, f, vr, v| i.get_integers(f, IntegerAccess::Int32, vr, v));
getter!(get_int64, fmi3Int64, "fmi3GetInt64", |i, f, vr, v| i.get_integers(f, IntegerAccess::Enumeration, vr, v));
getter!(get_boolean, fmi3Boolean, "fmi3GetBoolean", |i, f, vr, v| i.get_booleans(f, vr, v));
setter!(set_float64, fmi3Float64, "fmi3SetFloat64", |i, f, vr, v| i.set_reals(f, vr, v));
setter!(set_int32, fmi3Int32, "fmi3SetInt32", |i, f, vr, v| i.set_integers(f, IntegerAccess::Int32, vr, v));
setter!(set_int64, fmi3Int64, "fmi3SetInt64", |i, f, vr, v| i.set_integers(f, IntegerAccess::Enumeration, vr, v));
setter!(set_boolean, fmi3Boolean, "fmi3SetBoolean", |i, f, vr, v| i.set_booleans(f, vr, v));

/// Whether a call reads or writes values: it decides the states the call is allowed in.
#[derive(Debug, Clone, Copy)]
pub enum Access {
    Get,
    Set,
}

/// Reads and writes of a type the models never declare (Float32, Int8 … UInt64 but Int64, String,
/// Binary): allowed where reads (or writes) are, an error for any value reference.
pub unsafe fn no_values(
    c: fmi3Instance,
    function: &'static str,
    type_name: &str,
    access: Access,
    vr: *const fmi3ValueReference,
    n: usize,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        with_instance(c, function, |i| {
            scalar_count(n, n_values)?;
            let vr = input(vr, n, "valueReferences")?;
            let allowed = match access {
                Access::Get => i.api.allowed.get,
                Access::Set => i.api.allowed.set,
            };
            i.no_variables_of(function, type_name, allowed, vr)
        })
    }
}

pub unsafe fn get_fmu_state(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    unsafe {
        with_instance(c, "fmi3GetFMUState", |i| {
            let slot = output(state, 1, "FMUState")?;
            i.get_fmu_state(&mut slot[0])
        })
    }
}

pub unsafe fn set_fmu_state(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    unsafe { with_instance(c, "fmi3SetFMUState", |i| i.set_fmu_state(state)) }
}

pub unsafe fn free_fmu_state(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    unsafe {
        with_instance(c, "fmi3FreeFMUState", |i| {
            let slot = output(state, 1, "FMUState")?;
            i.free_fmu_state(&mut slot[0])
        })
    }
}

pub unsafe fn serialized_fmu_state_size(c: fmi3Instance, state: fmi3FMUState, size: *mut usize) -> fmi3Status {
    unsafe {
        with_instance(c, "fmi3SerializedFMUStateSize", |i| {
            let out = output(size, 1, "size")?;
            out[0] = i.serialized_size(state)?;
            Ok(Status::Ok)
        })
    }
}

pub unsafe fn serialize_fmu_state(c: fmi3Instance, state: fmi3FMUState, buffer: *mut fmi3Byte, size: usize) -> fmi3Status {
    unsafe {
        with_instance(c, "fmi3SerializeFMUState", |i| {
            let out = output(buffer, size, "serializedState")?;
            i.serialize(state, out)
        })
    }
}

pub unsafe fn deserialize_fmu_state(c: fmi3Instance, buffer: *const fmi3Byte, size: usize, state: *mut fmi3FMUState) -> fmi3Status {
    unsafe {
        with_instance(c, "fmi3DeserializeFMUState", |i| {
            let bytes = input(buffer, size, "serializedState")?;
            let slot = output(state, 1, "FMUState")?;
            i.deserialize(bytes, &mut slot[0])
        })
    }
}

pub unsafe fn get_output_derivatives(c: fmi3Instance) -> fmi3Status {
    unsafe {
        with_instance(c, "fmi3GetOutputDerivatives", |i| {
            i.check_state("fmi3GetOutputDerivatives", i.api.allowed.output_derivatives)?;
            Err((Status::Error, "not provided (maxOutputDerivativeOrder = 0)".into()))
        })
    }
}

pub unsafe fn do_step(
    c: fmi3Instance,
    t: f64,
    h: f64,
    _no_set_fmu_state_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    unsafe {
        with_instance(c, "fmi3DoStep", |i| {
            let event = out(event_handling_needed, "eventHandlingNeeded")?;
            let terminate = out(terminate_simulation, "terminateSimulation")?;
            let early = out(early_return, "earlyReturn")?;
            let last = out(last_successful_time, "lastSuccessfulTime")?;
            let outcome = i.do_step(t, h);
            // No events, no early return; the instance's time is where the step ended, or where it
            // still stands after a discarded or refused one.
            for flag in [event, terminate, early] {
                flag.write(false);
            }
            last.write(i.time());
            outcome
        })
    }
}

/// A function of a capability the FMU does not declare: fmi3Error, and the reason logged.
pub unsafe fn unsupported(c: fmi3Instance, function: &'static str, why: &'static str) -> fmi3Status {
    unsafe { with_instance(c, function, |_| Err((Status::Error, format!("not provided: {why}")))) }
}

// Model Exchange. A Co-Simulation instance (no event mode) refuses these calls as before, naming
// what it does not declare.

/// Runs `body` on a Model Exchange instance; a Co-Simulation one refuses with `cs_why`.
unsafe fn with_exchange(
    c: fmi3Instance,
    function: &'static str,
    cs_why: &'static str,
    body: impl FnOnce(&mut Instance) -> Outcome,
) -> fmi3Status {
    unsafe {
        with_instance(c, function, |i| match i.api.model_exchange {
            true => body(i),
            false => Err((Status::Error, format!("not provided: {cs_why}"))),
        })
    }
}

const CS_ONLY: &str = "the FMU implements Co-Simulation only";

pub unsafe fn enter_event_mode(c: fmi3Instance) -> fmi3Status {
    const NAME: &str = "fmi3EnterEventMode";
    unsafe { with_exchange(c, NAME, "the FMU has no event mode (hasEventMode = false)", |i| i.enter_event_mode(NAME)) }
}

pub unsafe fn update_discrete_states(
    c: fmi3Instance,
    need_update: *mut fmi3Boolean,
    terminate: *mut fmi3Boolean,
    nominals_changed: *mut fmi3Boolean,
    values_changed: *mut fmi3Boolean,
    next_defined: *mut fmi3Boolean,
    next: *mut fmi3Float64,
) -> fmi3Status {
    const NAME: &str = "fmi3UpdateDiscreteStates";
    unsafe {
        with_exchange(c, NAME, "the FMU has no event mode (hasEventMode = false)", |i| {
            let flags = [
                out(need_update, "discreteStatesNeedUpdate")?,
                out(terminate, "terminateSimulation")?,
                out(nominals_changed, "nominalsOfContinuousStatesChanged")?,
                out(values_changed, "valuesOfContinuousStatesChanged")?,
                out(next_defined, "nextEventTimeDefined")?,
            ];
            let next = out(next, "nextEventTime")?;
            let u = i.update_discrete_states(NAME)?;
            let values = [
                false,
                u.terminate_simulation,
                u.nominals_of_continuous_states_changed,
                u.values_of_continuous_states_changed,
                u.next_time_event_s.is_some(),
            ];
            for (flag, value) in flags.iter().zip(values) {
                flag.write(value);
            }
            next.write(u.next_time_event_s.unwrap_or(0.0));
            Ok(Status::Ok)
        })
    }
}

pub unsafe fn enter_continuous_time_mode(c: fmi3Instance) -> fmi3Status {
    const NAME: &str = "fmi3EnterContinuousTimeMode";
    unsafe { with_exchange(c, NAME, CS_ONLY, |i| i.enter_continuous_time_mode(NAME)) }
}

pub unsafe fn completed_integrator_step(
    c: fmi3Instance,
    _no_prior: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate: *mut fmi3Boolean,
) -> fmi3Status {
    const NAME: &str = "fmi3CompletedIntegratorStep";
    unsafe {
        with_exchange(c, NAME, CS_ONLY, |i| {
            let (enter, stop) = (out(enter_event_mode, "enterEventMode")?, out(terminate, "terminateSimulation")?);
            let (e, t) = i.completed_integrator_step(NAME)?;
            enter.write(e);
            stop.write(t);
            Ok(Status::Ok)
        })
    }
}

pub unsafe fn set_time(c: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    const NAME: &str = "fmi3SetTime";
    unsafe { with_exchange(c, NAME, CS_ONLY, |i| i.set_time(NAME, time)) }
}

pub unsafe fn set_continuous_states(c: fmi3Instance, x: *const fmi3Float64, n: usize) -> fmi3Status {
    const NAME: &str = "fmi3SetContinuousStates";
    unsafe { with_exchange(c, NAME, CS_ONLY, |i| i.set_continuous_states(NAME, input(x, n, "continuousStates")?)) }
}

#[allow(clippy::too_many_arguments)] // fmi3GetDirectionalDerivative's own
pub unsafe fn get_directional_derivative(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    const NAME: &str = "fmi3GetDirectionalDerivative";
    unsafe {
        with_exchange(c, NAME, "providesDirectionalDerivatives = false", |i| {
            let (unknowns, knowns) = (input(unknowns, n_unknowns, "unknowns")?, input(knowns, n_knowns, "knowns")?);
            let (seed, sensitivity) = (input(seed, n_seed, "seed")?, output(sensitivity, n_sensitivity, "sensitivity")?);
            i.get_directional_derivative(NAME, unknowns, knowns, seed, sensitivity)
        })
    }
}

pub unsafe fn get_continuous_state_derivatives(c: fmi3Instance, dx: *mut fmi3Float64, n: usize) -> fmi3Status {
    const NAME: &str = "fmi3GetContinuousStateDerivatives";
    unsafe { with_exchange(c, NAME, CS_ONLY, |i| i.get_derivatives(NAME, output(dx, n, "derivatives")?)) }
}

pub unsafe fn get_event_indicators(c: fmi3Instance, z: *mut fmi3Float64, n: usize) -> fmi3Status {
    const NAME: &str = "fmi3GetEventIndicators";
    unsafe { with_exchange(c, NAME, CS_ONLY, |i| i.get_event_indicators(NAME, output(z, n, "eventIndicators")?)) }
}

pub unsafe fn get_continuous_states(c: fmi3Instance, x: *mut fmi3Float64, n: usize) -> fmi3Status {
    const NAME: &str = "fmi3GetContinuousStates";
    unsafe { with_exchange(c, NAME, CS_ONLY, |i| i.get_continuous_states(NAME, output(x, n, "continuousStates")?)) }
}

pub unsafe fn get_nominals_of_continuous_states(c: fmi3Instance, nominals: *mut fmi3Float64, n: usize) -> fmi3Status {
    const NAME: &str = "fmi3GetNominalsOfContinuousStates";
    unsafe { with_exchange(c, NAME, CS_ONLY, |i| i.get_nominals(NAME, output(nominals, n, "nominals")?)) }
}

/// The models hosted here have no state events.
pub unsafe fn get_number_of_event_indicators(c: fmi3Instance, n: *mut usize) -> fmi3Status {
    const NAME: &str = "fmi3GetNumberOfEventIndicators";
    unsafe {
        with_exchange(c, NAME, CS_ONLY, |i| {
            let out = output(n, 1, "nEventIndicators")?;
            i.continuous_state_count(NAME)?;
            out[0] = 0;
            Ok(Status::Ok)
        })
    }
}

pub unsafe fn get_number_of_continuous_states(c: fmi3Instance, n: *mut usize) -> fmi3Status {
    const NAME: &str = "fmi3GetNumberOfContinuousStates";
    unsafe {
        with_exchange(c, NAME, CS_ONLY, |i| {
            let out = output(n, 1, "nContinuousStates")?;
            out[0] = i.continuous_state_count(NAME)?;
            Ok(Status::Ok)
        })
    }
}

pub fn version() -> *const c_char {
    fmi3Version.as_ptr() as *const c_char
}

// The pieces of `export_fmi3!`, at the top level because a macro defined inside another cannot
// repeat its own arguments. They expand inside the exports module, which imports the fmi3 types.

/// Exports `$name` with the body given, checked against the standard's `$ty`.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_export {
    ($name:ident, $ty:ident, ($($arg:ident: $argty:ty),*) -> $ret:ty $body:block) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name($($arg: $argty),*) -> $ret $body
        const _: $ty = Some($name);
    };
}

/// Exports a function of a capability the FMU does not declare.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_export_unsupported {
    ($name:ident, $ty:ident, $why:literal, ($($arg:ident: $argty:ty),*)) => {
        $crate::fmi3_export!($name, $ty, (instance: fmi3Instance $(, $arg: $argty)*) -> fmi3Status {
            $(let _ = $arg;)*
            unsafe { $crate::fmi3::unsupported(instance, stringify!($name), $why) }
        });
    };
}

/// Exports the read and the write of a type no model declares.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_export_no_values {
    ($get:ident, $get_ty:ident, $set:ident, $set_ty:ident, $t:ty, $type_name:literal) => {
        $crate::fmi3_export!($get, $get_ty, (instance: fmi3Instance, vr: *const fmi3ValueReference, n: usize, _values: *mut $t, n_values: usize) -> fmi3Status {
            unsafe { $crate::fmi3::no_values(instance, stringify!($get), $type_name, $crate::fmi3::Access::Get, vr, n, n_values) }
        });
        $crate::fmi3_export!($set, $set_ty, (instance: fmi3Instance, vr: *const fmi3ValueReference, n: usize, _values: *const $t, n_values: usize) -> fmi3Status {
            unsafe { $crate::fmi3::no_values(instance, stringify!($set), $type_name, $crate::fmi3::Access::Set, vr, n, n_values) }
        });
    };
}

/// Exports a read or write of a type the models declare.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_export_values {
    ($name:ident, $ty:ident, $inner:ident, $ptr:ty) => {
        $crate::fmi3_export!($name, $ty, (instance: fmi3Instance, vr: *const fmi3ValueReference, n: usize, values: $ptr, n_values: usize) -> fmi3Status {
            unsafe { $crate::fmi3::$inner(instance, vr, n, values, n_values) }
        });
    };
}

/// Defines every exported fmi3* function of a Co-Simulation binary, hosting the models of
/// `$registry` (an expression of type `&'static [ModelFactory]`). Each definition is checked
/// against the standard's function type from the headers (`fmi3*TYPE`), so a signature that drifts
/// does not compile.
#[macro_export]
macro_rules! export_fmi3 {
    ($registry:expr) => {
        mod fmi3_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
            use super::*;
            use $crate::fmi3 as ffi;
            use $crate::fmi_sys::fmi3::*;

            #[no_mangle]
            pub extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
                ffi::version()
            }
            const _: fmi3GetVersionTYPE = Some(fmi3GetVersion);

            $crate::fmi3_export!(fmi3SetDebugLogging, fmi3SetDebugLoggingTYPE, (instance: fmi3Instance, on: fmi3Boolean, n: usize, categories: *const fmi3String) -> fmi3Status {
                unsafe { ffi::set_debug_logging(instance, on, n, categories) }
            });
            $crate::fmi3_export!(fmi3InstantiateCoSimulation, fmi3InstantiateCoSimulationTYPE, (
                name: fmi3String,
                token: fmi3String,
                resources: fmi3String,
                visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                event_mode_used: fmi3Boolean,
                early_return_allowed: fmi3Boolean,
                required: *const fmi3ValueReference,
                n_required: usize,
                environment: fmi3InstanceEnvironment,
                log_message: fmi3LogMessageCallback,
                intermediate_update: fmi3IntermediateUpdateCallback
            ) -> fmi3Instance {
                ffi::report_panics_through_the_logger();
                unsafe {
                    ffi::instantiate_co_simulation(
                        $registry, name, token, resources, visible, logging_on, event_mode_used, early_return_allowed,
                        required, n_required, environment, log_message, intermediate_update,
                    )
                }
            });
            $crate::fmi3_export!(fmi3InstantiateModelExchange, fmi3InstantiateModelExchangeTYPE, (
                name: fmi3String,
                token: fmi3String,
                resources: fmi3String,
                _visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                environment: fmi3InstanceEnvironment,
                log_message: fmi3LogMessageCallback
            ) -> fmi3Instance {
                ffi::report_panics_through_the_logger();
                unsafe { ffi::instantiate_model_exchange($registry, name, token, resources, logging_on, environment, log_message) }
            });
            $crate::fmi3_export!(fmi3InstantiateScheduledExecution, fmi3InstantiateScheduledExecutionTYPE, (
                name: fmi3String,
                _token: fmi3String,
                _resources: fmi3String,
                _visible: fmi3Boolean,
                _logging_on: fmi3Boolean,
                environment: fmi3InstanceEnvironment,
                log_message: fmi3LogMessageCallback,
                _clock_update: fmi3ClockUpdateCallback,
                _lock: fmi3LockPreemptionCallback,
                _unlock: fmi3UnlockPreemptionCallback
            ) -> fmi3Instance {
                unsafe { ffi::instantiate_other("fmi3InstantiateScheduledExecution", name, environment, log_message) }
            });
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
                unsafe { ffi::free_instance(instance) }
            }
            const _: fmi3FreeInstanceTYPE = Some(fmi3FreeInstance);
            $crate::fmi3_export!(fmi3EnterInitializationMode, fmi3EnterInitializationModeTYPE, (
                instance: fmi3Instance,
                tolerance_defined: fmi3Boolean,
                tolerance: fmi3Float64,
                start: fmi3Float64,
                stop_defined: fmi3Boolean,
                stop: fmi3Float64
            ) -> fmi3Status {
                unsafe { ffi::enter_initialization_mode(instance, tolerance_defined, tolerance, start, stop_defined, stop) }
            });
            $crate::fmi3_export!(fmi3ExitInitializationMode, fmi3ExitInitializationModeTYPE, (instance: fmi3Instance) -> fmi3Status {
                unsafe { ffi::exit_initialization_mode(instance) }
            });
            $crate::fmi3_export!(fmi3Terminate, fmi3TerminateTYPE, (instance: fmi3Instance) -> fmi3Status {
                unsafe { ffi::terminate(instance) }
            });
            $crate::fmi3_export!(fmi3Reset, fmi3ResetTYPE, (instance: fmi3Instance) -> fmi3Status {
                unsafe { ffi::reset(instance) }
            });
            $crate::fmi3_export!(fmi3EnterEventMode, fmi3EnterEventModeTYPE, (instance: fmi3Instance) -> fmi3Status {
                unsafe { ffi::enter_event_mode(instance) }
            });

            $crate::fmi3_export_values!(fmi3GetFloat64, fmi3GetFloat64TYPE, get_float64, *mut fmi3Float64);
            $crate::fmi3_export_values!(fmi3SetFloat64, fmi3SetFloat64TYPE, set_float64, *const fmi3Float64);
            $crate::fmi3_export_values!(fmi3GetInt32, fmi3GetInt32TYPE, get_int32, *mut fmi3Int32);
            $crate::fmi3_export_values!(fmi3SetInt32, fmi3SetInt32TYPE, set_int32, *const fmi3Int32);
            $crate::fmi3_export_values!(fmi3GetInt64, fmi3GetInt64TYPE, get_int64, *mut fmi3Int64);
            $crate::fmi3_export_values!(fmi3SetInt64, fmi3SetInt64TYPE, set_int64, *const fmi3Int64);
            $crate::fmi3_export_values!(fmi3GetBoolean, fmi3GetBooleanTYPE, get_boolean, *mut fmi3Boolean);
            $crate::fmi3_export_values!(fmi3SetBoolean, fmi3SetBooleanTYPE, set_boolean, *const fmi3Boolean);
            $crate::fmi3_export_no_values!(fmi3GetFloat32, fmi3GetFloat32TYPE, fmi3SetFloat32, fmi3SetFloat32TYPE, fmi3Float32, "Float32");
            $crate::fmi3_export_no_values!(fmi3GetInt8, fmi3GetInt8TYPE, fmi3SetInt8, fmi3SetInt8TYPE, fmi3Int8, "Int8");
            $crate::fmi3_export_no_values!(fmi3GetUInt8, fmi3GetUInt8TYPE, fmi3SetUInt8, fmi3SetUInt8TYPE, fmi3UInt8, "UInt8");
            $crate::fmi3_export_no_values!(fmi3GetInt16, fmi3GetInt16TYPE, fmi3SetInt16, fmi3SetInt16TYPE, fmi3Int16, "Int16");
            $crate::fmi3_export_no_values!(fmi3GetUInt16, fmi3GetUInt16TYPE, fmi3SetUInt16, fmi3SetUInt16TYPE, fmi3UInt16, "UInt16");
            $crate::fmi3_export_no_values!(fmi3GetUInt32, fmi3GetUInt32TYPE, fmi3SetUInt32, fmi3SetUInt32TYPE, fmi3UInt32, "UInt32");
            $crate::fmi3_export_no_values!(fmi3GetUInt64, fmi3GetUInt64TYPE, fmi3SetUInt64, fmi3SetUInt64TYPE, fmi3UInt64, "UInt64");
            $crate::fmi3_export_no_values!(fmi3GetString, fmi3GetStringTYPE, fmi3SetString, fmi3SetStringTYPE, fmi3String, "String");
            $crate::fmi3_export!(fmi3GetBinary, fmi3GetBinaryTYPE, (instance: fmi3Instance, vr: *const fmi3ValueReference, n: usize, _sizes: *mut usize, _values: *mut fmi3Binary, n_values: usize) -> fmi3Status {
                unsafe { ffi::no_values(instance, "fmi3GetBinary", "Binary", ffi::Access::Get, vr, n, n_values) }
            });
            $crate::fmi3_export!(fmi3SetBinary, fmi3SetBinaryTYPE, (instance: fmi3Instance, vr: *const fmi3ValueReference, n: usize, _sizes: *const usize, _values: *const fmi3Binary, n_values: usize) -> fmi3Status {
                unsafe { ffi::no_values(instance, "fmi3SetBinary", "Binary", ffi::Access::Set, vr, n, n_values) }
            });
            // Clocks are read and set in Event Mode only, which the FMU does not have.
            $crate::fmi3_export_unsupported!(fmi3GetClock, fmi3GetClockTYPE, "the model has no clocks (and no event mode)",
                (vr: *const fmi3ValueReference, n: usize, values: *mut fmi3Clock));
            $crate::fmi3_export_unsupported!(fmi3SetClock, fmi3SetClockTYPE, "the model has no clocks (and no event mode)",
                (vr: *const fmi3ValueReference, n: usize, values: *const fmi3Clock));

            $crate::fmi3_export_unsupported!(fmi3GetNumberOfVariableDependencies, fmi3GetNumberOfVariableDependenciesTYPE,
                "the dependencies are those of modelDescription.xml (providesPerElementDependencies = false)",
                (vr: fmi3ValueReference, n: *mut usize));
            $crate::fmi3_export_unsupported!(fmi3GetVariableDependencies, fmi3GetVariableDependenciesTYPE,
                "the dependencies are those of modelDescription.xml (providesPerElementDependencies = false)",
                (dependent: fmi3ValueReference, element: *mut usize, independents: *mut fmi3ValueReference,
                 elements: *mut usize, kinds: *mut fmi3DependencyKind, n: usize));

            $crate::fmi3_export!(fmi3GetFMUState, fmi3GetFMUStateTYPE, (instance: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
                unsafe { ffi::get_fmu_state(instance, state) }
            });
            $crate::fmi3_export!(fmi3SetFMUState, fmi3SetFMUStateTYPE, (instance: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
                unsafe { ffi::set_fmu_state(instance, state) }
            });
            $crate::fmi3_export!(fmi3FreeFMUState, fmi3FreeFMUStateTYPE, (instance: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
                unsafe { ffi::free_fmu_state(instance, state) }
            });
            $crate::fmi3_export!(fmi3SerializedFMUStateSize, fmi3SerializedFMUStateSizeTYPE, (instance: fmi3Instance, state: fmi3FMUState, size: *mut usize) -> fmi3Status {
                unsafe { ffi::serialized_fmu_state_size(instance, state, size) }
            });
            $crate::fmi3_export!(fmi3SerializeFMUState, fmi3SerializeFMUStateTYPE, (instance: fmi3Instance, state: fmi3FMUState, buffer: *mut fmi3Byte, size: usize) -> fmi3Status {
                unsafe { ffi::serialize_fmu_state(instance, state, buffer, size) }
            });
            $crate::fmi3_export!(fmi3DeserializeFMUState, fmi3DeserializeFMUStateTYPE, (instance: fmi3Instance, buffer: *const fmi3Byte, size: usize, state: *mut fmi3FMUState) -> fmi3Status {
                unsafe { ffi::deserialize_fmu_state(instance, buffer, size, state) }
            });

            $crate::fmi3_export!(fmi3GetDirectionalDerivative, fmi3GetDirectionalDerivativeTYPE,
                (instance: fmi3Instance, unknowns: *const fmi3ValueReference, n_unknowns: usize, knowns: *const fmi3ValueReference,
                 n_knowns: usize, seed: *const fmi3Float64, n_seed: usize, sensitivity: *mut fmi3Float64, n_sensitivity: usize) -> fmi3Status {
                unsafe { ffi::get_directional_derivative(instance, unknowns, n_unknowns, knowns, n_knowns, seed, n_seed, sensitivity, n_sensitivity) }
            });
            $crate::fmi3_export_unsupported!(fmi3GetAdjointDerivative, fmi3GetAdjointDerivativeTYPE, "providesAdjointDerivatives = false",
                (unknowns: *const fmi3ValueReference, n_unknowns: usize, knowns: *const fmi3ValueReference, n_knowns: usize,
                 seed: *const fmi3Float64, n_seed: usize, sensitivity: *mut fmi3Float64, n_sensitivity: usize));
            $crate::fmi3_export_unsupported!(fmi3EnterConfigurationMode, fmi3EnterConfigurationModeTYPE, "the model has no structural parameters", ());
            $crate::fmi3_export_unsupported!(fmi3ExitConfigurationMode, fmi3ExitConfigurationModeTYPE, "the model has no structural parameters", ());

            $crate::fmi3_export_unsupported!(fmi3GetIntervalDecimal, fmi3GetIntervalDecimalTYPE, "the model has no clocks",
                (vr: *const fmi3ValueReference, n: usize, intervals: *mut fmi3Float64, qualifiers: *mut fmi3IntervalQualifier));
            $crate::fmi3_export_unsupported!(fmi3GetIntervalFraction, fmi3GetIntervalFractionTYPE, "the model has no clocks",
                (vr: *const fmi3ValueReference, n: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64, qualifiers: *mut fmi3IntervalQualifier));
            $crate::fmi3_export_unsupported!(fmi3GetShiftDecimal, fmi3GetShiftDecimalTYPE, "the model has no clocks",
                (vr: *const fmi3ValueReference, n: usize, shifts: *mut fmi3Float64));
            $crate::fmi3_export_unsupported!(fmi3GetShiftFraction, fmi3GetShiftFractionTYPE, "the model has no clocks",
                (vr: *const fmi3ValueReference, n: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64));
            $crate::fmi3_export_unsupported!(fmi3SetIntervalDecimal, fmi3SetIntervalDecimalTYPE, "the model has no clocks",
                (vr: *const fmi3ValueReference, n: usize, intervals: *const fmi3Float64));
            $crate::fmi3_export_unsupported!(fmi3SetIntervalFraction, fmi3SetIntervalFractionTYPE, "the model has no clocks",
                (vr: *const fmi3ValueReference, n: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64));
            $crate::fmi3_export_unsupported!(fmi3SetShiftDecimal, fmi3SetShiftDecimalTYPE, "the model has no clocks",
                (vr: *const fmi3ValueReference, n: usize, shifts: *const fmi3Float64));
            $crate::fmi3_export_unsupported!(fmi3SetShiftFraction, fmi3SetShiftFractionTYPE, "the model has no clocks",
                (vr: *const fmi3ValueReference, n: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64));
            $crate::fmi3_export_unsupported!(fmi3EvaluateDiscreteStates, fmi3EvaluateDiscreteStatesTYPE, "providesEvaluateDiscreteStates = false", ());
            $crate::fmi3_export!(fmi3UpdateDiscreteStates, fmi3UpdateDiscreteStatesTYPE, (instance: fmi3Instance,
                need_update: *mut fmi3Boolean, terminate: *mut fmi3Boolean, nominals_changed: *mut fmi3Boolean,
                values_changed: *mut fmi3Boolean, next_defined: *mut fmi3Boolean, next: *mut fmi3Float64) -> fmi3Status {
                unsafe { ffi::update_discrete_states(instance, need_update, terminate, nominals_changed, values_changed, next_defined, next) }
            });

            $crate::fmi3_export!(fmi3EnterContinuousTimeMode, fmi3EnterContinuousTimeModeTYPE, (instance: fmi3Instance) -> fmi3Status {
                unsafe { ffi::enter_continuous_time_mode(instance) }
            });
            $crate::fmi3_export!(fmi3CompletedIntegratorStep, fmi3CompletedIntegratorStepTYPE, (instance: fmi3Instance,
                no_prior: fmi3Boolean, enter_event_mode: *mut fmi3Boolean, terminate: *mut fmi3Boolean) -> fmi3Status {
                unsafe { ffi::completed_integrator_step(instance, no_prior, enter_event_mode, terminate) }
            });
            $crate::fmi3_export!(fmi3SetTime, fmi3SetTimeTYPE, (instance: fmi3Instance, time: fmi3Float64) -> fmi3Status {
                unsafe { ffi::set_time(instance, time) }
            });
            $crate::fmi3_export!(fmi3SetContinuousStates, fmi3SetContinuousStatesTYPE, (instance: fmi3Instance, x: *const fmi3Float64, n: usize) -> fmi3Status {
                unsafe { ffi::set_continuous_states(instance, x, n) }
            });
            $crate::fmi3_export!(fmi3GetContinuousStateDerivatives, fmi3GetContinuousStateDerivativesTYPE, (instance: fmi3Instance, dx: *mut fmi3Float64, n: usize) -> fmi3Status {
                unsafe { ffi::get_continuous_state_derivatives(instance, dx, n) }
            });
            $crate::fmi3_export!(fmi3GetEventIndicators, fmi3GetEventIndicatorsTYPE, (instance: fmi3Instance, z: *mut fmi3Float64, n: usize) -> fmi3Status {
                unsafe { ffi::get_event_indicators(instance, z, n) }
            });
            $crate::fmi3_export!(fmi3GetContinuousStates, fmi3GetContinuousStatesTYPE, (instance: fmi3Instance, x: *mut fmi3Float64, n: usize) -> fmi3Status {
                unsafe { ffi::get_continuous_states(instance, x, n) }
            });
            $crate::fmi3_export!(fmi3GetNominalsOfContinuousStates, fmi3GetNominalsOfContinuousStatesTYPE, (instance: fmi3Instance, nominals: *mut fmi3Float64, n: usize) -> fmi3Status {
                unsafe { ffi::get_nominals_of_continuous_states(instance, nominals, n) }
            });
            $crate::fmi3_export!(fmi3GetNumberOfEventIndicators, fmi3GetNumberOfEventIndicatorsTYPE, (instance: fmi3Instance, n: *mut usize) -> fmi3Status {
                unsafe { ffi::get_number_of_event_indicators(instance, n) }
            });
            $crate::fmi3_export!(fmi3GetNumberOfContinuousStates, fmi3GetNumberOfContinuousStatesTYPE, (instance: fmi3Instance, n: *mut usize) -> fmi3Status {
                unsafe { ffi::get_number_of_continuous_states(instance, n) }
            });

            $crate::fmi3_export_unsupported!(fmi3EnterStepMode, fmi3EnterStepModeTYPE, "the FMU has no event mode to leave (hasEventMode = false)", ());
            $crate::fmi3_export!(fmi3GetOutputDerivatives, fmi3GetOutputDerivativesTYPE, (
                instance: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _orders: *const fmi3Int32,
                _values: *mut fmi3Float64,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::get_output_derivatives(instance) }
            });
            $crate::fmi3_export!(fmi3DoStep, fmi3DoStepTYPE, (
                instance: fmi3Instance,
                t: fmi3Float64,
                h: fmi3Float64,
                no_prior: fmi3Boolean,
                event: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean,
                early: *mut fmi3Boolean,
                last: *mut fmi3Float64
            ) -> fmi3Status {
                unsafe { ffi::do_step(instance, t, h, no_prior, event, terminate, early, last) }
            });
            $crate::fmi3_export_unsupported!(fmi3ActivateModelPartition, fmi3ActivateModelPartitionTYPE, "the FMU implements Co-Simulation only",
                (clock: fmi3ValueReference, time: fmi3Float64));
        }
    };
}
