//! `exchange_sequence`: the bytes of an input as up to [`MAX_OPERATIONS`] fmi2* calls on a Model
//! Exchange instance of one of the project's models, through the functions the exported symbols
//! forward to (`fmi_slave::fmi2`), every answer checked against FMI 2.0's Model Exchange calling
//! sequence (`fmi2_host::standard::model_exchange`): a call outside its states is fmi2Error and
//! leads to the error state; inside them, the status the arguments call for (a wrong array length,
//! a non-finite value, an unknown value reference: fmi2Error); a message naming the function for
//! every status but fmi2OK; the machine state the standard prescribes (read back from an FMU
//! state); finite values out.
//!
//! Encoding: each operation is `[op] [arguments...]`; `op` modulo 2 + 25 picks fmi2Instantiate
//! (the model by the next byte), fmi2FreeInstance, or one of the table's functions. Past the end of
//! the input every byte reads as 0.

use crate::capture::{self, Message};
use crate::input::{self, Input};
use crate::models::{models, Model};
use crate::oracle::{count_work, tracing};
use fmi2_host::standard::model_exchange::{Function, State, FUNCTIONS};
use fmi_slave::fmi2 as ffi;
use fmi_slave::fmi_sys::fmi2::*;
use fmi_slave::Causality;
use std::ffi::CString;

pub const MAX_OPERATIONS: usize = 64;

/// What an answer may be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Expect {
    Ok,
    Error,
    /// fmi2OK or fmi2Error: the model's own checks decide (a value's range, a state the model's
    /// equations cannot evaluate finitely).
    Either,
}

struct Live {
    c: fmi2Component,
    model: &'static Model,
    name: String,
    state: State,
    count: usize,
    /// A parameter was set since instantiation or reset: the set may be one the model cannot be
    /// built from (a shaft without tilt support), and whatever builds or evaluates it may refuse.
    dirty: bool,
}

impl Drop for Live {
    fn drop(&mut self) {
        // SAFETY: a component of fmi2Instantiate, freed once.
        unsafe { ffi::free_instance(self.c) };
    }
}

pub struct World {
    live: Option<Live>,
    serial: u64,
}

fn status_name(s: fmi2Status) -> &'static str {
    fmi2_host::status_name(s)
}

/// The machine state an FMU state of the instance records (the layer's format).
fn machine_state(c: fmi2Component) -> State {
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    let (status, _) = capture::during(|| unsafe { ffi::get_fmu_state(c, &mut s) });
    assert_eq!(status, fmi2Status_fmi2OK, "fmi2GetFMUstate is allowed in every non-fatal state");
    let mut size = 0;
    let mut bytes = Vec::new();
    capture::during(|| unsafe {
        ffi::serialized_fmu_state_size(c, s, &mut size);
        bytes.resize(size, 0u8);
        ffi::serialize_fmu_state(c, s, bytes.as_mut_ptr() as *mut fmi2Byte, size);
        ffi::free_fmu_state(c, &mut s);
    });
    let guid_len = u32::from_le_bytes(bytes[12..16].try_into().expect("the layer's header")) as usize;
    let byte = bytes[16 + guid_len];
    State::from_layer_byte(byte).unwrap_or_else(|| panic!("machine state byte {byte} in a Model Exchange instance"))
}

impl Default for World {
    fn default() -> Self {
        Self::new()
    }
}

impl World {
    pub fn new() -> Self {
        World { live: None, serial: 0 }
    }

    pub fn run(&mut self, input: &mut Input) {
        for _ in 0..MAX_OPERATIONS {
            if input.is_empty() {
                break;
            }
            let op = input.u8() as usize % (2 + FUNCTIONS.len());
            match op {
                0 => self.instantiate(input),
                1 => self.live = None,
                k => self.call(FUNCTIONS[k - 2], input),
            }
        }
        self.live = None;
    }

    fn instantiate(&mut self, input: &mut Input) {
        let offered: Vec<&'static Model> = models().iter().filter(|m| m.info.capabilities.model_exchange).collect();
        let model = offered[input.u8() as usize % offered.len()];
        self.serial += 1;
        let name = format!("exchange-fuzz-{}", self.serial);
        let (c_name, guid) = (CString::new(name.clone()).unwrap(), CString::new(model.guid).unwrap());
        let callbacks = fmi2CallbackFunctions {
            logger: Some(fmi_slave::fmi_sys::fmi2::logger::callback_logger_handler),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        self.live = None;
        let (c, messages) = capture::during(|| unsafe {
            ffi::instantiate(
                shutter_fmi::MODELS,
                c_name.as_ptr(),
                fmi2Type_fmi2ModelExchange,
                guid.as_ptr(),
                std::ptr::null(),
                &callbacks,
                fmi2False as fmi2Boolean,
                fmi2False as fmi2Boolean,
            )
        });
        assert!(!c.is_null(), "a model that declares Model Exchange refused it: {messages:?}");
        let count = model.info.continuous_states().len();
        self.live = Some(Live { c, model, name, state: State::Instantiated, count, dirty: false });
    }

    fn call(&mut self, function: Function, input: &mut Input) {
        let Some(live) = self.live.as_mut() else { return };
        let (c, model, count) = (live.c, live.model, live.count);
        let allowed = function.allowed().contains(&live.state);
        let (status, messages, by_arguments, set_parameter) = make_call(function, c, model, count, input);
        use Function::*;
        let builds_the_model = matches!(
            function,
            ExitInitializationMode
                | GetReal
                | GetDirectionalDerivative
                | NewDiscreteStates
                | SetTime
                | SetContinuousStates
                | GetDerivatives
                | GetContinuousStates
                | GetNominalsOfContinuousStates
        );
        let expect = match (allowed, by_arguments) {
            (false, _) => Expect::Error,
            (true, Expect::Ok) if live.dirty && builds_the_model => Expect::Either,
            (true, e) => e,
        };
        if tracing() {
            eprintln!("{} in {:?} -> {} (expected {expect:?}) {:?}", function.c_name(), live.state, status_name(status), messages);
        }
        let ok = status == fmi2Status_fmi2OK;
        match expect {
            Expect::Ok => assert!(ok, "{} in {:?} returned {}: {messages:?}", function.c_name(), live.state, status_name(status)),
            Expect::Error => assert_eq!(status, fmi2Status_fmi2Error, "{} in {:?}: {messages:?}", function.c_name(), live.state),
            Expect::Either => assert!(ok || status == fmi2Status_fmi2Error, "{} returned {}", function.c_name(), status_name(status)),
        }
        if !ok {
            let named =
                messages.iter().any(|m| m.instance == live.name && m.level == log::Level::Error && m.text.contains(&function.c_name()));
            assert!(named, "{} returned {} without an error message naming it: {messages:?}", function.c_name(), status_name(status));
            if !allowed {
                assert!(messages.iter().any(|m| m.text.contains("must not be called")), "an illegal call not called one: {messages:?}");
            }
        }
        live.state = if ok { function.next_state(live.state) } else { State::Error };
        if ok && set_parameter {
            live.dirty = true;
        }
        if ok && function == Reset {
            live.dirty = false;
        }
        assert_eq!(machine_state(c), live.state, "after {} ({})", function.c_name(), status_name(status));
    }
}

/// A Real the call reads or sets: one of the model's (the continuous inputs most often), or an
/// unknown value reference.
fn real_reference(model: &Model, input: &mut Input, settable: bool) -> (u32, Option<&'static fmi_slave::Variable>) {
    let pool: Vec<&'static fmi_slave::Variable> = if settable {
        let inputs: Vec<_> = model.reals.iter().copied().filter(|v| v.causality == Causality::Input).collect();
        if input.u8() >= 64 {
            inputs
        } else {
            model.reals.clone()
        }
    } else {
        model.reals.clone()
    };
    if input.u8() < 16 {
        (model.end_vr + input.u8() as u32, None)
    } else {
        let v = input.choose(&pool);
        (v.value_reference, Some(v))
    }
}

/// An array length: the model's state count mostly, sometimes another.
fn length(count: usize, input: &mut Input) -> usize {
    if input.u8() < 32 {
        input.u8() as usize % (count + 3)
    } else {
        count
    }
}

/// Makes the call with arguments from the input; returns its status, the messages logged, what
/// the arguments call for where the call is allowed, and whether it set a parameter.
fn make_call(
    function: Function,
    c: fmi2Component,
    model: &Model,
    count: usize,
    input: &mut Input,
) -> (fmi2Status, Vec<Message>, Expect, bool) {
    let mut set_parameter = false;
    use Function::*;
    let info = model.info;
    let states = info.continuous_states();
    let mut buffer = vec![0.0; count + 3];
    let (status, messages, expect) = match function {
        // Logging switched on (every category): what switching categories off does to the messages
        // is `call_sequence`'s to fuzz; here every refusal must explain itself.
        SetDebugLogging => {
            with(capture::during(|| unsafe { ffi::set_debug_logging(c, fmi2True as fmi2Boolean, 0, std::ptr::null()) }), Expect::Ok)
        }
        SetupExperiment => {
            let start = input.u8() as f64 * 1e-3;
            let (s, m) = capture::during(|| unsafe { ffi::setup_experiment(c, 0, 0.0, start, 0, 0.0) });
            (s, m, Expect::Ok)
        }
        EnterInitializationMode => with(capture::during(|| unsafe { ffi::enter_initialization_mode(c) }), Expect::Ok),
        ExitInitializationMode => with(capture::during(|| unsafe { ffi::exit_initialization_mode(c) }), Expect::Ok),
        Terminate => with(capture::during(|| unsafe { ffi::terminate(c) }), Expect::Ok),
        Reset => with(capture::during(|| unsafe { ffi::reset(c) }), Expect::Ok),
        GetReal => {
            let (vr, variable) = real_reference(model, input, false);
            let mut out = 0.0;
            let (s, m) = capture::during(|| unsafe { ffi::get_real(c, &vr, 1, &mut out) });
            count_work(1);
            if s == fmi2Status_fmi2OK {
                assert!(out.is_finite(), "fmi2GetReal of {vr} gave {out}");
            }
            (s, m, if variable.is_some() { Expect::Either } else { Expect::Error })
        }
        GetInteger => {
            let v = model.integers.first().copied();
            let vr = v.map_or(model.end_vr, |v| v.value_reference);
            let mut out = 0;
            with(capture::during(|| unsafe { ffi::get_integer(c, &vr, 1, &mut out) }), if v.is_some() { Expect::Ok } else { Expect::Error })
        }
        SetReal => {
            let (vr, variable) = real_reference(model, input, true);
            let value = match variable {
                Some(v) => input::real_for(v, input),
                None => input.f64(),
            };
            let expect = match variable {
                Some(_) if value.is_finite() => Expect::Either,
                _ => Expect::Error,
            };
            if tracing() {
                eprintln!("  {} = {value}", variable.map_or("(unknown)", |v| v.name.as_str()));
            }
            set_parameter = variable.is_some_and(|v| v.causality == Causality::Parameter);
            with(capture::during(|| unsafe { ffi::set_real(c, &vr, 1, &value) }), expect)
        }
        // The state machine only: which Integer may be set where is the matrix's and bad_values'.
        SetInteger => with(capture::during(|| unsafe { ffi::set_integer(c, std::ptr::null(), 0, std::ptr::null()) }), Expect::Ok),
        GetFmuState => {
            let mut s: fmi2FMUstate = std::ptr::null_mut();
            let answer = capture::during(|| unsafe { ffi::get_fmu_state(c, &mut s) });
            capture::during(|| unsafe { ffi::free_fmu_state(c, &mut s) });
            with(answer, Expect::Ok)
        }
        SetFmuState => {
            let mut s: fmi2FMUstate = std::ptr::null_mut();
            capture::during(|| unsafe { ffi::get_fmu_state(c, &mut s) });
            let answer = capture::during(|| unsafe { ffi::set_fmu_state(c, s) });
            capture::during(|| unsafe { ffi::free_fmu_state(c, &mut s) });
            with(answer, Expect::Ok)
        }
        GetDirectionalDerivative => {
            let derivative = info.variables.iter().find(|v| v.derivative_of.is_some()).map(|v| v.value_reference);
            let (unknown, known) = (derivative.unwrap_or(model.end_vr), states.first().copied().unwrap_or(model.end_vr));
            let (seed, mut out) = (input.f64(), 0.0);
            let answer = capture::during(|| unsafe { ffi::get_directional_derivative(c, &unknown, 1, &known, 1, &seed, &mut out) });
            count_work(1);
            let expect = if info.capabilities.provides_directional_derivative && seed.is_finite() { Expect::Either } else { Expect::Error };
            if answer.0 == fmi2Status_fmi2OK {
                assert!(out.is_finite(), "a directional derivative of {out}");
            }
            with(answer, expect)
        }
        EnterEventMode => with(capture::during(|| unsafe { ffi::enter_event_mode(c) }), Expect::Ok),
        NewDiscreteStates => {
            let mut event = std::mem::MaybeUninit::<fmi2EventInfo>::zeroed();
            with(capture::during(|| unsafe { ffi::new_discrete_states(c, event.as_mut_ptr()) }), Expect::Ok)
        }
        EnterContinuousTimeMode => with(capture::during(|| unsafe { ffi::enter_continuous_time_mode(c) }), Expect::Ok),
        CompletedIntegratorStep => {
            let (mut enter, mut stop) = (0, 0);
            with(capture::during(|| unsafe { ffi::completed_integrator_step(c, 1, &mut enter, &mut stop) }), Expect::Ok)
        }
        SetTime => {
            let t = if input.u8() < 32 { input.f64() } else { input::time(input) };
            with(capture::during(|| unsafe { ffi::set_time(c, t) }), if t.is_finite() { Expect::Ok } else { Expect::Error })
        }
        SetContinuousStates => {
            let n = length(count, input);
            // Near the start state (zero, scaled by the nominals) mostly, anything sometimes.
            let mut nominals = vec![1.0; count];
            capture::during(|| unsafe { ffi::get_nominals_of_continuous_states(c, nominals.as_mut_ptr(), count) });
            let wild = input.u8() < 32;
            for (i, x) in buffer.iter_mut().take(n).enumerate() {
                let scale = nominals.get(i).copied().filter(|v| v.is_finite() && *v > 0.0).unwrap_or(1.0);
                *x = if wild { input.f64() } else { scale * (input.u8() as f64 - 128.0) / 64.0 };
            }
            let finite = buffer[..n].iter().all(|v| v.is_finite());
            let expect = if n == count && finite { Expect::Ok } else { Expect::Error };
            with(capture::during(|| unsafe { ffi::set_continuous_states(c, buffer.as_ptr(), n) }), expect)
        }
        GetDerivatives | GetContinuousStates | GetNominalsOfContinuousStates => {
            let n = length(count, input);
            let answer = capture::during(|| unsafe {
                match function {
                    GetDerivatives => ffi::get_derivatives(c, buffer.as_mut_ptr(), n),
                    GetContinuousStates => ffi::get_continuous_states(c, buffer.as_mut_ptr(), n),
                    _ => ffi::get_nominals_of_continuous_states(c, buffer.as_mut_ptr(), n),
                }
            });
            count_work(1);
            if answer.0 == fmi2Status_fmi2OK {
                assert!(buffer[..n].iter().all(|v| v.is_finite()), "{} gave {:?}", function.c_name(), &buffer[..n]);
            }
            // A state set from outside may be one the equations cannot evaluate finitely.
            let by_length = if n != count {
                Expect::Error
            } else if function == GetDerivatives {
                Expect::Either
            } else {
                Expect::Ok
            };
            with(answer, by_length)
        }
        GetEventIndicators => {
            let n = input.u8() as usize % 3;
            let expect = if n == 0 { Expect::Ok } else { Expect::Error };
            with(capture::during(|| unsafe { ffi::get_event_indicators(c, buffer.as_mut_ptr(), n) }), expect)
        }
        DoStep => with(capture::during(|| unsafe { ffi::do_step(c, 0.0, 1e-3, 1) }), Expect::Error),
        SetRealInputDerivatives => {
            let vr = model.reals.iter().find(|v| v.causality == Causality::Input).map_or(0, |v| v.value_reference);
            with(capture::during(|| unsafe { ffi::set_real_input_derivatives(c, &vr, 1, &1, &0.0) }), Expect::Error)
        }
    };
    (status, messages, expect, set_parameter)
}

fn with((status, messages): (fmi2Status, Vec<Message>), expect: Expect) -> (fmi2Status, Vec<Message>, Expect) {
    (status, messages, expect)
}
