//! What a model provides to the layer: its interface ([`ModelInfo`]) and a [`Slave`] per instance.

use crate::description::ModelInfo;
use std::any::Any;
use std::path::PathBuf;

/// A model's part of an FMU state as the layer holds it in memory between fmi2GetFMUstate and
/// fmi2SetFMUstate: whatever the model finds quickest to take and put back.
pub type Snapshot = Box<dyn Any + Send>;

/// Why a step could not be completed.
#[derive(Debug, Clone, PartialEq)]
pub enum StepFailure {
    /// The step could not be computed, the instance is still at the step's start
    /// (fmi2Discard: the master may roll back or terminate).
    Discard(String),
    /// The instance cannot continue (fmi2Error).
    Error(String),
}

/// What the model says when an event has been handled (fmi2NewDiscreteStates'
/// fmi2EventInfo, fmi3UpdateDiscreteStates' outputs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventUpdate {
    /// The next instant the model's equations change (a corner of a profile): the importer's solver
    /// must stop there and enter Event Mode.
    pub next_time_event_s: Option<f64>,
    /// The event changed the continuous states: the importer must read them again.
    pub values_of_continuous_states_changed: bool,
    pub nominals_of_continuous_states_changed: bool,
    /// The model cannot go on (the importer terminates).
    pub terminate_simulation: bool,
}

/// A model's side of Model Exchange: the importer's solver owns the time and the continuous states,
/// sets them and asks for their derivatives. The layer has checked the calling sequence and that
/// every array has [`Exchange::continuous_state_count`] elements and every value set is finite.
pub trait Exchange {
    fn continuous_state_count(&self) -> usize;
    fn set_time(&mut self, time_s: f64) -> Result<(), String>;
    fn set_continuous_states(&mut self, states: &[f64]) -> Result<(), String>;
    fn get_continuous_states(&mut self, states: &mut [f64]) -> Result<(), String>;
    fn get_derivatives(&mut self, derivatives: &mut [f64]) -> Result<(), String>;
    fn get_nominals(&mut self, nominals: &mut [f64]) -> Result<(), String>;
    /// The event at the current time is handled (entered Event Mode, or initialization ended): the
    /// model updates its discrete states and says what changed and when the next time event is.
    fn update_discrete_states(&mut self) -> Result<EventUpdate, String>;
    /// Σⱼ ∂unknownᵢ/∂knownⱼ · seedⱼ into `sensitivity` (fmi2GetDirectionalDerivative) at the current
    /// time, state and inputs. The layer has checked that each unknown is a state derivative or an
    /// output and each known a continuous state or an input, that the arrays' lengths match and the
    /// seed is finite. Only for a model that declares providesDirectionalDerivative.
    fn directional_derivative(
        &mut self,
        _unknowns: &[u32],
        _knowns: &[u32],
        _seed: &[f64],
        _sensitivity: &mut [f64],
    ) -> Result<(), String> {
        Err("not provided".into())
    }
}

/// One model instance. The layer has already checked the calling sequence, the value reference and
/// its type, the causality rules, and that Reals are finite; the model checks its own value ranges.
pub trait Slave {
    fn get_real(&mut self, vr: u32) -> Result<f64, String>;
    /// Several Reals in one call (fmi2GetReal with nvr values); on failure, the position of the
    /// value that failed and why. The layer has checked every value reference first. The default
    /// reads them one by one, and since it is compiled for each model, without a virtual call each.
    fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), (usize, String)> {
        for (k, (vr, out)) in vrs.iter().zip(values.iter_mut()).enumerate() {
            *out = self.get_real(*vr).map_err(|m| (k, m))?;
        }
        Ok(())
    }
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String>;
    /// Several Reals in one call; on failure, the position of the value refused and why. The layer
    /// has checked every value reference, its settability and finiteness first.
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), (usize, String)> {
        for (k, (vr, value)) in vrs.iter().zip(values).enumerate() {
            self.set_real(*vr, *value).map_err(|m| (k, m))?;
        }
        Ok(())
    }
    fn get_integer(&mut self, _vr: u32) -> Result<i32, String> {
        Err("the model has no Integer variables".into())
    }
    fn set_integer(&mut self, _vr: u32, _value: i32) -> Result<(), String> {
        Err("the model has no Integer variables".into())
    }
    fn get_boolean(&mut self, _vr: u32) -> Result<bool, String> {
        Err("the model has no Boolean variables".into())
    }
    fn set_boolean(&mut self, _vr: u32, _value: bool) -> Result<(), String> {
        Err("the model has no Boolean variables".into())
    }
    /// The `order`-th time derivative of a Real input at the current communication point.
    fn set_real_input_derivative(&mut self, vr: u32, order: i32, value: f64) -> Result<(), String>;
    fn setup_experiment(&mut self, _start_time: f64, _stop_time: Option<f64>, _tolerance: Option<f64>) -> Result<(), String> {
        Ok(())
    }
    fn enter_initialization_mode(&mut self) -> Result<(), String> {
        Ok(())
    }
    /// Parameters are final from here on: validate them and build the simulation.
    fn exit_initialization_mode(&mut self) -> Result<(), String>;
    /// Advances from `t` to `t + h`. On failure the model must still be at `t`.
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure>;
    /// Back to the state right after instantiation (start values).
    fn reset(&mut self);
    /// A warning the model has for the importer, taken (each is handed over once). The layer asks
    /// after fmiExitInitializationMode and after each fmiDoStep, the calls where a model uses the
    /// values it was given, and logs each as a Warning (category `logStatusWarning`) prefixed with the
    /// call's name; the call's own status is not changed by it (docs/warnings.md says why). A model
    /// judges there, not in the setters, so that the order in which values were set does not matter.
    fn take_warning(&mut self) -> Option<String> {
        None
    }
    /// Units of work this instance has done so far (a model's right-hand-side evaluations, say),
    /// never decreasing until a reset: a test or fuzzer bounds an input's cost by it, the same on
    /// every machine, where a wall-clock limit would depend on the machine and its load.
    fn work(&self) -> u64 {
        0
    }
    /// The model's Model Exchange side, for a model that offers it ([`InstantiateContext::model_exchange`]
    /// says which interface the importer instantiated).
    fn exchange(&mut self) -> Option<&mut dyn Exchange> {
        None
    }
    /// Everything needed to continue bit-identically, as bytes: the model's part of a serialized FMU
    /// state (fmi2SerializeFMUstate).
    fn save_state(&self) -> Vec<u8>;
    /// Takes back bytes from [`Slave::save_state`] of any instance of this model, or from outside
    /// (fmi2DeSerializeFMUstate): everything is checked, and a refused state changes nothing.
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), String>;

    /// The in-memory form of the state (fmi2GetFMUstate). It only ever comes back to this instance
    /// ([`Slave::restore_snapshot`]), so it needs no parsing and no checks; the default is the bytes.
    fn snapshot(&self) -> Snapshot {
        Box::new(self.save_state())
    }
    /// Overwrites a snapshot this instance took before (fmi2GetFMUstate on a state already handed
    /// out), reusing its allocations where the model can.
    fn snapshot_into(&self, slot: &mut Snapshot) {
        *slot = self.snapshot();
    }
    /// Puts back a snapshot this instance took ([`Slave::snapshot`]).
    fn restore_snapshot(&mut self, snapshot: &(dyn Any + Send)) -> Result<(), String> {
        match snapshot.downcast_ref::<Vec<u8>>() {
            Some(bytes) => self.restore_state(bytes),
            None => Err("not a snapshot of this model".into()),
        }
    }
    /// The bytes of a snapshot ([`Slave::save_state`]'s form), for fmi2SerializeFMUstate.
    fn snapshot_bytes(&self, snapshot: &(dyn Any + Send)) -> Result<Vec<u8>, String> {
        snapshot.downcast_ref::<Vec<u8>>().cloned().ok_or_else(|| "not a snapshot of this model".into())
    }
}

/// What fmi2Instantiate passes on to a model.
#[derive(Debug, Clone, PartialEq)]
pub struct InstantiateContext {
    pub instance_name: String,
    /// `resources/` of the unpacked FMU, when the importer gave a file URI.
    pub resource_dir: Option<PathBuf>,
    /// Instantiated for Model Exchange (the importer integrates), not Co-Simulation.
    pub model_exchange: bool,
}

/// A model the binary can host, selected by the GUID passed to fmi2Instantiate.
#[derive(Clone, Copy)]
pub struct ModelFactory {
    pub info: fn() -> &'static ModelInfo,
    pub guid: fn() -> &'static str,
    pub create: fn(&InstantiateContext) -> Result<Box<dyn Slave>, String>,
    /// For a model whose interface a file in `resources/` can configure: that file, and the
    /// interface it makes. `info` and `guid` are then the interface without the file.
    pub configured_by: Option<ConfiguredBy>,
}

/// A file in an FMU's `resources/` that sets a model's interface (its variables, hence its GUID):
/// the FMU is instantiated with the interface the file makes, and refused when that interface is not
/// the one its modelDescription.xml declares.
#[derive(Clone, Copy)]
pub struct ConfiguredBy {
    /// The file's name in `resources/`.
    pub resource: &'static str,
    /// The interface the file's bytes make, or why they make none. Called at every instantiation:
    /// an implementation keeps what it built (the returned reference lives as long as the binary).
    pub configure: fn(&[u8]) -> Result<&'static Configured, String>,
}

/// What makes an instance of a model.
pub type CreateSlave = dyn Fn(&InstantiateContext) -> Result<Box<dyn Slave>, String> + Send + Sync;

/// A model's interface as a resource configured it, and how to make an instance of it.
pub struct Configured {
    pub info: ModelInfo,
    pub guid: String,
    pub create: Box<CreateSlave>,
}
