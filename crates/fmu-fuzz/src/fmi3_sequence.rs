//! `fmi3_sequence`: the bytes of an input as up to [`MAX_OPERATIONS`] fmi3* calls on up to
//! [`SLOTS`] instances of the project's models, through the functions the exported fmi3* symbols
//! forward to (`fmi_slave::fmi3`), every answer checked against FMI 3.0's calling sequence
//! (`fmi2_host::standard::fmi3`): the status an argument and a state call for, a message naming
//! the function for every status but fmi3OK, the machine state the standard prescribes after the
//! call (read back from an FMU state), finite Float64s.
//!
//! Encoding: each operation is `[op] [slot] [arguments...]`; `op` modulo the number of [`Op`]s picks
//! the call, `slot` modulo 3 the instance (2, or an empty slot, is a NULL instance). Past the end of
//! the input every byte reads as 0.

use crate::input::{self, Input};
use crate::models::{models, never_settable, Model};
use crate::oracle::{count_work, tracing};
use fmi2_host::standard::fmi3::{state_after_failure, Function, State};
use fmi2_host::standard::State as Fmi2State;
use fmi_slave::fmi3 as ffi;
use fmi_slave::fmi_sys::fmi3::*;
use fmi_slave::{BaseType, Variable, VariableType};
use std::cell::RefCell;
use std::ffi::{CStr, CString};

pub const MAX_OPERATIONS: usize = 64;
pub const SLOTS: usize = 2;
/// Simulated seconds of steps an input may ask for, as in `call_sequence`; a changed parameter
/// makes each second cost more (see there).
const STEP_BUDGET_S: f64 = 0.05;
const DIRTY_COST: f64 = 5e5;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Op {
    Instantiate,
    FreeInstance,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetFloat64,
    SetFloat64,
    GetInteger,
    SetInteger,
    GetBoolean,
    DoStep,
    FmuState,
    Unavailable,
    SetDebugLogging,
}

const OPS: [Op; 15] = [
    Op::Instantiate,
    Op::FreeInstance,
    Op::EnterInitializationMode,
    Op::ExitInitializationMode,
    Op::Terminate,
    Op::Reset,
    Op::GetFloat64,
    Op::SetFloat64,
    Op::GetInteger,
    Op::SetInteger,
    Op::GetBoolean,
    Op::DoStep,
    Op::FmuState,
    Op::Unavailable,
    Op::SetDebugLogging,
];

thread_local! {
    static LOG: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) };
}

unsafe extern "C" fn log_message(_env: fmi3InstanceEnvironment, _status: fmi3Status, _category: fmi3String, message: fmi3String) {
    if !message.is_null() {
        let text = unsafe { CStr::from_ptr(message) }.to_string_lossy().into_owned();
        LOG.with(|log| log.borrow_mut().push(text));
    }
}

/// What an answer may be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Expect {
    Ok,
    Error,
    /// fmi3OK or fmi3Error (a model's own range checks decide), or fmi3Discard from a step.
    Either,
}

struct Slot {
    c: fmi3Instance,
    model: &'static Model,
    state: State,
    time: f64,
    stop: Option<f64>,
    dirty: bool,
    /// FMU states handed out, with the machine state each holds.
    states: Vec<(fmi3FMUState, State)>,
}

pub struct World {
    slots: [Option<Slot>; SLOTS],
    budget: f64,
}

fn fmi2_state(state: State) -> Fmi2State {
    match state {
        State::Instantiated => Fmi2State::Instantiated,
        State::InitializationMode => Fmi2State::InitializationMode,
        State::StepMode => Fmi2State::StepComplete,
        _ => Fmi2State::Terminated,
    }
}

fn status_name(s: fmi3Status) -> &'static str {
    ["fmi3OK", "fmi3Warning", "fmi3Discard", "fmi3Error", "fmi3Fatal"].get(s as usize).copied().unwrap_or("(not a status)")
}

/// The machine state recorded in an FMU state of the instance (the layer's format).
fn machine_state(c: fmi3Instance) -> State {
    let mut s: fmi3FMUState = std::ptr::null_mut();
    let status = unsafe { ffi::get_fmu_state(c, &mut s) };
    assert_eq!(status, fmi3Status_fmi3OK, "fmi3GetFMUState to read the machine state: {:?}", LOG.with(|l| l.borrow().clone()));
    let mut size = 0;
    unsafe { ffi::serialized_fmu_state_size(c, s, &mut size) };
    let mut bytes = vec![0u8; size];
    unsafe { ffi::serialize_fmu_state(c, s, bytes.as_mut_ptr(), size) };
    unsafe { ffi::free_fmu_state(c, &mut s) };
    let n = u32::from_le_bytes(bytes[12..16].try_into().expect("a header")) as usize;
    match bytes[16 + n] {
        0 => State::Instantiated,
        1 => State::InitializationMode,
        2 => State::StepMode,
        4 => State::Terminated,
        5 => State::TerminatedAfterError,
        other => panic!("machine state byte {other}, which FMI 3.0 does not have"),
    }
}

impl World {
    pub fn new() -> Self {
        World { slots: Default::default(), budget: STEP_BUDGET_S }
    }

    pub fn run(mut self, input: &mut Input) {
        for _ in 0..MAX_OPERATIONS {
            if input.is_empty() {
                break;
            }
            let op = OPS[input.u8() as usize % OPS.len()];
            let slot = input.u8() as usize % (SLOTS + 1);
            self.operation(op, slot, input);
        }
    }

    fn live(&self, slot: usize) -> Option<&Slot> {
        self.slots.get(slot).and_then(Option::as_ref)
    }

    /// Makes one call on the slot's instance (NULL when there is none) and checks its answer.
    fn call(&mut self, slot: usize, name: &str, function: Function, expect: Expect, body: impl FnOnce(fmi3Instance) -> fmi3Status) {
        self.call_restoring(slot, name, function, expect, None, body)
    }

    /// [`World::call`] for fmi3SetFMUState: on fmi3OK the instance is in `restores`, the state saved.
    fn call_restoring(
        &mut self,
        slot: usize,
        name: &str,
        function: Function,
        expect: Expect,
        restores: Option<State>,
        body: impl FnOnce(fmi3Instance) -> fmi3Status,
    ) {
        let (c, before) = self.live(slot).map_or((std::ptr::null_mut(), None), |s| (s.c, Some(s.state)));
        let work_before = if c.is_null() { 0 } else { unsafe { (*(c as *const fmi_slave::instance::Instance)).work() } };
        LOG.with(|l| l.borrow_mut().clear());
        let status = body(c);
        let log = LOG.with(|l| std::mem::take(&mut *l.borrow_mut()));
        if tracing() {
            eprintln!("slot {slot} {name} in {before:?} -> {} {log:?}", status_name(status));
        }
        let Some(before) = before else {
            assert_eq!(status, fmi3Status_fmi3Error, "{name} on a NULL instance");
            return;
        };
        count_work(unsafe { (*(c as *const fmi_slave::instance::Instance)).work() }.saturating_sub(work_before));
        let allowed = function.allowed_in(before);
        let expect = if allowed { expect } else { Expect::Error };
        let fine = match expect {
            Expect::Ok => status == fmi3Status_fmi3OK,
            Expect::Error => status == fmi3Status_fmi3Error,
            Expect::Either => {
                status == fmi3Status_fmi3OK
                    || status == fmi3Status_fmi3Error
                    || (function == Function::DoStep && status == fmi3Status_fmi3Discard)
            }
        };
        assert!(fine, "{name} in {before:?} returned {} where {expect:?} was due; log: {log:?}", status_name(status));
        // Errors are always logged; a discard only where logging is on (FMI 3.0 §2.3.1, loggingOn).
        if status == fmi3Status_fmi3Error {
            assert!(log.iter().any(|m| m.contains(name)), "{name} returned {} without a message naming it: {log:?}", status_name(status));
        }
        if !allowed {
            assert!(log.iter().any(|m| m.contains("must not be called in state") || m.contains("not provided")), "{log:?}");
        }
        let after = match restores {
            _ if status != fmi3Status_fmi3OK => state_after_failure(before, status),
            Some(saved) => saved,
            None => function.next_state(before),
        };
        let slot_state = self.slots[slot].as_mut().expect("live");
        slot_state.state = after;
        assert_eq!(machine_state(c), after, "{name} in {before:?} answered {} and left", status_name(status));
    }

    fn operation(&mut self, op: Op, slot: usize, input: &mut Input) {
        match op {
            Op::Instantiate => self.instantiate(slot % SLOTS, input),
            Op::FreeInstance => self.free(slot),
            Op::EnterInitializationMode => {
                let tolerance = input.bool().then(|| input.choose(&[1e-6, 0.0, -1.0, f64::NAN]));
                let start = input::time(input);
                let stop = input.bool().then(|| if input.bool() { start + 0.02 } else { input::time(input) });
                let valid = start.is_finite()
                    && stop.is_none_or(|s| s.is_finite() && s >= start)
                    && tolerance.is_none_or(|t| t.is_finite() && t > 0.0);
                let expect = if valid { Expect::Ok } else { Expect::Error };
                self.call(slot, "fmi3EnterInitializationMode", Function::EnterInitializationMode, expect, |c| unsafe {
                    ffi::enter_initialization_mode(
                        c,
                        tolerance.is_some(),
                        tolerance.unwrap_or(0.0),
                        start,
                        stop.is_some(),
                        stop.unwrap_or(0.0),
                    )
                });
                if let Some(s) = self.slots.get_mut(slot).and_then(Option::as_mut).filter(|s| s.state == State::InitializationMode) {
                    (s.time, s.stop) = (start, stop);
                }
            }
            Op::ExitInitializationMode => {
                self.call(slot, "fmi3ExitInitializationMode", Function::ExitInitializationMode, Expect::Either, |c| unsafe {
                    ffi::exit_initialization_mode(c)
                })
            }
            Op::Terminate => self.call(slot, "fmi3Terminate", Function::Terminate, Expect::Ok, |c| unsafe { ffi::terminate(c) }),
            Op::Reset => {
                self.call(slot, "fmi3Reset", Function::Reset, Expect::Ok, |c| unsafe { ffi::reset(c) });
                if let Some(s) = self.slots.get_mut(slot).and_then(Option::as_mut) {
                    (s.time, s.stop, s.dirty) = (0.0, None, false);
                }
            }
            Op::GetFloat64 => self.get_float64(slot, input),
            Op::SetFloat64 => self.set_float64(slot, input),
            Op::GetInteger | Op::SetInteger => self.integer(slot, op == Op::SetInteger, input),
            Op::GetBoolean => {
                let vrs: Vec<u32> = self.pick(slot, BaseType::Boolean, input).into_iter().collect();
                let mut out = vec![false; vrs.len()];
                let expect = if vrs.iter().all(|vr| self.known(slot, *vr, BaseType::Boolean)) { Expect::Ok } else { Expect::Error };
                self.call(slot, "fmi3GetBoolean", Function::Get, expect, |c| unsafe {
                    ffi::get_boolean(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len())
                });
            }
            Op::DoStep => self.do_step(slot, input),
            Op::FmuState => self.fmu_state(slot, input),
            Op::Unavailable => {
                let (name, why) = input.choose(&[
                    ("fmi3EnterEventMode", "the FMU has no event mode (hasEventMode = false)"),
                    ("fmi3GetClock", "the model has no clocks (and no event mode)"),
                    ("fmi3EnterConfigurationMode", "the model has no structural parameters"),
                    ("fmi3SetTime", "the FMU implements Co-Simulation only"),
                ]);
                self.call(slot, name, Function::Unavailable, Expect::Error, |c| unsafe { ffi::unsupported(c, name, why) });
            }
            Op::SetDebugLogging => {
                let (category, expect) =
                    input.choose(&[(c"logStatusError", Expect::Ok), (c"logCalls", Expect::Ok), (c"logNothing", Expect::Error)]);
                let on = input.bool();
                let pointer = category.as_ptr();
                self.call(slot, "fmi3SetDebugLogging", Function::SetDebugLogging, expect, |c| unsafe {
                    ffi::set_debug_logging(c, on, 1, &pointer)
                });
            }
        }
    }

    /// `[model] [token] [flags]`: the right token (b % 4 ≠ 0), eventModeUsed (b % 8 = 0), an empty
    /// instance name (b % 8 = 1). An occupied slot is freed first.
    fn instantiate(&mut self, slot: usize, input: &mut Input) {
        self.free(slot);
        let model = &models()[input.u8() as usize % models().len()];
        let good_token = !input.u8().is_multiple_of(4);
        let flags = input.u8() % 8;
        let token = CString::new(if good_token { model.guid.to_string() } else { format!("{}x", model.guid) }).expect("no NUL");
        let name = CString::new(if flags == 1 { String::new() } else { format!("fuzz3-{slot}") }).expect("no NUL");
        let resources = CString::new("/nonexistent/resources/").expect("no NUL");
        LOG.with(|l| l.borrow_mut().clear());
        let c = unsafe {
            ffi::instantiate_co_simulation(
                fmi_slave_models(),
                name.as_ptr(),
                token.as_ptr(),
                resources.as_ptr(),
                false,
                input.bool(),
                flags == 0,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                Some(log_message),
                None,
            )
        };
        let should = good_token && flags > 1;
        let log = LOG.with(|l| std::mem::take(&mut *l.borrow_mut()));
        assert_eq!(!c.is_null(), should, "fmi3InstantiateCoSimulation (token good: {good_token}, flags {flags}): {log:?}");
        if c.is_null() {
            assert!(log.iter().any(|m| m.contains("fmi3InstantiateCoSimulation")), "a refused instantiation says why: {log:?}");
            return;
        }
        self.slots[slot] = Some(Slot { c, model, state: State::Instantiated, time: 0.0, stop: None, dirty: false, states: Vec::new() });
        assert_eq!(machine_state(c), State::Instantiated);
    }

    fn free(&mut self, slot: usize) {
        if let Some(s) = self.slots.get_mut(slot).and_then(Option::take) {
            // States the importer did not free die with their instance.
            unsafe { ffi::free_instance(s.c) };
        }
    }

    /// Up to three value references of the type: the model's (b % 4 ≠ 0), or any number.
    fn pick(&self, slot: usize, base: BaseType, input: &mut Input) -> Vec<u32> {
        let n = input.u8() % 4;
        let variables: &[&Variable] = self.live(slot).map_or(&[], |s| s.model.of_type(base));
        (0..n)
            .map(|_| {
                if !input.u8().is_multiple_of(4) && !variables.is_empty() {
                    variables[input.u8() as usize % variables.len()].value_reference
                } else {
                    input.u32()
                }
            })
            .collect()
    }

    fn known(&self, slot: usize, vr: u32, base: BaseType) -> bool {
        self.live(slot).is_some_and(|s| s.model.variable(vr, base).is_some())
    }

    /// `[count] [vrs…] [time?] [nValues off?]`: the model's Reals, `time`, or unknown references.
    fn get_float64(&mut self, slot: usize, input: &mut Input) {
        let mut vrs = self.pick(slot, BaseType::Real, input);
        if input.u8().is_multiple_of(4) {
            if let Some(s) = self.live(slot) {
                vrs.push(s.model.info.time_value_reference());
            }
        }
        let off = input.u8().is_multiple_of(8);
        let n_values = vrs.len() + off as usize;
        let mut out = vec![f64::NAN; n_values];
        let known = vrs
            .iter()
            .all(|vr| self.known(slot, *vr, BaseType::Real) || self.live(slot).is_some_and(|s| *vr == s.model.info.time_value_reference()));
        let expect = if !known || off { Expect::Error } else { Expect::Either };
        let mut status = fmi3Status_fmi3Error;
        self.call(slot, "fmi3GetFloat64", Function::Get, expect, |c| {
            status = unsafe { ffi::get_float64(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n_values) };
            status
        });
        if status == fmi3Status_fmi3OK {
            assert!(out.iter().all(|v| v.is_finite()), "fmi3GetFloat64 gave {out:?} for {vrs:?}");
            if let Some(s) = self.live(slot) {
                let time = s.model.info.time_value_reference();
                for (vr, v) in vrs.iter().zip(&out) {
                    if *vr == time {
                        assert_eq!(*v, s.time, "time reads the instance's time");
                    } else if let Some(variable) = s.model.variable(*vr, BaseType::Real) {
                        let (lo, hi) = crate::models::bounds(variable);
                        assert!((lo..=hi).contains(v), "{} = {v} is outside its declared range [{lo}, {hi}]", variable.name);
                    }
                }
            }
        }
    }

    /// `[variable] [value]`: one of the model's Reals (or an unknown reference) and a value for it.
    fn set_float64(&mut self, slot: usize, input: &mut Input) {
        let vrs = self.pick(slot, BaseType::Real, input);
        let Some(&vr) = vrs.first() else {
            self.call(slot, "fmi3SetFloat64", Function::SetInput, Expect::Ok, |c| unsafe {
                ffi::set_float64(c, std::ptr::null(), 0, std::ptr::null(), 0)
            });
            return;
        };
        let variable = self.live(slot).and_then(|s| s.model.variable(vr, BaseType::Real));
        let value = match variable {
            Some(v) => input::real_for(v, input),
            None => input.f64(),
        };
        let state = self.live(slot).map_or(State::Instantiated, |s| s.state);
        // The call is legal wherever a Set is; whether this variable may change is the variable's.
        let function = Function::SetInput;
        let parameter = variable.is_some_and(|v| v.causality != fmi_slave::Causality::Input);
        let settable = variable.is_some_and(|v| !never_settable(v, fmi2_state(state)));
        // Strictly outside the declared range is refused; on an exclusive bound the model decides.
        let outside = variable.is_some_and(|v| {
            let (lo, hi) = crate::models::bounds(v);
            value < lo || value > hi
        });
        let expect = if !settable || !value.is_finite() || outside { Expect::Error } else { Expect::Either };
        let mut status = fmi3Status_fmi3Error;
        self.call(slot, "fmi3SetFloat64", function, expect, |c| {
            status = unsafe { ffi::set_float64(c, &vr, 1, &value, 1) };
            status
        });
        if status == fmi3Status_fmi3OK && parameter {
            if let Some(s) = self.slots.get_mut(slot).and_then(Option::as_mut) {
                s.dirty = true;
            }
        }
    }

    /// `[Int32 or Int64] [variable] [value]`: Int32 for plain integers, Int64 for Enumerations; the
    /// other width is an error.
    fn integer(&mut self, slot: usize, set: bool, input: &mut Input) {
        let wide = input.bool();
        let vrs = self.pick(slot, BaseType::Integer, input);
        let variable = vrs.first().and_then(|vr| self.live(slot).and_then(|s| s.model.variable(*vr, BaseType::Integer)));
        let enumeration = variable.is_some_and(|v| matches!(&v.var_type, VariableType::Integer { labels, .. } if !labels.is_empty()));
        let right_width = variable.is_some() && wide == enumeration;
        let state = self.live(slot).map_or(State::Instantiated, |s| s.state);
        let name = match (set, wide) {
            (false, false) => "fmi3GetInt32",
            (false, true) => "fmi3GetInt64",
            (true, false) => "fmi3SetInt32",
            (true, true) => "fmi3SetInt64",
        };
        let vr = vrs.first().copied();
        let n = vr.is_some() as usize;
        let p = vr.as_ref().map_or(std::ptr::null(), |v| v as *const u32);
        if !set {
            let expect = if vr.is_some() && !right_width { Expect::Error } else { Expect::Ok };
            self.call(slot, name, Function::Get, expect, |c| unsafe {
                if wide {
                    ffi::get_int64(c, p, n, &mut 0, n)
                } else {
                    ffi::get_int32(c, p, n, &mut 0, n)
                }
            });
            return;
        }
        let value = variable.map_or(0, |v| input::integer_for(v, input));
        let settable = variable.is_some_and(|v| !never_settable(v, fmi2_state(state)));
        let outside = variable.is_some_and(|v| {
            let (lo, hi) = crate::models::bounds(v);
            (value as f64) < lo || (value as f64) > hi
        });
        let expect = if vr.is_none() {
            Expect::Ok
        } else if !right_width || !settable || outside {
            Expect::Error
        } else {
            Expect::Either
        };
        let mut status = fmi3Status_fmi3Error;
        self.call(slot, name, Function::SetInput, expect, |c| {
            status = unsafe {
                if wide {
                    ffi::set_int64(c, p, n, &(value as i64), n)
                } else {
                    ffi::set_int32(c, p, n, &value, n)
                }
            };
            status
        });
        if status == fmi3Status_fmi3OK && vr.is_some() {
            if let Some(s) = self.slots.get_mut(slot).and_then(Option::as_mut) {
                s.dirty = true;
            }
        }
    }

    /// `[point] [step size]`: the right point (b % 4 ≠ 0) or one off; a step the slave may accept is
    /// shortened to the budget.
    fn do_step(&mut self, slot: usize, input: &mut Input) {
        let (time, stop, state, dirty) =
            self.live(slot).map_or((0.0, None, State::Instantiated, false), |s| (s.time, s.stop, s.state, s.dirty));
        let t = if !input.u8().is_multiple_of(4) { time } else { time + 1.0 + time.abs() };
        let mut h = input::step_size(input);
        let past_stop = stop.is_some_and(|s| time + h > s + 1e-9 * s.abs().max(1.0));
        let bad = t != time || !(h.is_finite() && h > 0.0) || time + h == time || past_stop;
        if state == State::StepMode && !bad {
            let cost = if dirty { DIRTY_COST } else { 1.0 };
            let affordable = self.budget / cost;
            if affordable <= 0.0 {
                return;
            }
            h = h.min(affordable);
            self.budget = (self.budget - h * cost).max(0.0);
        }
        let expect = if bad { Expect::Error } else { Expect::Either };
        if tracing() {
            eprintln!("slot {slot} step from {t} by {h} (instance at {time}, stop {stop:?})");
        }
        let mut last = f64::NAN;
        let mut status = fmi3Status_fmi3Error;
        self.call(slot, "fmi3DoStep", Function::DoStep, expect, |c| {
            let (mut event, mut terminate, mut early) = (true, true, true);
            status = unsafe { ffi::do_step(c, t, h, true, &mut event, &mut terminate, &mut early, &mut last) };
            if !c.is_null() {
                assert!(!event && !terminate && !early, "no events, no request to stop, no early return");
            }
            status
        });
        if let Some(s) = self.slots.get_mut(slot).and_then(Option::as_mut) {
            if status == fmi3Status_fmi3OK {
                s.time = t + h;
                assert_eq!(last, s.time, "lastSuccessfulTime is where the step ended");
            } else {
                assert_eq!(last, s.time, "after a step that did not happen, lastSuccessfulTime is where the instance stands");
            }
        }
    }

    /// `[what]`: get a new state, restore one of this instance's, free one, or serialize and
    /// deserialize one (restoring the copy).
    fn fmu_state(&mut self, slot: usize, input: &mut Input) {
        let what = input.u8() % 4;
        let pick = input.u8() as usize;
        let Some(s) = self.live(slot) else {
            self.call(slot, "fmi3GetFMUState", Function::FmuState, Expect::Error, |c| unsafe {
                ffi::get_fmu_state(c, &mut std::ptr::null_mut())
            });
            return;
        };
        let held = (!s.states.is_empty()).then(|| s.states[pick % s.states.len()]);
        let state_now = s.state;
        match (what, held) {
            (0, _) | (_, None) => {
                let mut p: fmi3FMUState = std::ptr::null_mut();
                self.call(slot, "fmi3GetFMUState", Function::FmuState, Expect::Ok, |c| unsafe { ffi::get_fmu_state(c, &mut p) });
                let s = self.slots[slot].as_mut().expect("live");
                if !p.is_null() {
                    s.states.push((p, state_now));
                }
            }
            (1, Some((p, saved))) => {
                self.call_restoring(slot, "fmi3SetFMUState", Function::FmuState, Expect::Ok, Some(saved), |c| unsafe {
                    ffi::set_fmu_state(c, p)
                });
                self.restored(slot);
            }
            (2, Some((p, _))) => {
                let mut q = p;
                self.call(slot, "fmi3FreeFMUState", Function::FmuState, Expect::Ok, |c| unsafe { ffi::free_fmu_state(c, &mut q) });
                let s = self.slots[slot].as_mut().expect("live");
                s.states.retain(|(x, _)| *x != p);
            }
            (_, Some((p, saved))) => {
                let mut size = 0;
                self.call(slot, "fmi3SerializedFMUStateSize", Function::FmuState, Expect::Ok, |c| unsafe {
                    ffi::serialized_fmu_state_size(c, p, &mut size)
                });
                let mut bytes = vec![0u8; size];
                self.call(slot, "fmi3SerializeFMUState", Function::FmuState, Expect::Ok, |c| unsafe {
                    ffi::serialize_fmu_state(c, p, bytes.as_mut_ptr(), size)
                });
                let mut copy: fmi3FMUState = std::ptr::null_mut();
                self.call(slot, "fmi3DeserializeFMUState", Function::FmuState, Expect::Ok, |c| unsafe {
                    ffi::deserialize_fmu_state(c, bytes.as_ptr(), size, &mut copy)
                });
                self.call_restoring(slot, "fmi3SetFMUState", Function::FmuState, Expect::Ok, Some(saved), |c| unsafe {
                    ffi::set_fmu_state(c, copy)
                });
                self.restored(slot);
                let s = self.slots[slot].as_mut().expect("live");
                s.states.push((copy, saved));
            }
        }
    }

    /// After a restore (its machine state checked by the call): the time is the saved one's.
    fn restored(&mut self, slot: usize) {
        let s = self.slots[slot].as_mut().expect("live");
        // The time the state holds: read it back rather than keep a copy per state.
        let time = s.model.info.time_value_reference();
        let mut t = f64::NAN;
        if unsafe { ffi::get_float64(s.c, &time, 1, &mut t, 1) } == fmi3Status_fmi3OK {
            s.time = t;
        }
        // A restore can bring back a stop time or a changed parameter: assume the dearer case.
        s.dirty = true;
        s.stop = None;
    }
}

fn fmi_slave_models() -> &'static [fmi_slave::ModelFactory] {
    shutter_fmi::MODELS
}

impl Default for World {
    fn default() -> Self {
        Self::new()
    }
}

impl Drop for World {
    fn drop(&mut self) {
        for slot in 0..SLOTS {
            self.free(slot);
        }
    }
}
