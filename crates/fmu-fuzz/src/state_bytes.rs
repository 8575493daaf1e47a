//! `state_bytes`: bytes as a serialized FMU state, fed to fmi2DeSerializeFMUstate of an instance;
//! a state it accepts is set, stepped, read and saved again.
//!
//! Encoding: `[model] [origin stage] [target stage] [mode] rest...`. An origin instance, driven to
//! its [`Stage`], gives a valid serialized state; the mode says what the target instance (driven
//! to its own stage) is given:
//! - 0: `rest` as it is;
//! - 1: `rest` with a correct CRC-32 appended, so the checks behind the checksum are reached;
//! - 2: the origin's state with up to 8 edits (`[count]`, then each as `sequence::mutate` reads
//!   it: flips, truncations, extensions, each optionally with the CRC recomputed);
//! - 3: a state framed by the layer's own encoder around `rest` as the model's payload, with
//!   `[machine state] [fields]` and the fields' values choosing the layer part (see `reframe`).

use crate::input::{self, Input};
use crate::models::{always_readable, models, Model};
use crate::oracle::{check_value, Expect, Instance, Record, Request};
use crate::sequence::{decoded_record, mutate};
use fmi2_host::standard::{Function, State};
use fmi2_host::OK;
use fmi_slave::fmi_sys::fmi2::*;
use fmi_slave::state::LayerState;
use fmi_slave::{fmi2 as ffi, BaseType};
use std::ffi::CStr;

/// Simulated seconds of the step made after a foreign state is set: its parameters are anyone's,
/// so as little as the dirty budget of `call_sequence` allows.
const STEP_AFTER_RESTORE_S: f64 = 1e-7;

/// Where an instance is driven before its state is taken or a state is fed to it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    Instantiated,
    InitializationMode,
    Initialized,
    /// After 1 to 3 steps of 1 ms.
    Stepped(u8),
    Terminated,
    /// After an illegal call.
    Error,
    /// Stepped once, with a stop time 2 ms after the start.
    Stopping,
}

impl Stage {
    pub fn from_byte(b: u8) -> Stage {
        match b % 7 {
            0 => Stage::Instantiated,
            1 => Stage::InitializationMode,
            2 => Stage::Initialized,
            3 => Stage::Stepped(b / 7 % 3 + 1),
            4 => Stage::Terminated,
            5 => Stage::Error,
            _ => Stage::Stopping,
        }
    }
}

/// A well-behaved instance of `model`.
pub fn instance(model: &Model, name: &CStr, id: u64) -> Instance {
    let callbacks = fmi2_host::callbacks();
    let guid = std::ffi::CString::new(model.guid).expect("GUIDs have no NUL");
    let request = Request {
        name: Some(name),
        kind: fmi2Type_fmi2CoSimulation,
        guid: Some(&guid),
        resource: None,
        bad_resource: false,
        callbacks: Some(&callbacks),
        visible: false,
        logging_on: false,
    };
    Instance::instantiate(&request, id).expect("valid arguments give an instance (or the oracle panicked)")
}

/// Makes a step the instance must accept (start parameters, the right point, a small step).
fn step(instance: &mut Instance, h: f64) {
    let t = instance.time;
    // SAFETY (all calls in this file): the component is live, pointers point to live values or
    // buffers of the stated lengths.
    if instance.call(Function::DoStep, Expect::Either, |c| unsafe { ffi::do_step(c, t, h, fmi2False as fmi2Boolean) }) == OK {
        instance.time = t + h;
        instance.last_ok = Some(t + h);
    }
}

/// Drives an instance from Instantiated to `stage` with calls that must succeed.
pub fn drive(instance: &mut Instance, stage: Stage) {
    if stage == Stage::Instantiated {
        return;
    }
    let stop = (stage == Stage::Stopping).then_some(2e-3);
    instance.call(Function::SetupExperiment, Expect::Succeed, |c| unsafe {
        ffi::setup_experiment(c, fmi2False as fmi2Boolean, 0.0, 0.0, stop.is_some() as fmi2Boolean, stop.unwrap_or(0.0))
    });
    instance.stop = stop;
    instance.call(Function::EnterInitializationMode, Expect::Succeed, |c| unsafe { ffi::enter_initialization_mode(c) });
    if stage == Stage::InitializationMode {
        return;
    }
    instance.call(Function::ExitInitializationMode, Expect::Succeed, |c| unsafe { ffi::exit_initialization_mode(c) });
    match stage {
        Stage::Stepped(n) => (0..n).for_each(|_| step(instance, 1e-3)),
        Stage::Stopping => step(instance, 1e-3),
        Stage::Terminated => {
            step(instance, 1e-3);
            instance.call(Function::Terminate, Expect::Succeed, |c| unsafe { ffi::terminate(c) });
        }
        Stage::Error => {
            instance.call(Function::EnterInitializationMode, Expect::Fail, |c| unsafe { ffi::enter_initialization_mode(c) });
        }
        _ => {}
    }
}

/// The instance's current state, serialized (every call must succeed).
pub fn serialized(instance: &mut Instance) -> Vec<u8> {
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    instance.call(Function::GetFMUstate, Expect::Succeed, |c| unsafe { ffi::get_fmu_state(c, &mut state) });
    let mut size = 0usize;
    instance.call(Function::SerializedFMUstateSize, Expect::Succeed, |c| unsafe { ffi::serialized_fmu_state_size(c, state, &mut size) });
    let mut bytes = vec![0u8; size];
    instance.call(Function::SerializeFMUstate, Expect::Succeed, |c| unsafe {
        ffi::serialize_fmu_state(c, state, bytes.as_mut_ptr().cast(), size)
    });
    instance.call(Function::FreeFMUstate, Expect::Succeed, |c| unsafe { ffi::free_fmu_state(c, &mut state) });
    bytes
}

/// A state of `model` around `payload`, its layer part from the input: `[machine state]` (mod 8,
/// so mostly valid) and `[fields]`, 2 bits for each of time, start time, stop time and last
/// successful time: the origin's value (0, 3), a special value (1, `[i]`) or any (2, `[8 bytes]`).
fn reframe(model: &Model, origin: &LayerState, input: &mut Input) -> Vec<u8> {
    let fsm_state = input.u8() % 8;
    let fields = input.u8();
    let mut field = |k: u32, origin: f64| match (fields >> (2 * k)) & 3 {
        1 => input.choose(&input::SPECIAL_REALS),
        2 => input.f64(),
        _ => origin,
    };
    let time = field(0, origin.time);
    let start_time = field(1, origin.start_time);
    let stop = field(2, origin.stop_time.unwrap_or(f64::NAN));
    let last_successful_time = field(3, origin.last_successful_time);
    let layer = LayerState { fsm_state, time, start_time, stop_time: (!stop.is_nan()).then_some(stop), last_successful_time };
    fmi_slave::state::encode(model.guid, &layer, input.rest())
}

/// Reads every variable of a base type in one call: fmi2OK values must pass [`check_value`].
fn read_all(instance: &mut Instance, base: BaseType) {
    let variables = instance.model.of_type(base);
    let vrs: Vec<u32> = variables.iter().map(|v| v.value_reference).collect();
    let n = vrs.len();
    let expect = if variables.iter().all(|v| always_readable(v)) { Expect::Succeed } else { Expect::Either };
    let mut reals = vec![f64::NAN; n];
    let mut others: Vec<i32> = vec![i32::MIN; n];
    let (f, status) = match base {
        BaseType::Real => (
            Function::GetReal,
            instance.call(Function::GetReal, expect, |c| unsafe { ffi::get_real(c, vrs.as_ptr(), n, reals.as_mut_ptr()) }),
        ),
        BaseType::Integer => (
            Function::GetInteger,
            instance.call(Function::GetInteger, expect, |c| unsafe { ffi::get_integer(c, vrs.as_ptr(), n, others.as_mut_ptr()) }),
        ),
        _ => (
            Function::GetBoolean,
            instance.call(Function::GetBoolean, expect, |c| unsafe { ffi::get_boolean(c, vrs.as_ptr(), n, others.as_mut_ptr()) }),
        ),
    };
    if status == OK {
        for (i, v) in variables.iter().enumerate() {
            check_value(f, v, if base == BaseType::Real { reals[i] } else { f64::from(others[i]) });
        }
    }
}

/// Everything an importer does with a state it has just set: read, step, read, save and restore.
fn exercise(instance: &mut Instance) {
    let readable = Function::GetReal.allowed(instance.state);
    if readable {
        [BaseType::Real, BaseType::Integer, BaseType::Boolean].into_iter().for_each(|b| read_all(instance, b));
    }
    if instance.state == State::StepComplete {
        step(instance, STEP_AFTER_RESTORE_S);
        if Function::GetReal.allowed(instance.state) {
            read_all(instance, BaseType::Real);
        }
    }
    // What the slave hands out of the state it now holds must restore.
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    instance.call(Function::GetFMUstate, Expect::Succeed, |c| unsafe { ffi::get_fmu_state(c, &mut state) });
    let record: Record = instance.record();
    if instance.call(Function::SetFMUstate, Expect::Succeed, |c| unsafe { ffi::set_fmu_state(c, state) }) == OK {
        instance.restore(&record);
    }
    instance.call(Function::FreeFMUstate, Expect::Succeed, |c| unsafe { ffi::free_fmu_state(c, &mut state) });
}

pub fn run(data: &[u8]) {
    let mut input = Input::new(data);
    let model = &models()[input.u8() as usize % models().len()];
    let origin_stage = Stage::from_byte(input.u8());
    let target_stage = Stage::from_byte(input.u8());
    let mode = input.u8() % 4;
    let base = {
        let mut origin = instance(model, c"origin", 1);
        drive(&mut origin, origin_stage);
        serialized(&mut origin)
    };
    let bytes = match mode {
        0 => input.rest().to_vec(),
        1 => {
            let mut bytes = input.rest().to_vec();
            bytes.extend_from_slice(&[0; 4]);
            fmi_slave::state::reseal(&mut bytes);
            bytes
        }
        2 => {
            let mut bytes = base;
            for _ in 0..input.u8() % 8 + 1 {
                mutate(&mut bytes, &mut input);
            }
            bytes
        }
        _ => {
            let (origin, _) = fmi_slave::state::decode(model.guid, &base).expect("a state the slave just serialized decodes");
            reframe(model, &origin, &mut input)
        }
    };
    let mut target = instance(model, c"target", 2);
    drive(&mut target, target_stage);
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    let status = target.call(Function::DeSerializeFMUstate, Expect::Either, |c| unsafe {
        ffi::deserialize_fmu_state(c, bytes.as_ptr().cast(), bytes.len(), &mut state)
    });
    if status != OK {
        return;
    }
    let record = decoded_record(model, &bytes).expect("fmi2DeSerializeFMUstate accepted bytes that are no state of its model");
    let expect = if record.state.is_some() { Expect::Either } else { Expect::Fail };
    if target.call(Function::SetFMUstate, expect, |c| unsafe { ffi::set_fmu_state(c, state) }) == OK {
        target.restore(&record);
        exercise(&mut target);
    }
    // The deserialized state dies with the target instance.
}
