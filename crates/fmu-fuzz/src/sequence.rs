//! `call_sequence`: the bytes of an input as up to [`MAX_OPERATIONS`] fmi2* calls on up to
//! [`SLOTS`] instances, every call checked by the oracle.
//!
//! Encoding: each operation is `[op] [target] [arguments...]`. `op` modulo the number of [`Op`]s
//! picks the function; `target` modulo 4 picks an instance slot, where 3 (or an empty slot) means
//! a NULL instance. The arguments are read one choice at a time by the functions below (their
//! doc comments say which bytes); past the end of the input every byte reads as 0.

use crate::input::{self, Input};
use crate::models::{always_readable, models, never_settable, Model};
use crate::oracle::{call_without_instance, check_value, tracing, Expect, Instance, Record, Request};
use fmi2_host::standard::{Function, State};
use fmi2_host::{OK, WARNING};
use fmi_slave::fmi_sys::fmi2::*;
use fmi_slave::instance::FsmState;
use fmi_slave::{fmi2 as ffi, BaseType, Causality, Variable};
use std::ffi::CString;

/// Operations per input: enough for a whole lifecycle with detours, few enough to stay fast.
pub const MAX_OPERATIONS: usize = 64;
/// Instances alive at once.
pub const SLOTS: usize = 3;

/// Simulated seconds an input may ask the models for, with start parameters: a few hundred
/// microseconds of work at most.
const STEP_BUDGET_S: f64 = 0.05;
/// A changed parameter can make a model stiff (a 1e-6 kg rotor costs thousands of solver steps per
/// simulated microsecond), so an instance with changed parameters pays this much more per second:
/// 0.1 µs of it per input. Accepted steps larger than the budget are shortened; what reaches the
/// code under test (a step is accepted or refused) is the same.
const DIRTY_COST: f64 = 5e5;

/// The operations, in the order of their codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Op {
    Instantiate,
    FreeInstance,
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializeFMUstate,
    DeSerializeFMUstate,
    SetRealInputDerivatives,
    DoStep,
    GetStatus,
    /// fmi2GetDirectionalDerivative, fmi2GetRealOutputDerivatives, fmi2CancelStep.
    Unsupported,
}

const OPS: [Op; 25] = [
    Op::Instantiate,
    Op::FreeInstance,
    Op::SetDebugLogging,
    Op::SetupExperiment,
    Op::EnterInitializationMode,
    Op::ExitInitializationMode,
    Op::Terminate,
    Op::Reset,
    Op::GetReal,
    Op::GetInteger,
    Op::GetBoolean,
    Op::GetString,
    Op::SetReal,
    Op::SetInteger,
    Op::SetBoolean,
    Op::SetString,
    Op::GetFMUstate,
    Op::SetFMUstate,
    Op::FreeFMUstate,
    Op::SerializeFMUstate,
    Op::DeSerializeFMUstate,
    Op::SetRealInputDerivatives,
    Op::DoStep,
    Op::GetStatus,
    Op::Unsupported,
];

/// A pointer that is no FMU state of anybody's (the slave must refuse it without reading it).
static FOREIGN: [u8; 16] = [0; 16];

/// An FMU state handed out by an instance, remembered after it was freed too: the slave must
/// refuse freed and foreign states, and an address can come back for a new state.
struct Handed {
    pointer: fmi2FMUstate,
    /// The instance that may use it, None once freed.
    owner: Option<u64>,
    record: Record,
}

/// Bytes a successful fmi2SerializeFMUstate produced.
struct Serialized {
    bytes: Vec<u8>,
    model: &'static Model,
    record: Record,
}

/// The shape of the arrays of a get/set call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Shape {
    Normal,
    NullVr,
    NullValues,
    /// nvr = usize::MAX with NULL arrays: a corrupted length.
    Huge,
}

impl Shape {
    fn valid(self) -> bool {
        self == Shape::Normal
    }
}

/// Reads the `[count/shape]` byte: the low 3 bits give nvr (0, 1, 2, 3, 5 or 8), the next 3 the
/// shape (mostly normal arrays; NULL arrays always come with nvr > 0).
fn shape(input: &mut Input) -> (usize, Shape) {
    let b = input.u8();
    let n = [0, 1, 1, 1, 2, 3, 5, 8][b as usize % 8];
    match (b >> 3) % 8 {
        5 => (n.max(1), Shape::NullVr),
        6 => (n.max(1), Shape::NullValues),
        7 => (usize::MAX, Shape::Huge),
        _ => (n, Shape::Normal),
    }
}

/// A value reference for a call of base type `base`: `[b]`, below 0xE0 one of that type, else
/// (low 3 bits) another variable's (`[i]` picks it), the first unknown one, u32::MAX, `[4 bytes]`,
/// or far past the end.
fn value_reference(model: &Model, base: BaseType, input: &mut Input) -> u32 {
    let b = input.u8();
    let typed = model.of_type(base);
    if b < 0xE0 && !typed.is_empty() {
        return typed[b as usize % typed.len()].value_reference;
    }
    match b & 7 {
        0..=3 => {
            let all = &model.info.variables;
            all[input.u8() as usize % all.len()].value_reference
        }
        4 => model.end_vr,
        5 => u32::MAX,
        6 => input.u32(),
        _ => model.end_vr + 1000,
    }
}

/// The pointers of a get/set call: NULL where the shape says so.
fn arrays<T, U>(shape: Shape, vrs: *const T, values: U, null: U) -> (*const T, U) {
    match shape {
        Shape::Normal => (vrs, values),
        Shape::NullVr => (std::ptr::null(), values),
        Shape::NullValues => (vrs, null),
        Shape::Huge => (std::ptr::null(), null),
    }
}

/// Truncates, extends or flips serialized bytes (`[kind] ...`, kinds 0–3 leave them alone), and
/// then, if `[b]` is odd, recomputes the trailing CRC-32 so the change reaches past the checksum.
/// Returns whether the bytes changed.
pub fn mutate(bytes: &mut Vec<u8>, input: &mut Input) -> bool {
    let len = bytes.len();
    let changed = match input.u8() % 8 {
        4 if len > 0 => {
            let i = input.u16() as usize % len;
            bytes[i] ^= 1 << (input.u8() % 8);
            true
        }
        5 => {
            bytes.truncate(input.u16() as usize % (len + 1));
            bytes.len() != len
        }
        6 => {
            let n = input.u8() as usize % 16 + 1;
            bytes.extend_from_slice(input.take(n));
            bytes.len() != len
        }
        7 if len > 0 => {
            let i = input.u16() as usize % len;
            let old = bytes[i];
            bytes[i] = input.u8();
            bytes[i] != old
        }
        _ => false,
    };
    if changed && input.bool() {
        fmi_slave::state::reseal(bytes);
    }
    changed
}

/// The standard's name for a machine state the layer keeps in its FMU states; None for Model
/// Exchange's modes, which a Co-Simulation instance refuses to restore.
pub fn standard_state(s: FsmState) -> Option<State> {
    Some(match s {
        FsmState::Instantiated => State::Instantiated,
        FsmState::InitializationMode => State::InitializationMode,
        FsmState::StepComplete => State::StepComplete,
        FsmState::StepFailed => State::StepFailed,
        FsmState::Terminated => State::Terminated,
        FsmState::Error => State::Error,
        FsmState::Fatal => State::Fatal,
        FsmState::EventMode | FsmState::ContinuousTimeMode => return None,
    })
}

/// What a serialized state holds, read with the layer's own format (documented in
/// `fmi_slave::state`). None if the bytes are no state of `model`.
pub fn decoded_record(model: &Model, bytes: &[u8]) -> Option<Record> {
    let (layer, _) = fmi_slave::state::decode(model.guid, bytes).ok()?;
    Some(Record {
        // The layer refuses to restore Fatal, Model Exchange's modes into Co-Simulation, and a byte
        // that is no state at all.
        state: FsmState::from_u8(layer.fsm_state).filter(|s| *s != FsmState::Fatal).and_then(standard_state),
        time: layer.time,
        last_ok: Some(layer.last_successful_time),
        stop: layer.stop_time,
        dirty: true,
        trusted: false,
    })
}

/// Everything alive while one input runs. Dropping it frees every instance, and with them their
/// FMU states.
#[derive(Default)]
pub struct World {
    slots: [Option<Instance>; SLOTS],
    handed: Vec<Handed>,
    serialized: Vec<Serialized>,
    next_id: u64,
    /// Simulated seconds left (see STEP_BUDGET_S).
    budget: f64,
}

impl World {
    pub fn new() -> Self {
        World { budget: STEP_BUDGET_S, ..Default::default() }
    }

    /// Runs the operations encoded in `input`.
    pub fn run(&mut self, input: &mut Input) {
        for _ in 0..MAX_OPERATIONS {
            if input.is_empty() {
                break;
            }
            self.operation(input);
        }
    }

    /// The instance slot a `[target]` byte names, None for a NULL instance.
    fn target(&self, byte: u8) -> Option<usize> {
        let i = byte as usize % (SLOTS + 1);
        (i < SLOTS && self.slots[i].is_some()).then_some(i)
    }

    /// The target's model; the first one for a NULL instance, whose arguments do not matter.
    fn model(&self, target: Option<usize>) -> &'static Model {
        target.and_then(|i| self.slots[i].as_ref()).map_or(&models()[0], |inst| inst.model)
    }

    fn instance(&mut self, target: usize) -> &mut Instance {
        self.slots[target].as_mut().expect("targets are occupied slots")
    }

    /// Makes the call on the target, or on a NULL instance; the status if there was an instance.
    fn call(
        &mut self,
        target: Option<usize>,
        f: Function,
        expect: Expect,
        body: impl FnOnce(fmi2Component) -> fmi2Status,
    ) -> Option<fmi2Status> {
        match target {
            Some(i) => Some(self.instance(i).call(f, expect, body)),
            None => {
                call_without_instance(f, body);
                None
            }
        }
    }

    fn operation(&mut self, input: &mut Input) {
        let op = input.choose(&OPS);
        let target_byte = input.u8();
        let target = self.target(target_byte);
        match op {
            Op::Instantiate => self.instantiate(target_byte as usize % SLOTS, input),
            Op::FreeInstance => {
                if let Some(i) = target {
                    self.free(i);
                }
            }
            Op::SetDebugLogging => self.set_debug_logging(target, input),
            Op::SetupExperiment => self.setup_experiment(target, input),
            Op::EnterInitializationMode => {
                // SAFETY (all calls below): the component is live or NULL, every pointer argument
                // is NULL or points to as many live elements as the call is told.
                self.call(target, Function::EnterInitializationMode, Expect::Either, |c| unsafe { ffi::enter_initialization_mode(c) });
            }
            Op::ExitInitializationMode => {
                self.call(target, Function::ExitInitializationMode, Expect::Either, |c| unsafe { ffi::exit_initialization_mode(c) });
            }
            // The layer has no model hook at fmi2Terminate or fmi2Reset that could fail.
            Op::Terminate => {
                self.call(target, Function::Terminate, Expect::Succeed, |c| unsafe { ffi::terminate(c) });
            }
            Op::Reset => {
                if self.call(target, Function::Reset, Expect::Succeed, |c| unsafe { ffi::reset(c) }) == Some(OK) {
                    self.instance(target.expect("a status came back")).reset();
                }
            }
            Op::GetReal => self.get(target, input, BaseType::Real, Function::GetReal, f64::NAN, ffi::get_real, |x| x),
            Op::GetInteger => self.get(target, input, BaseType::Integer, Function::GetInteger, i32::MIN, ffi::get_integer, f64::from),
            // Bounds [0, 1] make fmi2True and fmi2False the only Booleans that pass.
            Op::GetBoolean => self.get(target, input, BaseType::Boolean, Function::GetBoolean, -1, ffi::get_boolean, f64::from),
            Op::GetString => self.get_string(target, input),
            Op::SetReal => {
                self.set(target, input, BaseType::Real, Function::SetReal, input::real_for, |x: f64| !x.is_finite(), ffi::set_real)
            }
            Op::SetInteger => {
                self.set(target, input, BaseType::Integer, Function::SetInteger, input::integer_for, |_| false, ffi::set_integer)
            }
            Op::SetBoolean => {
                self.set(target, input, BaseType::Boolean, Function::SetBoolean, |_, i| input::boolean(i), |_| false, ffi::set_boolean)
            }
            Op::SetString => self.set_string(target, input),
            Op::GetFMUstate => self.get_fmu_state(target, input),
            Op::SetFMUstate => self.set_fmu_state(target, input),
            Op::FreeFMUstate => self.free_fmu_state(target, input),
            Op::SerializeFMUstate => self.serialize(target, input),
            Op::DeSerializeFMUstate => self.deserialize(target, input),
            Op::SetRealInputDerivatives => self.set_input_derivatives(target, input),
            Op::DoStep => self.do_step(target, input),
            Op::GetStatus => self.get_status(target, input),
            Op::Unsupported => self.unsupported(target, input),
        }
    }

    /// `[model] [name] [guid] [fmuType] [callbacks] [resource] [flags]` (the target byte is the
    /// slot, modulo 3); an occupied slot is freed first.
    fn instantiate(&mut self, slot: usize, input: &mut Input) {
        let model = &models()[input.u8() as usize % models().len()];
        let name: Option<CString> = match input.u8() % 8 {
            0 => None,
            1 => Some(CString::default()),
            2 => Some(CString::new(format!("%s%n%x{slot}")).expect("no NUL")),
            3 => Some(CString::new(vec![0xff, 0xfe, b'0' + slot as u8]).expect("no NUL")),
            4 => Some(CString::new(format!("{}{slot}", "n".repeat(1000))).expect("no NUL")),
            _ => Some(CString::new(format!("fuzz{slot}")).expect("no NUL")),
        };
        let guid: Option<CString> = match input.u8() % 8 {
            0 => None,
            1 => Some(CString::default()),
            2 => Some(CString::new(format!("{}x", model.guid)).expect("no NUL")),
            3 => Some(CString::new(model.guid.replace(|c: char| c.is_ascii_hexdigit(), "0")).expect("no NUL")),
            _ => Some(CString::new(model.guid).expect("no NUL")),
        };
        let kind = input.choose(&[fmi2Type_fmi2CoSimulation, fmi2Type_fmi2CoSimulation, fmi2Type_fmi2ModelExchange, 7]);
        let full = fmi2_host::callbacks();
        let mute = fmi2CallbackFunctions { logger: None, ..full };
        let callbacks = match input.u8() % 4 {
            0 => None,
            1 => Some(&mute),
            _ => Some(&full),
        };
        let (resource, bad_resource) = match input.u8() % 6 {
            0 => (Some(c"file:///tmp/resources/"), false),
            1 => (Some(c"http://example.invalid/resources/"), true),
            2 => (Some(c"not a uri"), true),
            _ => (None, false),
        };
        let flags = input.u8();
        if self.slots[slot].is_some() {
            self.free(slot);
        }
        self.next_id += 1;
        let request = Request {
            name: name.as_deref(),
            kind,
            guid: guid.as_deref(),
            resource,
            bad_resource,
            callbacks,
            visible: flags & 1 == 1,
            logging_on: flags & 2 == 2,
        };
        self.slots[slot] = Instance::instantiate(&request, self.next_id);
    }

    /// fmi2FreeInstance: its FMU states die with it.
    fn free(&mut self, slot: usize) {
        if let Some(instance) = self.slots[slot].take() {
            for h in self.handed.iter_mut().filter(|h| h.owner == Some(instance.id)) {
                h.owner = None;
            }
        }
    }

    /// `[on] [categories]`: none (all), one declared (`[i]`), all declared, declared plus an
    /// unknown one, a NULL array, or an array holding NULL.
    fn set_debug_logging(&mut self, target: Option<usize>, input: &mut Input) {
        let model = self.model(target);
        let on = input.bool();
        let declared: Vec<String> = model.info.log_categories.iter().map(|c| c.name.clone()).collect();
        let (names, null_array, null_entry): (Vec<String>, bool, bool) = match input.u8() % 6 {
            0 => (vec![], false, false),
            1 => (vec![declared[input.u8() as usize % declared.len()].clone()], false, false),
            2 => (declared.clone(), false, false),
            3 => (vec![declared[0].clone(), "logNoSuchCategory".into()], false, false),
            4 => (vec![], true, false),
            _ => (vec![declared[0].clone()], false, true),
        };
        let owned: Vec<CString> = names.iter().map(|n| CString::new(n.as_str()).expect("no NUL")).collect();
        let mut pointers: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        if null_entry {
            pointers.push(std::ptr::null());
        }
        let valid = !null_array && !null_entry && names.iter().all(|n| declared.contains(n));
        let (n, array) = if null_array { (2, std::ptr::null()) } else { (pointers.len(), pointers.as_ptr()) };
        if let Some(i) = target {
            // While the call runs, the categories it names may be switching: no message can be
            // required of them (an error it reports may be the first thing switched off).
            self.instance(i).logging.set(&names, None);
        }
        let expect = if valid { Expect::Succeed } else { Expect::Fail };
        if self.call(target, Function::SetDebugLogging, expect, |c| unsafe { ffi::set_debug_logging(c, on as fmi2Boolean, n, array) })
            == Some(OK)
        {
            self.instance(target.expect("a status came back")).logging.set(&names, Some(on));
        }
    }

    /// `[flags: tolerance defined, stop defined] [tolerance] [start] [stop]`.
    fn setup_experiment(&mut self, target: Option<usize>, input: &mut Input) {
        let flags = input.u8();
        let (tolerance_defined, stop_defined) = (flags & 1 == 1, flags & 2 == 2);
        let tolerance = input.choose(&[1e-6, 1e-4, 0.0, -1e-6, f64::NAN, f64::INFINITY]);
        let start = input::time(input);
        let stop = match input.u8() % 8 {
            0 | 1 => start + 1.0,
            2 | 3 => start + 0.01,
            4 => start,
            5 => start - 1.0,
            6 => f64::NAN,
            _ => input.f64(),
        };
        let valid = start.is_finite()
            && (!stop_defined || (stop.is_finite() && stop >= start))
            && (!tolerance_defined || (tolerance.is_finite() && tolerance > 0.0));
        let expect = if valid { Expect::Either } else { Expect::Fail };
        let status = self.call(target, Function::SetupExperiment, expect, |c| unsafe {
            ffi::setup_experiment(c, tolerance_defined as fmi2Boolean, tolerance, start, stop_defined as fmi2Boolean, stop)
        });
        if status == Some(OK) {
            let instance = self.instance(target.expect("a status came back"));
            instance.time = start;
            instance.last_ok = None;
            instance.stop = stop_defined.then_some(stop);
        }
    }

    /// fmi2Get{Real,Integer,Boolean}: `[count/shape] [value reference]...`. With fmi2OK every
    /// value (as a Real) must pass [`check_value`].
    #[allow(clippy::too_many_arguments)]
    fn get<T: Copy>(
        &mut self,
        target: Option<usize>,
        input: &mut Input,
        base: BaseType,
        f: Function,
        sentinel: T,
        raw: unsafe fn(fmi2Component, *const fmi2ValueReference, usize, *mut T) -> fmi2Status,
        as_real: impl Fn(T) -> f64,
    ) {
        let model = self.model(target);
        let (n, shape) = shape(input);
        let vrs: Vec<u32> = (0..n.min(8)).map(|_| value_reference(model, base, input)).collect();
        let mut values = vec![sentinel; vrs.len()];
        let (vr_ptr, value_ptr) = arrays(shape, vrs.as_ptr(), values.as_mut_ptr(), std::ptr::null_mut());
        if tracing() {
            eprintln!("  {} {shape:?} {vrs:?}", f.c_name());
        }
        let variables: Option<Vec<&Variable>> = vrs.iter().map(|vr| model.variable(*vr, base)).collect();
        let expect = match &variables {
            _ if !shape.valid() => Expect::Fail,
            None => Expect::Fail,
            Some(vs) if vs.iter().all(|v| always_readable(v)) => Expect::Succeed,
            Some(_) => Expect::Either,
        };
        let status = self.call(target, f, expect, |c| unsafe { raw(c, vr_ptr, n, value_ptr) });
        if status == Some(OK) || status == Some(WARNING) {
            for (v, x) in variables.expect("valid, since it succeeded").into_iter().zip(values) {
                check_value(f, v, as_real(x));
            }
        }
    }

    /// fmi2GetString, `[count/shape] [value reference]...`: the models have no String variables.
    fn get_string(&mut self, target: Option<usize>, input: &mut Input) {
        let model = self.model(target);
        let (n, shape) = shape(input);
        let vrs: Vec<u32> = (0..n.min(8)).map(|_| value_reference(model, BaseType::String, input)).collect();
        let mut values: Vec<fmi2String> = vec![std::ptr::null(); vrs.len()];
        let (vr_ptr, value_ptr) = arrays(shape, vrs.as_ptr(), values.as_mut_ptr(), std::ptr::null_mut());
        let expect = if n == 0 { Expect::Either } else { Expect::Fail };
        self.call(target, Function::GetString, expect, |c| unsafe { ffi::get_string(c, vr_ptr, n, value_ptr) });
    }

    /// fmi2Set{Real,Integer,Boolean}: `[count/shape]` then `[value reference] [value...]` per
    /// element. Bad shapes, unknown value references, variables the state table forbids to set,
    /// and values `invalid` rejects must fail.
    #[allow(clippy::too_many_arguments)]
    fn set<T: Copy + std::fmt::Debug>(
        &mut self,
        target: Option<usize>,
        input: &mut Input,
        base: BaseType,
        f: Function,
        value: impl Fn(&Variable, &mut Input) -> T,
        invalid: impl Fn(T) -> bool,
        raw: unsafe fn(fmi2Component, *const fmi2ValueReference, usize, *const T) -> fmi2Status,
    ) {
        let model = self.model(target);
        let state = target.and_then(|i| self.slots[i].as_ref()).map_or(State::Instantiated, |inst| inst.state);
        let (n, shape) = shape(input);
        let mut vrs = Vec::new();
        let mut values = Vec::new();
        let mut bad = !shape.valid();
        let mut parameters = false;
        // A value reference of another type still gets a value, drawn for the first variable.
        let fallback = model.of_type(base).first().copied().unwrap_or(&model.info.variables[0]);
        for _ in 0..n.min(8) {
            let vr = value_reference(model, base, input);
            let variable = model.variable(vr, base);
            let x = value(variable.unwrap_or(fallback), input);
            match variable {
                Some(v) => {
                    bad |= never_settable(v, state) || invalid(x);
                    parameters |= v.causality != Causality::Input;
                }
                None => bad = true,
            }
            vrs.push(vr);
            values.push(x);
        }
        let (vr_ptr, value_ptr) = arrays(shape, vrs.as_ptr(), values.as_ptr(), std::ptr::null());
        if tracing() {
            let named: Vec<String> = vrs.iter().zip(&values).map(|(vr, x)| format!("{vr} = {x:?}")).collect();
            eprintln!("  {} {shape:?} [{}]", f.c_name(), named.join(", "));
        }
        let expect = if bad { Expect::Fail } else { Expect::Either };
        if self.call(target, f, expect, |c| unsafe { raw(c, vr_ptr, n, value_ptr) }).is_some() && parameters {
            // Even a failed call may have set the values before the bad one.
            self.instance(target.expect("a status came back")).dirty = true;
        }
    }

    /// fmi2SetString, `[count/shape] [value reference]...`: the models have no String variables.
    fn set_string(&mut self, target: Option<usize>, input: &mut Input) {
        let model = self.model(target);
        let (n, shape) = shape(input);
        let vrs: Vec<u32> = (0..n.min(8)).map(|_| value_reference(model, BaseType::String, input)).collect();
        let values: Vec<fmi2String> = vrs.iter().map(|vr| if vr % 2 == 0 { c"text".as_ptr() } else { std::ptr::null() }).collect();
        let (vr_ptr, value_ptr) = arrays(shape, vrs.as_ptr(), values.as_ptr(), std::ptr::null());
        let expect = if n == 0 { Expect::Either } else { Expect::Fail };
        self.call(target, Function::SetString, expect, |c| unsafe { ffi::set_string(c, vr_ptr, n, value_ptr) });
    }

    /// An FMU-state pointer, `[b]`: NULL (b % 8 = 0), a foreign pointer (1), or one handed out
    /// before, counted from the newest (b / 8), freed or not, of this instance or another.
    fn pointer(&self, input: &mut Input) -> fmi2FMUstate {
        let b = input.u8() as usize;
        match b % 8 {
            0 => std::ptr::null_mut(),
            1 => FOREIGN.as_ptr() as fmi2FMUstate,
            _ if self.handed.is_empty() => std::ptr::null_mut(),
            _ => self.handed[self.handed.len() - 1 - (b / 8) % self.handed.len()].pointer,
        }
    }

    /// The entry of a live state `owner` handed out at that address.
    fn owned(&self, pointer: fmi2FMUstate, owner: Option<u64>) -> Option<usize> {
        owner?;
        self.handed.iter().position(|h| h.pointer == pointer && h.owner == owner)
    }

    fn owner(&self, target: Option<usize>) -> Option<u64> {
        target.and_then(|i| self.slots[i].as_ref()).map(|inst| inst.id)
    }

    /// Records the state a successful Get or DeSerialize left in `*slot`: an update of `updated`,
    /// which must keep its address, or a new state, which must not be live already.
    fn handed_out(&mut self, target: usize, updated: Option<usize>, pointer: fmi2FMUstate, record: Record, f: Function) {
        match updated {
            Some(i) => {
                assert_eq!(pointer, self.handed[i].pointer, "{}: updating a state moved it", f.c_name());
                self.handed[i].record = record;
            }
            None => {
                assert!(!pointer.is_null(), "{}: fmi2OK but *FMUstate is NULL", f.c_name());
                assert!(
                    self.handed.iter().all(|h| h.pointer != pointer || h.owner.is_none()),
                    "{}: handed out a state that is still live",
                    f.c_name()
                );
                let owner = self.slots[target].as_ref().map(|inst| inst.id);
                self.handed.push(Handed { pointer, owner, record });
            }
        }
    }

    /// fmi2GetFMUstate, `[slot NULL if b % 8 = 0] [pointer]`: into NULL (a new state) or one of
    /// the instance's own (an update); anything else must fail.
    fn get_fmu_state(&mut self, target: Option<usize>, input: &mut Input) {
        let slot_null = input.u8().is_multiple_of(8);
        let mut pointer = self.pointer(input);
        let owned = self.owned(pointer, self.owner(target));
        let expect = if !slot_null && (pointer.is_null() || owned.is_some()) { Expect::Succeed } else { Expect::Fail };
        let slot: *mut fmi2FMUstate = if slot_null { std::ptr::null_mut() } else { &mut pointer };
        let status = self.call(target, Function::GetFMUstate, expect, |c| unsafe { ffi::get_fmu_state(c, slot) });
        if status == Some(OK) {
            let i = target.expect("a status came back");
            let record = self.instance(i).record();
            self.handed_out(i, owned, pointer, record, Function::GetFMUstate);
        }
    }

    /// fmi2SetFMUstate, `[pointer]`: only the instance's own live states can be set, and those it
    /// handed out unchanged must be.
    fn set_fmu_state(&mut self, target: Option<usize>, input: &mut Input) {
        let pointer = self.pointer(input);
        let owned = self.owned(pointer, self.owner(target));
        let record = owned.map(|i| self.handed[i].record);
        let expect = match record {
            Some(Record { state: Some(_), trusted: true, .. }) => Expect::Succeed,
            Some(Record { state: Some(_), .. }) => Expect::Either,
            _ => Expect::Fail,
        };
        if self.call(target, Function::SetFMUstate, expect, |c| unsafe { ffi::set_fmu_state(c, pointer) }) == Some(OK) {
            // The layer restores the machine state kept in the FMU state (the standard's table
            // lists no transition: a state saved in another machine state is its own choice).
            let record = record.expect("only own states can be set");
            self.instance(target.expect("a status came back")).restore(&record);
        }
    }

    /// fmi2FreeFMUstate, `[slot NULL if b % 8 = 0] [pointer]`: NULL is a no-op, own live states
    /// are freed and the slot set to NULL, anything else must fail.
    fn free_fmu_state(&mut self, target: Option<usize>, input: &mut Input) {
        let slot_null = input.u8().is_multiple_of(8);
        let mut pointer = self.pointer(input);
        let owned = self.owned(pointer, self.owner(target));
        let expect = if !slot_null && (pointer.is_null() || owned.is_some()) { Expect::Succeed } else { Expect::Fail };
        let slot: *mut fmi2FMUstate = if slot_null { std::ptr::null_mut() } else { &mut pointer };
        if self.call(target, Function::FreeFMUstate, expect, |c| unsafe { ffi::free_fmu_state(c, slot) }) == Some(OK) {
            if let Some(i) = owned {
                assert!(pointer.is_null(), "fmi2FreeFMUstate: fmi2OK but *FMUstate is not set to NULL");
                self.handed[i].owner = None;
            }
        }
    }

    /// fmi2SerializedFMUstateSize then fmi2SerializeFMUstate, `[pointer] [size pointer NULL if
    /// b % 8 = 0] [buffer: right size, one short, one long, NULL]`. Successful results join the
    /// pool of serialized states.
    fn serialize(&mut self, target: Option<usize>, input: &mut Input) {
        let pointer = self.pointer(input);
        let owned = self.owned(pointer, self.owner(target));
        let size_null = input.u8().is_multiple_of(8);
        let mut size = 0usize;
        let size_ptr: *mut usize = if size_null { std::ptr::null_mut() } else { &mut size };
        let expect = if owned.is_some() && !size_null { Expect::Succeed } else { Expect::Fail };
        let known = self
            .call(target, Function::SerializedFMUstateSize, expect, |c| unsafe { ffi::serialized_fmu_state_size(c, pointer, size_ptr) })
            == Some(OK);
        if known {
            assert!(size > 0, "fmi2SerializedFMUstateSize: a state of 0 bytes");
        } else {
            size = 16;
        }
        let buffer_kind = input.u8() % 6;
        let length = match buffer_kind {
            3 => size - 1,
            4 => size + 1,
            _ => size,
        };
        let mut buffer = vec![0u8; length];
        let buffer_ptr: *mut fmi2Byte = if buffer_kind == 5 { std::ptr::null_mut() } else { buffer.as_mut_ptr().cast() };
        let expect = if known && buffer_kind < 3 { Expect::Succeed } else { Expect::Fail };
        let status =
            self.call(target, Function::SerializeFMUstate, expect, |c| unsafe { ffi::serialize_fmu_state(c, pointer, buffer_ptr, length) });
        if status == Some(OK) {
            let handed = &self.handed[owned.expect("only own states serialize")];
            let model = self.model(target);
            self.serialized.push(Serialized { bytes: buffer, model, record: handed.record });
        }
    }

    /// fmi2DeSerializeFMUstate, `[source] ... [mutation] ... [shape] [pointer]`: the source is a
    /// serialized state of the pool (`[b]`, b % 4 ≠ 3, counted from the newest by b / 4) or `[n]`
    /// bytes of the input; [`mutate`] may change it; the shape (b % 8) passes a NULL slot (0) or a
    /// NULL buffer (1); the pointer is the slot's content on entry.
    fn deserialize(&mut self, target: Option<usize>, input: &mut Input) {
        let model = self.model(target);
        let source = input.u8() as usize;
        let (mut bytes, origin) = if source % 4 != 3 && !self.serialized.is_empty() {
            let s = &self.serialized[self.serialized.len() - 1 - (source / 4) % self.serialized.len()];
            (s.bytes.clone(), Some((s.model, s.record)))
        } else {
            let n = input.u8() as usize;
            (input.take(n).to_vec(), None)
        };
        let origin = if mutate(&mut bytes, input) { None } else { origin };
        let shape = input.u8() % 8;
        let mut pointer = self.pointer(input);
        let owned = self.owned(pointer, self.owner(target));
        let slot: *mut fmi2FMUstate = if shape == 0 { std::ptr::null_mut() } else { &mut pointer };
        let buffer: *const fmi2Byte = if shape == 1 { std::ptr::null() } else { bytes.as_ptr().cast() };
        let expect = match origin {
            _ if shape == 0 || (shape == 1 && !bytes.is_empty()) => Expect::Fail,
            // A state restores into the model it came from, and only there.
            Some((m, _)) if std::ptr::eq(m, model) => Expect::Succeed,
            Some(_) => Expect::Fail,
            None => Expect::Either,
        };
        let status = self
            .call(target, Function::DeSerializeFMUstate, expect, |c| unsafe { ffi::deserialize_fmu_state(c, buffer, bytes.len(), slot) });
        if status == Some(OK) {
            let mut record = decoded_record(model, &bytes).expect("fmi2DeSerializeFMUstate accepted bytes that are no state of its model");
            if let Some((_, before)) = origin {
                // Serializing and deserializing must give back what was saved.
                assert_eq!(record.state, before.state, "a serialization round trip changed the machine state");
                assert_eq!(record.time.to_bits(), before.time.to_bits(), "a serialization round trip changed the time");
                assert_eq!(record.stop, before.stop, "a serialization round trip changed the stop time");
                record.dirty = before.dirty;
                record.trusted = true;
            }
            self.handed_out(target.expect("a status came back"), owned, pointer, record, Function::DeSerializeFMUstate);
        }
    }

    /// fmi2SetRealInputDerivatives: `[count/shape]` then `[value reference] [order] [value...]`
    /// per element. Only inputs have derivatives, of order ≥ 1, and finite.
    fn set_input_derivatives(&mut self, target: Option<usize>, input: &mut Input) {
        let model = self.model(target);
        let (n, shape) = shape(input);
        let mut vrs = Vec::new();
        let mut orders = Vec::new();
        let mut values = Vec::new();
        let mut bad = !shape.valid();
        for _ in 0..n.min(8) {
            let vr = value_reference(model, BaseType::Real, input);
            let order = input.choose(&[1, 1, 1, 2, 0, -1, i32::MAX]);
            let value = match input.u8() % 4 {
                0 => input.choose(&input::SPECIAL_REALS),
                1 => input.f64(),
                _ => 1.0,
            };
            bad |= model.variable(vr, BaseType::Real).is_none_or(|v| v.causality != Causality::Input) || order < 1 || !value.is_finite();
            vrs.push(vr);
            orders.push(order);
            values.push(value);
        }
        // A NULL vr array makes the NULL value array of this shape the orders.
        let (vr_ptr, value_ptr) = arrays(shape, vrs.as_ptr(), values.as_ptr(), std::ptr::null());
        let order_ptr = if shape == Shape::NullValues { std::ptr::null() } else { orders.as_ptr() };
        let expect = if bad { Expect::Fail } else { Expect::Either };
        if self
            .call(target, Function::SetRealInputDerivatives, expect, |c| unsafe {
                ffi::set_real_input_derivatives(c, vr_ptr, n, order_ptr, value_ptr)
            })
            .is_some()
            && n > 0
        {
            self.instance(target.expect("a status came back")).dirty = true;
        }
    }

    /// fmi2DoStep, `[currentCommunicationPoint] [communicationStepSize] [noSetFMUStatePrior]`. The
    /// point is the right one (b % 8 < 4), one ulp off, well ahead or behind, or special; a step
    /// the slave may accept is shortened to the budget (see STEP_BUDGET_S).
    fn do_step(&mut self, target: Option<usize>, input: &mut Input) {
        let (time, stop, state, dirty) = target
            .and_then(|i| self.slots[i].as_ref())
            .map_or((0.0, None, State::Instantiated, false), |inst| (inst.time, inst.stop, inst.state, inst.dirty));
        let t = match input.u8() % 8 {
            0..=3 => time,
            4 => time.next_up(),
            5 => time + 1.0 + time.abs(),
            6 => time - 1.0 - time.abs(),
            _ => input.choose(&input::SPECIAL_REALS),
        };
        let mut h = input::step_size(input);
        let no_prior = input.bool();
        // Masters add up steps, so a point a few ulps off is the same instant; one off by more
        // than a millionth of the time (at least 1 s) is a different one.
        let scale = 1f64.max(time.abs());
        let off = !t.is_finite() || (t - time).abs() > 1e-6 * scale;
        let past_stop = stop.is_some_and(|s| time + h > s + 1e-6 * 1f64.max(s.abs()));
        let bad = off || !(h.is_finite() && h > 0.0) || past_stop;
        if state == State::StepComplete && !bad {
            let cost = if dirty { DIRTY_COST } else { 1.0 };
            let affordable = self.budget / cost;
            if affordable <= 0.0 {
                return;
            }
            h = h.min(affordable);
            self.budget = (self.budget - h * cost).max(0.0);
        }
        let expect = if bad { Expect::Fail } else { Expect::Either };
        let status = self.call(target, Function::DoStep, expect, |c| unsafe { ffi::do_step(c, t, h, no_prior as fmi2Boolean) });
        if status == Some(OK) || status == Some(WARNING) {
            let instance = self.instance(target.expect("a status came back"));
            instance.time = t + h;
            instance.last_ok = Some(t + h);
        }
    }

    /// fmi2Get{,Real,Integer,Boolean,String}Status, `[function] [kind] [value NULL if b % 8 = 0]`.
    fn get_status(&mut self, target: Option<usize>, input: &mut Input) {
        let which = input.u8() % 5;
        let kind: fmi2StatusKind = input.choose(&[
            fmi2StatusKind_fmi2DoStepStatus,
            fmi2StatusKind_fmi2PendingStatus,
            fmi2StatusKind_fmi2LastSuccessfulTime,
            fmi2StatusKind_fmi2Terminated,
            fmi2StatusKind_fmi2LastSuccessfulTime,
            fmi2StatusKind_fmi2Terminated,
            4,
            99,
        ]);
        let null = input.u8().is_multiple_of(8);
        let expect = if null { Expect::Fail } else { Expect::Either };
        fn out<T>(null: bool, value: &mut T) -> *mut T {
            if null {
                std::ptr::null_mut()
            } else {
                value
            }
        }
        match which {
            0 => {
                let mut v: fmi2Status = 0;
                self.call(target, Function::GetStatus, expect, |c| unsafe { ffi::get_status(c, kind, out(null, &mut v)) });
            }
            1 => {
                let mut v = f64::NAN;
                let status =
                    self.call(target, Function::GetRealStatus, expect, |c| unsafe { ffi::get_real_status(c, kind, out(null, &mut v)) });
                if status == Some(OK) && kind == fmi2StatusKind_fmi2LastSuccessfulTime {
                    let expected = self.instance(target.expect("a status came back")).last_ok;
                    assert!(v.is_finite(), "fmi2GetRealStatus: fmi2LastSuccessfulTime = {v}");
                    assert!(
                        expected.is_none_or(|e| e == v),
                        "fmi2GetRealStatus: fmi2LastSuccessfulTime = {v}, the last step ended at {expected:?}"
                    );
                }
            }
            2 => {
                let mut v = 0;
                self.call(target, Function::GetIntegerStatus, expect, |c| unsafe { ffi::get_integer_status(c, kind, out(null, &mut v)) });
            }
            3 => {
                let mut v = -1;
                let status = self
                    .call(target, Function::GetBooleanStatus, expect, |c| unsafe { ffi::get_boolean_status(c, kind, out(null, &mut v)) });
                if status == Some(OK) {
                    assert!(v == 0 || v == 1, "fmi2GetBooleanStatus: {v}, neither fmi2True nor fmi2False");
                }
            }
            _ => {
                let mut v: fmi2String = std::ptr::null();
                self.call(target, Function::GetStringStatus, expect, |c| unsafe { ffi::get_string_status(c, kind, out(null, &mut v)) });
            }
        }
    }

    /// `[function]`: in Co-Simulation the models declare providesDirectionalDerivative = false and
    /// maxOutputDerivativeOrder = 0, and a synchronous slave has no step to cancel.
    fn unsupported(&mut self, target: Option<usize>, input: &mut Input) {
        let model = self.model(target);
        match input.u8() % 3 {
            0 => {
                self.call(target, Function::GetDirectionalDerivative, Expect::Fail, |c| unsafe {
                    let (vr, mut out) = (0, 0.0);
                    ffi::get_directional_derivative(c, &vr, 1, &vr, 1, &1.0, &mut out)
                });
            }
            1 => {
                let expect = if model.info.capabilities.max_output_derivative_order == 0 { Expect::Fail } else { Expect::Either };
                self.call(target, Function::GetRealOutputDerivatives, expect, |c| unsafe { ffi::get_real_output_derivatives(c) });
            }
            _ => {
                self.call(target, Function::CancelStep, Expect::Fail, |c| unsafe { ffi::cancel_step(c) });
            }
        }
    }
}
