//! Panic safety: the test-only binary panics inside the model at each site that `fault.site` can
//! name. Each panic must come back as fmi2Fatal with a log line that carries the panic's message
//! and source location, leave the host process running, leave a second instance in the same
//! process stepping normally, and the faulted instance must still free.

use crate::common::*;
use fmi2_host::standard::State;
use fmi2_host::{status_name, Instance, Instantiation, FATAL, OK};
use fmu_faults::Site;

/// Makes the calls leading to `site` and the one that runs into it; returns that call's status.
fn run_into(fmu: &Instance, site: Site) -> fmi2_host::sys::fmi2Status {
    let mut state = std::ptr::null_mut();
    let init = |fmu: &Instance| {
        expect(fmu.setup_experiment(None, 0.0, None), OK, fmu, "fmi2SetupExperiment");
        expect(fmu.enter_initialization_mode(), OK, fmu, "fmi2EnterInitializationMode");
    };
    match site {
        Site::SetupExperiment => fmu.setup_experiment(None, 0.0, None),
        Site::EnterInitializationMode => {
            expect(fmu.setup_experiment(None, 0.0, None), OK, fmu, "fmi2SetupExperiment");
            fmu.enter_initialization_mode()
        }
        Site::ExitInitializationMode => {
            init(fmu);
            fmu.exit_initialization_mode()
        }
        Site::DoStep => {
            init(fmu);
            expect(fmu.exit_initialization_mode(), OK, fmu, "fmi2ExitInitializationMode");
            fmu.do_step(0.0, 1e-3)
        }
        Site::GetReal => {
            init(fmu);
            fmu.get_real(&[vr("Fy")]).0
        }
        Site::SetReal => fmu.set_real(&[vr("omega")], &[0.1]),
        Site::GetInteger => {
            init(fmu);
            fmu.get_integer(&[vr("bearing.balls")]).0
        }
        Site::SetInteger => fmu.set_integer(&[vr("drive.source")], &[0]),
        Site::SetRealInputDerivative => fmu.set_real_input_derivatives(&[vr("omega")], &[1], &[0.0]),
        Site::SaveState => fmu.get_fmu_state(&mut state),
        Site::RestoreState => {
            expect(fmu.get_fmu_state(&mut state), OK, fmu, "fmi2GetFMUstate");
            // The instance frees the state it handed out when it is freed itself.
            fmu.set_fmu_state(state)
        }
        Site::Reset => fmu.reset(),
        Site::None | Site::Drop | Site::LeakInDoStep => unreachable!("no call panics at {site:?}"),
    }
}

fn assert_reported(fmu_name: &str, function: &str, expected_text: &str) {
    let log = fmi2_host::messages_of(fmu_name);
    let line = log
        .iter()
        .find(|m| m.text.contains(function) && m.text.contains("panic caught at the FMI boundary"))
        .unwrap_or_else(|| panic!("no log line reports the panic in {function}: {log:?}"));
    assert_eq!(line.level, log::Level::Error, "fmi2Fatal reaches the logger as an error: {line:?}");
    assert!(line.text.contains(expected_text), "the panic's message is passed on: {line:?}");
    assert!(line.text.contains("fmu-faults/src/lib.rs:"), "and where it happened: {line:?}");
}

fn function_of(site: Site) -> &'static str {
    match site {
        Site::SetupExperiment => "fmi2SetupExperiment",
        Site::EnterInitializationMode => "fmi2EnterInitializationMode",
        Site::ExitInitializationMode => "fmi2ExitInitializationMode",
        Site::DoStep => "fmi2DoStep",
        Site::GetReal => "fmi2GetReal",
        Site::SetReal => "fmi2SetReal",
        Site::GetInteger => "fmi2GetInteger",
        Site::SetInteger => "fmi2SetInteger",
        Site::SetRealInputDerivative => "fmi2SetRealInputDerivatives",
        Site::SaveState => "fmi2GetFMUstate",
        Site::RestoreState => "fmi2SetFMUstate",
        Site::Reset => "fmi2Reset",
        Site::Drop => "fmi2FreeInstance",
        Site::None | Site::LeakInDoStep => unreachable!("{site:?} does not panic"),
    }
}

#[test]
fn a_panic_anywhere_in_the_model_is_fatal_for_its_instance_only() {
    let target = faulty();
    let bystander = in_state(target, State::StepComplete, "bystander");
    let mut t = 0.0;
    for site in Site::ALL {
        let fmu = instantiate(target, &format!("panic-{site:?}"));
        let name = fmu.name().to_string();
        expect(fmu.set_integer(&[fmu_faults::site_value_reference()], &[site as i32]), OK, &fmu, "fault.site");
        let expected_text = if site == Site::SetReal { "a panic without a message" } else { "injected fault" };
        if site == Site::Drop {
            drop(fmu);
            assert_reported(&name, "fmi2FreeInstance", expected_text);
        } else {
            let status = run_into(&fmu, site);
            assert_eq!(status, FATAL, "{site:?}: {} — {:?}", status_name(status), fmu.messages());
            assert_reported(&name, function_of(site), expected_text);
            // Fatal is final: every later call says so, and freeing still works (on drop).
            assert_eq!(fmu.reset(), FATAL, "{site:?}: fmi2Reset after fmi2Fatal");
            assert_eq!(machine_state(&fmu), State::Fatal);
        }
        // The other instance in the same process is untouched.
        expect(bystander.do_step(t, 1e-3), OK, &bystander, &format!("bystander step after the panic at {site:?}"));
        t += 1e-3;
        let (status, outputs) = bystander.get_real(&[vr("Fx"), vr("Fy"), vr("Fz")]);
        expect(status, OK, &bystander, "bystander outputs");
        assert!(outputs.iter().all(|v| v.is_finite()), "{outputs:?}");
    }
}

#[test]
fn a_panic_while_instantiating_gives_null_and_a_fatal_message() {
    let target = faulty();
    let name = unique(fmu_faults::PANIC_IN_INSTANTIATE);
    let fmu = Instance::instantiate(target.lib, &Instantiation::co_simulation(&name, target.guid));
    assert!(fmu.is_none(), "fmi2Instantiate returns NULL");
    assert_reported(&name, "fmi2Instantiate", "injected fault in the model's constructor");
    // The binary still instantiates afterwards.
    let fine = instantiate(target, "after-a-constructor-panic");
    expect(fine.setup_experiment(None, 0.0, None), OK, &fine, "fmi2SetupExperiment");
}
