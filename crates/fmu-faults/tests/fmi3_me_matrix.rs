//! The call-sequence matrix of FMI 3.0 Model Exchange: the functions a Model Exchange importer
//! calls, with valid arguments, on the shutter instantiated for Model Exchange, in each state of
//! the interface. The table is written from the FMI 3.0.2 text (modelica/fmi-standard at
//! b8778dea: docs/2_3_common_states.adoc's "Allowed Function Calls" of each state and the super
//! states FMU State Settable and Initialized, docs/3_2_model_exchange_api.adoc for Continuous-Time
//! Mode), not from the layer's masks. After fmi3Error the FMU is in Terminated (§2.3), so the error
//! state allows what Terminated allows. Where the text is silent, the table takes the Reference
//! FMUs' reading and says so at the entry. Allowed → fmi3OK and the state the standard prescribes;
//! not allowed → fmi3Error, a log line naming the function and saying it must not be called, and the
//! error state. In-process, as the exports call them.

mod fmi3_support;

use fmi3_support::{calls, log_message, machine_state_byte, status_name, take_log};
use fmi_slave::fmi3::*;
use fmi_slave::fmi_sys::fmi3::*;
use std::ffi::CString;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum MeState {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    /// After an fmi3Error: Terminated in the standard's words.
    TerminatedAfterError,
}
use MeState::*;

const STATES: [MeState; 6] = [Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated, TerminatedAfterError];
const SETTABLE: &[MeState] = &STATES;
/// Initialization Mode, the Initialized super state (Event and Continuous-Time Mode), Terminated.
const AFTER_INSTANTIATION: &[MeState] = &[InitializationMode, EventMode, ContinuousTimeMode, Terminated, TerminatedAfterError];

calls! {
    SetDebugLogging,
    EnterInitializationMode,
    ExitInitializationMode,
    EnterEventMode,
    Terminate,
    Reset,
    GetFloat64,
    SetFloat64Input,
    SetInt32Empty,
    GetFMUState,
    SetFMUState,
    SerializeFMUState,
    GetDirectionalDerivative,
    UpdateDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetContinuousStateDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    GetNumberOfContinuousStates,
    DoStep,
}
use Call::*;

impl Call {
    fn c_name(self) -> String {
        format!("fmi3{}", format!("{self:?}").trim_end_matches("Input").trim_end_matches("Empty"))
    }

    fn allowed(self) -> &'static [MeState] {
        match self {
            // FMU State Settable: every state of the machine.
            SetDebugLogging | Reset | GetFMUState | SetFMUState | SerializeFMUState => SETTABLE,
            EnterInitializationMode => &[Instantiated],
            ExitInitializationMode => &[InitializationMode],
            EnterEventMode => &[ContinuousTimeMode],
            // The Initialized super state.
            Terminate => &[EventMode, ContinuousTimeMode],
            // Instantiated lists start values to get but not the function (Reference FMUs: allowed).
            GetFloat64 => &STATES,
            // Instantiated, Initialization, Event Mode (inputs) and Continuous-Time Mode (continuous
            // inputs); no setter in Terminated.
            SetFloat64Input => &[Instantiated, InitializationMode, EventMode, ContinuousTimeMode],
            // No Int32 is continuous: nothing is settable in Continuous-Time Mode (Reference FMUs'
            // mask excludes it too).
            SetInt32Empty => &[Instantiated, InitializationMode, EventMode],
            GetDirectionalDerivative | GetContinuousStateDerivatives | GetEventIndicators | GetContinuousStates => AFTER_INSTANTIATION,
            GetNominalsOfContinuousStates => AFTER_INSTANTIATION,
            UpdateDiscreteStates | EnterContinuousTimeMode => &[EventMode],
            CompletedIntegratorStep | SetContinuousStates => &[ContinuousTimeMode],
            // Listed under Continuous-Time Mode; Event Mode is silent (Reference FMUs: allowed).
            SetTime => &[EventMode, ContinuousTimeMode],
            // Listed under Instantiated and Event Mode, silent elsewhere (Reference FMUs: any state).
            GetNumberOfContinuousStates => &STATES,
            DoStep => &[],
        }
    }

    fn next(self, state: MeState) -> MeState {
        match self {
            EnterInitializationMode => InitializationMode,
            ExitInitializationMode | EnterEventMode => EventMode,
            EnterContinuousTimeMode => ContinuousTimeMode,
            Terminate => Terminated,
            Reset => Instantiated,
            _ => state,
        }
    }
}

fn vr(name: &str) -> u32 {
    shutter_fmi::shutter::model_info().variable_by_name(name).unwrap_or_else(|| panic!("{name}")).value_reference
}

const STATE_COUNT: usize = 11;

fn in_state(state: MeState) -> fmi3Instance {
    let name = CString::new("me-matrix").unwrap();
    let token = CString::new(shutter_fmi::shutter::guid()).unwrap();
    let c = unsafe {
        instantiate_model_exchange(
            shutter_fmi::MODELS,
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            true,
            std::ptr::null_mut(),
            Some(log_message),
        )
    };
    assert!(!c.is_null(), "{:?}", take_log());
    let ok = |status: fmi3Status, what: &str| assert_eq!(status, fmi3Status_fmi3OK, "{what}: {:?}", take_log());
    if state != Instantiated {
        ok(unsafe { enter_initialization_mode(c, false, 0.0, 0.0, false, 0.0) }, "fmi3EnterInitializationMode");
    }
    if !matches!(state, Instantiated | InitializationMode) {
        ok(unsafe { exit_initialization_mode(c) }, "fmi3ExitInitializationMode");
    }
    match state {
        ContinuousTimeMode => ok(unsafe { enter_continuous_time_mode(c) }, "fmi3EnterContinuousTimeMode"),
        Terminated => ok(unsafe { terminate(c) }, "fmi3Terminate"),
        TerminatedAfterError => assert_eq!(unsafe { exit_initialization_mode(c) }, fmi3Status_fmi3Error, "an illegal call"),
        _ => {}
    }
    take_log();
    c
}

/// The machine state an FMU state of the instance records.
fn machine_state(c: fmi3Instance) -> MeState {
    match machine_state_byte(c) {
        Ok(0) => Instantiated,
        Ok(1) => InitializationMode,
        Ok(4) => Terminated,
        Ok(5) => TerminatedAfterError,
        Ok(7) => EventMode,
        Ok(8) => ContinuousTimeMode,
        other => panic!("machine state {other:?} in a Model Exchange instance: {:?}", take_log()),
    }
}

fn call(c: fmi3Instance, call: Call) -> fmi3Status {
    let (omega, fy) = (vr("omega"), vr("Fy"));
    let info = shutter_fmi::shutter::model_info();
    let states = info.continuous_states();
    let derivative = info.variables.iter().find(|v| v.derivative_of == Some(states[1])).expect("der(shaft.x)").value_reference;
    let mut x = [0.0; STATE_COUNT];
    let category = c"logStatusError".as_ptr();
    let with_state = |body: &dyn Fn(fmi3FMUState) -> fmi3Status| {
        let mut s: fmi3FMUState = std::ptr::null_mut();
        unsafe { get_fmu_state(c, &mut s) };
        take_log();
        let status = body(s);
        unsafe { free_fmu_state(c, &mut s) };
        status
    };
    let (mut b1, mut b2, mut b3, mut b4, mut b5, mut next) = (false, false, false, false, false, 0.0);
    unsafe {
        match call {
            SetDebugLogging => set_debug_logging(c, true, 1, &category),
            EnterInitializationMode => enter_initialization_mode(c, false, 0.0, 0.0, false, 0.0),
            ExitInitializationMode => exit_initialization_mode(c),
            EnterEventMode => enter_event_mode(c),
            Terminate => terminate(c),
            Reset => reset(c),
            GetFloat64 => get_float64(c, [fy, omega].as_ptr(), 2, [0.0; 2].as_mut_ptr(), 2),
            SetFloat64Input => set_float64(c, &omega, 1, &0.1, 1),
            SetInt32Empty => set_int32(c, std::ptr::null(), 0, std::ptr::null(), 0),
            GetFMUState => with_state(&|_| {
                let mut s: fmi3FMUState = std::ptr::null_mut();
                let status = get_fmu_state(c, &mut s);
                free_fmu_state(c, &mut s);
                status
            }),
            SetFMUState => with_state(&|s| set_fmu_state(c, s)),
            SerializeFMUState => with_state(&|s| {
                let mut size = 0;
                serialized_fmu_state_size(c, s, &mut size);
                let mut buffer = vec![0u8; size];
                serialize_fmu_state(c, s, buffer.as_mut_ptr(), size)
            }),
            GetDirectionalDerivative => {
                let mut out = 0.0;
                get_directional_derivative(c, &derivative, 1, &states[1], 1, &1.0, 1, &mut out, 1)
            }
            UpdateDiscreteStates => update_discrete_states(c, &mut b1, &mut b2, &mut b3, &mut b4, &mut b5, &mut next),
            EnterContinuousTimeMode => enter_continuous_time_mode(c),
            CompletedIntegratorStep => completed_integrator_step(c, true, &mut b1, &mut b2),
            SetTime => set_time(c, 0.0),
            SetContinuousStates => set_continuous_states(c, x.as_ptr(), STATE_COUNT),
            GetContinuousStateDerivatives => get_continuous_state_derivatives(c, x.as_mut_ptr(), STATE_COUNT),
            GetEventIndicators => get_event_indicators(c, x.as_mut_ptr(), 0),
            GetContinuousStates => get_continuous_states(c, x.as_mut_ptr(), STATE_COUNT),
            GetNominalsOfContinuousStates => get_nominals_of_continuous_states(c, x.as_mut_ptr(), STATE_COUNT),
            GetNumberOfContinuousStates => get_number_of_continuous_states(c, &mut 0),
            DoStep => {
                let (mut event, mut stop, mut early, mut last) = (false, false, false, 0.0);
                do_step(c, 0.0, 1e-3, true, &mut event, &mut stop, &mut early, &mut last)
            }
        }
    }
}

#[test]
fn every_model_exchange_call_in_every_state_answers_as_fmi3_says() {
    let mut failures = Vec::new();
    let mut cases = 0;
    for &function in CALLS {
        for state in STATES {
            cases += 1;
            let c = in_state(state);
            let status = call(c, function);
            let log = take_log();
            let allowed = function.allowed().contains(&state);
            let (wanted, next) =
                if allowed { (fmi3Status_fmi3OK, function.next(state)) } else { (fmi3Status_fmi3Error, TerminatedAfterError) };
            let mut problems = Vec::new();
            if status != wanted {
                problems.push(format!("returned {} instead of {}", status_name(status), status_name(wanted)));
            }
            if !allowed
                && !log.iter().any(|m| m.contains(&function.c_name()) && (m.contains("must not be called") || m.contains("not provided")))
            {
                problems.push(format!("no log line says {} was refused here: {log:?}", function.c_name()));
            }
            let after = machine_state(c);
            if after != next {
                problems.push(format!("left the instance in {after:?}, the standard prescribes {next:?}"));
            }
            unsafe { free_instance(c) };
            if !problems.is_empty() {
                failures.push(format!("{} in {state:?}: {}", function.c_name(), problems.join("; ")));
            }
        }
    }
    assert!(failures.is_empty(), "{} of {cases} cases disagree with FMI 3.0:\n{}", failures.len(), failures.join("\n"));
    assert_eq!(cases, CALLS.len() * STATES.len());
    eprintln!("hardening: FMI 3.0 Model Exchange call sequence: {cases} cases");
}

#[test]
fn the_table_is_fmi3s_not_fmi2s() {
    // Where FMI 3.0's Model Exchange differs from FMI 2.0's.
    assert!(!EnterEventMode.allowed().contains(&EventMode), "FMI 3.0 enters Event Mode from Continuous-Time Mode only");
    assert!(!GetNominalsOfContinuousStates.allowed().contains(&Instantiated), "FMI 2.0 allows it there, FMI 3.0 does not list it");
    assert!(GetContinuousStateDerivatives.allowed().contains(&InitializationMode), "FMI 2.0 does not allow it there");
    assert_eq!(GetDirectionalDerivative.allowed(), AFTER_INSTANTIATION);
}
