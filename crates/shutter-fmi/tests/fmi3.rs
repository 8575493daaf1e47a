//! The FMI 3.0 side of the layer, called in-process as an importer calls the exported functions:
//! what FMI 3.0 does differently from FMI 2.0 (reads from instantiation on, the independent
//! variable, Int32 against Enumeration, the experiment given at initialisation, the error state,
//! unsupported capabilities refused), on the shutter model.

use fmi_slave::fmi3::*;
use fmi_slave::fmi_sys::fmi3::*;
use shutter_fmi::{shutter, MODELS};
use std::cell::RefCell;
use std::ffi::{c_char, CStr, CString};

thread_local! {
    static LOG: RefCell<Vec<(fmi3Status, String)>> = const { RefCell::new(Vec::new()) };
}

unsafe extern "C" fn log_message(_env: fmi3InstanceEnvironment, status: fmi3Status, _category: fmi3String, message: fmi3String) {
    let text = unsafe { CStr::from_ptr(message) }.to_string_lossy().into_owned();
    LOG.with(|log| log.borrow_mut().push((status, text)));
}

/// The last message logged, cleared.
fn last_message() -> String {
    LOG.with(|log| log.borrow_mut().drain(..).next_back().map(|(_, m)| m).unwrap_or_default())
}

fn vr(name: &str) -> u32 {
    shutter::model_info().variable_by_name(name).unwrap_or_else(|| panic!("{name}")).value_reference
}

fn instantiate_with(token: &str, event_mode_used: bool) -> fmi3Instance {
    let name = CString::new("shutter").unwrap();
    let token = CString::new(token).unwrap();
    let resources = CString::new("/nonexistent/resources/").unwrap();
    unsafe {
        instantiate_co_simulation(
            MODELS,
            name.as_ptr(),
            token.as_ptr(),
            resources.as_ptr(),
            false,
            false,
            event_mode_used,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            Some(log_message),
            None,
        )
    }
}

fn instantiate() -> fmi3Instance {
    let c = instantiate_with(shutter::guid(), false);
    assert!(!c.is_null(), "{}", last_message());
    c
}

fn get(c: fmi3Instance, vrs: &[u32]) -> (fmi3Status, Vec<f64>) {
    let mut values = vec![f64::NAN; vrs.len()];
    let status = unsafe { get_float64(c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr(), values.len()) };
    (status, values)
}

fn step(c: fmi3Instance, t: f64, h: f64) -> (fmi3Status, f64) {
    let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
    let status = unsafe { do_step(c, t, h, true, &mut event, &mut terminate, &mut early, &mut last) };
    assert!(!event && !terminate && !early, "no events, no early return, no request to stop");
    (status, last)
}

fn initialise(c: fmi3Instance, stop: Option<f64>) {
    assert_eq!(unsafe { enter_initialization_mode(c, false, 0.0, 0.0, stop.is_some(), stop.unwrap_or(0.0)) }, fmi3Status_fmi3OK);
    assert_eq!(unsafe { exit_initialization_mode(c) }, fmi3Status_fmi3OK, "{}", last_message());
}

#[test]
fn instantiation_refuses_what_the_fmu_does_not_declare() {
    assert!(instantiate_with(shutter::guid(), true).is_null());
    assert!(last_message().contains("eventModeUsed = true, but the FMU has no event mode"));
    assert!(instantiate_with("{not-a-model}", false).is_null());
    assert!(last_message().contains("instantiationToken {not-a-model} does not match"));
    // A resource folder that does not exist is no refusal: importers pass one whether or not.
    let c = instantiate();
    unsafe { free_instance(c) };
}

#[test]
fn values_are_read_from_instantiation_on_and_time_is_the_independent_variable() {
    let c = instantiate();
    let mass = vr("blade.mass");
    let (status, values) = get(c, &[mass]);
    assert_eq!(status, fmi3Status_fmi3OK, "FMI 3.0 allows reads in Instantiated: {}", last_message());
    assert_eq!(values[0], 1.0);
    let time = shutter::model_info().time_value_reference();
    assert_eq!(unsafe { set_float64(c, &time, 1, &5.0, 1) }, fmi3Status_fmi3Error);
    assert!(last_message().contains("'time', the independent variable"));
    unsafe { reset(c) };
    initialise(c, None);
    for k in 0..3 {
        let (status, last) = step(c, k as f64 * 1e-3, 1e-3);
        assert_eq!(status, fmi3Status_fmi3OK);
        assert_eq!(last, (k + 1) as f64 * 1e-3, "lastSuccessfulTime is where the step ended");
    }
    let (status, values) = get(c, &[mass, time, vr("shaft.speed")]);
    assert_eq!(status, fmi3Status_fmi3OK);
    assert_eq!(values[..2], [1.0, 3e-3], "time among other values, in its place");
    unsafe { free_instance(c) };
}

#[test]
fn choices_are_enumerations_read_as_int64_and_integers_are_int32() {
    let c = instantiate();
    let (method, balls) = (vr("solver.method"), vr("bearing.balls"));
    let mut wide = -1i64;
    assert_eq!(unsafe { get_int64(c, &method, 1, &mut wide, 1) }, fmi3Status_fmi3OK);
    let mut narrow = -1i32;
    assert_eq!(unsafe { get_int32(c, &method, 1, &mut narrow, 1) }, fmi3Status_fmi3Error);
    assert!(last_message().contains("an Enumeration: it is read and set as Int64"));
    unsafe { reset(c) };
    assert_eq!(unsafe { get_int32(c, &balls, 1, &mut narrow, 1) }, fmi3Status_fmi3OK, "{}", last_message());
    assert_eq!(narrow, 10);
    assert_eq!(unsafe { get_int64(c, &balls, 1, &mut wide, 1) }, fmi3Status_fmi3Error);
    assert!(last_message().contains("'bearing.balls', an Int32: it is read and set as Int32"));
    unsafe { reset(c) };
    assert_eq!(unsafe { set_int64(c, &method, 1, &(1i64 << 40), 1) }, fmi3Status_fmi3Error);
    assert!(last_message().contains("allowed -2147483648 … 2147483647"));
    unsafe { reset(c) };
    assert_eq!(unsafe { set_int64(c, &method, 1, &1, 1) }, fmi3Status_fmi3OK, "{}", last_message());
    assert_eq!(unsafe { get_int64(c, &method, 1, &mut wide, 1) }, fmi3Status_fmi3OK);
    assert_eq!(wide, 1);
    // Scalars only: as many values as value references.
    let mut two = [0.0; 2];
    assert_eq!(unsafe { get_float64(c, &method, 1, two.as_mut_ptr(), 2) }, fmi3Status_fmi3Error);
    assert!(last_message().contains("nValues = 2 for 1 value references"));
    unsafe { free_instance(c) };
}

#[test]
fn the_state_machine_of_fmi3_co_simulation() {
    let c = instantiate();
    assert_eq!(step(c, 0.0, 1e-3).0, fmi3Status_fmi3Error, "no step before initialisation");
    assert!(last_message().contains("fmi3DoStep must not be called in state Instantiated"));
    unsafe { reset(c) };
    assert_eq!(unsafe { enter_initialization_mode(c, false, 0.0, 0.0, true, 2e-3) }, fmi3Status_fmi3OK);
    assert_eq!(unsafe { terminate(c) }, fmi3Status_fmi3Error, "terminate is for an initialised instance");
    unsafe { reset(c) };
    initialise(c, Some(2e-3));
    assert_eq!(step(c, 0.0, 1e-3).0, fmi3Status_fmi3OK);
    // Past the stop time given to fmi3EnterInitializationMode: an error, after which FMI 3.0 lets
    // through reads, FMU states, reset and freeing only.
    assert_eq!(step(c, 1e-3, 5e-3).0, fmi3Status_fmi3Error);
    assert!(last_message().contains("past the stop time 0.002 s set in fmi3EnterInitializationMode"));
    assert_eq!(get(c, &[vr("Fy")]).0, fmi3Status_fmi3OK);
    assert_eq!(step(c, 1e-3, 1e-3).0, fmi3Status_fmi3Error);
    assert!(last_message().contains("in state Terminated (after an error)"));
    assert_eq!(unsafe { reset(c) }, fmi3Status_fmi3OK);
    initialise(c, None);
    assert_eq!(step(c, 0.0, 1e-3).0, fmi3Status_fmi3OK);
    assert_eq!(unsafe { terminate(c) }, fmi3Status_fmi3OK);
    assert_eq!(get(c, &[vr("Fy")]).0, fmi3Status_fmi3OK, "reads after terminate");
    unsafe { free_instance(c) };
}

#[test]
fn a_state_serialized_and_restored_continues_bit_identically() {
    let c = instantiate();
    initialise(c, None);
    step(c, 0.0, 1e-3);
    let mut state: fmi3FMUState = std::ptr::null_mut();
    assert_eq!(unsafe { get_fmu_state(c, &mut state) }, fmi3Status_fmi3OK);
    let mut size = 0;
    assert_eq!(unsafe { serialized_fmu_state_size(c, state, &mut size) }, fmi3Status_fmi3OK);
    let mut bytes = vec![0u8; size];
    assert_eq!(unsafe { serialize_fmu_state(c, state, bytes.as_mut_ptr(), size) }, fmi3Status_fmi3OK);
    step(c, 1e-3, 1e-3);
    let after = get(c, &[vr("Fy"), vr("My")]).1;
    let mut restored: fmi3FMUState = std::ptr::null_mut();
    assert_eq!(unsafe { deserialize_fmu_state(c, bytes.as_ptr(), size, &mut restored) }, fmi3Status_fmi3OK);
    assert_eq!(unsafe { set_fmu_state(c, restored) }, fmi3Status_fmi3OK);
    assert_eq!(step(c, 1e-3, 1e-3), (fmi3Status_fmi3OK, 2e-3));
    assert_eq!(get(c, &[vr("Fy"), vr("My")]).1, after);
    for mut s in [state, restored] {
        assert_eq!(unsafe { free_fmu_state(c, &mut s) }, fmi3Status_fmi3OK);
        assert!(s.is_null());
    }
    unsafe { free_instance(c) };
}

#[test]
fn capabilities_the_fmu_does_not_declare_are_refused_by_name() {
    let c = instantiate();
    assert_eq!(unsafe { unsupported(c, "fmi3EnterEventMode", "the FMU has no event mode (hasEventMode = false)") }, fmi3Status_fmi3Error);
    assert!(last_message().contains("fmi3EnterEventMode: not provided: the FMU has no event mode"));
    unsafe { reset(c) };
    assert_eq!(unsafe { no_values(c, "fmi3GetString", "String", Access::Get, &0, 1, 1) }, fmi3Status_fmi3Error);
    assert!(last_message().contains("the model has no String variables"));
    unsafe { reset(c) };
    assert_eq!(unsafe { no_values(c, "fmi3GetString", "String", Access::Get, std::ptr::null(), 0, 0) }, fmi3Status_fmi3OK);
    let name = CString::new("se").unwrap();
    assert!(
        unsafe { instantiate_other("fmi3InstantiateScheduledExecution", name.as_ptr(), std::ptr::null_mut(), Some(log_message)) }.is_null()
    );
    assert!(last_message().contains("Scheduled Execution is not implemented"));
    // Both models offer Model Exchange (a model that does not is refused: fmi-slave's toy tests).
    let (token, resources) = (CString::new(shutter_fmi::pointing::guid()).unwrap(), CString::new("/resources/").unwrap());
    let me = unsafe {
        instantiate_model_exchange(
            MODELS,
            name.as_ptr(),
            token.as_ptr(),
            resources.as_ptr(),
            false,
            std::ptr::null_mut(),
            Some(log_message),
        )
    };
    assert!(!me.is_null(), "{}", last_message());
    unsafe { free_instance(me) };
    assert_eq!(unsafe { CStr::from_ptr(version() as *const c_char) }.to_str(), Ok("3.0"));
    unsafe { free_instance(c) };
}

#[test]
fn bad_arguments_are_refused_by_name_and_change_nothing() {
    let c = instantiate();
    initialise(c, None);
    let fy = vr("Fy");
    let omega = vr("omega");
    let mut out = [0.0];
    // NULL arrays for values that are there, absurd lengths: fmi3Error naming the argument.
    assert_eq!(unsafe { get_float64(c, std::ptr::null(), 1, out.as_mut_ptr(), 1) }, fmi3Status_fmi3Error);
    assert!(last_message().contains("valueReferences is NULL for 1 elements"));
    unsafe { reset(c) };
    initialise(c, None);
    assert_eq!(unsafe { get_float64(c, &fy, 1, std::ptr::null_mut(), 1) }, fmi3Status_fmi3Error);
    assert!(last_message().contains("values is NULL for 1 elements"));
    unsafe { reset(c) };
    initialise(c, None);
    assert_eq!(unsafe { get_float64(c, &fy, 1 << 30, out.as_mut_ptr(), 1 << 30) }, fmi3Status_fmi3Error);
    assert!(last_message().contains("is implausible"));
    unsafe { reset(c) };
    initialise(c, None);
    // A non-finite input, an unknown value reference, a value out of the parameter's range.
    for value in [f64::NAN, f64::INFINITY] {
        assert_eq!(unsafe { set_float64(c, &omega, 1, &value, 1) }, fmi3Status_fmi3Error);
        assert!(last_message().contains("values must be finite"));
        unsafe { reset(c) };
        initialise(c, None);
    }
    // A value reference of another type is named with its type in FMI 3.0's words.
    for (name, is) in [("solver.method", "an Enumeration"), ("bearing.balls", "an Int32")] {
        assert_eq!(unsafe { get_float64(c, &vr(name), 1, out.as_mut_ptr(), 1) }, fmi3Status_fmi3Error);
        let message = last_message();
        assert!(message.contains(&format!("is '{name}', {is} variable, not a Float64")), "{message}");
        unsafe { reset(c) };
        initialise(c, None);
    }
    assert_eq!(unsafe { get_float64(c, &9999, 1, out.as_mut_ptr(), 1) }, fmi3Status_fmi3Error);
    assert!(last_message().contains("unknown value reference 9999"));
    unsafe { reset(c) };
    let mass = vr("blade.mass");
    assert_eq!(unsafe { set_float64(c, &mass, 1, &-1.0, 1) }, fmi3Status_fmi3Error);
    assert!(last_message().contains("blade.mass"));
    unsafe { reset(c) };
    initialise(c, None);
    // Steps: not from the last communication point, not forward, with NULL outputs.
    assert_eq!(step(c, 0.5, 1e-3).0, fmi3Status_fmi3Error);
    assert!(last_message().contains("is not the last communication point"));
    unsafe { reset(c) };
    initialise(c, None);
    assert_eq!(step(c, 0.0, -1e-3).0, fmi3Status_fmi3Error);
    unsafe { reset(c) };
    initialise(c, None);
    assert_eq!(step(c, 0.0, 0.0).0, fmi3Status_fmi3Error);
    assert!(last_message().contains("communicationStepSize = 0: allowed a finite value > 0"));
    unsafe { reset(c) };
    initialise(c, None);
    // A master's rounding of the time is the same instant; ten nanoseconds off at 1 ms is not.
    assert_eq!(step(c, 0.0, 1e-3).0, fmi3Status_fmi3OK);
    assert_eq!(step(c, 1e-3 + 1e-8, 1e-3).0, fmi3Status_fmi3Error);
    assert!(last_message().contains("is not the last communication point 0.001"));
    unsafe { reset(c) };
    initialise(c, None);
    assert_eq!(step(c, 0.0, 1e-3).0, fmi3Status_fmi3OK);
    assert_eq!(step(c, 1e-3 + 2e-19, 1e-3), (fmi3Status_fmi3OK, 2e-3 + 2e-19));
    unsafe { reset(c) };
    initialise(c, None);
    // A huge step does not make a wrong point the right one (found by the fmi3_sequence fuzzer:
    // the tolerance scaled with the step).
    assert_eq!(step(c, 1.0, f64::MAX).0, fmi3Status_fmi3Error);
    assert!(last_message().contains("is not the last communication point"));
    unsafe { reset(c) };
    initialise(c, None);
    let status = unsafe { do_step(c, 0.0, 1e-3, true, std::ptr::null_mut(), &mut false, &mut false, &mut 0.0) };
    assert_eq!(status, fmi3Status_fmi3Error);
    assert!(last_message().contains("eventHandlingNeeded is NULL"));
    unsafe { reset(c) };
    initialise(c, None);
    // States: bytes that are no state, a pointer that is not one of this instance's.
    let mut state: fmi3FMUState = std::ptr::null_mut();
    assert_eq!(unsafe { deserialize_fmu_state(c, b"not a state".as_ptr(), 11, &mut state) }, fmi3Status_fmi3Error);
    assert!(last_message().contains("bad magic") && state.is_null());
    unsafe { reset(c) };
    let mut foreign = 0u64;
    assert_eq!(unsafe { set_fmu_state(c, &mut foreign as *mut u64 as fmi3FMUState) }, fmi3Status_fmi3Error);
    assert!(last_message().contains("was not created by this instance"));
    // A NULL instance is an error, not a crash; freeing NULL does nothing.
    assert_eq!(unsafe { reset(std::ptr::null_mut()) }, fmi3Status_fmi3Error);
    unsafe { free_instance(std::ptr::null_mut()) };
    // After all of it the instance still runs, from the start, to the values of a fresh one.
    unsafe { reset(c) };
    initialise(c, None);
    assert_eq!(step(c, 0.0, 1e-3).0, fmi3Status_fmi3OK);
    let fresh = instantiate();
    initialise(fresh, None);
    step(fresh, 0.0, 1e-3);
    assert_eq!(get(c, &[fy]).1, get(fresh, &[fy]).1);
    unsafe { free_instance(c) };
    unsafe { free_instance(fresh) };
}

#[test]
fn a_state_of_fmi2s_step_failed_is_refused_by_fmi3() {
    // The two versions share the state format; stepFailed has no FMI 3.0 meaning.
    let c = instantiate();
    initialise(c, None);
    let mut state: fmi3FMUState = std::ptr::null_mut();
    unsafe { get_fmu_state(c, &mut state) };
    let mut size = 0;
    unsafe { serialized_fmu_state_size(c, state, &mut size) };
    let mut bytes = vec![0u8; size];
    unsafe { serialize_fmu_state(c, state, bytes.as_mut_ptr(), size) };
    let guid_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    assert_eq!(bytes[16 + guid_len], 2, "step mode");
    bytes[16 + guid_len] = 3;
    fmi_slave::state::reseal(&mut bytes);
    let mut restored: fmi3FMUState = std::ptr::null_mut();
    assert_eq!(unsafe { deserialize_fmu_state(c, bytes.as_ptr(), size, &mut restored) }, fmi3Status_fmi3Error);
    assert!(last_message().contains("invalid machine state 3"));
    unsafe { free_fmu_state(c, &mut state) };
    unsafe { free_instance(c) };
}

#[test]
fn errors_are_logged_even_with_their_category_switched_off() {
    // FMI 3.0 §2.3.1: "error logging is always enabled unless the logMessage callback function
    // pointer is NULL" (found by the fmi3_sequence fuzzer: fmi3SetDebugLogging could silence them).
    let c = instantiate();
    let category = c"logStatusError".as_ptr();
    assert_eq!(unsafe { set_debug_logging(c, false, 1, &category) }, fmi3Status_fmi3OK);
    assert_eq!(unsafe { set_debug_logging(c, false, 0, std::ptr::null()) }, fmi3Status_fmi3OK);
    last_message();
    assert_eq!(unsafe { terminate(c) }, fmi3Status_fmi3Error);
    assert!(last_message().contains("fmi3Terminate must not be called in state Instantiated"));
    unsafe { free_instance(c) };
}

#[test]
fn every_settable_float64_of_both_models_refuses_values_outside_its_range_and_not_finite() {
    // FMI 2.0's bad-value sweep (crates/fmu-faults/tests/hardening/bad_values.rs), through FMI 3.0.
    let mut cases = 0;
    for factory in MODELS {
        let info = (factory.info)();
        let name = CString::new("sweep").unwrap();
        let token = CString::new((factory.guid)()).unwrap();
        let c = unsafe {
            instantiate_co_simulation(
                MODELS,
                name.as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                Some(log_message),
                None,
            )
        };
        assert!(!c.is_null());
        for v in &info.variables {
            let fmi_slave::VariableType::Real { min, max, .. } = v.var_type else { continue };
            if !matches!(v.causality, fmi_slave::Causality::Parameter | fmi_slave::Causality::Input) {
                continue;
            }
            let outside = [min.map(f64::next_down), max.map(f64::next_up), Some(f64::NAN), Some(f64::INFINITY), Some(f64::NEG_INFINITY)];
            for value in outside.into_iter().flatten() {
                cases += 1;
                assert_eq!(unsafe { set_float64(c, &v.value_reference, 1, &value, 1) }, fmi3Status_fmi3Error, "{} = {value}", v.name);
                let message = last_message();
                assert!(message.contains(&v.name), "{} = {value}: {message}", v.name);
                assert_eq!(unsafe { reset(c) }, fmi3Status_fmi3OK);
            }
        }
        unsafe { free_instance(c) };
    }
    eprintln!("FMI 3.0 bad-value sweep: {cases} cases");
    assert!(cases > 300, "{cases} cases");
}

/// Model Exchange's calls through FMI 3.0 refuse NULL arrays, wrong lengths and non-finite values
/// by name, each on a fresh instance in continuous-time mode; the same calls with good arguments
/// answer fmi3OK.
#[test]
fn model_exchange_calls_refuse_bad_arguments_by_name() {
    let (name, token) = (CString::new("me-bad").unwrap(), CString::new(shutter::guid()).unwrap());
    let fresh = || {
        let c = unsafe {
            instantiate_model_exchange(
                MODELS,
                name.as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                std::ptr::null_mut(),
                Some(log_message),
            )
        };
        assert!(!c.is_null(), "{}", last_message());
        unsafe {
            assert_eq!(enter_initialization_mode(c, false, 0.0, 0.0, false, 0.0), fmi3Status_fmi3OK);
            assert_eq!(exit_initialization_mode(c), fmi3Status_fmi3OK);
            assert_eq!(enter_continuous_time_mode(c), fmi3Status_fmi3OK);
        }
        c
    };
    let info = shutter::model_info();
    let states = info.continuous_states();
    let n = states.len();
    let derivative = info.variables.iter().find(|v| v.derivative_of == Some(states[1])).unwrap().value_reference;
    let known = states[1];
    let mut x = vec![0.0; n + 1];
    type BadCall = Box<dyn Fn(fmi3Instance, &mut [f64]) -> fmi3Status>;
    let cases: Vec<(&str, BadCall)> = vec![
        ("continuousStates is NULL", Box::new(move |c, _| unsafe { set_continuous_states(c, std::ptr::null(), n) })),
        ("nx = 12, but the model has 11", Box::new(move |c, x| unsafe { set_continuous_states(c, x.as_ptr(), n + 1) })),
        (
            "values must be finite",
            Box::new(move |c, x| unsafe {
                x[0] = f64::NAN;
                set_continuous_states(c, x.as_ptr(), n)
            }),
        ),
        ("derivatives is NULL", Box::new(move |c, _| unsafe { get_continuous_state_derivatives(c, std::ptr::null_mut(), n) })),
        ("nominals is NULL", Box::new(move |c, _| unsafe { get_nominals_of_continuous_states(c, std::ptr::null_mut(), n) })),
        ("allowed a finite value", Box::new(move |c, _| unsafe { set_time(c, f64::INFINITY) })),
        (
            "sensitivity is NULL",
            Box::new(move |c, _| unsafe { get_directional_derivative(c, &derivative, 1, &known, 1, &1.0, 1, std::ptr::null_mut(), 1) }),
        ),
    ];
    for (words, call) in &cases {
        let c = fresh();
        x.iter_mut().for_each(|v| *v = 0.0);
        assert_eq!(call(c, &mut x), fmi3Status_fmi3Error, "{words}");
        assert!(last_message().contains(words), "{words}: {}", last_message());
        unsafe { free_instance(c) };
    }
    // Good arguments pass.
    let c = fresh();
    let mut out = vec![0.0; n];
    unsafe {
        assert_eq!(get_continuous_states(c, out.as_mut_ptr(), n), fmi3Status_fmi3OK);
        assert_eq!(set_continuous_states(c, out.as_ptr(), n), fmi3Status_fmi3OK);
        assert_eq!(get_continuous_state_derivatives(c, out.as_mut_ptr(), n), fmi3Status_fmi3OK);
        let mut sensitivity = 0.0;
        assert_eq!(get_directional_derivative(c, &derivative, 1, &known, 1, &1.0, 1, &mut sensitivity, 1), fmi3Status_fmi3OK);
        free_instance(c);
    }
}
