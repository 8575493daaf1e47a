//! Bad arguments and values, each answered with fmi2Error (or the status the standard requires) and
//! a message, never a crash, with the instance unchanged or in the error state: NULL pointers in
//! every pointer argument, implausible array lengths, unknown and wrong-type value references,
//! every parameter and input outside its range, NaN and ±Inf in every Real, bad communication
//! steps, and bad fmi2Instantiate arguments.

use crate::common::*;
use fmi2_host::standard::State;
use fmi2_host::sys::*;
use fmi2_host::{callbacks, status_name, Instance, ERROR, OK};
use fmi_slave::{Causality, ModelInfo, VariableType};
use shutter_model::rotor::parameters::{Bound, ValueKind, PARAMETER_TABLE};
use std::ffi::CString;

/// One call of a check, made on the instance it is given.
type Call = Box<dyn Fn(&Instance) -> fmi2Status>;

/// Asserts fmi2Error, a log line containing every one of `words`, and the error state afterwards.
fn refused(fmu: &Instance, status: fmi2Status, what: &str, words: &[&str]) {
    expect(status, ERROR, fmu, what);
    let last = fmu.last_message();
    for w in words {
        assert!(last.contains(w), "{what}: the message should name '{w}': {last}");
    }
    assert_eq!(machine_state(fmu), State::Error, "{what}: the instance is in the error state");
}

// ---- fmi2Instantiate ----------------------------------------------------------------------------

#[test]
fn bad_instantiate_arguments_give_null_with_a_message() {
    let Target { lib, guid } = shutter();
    let raw = lib.raw();
    let good = callbacks();
    let mut cases = 0;
    let mut instantiate =
        |name: Option<&str>, kind: fmi2Type, guid: Option<&str>, uri: Option<&str>, functions: Option<&fmi2CallbackFunctions>| {
            cases += 1;
            let name = name.map(|n| CString::new(n).unwrap());
            let guid = guid.map(|g| CString::new(g).unwrap());
            let uri = uri.map(|u| CString::new(u).unwrap());
            let p = |s: &Option<CString>| s.as_ref().map_or(std::ptr::null(), |s| s.as_ptr());
            let functions = functions.map_or(std::ptr::null(), |f| f as *const _);
            // SAFETY: every pointer is NULL or valid for the call.
            let c = unsafe { raw.fmi2Instantiate(p(&name), kind, p(&guid), p(&uri), functions, 0, 0) };
            if !c.is_null() {
                unsafe { raw.fmi2FreeInstance(c) };
            }
            !c.is_null()
        };
    let cs = fmi2Type_fmi2CoSimulation;
    #[allow(clippy::type_complexity)] // a table of cases reads best as rows of tuples
    let refusals: [(&str, Option<&str>, fmi2Type, Option<&str>, &str); 6] = [
        ("wrong GUID", Some("wrong-guid"), cs, Some("{00000000-0000-0000-0000-000000000000}"), "does not match"),
        ("empty GUID", Some("empty-guid"), cs, Some(""), "does not match"),
        ("NULL GUID", Some("null-guid"), cs, None, "fmuGUID is NULL"),
        ("unknown fmuType", Some("unknown-type"), 5, Some(guid), "fmuType = 5"),
        ("empty instance name", Some(""), cs, Some(guid), "instanceName"),
        ("NULL instance name", None, cs, Some(guid), "instanceName"),
    ];
    for (what, name, kind, g, words) in refusals {
        let name = name.map(|n| if n.is_empty() { String::new() } else { unique(n) });
        assert!(!instantiate(name.as_deref(), kind, g, None, Some(&good)), "{what}: fmi2Instantiate must return NULL");
        let log = fmi2_host::messages_of(name.as_deref().unwrap_or(""));
        assert!(log.iter().any(|m| m.text.contains(words) && m.level == log::Level::Error), "{what}: {log:?}");
    }
    // No callbacks, or no logger: nobody to tell, NULL and no crash (FMI 2.0 requires a logger).
    assert!(!instantiate(Some("no-callbacks"), cs, Some(guid), None, None));
    let no_logger = fmi2CallbackFunctions { logger: None, ..good };
    assert!(!instantiate(Some("no-logger"), cs, Some(guid), None, Some(&no_logger)));
    // A malformed fmuResourceLocation: this model reads no resources, so it warns and goes on.
    for uri in ["not a uri", "http://example.com/resources", "file://remote-host/share/resources", ""] {
        let name = unique("bad-uri");
        assert!(instantiate(Some(&name), cs, Some(guid), Some(uri), Some(&good)), "'{uri}' only warns");
        let log = fmi2_host::messages_of(&name);
        assert!(log.iter().any(|m| m.level == log::Level::Warn && m.text.contains("fmuResourceLocation")), "'{uri}': {log:?}");
    }
    // Both interfaces the description declares instantiate.
    assert!(instantiate(Some(&unique("model-exchange")), fmi2Type_fmi2ModelExchange, Some(guid), None, Some(&good)));
    // A NULL fmuResourceLocation and a good one are fine.
    assert!(instantiate(Some(&unique("null-uri")), cs, Some(guid), None, Some(&good)));
    let here = format!("file://{}/", std::env::temp_dir().display());
    assert!(instantiate(Some(&unique("good-uri")), cs, Some(guid), Some(&here), Some(&good)));
    assert_eq!(cases, 15);
    report("fmi2Instantiate arguments", cases);
}

// ---- NULL pointers and lengths -----------------------------------------------------------------

#[test]
fn a_null_component_is_refused_by_every_function() {
    let raw = shutter().lib.raw();
    let null = std::ptr::null_mut();
    let (vr, mut real, mut int, mut boolean) = ([0u32], [0.0], [0], [0]);
    let mut string: [fmi2String; 1] = [std::ptr::null()];
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    let mut size = 0usize;
    let mut status: fmi2Status = OK;
    // SAFETY: a NULL component with otherwise valid arguments.
    let answers = unsafe {
        [
            raw.fmi2SetDebugLogging(null, 1, 0, std::ptr::null()),
            raw.fmi2SetupExperiment(null, 0, 0.0, 0.0, 0, 0.0),
            raw.fmi2EnterInitializationMode(null),
            raw.fmi2ExitInitializationMode(null),
            raw.fmi2Terminate(null),
            raw.fmi2Reset(null),
            raw.fmi2GetReal(null, vr.as_ptr(), 1, real.as_mut_ptr()),
            raw.fmi2GetInteger(null, vr.as_ptr(), 1, int.as_mut_ptr()),
            raw.fmi2GetBoolean(null, vr.as_ptr(), 1, boolean.as_mut_ptr()),
            raw.fmi2GetString(null, vr.as_ptr(), 1, string.as_mut_ptr()),
            raw.fmi2SetReal(null, vr.as_ptr(), 1, real.as_ptr()),
            raw.fmi2SetInteger(null, vr.as_ptr(), 1, int.as_ptr()),
            raw.fmi2SetBoolean(null, vr.as_ptr(), 1, boolean.as_ptr()),
            raw.fmi2SetString(null, vr.as_ptr(), 1, string.as_ptr()),
            raw.fmi2GetFMUstate(null, &mut state),
            raw.fmi2SetFMUstate(null, state),
            raw.fmi2FreeFMUstate(null, &mut state),
            raw.fmi2SerializedFMUstateSize(null, state, &mut size),
            raw.fmi2SerializeFMUstate(null, state, std::ptr::null_mut(), 0),
            raw.fmi2DeSerializeFMUstate(null, std::ptr::null(), 0, &mut state),
            raw.fmi2GetDirectionalDerivative(null, vr.as_ptr(), 1, vr.as_ptr(), 1, real.as_ptr(), real.as_mut_ptr()),
            raw.fmi2SetRealInputDerivatives(null, vr.as_ptr(), 1, int.as_ptr(), real.as_ptr()),
            raw.fmi2GetRealOutputDerivatives(null, vr.as_ptr(), 1, int.as_ptr(), real.as_mut_ptr()),
            raw.fmi2DoStep(null, 0.0, 1e-3, 0),
            raw.fmi2CancelStep(null),
            raw.fmi2GetStatus(null, fmi2StatusKind_fmi2DoStepStatus, &mut status),
            raw.fmi2GetRealStatus(null, fmi2StatusKind_fmi2LastSuccessfulTime, real.as_mut_ptr()),
            raw.fmi2GetIntegerStatus(null, fmi2StatusKind_fmi2DoStepStatus, int.as_mut_ptr()),
            raw.fmi2GetBooleanStatus(null, fmi2StatusKind_fmi2Terminated, boolean.as_mut_ptr()),
            raw.fmi2GetStringStatus(null, fmi2StatusKind_fmi2PendingStatus, string.as_mut_ptr()),
        ]
    };
    for (k, answer) in answers.iter().enumerate() {
        assert_eq!(*answer, ERROR, "call {k} with a NULL component returned {}", status_name(*answer));
    }
    unsafe { raw.fmi2FreeInstance(null) };
    assert_eq!(answers.len(), 30, "every function with a component, fmi2FreeInstance besides");
}

#[test]
fn null_arrays_and_implausible_lengths_are_refused_by_name() {
    let (omega, fy) = (vr("omega"), vr("Fy"));
    let null_u32: *const u32 = std::ptr::null();
    let mut cases = 0;
    // (what, the call, the word the message must contain); each on a fresh stepping instance.
    let huge = usize::MAX;
    let calls: Vec<(&str, Call, &str)> = vec![
        (
            "GetReal vr = NULL",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2GetReal(f.component(), null_u32, 1, [0.0].as_mut_ptr()) }),
            "vr is NULL",
        ),
        (
            "GetReal value = NULL",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2GetReal(f.component(), [fy].as_ptr(), 1, std::ptr::null_mut()) }),
            "value is NULL",
        ),
        (
            "SetReal vr = NULL",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2SetReal(f.component(), null_u32, 1, [0.0].as_ptr()) }),
            "vr is NULL",
        ),
        (
            "SetReal value = NULL",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2SetReal(f.component(), [omega].as_ptr(), 1, std::ptr::null()) }),
            "value is NULL",
        ),
        (
            "GetInteger vr = NULL",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2GetInteger(f.component(), null_u32, 1, [0].as_mut_ptr()) }),
            "vr is NULL",
        ),
        (
            "SetInteger value = NULL",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2SetInteger(f.component(), [omega].as_ptr(), 1, std::ptr::null()) }),
            "value is NULL",
        ),
        (
            "GetBoolean value = NULL",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2GetBoolean(f.component(), [0].as_ptr(), 1, std::ptr::null_mut()) }),
            "value is NULL",
        ),
        (
            "SetBoolean vr = NULL",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2SetBoolean(f.component(), null_u32, 1, [0].as_ptr()) }),
            "vr is NULL",
        ),
        (
            "GetString value = NULL",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2GetString(f.component(), [0].as_ptr(), 1, std::ptr::null_mut()) }),
            "value is NULL",
        ),
        (
            "SetString vr = NULL",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2SetString(f.component(), null_u32, 1, [c"x".as_ptr()].as_ptr()) }),
            "vr is NULL",
        ),
        (
            "SetRealInputDerivatives order = NULL",
            Box::new(move |f: &Instance| unsafe {
                f.lib().raw().fmi2SetRealInputDerivatives(f.component(), [omega].as_ptr(), 1, std::ptr::null(), [0.0].as_ptr())
            }),
            "order is NULL",
        ),
        (
            "SetRealInputDerivatives value = NULL",
            Box::new(move |f: &Instance| unsafe {
                f.lib().raw().fmi2SetRealInputDerivatives(f.component(), [omega].as_ptr(), 1, [1].as_ptr(), std::ptr::null())
            }),
            "value is NULL",
        ),
        (
            "SetDebugLogging categories = NULL",
            Box::new(|f: &Instance| unsafe { f.lib().raw().fmi2SetDebugLogging(f.component(), 1, 2, std::ptr::null()) }),
            "categories is NULL",
        ),
        (
            "SetDebugLogging a NULL category",
            Box::new(|f: &Instance| unsafe { f.lib().raw().fmi2SetDebugLogging(f.component(), 1, 1, [std::ptr::null()].as_ptr()) }),
            "category name is NULL",
        ),
        (
            "GetFMUstate FMUstate = NULL",
            Box::new(|f: &Instance| unsafe { f.lib().raw().fmi2GetFMUstate(f.component(), std::ptr::null_mut()) }),
            "FMUstate is NULL",
        ),
        (
            "FreeFMUstate FMUstate = NULL",
            Box::new(|f: &Instance| unsafe { f.lib().raw().fmi2FreeFMUstate(f.component(), std::ptr::null_mut()) }),
            "FMUstate is NULL",
        ),
        (
            "SerializedFMUstateSize size = NULL",
            Box::new(|f: &Instance| unsafe {
                f.lib().raw().fmi2SerializedFMUstateSize(f.component(), std::ptr::null_mut(), std::ptr::null_mut())
            }),
            "size is NULL",
        ),
        (
            "SerializeFMUstate buffer = NULL",
            Box::new(|f: &Instance| unsafe {
                f.lib().raw().fmi2SerializeFMUstate(f.component(), std::ptr::null_mut(), std::ptr::null_mut(), 10)
            }),
            "serializedState is NULL",
        ),
        (
            "DeSerializeFMUstate buffer = NULL",
            Box::new(|f: &Instance| unsafe {
                f.lib().raw().fmi2DeSerializeFMUstate(f.component(), std::ptr::null(), 10, &mut std::ptr::null_mut())
            }),
            "serializedState is NULL",
        ),
        (
            "DeSerializeFMUstate FMUstate = NULL",
            Box::new(|f: &Instance| unsafe {
                f.lib().raw().fmi2DeSerializeFMUstate(f.component(), [0i8; 4].as_ptr(), 4, std::ptr::null_mut())
            }),
            "FMUstate is NULL",
        ),
        (
            "GetRealStatus value = NULL",
            Box::new(|f: &Instance| unsafe {
                f.lib().raw().fmi2GetRealStatus(f.component(), fmi2StatusKind_fmi2LastSuccessfulTime, std::ptr::null_mut())
            }),
            "value is NULL",
        ),
        (
            "GetBooleanStatus value = NULL",
            Box::new(|f: &Instance| unsafe {
                f.lib().raw().fmi2GetBooleanStatus(f.component(), fmi2StatusKind_fmi2Terminated, std::ptr::null_mut())
            }),
            "value is NULL",
        ),
        (
            "GetReal nvr = usize::MAX",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2GetReal(f.component(), [fy].as_ptr(), huge, [0.0].as_mut_ptr()) }),
            "implausible",
        ),
        (
            "SetReal nvr = 2^40",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2SetReal(f.component(), [omega].as_ptr(), 1 << 40, [0.0].as_ptr()) }),
            "implausible",
        ),
        (
            "SetDebugLogging n = usize::MAX",
            Box::new(move |f: &Instance| unsafe {
                f.lib().raw().fmi2SetDebugLogging(f.component(), 1, huge, [c"logCalls".as_ptr()].as_ptr())
            }),
            "implausible",
        ),
        (
            "DeSerializeFMUstate size = usize::MAX",
            Box::new(move |f: &Instance| unsafe {
                f.lib().raw().fmi2DeSerializeFMUstate(f.component(), [0i8; 4].as_ptr(), huge, &mut std::ptr::null_mut())
            }),
            "implausible",
        ),
    ];
    for (what, call, word) in &calls {
        let fmu = in_state(shutter(), State::StepComplete, "null-args");
        cases += 1;
        let status = call(&fmu);
        refused(&fmu, status, what, &[word]);
    }
    assert_eq!(cases, 26);
    report("NULL arrays and lengths", cases);
}

/// The same for Model Exchange's calls, on a shutter instance in continuous-time mode: a NULL
/// where an array or an output belongs, an array of another length than the model's 11 states, an
/// implausible length, a non-finite state or time: fmi2Error naming what was wrong, nothing read or
/// written, the error state.
#[test]
fn model_exchange_calls_refuse_null_arrays_wrong_lengths_and_non_finite_values_by_name() {
    let info = shutter_fmi::shutter::model_info();
    let states = info.continuous_states();
    let derivative = info.variables.iter().find(|v| v.derivative_of == Some(states[1])).unwrap().value_reference;
    let known = states[1];
    let (null, null_mut) = (std::ptr::null::<f64>(), std::ptr::null_mut::<f64>());
    let n = states.len();
    let huge = usize::MAX;
    let calls: Vec<(&str, Call, &str)> = vec![
        (
            "SetContinuousStates x = NULL",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2SetContinuousStates(f.component(), null, n) }),
            "x is NULL",
        ),
        ("SetContinuousStates nx = 10", Box::new(move |f: &Instance| f.set_continuous_states(&[0.0; 10])), "nx = 10, but the model has 11"),
        ("SetContinuousStates NaN", Box::new(move |f: &Instance| f.set_continuous_states(&[f64::NAN; 11])), "must be finite"),
        (
            "SetContinuousStates nx huge",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2SetContinuousStates(f.component(), [0.0].as_ptr(), huge) }),
            "implausible",
        ),
        (
            "GetDerivatives NULL",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2GetDerivatives(f.component(), null_mut, n) }),
            "derivatives is NULL",
        ),
        ("GetDerivatives nx = 12", Box::new(move |f: &Instance| f.get_derivatives(&mut [0.0; 12])), "nx = 12"),
        (
            "GetContinuousStates NULL",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2GetContinuousStates(f.component(), null_mut, n) }),
            "x is NULL",
        ),
        (
            "GetNominalsOfContinuousStates NULL",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2GetNominalsOfContinuousStates(f.component(), null_mut, n) }),
            "x_nominal is NULL",
        ),
        (
            "GetEventIndicators ni = 1",
            Box::new(move |f: &Instance| unsafe { f.lib().raw().fmi2GetEventIndicators(f.component(), [0.0].as_mut_ptr(), 1) }),
            "no event indicators",
        ),
        ("SetTime NaN", Box::new(move |f: &Instance| f.set_time(f64::NAN)), "allowed a finite value"),
        (
            "CompletedIntegratorStep enterEventMode = NULL",
            Box::new(move |f: &Instance| unsafe {
                f.lib().raw().fmi2CompletedIntegratorStep(f.component(), 1, std::ptr::null_mut(), &mut 0)
            }),
            "enterEventMode is NULL",
        ),
        (
            "GetDirectionalDerivative dvUnknown = NULL",
            Box::new(move |f: &Instance| unsafe {
                f.lib().raw().fmi2GetDirectionalDerivative(f.component(), &derivative, 1, &known, 1, &1.0, std::ptr::null_mut())
            }),
            "dvUnknown is NULL",
        ),
        (
            "GetDirectionalDerivative a parameter as known",
            Box::new(move |f: &Instance| unsafe {
                let preload = shutter_fmi::shutter::value_reference("bearing.preload").unwrap();
                f.lib().raw().fmi2GetDirectionalDerivative(f.component(), &derivative, 1, &preload, 1, &1.0, &mut 0.0)
            }),
            "neither a continuous state nor an input",
        ),
        (
            "GetDirectionalDerivative seed NaN",
            Box::new(move |f: &Instance| unsafe {
                f.lib().raw().fmi2GetDirectionalDerivative(f.component(), &derivative, 1, &known, 1, &f64::NAN, &mut 0.0)
            }),
            "seed[0] = NaN",
        ),
    ];
    let mut cases = 0;
    for (what, call, word) in &calls {
        let target = shutter();
        let name = unique("me-null-args");
        let how = fmi2_host::Instantiation::model_exchange(&name, target.guid);
        let fmu = Instance::instantiate(target.lib, &how).expect("a Model Exchange instance");
        for (step, status) in [
            ("fmi2SetupExperiment", fmu.setup_experiment(None, 0.0, None)),
            ("fmi2EnterInitializationMode", fmu.enter_initialization_mode()),
            ("fmi2ExitInitializationMode", fmu.exit_initialization_mode()),
            ("fmi2EnterContinuousTimeMode", fmu.enter_continuous_time_mode()),
        ] {
            expect(status, OK, &fmu, step);
        }
        cases += 1;
        let status = call(&fmu);
        refused(&fmu, status, what, &[word]);
    }
    assert_eq!(cases, 14);
    report("Model Exchange: NULL arrays, lengths and non-finite values", cases);
}

// ---- value references ---------------------------------------------------------------------------

#[test]
fn unknown_and_wrong_type_value_references_are_refused_by_name() {
    let unknown = 4_000_000u32;
    let real_vr = vr("blade.mass");
    let integer_vr = vr("bearing.balls");
    let fmu_cases: Vec<(&str, Call, Vec<String>)> = vec![
        ("GetReal unknown", Box::new(move |f: &Instance| f.get_real(&[unknown]).0), vec![unknown.to_string()]),
        ("SetReal unknown", Box::new(move |f: &Instance| f.set_real(&[unknown], &[1.0])), vec![unknown.to_string()]),
        ("GetInteger unknown", Box::new(move |f: &Instance| f.get_integer(&[unknown]).0), vec![unknown.to_string()]),
        ("SetInteger unknown", Box::new(move |f: &Instance| f.set_integer(&[unknown], &[1])), vec![unknown.to_string()]),
        ("GetBoolean unknown", Box::new(move |f: &Instance| f.get_boolean(&[unknown]).0), vec![unknown.to_string()]),
        ("SetBoolean unknown", Box::new(move |f: &Instance| f.set_boolean(&[unknown], &[true])), vec![unknown.to_string()]),
        (
            "GetReal of an Integer",
            Box::new(move |f: &Instance| f.get_real(&[integer_vr]).0),
            vec!["bearing.balls".into(), "Integer".into()],
        ),
        ("SetReal of an Integer", Box::new(move |f: &Instance| f.set_real(&[integer_vr], &[12.0])), vec!["bearing.balls".into()]),
        ("GetInteger of a Real", Box::new(move |f: &Instance| f.get_integer(&[real_vr]).0), vec!["blade.mass".into(), "Real".into()]),
        ("SetInteger of a Real", Box::new(move |f: &Instance| f.set_integer(&[real_vr], &[1])), vec!["blade.mass".into()]),
        ("GetBoolean of a Real", Box::new(move |f: &Instance| f.get_boolean(&[real_vr]).0), vec!["blade.mass".into()]),
        ("SetBoolean of a Real", Box::new(move |f: &Instance| f.set_boolean(&[real_vr], &[true])), vec!["blade.mass".into()]),
        ("a good and an unknown one", Box::new(move |f: &Instance| f.get_real(&[real_vr, unknown]).0), vec![unknown.to_string()]),
    ];
    for (what, call, words) in &fmu_cases {
        let fmu = in_state(shutter(), State::InitializationMode, "bad-vr");
        let status = call(&fmu);
        let words: Vec<&str> = words.iter().map(String::as_str).collect();
        refused(&fmu, status, what, &words);
    }
}

// ---- ranges, NaN and infinities --------------------------------------------------------------

/// A value just outside an inclusive bound, and the bound itself for an exclusive one.
fn outside(bound: Bound, below: bool, integer: bool) -> Option<f64> {
    let step = |v: f64| if integer { 1.0 } else { (v.abs() * 1e-9).max(1e-300) };
    match bound {
        Bound::Unbounded => None,
        Bound::Exclusive(v) => Some(v),
        Bound::Inclusive(v) if below => Some(v - step(v)),
        Bound::Inclusive(v) => Some(v + step(v)),
    }
}

fn set_value(fmu: &Instance, vr: u32, integer: bool, value: f64) -> fmi2Status {
    if integer {
        fmu.set_integer(&[vr], &[value as i32])
    } else {
        fmu.set_real(&[vr], &[value])
    }
}

fn get_value(fmu: &Instance, vr: u32, integer: bool) -> f64 {
    let (status, value) = if integer {
        let (s, v) = fmu.get_integer(&[vr]);
        (s, v[0] as f64)
    } else {
        let (s, v) = fmu.get_real(&[vr]);
        (s, v[0])
    };
    expect(status, OK, fmu, "reading the value back (allowed in the error state)");
    value
}

#[test]
fn every_parameter_outside_its_range_is_refused_with_the_range_and_left_unchanged() {
    let mut refused_cases = 0;
    let mut accepted_cases = 0;
    for spec in PARAMETER_TABLE {
        let vr = vr(spec.name);
        let integer = !matches!(spec.kind, ValueKind::Real);
        let (min, max) = match spec.kind {
            ValueKind::Choice(labels) => (Bound::Inclusive(0.0), Bound::Inclusive(labels.len() as f64 - 1.0)),
            _ => (spec.min, spec.max),
        };
        for (bound, below) in [(min, true), (max, false)] {
            let Some(bad) = outside(bound, below, integer) else { continue };
            let fmu = instantiate(shutter(), "range");
            let start = start_value(vr, integer);
            let status = set_value(&fmu, vr, integer, bad);
            refused(&fmu, status, &format!("{} = {bad}", spec.name), &[spec.name, "allowed"]);
            assert_eq!(get_value(&fmu, vr, integer), start, "{} unchanged", spec.name);
            refused_cases += 1;
            // An inclusive bound itself is accepted.
            if let Bound::Inclusive(edge) = bound {
                let fmu = instantiate(shutter(), "range-edge");
                expect(set_value(&fmu, vr, integer, edge), OK, &fmu, &format!("{} = {edge} (the bound)", spec.name));
                accepted_cases += 1;
            }
        }
    }
    assert!(refused_cases >= 2 * PARAMETER_TABLE.len() - 4, "{refused_cases} cases for {} parameters", PARAMETER_TABLE.len());
    assert!(accepted_cases > PARAMETER_TABLE.len(), "{accepted_cases}");
    report("parameter ranges (refused)", refused_cases);
    report("parameter ranges (bounds accepted)", accepted_cases);
}

/// The start value, read in initialisation mode of a fresh instance (fmi2GetReal is not allowed
/// before it).
fn start_value(vr: u32, integer: bool) -> f64 {
    let fresh = in_state(shutter(), State::InitializationMode, "start-value");
    get_value(&fresh, vr, integer)
}

/// A variable an importer may set before initialisation, as the model description declares it.
struct Settable {
    name: String,
    vr: u32,
    real: bool,
    min: Option<f64>,
    max: Option<f64>,
}

/// Every Real and Integer parameter and input of a model.
fn settable_variables(info: &ModelInfo) -> Vec<Settable> {
    info.variables
        .iter()
        .filter(|v| matches!(v.causality, Causality::Parameter | Causality::Input))
        .filter_map(|v| {
            let (real, min, max) = match v.var_type {
                VariableType::Real { min, max, .. } => (true, min, max),
                VariableType::Integer { min, max, .. } => (false, min.map(f64::from), max.map(f64::from)),
                _ => return None,
            };
            Some(Settable { name: v.name.clone(), vr: v.value_reference, real, min, max })
        })
        .collect()
}

#[test]
fn every_settable_variable_of_both_models_refuses_values_outside_the_declared_min_max() {
    let mut cases = 0;
    for (target, info) in [(shutter(), shutter_fmi::shutter::model_info()), (pointing(), shutter_fmi::pointing::model_info())] {
        for Settable { name, vr, real, min, max } in settable_variables(info) {
            // Just outside: a millionth of the bound away (found by the fuzzer: a mode frequency
            // a millionth below its declared minimum used to be accepted).
            let step = |v: f64| {
                if !real {
                    1.0
                } else if v == 0.0 {
                    1e-6
                } else {
                    v.abs() * 1e-6
                }
            };
            for bad in [min.map(|m| m - step(m)), max.map(|m| m + step(m))].into_iter().flatten() {
                let fmu = instantiate(target, "declared-range");
                let status = set_value(&fmu, vr, !real, bad);
                refused(&fmu, status, &format!("{name} = {bad}"), &[&name]);
                cases += 1;
            }
        }
    }
    assert!(cases > 60, "{cases}");
    report("declared min/max of both models", cases);
}

#[test]
fn nan_and_infinities_are_refused_for_every_real_of_both_models() {
    let mut cases = 0;
    for (target, info) in [(shutter(), shutter_fmi::shutter::model_info()), (pointing(), shutter_fmi::pointing::model_info())] {
        for Settable { name, vr, .. } in settable_variables(info).into_iter().filter(|v| v.real) {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let fmu = instantiate(target, "non-finite");
                refused(&fmu, fmu.set_real(&[vr], &[bad]), &format!("{name} = {bad}"), &[&name, "finite"]);
                cases += 1;
            }
        }
    }
    // The input while stepping, and its derivative.
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let fmu = in_state(shutter(), State::StepComplete, "non-finite-input");
        refused(&fmu, fmu.set_real(&[vr("omega")], &[bad]), "omega", &["omega", "finite"]);
        let fmu = in_state(shutter(), State::StepComplete, "non-finite-derivative");
        refused(&fmu, fmu.set_real_input_derivatives(&[vr("omega")], &[1], &[bad]), "dω/dt", &["omega", "finite"]);
        cases += 2;
    }
    assert!(cases > 150, "{cases}");
    report("NaN and infinities", cases);
}

#[test]
fn fixed_parameters_cannot_change_after_initialisation() {
    let info = shutter_fmi::shutter::model_info();
    let mut cases = 0;
    for v in info.variables.iter().filter(|v| v.causality == Causality::Parameter) {
        let fmu = in_state(shutter(), State::StepComplete, "fixed");
        let status = match v.var_type {
            VariableType::Real { start, .. } => fmu.set_real(&[v.value_reference], &[start.unwrap_or(0.0)]),
            VariableType::Integer { start, .. } => fmu.set_integer(&[v.value_reference], &[start.unwrap_or(0)]),
            _ => continue,
        };
        // Even the value it already has: fixed means not settable, whatever the value.
        refused(&fmu, status, &v.name, &[&v.name, "cannot change"]);
        cases += 1;
    }
    assert!(cases >= PARAMETER_TABLE.len(), "{cases}");
    report("fixed parameters after initialisation", cases);
}

// ---- communication steps ----------------------------------------------------------------------

#[test]
fn bad_communication_steps_are_refused_and_the_instance_stays_where_it_was() {
    let h = 1e-3;
    let cases: [(&str, f64, f64, &str); 9] = [
        ("a gap", 2e-3, h, "currentCommunicationPoint"),
        ("a step back", -1e-3, h, "currentCommunicationPoint"),
        ("t = NaN", f64::NAN, h, "currentCommunicationPoint"),
        ("h = 0", 1e-3, 0.0, "communicationStepSize"),
        ("h < 0", 1e-3, -1e-3, "communicationStepSize"),
        ("h = NaN", 1e-3, f64::NAN, "communicationStepSize"),
        ("h = +Inf", 1e-3, f64::INFINITY, "communicationStepSize"),
        ("h sub-normal", 1e-3, 5e-324, "communicationStepSize"),
        ("h = 1e300", 1e-3, 1e300, "communicationStepSize"),
    ];
    for (what, t, h_bad, word) in cases {
        let fmu = in_state(shutter(), State::StepComplete, "bad-step");
        expect(fmu.do_step(0.0, h), OK, &fmu, "a good first step");
        let outputs = || fmu.get_real(&shutter_model::rotor::outputs::CHANNELS.map(|c| vr(c.name)));
        let before = outputs();
        let status = fmu.do_step(t, h_bad);
        refused(&fmu, status, what, &[word]);
        // Outputs may still be read in the error state: they are those of the last good step.
        assert_eq!(outputs(), before, "{what}: the instance did not move");
        // The error state refuses further steps.
        expect(fmu.do_step(h, h), ERROR, &fmu, &format!("{what}: fmi2DoStep after the error"));
    }
}

#[test]
fn bad_experiment_setups_are_refused() {
    #[allow(clippy::type_complexity)] // a table of cases reads best as rows of tuples
    let cases: [(&str, Option<f64>, f64, Option<f64>, &str); 6] = [
        ("start NaN", None, f64::NAN, None, "startTime"),
        ("start +Inf", None, f64::INFINITY, None, "startTime"),
        ("stop before start", None, 1.0, Some(0.5), "stopTime"),
        ("stop NaN", None, 0.0, Some(f64::NAN), "stopTime"),
        ("tolerance 0", Some(0.0), 0.0, None, "tolerance"),
        ("tolerance NaN", Some(f64::NAN), 0.0, None, "tolerance"),
    ];
    for (what, tolerance, start, stop, word) in cases {
        let fmu = instantiate(shutter(), "bad-setup");
        refused(&fmu, fmu.setup_experiment(tolerance, start, stop), what, &[word]);
    }
}

#[test]
fn a_wild_input_derivative_is_refused_or_discarded_with_finite_outputs() {
    // ω + ω̇·h far beyond the drive's ±50 rad/s within one step: the model must refuse the
    // derivative or discard the step, never hand out non-finite loads.
    for slope in [1e300, -1e300, 1e6] {
        let fmu = in_state_with(shutter(), State::StepComplete, "wild-derivative", &|f: &Instance| {
            expect(f.set_integer(&[vr("drive.source")], &[0]), OK, f, "drive.source = input");
        });
        let status = fmu.set_real_input_derivatives(&[vr("omega")], &[1], &[slope]);
        let status = if status == OK { fmu.do_step(0.0, 1e-2) } else { status };
        assert_ne!(status, OK, "ω̇ = {slope}: {:?}", fmu.messages());
        assert!(!fmu.last_message().is_empty(), "with a message");
        let (_, outputs) = fmu.get_real(&[vr("Fx"), vr("Fy"), vr("Mx")]);
        assert!(outputs.iter().all(|v| v.is_finite()), "ω̇ = {slope}: outputs {outputs:?}");
    }
}

#[test]
fn a_huge_step_of_the_pointing_model_is_finite_or_refused() {
    // Exact discretisation takes any step; what it hands out afterwards must still be finite.
    let info = shutter_fmi::pointing::model_info();
    let first_input = info.variables.iter().find(|v| v.causality == Causality::Input).expect("the model has load inputs");
    let fmu = instantiate(pointing(), "pointing-huge-step");
    expect(fmu.set_real(&[first_input.value_reference], &[1.0]), OK, &fmu, &first_input.name);
    expect(fmu.setup_experiment(None, 0.0, None), OK, &fmu, "setup");
    expect(fmu.enter_initialization_mode(), OK, &fmu, "enter");
    expect(fmu.exit_initialization_mode(), OK, &fmu, "exit");
    let status = fmu.do_step(0.0, 1e300);
    let outputs: Vec<u32> = shutter_fmi::pointing::model_info()
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output && matches!(v.var_type, VariableType::Real { .. }))
        .map(|v| v.value_reference)
        .collect();
    let (read, values) = fmu.get_real(&outputs);
    if status == OK && read == OK {
        assert!(values.iter().all(|v| v.is_finite()), "{values:?}");
    } else {
        assert!(!fmu.last_message().is_empty(), "a refusal comes with a message");
    }
}
