//! The calling-sequence rules of FMI 2.0 Co-Simulation, transcribed from the standard (FMI 2.0.4,
//! §4.2.4, the table of which functions may be called in which state) on the importer's side, apart
//! from the slave layer's own masks: tests and fuzzers check the slave against this table.
//!
//! The asynchronous states stepInProgress and stepCanceled are left out: they exist only for FMUs
//! with canRunAsynchronuously = true, and a slave that never returns fmi2Pending never enters them.

/// The states of the Co-Simulation state machine a synchronous slave can be in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    Fatal,
}

impl State {
    pub const ALL: [State; 7] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepFailed,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];
}

/// Every fmi2* function of a Co-Simulation slave that takes an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Function {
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
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    FreeInstance,
}

impl Function {
    pub const ALL: [Function; 31] = [
        Function::SetDebugLogging,
        Function::SetupExperiment,
        Function::EnterInitializationMode,
        Function::ExitInitializationMode,
        Function::Terminate,
        Function::Reset,
        Function::GetReal,
        Function::GetInteger,
        Function::GetBoolean,
        Function::GetString,
        Function::SetReal,
        Function::SetInteger,
        Function::SetBoolean,
        Function::SetString,
        Function::GetFMUstate,
        Function::SetFMUstate,
        Function::FreeFMUstate,
        Function::SerializedFMUstateSize,
        Function::SerializeFMUstate,
        Function::DeSerializeFMUstate,
        Function::GetDirectionalDerivative,
        Function::SetRealInputDerivatives,
        Function::GetRealOutputDerivatives,
        Function::DoStep,
        Function::CancelStep,
        Function::GetStatus,
        Function::GetRealStatus,
        Function::GetIntegerStatus,
        Function::GetBooleanStatus,
        Function::GetStringStatus,
        Function::FreeInstance,
    ];

    /// The C name, as it appears in messages.
    pub fn c_name(self) -> String {
        format!("fmi2{self:?}")
    }

    /// The states in which the standard allows the call.
    pub fn allowed_in(self) -> &'static [State] {
        use State::*;
        const ANY_BUT_FATAL: &[State] = &[Instantiated, InitializationMode, StepComplete, StepFailed, Terminated, Error];
        const GETTERS: &[State] = &[InitializationMode, StepComplete, StepFailed, Terminated, Error];
        const SETTERS: &[State] = &[Instantiated, InitializationMode, StepComplete];
        const STATUS: &[State] = &[StepComplete, StepFailed, Terminated];
        match self {
            Function::SetDebugLogging | Function::Reset | Function::FreeInstance => ANY_BUT_FATAL,
            Function::GetFMUstate
            | Function::SetFMUstate
            | Function::FreeFMUstate
            | Function::SerializedFMUstateSize
            | Function::SerializeFMUstate
            | Function::DeSerializeFMUstate => ANY_BUT_FATAL,
            Function::SetupExperiment | Function::EnterInitializationMode => &[Instantiated],
            Function::ExitInitializationMode => &[InitializationMode],
            Function::Terminate => &[StepComplete, StepFailed],
            Function::GetReal | Function::GetInteger | Function::GetBoolean | Function::GetString => GETTERS,
            Function::GetDirectionalDerivative => GETTERS,
            Function::SetReal | Function::SetInteger | Function::SetBoolean | Function::SetString => SETTERS,
            Function::SetRealInputDerivatives => SETTERS,
            Function::GetRealOutputDerivatives => &[StepComplete, StepFailed, Terminated, Error],
            Function::DoStep => &[StepComplete],
            // Only while an asynchronous step is in progress.
            Function::CancelStep => &[],
            Function::GetStatus
            | Function::GetRealStatus
            | Function::GetIntegerStatus
            | Function::GetBooleanStatus
            | Function::GetStringStatus => STATUS,
        }
    }

    pub fn allowed(self, state: State) -> bool {
        self.allowed_in().contains(&state)
    }

    /// The state after a successful call made in `state` (fmi2DoStep's fmi2Discard leads to
    /// StepFailed instead). FreeInstance ends the instance; it is listed as staying put.
    pub fn next_state(self, state: State) -> State {
        match self {
            Function::EnterInitializationMode => State::InitializationMode,
            Function::ExitInitializationMode => State::StepComplete,
            Function::Terminate => State::Terminated,
            Function::Reset => State::Instantiated,
            _ => state,
        }
    }
}

/// What a call returning `status` in `state` leaves behind (FMI 2.0 §2.1.3): fmi2Error puts the
/// instance into the error state, fmi2Fatal into the fatal one; other statuses leave it as it is
/// (successful calls then move on by [`Function::next_state`]).
pub fn state_after_failure(state: State, status: fmi_sys::fmi2::fmi2Status) -> State {
    match status {
        crate::ERROR if state != State::Fatal => State::Error,
        crate::FATAL => State::Fatal,
        _ => state,
    }
}

/// The 34 functions an FMI 2.0 Co-Simulation binary exports (fmi2Functions.h without the Model
/// Exchange ones): what an FMU binary must export, and all it should.
pub const CO_SIMULATION_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// The 10 functions FMI 2.0 adds for Model Exchange; a binary that offers both interfaces exports
/// them beside [`CO_SIMULATION_FUNCTIONS`].
pub const MODEL_EXCHANGE_FUNCTIONS: [&str; 10] = [
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
];

/// The 75 functions of FMI 3.0's `fmi3Functions.h`: every FMI 3.0 binary exports all of them,
/// whichever interfaces it implements (FMI 3.0 §2.5; importers such as fmpy bind every one at load).
pub const FMI3_FUNCTIONS: [&str; 75] = [
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

/// FMI 3.0 Co-Simulation's calling sequence for an FMU without event mode, clocks, intermediate
/// update or structural parameters, from the text of FMI 3.0 §2.3 (FMU states) and §4.2
/// (Co-Simulation), not from any slave's masks: what the call-state matrix and the FMI 3.0 fuzz
/// harness check the slave against.
pub mod fmi3 {
    /// The states such an instance can be in. `TerminatedAfterError` is the standard's Terminated
    /// entered by an fmi3Error ("If any function called in super state FMUStateSettable returns
    /// fmi3Error, the FMU enters state Terminated"): the same calls are allowed in it.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum State {
        Instantiated,
        InitializationMode,
        StepMode,
        Terminated,
        TerminatedAfterError,
        Fatal,
    }

    use State::*;

    /// Every state of super state FMUStateSettable (from instantiation to freeing, fatal aside).
    pub const SETTABLE: &[State] = &[Instantiated, InitializationMode, StepMode, Terminated, TerminatedAfterError];

    /// The calls, grouped by the states they are allowed in.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Function {
        SetDebugLogging,
        EnterInitializationMode,
        ExitInitializationMode,
        Terminate,
        Reset,
        /// fmi3Get{VariableType}.
        Get,
        /// fmi3Set{VariableType} of an input, or of no variable (nValueReferences = 0).
        SetInput,
        /// fmi3Set{VariableType} of a fixed parameter (initial = exact).
        SetFixedParameter,
        /// fmi3Get/Set/Free/SerializedSize/Serialize/DeserializeFMUState.
        FmuState,
        GetOutputDerivatives,
        DoStep,
        /// Event Mode, clocks, configuration and Model Exchange calls: allowed in no state of such
        /// an FMU (fmi3EnterEventMode "must not be called if … eventModeUsed = fmi3False").
        Unavailable,
    }

    impl Function {
        pub fn allowed(self) -> &'static [State] {
            match self {
                Function::SetDebugLogging | Function::Reset | Function::FmuState => SETTABLE,
                Function::EnterInitializationMode => &[Instantiated],
                Function::ExitInitializationMode => &[InitializationMode],
                // Super state Initialized: Step Mode (Event Mode and Intermediate Update do not occur).
                Function::Terminate | Function::DoStep => &[StepMode],
                // Instantiated: the start values; Initialization Mode: may compute; Step Mode and
                // Terminated: the values at the current time (after an error: for debugging only).
                Function::Get => SETTABLE,
                Function::SetInput => &[Instantiated, InitializationMode, StepMode],
                Function::SetFixedParameter => &[Instantiated, InitializationMode],
                Function::GetOutputDerivatives => &[StepMode, Terminated, TerminatedAfterError],
                Function::Unavailable => &[],
            }
        }

        pub fn allowed_in(self, state: State) -> bool {
            self.allowed().contains(&state)
        }

        /// The state after the call returned fmi3OK.
        pub fn next_state(self, state: State) -> State {
            match self {
                Function::EnterInitializationMode => InitializationMode,
                Function::ExitInitializationMode => StepMode,
                Function::Terminate => Terminated,
                Function::Reset => Instantiated,
                _ => state,
            }
        }
    }

    /// The state after a call returned `status` in `state` (fmi3OK: see [`Function::next_state`]):
    /// fmi3Discard leaves it ("the FMU is in the same state as before the call"), fmi3Error ends in
    /// Terminated, fmi3Fatal ends everything.
    pub fn state_after_failure(state: State, status: u32) -> State {
        match status {
            2 => state,
            4 => Fatal,
            _ => TerminatedAfterError,
        }
    }
}

/// FMI 2.0's Model Exchange calling sequence (FMI 2.0.4 §3.2.3), for the matrix and fuzz tests of
/// the FMUs' Model Exchange side: the interface's states and, for each function an importer calls,
/// where it may be called and where it leads.
pub mod model_exchange {
    /// The non-fatal states of Model Exchange's state machine.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum State {
        Instantiated,
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    }
    use State::*;

    pub const STATES: [State; 6] = [Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error];

    impl State {
        /// From the machine-state byte of the layer's FMU-state format (7 and 8 are Model Exchange's own).
        pub fn from_layer_byte(byte: u8) -> Option<State> {
            Some(match byte {
                0 => Instantiated,
                1 => InitializationMode,
                4 => Terminated,
                5 => Error,
                7 => EventMode,
                8 => ContinuousTimeMode,
                _ => return None,
            })
        }
    }

    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Function {
        SetDebugLogging,
        SetupExperiment,
        EnterInitializationMode,
        ExitInitializationMode,
        Terminate,
        Reset,
        GetReal,
        GetInteger,
        SetReal,
        SetInteger,
        GetFmuState,
        SetFmuState,
        GetDirectionalDerivative,
        EnterEventMode,
        NewDiscreteStates,
        EnterContinuousTimeMode,
        CompletedIntegratorStep,
        SetTime,
        SetContinuousStates,
        GetDerivatives,
        GetEventIndicators,
        GetContinuousStates,
        GetNominalsOfContinuousStates,
        /// Co-Simulation's: never allowed in Model Exchange.
        DoStep,
        SetRealInputDerivatives,
    }
    use Function::*;

    pub const FUNCTIONS: [Function; 25] = [
        SetDebugLogging,
        SetupExperiment,
        EnterInitializationMode,
        ExitInitializationMode,
        Terminate,
        Reset,
        GetReal,
        GetInteger,
        SetReal,
        SetInteger,
        GetFmuState,
        SetFmuState,
        GetDirectionalDerivative,
        EnterEventMode,
        NewDiscreteStates,
        EnterContinuousTimeMode,
        CompletedIntegratorStep,
        SetTime,
        SetContinuousStates,
        GetDerivatives,
        GetEventIndicators,
        GetContinuousStates,
        GetNominalsOfContinuousStates,
        DoStep,
        SetRealInputDerivatives,
    ];

    impl Function {
        pub fn c_name(self) -> String {
            format!("fmi2{self:?}").replace("FmuState", "FMUstate")
        }

        /// Where the function may be called. A Real (an input) may be set in continuous-time mode,
        /// an Integer not; which variable may be set where is its variability's matter.
        pub fn allowed(self) -> &'static [State] {
            match self {
                SetDebugLogging | Reset | GetFmuState | SetFmuState => &STATES,
                SetupExperiment | EnterInitializationMode => &[Instantiated],
                ExitInitializationMode => &[InitializationMode],
                Terminate => &[EventMode, ContinuousTimeMode],
                GetReal | GetInteger | GetDirectionalDerivative | GetEventIndicators | GetContinuousStates => {
                    &[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]
                }
                SetReal => &[Instantiated, InitializationMode, EventMode, ContinuousTimeMode],
                SetInteger => &[Instantiated, InitializationMode, EventMode],
                EnterEventMode => &[EventMode, ContinuousTimeMode],
                NewDiscreteStates | EnterContinuousTimeMode => &[EventMode],
                CompletedIntegratorStep | SetContinuousStates => &[ContinuousTimeMode],
                SetTime => &[EventMode, ContinuousTimeMode],
                GetDerivatives => &[EventMode, ContinuousTimeMode, Terminated, Error],
                GetNominalsOfContinuousStates => &[Instantiated, EventMode, ContinuousTimeMode, Terminated, Error],
                DoStep | SetRealInputDerivatives => &[],
            }
        }

        /// The state after the call succeeds in `state`.
        pub fn next_state(self, state: State) -> State {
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
}
