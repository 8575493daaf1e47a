//! The layer with a model of its own making, through both versions' entry points: what no model of
//! the project exercises (a settable Boolean), the log categories and what loggingOn switches, and
//! the messages for a value reference asked for with the wrong type. The layer knows nothing of
//! bearings; this model knows nothing but a switch and a counter.

mod toy;

use fmi_slave::fmi_sys::{fmi2::*, fmi3::*};
use fmi_slave::{fmi2, fmi3};
use std::cell::RefCell;
use std::ffi::{c_char, c_void, CStr, CString};
use toy::{guid, COUNT, MODELS, RATE, SWITCH};

thread_local! {
    /// (category, message) of every log call.
    static LOG: RefCell<Vec<(String, String)>> = const { RefCell::new(Vec::new()) };
}

fn take_log() -> Vec<(String, String)> {
    LOG.with(|l| std::mem::take(&mut *l.borrow_mut()))
}

unsafe extern "C" fn log3(_env: *mut c_void, _status: fmi3Status, category: fmi3String, message: fmi3String) {
    let text = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    LOG.with(|l| l.borrow_mut().push((text(category), text(message))));
}

fn fmi3_instance(logging_on: bool, resources: &str) -> fmi3Instance {
    let c = toy::fmi3_co_simulation(MODELS, guid(), Some(resources), logging_on, Some(log3));
    assert!(!c.is_null(), "{:?}", take_log());
    c
}

fn step3(c: fmi3Instance, t: f64) -> fmi3Status {
    let (mut a, mut b, mut e, mut last) = (false, false, false, 0.0);
    unsafe { fmi3::do_step(c, t, 1.0, true, &mut a, &mut b, &mut e, &mut last) }
}

#[test]
fn a_boolean_parameter_is_set_and_read_back_through_fmi3() {
    let c = fmi3_instance(false, "/resources/");
    for value in [true, false, true] {
        assert_eq!(unsafe { fmi3::set_boolean(c, &SWITCH, 1, &value, 1) }, fmi3Status_fmi3OK);
        let mut read = !value;
        assert_eq!(unsafe { fmi3::get_boolean(c, &SWITCH, 1, &mut read, 1) }, fmi3Status_fmi3OK);
        assert_eq!(read, value);
    }
    assert_eq!(unsafe { fmi3::enter_initialization_mode(c, false, 0.0, 0.0, false, 0.0) }, fmi3Status_fmi3OK);
    assert_eq!(unsafe { fmi3::exit_initialization_mode(c) }, fmi3Status_fmi3OK);
    // Tunable: it switches between steps, and the count follows.
    for (k, value) in [true, true, false, true].into_iter().enumerate() {
        assert_eq!(unsafe { fmi3::set_boolean(c, &SWITCH, 1, &value, 1) }, fmi3Status_fmi3OK);
        assert_eq!(step3(c, k as f64), fmi3Status_fmi3OK);
    }
    let mut count = 0.0;
    assert_eq!(unsafe { fmi3::get_float64(c, &COUNT, 1, &mut count, 1) }, fmi3Status_fmi3OK);
    assert_eq!(count, 3.0);
    unsafe { fmi3::free_instance(c) };
}

#[test]
fn a_boolean_parameter_is_set_and_read_back_through_fmi2() {
    let callbacks = toy::fmi2_callbacks();
    let (name, token) = (CString::new("toy").unwrap(), CString::new(guid()).unwrap());
    let c =
        unsafe { fmi2::instantiate(MODELS, name.as_ptr(), fmi2Type_fmi2CoSimulation, token.as_ptr(), std::ptr::null(), &callbacks, 0, 0) };
    assert!(!c.is_null());
    // fmi2Boolean is an int: any non-zero value is true, and reads give 1 or 0.
    for (value, wanted) in [(1, 1), (0, 0), (7, 1)] {
        assert_eq!(unsafe { fmi2::set_boolean(c, &SWITCH, 1, &value) }, fmi2Status_fmi2OK);
        let mut read = -1;
        assert_eq!(unsafe { fmi2::get_boolean(c, &SWITCH, 1, &mut read) }, fmi2Status_fmi2Error, "no reads before initialisation");
        assert_eq!(unsafe { fmi2::reset(c) }, fmi2Status_fmi2OK);
        assert_eq!(unsafe { fmi2::set_boolean(c, &SWITCH, 1, &value) }, fmi2Status_fmi2OK);
        assert_eq!(unsafe { fmi2::setup_experiment(c, 0, 0.0, 0.0, 0, 0.0) }, fmi2Status_fmi2OK);
        assert_eq!(unsafe { fmi2::enter_initialization_mode(c) }, fmi2Status_fmi2OK);
        assert_eq!(unsafe { fmi2::get_boolean(c, &SWITCH, 1, &mut read) }, fmi2Status_fmi2OK);
        assert_eq!(read, wanted, "set {value}");
        assert_eq!(unsafe { fmi2::reset(c) }, fmi2Status_fmi2OK);
    }
    unsafe { fmi2::free_instance(c) };
}

#[test]
fn messages_carry_their_category_and_logging_on_decides_what_is_sent() {
    // loggingOn = false: nothing for a call that succeeds; an error still says what it is.
    let quiet = fmi3_instance(false, "relative/resources/");
    let log = take_log();
    assert!(log.is_empty(), "{log:?}");
    assert_eq!(unsafe { fmi3::set_boolean(quiet, &SWITCH, 1, &true, 1) }, fmi3Status_fmi3OK);
    assert!(take_log().is_empty());
    assert_eq!(unsafe { fmi3::terminate(quiet) }, fmi3Status_fmi3Error);
    assert_eq!(
        take_log(),
        [("logStatusError".to_string(), "fmi3Terminate: fmi3Terminate must not be called in state Instantiated".to_string())]
    );
    unsafe { fmi3::free_instance(quiet) };
    take_log();
    // loggingOn = true: a trace of every call, and the warning that a relative resource path is
    // no path the FMU can use.
    let chatty = fmi3_instance(true, "relative/resources/");
    let log = take_log();
    assert!(
        log.contains(&(
            "logStatusWarning".into(),
            "fmi3InstantiateCoSimulation: resourcePath 'relative/resources/' is not an absolute path; continuing without resources".into()
        )),
        "{log:?}"
    );
    assert!(log.contains(&("logCalls".into(), "fmi3InstantiateCoSimulation: Toy instance 'toy'".into())), "{log:?}");
    assert_eq!(unsafe { fmi3::set_boolean(chatty, &SWITCH, 1, &true, 1) }, fmi3Status_fmi3OK);
    assert_eq!(take_log(), [("logCalls".to_string(), "fmi3SetBoolean: ok".to_string())]);
    unsafe { fmi3::free_instance(chatty) };
}

#[test]
fn a_value_reference_of_another_type_is_named_with_its_type() {
    let c = fmi3_instance(false, "/resources/");
    let mut out = 0.0;
    assert_eq!(unsafe { fmi3::get_float64(c, &SWITCH, 1, &mut out, 1) }, fmi3Status_fmi3Error);
    let log = take_log();
    assert!(log[0].1.ends_with("value reference 0 is 'switch', a Boolean variable, not a Float64"), "{log:?}");
    unsafe { fmi3::reset(c) };
    let mut int = 0;
    assert_eq!(unsafe { fmi3::get_int32(c, &COUNT, 1, &mut int, 1) }, fmi3Status_fmi3Error);
    let log = take_log();
    assert!(log[0].1.ends_with("value reference 1 is 'count', a Float64 variable, not an Int32 or Enumeration"), "{log:?}");
    unsafe { fmi3::free_instance(c) };
}

#[test]
fn fmi2_input_derivatives_are_for_inputs_of_order_one_and_up_with_finite_values() {
    let callbacks = toy::fmi2_callbacks();
    let (name, token) = (CString::new("toy").unwrap(), CString::new(guid()).unwrap());
    let c =
        unsafe { fmi2::instantiate(MODELS, name.as_ptr(), fmi2Type_fmi2CoSimulation, token.as_ptr(), std::ptr::null(), &callbacks, 0, 0) };
    let derivative = |vr: u32, order: i32, value: f64| unsafe { fmi2::set_real_input_derivatives(c, &vr, 1, &order, &value) };
    for (vr, order, value, wanted) in [
        (RATE, 1, 2.0, fmi2Status_fmi2OK),
        (RATE, 2, 0.5, fmi2Status_fmi2OK),
        (RATE, 0, 2.0, fmi2Status_fmi2Error),
        (RATE, -1, 2.0, fmi2Status_fmi2Error),
        (COUNT, 1, 2.0, fmi2Status_fmi2Error),
        (RATE, 1, f64::NAN, fmi2Status_fmi2Error),
    ] {
        assert_eq!(derivative(vr, order, value), wanted, "vr {vr}, order {order}, value {value}");
        unsafe { fmi2::reset(c) };
    }
    // An output is never set, in words that say why.
    let c3 = fmi3_instance(false, "/resources/");
    assert_eq!(unsafe { fmi3::set_float64(c3, &COUNT, 1, &1.0, 1) }, fmi3Status_fmi3Error);
    let log = take_log();
    assert!(log[0].1.ends_with("cannot set 'count': it is Output: computed by the model"), "{log:?}");
    unsafe { fmi3::free_instance(c3) };
    unsafe { fmi2::free_instance(c) };
}

#[test]
fn the_toys_fmi3_description_keeps_the_booleans_start_and_gives_time_no_undefined_unit() {
    let xml = toy::info().model_description_xml_fmi3();
    assert!(xml.contains(r#"<Boolean name="switch" valueReference="0" description="" causality="parameter" variability="tunable" initial="exact" start="false"/>"#), "{xml}");
    // The toy declares no units: `time` names none (it would be undefined).
    assert!(
        xml.contains(
            r#"<Float64 name="time" valueReference="3" description="simulation time" causality="independent" variability="continuous"/>"#
        ),
        "{xml}"
    );
    // With seconds declared, `time` is in them.
    let mut timed = toy::info().clone();
    timed.units.push(fmi_slave::UnitDefinition {
        name: "s".into(),
        base_unit: Some(fmi_slave::BaseUnit { s: 1, ..Default::default() }),
        display_units: vec![],
    });
    assert!(timed.model_description_xml_fmi3().contains(r#"causality="independent" variability="continuous" unit="s"/>"#));
}
