#![allow(non_upper_case_globals)] // bindgen names the fmi2Status constants fmi2Status_fmi2OK etc.

//! One FMI 2.0 Co-Simulation instance: the state machine of FMI 2.0 §4.2.4, value-reference dispatch,
//! logging through the importer's callback, and FMU states.

use crate::description::{BaseType, Causality, LogCategory, ModelInfo, Phase};
use crate::lookup::VariableLookup;
use crate::slave::{Slave, Snapshot, StepFailure};
use crate::state::{self, LayerState};
use fmi_sys::fmi2::*;
// An ordered set: its behaviour does not depend on a random hash seed, which keeps fuzzing coverage
// reproducible; an instance holds a few states.
use std::collections::BTreeSet;
use std::ffi::CString;

/// States of the co-simulation state machine (a slave that never runs asynchronously never enters
/// stepInProgress or stepCanceled).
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
            _ => return None,
        })
    }

    fn bit(self) -> u8 {
        1 << (self as u8)
    }
}

/// Sets of states in which a function may be called.
pub mod allowed {
    use super::FsmState::*;
    const fn mask(states: &[super::FsmState]) -> u8 {
        let mut m = 0;
        let mut i = 0;
        while i < states.len() {
            m |= 1 << (states[i] as u8);
            i += 1;
        }
        m
    }
    pub const NOT_FATAL: u8 = mask(&[Instantiated, InitializationMode, StepComplete, StepFailed, Terminated, Error]);
    pub const SETUP: u8 = mask(&[Instantiated]);
    pub const EXIT_INIT: u8 = mask(&[InitializationMode]);
    pub const TERMINATE: u8 = mask(&[StepComplete, StepFailed]);
    pub const GET: u8 = mask(&[InitializationMode, StepComplete, StepFailed, Terminated, Error]);
    pub const SET: u8 = mask(&[Instantiated, InitializationMode, StepComplete]);
    pub const DO_STEP: u8 = mask(&[StepComplete]);
    pub const OUTPUT_DERIVATIVES: u8 = mask(&[StepComplete, StepFailed, Terminated, Error]);
    pub const STATUS: u8 = mask(&[StepComplete, StepFailed, Terminated]);
    pub const NONE: u8 = 0;
}

/// The importer's logger and which categories are switched on.
#[derive(Clone)]
pub struct Logger {
    callback: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    categories: &'static [LogCategory],
    /// Bit i: category i is on.
    enabled: u64,
    /// For each fmi2Status (OK, Warning, Discard, Error, Fatal, Pending), the index of its category
    /// in `categories`, or None when the model does not declare it (then it is always sent).
    status_category: [Option<u8>; 6],
}

/// Category of FMI-call traces; the others are the status categories.
pub const LOG_CALLS: &str = "logCalls";

impl Logger {
    /// `categories` are the model's (none before the model is known: then everything is sent);
    /// all but logCalls start on, and logCalls too when `debug` (fmi2Instantiate's loggingOn).
    pub fn new(
        callback: fmi2CallbackLogger,
        environment: fmi2ComponentEnvironment,
        instance_name: &str,
        categories: &'static [LogCategory],
        debug: bool,
    ) -> Self {
        // More categories than bits would be a model of a kind this layer does not host.
        let categories = &categories[..categories.len().min(64)];
        let enabled = categories.iter().enumerate().filter(|(_, c)| debug || c.name != LOG_CALLS).fold(0, |m, (i, _)| m | 1 << i);
        let statuses = [
            fmi2Status_fmi2OK,
            fmi2Status_fmi2Warning,
            fmi2Status_fmi2Discard,
            fmi2Status_fmi2Error,
            fmi2Status_fmi2Fatal,
            fmi2Status_fmi2Pending,
        ];
        let status_category = statuses.map(|st| categories.iter().position(|c| c.name == Self::category_for(st)).map(|i| i as u8));
        Self {
            callback,
            environment,
            instance_name: CString::new(instance_name.replace('\0', "?")).unwrap_or_default(),
            categories,
            enabled,
            status_category,
        }
    }

    fn category_for(status: fmi2Status) -> &'static str {
        match status {
            fmi2Status_fmi2Warning => "logStatusWarning",
            fmi2Status_fmi2Discard => "logStatusDiscard",
            fmi2Status_fmi2Error => "logStatusError",
            fmi2Status_fmi2Fatal => "logStatusFatal",
            _ => LOG_CALLS,
        }
    }

    /// Whether a message of this status would be sent: callers that would format one ask first, so
    /// that a call that succeeds with logCalls off formats nothing.
    #[inline]
    pub fn is_on(&self, status: fmi2Status) -> bool {
        match self.status_category.get(status as usize).copied().flatten() {
            Some(i) => self.enabled & (1 << i) != 0,
            None => true,
        }
    }

    /// Sends one message, if its category is on. The text goes through "%s" so that a '%' in it is
    /// never read as a format directive by the importer's printf-style logger.
    pub fn log(&self, status: fmi2Status, message: &str) {
        if !self.is_on(status) {
            return;
        }
        if let Some(callback) = self.callback {
            let category = CString::new(Self::category_for(status)).unwrap_or_default();
            let text = CString::new(message.replace('\0', "?")).unwrap_or_default();
            // SAFETY: the importer gave this function pointer for exactly this call signature.
            unsafe {
                callback(self.environment, self.instance_name.as_ptr(), status, category.as_ptr(), c"%s".as_ptr(), text.as_ptr());
            }
        }
    }

    /// fmi2SetDebugLogging: all categories when `names` is empty, else the named ones.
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
    pub info: &'static ModelInfo,
    pub guid: &'static str,
    pub logger: Logger,
    pub state: FsmState,
    slave: Box<dyn Slave>,
    lookup: &'static VariableLookup,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    last_successful_time: f64,
    /// FMU states handed out by this instance (addresses), so foreign or freed pointers are refused.
    live_states: BTreeSet<usize>,
}

/// An FMU state as the layer holds it (the pointer fmi2GetFMUstate hands out): the layer's part, the
/// model's snapshot, and the serialized bytes once they were asked for.
struct StoredState {
    layer: LayerState,
    model: Snapshot,
    bytes: Option<Vec<u8>>,
}

/// Result of a layer operation: an fmi2Status and, for anything but OK, the message to log.
pub type Outcome = Result<fmi2Status, (fmi2Status, String)>;

impl Instance {
    pub fn new(info: &'static ModelInfo, guid: &'static str, logger: Logger, slave: Box<dyn Slave>) -> Self {
        Self {
            info,
            guid,
            logger,
            state: FsmState::Instantiated,
            slave,
            lookup: VariableLookup::of(info),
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
    pub fn check_state(&self, function: &str, mask: u8) -> Result<(), (fmi2Status, String)> {
        if mask & self.state.bit() != 0 {
            Ok(())
        } else {
            Err(self.wrong_state(function))
        }
    }

    #[cold]
    #[inline(never)]
    fn wrong_state(&self, function: &str) -> (fmi2Status, String) {
        (fmi2Status_fmi2Error, format!("{function} must not be called in state {:?}", self.state))
    }

    /// Logs the outcome of a call and moves to the error states it implies; returns the status.
    #[inline]
    pub fn finish(&mut self, function: &str, outcome: Outcome) -> fmi2Status {
        match outcome {
            Ok(status) if !self.logger.is_on(fmi2Status_fmi2OK) => status,
            outcome => self.report(function, outcome),
        }
    }

    #[cold]
    #[inline(never)]
    fn report(&mut self, function: &str, outcome: Outcome) -> fmi2Status {
        match outcome {
            Ok(status) => {
                self.logger.log(fmi2Status_fmi2OK, &format!("{function}: ok"));
                status
            }
            Err((status, message)) => {
                if self.logger.is_on(status) {
                    self.logger.log(status, &format!("{function}: {message}"));
                }
                match status {
                    fmi2Status_fmi2Error => self.state = FsmState::Error,
                    fmi2Status_fmi2Fatal => self.state = FsmState::Fatal,
                    _ => {}
                }
                status
            }
        }
    }

    #[inline]
    fn variable(&self, vr: u32, base: BaseType) -> Result<usize, (fmi2Status, String)> {
        match self.lookup.row(vr, base) {
            Some(i) => Ok(i),
            None => Err(self.no_variable(vr, base)),
        }
    }

    #[cold]
    #[inline(never)]
    fn no_variable(&self, vr: u32, base: BaseType) -> (fmi2Status, String) {
        let other = self.info.variables.iter().find(|v| v.value_reference == vr);
        let message = match other {
            Some(v) => format!("value reference {vr} is '{}', a {:?} variable, not {base:?}", v.name, v.var_type.kind()),
            None => format!("unknown value reference {vr}"),
        };
        (fmi2Status_fmi2Error, message)
    }

    fn phase(&self) -> Phase {
        match self.state {
            FsmState::Instantiated => Phase::Instantiated,
            FsmState::InitializationMode => Phase::Initialization,
            _ => Phase::Stepping,
        }
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Outcome {
        self.check_state("fmi2SetupExperiment", allowed::SETUP)?;
        if !start.is_finite() {
            return Err((fmi2Status_fmi2Error, format!("startTime = {start} must be finite")));
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                return Err((fmi2Status_fmi2Error, format!("stopTime = {stop} must be finite and ≥ startTime = {start}")));
            }
        }
        if let Some(t) = tolerance {
            if !(t.is_finite() && t > 0.0) {
                return Err((fmi2Status_fmi2Error, format!("tolerance = {t} must be finite and > 0")));
            }
        }
        self.slave.setup_experiment(start, stop, tolerance).map_err(|m| (fmi2Status_fmi2Error, m))?;
        self.start_time = start;
        self.time = start;
        self.last_successful_time = start;
        self.stop_time = stop;
        Ok(fmi2Status_fmi2OK)
    }

    pub fn enter_initialization_mode(&mut self) -> Outcome {
        self.check_state("fmi2EnterInitializationMode", allowed::SETUP)?;
        self.slave.enter_initialization_mode().map_err(|m| (fmi2Status_fmi2Error, m))?;
        self.state = FsmState::InitializationMode;
        Ok(fmi2Status_fmi2OK)
    }

    pub fn exit_initialization_mode(&mut self) -> Outcome {
        self.check_state("fmi2ExitInitializationMode", allowed::EXIT_INIT)?;
        self.slave.exit_initialization_mode().map_err(|m| (fmi2Status_fmi2Error, m))?;
        self.state = FsmState::StepComplete;
        Ok(fmi2Status_fmi2OK)
    }

    pub fn terminate(&mut self) -> Outcome {
        self.check_state("fmi2Terminate", allowed::TERMINATE)?;
        self.state = FsmState::Terminated;
        Ok(fmi2Status_fmi2OK)
    }

    pub fn reset(&mut self) -> Outcome {
        self.check_state("fmi2Reset", allowed::NOT_FATAL)?;
        self.slave.reset();
        self.state = FsmState::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.last_successful_time = 0.0;
        Ok(fmi2Status_fmi2OK)
    }

    pub fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Outcome {
        self.check_state("fmi2GetReal", allowed::GET)?;
        for vr in vrs {
            self.variable(*vr, BaseType::Real)?;
        }
        let n = vrs.len().min(values.len());
        let read = self.slave.get_reals(&vrs[..n], &mut values[..n]);
        let name = |k: usize| self.lookup.row(vrs[k], BaseType::Real).map_or("?", |i| self.info.variables[i].name.as_str());
        if let Err((k, m)) = read {
            return Err((fmi2Status_fmi2Error, format!("{}: {m}", name(k))));
        }
        if let Some(k) = values[..n].iter().position(|v| !v.is_finite()) {
            return Err((fmi2Status_fmi2Error, format!("{} is not finite ({}); the model state is invalid", name(k), values[k])));
        }
        Ok(fmi2Status_fmi2OK)
    }

    pub fn get_integers(&mut self, vrs: &[u32], values: &mut [i32]) -> Outcome {
        self.check_state("fmi2GetInteger", allowed::GET)?;
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            self.variable(*vr, BaseType::Integer)?;
            *out = self.slave.get_integer(*vr).map_err(|m| (fmi2Status_fmi2Error, m))?;
        }
        Ok(fmi2Status_fmi2OK)
    }

    pub fn get_booleans(&mut self, vrs: &[u32], values: &mut [fmi2Boolean]) -> Outcome {
        self.check_state("fmi2GetBoolean", allowed::GET)?;
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            self.variable(*vr, BaseType::Boolean)?;
            *out = self.slave.get_boolean(*vr).map_err(|m| (fmi2Status_fmi2Error, m))? as fmi2Boolean;
        }
        Ok(fmi2Status_fmi2OK)
    }

    /// Checks that the variable may be set in the current phase; returns its index. The callers check
    /// the state machine once per call, before their loop, so that a call with nvr = 0 obeys it too.
    #[inline]
    fn settable(&self, function: &str, vr: u32, base: BaseType) -> Result<usize, (fmi2Status, String)> {
        let i = self.variable(vr, base)?;
        if self.lookup.settable(i, self.phase()) {
            Ok(i)
        } else {
            Err(self.not_settable(function, i))
        }
    }

    #[cold]
    #[inline(never)]
    fn not_settable(&self, function: &str, i: usize) -> (fmi2Status, String) {
        let v = &self.info.variables[i];
        let why = match v.causality {
            Causality::Output | Causality::CalculatedParameter | Causality::Local => {
                format!("it is {:?}: computed by the model", v.causality)
            }
            _ => format!("a {:?} {:?} cannot change in state {:?}", v.variability, v.causality, self.state),
        };
        (fmi2Status_fmi2Error, format!("{function}: cannot set '{}': {why}", v.name))
    }

    pub fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Outcome {
        self.check_state("fmi2SetReal", allowed::SET)?;
        // Every value is checked before any is set: a refused call changes nothing the layer can
        // refuse (the model's own ranges are checked as each is set).
        for (vr, value) in vrs.iter().zip(values) {
            let i = self.settable("fmi2SetReal", *vr, BaseType::Real)?;
            if !value.is_finite() {
                return Err((fmi2Status_fmi2Error, format!("{} = {value}: values must be finite", self.info.variables[i].name)));
            }
        }
        let n = vrs.len().min(values.len());
        self.slave.set_reals(&vrs[..n], &values[..n]).map_err(|(_, m)| (fmi2Status_fmi2Error, m))?;
        Ok(fmi2Status_fmi2OK)
    }

    pub fn set_integers(&mut self, vrs: &[u32], values: &[i32]) -> Outcome {
        self.check_state("fmi2SetInteger", allowed::SET)?;
        for (vr, value) in vrs.iter().zip(values) {
            self.settable("fmi2SetInteger", *vr, BaseType::Integer)?;
            self.slave.set_integer(*vr, *value).map_err(|m| (fmi2Status_fmi2Error, m))?;
        }
        Ok(fmi2Status_fmi2OK)
    }

    pub fn set_booleans(&mut self, vrs: &[u32], values: &[fmi2Boolean]) -> Outcome {
        self.check_state("fmi2SetBoolean", allowed::SET)?;
        for (vr, value) in vrs.iter().zip(values) {
            self.settable("fmi2SetBoolean", *vr, BaseType::Boolean)?;
            self.slave.set_boolean(*vr, *value != 0).map_err(|m| (fmi2Status_fmi2Error, m))?;
        }
        Ok(fmi2Status_fmi2OK)
    }

    pub fn set_real_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Outcome {
        self.check_state("fmi2SetRealInputDerivatives", allowed::SET)?;
        for ((vr, order), value) in vrs.iter().zip(orders).zip(values) {
            let i = self.variable(*vr, BaseType::Real)?;
            let v = &self.info.variables[i];
            if v.causality != Causality::Input {
                return Err((fmi2Status_fmi2Error, format!("'{}' is not an input: only inputs have derivatives to set", v.name)));
            }
            if *order < 1 {
                return Err((fmi2Status_fmi2Error, format!("derivative order {order} of '{}': allowed ≥ 1", v.name)));
            }
            if !value.is_finite() {
                return Err((fmi2Status_fmi2Error, format!("derivative of '{}' = {value}: values must be finite", v.name)));
            }
            self.slave.set_real_input_derivative(*vr, *order, *value).map_err(|m| (fmi2Status_fmi2Error, m))?;
        }
        Ok(fmi2Status_fmi2OK)
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Outcome {
        self.check_state("fmi2DoStep", allowed::DO_STEP)?;
        if !(h.is_finite() && h > 0.0) {
            return Err((fmi2Status_fmi2Error, format!("communicationStepSize = {h}: allowed a finite value > 0")));
        }
        if self.time + h == self.time {
            return Err((
                fmi2Status_fmi2Error,
                format!("communicationStepSize = {h:e} s does not advance the time {} s: it is below the time's resolution", self.time),
            ));
        }
        // Masters accumulate t += h; differences of a few ulps from our own sum are the same instant.
        let slack = 1e-9 * self.time.abs().max(h).max(1e-3);
        if !t.is_finite() || (t - self.time).abs() > slack {
            return Err((
                fmi2Status_fmi2Error,
                format!("currentCommunicationPoint = {t} is not the last communication point {} (steps must follow each other without gaps or overlaps)", self.time),
            ));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + 1e-9 * stop.abs().max(1.0) {
                return Err((
                    fmi2Status_fmi2Error,
                    format!("a step from {t} s by {h} s ends past the stop time {stop} s set in fmi2SetupExperiment"),
                ));
            }
        }
        match self.slave.do_step(self.time, h) {
            Ok(()) => {
                self.time = t + h;
                self.last_successful_time = self.time;
                Ok(fmi2Status_fmi2OK)
            }
            Err(StepFailure::Discard(m)) => {
                self.state = FsmState::StepFailed;
                Err((fmi2Status_fmi2Discard, format!("step from {t} s by {h} s discarded, the instance stays at {t} s: {m}")))
            }
            Err(StepFailure::Error(m)) => Err((fmi2Status_fmi2Error, m)),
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
    // fmi2GetFMUstate and fmi2SetFMUstate are what masters that iterate or roll back call at every
    // step: they copy the model's snapshot in and out and check nothing they made themselves. The
    // bytes (magic, version, GUID, CRC) are made only for fmi2SerializeFMUstate, and everything is
    // checked where bytes come in from outside, in fmi2DeSerializeFMUstate.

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

    fn own(&self, pointer: fmi2FMUstate) -> bool {
        !pointer.is_null() && self.live_states.contains(&(pointer as usize))
    }

    /// The state behind a pointer this instance handed out and has not freed. It lives in its own
    /// allocation, not in the instance, so its borrow is not tied to the instance's.
    #[allow(clippy::mut_from_ref)]
    fn stored<'s>(&self, pointer: fmi2FMUstate) -> Result<&'s mut StoredState, (fmi2Status, String)> {
        if !self.own(pointer) {
            return Err((fmi2Status_fmi2Error, "FMUstate was not created by this instance or was already freed".into()));
        }
        // SAFETY: one of ours (from Box::into_raw of a StoredState), alive; the importer does not use
        // it concurrently with a call on this instance (FMI 2.0 §2.1.4).
        Ok(unsafe { &mut *(pointer as *mut StoredState) })
    }

    fn hand_out(&mut self, stored: StoredState, slot: &mut fmi2FMUstate) {
        let pointer = Box::into_raw(Box::new(stored)) as fmi2FMUstate;
        self.live_states.insert(pointer as usize);
        *slot = pointer;
    }

    /// fmi2GetFMUstate: a new state, or an update of one this instance handed out.
    pub fn get_fmu_state(&mut self, slot: &mut fmi2FMUstate) -> Outcome {
        self.check_state("fmi2GetFMUstate", allowed::NOT_FATAL)?;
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
            return Err((fmi2Status_fmi2Error, "*FMUstate is neither NULL nor a state of this instance".into()));
        }
        Ok(fmi2Status_fmi2OK)
    }

    pub fn set_fmu_state(&mut self, pointer: fmi2FMUstate) -> Outcome {
        self.check_state("fmi2SetFMUstate", allowed::NOT_FATAL)?;
        let stored: &StoredState = self.stored(pointer)?;
        let fsm = restorable_machine_state(stored.layer.fsm_state)?;
        let layer = stored.layer;
        self.slave.restore_snapshot(&*stored.model).map_err(|m| (fmi2Status_fmi2Error, format!("FMU state rejected by the model: {m}")))?;
        self.put_layer_state(&layer, fsm);
        Ok(fmi2Status_fmi2OK)
    }

    pub fn free_fmu_state(&mut self, slot: &mut fmi2FMUstate) -> Outcome {
        self.check_state("fmi2FreeFMUstate", allowed::NOT_FATAL)?;
        if slot.is_null() {
            return Ok(fmi2Status_fmi2OK);
        }
        if !self.live_states.remove(&(*slot as usize)) {
            return Err((fmi2Status_fmi2Error, "FMUstate was not created by this instance or was already freed".into()));
        }
        // SAFETY: created by Box::into_raw in hand_out, removed from the live set.
        drop(unsafe { Box::from_raw(*slot as *mut StoredState) });
        *slot = std::ptr::null_mut();
        Ok(fmi2Status_fmi2OK)
    }

    /// The serialized form of a state, made at the first request and kept until the state changes.
    fn serialized(&self, pointer: fmi2FMUstate) -> Result<&[u8], (fmi2Status, String)> {
        let stored = self.stored(pointer)?;
        if stored.bytes.is_none() {
            let payload = self.slave.snapshot_bytes(&*stored.model).map_err(|m| (fmi2Status_fmi2Error, m))?;
            stored.bytes = Some(state::encode(self.guid, &stored.layer, &payload));
        }
        Ok(stored.bytes.as_deref().unwrap_or_default())
    }

    pub fn serialized_size(&self, pointer: fmi2FMUstate) -> Result<usize, (fmi2Status, String)> {
        self.check_state("fmi2SerializedFMUstateSize", allowed::NOT_FATAL)?;
        Ok(self.serialized(pointer)?.len())
    }

    pub fn serialize(&self, pointer: fmi2FMUstate, buffer: &mut [u8]) -> Outcome {
        let size = self.serialized_size(pointer)?;
        if buffer.len() != size {
            return Err((
                fmi2Status_fmi2Error,
                format!("buffer of {} bytes for a state of {size} bytes (ask fmi2SerializedFMUstateSize)", buffer.len()),
            ));
        }
        buffer.copy_from_slice(self.serialized(pointer)?);
        Ok(fmi2Status_fmi2OK)
    }

    pub fn deserialize(&mut self, bytes: &[u8], slot: &mut fmi2FMUstate) -> Outcome {
        self.check_state("fmi2DeSerializeFMUstate", allowed::NOT_FATAL)?;
        // Validate fully before handing anything out: a state that cannot be restored is refused
        // now, not at fmi2SetFMUstate. The model's part is tried on the model itself, taken as a
        // snapshot there (so that fmi2SetFMUstate can trust it like any other), then undone.
        let (layer, payload) = state::decode(self.guid, bytes).map_err(|m| (fmi2Status_fmi2Error, m))?;
        restorable_machine_state(layer.fsm_state)?;
        let current = self.slave.snapshot();
        let verdict = self.slave.restore_state(payload).map(|()| self.slave.snapshot());
        self.slave
            .restore_snapshot(&*current)
            .map_err(|m| (fmi2Status_fmi2Fatal, format!("the model could not take back its own state: {m}")))?;
        let model = verdict.map_err(|m| (fmi2Status_fmi2Error, format!("FMU state rejected by the model: {m}")))?;
        let stored = StoredState { layer, model, bytes: Some(bytes.to_vec()) };
        if self.own(*slot) {
            *self.stored(*slot)? = stored;
        } else {
            self.hand_out(stored, slot);
        }
        Ok(fmi2Status_fmi2OK)
    }
}

/// The machine state an FMU state may put an instance into: any but fatal.
fn restorable_machine_state(byte: u8) -> Result<FsmState, (fmi2Status, String)> {
    FsmState::from_u8(byte)
        .filter(|s| *s != FsmState::Fatal)
        .ok_or_else(|| (fmi2Status_fmi2Error, format!("FMU state holds an invalid machine state {byte}")))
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
