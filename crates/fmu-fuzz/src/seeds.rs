//! Seed inputs: a few meaningful scenarios written in the harnesses' encodings, so that a campaign
//! starts from whole lifecycles and valid states instead of having to find them. They live in
//! `fuzz/seeds/<target>/`, written by `cargo run -p fmu-fuzz --example write_seeds`; a test checks
//! the files are what this module makes.

use crate::models::models;
use crate::sequence::Op;
use crate::state_bytes::{drive, instance, serialized, Stage};
use fmi_slave::Causality;

/// A `call_sequence` input under construction; every method appends one operation.
#[derive(Default)]
pub struct Calls(Vec<u8>);

impl Calls {
    fn op(mut self, op: Op, target: u8, arguments: &[u8]) -> Self {
        self.0.extend_from_slice(&[op as u8, target]);
        self.0.extend_from_slice(arguments);
        self
    }

    /// A well-formed instance of model `model` in `slot`.
    pub fn instantiate(self, slot: u8, model: u8) -> Self {
        // Model, name "fuzz<slot>", the model's GUID, Co-Simulation, a logger, no resources, flags.
        self.op(Op::Instantiate, slot, &[model, 5, 4, 0, 2, 3, 0])
    }

    /// fmi2SetupExperiment from 0 without stop time, fmi2EnterInitializationMode and
    /// fmi2ExitInitializationMode.
    pub fn initialize(self, slot: u8) -> Self {
        self.op(Op::SetupExperiment, slot, &[0, 0, 0, 0]).op(Op::EnterInitializationMode, slot, &[]).op(
            Op::ExitInitializationMode,
            slot,
            &[],
        )
    }

    /// fmi2DoStep from the communication point by 1 ms.
    pub fn step(self, slot: u8) -> Self {
        self.op(Op::DoStep, slot, &[0, 0, 0])
    }

    /// fmi2GetReal of the first five Real variables.
    pub fn read(self, slot: u8) -> Self {
        self.op(Op::GetReal, slot, &[6, 0, 1, 2, 3, 4])
    }

    /// fmi2SetReal of the `i`-th Real variable to a value between its bounds (`fraction` / 255 of
    /// the way).
    pub fn set_real(self, slot: u8, i: u8, fraction: u8) -> Self {
        self.op(Op::SetReal, slot, &[1, i, 10, fraction])
    }

    /// fmi2GetFMUstate into a new state.
    pub fn get_state(self, slot: u8) -> Self {
        self.op(Op::GetFMUstate, slot, &[1, 0])
    }

    /// fmi2SetFMUstate of the newest state handed out.
    pub fn set_state(self, slot: u8) -> Self {
        self.op(Op::SetFMUstate, slot, &[2])
    }

    /// Size and serialization of the newest state handed out.
    pub fn serialize(self, slot: u8) -> Self {
        self.op(Op::SerializeFMUstate, slot, &[2, 1, 0])
    }

    /// fmi2DeSerializeFMUstate of the newest serialized state, unchanged, into a new state.
    pub fn deserialize(self, slot: u8) -> Self {
        self.op(Op::DeSerializeFMUstate, slot, &[0, 0, 2, 0])
    }

    pub fn free_state(self, slot: u8) -> Self {
        self.op(Op::FreeFMUstate, slot, &[1, 2])
    }

    /// fmi2SetDebugLogging of every category, on or off.
    pub fn logging(self, slot: u8, on: bool) -> Self {
        self.op(Op::SetDebugLogging, slot, &[on as u8, 0])
    }

    pub fn terminate(self, slot: u8) -> Self {
        self.op(Op::Terminate, slot, &[])
    }

    pub fn reset(self, slot: u8) -> Self {
        self.op(Op::Reset, slot, &[])
    }

    pub fn free(self, slot: u8) -> Self {
        self.op(Op::FreeInstance, slot, &[])
    }

    pub fn bytes(self) -> Vec<u8> {
        self.0
    }
}

/// The seeds of `call_sequence`, named.
pub fn call_sequence() -> Vec<(String, Vec<u8>)> {
    let lifecycle = |model| Calls::default().instantiate(0, model).initialize(0).step(0).step(0).read(0).terminate(0).free(0);
    let round_trip = Calls::default()
        .instantiate(0, 0)
        .initialize(0)
        .step(0)
        .get_state(0)
        .step(0)
        .set_state(0)
        .serialize(0)
        .deserialize(0)
        .set_state(0)
        .step(0)
        .free_state(0)
        .read(0);
    // Instance 1 is handed instance 0's state, then its own.
    let two = Calls::default()
        .instantiate(0, 0)
        .instantiate(1, 1)
        .initialize(0)
        .initialize(1)
        .get_state(0)
        .set_state(1)
        .reset(1)
        .initialize(1)
        .step(1)
        .get_state(1)
        .set_state(1)
        .step(0);
    // A parameter change before initialisation; errors are reported, then silenced, then reset.
    let parameter = models()[0].reals.iter().position(|v| v.causality == Causality::Parameter).expect("the shutter has Real parameters");
    let parameters = Calls::default()
        .instantiate(0, 0)
        .set_real(0, parameter as u8, 128)
        .initialize(0)
        .step(0)
        .logging(0, false)
        .initialize(0)
        .logging(0, true)
        .reset(0)
        .initialize(0)
        .step(0);
    vec![
        ("lifecycle-shutter".into(), lifecycle(0).bytes()),
        ("lifecycle-pointing".into(), lifecycle(1).bytes()),
        ("state-round-trip".into(), round_trip.bytes()),
        ("two-instances".into(), two.bytes()),
        ("parameters-and-logging".into(), parameters.bytes()),
    ]
}

/// The seeds of `state_bytes`: for each model, the valid state of an instance stepped once, as raw
/// bytes (mode 0), with its CRC left to the harness (mode 1), unedited (mode 2, an edit that
/// changes nothing), and its model payload reframed (mode 3, the layer part the origin's).
pub fn state_bytes() -> Vec<(String, Vec<u8>)> {
    let stepped = 3; // Stage::Stepped(1)
    let mut seeds = Vec::new();
    for (m, model) in models().iter().enumerate() {
        let mut origin = instance(model, c"seed", 1);
        drive(&mut origin, Stage::from_byte(stepped));
        let state = serialized(&mut origin);
        let (_, payload) = fmi_slave::state::decode(model.guid, &state).expect("a state the slave just serialized decodes");
        let header = |mode: u8| vec![m as u8, stepped, stepped, mode];
        let id = &model.info.model_identifier;
        seeds.push((format!("{id}-raw"), [header(0), state.clone()].concat()));
        seeds.push((format!("{id}-crc"), [header(1), state[..state.len() - 4].to_vec()].concat()));
        seeds.push((format!("{id}-unedited"), [header(2), vec![0, 0]].concat()));
        seeds.push((format!("{id}-payload"), [header(3), vec![2, 0], payload.to_vec()].concat()));
    }
    seeds
}

/// An `fmi3_sequence` input under construction (the encoding of [`crate::fmi3_sequence`]).
#[derive(Default)]
pub struct Calls3(Vec<u8>);

impl Calls3 {
    fn op(mut self, op: crate::fmi3_sequence::Op, slot: u8, arguments: &[u8]) -> Self {
        self.0.extend_from_slice(&[op as u8, slot]);
        self.0.extend_from_slice(arguments);
        self
    }

    /// A well-formed instance of model `model` in `slot` (the right token, no event mode).
    pub fn instantiate(self, slot: u8, model: u8) -> Self {
        self.op(crate::fmi3_sequence::Op::Instantiate, slot, &[model, 1, 7, 0])
    }

    /// fmi3EnterInitializationMode from 0 (with a stop time 20 ms on when `stop`), then
    /// fmi3ExitInitializationMode.
    pub fn initialize(self, slot: u8, stop: bool) -> Self {
        use crate::fmi3_sequence::Op::*;
        let arguments: &[u8] = if stop { &[0, 0, 1, 1] } else { &[0, 0, 0] };
        self.op(EnterInitializationMode, slot, arguments).op(ExitInitializationMode, slot, &[])
    }

    /// fmi3DoStep from the communication point by 1 ms (by 10 ms when `long`).
    pub fn step(self, slot: u8, long: bool) -> Self {
        self.op(crate::fmi3_sequence::Op::DoStep, slot, &[1, if long { 5 } else { 0 }])
    }

    /// fmi3GetFloat64 of three Reals of the model and `time`.
    pub fn read(self, slot: u8) -> Self {
        self.op(crate::fmi3_sequence::Op::GetFloat64, slot, &[3, 1, 0, 1, 5, 1, 9, 0, 1])
    }

    /// fmi3Get/SetInt32 or Int64 (`wide`) of the `i`-th integer variable (a start value when set).
    pub fn integer(self, slot: u8, set: bool, wide: bool, i: u8) -> Self {
        let op = if set { crate::fmi3_sequence::Op::SetInteger } else { crate::fmi3_sequence::Op::GetInteger };
        let arguments = [wide as u8, 1, 1, i, 4];
        self.op(op, slot, &arguments[..if set { 5 } else { 4 }])
    }

    /// An FMU-state call: 0 get, 1 set, 2 free, 3 serialize, deserialize and set the copy.
    pub fn state(self, slot: u8, what: u8) -> Self {
        self.op(crate::fmi3_sequence::Op::FmuState, slot, &[what, 0])
    }

    pub fn terminate(self, slot: u8) -> Self {
        self.op(crate::fmi3_sequence::Op::Terminate, slot, &[])
    }

    pub fn reset(self, slot: u8) -> Self {
        self.op(crate::fmi3_sequence::Op::Reset, slot, &[])
    }

    /// A call of a capability the FMU does not have (fmi3EnterEventMode).
    pub fn unavailable(self, slot: u8) -> Self {
        self.op(crate::fmi3_sequence::Op::Unavailable, slot, &[0])
    }

    pub fn free(self, slot: u8) -> Self {
        self.op(crate::fmi3_sequence::Op::FreeInstance, slot, &[])
    }
}

/// Seeds of `fmi3_sequence`: both models' lifecycles, state round trips, the error state and its
/// way back, integers of both widths on two instances.
pub fn fmi3_sequence() -> Vec<(String, Vec<u8>)> {
    let lifecycle = |model| {
        Calls3::default()
            .instantiate(0, model)
            .read(0)
            .initialize(0, false)
            .step(0, false)
            .step(0, false)
            .read(0)
            .terminate(0)
            .read(0)
            .free(0)
    };
    let states = Calls3::default()
        .instantiate(0, 0)
        .initialize(0, false)
        .step(0, false)
        .state(0, 0)
        .step(0, false)
        .step(0, false)
        .state(0, 1)
        .state(0, 3)
        .step(0, false)
        .state(0, 2)
        .read(0);
    // An illegal call, a step past the stop time: the error state, left by a restore and a reset.
    let errors = Calls3::default()
        .instantiate(0, 0)
        .step(0, false)
        .reset(0)
        .initialize(0, true)
        .state(0, 0)
        .step(0, true)
        .step(0, true)
        .step(0, true)
        .read(0)
        .state(0, 1)
        .unavailable(0)
        .reset(0)
        .initialize(0, false)
        .step(0, false);
    let integers = Calls3::default()
        .instantiate(0, 0)
        .instantiate(1, 1)
        .integer(0, false, false, 0)
        .integer(0, false, true, 0)
        .reset(0)
        .integer(0, true, true, 1)
        .integer(0, true, false, 1)
        .initialize(0, false)
        .initialize(1, false)
        .integer(0, true, false, 0)
        .step(1, false)
        .read(1)
        .free(1);
    vec![
        ("lifecycle-shutter".into(), lifecycle(0).0),
        ("lifecycle-pointing".into(), lifecycle(1).0),
        ("states".into(), states.0),
        ("errors".into(), errors.0),
        ("integers".into(), integers.0),
    ]
}
