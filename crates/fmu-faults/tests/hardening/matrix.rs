//! The call-sequence matrix: every fmi2* function of Co-Simulation, called with valid arguments in
//! every state of the state machine, against the standard's table (`fmi2_host::standard`, written
//! from FMI 2.0.4 §4.2.4 and not from the slave's own masks). Allowed → the function's answer and
//! the state the standard prescribes; not allowed → fmi2Error, a log line naming the function, and
//! the error state; in the fatal state → fmi2Fatal for everything.

use crate::common::*;
use fmi2_host::standard::{state_after_failure, Function, State};
use fmi2_host::sys::*;
use fmi2_host::{status_name, Instance, DISCARD, ERROR, FATAL, OK};

/// The arguments a call is made with: real variables where the model has one of that type and it
/// may be set in that state, or the empty call (nvr = 0), which must obey the state machine alike.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Arguments {
    Values,
    Empty,
}

/// What this FMU answers to an allowed call, from its modelDescription.xml capabilities:
/// providesDirectionalDerivative and maxOutputDerivativeOrder are false/0 (the importer must not
/// call these, and gets fmi2Error if it does); it never runs asynchronously, so the status queries
/// other than fmi2LastSuccessfulTime and fmi2Terminated have nothing to report (fmi2Discard).
fn allowed_answer(function: Function) -> fmi2Status {
    let capabilities = &shutter_fmi::shutter::model_info().capabilities;
    match function {
        Function::GetDirectionalDerivative => ERROR,
        Function::GetRealOutputDerivatives if capabilities.max_output_derivative_order == 0 => ERROR,
        Function::GetStatus | Function::GetIntegerStatus | Function::GetStringStatus => DISCARD,
        _ => OK,
    }
}

/// The functions with value-reference (or category) arrays, called once with values and once empty
/// (the model has no Boolean or String variables: those are always called empty).
fn takes_arrays(function: Function) -> bool {
    matches!(
        function,
        Function::SetDebugLogging
            | Function::GetReal
            | Function::GetInteger
            | Function::SetReal
            | Function::SetInteger
            | Function::SetRealInputDerivatives
    )
}

/// Makes one call; returns its status. The FMU-state functions first obtain a state of the
/// instance (fmi2GetFMUstate is allowed wherever they are).
fn call(fmu: &Instance, function: Function, arguments: Arguments, state: State) -> fmi2Status {
    let raw = fmu.lib().raw();
    let c = fmu.component();
    let empty = arguments == Arguments::Empty;
    let (omega, fy, balls) = (vr("omega"), vr("Fy"), vr("bearing.balls"));
    let none: [u32; 0] = [];
    let pick = |v: &[u32]| if empty { none.to_vec() } else { v.to_vec() };
    // Where no state can be had (the fatal state), the function is still called, with NULL.
    let with_state = |body: &dyn Fn(fmi2FMUstate) -> fmi2Status| {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        fmu.get_fmu_state(&mut s);
        let status = body(s);
        if !s.is_null() {
            fmu.free_fmu_state(&mut s);
        }
        status
    };
    unsafe {
        match function {
            Function::SetDebugLogging => fmu.set_debug_logging(true, if empty { &[] } else { &["logStatusError"] }),
            Function::SetupExperiment => fmu.setup_experiment(None, 0.0, None),
            Function::EnterInitializationMode => fmu.enter_initialization_mode(),
            Function::ExitInitializationMode => fmu.exit_initialization_mode(),
            Function::Terminate => fmu.terminate(),
            Function::Reset => fmu.reset(),
            Function::GetReal => fmu.get_real(&pick(&[fy, omega])).0,
            Function::GetInteger => fmu.get_integer(&pick(&[balls])).0,
            Function::GetBoolean => fmu.get_boolean(&[]).0,
            Function::GetString => {
                let mut out: [fmi2String; 1] = [std::ptr::null()];
                raw.fmi2GetString(c, none.as_ptr(), 0, out.as_mut_ptr())
            }
            Function::SetReal => {
                let vrs = pick(&[omega]);
                fmu.set_real(&vrs, &vec![0.1; vrs.len()])
            }
            Function::SetInteger => {
                // drive.source is a fixed parameter: settable only before initialisation ends.
                let vrs = if state == State::StepComplete { vec![] } else { pick(&[vr("drive.source")]) };
                fmu.set_integer(&vrs, &vec![0; vrs.len()])
            }
            Function::SetBoolean => fmu.set_boolean(&[], &[]),
            Function::SetString => {
                let values: [fmi2String; 1] = [c"x".as_ptr()];
                raw.fmi2SetString(c, none.as_ptr(), 0, values.as_ptr())
            }
            Function::GetFMUstate => {
                let mut s: fmi2FMUstate = std::ptr::null_mut();
                let status = fmu.get_fmu_state(&mut s);
                if !s.is_null() {
                    fmu.free_fmu_state(&mut s);
                }
                status
            }
            Function::SetFMUstate => with_state(&|s| fmu.set_fmu_state(s)),
            Function::FreeFMUstate => {
                let mut s: fmi2FMUstate = std::ptr::null_mut();
                fmu.get_fmu_state(&mut s);
                fmu.free_fmu_state(&mut s)
            }
            Function::SerializedFMUstateSize => with_state(&|s| {
                let mut size = 0usize;
                raw.fmi2SerializedFMUstateSize(c, s, &mut size)
            }),
            Function::SerializeFMUstate => with_state(&|s| {
                let mut size = 0usize;
                raw.fmi2SerializedFMUstateSize(c, s, &mut size);
                let mut buffer = vec![0u8; size];
                raw.fmi2SerializeFMUstate(c, s, buffer.as_mut_ptr() as *mut fmi2Byte, size)
            }),
            Function::DeSerializeFMUstate => with_state(&|s| {
                let bytes = fmu.serialize_fmu_state(s).unwrap_or_else(|_| b"no state to serialize".to_vec());
                let mut copy: fmi2FMUstate = std::ptr::null_mut();
                let status = fmu.deserialize_fmu_state(&bytes, &mut copy);
                fmu.free_fmu_state(&mut copy);
                status
            }),
            Function::GetDirectionalDerivative => {
                let (unknown, known, seed, mut out) = ([fy], [omega], [1.0], [0.0]);
                raw.fmi2GetDirectionalDerivative(c, unknown.as_ptr(), 1, known.as_ptr(), 1, seed.as_ptr(), out.as_mut_ptr())
            }
            Function::SetRealInputDerivatives => {
                let vrs = pick(&[omega]);
                fmu.set_real_input_derivatives(&vrs, &vec![1; vrs.len()], &vec![0.0; vrs.len()])
            }
            Function::GetRealOutputDerivatives => {
                let (vrs, order, mut out) = ([fy], [1], [0.0]);
                raw.fmi2GetRealOutputDerivatives(c, vrs.as_ptr(), 1, order.as_ptr(), out.as_mut_ptr())
            }
            Function::DoStep => fmu.do_step(0.0, 1e-3),
            Function::CancelStep => raw.fmi2CancelStep(c),
            Function::GetStatus => {
                let mut out: fmi2Status = OK;
                raw.fmi2GetStatus(c, fmi2StatusKind_fmi2DoStepStatus, &mut out)
            }
            Function::GetRealStatus => fmu.last_successful_time().0,
            Function::GetIntegerStatus => {
                let mut out = 0;
                raw.fmi2GetIntegerStatus(c, fmi2StatusKind_fmi2DoStepStatus, &mut out)
            }
            Function::GetBooleanStatus => {
                let mut out: fmi2Boolean = 0;
                raw.fmi2GetBooleanStatus(c, fmi2StatusKind_fmi2Terminated, &mut out)
            }
            Function::GetStringStatus => {
                let mut out: fmi2String = std::ptr::null();
                raw.fmi2GetStringStatus(c, fmi2StatusKind_fmi2PendingStatus, &mut out)
            }
            Function::FreeInstance => unreachable!("fmi2FreeInstance is checked by dropping the instance"),
        }
    }
}

/// Runs every (function, state, arguments) case on `target`; returns how many were tried.
fn run_matrix(target: Target, states: &[State]) -> usize {
    let mut cases = 0;
    let mut failures = Vec::new();
    for &function in Function::ALL.iter() {
        for &state in states {
            let variants: &[Arguments] = if takes_arrays(function) { &[Arguments::Values, Arguments::Empty] } else { &[Arguments::Values] };
            for &arguments in variants {
                let fmu = in_state(target, state, &format!("matrix-{function:?}-{state:?}"));
                cases += 1;
                if function == Function::FreeInstance {
                    // A void function: it must free without crashing in every state, fatal included
                    // (where the standard allows no call at all, freeing is the only sane answer).
                    drop(fmu);
                    break;
                }
                let before = fmu.messages().len();
                let status = call(&fmu, function, arguments, state);
                let log: Vec<String> = fmu.messages()[before..].iter().map(|m| m.text.clone()).collect();
                let (wanted, next) = if state == State::Fatal {
                    (FATAL, State::Fatal)
                } else if function.allowed(state) {
                    let answer = allowed_answer(function);
                    let next = if answer == OK { function.next_state(state) } else { state_after_failure(state, answer) };
                    (answer, next)
                } else {
                    (ERROR, State::Error)
                };
                let mut problems = Vec::new();
                if status != wanted {
                    problems.push(format!("returned {} instead of {}", status_name(status), status_name(wanted)));
                }
                if wanted != OK && !log.iter().any(|m| m.contains(&function.c_name())) {
                    problems.push(format!("no log line names {}: {log:?}", function.c_name()));
                }
                if wanted == ERROR && !function.allowed(state) && !log.iter().any(|m| m.contains("must not be called in state")) {
                    problems.push(format!("the log does not say the call sequence was illegal: {log:?}"));
                }
                let after = machine_state(&fmu);
                if after != next {
                    problems.push(format!("left the instance in {after:?}, the standard prescribes {next:?}"));
                }
                if !problems.is_empty() {
                    failures.push(format!("{} in {state:?} ({arguments:?}): {}", function.c_name(), problems.join("; ")));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{} of {cases} cases disagree with FMI 2.0:\n{}", failures.len(), failures.join("\n"));
    cases
}

const NOT_FATAL: [State; 6] =
    [State::Instantiated, State::InitializationMode, State::StepComplete, State::StepFailed, State::Terminated, State::Error];

#[test]
fn every_function_in_every_state_answers_as_the_standard_says() {
    let cases = run_matrix(shutter(), &NOT_FATAL);
    // (30 functions + 6 of them again with empty arrays) × 6 states, and fmi2FreeInstance in each.
    assert_eq!(cases, (30 + 6) * 6 + 6);
    report("call sequence (six non-fatal states)", cases);
}

#[test]
fn in_the_fatal_state_every_function_answers_fatal_and_the_instance_still_frees() {
    let cases = run_matrix(faulty(), &[State::Fatal]);
    assert_eq!(cases, 30 + 6 + 1);
    report("call sequence (fatal state)", cases);
}

#[test]
fn the_standard_table_is_not_the_slave_masks_read_back() {
    // The matrix is only as good as its table: spot checks of FMI 2.0.4 §4.2.4 entries that a
    // careless transcription gets wrong.
    assert!(Function::GetReal.allowed(State::Error), "values may be inquired after an error, for debugging");
    assert!(!Function::GetReal.allowed(State::Instantiated), "nothing is computed before initialisation");
    assert!(Function::SetReal.allowed(State::Instantiated) && !Function::SetReal.allowed(State::Terminated));
    assert!(Function::Terminate.allowed(State::StepFailed) && !Function::Terminate.allowed(State::Error));
    assert!(Function::Reset.allowed(State::Error) && !Function::Reset.allowed(State::Fatal));
    assert!(Function::GetRealStatus.allowed(State::StepFailed) && !Function::GetRealStatus.allowed(State::Error));
    assert!(
        Function::GetRealOutputDerivatives.allowed(State::Error) && !Function::GetRealOutputDerivatives.allowed(State::InitializationMode)
    );
    assert!(Function::CancelStep.allowed_in().is_empty(), "only in stepInProgress, which a synchronous slave never enters");
    assert_eq!(Function::ExitInitializationMode.next_state(State::InitializationMode), State::StepComplete);
}
