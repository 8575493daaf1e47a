//! One Co-Simulation instance, whichever FMI version drives it: the state machine (FMI 2.0 §4.2.4,
//! FMI 3.0 §4.2), value-reference dispatch, logging through the importer's callback, and FMU states.
//! What the versions do differently (function names, which call is allowed in which state, where a
//! discarded step leaves the instance, FMI 3.0's independent variable) is data: an [`Api`].

use crate::description::{BaseType, Causality, LogCategory, ModelInfo, Phase, VariableType};
use crate::lookup::VariableLookup;
use crate::slave::{EventUpdate, Exchange, Slave, Snapshot, StepFailure};
use crate::state::{self, LayerState};
use fmi_sys::{fmi2, fmi3};
// An ordered set: its behaviour does not depend on a random hash seed, which keeps fuzzing coverage
// reproducible; an instance holds a few states.
use std::collections::BTreeSet;
use std::ffi::{c_void, CString};

/// The status of a call. FMI 2.0 and 3.0 number them alike (fmi2Pending, never returned here, aside).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
}

impl Status {
    pub fn fmi2(self) -> fmi2::fmi2Status {
        self as fmi2::fmi2Status
    }

    pub fn fmi3(self) -> fmi3::fmi3Status {
        self as fmi3::fmi3Status
    }
}

/// States of the state machine. FMI 3.0 calls StepComplete "Step Mode" and has no StepFailed; its
/// error state is Terminated, which lets through what Error lets through here. A slave that never
/// runs asynchronously never enters stepInProgress or stepCanceled (FMI 2.0), one without event
/// mode, clocks or intermediate update never enters those modes (FMI 3.0 Co-Simulation). Event Mode
/// and Continuous-Time Mode are Model Exchange's, where the importer's solver integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum FsmState {
    Instantiated = 0,
    InitializationMode = 1,
    StepComplete = 2,
    StepFailed = 3,
    Terminated = 4,
    Error = 5,
    Fatal = 6,
    EventMode = 7,
    ContinuousTimeMode = 8,
}

impl FsmState {
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => Self::Instantiated,
            1 => Self::InitializationMode,
            2 => Self::StepComplete,
            3 => Self::StepFailed,
            4 => Self::Terminated,
            5 => Self::Error,
            6 => Self::Fatal,
            7 => Self::EventMode,
            8 => Self::ContinuousTimeMode,
            _ => return None,
        })
    }

    fn bit(self) -> u16 {
        1 << (self as u8)
    }
}

/// Sets of states (bit i: [`FsmState`] i) in which a call is allowed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Allowed {
    /// Everything but the fatal state: logging, reset, FMU states.
    pub not_fatal: u16,
    /// Setting up the experiment and entering initialization.
    pub setup: u16,
    pub exit_init: u16,
    pub terminate: u16,
    pub get: u16,
    pub set: u16,
    /// Setting Integers, Booleans and Strings: FMI 2.0's Model Exchange forbids it in
    /// continuous-time mode, where only Reals (the continuous inputs) change.
    pub set_discrete: u16,
    pub do_step: u16,
    pub output_derivatives: u16,
    /// FMI 2.0's fmi2Get*Status.
    pub status: u16,
    /// Model Exchange: fmiEnterEventMode, the event update, fmiEnterContinuousTimeMode,
    /// fmiCompletedIntegratorStep, fmiSetTime, fmiSetContinuousStates.
    pub enter_event_mode: u16,
    pub update_discrete_states: u16,
    pub enter_continuous_time_mode: u16,
    pub completed_integrator_step: u16,
    pub set_time: u16,
    pub set_continuous_states: u16,
    /// Reading the continuous states and the event indicators; the derivatives; the nominals.
    pub get_continuous_states: u16,
    pub get_derivatives: u16,
    pub get_nominals: u16,
}

const fn mask(states: &[FsmState]) -> u16 {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= 1 << (states[i] as u8);
        i += 1;
    }
    m
}

/// The name of each call, for messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Names {
    pub instantiate: &'static str,
    pub free_instance: &'static str,
    pub set_debug_logging: &'static str,
    /// Where the experiment (start, stop, tolerance) is given.
    pub setup_experiment: &'static str,
    pub enter_initialization_mode: &'static str,
    pub exit_initialization_mode: &'static str,
    pub terminate: &'static str,
    pub reset: &'static str,
    pub set_real_input_derivatives: &'static str,
    pub do_step: &'static str,
    pub get_fmu_state: &'static str,
    pub set_fmu_state: &'static str,
    pub free_fmu_state: &'static str,
    pub serialized_size: &'static str,
    pub serialize: &'static str,
    pub deserialize: &'static str,
}

/// What an FMI version makes of the one state machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Api {
    pub version: &'static str,
    pub names: Names,
    pub allowed: Allowed,
    /// Where fmiDiscard from a step leaves the instance: FMI 2.0 stepFailed, FMI 3.0 Step Mode at the
    /// step's start ("the FMU is in the same state as before the call").
    pub discard_state: FsmState,
    /// FMI 3.0 declares the independent variable (`time`), read through fmi3GetFloat64.
    pub has_time_variable: bool,
    /// FMI 3.0 reads and writes Enumerations with fmi3Get/SetInt64 and Int32s with fmi3Get/SetInt32;
    /// FMI 2.0 has Integers for both.
    pub typed_enumerations: bool,
    /// Model Exchange: initialization ends in Event Mode, and the importer integrates.
    pub model_exchange: bool,
}

/// FMI 2.0 Co-Simulation.
pub const FMI2: Api = {
    use FsmState::*;
    Api {
        version: "2.0",
        names: Names {
            instantiate: "fmi2Instantiate",
            free_instance: "fmi2FreeInstance",
            set_debug_logging: "fmi2SetDebugLogging",
            setup_experiment: "fmi2SetupExperiment",
            enter_initialization_mode: "fmi2EnterInitializationMode",
            exit_initialization_mode: "fmi2ExitInitializationMode",
            terminate: "fmi2Terminate",
            reset: "fmi2Reset",
            set_real_input_derivatives: "fmi2SetRealInputDerivatives",
            do_step: "fmi2DoStep",
            get_fmu_state: "fmi2GetFMUstate",
            set_fmu_state: "fmi2SetFMUstate",
            free_fmu_state: "fmi2FreeFMUstate",
            serialized_size: "fmi2SerializedFMUstateSize",
            serialize: "fmi2SerializeFMUstate",
            deserialize: "fmi2DeSerializeFMUstate",
        },
        allowed: Allowed {
            not_fatal: mask(&[Instantiated, InitializationMode, StepComplete, StepFailed, Terminated, Error]),
            setup: mask(&[Instantiated]),
            exit_init: mask(&[InitializationMode]),
            terminate: mask(&[StepComplete, StepFailed]),
            get: mask(&[InitializationMode, StepComplete, StepFailed, Terminated, Error]),
            set: mask(&[Instantiated, InitializationMode, StepComplete]),
            set_discrete: mask(&[Instantiated, InitializationMode, StepComplete]),
            do_step: mask(&[StepComplete]),
            output_derivatives: mask(&[StepComplete, StepFailed, Terminated, Error]),
            status: mask(&[StepComplete, StepFailed, Terminated]),
            enter_event_mode: 0,
            update_discrete_states: 0,
            enter_continuous_time_mode: 0,
            completed_integrator_step: 0,
            set_time: 0,
            set_continuous_states: 0,
            get_continuous_states: 0,
            get_derivatives: 0,
            get_nominals: 0,
        },
        discard_state: StepFailed,
        has_time_variable: false,
        typed_enumerations: false,
        model_exchange: false,
    }
};

/// FMI 2.0 Model Exchange (FMI 2.0 §3.2.3's table of the calls allowed in each state).
pub const FMI2_ME: Api = {
    use FsmState::*;
    Api {
        version: "2.0",
        names: FMI2.names,
        allowed: Allowed {
            not_fatal: mask(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]),
            setup: mask(&[Instantiated]),
            exit_init: mask(&[InitializationMode]),
            terminate: mask(&[EventMode, ContinuousTimeMode]),
            get: mask(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]),
            set: mask(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode]),
            set_discrete: mask(&[Instantiated, InitializationMode, EventMode]),
            do_step: 0,
            output_derivatives: 0,
            status: 0,
            enter_event_mode: mask(&[EventMode, ContinuousTimeMode]),
            update_discrete_states: mask(&[EventMode]),
            enter_continuous_time_mode: mask(&[EventMode]),
            completed_integrator_step: mask(&[ContinuousTimeMode]),
            set_time: mask(&[EventMode, ContinuousTimeMode]),
            set_continuous_states: mask(&[ContinuousTimeMode]),
            get_continuous_states: mask(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]),
            get_derivatives: mask(&[EventMode, ContinuousTimeMode, Terminated, Error]),
            get_nominals: mask(&[Instantiated, EventMode, ContinuousTimeMode, Terminated, Error]),
        },
        // Model Exchange takes no steps, so nothing is ever discarded.
        discard_state: Error,
        has_time_variable: false,
        typed_enumerations: false,
        model_exchange: true,
    }
};

/// FMI 3.0 Co-Simulation without event mode, clocks or intermediate update (FMI 3.0 §2.3, §4.2):
/// values may be read from instantiation on, an error leaves only reading, FMU states, reset and
/// freeing (here the Error state), a discarded step leaves the instance in Step Mode.
pub const FMI3: Api = {
    use FsmState::*;
    Api {
        version: "3.0",
        names: Names {
            instantiate: "fmi3InstantiateCoSimulation",
            free_instance: "fmi3FreeInstance",
            set_debug_logging: "fmi3SetDebugLogging",
            setup_experiment: "fmi3EnterInitializationMode",
            enter_initialization_mode: "fmi3EnterInitializationMode",
            exit_initialization_mode: "fmi3ExitInitializationMode",
            terminate: "fmi3Terminate",
            reset: "fmi3Reset",
            set_real_input_derivatives: "(no FMI 3.0 function sets input derivatives)",
            do_step: "fmi3DoStep",
            get_fmu_state: "fmi3GetFMUState",
            set_fmu_state: "fmi3SetFMUState",
            free_fmu_state: "fmi3FreeFMUState",
            serialized_size: "fmi3SerializedFMUStateSize",
            serialize: "fmi3SerializeFMUState",
            deserialize: "fmi3DeserializeFMUState",
        },
        allowed: Allowed {
            not_fatal: mask(&[Instantiated, InitializationMode, StepComplete, Terminated, Error]),
            setup: mask(&[Instantiated]),
            exit_init: mask(&[InitializationMode]),
            terminate: mask(&[StepComplete]),
            get: mask(&[Instantiated, InitializationMode, StepComplete, Terminated, Error]),
            set: mask(&[Instantiated, InitializationMode, StepComplete]),
            set_discrete: mask(&[Instantiated, InitializationMode, StepComplete]),
            do_step: mask(&[StepComplete]),
            output_derivatives: mask(&[StepComplete, Terminated, Error]),
            status: 0,
            enter_event_mode: 0,
            update_discrete_states: 0,
            enter_continuous_time_mode: 0,
            completed_integrator_step: 0,
            set_time: 0,
            set_continuous_states: 0,
            get_continuous_states: 0,
            get_derivatives: 0,
            get_nominals: 0,
        },
        discard_state: StepComplete,
        has_time_variable: true,
        typed_enumerations: true,
        model_exchange: false,
    }
};

/// FMI 3.0 Model Exchange (the Reference FMUs' masks of FMI 3.0's state machine): FMI 2.0's table
/// but for values read from instantiation on, Event Mode entered from Continuous-Time Mode only, and
/// the derivatives and nominals read in the same states as the continuous states.
pub const FMI3_ME: Api = {
    use FsmState::*;
    let mut names = FMI3.names;
    names.instantiate = "fmi3InstantiateModelExchange";
    let states = FMI2_ME.allowed.get_continuous_states;
    Api {
        version: "3.0",
        names,
        allowed: Allowed {
            get: mask(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]),
            enter_event_mode: mask(&[ContinuousTimeMode]),
            // In continuous-time mode FMI 3.0 sets only continuous-time inputs and states, which no
            // Int32, Int64 or Boolean is: their setters are refused there, as in FMI 2.0 (and in
            // the Reference FMUs' masks).
            set_discrete: FMI2_ME.allowed.set_discrete,
            get_derivatives: states,
            get_nominals: states,
            ..FMI2_ME.allowed
        },
        has_time_variable: true,
        typed_enumerations: true,
        ..FMI2_ME
    }
};

impl Api {
    /// A state's name in this version's words.
    pub fn state_name(&self, state: FsmState) -> &'static str {
        match (self.has_time_variable, state) {
            (true, FsmState::StepComplete) => "StepMode",
            (true, FsmState::Error) => "Terminated (after an error)",
            (_, FsmState::Instantiated) => "Instantiated",
            (_, FsmState::InitializationMode) => "InitializationMode",
            (_, FsmState::StepComplete) => "StepComplete",
            (_, FsmState::StepFailed) => "StepFailed",
            (_, FsmState::Terminated) => "Terminated",
            (_, FsmState::Error) => "Error",
            (_, FsmState::Fatal) => "Fatal",
            (_, FsmState::EventMode) => "EventMode",
            (_, FsmState::ContinuousTimeMode) => "ContinuousTimeMode",
        }
    }
}

/// How integer values are asked for: FMI 2.0's Integer (any integer variable), FMI 3.0's Int32 (not
/// an Enumeration) or Int64 (only Enumerations, the only 64-bit integers of these models).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntegerAccess {
    Any,
    Int32,
    Enumeration,
}

/// The C booleans of both versions (FMI 2.0: int, FMI 3.0: bool).
pub trait CBoolean: Copy {
    fn from_bool(b: bool) -> Self;
    fn is_true(self) -> bool;
}

impl CBoolean for i32 {
    fn from_bool(b: bool) -> Self {
        b as i32
    }
    fn is_true(self) -> bool {
        self != 0
    }
}

impl CBoolean for bool {
    fn from_bool(b: bool) -> Self {
        b
    }
    fn is_true(self) -> bool {
        self
    }
}

/// An FMU state pointer as both versions hand it out (StatePointer, fmi3FMUState).
pub type StatePointer = *mut c_void;

/// Where log messages go: the importer's callback, in the form of its version.
#[derive(Clone)]
pub enum Sink {
    Fmi2 { callback: fmi2::fmi2CallbackLogger, environment: fmi2::fmi2ComponentEnvironment },
    Fmi3 { callback: fmi3::fmi3LogMessageCallback, environment: fmi3::fmi3InstanceEnvironment },
}

/// The importer's logger and which categories are switched on.
#[derive(Clone)]
pub struct Logger {
    sink: Sink,
    instance_name: CString,
    categories: &'static [LogCategory],
    /// Bit i: category i is on.
    enabled: u64,
    /// For each Status (OK, Warning, Discard, Error, Fatal), the index of its category in
    /// `categories`, or None when the model does not declare it (then it is always sent).
    status_category: [Option<u8>; 5],
}

/// Category of FMI-call traces; the others are the status categories.
pub const LOG_CALLS: &str = "logCalls";

impl Logger {
    /// `categories` are the model's (none before the model is known: then everything is sent);
    /// all start on when `debug` (the instantiation's loggingOn), else all but logCalls (FMI 2.0)
    /// or only the error categories (FMI 3.0).
    pub fn new(sink: Sink, instance_name: &str, categories: &'static [LogCategory], debug: bool) -> Self {
        // More categories than bits would be a model of a kind this layer does not host.
        let categories = &categories[..categories.len().min(64)];
        // FMI 2.0 leaves it to the FMU what loggingOn = false keeps: warnings and discards stay on.
        // FMI 3.0 allows only errors then (FMI 3.0 §2.3.1, loggingOn).
        let quiet = match sink {
            Sink::Fmi2 { .. } => |c: &LogCategory| c.name == LOG_CALLS,
            Sink::Fmi3 { .. } => |c: &LogCategory| c.name != "logStatusError" && c.name != "logStatusFatal",
        };
        let enabled = categories.iter().enumerate().filter(|(_, c)| debug || !quiet(c)).fold(0, |m, (i, _)| m | 1 << i);
        let statuses = [Status::Ok, Status::Warning, Status::Discard, Status::Error, Status::Fatal];
        let status_category = statuses.map(|st| categories.iter().position(|c| c.name == Self::category_for(st)).map(|i| i as u8));
        Self {
            sink,
            instance_name: CString::new(instance_name.replace('\0', "?")).unwrap_or_default(),
            categories,
            enabled,
            status_category,
        }
    }

    fn category_for(status: Status) -> &'static str {
        match status {
            Status::Warning => "logStatusWarning",
            Status::Discard => "logStatusDiscard",
            Status::Error => "logStatusError",
            Status::Fatal => "logStatusFatal",
            Status::Ok => LOG_CALLS,
        }
    }

    /// Whether a message of this status would be sent: callers that would format one ask first, so
    /// that a call that succeeds with logCalls off formats nothing.
    #[inline]
    pub fn is_on(&self, status: Status) -> bool {
        // FMI 3.0: "error logging is always enabled unless the logMessage callback function
        // pointer is NULL" (§2.3.1), whatever fmi3SetDebugLogging switched off.
        if matches!(self.sink, Sink::Fmi3 { .. }) && matches!(status, Status::Error | Status::Fatal) {
            return true;
        }
        match self.status_category.get(status as usize).copied().flatten() {
            Some(i) => self.enabled & (1 << i) != 0,
            None => true,
        }
    }

    /// Sends one message, if its category is on. FMI 2.0's logger is printf-like: the text goes
    /// through "%s" so that a '%' in it is never read as a format directive. FMI 3.0's takes the
    /// message whole; it names no instance (the environment tells the importer which it is).
    pub fn log(&self, status: Status, message: &str) {
        if !self.is_on(status) {
            return;
        }
        let category = CString::new(Self::category_for(status)).unwrap_or_default();
        let text = CString::new(message.replace('\0', "?")).unwrap_or_default();
        match self.sink {
            // SAFETY: the importer gave these function pointers for exactly these call signatures.
            Sink::Fmi2 { callback: Some(callback), environment } => unsafe {
                callback(environment, self.instance_name.as_ptr(), status.fmi2(), category.as_ptr(), c"%s".as_ptr(), text.as_ptr());
            },
            Sink::Fmi3 { callback: Some(callback), environment } => unsafe {
                callback(environment, status.fmi3(), category.as_ptr(), text.as_ptr());
            },
            Sink::Fmi2 { callback: None, .. } | Sink::Fmi3 { callback: None, .. } => {}
        }
    }

    /// fmiSetDebugLogging: all categories when `names` is empty, else the named ones.
    pub fn set_debug_logging(&mut self, on: bool, names: &[String]) -> Result<(), String> {
        let bits = if names.is_empty() {
            (0..self.categories.len()).fold(0u64, |m, i| m | 1 << i)
        } else {
            let mut bits = 0;
            for name in names {
                match self.categories.iter().position(|c| &c.name == name) {
                    Some(i) => bits |= 1 << i,
                    None => {
                        let declared: Vec<&str> = self.categories.iter().map(|c| c.name.as_str()).collect();
                        return Err(format!("unknown log category '{name}'; the model declares {}", declared.join(", ")));
                    }
                }
            }
            bits
        };
        if on {
            self.enabled |= bits;
        } else {
            self.enabled &= !bits;
        }
        Ok(())
    }
}

/// An FMU instance.
pub struct Instance {
    pub api: &'static Api,
    pub info: &'static ModelInfo,
    pub guid: &'static str,
    pub logger: Logger,
    pub state: FsmState,
    slave: Box<dyn Slave>,
    lookup: &'static VariableLookup,
    /// FMI 3.0's independent variable, read as the instance's time.
    time_value_reference: Option<u32>,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    last_successful_time: f64,
    /// FMU states handed out by this instance (addresses), so foreign or freed pointers are refused.
    live_states: BTreeSet<usize>,
}

/// An FMU state as the layer holds it (the pointer fmiGetFMUstate hands out): the layer's part, the
/// model's snapshot, and the serialized bytes once they were asked for.
struct StoredState {
    layer: LayerState,
    model: Snapshot,
    bytes: Option<Vec<u8>>,
}

/// Result of a layer operation: an Status and, for anything but OK, the message to log.
pub type Outcome = Result<Status, (Status, String)>;

impl Instance {
    pub fn new(api: &'static Api, info: &'static ModelInfo, guid: &'static str, logger: Logger, slave: Box<dyn Slave>) -> Self {
        Self {
            api,
            info,
            guid,
            logger,
            state: FsmState::Instantiated,
            slave,
            lookup: VariableLookup::of(info),
            time_value_reference: api.has_time_variable.then(|| info.time_value_reference()),
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            last_successful_time: 0.0,
            live_states: BTreeSet::new(),
        }
    }

    // The checks and the bookkeeping every call makes are inlined into it; what they do when
    // something is wrong (formatting, logging) is kept out of line, off the path of a good call.

    /// Checks that `function` may be called in the current state.
    #[inline]
    pub fn check_state(&self, function: &str, mask: u16) -> Result<(), (Status, String)> {
        if mask & self.state.bit() != 0 {
            Ok(())
        } else {
            Err(self.wrong_state(function))
        }
    }

    #[cold]
    #[inline(never)]
    fn wrong_state(&self, function: &str) -> (Status, String) {
        (Status::Error, format!("{function} must not be called in state {}", self.api.state_name(self.state)))
    }

    /// Logs the outcome of a call and moves to the error states it implies; returns the status.
    #[inline]
    pub fn finish(&mut self, function: &str, outcome: Outcome) -> Status {
        match outcome {
            Ok(status) if !self.logger.is_on(Status::Ok) => status,
            outcome => self.report(function, outcome),
        }
    }

    #[cold]
    #[inline(never)]
    fn report(&mut self, function: &str, outcome: Outcome) -> Status {
        match outcome {
            Ok(status) => {
                self.logger.log(Status::Ok, &format!("{function}: ok"));
                status
            }
            Err((status, message)) => {
                if self.logger.is_on(status) {
                    self.logger.log(status, &format!("{function}: {message}"));
                }
                match status {
                    Status::Error => self.state = FsmState::Error,
                    Status::Fatal => self.state = FsmState::Fatal,
                    _ => {}
                }
                status
            }
        }
    }

    #[inline]
    fn variable(&self, vr: u32, base: BaseType) -> Result<usize, (Status, String)> {
        match self.lookup.row(vr, base) {
            Some(i) => Ok(i),
            None => Err(self.no_variable(vr, base)),
        }
    }

    #[cold]
    #[inline(never)]
    fn no_variable(&self, vr: u32, base: BaseType) -> (Status, String) {
        let other = self.info.variables.iter().find(|v| v.value_reference == vr);
        let message = match other {
            Some(v) => {
                let (is, wanted) = (self.type_name(&v.var_type), self.base_name(base));
                format!("value reference {vr} is '{}', {} {is} variable, not {} {wanted}", v.name, article(is), article(wanted))
            }
            None if Some(vr) == self.time_value_reference => {
                format!("value reference {vr} is 'time', the independent variable: a Float64 that is read, never set")
            }
            None => format!("unknown value reference {vr}"),
        };
        (Status::Error, message)
    }

    /// A variable type in this version's words.
    fn type_name(&self, t: &VariableType) -> &'static str {
        match (self.api.typed_enumerations, t) {
            (true, VariableType::Integer { labels, .. }) if !labels.is_empty() => "Enumeration",
            (true, VariableType::Integer { .. }) => "Int32",
            (true, VariableType::Real { .. }) => "Float64",
            (_, t) => self.base_name(t.kind()),
        }
    }

    fn base_name(&self, base: BaseType) -> &'static str {
        match (self.api.typed_enumerations, base) {
            (true, BaseType::Real) => "Float64",
            (true, BaseType::Integer) => "Int32 or Enumeration",
            (false, BaseType::Real) => "Real",
            (false, BaseType::Integer) => "Integer",
            (_, BaseType::Boolean) => "Boolean",
            (_, BaseType::String) => "String",
        }
    }

    fn phase(&self) -> Phase {
        match self.state {
            FsmState::Instantiated => Phase::Instantiated,
            FsmState::InitializationMode => Phase::Initialization,
            FsmState::ContinuousTimeMode => Phase::ContinuousTime,
            _ => Phase::Stepping,
        }
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Outcome {
        self.check_state(self.api.names.setup_experiment, self.api.allowed.setup)?;
        if !start.is_finite() {
            return Err((Status::Error, format!("startTime = {start} must be finite")));
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                return Err((Status::Error, format!("stopTime = {stop} must be finite and ≥ startTime = {start}")));
            }
        }
        if let Some(t) = tolerance {
            if !(t.is_finite() && t > 0.0) {
                return Err((Status::Error, format!("tolerance = {t} must be finite and > 0")));
            }
        }
        self.slave.setup_experiment(start, stop, tolerance).map_err(|m| (Status::Error, m))?;
        self.start_time = start;
        self.time = start;
        self.last_successful_time = start;
        self.stop_time = stop;
        Ok(Status::Ok)
    }

    /// FMI 3.0's fmi3EnterInitializationMode: the experiment and the change of mode in one call.
    pub fn begin_initialization(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Outcome {
        self.setup_experiment(tolerance, start, stop)?;
        self.enter_initialization_mode()
    }

    pub fn enter_initialization_mode(&mut self) -> Outcome {
        self.check_state(self.api.names.enter_initialization_mode, self.api.allowed.setup)?;
        self.slave.enter_initialization_mode().map_err(|m| (Status::Error, m))?;
        self.state = FsmState::InitializationMode;
        Ok(Status::Ok)
    }

    pub fn exit_initialization_mode(&mut self) -> Outcome {
        self.check_state(self.api.names.exit_initialization_mode, self.api.allowed.exit_init)?;
        self.slave.exit_initialization_mode().map_err(|m| (Status::Error, m))?;
        if self.api.model_exchange {
            // The experiment's start is the model's time until the host sets another: importers
            // such as fmpy ask for the first event update before any fmi2SetTime.
            let (function, time) = (self.api.names.exit_initialization_mode, self.time);
            self.exchange(function)?.set_time(time).map_err(|m| (Status::Error, m))?;
        }
        self.state = if self.api.model_exchange { FsmState::EventMode } else { FsmState::StepComplete };
        self.log_model_warnings(self.api.names.exit_initialization_mode);
        Ok(Status::Ok)
    }

    pub fn terminate(&mut self) -> Outcome {
        self.check_state(self.api.names.terminate, self.api.allowed.terminate)?;
        self.state = FsmState::Terminated;
        Ok(Status::Ok)
    }

    pub fn reset(&mut self) -> Outcome {
        self.check_state(self.api.names.reset, self.api.allowed.not_fatal)?;
        self.slave.reset();
        self.state = FsmState::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.last_successful_time = 0.0;
        Ok(Status::Ok)
    }

    #[inline]
    pub fn get_reals(&mut self, function: &'static str, vrs: &[u32], values: &mut [f64]) -> Outcome {
        self.check_state(function, self.api.allowed.get)?;
        if let Some(time) = self.time_value_reference.filter(|t| vrs.contains(t)) {
            return self.get_reals_with_time(function, time, vrs, values);
        }
        for vr in vrs {
            self.variable(*vr, BaseType::Real)?;
        }
        let n = vrs.len().min(values.len());
        let read = self.slave.get_reals(&vrs[..n], &mut values[..n]);
        let name = |k: usize| self.lookup.row(vrs[k], BaseType::Real).map_or("?", |i| self.info.variables[i].name.as_str());
        if let Err((k, m)) = read {
            return Err((Status::Error, format!("{}: {m}", name(k))));
        }
        if let Some(k) = values[..n].iter().position(|v| !v.is_finite()) {
            return Err((Status::Error, format!("{} is not finite ({}); the model state is invalid", name(k), values[k])));
        }
        Ok(Status::Ok)
    }

    /// A read that includes FMI 3.0's independent variable: value by value, off the common path.
    #[cold]
    fn get_reals_with_time(&mut self, function: &'static str, time: u32, vrs: &[u32], values: &mut [f64]) -> Outcome {
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            if *vr == time {
                *out = self.time;
            } else {
                self.get_reals(function, std::slice::from_ref(vr), std::slice::from_mut(out))?;
            }
        }
        Ok(Status::Ok)
    }

    /// The row of an integer variable asked for as `access`: FMI 3.0 keeps Int32 and Enumeration apart.
    fn integer(&self, vr: u32, access: IntegerAccess) -> Result<usize, (Status, String)> {
        let i = self.variable(vr, BaseType::Integer)?;
        let v = &self.info.variables[i];
        let enumeration = matches!(&v.var_type, VariableType::Integer { labels, .. } if !labels.is_empty());
        match access {
            IntegerAccess::Int32 if enumeration => {
                Err((Status::Error, format!("value reference {vr} is '{}', an Enumeration: it is read and set as Int64", v.name)))
            }
            IntegerAccess::Enumeration if !enumeration => {
                Err((Status::Error, format!("value reference {vr} is '{}', an Int32: it is read and set as Int32", v.name)))
            }
            _ => Ok(i),
        }
    }

    pub fn get_integers<I: From<i32>>(&mut self, function: &'static str, access: IntegerAccess, vrs: &[u32], values: &mut [I]) -> Outcome {
        self.check_state(function, self.api.allowed.get)?;
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            self.integer(*vr, access)?;
            *out = I::from(self.slave.get_integer(*vr).map_err(|m| (Status::Error, m))?);
        }
        Ok(Status::Ok)
    }

    pub fn get_booleans<B: CBoolean>(&mut self, function: &'static str, vrs: &[u32], values: &mut [B]) -> Outcome {
        self.check_state(function, self.api.allowed.get)?;
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            self.variable(*vr, BaseType::Boolean)?;
            *out = B::from_bool(self.slave.get_boolean(*vr).map_err(|m| (Status::Error, m))?);
        }
        Ok(Status::Ok)
    }

    /// A read or write of a type the models never declare (FMI 3.0's Float32, Int8 … UInt64 but
    /// Int64, String, Binary, Clock; FMI 2.0's String): allowed where reads or writes are, and an
    /// error for any value reference.
    pub fn no_variables_of(&self, function: &'static str, type_name: &str, mask: u16, vrs: &[u32]) -> Outcome {
        self.check_state(function, mask)?;
        match vrs.first() {
            Some(vr) => Err((Status::Error, format!("unknown {type_name} value reference {vr}: the model has no {type_name} variables"))),
            None => Ok(Status::Ok),
        }
    }

    /// Checks that the variable may be set in the current phase; returns its index. The callers check
    /// the state machine once per call, before their loop, so that a call with nvr = 0 obeys it too.
    #[inline]
    fn settable(&self, vr: u32, base: BaseType) -> Result<usize, (Status, String)> {
        let i = self.variable(vr, base)?;
        self.settable_row(i)
    }

    #[inline]
    fn settable_row(&self, i: usize) -> Result<usize, (Status, String)> {
        if self.lookup.settable(i, self.phase()) {
            Ok(i)
        } else {
            Err(self.not_settable(i))
        }
    }

    #[cold]
    #[inline(never)]
    fn not_settable(&self, i: usize) -> (Status, String) {
        let v = &self.info.variables[i];
        let why = match v.causality {
            Causality::Output | Causality::CalculatedParameter | Causality::Local => {
                format!("it is {:?}: computed by the model", v.causality)
            }
            _ => format!("a {:?} {:?} cannot change in state {}", v.variability, v.causality, self.api.state_name(self.state)),
        };
        (Status::Error, format!("cannot set '{}': {why}", v.name))
    }

    #[inline]
    pub fn set_reals(&mut self, function: &'static str, vrs: &[u32], values: &[f64]) -> Outcome {
        self.check_state(function, self.api.allowed.set)?;
        // Every value is checked before any is set: a refused call changes nothing the layer can
        // refuse (the model's own ranges are checked as each is set).
        for (vr, value) in vrs.iter().zip(values) {
            let i = self.settable(*vr, BaseType::Real)?;
            if !value.is_finite() {
                return Err((Status::Error, format!("{} = {value}: values must be finite", self.info.variables[i].name)));
            }
        }
        let n = vrs.len().min(values.len());
        self.slave.set_reals(&vrs[..n], &values[..n]).map_err(|(_, m)| (Status::Error, m))?;
        Ok(Status::Ok)
    }

    pub fn set_integers<I: Copy + Into<i64>>(
        &mut self,
        function: &'static str,
        access: IntegerAccess,
        vrs: &[u32],
        values: &[I],
    ) -> Outcome {
        self.check_state(function, self.api.allowed.set_discrete)?;
        for (vr, value) in vrs.iter().zip(values) {
            let i = self.settable_row(self.integer(*vr, access)?)?;
            let wide: i64 = (*value).into();
            let value = i32::try_from(wide)
                .map_err(|_| (Status::Error, format!("{} = {wide}: allowed {} … {}", self.info.variables[i].name, i32::MIN, i32::MAX)))?;
            self.slave.set_integer(*vr, value).map_err(|m| (Status::Error, m))?;
        }
        Ok(Status::Ok)
    }

    pub fn set_booleans<B: CBoolean>(&mut self, function: &'static str, vrs: &[u32], values: &[B]) -> Outcome {
        self.check_state(function, self.api.allowed.set_discrete)?;
        for (vr, value) in vrs.iter().zip(values) {
            self.settable(*vr, BaseType::Boolean)?;
            self.slave.set_boolean(*vr, value.is_true()).map_err(|m| (Status::Error, m))?;
        }
        Ok(Status::Ok)
    }

    #[inline]
    pub fn set_real_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Outcome {
        if self.api.model_exchange {
            let state = self.api.state_name(self.state);
            return Err((
                Status::Error,
                format!(
                    "{} must not be called in state {state} (in any state of Model Exchange): input derivatives are \
                     Co-Simulation's, a Model Exchange host sets the inputs at each instant",
                    self.api.names.set_real_input_derivatives
                ),
            ));
        }
        self.check_state(self.api.names.set_real_input_derivatives, self.api.allowed.set)?;
        for ((vr, order), value) in vrs.iter().zip(orders).zip(values) {
            let i = self.variable(*vr, BaseType::Real)?;
            let v = &self.info.variables[i];
            if v.causality != Causality::Input {
                return Err((Status::Error, format!("'{}' is not an input: only inputs have derivatives to set", v.name)));
            }
            if *order < 1 {
                return Err((Status::Error, format!("derivative order {order} of '{}': allowed ≥ 1", v.name)));
            }
            if !value.is_finite() {
                return Err((Status::Error, format!("derivative of '{}' = {value}: values must be finite", v.name)));
            }
            self.slave.set_real_input_derivative(*vr, *order, *value).map_err(|m| (Status::Error, m))?;
        }
        Ok(Status::Ok)
    }

    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Outcome {
        self.check_state(self.api.names.do_step, self.api.allowed.do_step)?;
        if !(h.is_finite() && h > 0.0) {
            return Err((Status::Error, format!("communicationStepSize = {h}: allowed a finite value > 0")));
        }
        if self.time + h == self.time {
            return Err((
                Status::Error,
                format!("communicationStepSize = {h:e} s does not advance the time {} s: it is below the time's resolution", self.time),
            ));
        }
        // Masters accumulate t += h; differences of a few ulps of the time from our own sum are the
        // same instant. (Not of the step: a huge step must not make any point the right one.)
        let slack = 1e-9 * self.time.abs().max(1e-3);
        if !t.is_finite() || (t - self.time).abs() > slack {
            return Err((
                Status::Error,
                format!("currentCommunicationPoint = {t} is not the last communication point {} (steps must follow each other without gaps or overlaps)", self.time),
            ));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + 1e-9 * stop.abs().max(1.0) {
                return Err((
                    Status::Error,
                    format!("a step from {t} s by {h} s ends past the stop time {stop} s set in {}", self.api.names.setup_experiment),
                ));
            }
        }
        let outcome = self.slave.do_step(self.time, h);
        self.log_model_warnings(self.api.names.do_step);
        match outcome {
            Ok(()) => {
                self.time = t + h;
                self.last_successful_time = self.time;
                Ok(Status::Ok)
            }
            Err(StepFailure::Discard(m)) => {
                self.state = self.api.discard_state;
                Err((Status::Discard, format!("step from {t} s by {h} s discarded, the instance stays at {t} s: {m}")))
            }
            Err(StepFailure::Error(m)) => Err((Status::Error, m)),
        }
    }

    /// The model's Model Exchange side.
    fn exchange(&mut self, function: &str) -> Result<&mut dyn Exchange, (Status, String)> {
        self.slave.exchange().ok_or_else(|| (Status::Error, format!("{function}: the instance was not instantiated for Model Exchange")))
    }

    /// The model's Model Exchange side, with `n` (the importer's array length) checked against its
    /// number of continuous states: a solver set up for another model must not be read past.
    fn exchange_of(&mut self, function: &str, n: usize) -> Result<&mut dyn Exchange, (Status, String)> {
        let exchange = self.exchange(function)?;
        let count = exchange.continuous_state_count();
        if n != count {
            return Err((Status::Error, format!("{function}: nx = {n}, but the model has {count} continuous states")));
        }
        Ok(exchange)
    }

    /// The number of continuous states (FMI 3.0 asks in any state but Fatal).
    pub fn continuous_state_count(&mut self, function: &str) -> Result<usize, (Status, String)> {
        self.check_state(function, self.api.allowed.not_fatal)?;
        Ok(self.exchange(function)?.continuous_state_count())
    }

    pub fn enter_event_mode(&mut self, function: &str) -> Outcome {
        self.check_state(function, self.api.allowed.enter_event_mode)?;
        self.state = FsmState::EventMode;
        Ok(Status::Ok)
    }

    /// The event at the current time is handled by the model (FMI 2.0 fmi2NewDiscreteStates).
    pub fn update_discrete_states(&mut self, function: &str) -> Result<EventUpdate, (Status, String)> {
        self.check_state(function, self.api.allowed.update_discrete_states)?;
        let update = self.exchange(function)?.update_discrete_states().map_err(|m| (Status::Error, m))?;
        self.log_model_warnings(function);
        if let Some(t) = update.next_time_event_s.filter(|t| !(t.is_finite() && *t > self.time)) {
            return Err((Status::Error, format!("{function}: the model's next time event {t} s is not after the time {} s", self.time)));
        }
        Ok(update)
    }

    pub fn enter_continuous_time_mode(&mut self, function: &str) -> Outcome {
        self.check_state(function, self.api.allowed.enter_continuous_time_mode)?;
        self.state = FsmState::ContinuousTimeMode;
        Ok(Status::Ok)
    }

    /// An integrator step was completed: returns (enter Event Mode, terminate). The models hosted
    /// here have no step events, so neither.
    pub fn completed_integrator_step(&mut self, function: &str) -> Result<(bool, bool), (Status, String)> {
        self.check_state(function, self.api.allowed.completed_integrator_step)?;
        self.last_successful_time = self.time;
        Ok((false, false))
    }

    pub fn set_time(&mut self, function: &str, time: f64) -> Outcome {
        self.check_state(function, self.api.allowed.set_time)?;
        if !time.is_finite() {
            return Err((Status::Error, format!("{function}: time = {time}: allowed a finite value")));
        }
        self.exchange(function)?.set_time(time).map_err(|m| (Status::Error, m))?;
        self.time = time;
        Ok(Status::Ok)
    }

    pub fn set_continuous_states(&mut self, function: &str, states: &[f64]) -> Outcome {
        self.check_state(function, self.api.allowed.set_continuous_states)?;
        let exchange = self.exchange_of(function, states.len())?;
        if let Some(k) = states.iter().position(|v| !v.is_finite()) {
            return Err((Status::Error, format!("{function}: x[{k}] = {}: values must be finite", states[k])));
        }
        exchange.set_continuous_states(states).map_err(|m| (Status::Error, format!("{function}: {m}")))?;
        Ok(Status::Ok)
    }

    pub fn get_continuous_states(&mut self, function: &str, states: &mut [f64]) -> Outcome {
        self.check_state(function, self.api.allowed.get_continuous_states)?;
        self.exchange_of(function, states.len())?.get_continuous_states(states).map_err(|m| (Status::Error, m))?;
        finite_out(function, "x", states)
    }

    pub fn get_derivatives(&mut self, function: &str, derivatives: &mut [f64]) -> Outcome {
        self.check_state(function, self.api.allowed.get_derivatives)?;
        self.exchange_of(function, derivatives.len())?.get_derivatives(derivatives).map_err(|m| (Status::Error, m))?;
        finite_out(function, "der(x)", derivatives)
    }

    pub fn get_nominals(&mut self, function: &str, nominals: &mut [f64]) -> Outcome {
        self.check_state(function, self.api.allowed.get_nominals)?;
        self.exchange_of(function, nominals.len())?.get_nominals(nominals).map_err(|m| (Status::Error, m))?;
        finite_out(function, "nominal", nominals)?;
        match nominals.iter().position(|v| *v <= 0.0) {
            Some(k) => Err((Status::Error, format!("{function}: nominal[{k}] = {}: nominals must be positive", nominals[k]))),
            None => Ok(Status::Ok),
        }
    }

    /// fmiGetDirectionalDerivative: the unknowns' sensitivities to the knowns along `seed`, from
    /// the model, once every reference is checked to be what the standard allows there.
    pub fn get_directional_derivative(
        &mut self,
        function: &str,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Outcome {
        self.check_state(function, self.api.allowed.get_continuous_states)?;
        if !(self.api.model_exchange && self.info.capabilities.provides_directional_derivative) {
            let interface = if self.api.model_exchange { "Model Exchange" } else { "Co-Simulation" };
            return Err((Status::Error, format!("{function}: not provided in {interface} (providesDirectionalDerivative = false)")));
        }
        for vr in unknowns {
            let v = &self.info.variables[self.variable(*vr, BaseType::Real)?];
            if v.derivative_of.is_none() && v.causality != Causality::Output {
                return Err((Status::Error, format!("{function}: unknown '{}' is neither a state derivative nor an output", v.name)));
            }
        }
        for vr in knowns {
            let v = &self.info.variables[self.variable(*vr, BaseType::Real)?];
            if !self.lookup.is_state(*vr) && v.causality != Causality::Input {
                return Err((Status::Error, format!("{function}: known '{}' is neither a continuous state nor an input", v.name)));
            }
        }
        if seed.len() != knowns.len() || sensitivity.len() != unknowns.len() {
            return Err((
                Status::Error,
                format!(
                    "{function}: {} seeds for {} knowns, {} sensitivities for {} unknowns: one each",
                    seed.len(),
                    knowns.len(),
                    sensitivity.len(),
                    unknowns.len()
                ),
            ));
        }
        if let Some(k) = seed.iter().position(|v| !v.is_finite()) {
            return Err((Status::Error, format!("{function}: seed[{k}] = {}: values must be finite", seed[k])));
        }
        let exchange = self.exchange(function)?;
        exchange.directional_derivative(unknowns, knowns, seed, sensitivity).map_err(|m| (Status::Error, format!("{function}: {m}")))?;
        finite_out(function, "sensitivity", sensitivity)
    }

    /// The models hosted here have no state events: no event indicators.
    pub fn get_event_indicators(&mut self, function: &str, indicators: &mut [f64]) -> Outcome {
        self.check_state(function, self.api.allowed.get_continuous_states)?;
        if !indicators.is_empty() {
            return Err((Status::Error, format!("{function}: ni = {}, but the model has no event indicators", indicators.len())));
        }
        Ok(Status::Ok)
    }

    /// Logs the warnings the model has ([`Slave::take_warning`]) under `function`'s name. A warning
    /// is information for the person wiring the system, not a failed call: the call still returns
    /// OK (fmpy raises on statuses above Warning, but the Reference FMUs' fmusim stops at any status
    /// above OK), and the message goes out with status Warning in `logStatusWarning`.
    #[inline]
    fn log_model_warnings(&mut self, function: &str) {
        while let Some(message) = self.slave.take_warning() {
            self.logger.log(Status::Warning, &format!("{function}: {message}"));
        }
    }

    /// The model's work so far ([`Slave::work`]).
    pub fn work(&self) -> u64 {
        self.slave.work()
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn last_successful_time(&self) -> f64 {
        self.last_successful_time
    }

    // ---- FMU states -------------------------------------------------------------------------
    //
    // fmiGetFMUstate and fmiSetFMUstate are what masters that iterate or roll back call at every
    // step: they copy the model's snapshot in and out and check nothing they made themselves. The
    // bytes (magic, version, GUID, CRC) are made only for serialization, and everything is checked
    // where bytes come in from outside, in deserialization. Both versions share the format.

    fn layer_state(&self) -> LayerState {
        LayerState {
            fsm_state: self.state as u8,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            last_successful_time: self.last_successful_time,
        }
    }

    fn put_layer_state(&mut self, layer: &LayerState, fsm: FsmState) {
        self.state = fsm;
        self.time = layer.time;
        self.start_time = layer.start_time;
        self.stop_time = layer.stop_time;
        self.last_successful_time = layer.last_successful_time;
    }

    fn own(&self, pointer: StatePointer) -> bool {
        !pointer.is_null() && self.live_states.contains(&(pointer as usize))
    }

    /// The state behind a pointer this instance handed out and has not freed. It lives in its own
    /// allocation, not in the instance, so its borrow is not tied to the instance's.
    #[allow(clippy::mut_from_ref)]
    fn stored<'s>(&self, pointer: StatePointer) -> Result<&'s mut StoredState, (Status, String)> {
        if !self.own(pointer) {
            return Err((Status::Error, "FMUstate was not created by this instance or was already freed".into()));
        }
        // SAFETY: one of ours (from Box::into_raw of a StoredState), alive; the importer does not use
        // it concurrently with a call on this instance (FMI 2.0 §2.1.4).
        Ok(unsafe { &mut *(pointer as *mut StoredState) })
    }

    fn hand_out(&mut self, stored: StoredState, slot: &mut StatePointer) {
        let pointer = Box::into_raw(Box::new(stored)) as StatePointer;
        self.live_states.insert(pointer as usize);
        *slot = pointer;
    }

    /// fmiGetFMUstate: a new state, or an update of one this instance handed out.
    pub fn get_fmu_state(&mut self, slot: &mut StatePointer) -> Outcome {
        self.check_state(self.api.names.get_fmu_state, self.api.allowed.not_fatal)?;
        let layer = self.layer_state();
        if slot.is_null() {
            let stored = StoredState { layer, model: self.slave.snapshot(), bytes: None };
            self.hand_out(stored, slot);
        } else if self.own(*slot) {
            let stored = self.stored(*slot)?;
            stored.layer = layer;
            stored.bytes = None;
            self.slave.snapshot_into(&mut stored.model);
        } else {
            return Err((Status::Error, "*FMUstate is neither NULL nor a state of this instance".into()));
        }
        Ok(Status::Ok)
    }

    pub fn set_fmu_state(&mut self, pointer: StatePointer) -> Outcome {
        self.check_state(self.api.names.set_fmu_state, self.api.allowed.not_fatal)?;
        let stored: &StoredState = self.stored(pointer)?;
        let fsm = restorable_machine_state(self.api, stored.layer.fsm_state)?;
        let layer = stored.layer;
        self.slave.restore_snapshot(&*stored.model).map_err(|m| (Status::Error, format!("FMU state rejected by the model: {m}")))?;
        self.put_layer_state(&layer, fsm);
        Ok(Status::Ok)
    }

    pub fn free_fmu_state(&mut self, slot: &mut StatePointer) -> Outcome {
        self.check_state(self.api.names.free_fmu_state, self.api.allowed.not_fatal)?;
        if slot.is_null() {
            return Ok(Status::Ok);
        }
        if !self.live_states.remove(&(*slot as usize)) {
            return Err((Status::Error, "FMUstate was not created by this instance or was already freed".into()));
        }
        // SAFETY: created by Box::into_raw in hand_out, removed from the live set.
        drop(unsafe { Box::from_raw(*slot as *mut StoredState) });
        *slot = std::ptr::null_mut();
        Ok(Status::Ok)
    }

    /// The serialized form of a state, made at the first request and kept until the state changes.
    fn serialized(&self, pointer: StatePointer) -> Result<&[u8], (Status, String)> {
        let stored = self.stored(pointer)?;
        if stored.bytes.is_none() {
            let payload = self.slave.snapshot_bytes(&*stored.model).map_err(|m| (Status::Error, m))?;
            stored.bytes = Some(state::encode(self.guid, &stored.layer, &payload));
        }
        Ok(stored.bytes.as_deref().unwrap_or_default())
    }

    pub fn serialized_size(&self, pointer: StatePointer) -> Result<usize, (Status, String)> {
        self.check_state(self.api.names.serialized_size, self.api.allowed.not_fatal)?;
        Ok(self.serialized(pointer)?.len())
    }

    pub fn serialize(&self, pointer: StatePointer, buffer: &mut [u8]) -> Outcome {
        let size = self.serialized_size(pointer)?;
        if buffer.len() != size {
            return Err((
                Status::Error,
                format!("buffer of {} bytes for a state of {size} bytes (ask {})", buffer.len(), self.api.names.serialized_size),
            ));
        }
        buffer.copy_from_slice(self.serialized(pointer)?);
        Ok(Status::Ok)
    }

    pub fn deserialize(&mut self, bytes: &[u8], slot: &mut StatePointer) -> Outcome {
        self.check_state(self.api.names.deserialize, self.api.allowed.not_fatal)?;
        // Validate fully before handing anything out: a state that cannot be restored is refused
        // now, not at fmiSetFMUstate. The model's part is tried on the model itself, taken as a
        // snapshot there (so that fmiSetFMUstate can trust it like any other), then undone.
        let (layer, payload) = state::decode(self.guid, bytes).map_err(|m| (Status::Error, m))?;
        restorable_machine_state(self.api, layer.fsm_state)?;
        let current = self.slave.snapshot();
        let verdict = self.slave.restore_state(payload).map(|()| self.slave.snapshot());
        self.slave.restore_snapshot(&*current).map_err(|m| (Status::Fatal, format!("the model could not take back its own state: {m}")))?;
        let model = verdict.map_err(|m| (Status::Error, format!("FMU state rejected by the model: {m}")))?;
        let stored = StoredState { layer, model, bytes: Some(bytes.to_vec()) };
        if self.own(*slot) {
            *self.stored(*slot)? = stored;
        } else {
            self.hand_out(stored, slot);
        }
        Ok(Status::Ok)
    }
}

/// "a" or "an" before a type's name (Integer, Enumeration, Int32: "an").
fn article(name: &str) -> &'static str {
    if name.starts_with(['A', 'E', 'I', 'O', 'U']) {
        "an"
    } else {
        "a"
    }
}

/// What the model wrote must be finite: a NaN handed to the importer's solver would spread silently.
fn finite_out(function: &str, what: &str, values: &[f64]) -> Outcome {
    match values.iter().position(|v| !v.is_finite()) {
        Some(k) => Err((Status::Error, format!("{function}: {what}[{k}] = {} is not finite; the model state is invalid", values[k]))),
        None => Ok(Status::Ok),
    }
}

/// The machine state an FMU state may put an instance into: any but fatal.
fn restorable_machine_state(api: &Api, byte: u8) -> Result<FsmState, (Status, String)> {
    // Any state of this version but fatal: an FMI 2.0 state in stepFailed has no FMI 3.0 meaning.
    FsmState::from_u8(byte)
        .filter(|s| *s != FsmState::Fatal && api.allowed.not_fatal & s.bit() != 0)
        .ok_or_else(|| (Status::Error, format!("FMU state holds an invalid machine state {byte}")))
}

impl Drop for Instance {
    fn drop(&mut self) {
        // States the importer never freed die with their instance.
        for pointer in std::mem::take(&mut self.live_states) {
            // SAFETY: every live pointer came from Box::into_raw of a StoredState and was not freed.
            drop(unsafe { Box::from_raw(pointer as *mut StoredState) });
        }
    }
}
