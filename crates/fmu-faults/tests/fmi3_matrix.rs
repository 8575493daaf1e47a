//! The call-sequence matrix of FMI 3.0 Co-Simulation: every fmi3* function an instance takes,
//! called with valid arguments in every state, against a table written from the FMI 3.0 standard
//! (§2.3 "FMU states", §4.2 Co-Simulation; not from the layer's masks) for an FMU without event
//! mode, clocks, intermediate update, derivatives or structural parameters. Allowed → its answer
//! and the state the standard prescribes; not allowed or not provided → fmi3Error, a log line naming
//! the function, and the error state (FMI 3.0 "Terminated" after an error); in the fatal state →
//! fmi3Fatal for everything. The functions are called in-process, as the exports call them.

mod fmi3_support;

use fmi3_support::{calls, log_message, machine_state_byte, status_name, take_log};
use fmi_slave::fmi3::*;
use fmi_slave::fmi_sys::fmi3::*;
use std::ffi::CString;

use fmi2_host::standard::fmi3::{Function, State, State::*};

calls! {
    SetDebugLogging,
    EnterInitializationMode,
    ExitInitializationMode,
    EnterEventMode,
    Terminate,
    Reset,
    GetFloat64,
    GetInt32,
    GetInt64,
    GetBoolean,
    /// A type no variable has, with no value references.
    GetStringEmpty,
    SetFloat64Input,
    SetInt32Parameter,
    SetInt64Parameter,
    SetBooleanEmpty,
    GetFMUState,
    SetFMUState,
    FreeFMUState,
    SerializedFMUStateSize,
    SerializeFMUState,
    DeserializeFMUState,
    GetOutputDerivatives,
    DoStep,
    EnterStepMode,
    GetClock,
    UpdateDiscreteStates,
    EnterConfigurationMode,
    GetNumberOfVariableDependencies,
    SetTime,
}

impl Call {
    fn c_name(self) -> String {
        let name = format!("{self:?}");
        let name = name.trim_end_matches("Empty").trim_end_matches("Input").trim_end_matches("Parameter");
        format!("fmi3{name}")
    }

    /// The standard's group of the call (`fmi2_host::standard::fmi3`).
    fn function(self) -> Function {
        use Call::*;
        match self {
            SetDebugLogging => Function::SetDebugLogging,
            EnterInitializationMode => Function::EnterInitializationMode,
            ExitInitializationMode => Function::ExitInitializationMode,
            Terminate => Function::Terminate,
            Reset => Function::Reset,
            GetFloat64 | GetInt32 | GetInt64 | GetBoolean | GetStringEmpty => Function::Get,
            SetFloat64Input | SetBooleanEmpty => Function::SetInput,
            SetInt32Parameter | SetInt64Parameter => Function::SetFixedParameter,
            GetFMUState | SetFMUState | FreeFMUState | SerializedFMUStateSize | SerializeFMUState | DeserializeFMUState => {
                Function::FmuState
            }
            GetOutputDerivatives => Function::GetOutputDerivatives,
            GetNumberOfVariableDependencies => Function::Get,
            DoStep => Function::DoStep,
            EnterEventMode | EnterStepMode | GetClock | UpdateDiscreteStates | EnterConfigurationMode | SetTime => Function::Unavailable,
        }
    }

    fn allowed(self) -> &'static [State] {
        self.function().allowed()
    }

    /// The states the function itself may be called in; where it is but `allowed` is not, the
    /// refusal is the variable's (a fixed parameter after initialisation), not the sequence's.
    fn function_allowed(self) -> &'static [State] {
        match self.function() {
            Function::SetFixedParameter => Function::SetInput.allowed(),
            f => f.allowed(),
        }
    }

    /// What this FMU answers where a call is allowed: OK, or fmi3Error for what its
    /// modelDescription.xml declares it does not provide.
    fn answer_where_allowed(self) -> fmi3Status {
        match self {
            // maxOutputDerivativeOrder = 0, providesPerElementDependencies = false.
            Call::GetOutputDerivatives | Call::GetNumberOfVariableDependencies => fmi3Status_fmi3Error,
            _ => fmi3Status_fmi3OK,
        }
    }

    fn next_state(self, state: State) -> State {
        self.function().next_state(state)
    }
}

fn vr(name: &str) -> u32 {
    shutter_fmi::shutter::model_info().variable_by_name(name).unwrap_or_else(|| panic!("{name}")).value_reference
}

/// An instance of the fault-injection model (the shutter model plus `fault.site`), driven into
/// `state` through legal calls only.
fn in_state(state: State) -> fmi3Instance {
    let name = CString::new("matrix").unwrap();
    let token = CString::new(fmu_faults::guid()).unwrap();
    let c = unsafe {
        instantiate_co_simulation(
            fmu_faults::MODELS,
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            true,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            Some(log_message),
            None,
        )
    };
    assert!(!c.is_null(), "{:?}", take_log());
    let ok = |status: fmi3Status, what: &str| assert_eq!(status, fmi3Status_fmi3OK, "{what}: {:?}", take_log());
    if state == Fatal {
        let site = fmu_faults::site_value_reference();
        ok(unsafe { set_int32(c, &site, 1, &(fmu_faults::Site::DoStep as i32), 1) }, "fault.site");
    }
    if state != Instantiated {
        ok(unsafe { enter_initialization_mode(c, false, 0.0, 0.0, false, 0.0) }, "fmi3EnterInitializationMode");
    }
    if !matches!(state, Instantiated | InitializationMode) {
        ok(unsafe { exit_initialization_mode(c) }, "fmi3ExitInitializationMode");
    }
    match state {
        Terminated => ok(unsafe { terminate(c) }, "fmi3Terminate"),
        TerminatedAfterError => assert_eq!(unsafe { exit_initialization_mode(c) }, fmi3Status_fmi3Error, "an illegal call"),
        Fatal => assert_eq!(step(c), fmi3Status_fmi3Fatal, "a step that panics"),
        _ => {}
    }
    take_log();
    c
}

fn step(c: fmi3Instance) -> fmi3Status {
    let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
    unsafe { do_step(c, 0.0, 1e-3, true, &mut event, &mut terminate, &mut early, &mut last) }
}

/// The machine state an FMU state of the instance records; in the fatal state there is none.
fn machine_state(c: fmi3Instance) -> State {
    match machine_state_byte(c) {
        Err(status) if status == fmi3Status_fmi3Fatal => Fatal,
        Err(status) => panic!("fmi3GetFMUState returned {}", status_name(status)),
        Ok(0) => Instantiated,
        Ok(1) => InitializationMode,
        Ok(2) => StepMode,
        Ok(4) => Terminated,
        Ok(5) => TerminatedAfterError,
        Ok(other) => panic!("machine state byte {other}, which FMI 3.0 does not have"),
    }
}

/// Makes the call; the FMU-state functions first obtain a state where one can be had.
fn call(c: fmi3Instance, call: Call) -> fmi3Status {
    let (omega, fy, balls, method) = (vr("omega"), vr("Fy"), vr("bearing.balls"), vr("solver.method"));
    let with_state = |body: &dyn Fn(fmi3FMUState) -> fmi3Status| {
        let mut s: fmi3FMUState = std::ptr::null_mut();
        unsafe { get_fmu_state(c, &mut s) };
        take_log();
        let status = body(s);
        if !s.is_null() {
            unsafe { free_fmu_state(c, &mut s) };
        }
        status
    };
    let category = c"logStatusError".as_ptr();
    unsafe {
        match call {
            Call::SetDebugLogging => set_debug_logging(c, true, 1, &category),
            Call::EnterInitializationMode => enter_initialization_mode(c, false, 0.0, 0.0, false, 0.0),
            Call::ExitInitializationMode => exit_initialization_mode(c),
            Call::EnterEventMode => unsupported(c, "fmi3EnterEventMode", "the FMU has no event mode (hasEventMode = false)"),
            Call::Terminate => terminate(c),
            Call::Reset => reset(c),
            Call::GetFloat64 => get_float64(c, [fy, omega].as_ptr(), 2, [0.0; 2].as_mut_ptr(), 2),
            Call::GetInt32 => get_int32(c, &balls, 1, &mut 0, 1),
            Call::GetInt64 => get_int64(c, &method, 1, &mut 0, 1),
            Call::GetBoolean => get_boolean(c, std::ptr::null(), 0, std::ptr::null_mut(), 0),
            Call::GetStringEmpty => no_values(c, "fmi3GetString", "String", Access::Get, std::ptr::null(), 0, 0),
            Call::SetFloat64Input => set_float64(c, &omega, 1, &0.1, 1),
            Call::SetInt32Parameter => set_int32(c, &balls, 1, &12, 1),
            Call::SetInt64Parameter => set_int64(c, &method, 1, &1, 1),
            Call::SetBooleanEmpty => set_boolean(c, std::ptr::null(), 0, std::ptr::null(), 0),
            Call::GetFMUState => with_state(&|_| {
                let mut s: fmi3FMUState = std::ptr::null_mut();
                let status = get_fmu_state(c, &mut s);
                free_fmu_state(c, &mut s);
                status
            }),
            Call::SetFMUState => with_state(&|s| set_fmu_state(c, s)),
            Call::FreeFMUState => {
                let mut s: fmi3FMUState = std::ptr::null_mut();
                get_fmu_state(c, &mut s);
                take_log();
                free_fmu_state(c, &mut s)
            }
            Call::SerializedFMUStateSize => with_state(&|s| serialized_fmu_state_size(c, s, &mut 0)),
            Call::SerializeFMUState => with_state(&|s| {
                let mut size = 0;
                serialized_fmu_state_size(c, s, &mut size);
                let mut buffer = vec![0u8; size];
                serialize_fmu_state(c, s, buffer.as_mut_ptr(), size)
            }),
            Call::DeserializeFMUState => with_state(&|s| {
                let mut size = 0;
                serialized_fmu_state_size(c, s, &mut size);
                let mut buffer = vec![0u8; size];
                serialize_fmu_state(c, s, buffer.as_mut_ptr(), size);
                let mut copy: fmi3FMUState = std::ptr::null_mut();
                let status = deserialize_fmu_state(c, buffer.as_ptr(), size, &mut copy);
                free_fmu_state(c, &mut copy);
                status
            }),
            Call::GetOutputDerivatives => get_output_derivatives(c),
            Call::DoStep => step(c),
            Call::EnterStepMode => unsupported(c, "fmi3EnterStepMode", "the FMU has no event mode to leave (hasEventMode = false)"),
            Call::GetClock => unsupported(c, "fmi3GetClock", "the model has no clocks (and no event mode)"),
            Call::UpdateDiscreteStates => unsupported(c, "fmi3UpdateDiscreteStates", "the FMU has no event mode (hasEventMode = false)"),
            Call::EnterConfigurationMode => unsupported(c, "fmi3EnterConfigurationMode", "the model has no structural parameters"),
            Call::GetNumberOfVariableDependencies => unsupported(
                c,
                "fmi3GetNumberOfVariableDependencies",
                "the dependencies are those of modelDescription.xml (providesPerElementDependencies = false)",
            ),
            Call::SetTime => unsupported(c, "fmi3SetTime", "the FMU implements Co-Simulation only"),
        }
    }
}

fn run_matrix(states: &[State]) -> usize {
    let mut failures = Vec::new();
    let mut cases = 0;
    for &function in CALLS {
        for &state in states {
            cases += 1;
            let c = in_state(state);
            let status = call(c, function);
            let log = take_log();
            let allowed = function.allowed().contains(&state);
            let (wanted, next) = match state {
                Fatal => (fmi3Status_fmi3Fatal, Fatal),
                _ if allowed && function.answer_where_allowed() == fmi3Status_fmi3OK => (fmi3Status_fmi3OK, function.next_state(state)),
                _ => (fmi3Status_fmi3Error, TerminatedAfterError),
            };
            let mut problems = Vec::new();
            if status != wanted {
                problems.push(format!("returned {} instead of {}", status_name(status), status_name(wanted)));
            }
            if wanted != fmi3Status_fmi3OK && !log.iter().any(|m| m.contains(&function.c_name())) {
                problems.push(format!("no log line names {}: {log:?}", function.c_name()));
            }
            let sequence_allowed = function.function_allowed().contains(&state);
            let why = if sequence_allowed { "cannot set" } else { "must not be called in state" };
            if state != Fatal && !allowed && !function.allowed().is_empty() && !log.iter().any(|m| m.contains(why)) {
                problems.push(format!("the log does not say '{why}': {log:?}"));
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
    cases
}

#[test]
fn every_call_in_every_state_answers_as_fmi3_says() {
    let states = [Instantiated, InitializationMode, StepMode, Terminated, TerminatedAfterError];
    assert_eq!(run_matrix(&states), CALLS.len() * states.len());
}

#[test]
fn in_the_fatal_state_every_call_answers_fatal_and_the_instance_still_frees() {
    assert_eq!(run_matrix(&[Fatal]), CALLS.len());
}

#[test]
fn the_table_is_the_standards_not_fmi2s() {
    // Entries where FMI 3.0 differs from FMI 2.0, which a table copied from FMI 2.0 gets wrong.
    assert!(Call::GetFloat64.allowed().contains(&Instantiated), "FMI 3.0 reads start values before initialisation");
    assert!(!Call::Terminate.allowed().contains(&TerminatedAfterError), "an error ends in Terminated: no second terminate");
    assert!(Call::SetFMUState.allowed().contains(&TerminatedAfterError), "an earlier state may be restored after an error");
    assert_eq!(Call::EnterEventMode.allowed(), &[] as &[State], "without eventModeUsed there is no Event Mode");
}
