//! The call-sequence matrix of Model Exchange: the FMI 2.0 functions a Model Exchange importer
//! calls, with valid arguments, on an instance of the shutter made for Model Exchange, in each of
//! the interface's non-fatal states. The table below is written from FMI 2.0.4 §3.2.3 (the state
//! machine of Model Exchange; `fmi2_host::standard::model_exchange`), not from the layer's masks. Allowed → fmi2OK and the state the
//! standard prescribes; not allowed → fmi2Error, a log line naming the function and saying the
//! sequence was illegal, and the error state. Co-Simulation's own functions are illegal in every
//! state of a Model Exchange instance.

use crate::common::*;
use fmi2_host::sys::*;
use fmi2_host::{status_name, Instance, Instantiation, ERROR, OK};

use fmi2_host::standard::model_exchange::{Function as Call, State as MeState, FUNCTIONS as CALLS, STATES};
use Call::*;
use MeState::*;

fn instance(prefix: &str) -> Instance<'static> {
    let target = shutter();
    let name = unique(prefix);
    let how = Instantiation::model_exchange(&name, target.guid);
    Instance::instantiate(target.lib, &how)
        .unwrap_or_else(|| panic!("fmi2Instantiate(fmi2ModelExchange): {:?}", fmi2_host::messages_of(&name)))
}

/// A new Model Exchange instance brought into `state` by the calls an importer makes.
fn in_me_state(state: MeState, prefix: &str) -> Instance<'static> {
    let fmu = instance(prefix);
    if state == Instantiated {
        return fmu;
    }
    expect(fmu.setup_experiment(None, 0.0, None), OK, &fmu, "fmi2SetupExperiment");
    expect(fmu.enter_initialization_mode(), OK, &fmu, "fmi2EnterInitializationMode");
    if state == InitializationMode {
        return fmu;
    }
    expect(fmu.exit_initialization_mode(), OK, &fmu, "fmi2ExitInitializationMode");
    match state {
        EventMode => {}
        ContinuousTimeMode => expect(fmu.enter_continuous_time_mode(), OK, &fmu, "fmi2EnterContinuousTimeMode"),
        Terminated => expect(fmu.terminate(), OK, &fmu, "fmi2Terminate"),
        Error => expect(fmu.exit_initialization_mode(), ERROR, &fmu, "an illegal call"),
        Instantiated | InitializationMode => unreachable!(),
    }
    assert_eq!(me_state(&fmu), state, "reached {state:?}");
    fmu
}

/// The machine state, from the byte an FMU state carries (the layer's format, as `machine_state`
/// reads it): Model Exchange's two own states are 7 and 8.
fn me_state(fmu: &Instance) -> MeState {
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(fmu.get_fmu_state(&mut state), OK, "fmi2GetFMUstate: {:?}", fmu.messages());
    let bytes = fmu.serialize_fmu_state(state).expect("a state just handed out serializes");
    assert_eq!(fmu.free_fmu_state(&mut state), OK);
    let guid_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let byte = bytes[16 + guid_len];
    MeState::from_layer_byte(byte).unwrap_or_else(|| panic!("machine state byte {byte} in a Model Exchange instance"))
}

const STATE_COUNT: usize = 11;

fn call(fmu: &Instance, function: Call) -> fmi2Status {
    let raw = fmu.lib().raw();
    let c = fmu.component();
    let info = shutter_fmi::shutter::model_info();
    let states = info.continuous_states();
    let derivative = info.variables.iter().find(|v| v.derivative_of == Some(states[1])).expect("der(shaft.x)").value_reference;
    let mut x = [0.0; STATE_COUNT];
    match function {
        SetDebugLogging => fmu.set_debug_logging(true, &["logStatusError"]),
        SetupExperiment => fmu.setup_experiment(None, 0.0, None),
        EnterInitializationMode => fmu.enter_initialization_mode(),
        ExitInitializationMode => fmu.exit_initialization_mode(),
        Terminate => fmu.terminate(),
        Reset => fmu.reset(),
        GetReal => fmu.get_real(&[vr("Fy"), vr("omega")]).0,
        GetInteger => fmu.get_integer(&[vr("bearing.balls")]).0,
        SetReal => fmu.set_real(&[vr("omega")], &[0.0]),
        SetInteger => fmu.set_integer(&[], &[]),
        GetFmuState => {
            let mut s: fmi2FMUstate = std::ptr::null_mut();
            let status = fmu.get_fmu_state(&mut s);
            if !s.is_null() {
                fmu.free_fmu_state(&mut s);
            }
            status
        }
        SetFmuState => {
            let mut s: fmi2FMUstate = std::ptr::null_mut();
            fmu.get_fmu_state(&mut s);
            let status = fmu.set_fmu_state(s);
            fmu.free_fmu_state(&mut s);
            status
        }
        GetDirectionalDerivative => {
            let mut out = 0.0;
            // SAFETY: a live component; one unknown, one known, arrays of length one.
            unsafe { raw.fmi2GetDirectionalDerivative(c, &derivative, 1, &states[1], 1, &1.0, &mut out) }
        }
        EnterEventMode => fmu.enter_event_mode(),
        NewDiscreteStates => fmu.new_discrete_states().0,
        EnterContinuousTimeMode => fmu.enter_continuous_time_mode(),
        CompletedIntegratorStep => fmu.completed_integrator_step().0,
        SetTime => fmu.set_time(0.0),
        // The shaft centred and at rest: finite, so a refusal is the state machine's.
        SetContinuousStates => fmu.set_continuous_states(&x),
        GetDerivatives => fmu.get_derivatives(&mut x),
        GetEventIndicators => {
            let mut none: [f64; 0] = [];
            // SAFETY: no event indicators: ni = 0.
            unsafe { raw.fmi2GetEventIndicators(c, none.as_mut_ptr(), 0) }
        }
        GetContinuousStates => fmu.get_continuous_states(&mut x),
        GetNominalsOfContinuousStates => fmu.get_nominals_of_continuous_states(&mut x),
        DoStep => fmu.do_step(0.0, 1e-3),
        SetRealInputDerivatives => fmu.set_real_input_derivatives(&[vr("omega")], &[1], &[0.0]),
    }
}

#[test]
fn every_model_exchange_call_in_every_state_answers_as_the_standard_says() {
    let mut failures = Vec::new();
    let mut cases = 0;
    for function in CALLS {
        for state in STATES {
            let fmu = in_me_state(state, &format!("me-matrix-{function:?}-{state:?}"));
            cases += 1;
            let before = fmu.messages().len();
            let status = call(&fmu, function);
            let log: Vec<String> = fmu.messages()[before..].iter().map(|m| m.text.clone()).collect();
            let allowed = function.allowed().contains(&state);
            let (wanted, next) = if allowed { (OK, function.next_state(state)) } else { (ERROR, Error) };
            let mut problems = Vec::new();
            if status != wanted {
                problems.push(format!("returned {} instead of {}", status_name(status), status_name(wanted)));
            }
            if !allowed && !log.iter().any(|m| m.contains(&function.c_name()) && m.contains("must not be called in state")) {
                problems.push(format!("no log line says {} was illegal here: {log:?}", function.c_name()));
            }
            let after = me_state(&fmu);
            if after != next {
                problems.push(format!("left the instance in {after:?}, the standard prescribes {next:?}"));
            }
            if !problems.is_empty() {
                failures.push(format!("{} in {state:?}: {}", function.c_name(), problems.join("; ")));
            }
        }
    }
    assert!(failures.is_empty(), "{} of {cases} cases disagree with FMI 2.0:\n{}", failures.len(), failures.join("\n"));
    assert_eq!(cases, CALLS.len() * STATES.len());
    report("Model Exchange call sequence (six non-fatal states)", cases);
}

#[test]
fn the_model_exchange_table_is_the_standards() {
    // Spot checks of §3.2.3 entries that a careless transcription of the table gets wrong.
    assert!(GetEventIndicators.allowed().contains(&InitializationMode) && !GetDerivatives.allowed().contains(&InitializationMode));
    assert!(GetNominalsOfContinuousStates.allowed().contains(&Instantiated));
    assert!(SetReal.allowed().contains(&ContinuousTimeMode) && !SetInteger.allowed().contains(&ContinuousTimeMode));
    assert!(Terminate.allowed().contains(&ContinuousTimeMode) && !Terminate.allowed().contains(&Instantiated));
    assert!(DoStep.allowed().is_empty(), "fmi2DoStep is Co-Simulation's");
}
