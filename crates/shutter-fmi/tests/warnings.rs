//! What the shutter FMU warns of (docs/warnings.md), called in-process through the fmi2* and fmi3*
//! functions as an importer calls them: an input set while the built-in stroke drives the shaft, an
//! input never set while it should drive it, parameters and a tolerance the run does not read. Each
//! warning comes once per instance, in `logStatusWarning` with status Warning, and the call still
//! returns OK; the order in which start values are set does not matter, and the defaults warn of
//! nothing.

use fmi_slave::fmi_sys::{fmi2::*, fmi3::*};
use fmi_slave::{fmi2, fmi3};
use shutter_fmi::{shutter, MODELS};
use std::cell::RefCell;
use std::collections::HashMap;
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::{Mutex, Once};

const STEP_S: f64 = 1e-3;
const STEPS: usize = 5;

fn vr(name: &str) -> u32 {
    shutter::model_info().variable_by_name(name).unwrap_or_else(|| panic!("{name}")).value_reference
}

/// A value an importer sets, by name: a Real (Float64) or an Integer (Enumeration).
#[derive(Debug, Clone, Copy)]
enum Value {
    Real(&'static str, f64),
    Integer(&'static str, i32),
}

use Value::{Integer, Real};

/// A warning as the importer received it: the category (FMI 2.0: the category the message was
/// filtered by, see `fmi2_warnings_are_in_their_category`) and the text.
type Warning = (String, String);

/// One FMI version seen from the importer.
trait Importer {
    fn set(&mut self, value: Value);
    /// The experiment (with a tolerance when given), initialisation with `values` set inside it.
    fn initialise(&mut self, tolerance: Option<f64>, values: &[Value]);
    /// `STEPS` steps from the current time, with `each` set before every one (a connected input).
    fn step(&mut self, each: &[Value]);
    fn reset(&mut self);
    /// The warnings logged since the last call, oldest first.
    fn warnings(&mut self) -> Vec<Warning>;
}

// ---- FMI 2.0 -----------------------------------------------------------------------------------

/// FMI 2.0's logger is variadic, which Rust cannot define: fmi-sys's C shim formats each message and
/// hands it to `log`, the instance name as target and the status as the level (Warning = Warn).
static FMI2_MESSAGES: Mutex<Option<HashMap<String, Vec<Logged>>>> = Mutex::new(None);

/// One FMI 2.0 message: the status as `log` names it, and the text.
type Logged = (log::Level, String);

struct Recorder;

impl log::Log for Recorder {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        let mut messages = FMI2_MESSAGES.lock().unwrap_or_else(|e| e.into_inner());
        messages
            .get_or_insert_with(HashMap::new)
            .entry(record.target().to_string())
            .or_default()
            .push((record.level(), record.args().to_string()));
    }
    fn flush(&self) {}
}

static RECORDER: Recorder = Recorder;

struct Fmi2 {
    c: fmi2Component,
    name: String,
    time: f64,
}

impl Fmi2 {
    fn new(name: &str) -> Self {
        static ONCE: Once = Once::new();
        ONCE.call_once(|| {
            log::set_logger(&RECORDER).expect("the only logger of this test");
            log::set_max_level(log::LevelFilter::Trace);
        });
        let callbacks = fmi2CallbackFunctions {
            logger: Some(fmi_slave::fmi_sys::fmi2::logger::callback_logger_handler),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let (instance, guid) = (CString::new(name).unwrap(), CString::new(shutter::guid()).unwrap());
        // loggingOn = false, as fmpy and most masters instantiate: FMI 2.0 keeps warnings on then.
        let c = unsafe {
            fmi2::instantiate(MODELS, instance.as_ptr(), fmi2Type_fmi2CoSimulation, guid.as_ptr(), std::ptr::null(), &callbacks, 0, 0)
        };
        assert!(!c.is_null());
        Self { c, name: name.to_string(), time: 0.0 }
    }

    fn messages(&self) -> Vec<Logged> {
        let mut messages = FMI2_MESSAGES.lock().unwrap_or_else(|e| e.into_inner());
        messages.get_or_insert_with(HashMap::new).remove(&self.name).unwrap_or_default()
    }

    fn set_debug_logging(&mut self, on: bool, category: &str) {
        let category = CString::new(category).unwrap();
        assert_eq!(unsafe { fmi2::set_debug_logging(self.c, on as i32, 1, &category.as_ptr()) }, fmi2Status_fmi2OK);
    }

    fn set_derivative(&mut self, slope: f64) {
        let status = unsafe { fmi2::set_real_input_derivatives(self.c, &vr("omega"), 1, &1, &slope) };
        assert_eq!(status, fmi2Status_fmi2OK, "{:?}", self.messages());
    }
}

impl Importer for Fmi2 {
    fn set(&mut self, value: Value) {
        let status = match value {
            Real(name, v) => unsafe { fmi2::set_real(self.c, &vr(name), 1, &v) },
            Integer(name, v) => unsafe { fmi2::set_integer(self.c, &vr(name), 1, &v) },
        };
        assert_eq!(status, fmi2Status_fmi2OK, "{value:?}: {:?}", self.messages());
    }

    fn initialise(&mut self, tolerance: Option<f64>, values: &[Value]) {
        let status = unsafe { fmi2::setup_experiment(self.c, tolerance.is_some() as i32, tolerance.unwrap_or(0.0), 0.0, 0, 0.0) };
        assert_eq!(status, fmi2Status_fmi2OK);
        assert_eq!(unsafe { fmi2::enter_initialization_mode(self.c) }, fmi2Status_fmi2OK);
        for v in values {
            self.set(*v);
        }
        assert_eq!(unsafe { fmi2::exit_initialization_mode(self.c) }, fmi2Status_fmi2OK, "{:?}", self.messages());
        self.time = 0.0;
    }

    fn step(&mut self, each: &[Value]) {
        for _ in 0..STEPS {
            for v in each {
                self.set(*v);
            }
            // The warning goes to the logger; the step itself is OK (docs/warnings.md).
            assert_eq!(unsafe { fmi2::do_step(self.c, self.time, STEP_S, 1) }, fmi2Status_fmi2OK, "{:?}", self.messages());
            self.time += STEP_S;
        }
    }

    fn reset(&mut self) {
        assert_eq!(unsafe { fmi2::reset(self.c) }, fmi2Status_fmi2OK);
    }

    fn warnings(&mut self) -> Vec<Warning> {
        // Everything the instance logged here is a warning (loggingOn = false leaves only the status
        // categories on, and nothing failed): a message of another level would be a bug.
        self.messages()
            .into_iter()
            .map(|(level, text)| {
                assert_eq!(level, log::Level::Warn, "{text}");
                ("logStatusWarning".to_string(), text)
            })
            .collect()
    }
}

impl Drop for Fmi2 {
    fn drop(&mut self) {
        unsafe { fmi2::free_instance(self.c) };
    }
}

// ---- FMI 3.0 -----------------------------------------------------------------------------------

thread_local! {
    /// (status, category, message) of every FMI 3.0 log call of this thread's instance.
    static FMI3_LOG: RefCell<Vec<(fmi3Status, String, String)>> = const { RefCell::new(Vec::new()) };
}

unsafe extern "C" fn log3(_env: *mut c_void, status: fmi3Status, category: fmi3String, message: fmi3String) {
    let text = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    FMI3_LOG.with(|l| l.borrow_mut().push((status, text(category), text(message))));
}

struct Fmi3 {
    c: fmi3Instance,
    time: f64,
}

impl Fmi3 {
    fn new() -> Self {
        let (name, token, resources) =
            (CString::new("shutter").unwrap(), CString::new(shutter::guid()).unwrap(), CString::new("/r/").unwrap());
        let c = unsafe {
            fmi3::instantiate_co_simulation(
                MODELS,
                name.as_ptr(),
                token.as_ptr(),
                resources.as_ptr(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                Some(log3),
                None,
            )
        };
        assert!(!c.is_null());
        // FMI 3.0 with loggingOn = false sends errors only; an importer asks for warnings by name.
        let category = CString::new("logStatusWarning").unwrap();
        assert_eq!(unsafe { fmi3::set_debug_logging(c, true, 1, &category.as_ptr()) }, fmi3Status_fmi3OK);
        Self { c, time: 0.0 }
    }
}

impl Importer for Fmi3 {
    fn set(&mut self, value: Value) {
        let status = match value {
            Real(name, v) => unsafe { fmi3::set_float64(self.c, &vr(name), 1, &v, 1) },
            Integer(name, v) => unsafe { fmi3::set_int64(self.c, &vr(name), 1, &(v as i64), 1) },
        };
        assert_eq!(status, fmi3Status_fmi3OK, "{value:?}: {:?}", self.warnings());
    }

    fn initialise(&mut self, tolerance: Option<f64>, values: &[Value]) {
        let status = unsafe { fmi3::enter_initialization_mode(self.c, tolerance.is_some(), tolerance.unwrap_or(0.0), 0.0, false, 0.0) };
        assert_eq!(status, fmi3Status_fmi3OK);
        for v in values {
            self.set(*v);
        }
        assert_eq!(unsafe { fmi3::exit_initialization_mode(self.c) }, fmi3Status_fmi3OK);
        self.time = 0.0;
    }

    fn step(&mut self, each: &[Value]) {
        for _ in 0..STEPS {
            for v in each {
                self.set(*v);
            }
            let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
            let status = unsafe { fmi3::do_step(self.c, self.time, STEP_S, true, &mut event, &mut terminate, &mut early, &mut last) };
            assert_eq!(status, fmi3Status_fmi3OK);
            self.time += STEP_S;
        }
    }

    fn reset(&mut self) {
        assert_eq!(unsafe { fmi3::reset(self.c) }, fmi3Status_fmi3OK);
    }

    fn warnings(&mut self) -> Vec<Warning> {
        FMI3_LOG
            .with(|l| std::mem::take(&mut *l.borrow_mut()))
            .into_iter()
            .map(|(status, category, text)| {
                assert_eq!(status, fmi3Status_fmi3Warning, "{category}: {text}");
                (category, text)
            })
            .collect()
    }
}

impl Drop for Fmi3 {
    fn drop(&mut self) {
        unsafe { fmi3::free_instance(self.c) };
    }
}

// ---- the cases, on both versions -----------------------------------------------------------------

/// Runs `case` on an FMI 2.0 and an FMI 3.0 instance; the FMI 2.0 instance is named after the case
/// (the log recorder is shared by the test threads).
fn on_both(name: &str, case: impl Fn(&mut dyn Importer)) {
    case(&mut Fmi2::new(name));
    case(&mut Fmi3::new());
}

/// The one warning of a run, checked for its category, or a failure listing what was logged.
fn single(warnings: Vec<Warning>) -> String {
    assert_eq!(warnings.len(), 1, "{warnings:#?}");
    let (category, text) = warnings.into_iter().next().unwrap();
    assert_eq!(category, "logStatusWarning", "{text}");
    text
}

const OMEGA: Value = Real("omega", 0.75);
const FROM_INPUT: Value = Integer("drive.source", 0);

#[test]
fn omega_set_while_the_stroke_drives_is_warned_of_once() {
    on_both("ignored omega", |fmu| {
        // Set in initialisation, and again before every step as a connected input is.
        fmu.initialise(None, &[OMEGA]);
        fmu.step(&[OMEGA]);
        fmu.step(&[Real("omega", 1.0)]);
        let text = single(fmu.warnings());
        assert!(
            text.ends_with(
                "ExitInitializationMode: the input omega = 0.75 rad/s is ignored: drive.source = 1, the built-in trapezoid stroke \
             of the drive.* parameters drives the shaft and does not read the input; to drive the shaft from omega, set \
             drive.source = 0"
            ),
            "{text}"
        );
    });
}

#[test]
fn omega_first_set_while_stepping_is_warned_of_at_that_step() {
    on_both("ignored omega while stepping", |fmu| {
        // An input that is 0 at first (its start value: nothing to tell) and moves later.
        fmu.initialise(None, &[Real("omega", 0.0)]);
        fmu.step(&[Real("omega", 0.0)]);
        assert_eq!(fmu.warnings(), []);
        fmu.step(&[Real("omega", -0.5)]);
        let text = single(fmu.warnings());
        assert!(text.contains("DoStep: the input omega = -0.5 rad/s is ignored: drive.source = 1"), "{text}");
    });
}

#[test]
fn the_input_with_drive_source_0_is_not_warned_of_in_either_order_of_setting() {
    let cases: [(&str, [Value; 2]); 2] = [("omega, then the source", [OMEGA, FROM_INPUT]), ("the source, then omega", [FROM_INPUT, OMEGA])];
    for (order, values) in cases {
        on_both(order, |fmu| {
            fmu.initialise(None, &values);
            fmu.step(&[OMEGA]);
            assert_eq!(fmu.warnings(), [], "{order}");
        });
        // fmpy applies start values before fmi2EnterInitializationMode too (in Instantiated).
        on_both(&format!("{order}, before initialisation"), |fmu| {
            for v in values {
                fmu.set(v);
            }
            fmu.initialise(None, &[]);
            fmu.step(&[]);
            assert_eq!(fmu.warnings(), [], "{order}");
        });
    }
}

#[test]
fn the_defaults_with_nothing_set_warn_of_nothing() {
    on_both("defaults", |fmu| {
        fmu.initialise(None, &[]);
        fmu.step(&[]);
        fmu.step(&[]);
        assert_eq!(fmu.warnings(), []);
    });
}

#[test]
fn the_input_source_without_an_input_is_warned_of_once_at_the_first_step() {
    on_both("omega never set", |fmu| {
        fmu.initialise(None, &[FROM_INPUT]);
        assert_eq!(fmu.warnings(), [], "a master sets its inputs after initialisation, before the first step");
        fmu.step(&[]);
        fmu.step(&[]);
        let text = single(fmu.warnings());
        assert!(
            text.ends_with(
                "DoStep: drive.source = 0 (the input omega drives the shaft), but omega has never been set: the shaft stays at \
             omega's start value, 0 rad/s; connect omega, or set drive.source = 1 for the built-in stroke"
            ),
            "{text}"
        );
    });
    // Set to its start value is set: the master wrote it, the shaft is meant to stand.
    on_both("omega set to 0", |fmu| {
        fmu.initialise(None, &[FROM_INPUT]);
        fmu.step(&[Real("omega", 0.0)]);
        assert_eq!(fmu.warnings(), []);
    });
}

#[test]
fn a_reset_rearms_the_warning_and_a_new_run_gets_it_once_again() {
    on_both("reset", |fmu| {
        fmu.initialise(None, &[OMEGA]);
        fmu.step(&[]);
        assert!(single(fmu.warnings()).contains("omega = 0.75 rad/s is ignored"));
        fmu.reset();
        fmu.initialise(None, &[FROM_INPUT, OMEGA]);
        fmu.step(&[]);
        assert_eq!(fmu.warnings(), [], "after the reset, with the input source");
        fmu.reset();
        fmu.initialise(None, &[OMEGA]);
        fmu.step(&[OMEGA]);
        assert!(single(fmu.warnings()).contains("omega = 0.75 rad/s is ignored"));
    });
}

#[test]
fn the_derivative_of_omega_set_while_the_stroke_drives_is_warned_of() {
    let mut fmu = Fmi2::new("ignored derivative");
    fmu.initialise(None, &[]);
    fmu.set_derivative(2.0);
    fmu.step(&[]);
    let text = single(fmu.warnings());
    assert!(text.contains("fmi2DoStep: the derivative of the input omega (2 rad/s²) is ignored: drive.source = 1"), "{text}");
}

#[test]
fn fmi2_warnings_are_in_their_category() {
    // Switched off by its category, the warning is not sent: it was sent under logStatusWarning.
    let mut fmu = Fmi2::new("category off");
    fmu.set_debug_logging(false, "logStatusWarning");
    fmu.initialise(None, &[OMEGA]);
    fmu.step(&[]);
    assert_eq!(fmu.messages(), []);
    let mut fmu = Fmi2::new("category on");
    fmu.set_debug_logging(false, "logStatusDiscard");
    fmu.initialise(None, &[OMEGA]);
    fmu.step(&[]);
    assert_eq!(fmu.messages().len(), 1);
}

#[test]
fn parameters_the_run_does_not_read_are_warned_of_at_the_end_of_initialisation() {
    on_both("unread parameters", |fmu| {
        fmu.initialise(None, &[Real("drive.accel_time", 0.02), FROM_INPUT, OMEGA, Real("drive.hold_time", 1.0)]);
        let warnings = fmu.warnings();
        let texts: Vec<&str> = warnings.iter().map(|(_, t)| t.as_str()).collect();
        assert_eq!(warnings.len(), 2, "{texts:#?}");
        for (text, name) in texts.iter().zip(["drive.accel_time = 0.02", "drive.hold_time = 1"]) {
            assert!(
                text.ends_with(&format!(
                    "ExitInitializationMode: {name} is not used: drive.source = 0 (the input omega drives the shaft) and only \
                     the built-in stroke (drive.source = 1) reads it"
                )),
                "{text}"
            );
        }
        fmu.step(&[]);
        assert_eq!(fmu.warnings(), [], "once");
    });
    on_both("tolerance with rk4", |fmu| {
        fmu.initialise(None, &[Integer("solver.method", 1), Real("solver.max_step", 1e-4), Real("solver.tolerance", 1e-7)]);
        let text = single(fmu.warnings());
        assert!(
            text.ends_with(
                "solver.tolerance = 0.0000001 is not used: solver.method = rk4 steps by solver.max_step = 0.0001 s and reads no \
                 tolerance (adaptive or rosenbrock do)"
            ),
            "{text}"
        );
    });
    on_both("ripple shape without a ripple", |fmu| {
        fmu.initialise(None, &[Real("drive.ripple_order", 3.0)]);
        assert!(
            single(fmu.warnings()).ends_with("drive.ripple_order = 3 is not used: drive.ripple_amplitude = 0: there is no ripple to shape")
        );
    });
    // What each mode reads, set: nothing to tell.
    on_both("read parameters", |fmu| {
        let values = [Real("drive.accel_time", 0.02), Integer("solver.method", 1), Real("solver.max_step", 1e-4)];
        fmu.initialise(None, &values);
        fmu.step(&[]);
        assert_eq!(fmu.warnings(), []);
    });
}

#[test]
fn a_tolerance_of_the_experiment_other_than_the_solvers_is_warned_of() {
    on_both("tolerance", |fmu| {
        fmu.initialise(Some(1e-6), &[]);
        let text = single(fmu.warnings());
        assert!(
            text.ends_with(
                "the experiment's tolerance 1e-6 is not used: the solver's relative tolerance is the parameter solver.tolerance \
                 = 1e-9; set that instead"
            ),
            "{text}"
        );
    });
    on_both("the solver's tolerance", |fmu| {
        fmu.initialise(Some(1e-7), &[Real("solver.tolerance", 1e-7)]);
        assert_eq!(fmu.warnings(), []);
    });
}
