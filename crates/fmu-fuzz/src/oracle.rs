#![allow(non_upper_case_globals)] // bindgen names the fmi2Type constants fmi2Type_fmi2CoSimulation etc.

//! The oracle: an instance as the harness tracks it, from the standard's state table
//! (`fmi2_host::standard`) and the statuses the slave returns, and the checks every call's answer
//! must pass. A failed check panics: that is a finding.

use crate::capture::{self, Message};
use crate::models::{bounds, models, Model};
use fmi2_host::standard::{state_after_failure, Function, State};
use fmi2_host::{status_name, DISCARD, ERROR, FATAL, OK, WARNING};
use fmi_slave::fmi2 as ffi;
use fmi_slave::fmi_sys::fmi2::*;
use fmi_slave::Variable;
use std::ffi::CStr;

/// What the harness knows of a call's arguments, besides the state it is made in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Expect {
    /// Nothing can make it fail in a state that allows it: fmi2OK (or fmi2Warning) is due.
    Succeed,
    /// An argument is invalid for certain (a NULL array, an unknown value reference, a step off
    /// the communication point ...): fmi2Error is due.
    Fail,
    /// Valid as far as an importer can tell, but the model may still refuse it.
    Either,
}

/// Which status categories are on, as far as the harness can tell (None: it cannot, e.g. after
/// an fmi2SetDebugLogging that failed half way). A message is required only where one is on.
#[derive(Debug, Clone)]
pub struct Logging {
    categories: Vec<(String, Option<bool>)>,
}

/// The category FMI 2.0 recommends for messages of a status.
fn category(status: fmi2Status) -> Option<&'static str> {
    match status {
        WARNING => Some("logStatusWarning"),
        DISCARD => Some("logStatusDiscard"),
        ERROR => Some("logStatusError"),
        FATAL => Some("logStatusFatal"),
        _ => None,
    }
}

/// The level fmi-sys's logger gives a message of that status.
fn level(status: fmi2Status) -> log::Level {
    match status {
        WARNING => log::Level::Warn,
        DISCARD => log::Level::Trace,
        OK => log::Level::Info,
        _ => log::Level::Error,
    }
}

impl Logging {
    /// Right after fmi2Instantiate the status categories are on: an FMU explains its errors
    /// unless told not to; debug categories are not checked.
    pub fn new(model: &Model) -> Self {
        let categories =
            model.info.log_categories.iter().map(|c| (c.name.clone(), c.name.starts_with("logStatus").then_some(true))).collect();
        Logging { categories }
    }

    /// Whether a call returning `status` must have logged a message.
    pub fn requires_message(&self, status: fmi2Status) -> bool {
        let Some(name) = category(status) else { return false };
        // A category the model does not declare cannot be switched off.
        self.categories.iter().find(|(n, _)| n == name).is_none_or(|(_, on)| *on == Some(true))
    }

    /// Sets the named categories (all of them for an empty list) to `on`.
    pub fn set(&mut self, names: &[String], on: Option<bool>) {
        for (name, state) in &mut self.categories {
            if names.is_empty() || names.contains(name) {
                *state = on;
            }
        }
    }
}

/// What an FMU state restores, as far as the harness knows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    /// The machine state it holds; None when it holds none that can be restored.
    pub state: Option<State>,
    pub time: f64,
    pub last_ok: Option<f64>,
    pub stop: Option<f64>,
    /// Whether parameters or input derivatives may differ from their start values (see
    /// `Instance::dirty`).
    pub dirty: bool,
    /// Whether it is exactly what the slave handed out (GetFMUstate, or such a state serialized
    /// and deserialized unchanged): then restoring it cannot fail.
    pub trusted: bool,
}

/// Panics unless `status` is one of the statuses of a synchronous slave and not fmi2Fatal.
pub fn check_status(f: Function, status: fmi2Status, messages: &[Message]) {
    assert!(
        matches!(status, OK | WARNING | DISCARD | ERROR | FATAL),
        "{}: returned {status}, which is no status of a synchronous slave",
        f.c_name()
    );
    assert!(status != FATAL, "{}: fmi2Fatal, so the layer caught a panic or found itself corrupt: {:?}", f.c_name(), texts(messages));
}

fn texts(messages: &[Message]) -> Vec<&str> {
    messages.iter().map(|m| m.text.as_str()).collect()
}

/// A value `f` read with fmi2OK, as a Real: finite, and within its variable's declared [min, max]
/// (FMI 2.0 §2.2.7: "variable Value ≥ min", "≤ max").
pub fn check_value(f: Function, v: &Variable, value: f64) {
    let (lo, hi) = bounds(v);
    assert!(value.is_finite(), "{}: {} = {value} with fmi2OK", f.c_name(), v.name);
    assert!(lo <= value && value <= hi, "{}: {} = {value} with fmi2OK, outside its declared [{lo}, {hi}]", f.c_name(), v.name);
}

/// Whether to print every call and its answer to stderr (`FMU_FUZZ_TRACE=1`), to read what an
/// input does when triaging a finding.
pub fn tracing() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| std::env::var_os("FMU_FUZZ_TRACE").is_some_and(|v| v == "1"))
}

/// Calls `body` with a NULL instance: fmi2Error is the only answer (and there is no logger to
/// explain it with).
pub fn call_without_instance(f: Function, body: impl FnOnce(fmi2Component) -> fmi2Status) {
    let (status, messages) = capture::during(|| body(std::ptr::null_mut()));
    if tracing() {
        eprintln!("(NULL) {} -> {}", f.c_name(), status_name(status));
    }
    check_status(f, status, &messages);
    assert_eq!(status, ERROR, "{} with a NULL instance returned {}", f.c_name(), status_name(status));
}

/// An fmi2Instantiate call, as pointers or NULL.
pub struct Request<'a> {
    pub name: Option<&'a CStr>,
    pub kind: fmi2Type,
    pub guid: Option<&'a CStr>,
    pub resource: Option<&'a CStr>,
    /// Whether `resource` is something the FMU cannot use (not a file URI): it must warn.
    pub bad_resource: bool,
    pub callbacks: Option<&'a fmi2CallbackFunctions>,
    pub visible: bool,
    pub logging_on: bool,
}

thread_local! {
    static WORK: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// The model work (right-hand-side evaluations, pointing steps: `fmi_slave::Slave::work`) the
/// steps this thread made have cost so far: what the corpus replay bounds, the same on any machine.
pub fn work_done() -> u64 {
    WORK.with(|w| w.get())
}

/// Adds model work done outside [`Instance::call`] (the FMI 3.0 harness's calls).
pub fn count_work(units: u64) {
    WORK.with(|w| w.set(w.get() + units));
}

fn model_work(component: fmi2Component) -> u64 {
    // SAFETY: the harness's instances hold a live component from fmi2Instantiate, which is the
    // layer's `Instance` (fmi_slave::fmi2 hands out Box<Instance> pointers).
    unsafe { (*(component as *const fmi_slave::instance::Instance)).work() }
}

/// An instance of the slave and what the harness tracks of it. Dropping it frees it.
pub struct Instance {
    pub component: fmi2Component,
    pub model: &'static Model,
    /// Unique per instantiation within one input: FMU states remember their owner by it.
    pub id: u64,
    /// As the logger reports it.
    pub name: String,
    pub state: State,
    /// The communication point: where the next fmi2DoStep starts.
    pub time: f64,
    /// The end of the last successful step, once there was one.
    pub last_ok: Option<f64>,
    pub stop: Option<f64>,
    /// Whether a parameter or an input derivative was changed: the model may then be arbitrarily
    /// stiff or fast, and each simulated second arbitrarily expensive (see the step budget).
    pub dirty: bool,
    pub logging: Logging,
}

fn ptr_or_null(s: Option<&CStr>) -> fmi2String {
    s.map_or(std::ptr::null(), CStr::as_ptr)
}

impl Instance {
    /// fmi2Instantiate: valid arguments must give an instance, invalid ones NULL and, when there
    /// is a logger to tell, a message.
    pub fn instantiate(request: &Request, id: u64) -> Option<Instance> {
        let model = models().iter().find(|m| request.guid.is_some_and(|g| g.to_bytes() == m.guid.as_bytes()));
        let has_logger = request.callbacks.is_some_and(|c| c.logger.is_some());
        let name = request.name.map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let offered = |kind| match kind {
            fmi2Type_fmi2CoSimulation => true,
            fmi2Type_fmi2ModelExchange => model.is_some_and(|m| m.info.capabilities.model_exchange),
            _ => false,
        };
        let valid = has_logger && !name.is_empty() && model.is_some() && offered(request.kind);
        let (component, messages) = capture::during(|| {
            // SAFETY: every pointer is NULL or points to a live NUL-terminated string or callback
            // struct for the duration of the call (the slave copies what it keeps).
            unsafe {
                ffi::instantiate(
                    shutter_fmi::MODELS,
                    ptr_or_null(request.name),
                    request.kind,
                    ptr_or_null(request.guid),
                    ptr_or_null(request.resource),
                    request.callbacks.map_or(std::ptr::null(), |c| c as *const _),
                    request.visible as fmi2Boolean,
                    request.logging_on as fmi2Boolean,
                )
            }
        });
        if tracing() {
            eprintln!("fmi2Instantiate('{name}', {}, {:?}) -> {component:?} {:?}", request.kind, request.guid, texts(&messages));
        }
        let logged = |level: log::Level| messages.iter().any(|m| m.level == level && m.instance == name);
        if !valid {
            if !component.is_null() {
                // SAFETY: returned by fmi2Instantiate just now, freed once.
                unsafe { ffi::free_instance(component) };
                panic!("fmi2Instantiate accepted invalid arguments (name '{name}', type {}, GUID {:?})", request.kind, request.guid);
            }
            assert!(!has_logger || logged(log::Level::Error), "fmi2Instantiate refused without a message: {:?}", texts(&messages));
            return None;
        }
        assert!(!component.is_null(), "fmi2Instantiate refused valid arguments: {:?}", texts(&messages));
        if request.kind == fmi2Type_fmi2ModelExchange {
            // The sequences follow Co-Simulation's state machine: a Model Exchange instance is
            // checked to be made, and freed.
            // SAFETY: returned by fmi2Instantiate just now, freed once.
            unsafe { ffi::free_instance(component) };
            return None;
        }
        let model = model.expect("valid, so the GUID is known");
        let warned = logged(log::Level::Warn);
        // Built first, so that it is freed if a check below panics.
        let instance = Instance {
            component,
            model,
            id,
            name,
            state: State::Instantiated,
            time: 0.0,
            last_ok: None,
            stop: None,
            dirty: false,
            logging: Logging::new(model),
        };
        assert!(!request.bad_resource || warned, "fmi2Instantiate ignored an unusable fmuResourceLocation silently");
        Some(instance)
    }

    /// Makes one call and checks its answer against the state table, `expect` and the logging
    /// rules; moves the tracked state as the standard says the answer does. Returns the status.
    pub fn call(&mut self, f: Function, expect: Expect, body: impl FnOnce(fmi2Component) -> fmi2Status) -> fmi2Status {
        let before = self.state;
        let component = self.component;
        let work_before = (f == Function::DoStep).then(|| model_work(component));
        let (status, messages) = capture::during(|| body(component));
        if let Some(work_before) = work_before {
            WORK.with(|w| w.set(w.get() + model_work(component).saturating_sub(work_before)));
        }
        let name = f.c_name();
        if tracing() {
            eprintln!("{} {name} in {before:?} -> {} {:?}", self.name, status_name(status), texts(&messages));
        }
        check_status(f, status, &messages);
        if !f.allowed(before) {
            assert_eq!(status, ERROR, "{name} is not allowed in {before:?}, yet it returned {}", status_name(status));
        } else {
            match expect {
                Expect::Succeed => assert!(
                    status == OK || status == WARNING,
                    "{name} in {before:?} with valid arguments returned {}: {:?}",
                    status_name(status),
                    texts(&messages)
                ),
                Expect::Fail => {
                    assert_eq!(status, ERROR, "{name} in {before:?} with invalid arguments returned {}", status_name(status))
                }
                Expect::Either => {}
            }
        }
        if status == DISCARD {
            // FMI 2.0 §2.1.3: a co-simulation slave discards a step, or status information it
            // cannot give.
            assert!(
                matches!(
                    f,
                    Function::DoStep
                        | Function::GetStatus
                        | Function::GetRealStatus
                        | Function::GetIntegerStatus
                        | Function::GetBooleanStatus
                        | Function::GetStringStatus
                ),
                "{name} returned fmi2Discard"
            );
        }
        if self.logging.requires_message(status) {
            assert!(
                messages.iter().any(|m| m.instance == self.name && m.level == level(status)),
                "{name} in {before:?} returned {} without a message (logged: {messages:?})",
                status_name(status)
            );
        }
        self.state = match status {
            OK | WARNING => f.next_state(before),
            DISCARD if f == Function::DoStep => State::StepFailed,
            DISCARD => before,
            _ => state_after_failure(before, status),
        };
        status
    }

    /// What an FMU state taken now holds.
    pub fn record(&self) -> Record {
        Record { state: Some(self.state), time: self.time, last_ok: self.last_ok, stop: self.stop, dirty: self.dirty, trusted: true }
    }

    /// Takes over what a successfully set FMU state holds.
    pub fn restore(&mut self, record: &Record) {
        self.state = record.state.expect("a state without a machine state cannot be set");
        self.time = record.time;
        self.last_ok = record.last_ok;
        self.stop = record.stop;
        self.dirty = record.dirty;
    }

    /// The model's start values, as after fmi2Instantiate (fmi2Reset).
    pub fn reset(&mut self) {
        self.time = 0.0;
        self.last_ok = None;
        self.stop = None;
        self.dirty = false;
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the component came from fmi2Instantiate and is freed exactly once, here.
        unsafe { ffi::free_instance(self.component) }
    }
}

/// The oracle must be able to fail: each test feeds it an answer a correct slave never gives.
#[cfg(test)]
mod tests {
    use super::*;
    use crate::state_bytes::{drive, instance, Stage};
    use std::panic::{catch_unwind, AssertUnwindSafe};

    /// The message of the panic `f` raises; fails the test if it raises none.
    fn finding(f: impl FnOnce()) -> String {
        let payload = catch_unwind(AssertUnwindSafe(f)).expect_err("the oracle accepted a wrong answer");
        payload.downcast_ref::<String>().cloned().or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_default()
    }

    fn shutter(stage: Stage) -> Instance {
        capture::install();
        let mut i = instance(&models()[0], c"oracle-test", 1);
        drive(&mut i, stage);
        i
    }

    #[test]
    fn a_call_the_state_table_forbids_must_fail() {
        let mut i = shutter(Stage::Initialized);
        // The tracker is told a wrong state: the slave, really in StepComplete, accepts the step.
        i.state = State::Instantiated;
        let message = finding(|| {
            i.call(Function::DoStep, Expect::Either, |c| unsafe { ffi::do_step(c, 0.0, 1e-3, 0) });
        });
        assert!(message.contains("not allowed in Instantiated"), "{message}");
    }

    #[test]
    fn an_allowed_call_moves_the_tracked_state_as_the_table_says() {
        let mut i = shutter(Stage::Instantiated);
        i.call(Function::SetupExperiment, Expect::Either, |c| unsafe { ffi::setup_experiment(c, 0, 0.0, 0.0, 0, 0.0) });
        assert_eq!(i.state, State::Instantiated);
        i.call(Function::EnterInitializationMode, Expect::Either, |c| unsafe { ffi::enter_initialization_mode(c) });
        assert_eq!(i.state, State::InitializationMode);
        // An illegal call: fmi2Error, with a message, and the error state.
        i.call(Function::DoStep, Expect::Either, |c| unsafe { ffi::do_step(c, 0.0, 1e-3, 0) });
        assert_eq!(i.state, State::Error);
    }

    #[test]
    fn fatal_and_unknown_statuses_are_findings() {
        let mut i = shutter(Stage::Initialized);
        assert!(finding(|| {
            i.call(Function::GetReal, Expect::Either, |_| FATAL);
        })
        .contains("fmi2Fatal"));
        let mut i = shutter(Stage::Initialized);
        assert!(finding(|| {
            i.call(Function::GetReal, Expect::Either, |_| 7);
        })
        .contains("no status"));
    }

    #[test]
    fn an_error_needs_a_message_unless_errors_were_silenced() {
        let mut i = shutter(Stage::Initialized);
        // A status made up without calling the slave: nothing was logged.
        assert!(finding(|| {
            i.call(Function::GetReal, Expect::Either, |_| ERROR);
        })
        .contains("without a message"));
        let mut i = shutter(Stage::Initialized);
        i.call(Function::SetDebugLogging, Expect::Succeed, |c| unsafe {
            ffi::set_debug_logging(c, 0, 1, [c"logStatusError".as_ptr()].as_ptr())
        });
        i.logging.set(&["logStatusError".into()], Some(false));
        i.call(Function::GetReal, Expect::Either, |_| ERROR);
        assert_eq!(i.state, State::Error);
    }

    #[test]
    fn answers_against_the_arguments_are_findings() {
        let mut i = shutter(Stage::Initialized);
        assert!(finding(|| {
            i.call(Function::GetReal, Expect::Fail, |_| OK);
        })
        .contains("invalid arguments"));
        let mut i = shutter(Stage::Initialized);
        assert!(finding(|| {
            i.call(Function::Terminate, Expect::Succeed, |c| unsafe { ffi::enter_initialization_mode(c) });
        })
        .contains("valid arguments"));
        let mut i = shutter(Stage::Initialized);
        assert!(finding(|| {
            i.call(Function::SetReal, Expect::Either, |_| DISCARD);
        })
        .contains("fmi2Discard"));
    }

    #[test]
    fn values_must_be_finite_and_within_their_bounds() {
        let model = &models()[0];
        let omega =
            model.variable(shutter_fmi::shutter::value_reference("omega").expect("the input"), fmi_slave::BaseType::Real).expect("a Real");
        check_value(Function::GetReal, omega, 1.0);
        assert!(finding(|| check_value(Function::GetReal, omega, f64::NAN)).contains("= NaN"));
        assert!(finding(|| check_value(Function::GetReal, omega, 1e3)).contains("outside its declared"));
    }

    #[test]
    fn invalid_instantiation_arguments_must_be_refused_with_a_message() {
        capture::install();
        let callbacks = fmi2_host::callbacks();
        let request = Request {
            name: Some(c"wrong-guid"),
            kind: fmi2Type_fmi2CoSimulation,
            guid: Some(c"{00000000-0000-0000-0000-000000000000}"),
            resource: None,
            bad_resource: false,
            callbacks: Some(&callbacks),
            visible: false,
            logging_on: false,
        };
        assert!(Instance::instantiate(&request, 1).is_none());
    }
}
