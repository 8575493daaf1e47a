//! The importer's side of the panic check, shared by the hardening test (linux64, in-process) and the
//! `panic-sites` program (built for Windows and run under Wine against the cross-built binary): the
//! test-only binary panics inside the model at each site `fault.site` can name, and each panic must
//! come back as fmi2Fatal with a log line that carries the panic's message and source location,
//! leave the process running, leave a second instance stepping normally, and still free.

use crate::Site;
use fmi2_host::sys::fmi2Status;
use fmi2_host::{status_name, Instance, Instantiation, Library, FATAL, OK};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The FMI function a site's panic happens in.
pub fn function_of(site: Site) -> &'static str {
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

fn vr(name: &str) -> u32 {
    shutter_fmi::shutter::value_reference(name).unwrap_or_else(|| panic!("the shutter model has no variable '{name}'"))
}

fn ok(status: fmi2Status, fmu: &Instance, what: &str) -> Result<(), String> {
    if status == OK {
        Ok(())
    } else {
        Err(format!("{what} returned {} in '{}': {:?}", status_name(status), fmu.name(), fmu.messages()))
    }
}

fn unique(prefix: &str) -> String {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    format!("{prefix}-{}", COUNTER.fetch_add(1, Ordering::Relaxed))
}

fn instantiate<'l>(lib: &'l Library, guid: &str, prefix: &str) -> Result<Instance<'l>, String> {
    let name = unique(prefix);
    Instance::instantiate(lib, &Instantiation::co_simulation(&name, guid))
        .ok_or_else(|| format!("fmi2Instantiate returned NULL for '{name}': {:?}", fmi2_host::messages_of(&name)))
}

/// Makes the calls leading to `site` and the one that runs into it; returns that call's status.
fn run_into(fmu: &Instance, site: Site) -> Result<fmi2Status, String> {
    let mut state = std::ptr::null_mut();
    let init = |fmu: &Instance| -> Result<(), String> {
        ok(fmu.setup_experiment(None, 0.0, None), fmu, "fmi2SetupExperiment")?;
        ok(fmu.enter_initialization_mode(), fmu, "fmi2EnterInitializationMode")
    };
    Ok(match site {
        Site::SetupExperiment => fmu.setup_experiment(None, 0.0, None),
        Site::EnterInitializationMode => {
            ok(fmu.setup_experiment(None, 0.0, None), fmu, "fmi2SetupExperiment")?;
            fmu.enter_initialization_mode()
        }
        Site::ExitInitializationMode => {
            init(fmu)?;
            fmu.exit_initialization_mode()
        }
        Site::DoStep => {
            init(fmu)?;
            ok(fmu.exit_initialization_mode(), fmu, "fmi2ExitInitializationMode")?;
            fmu.do_step(0.0, 1e-3)
        }
        Site::GetReal => {
            init(fmu)?;
            fmu.get_real(&[vr("Fy")]).0
        }
        Site::SetReal => fmu.set_real(&[vr("omega")], &[0.1]),
        Site::GetInteger => {
            init(fmu)?;
            fmu.get_integer(&[vr("bearing.balls")]).0
        }
        Site::SetInteger => fmu.set_integer(&[vr("drive.source")], &[0]),
        Site::SetRealInputDerivative => fmu.set_real_input_derivatives(&[vr("omega")], &[1], &[0.0]),
        Site::SaveState => fmu.get_fmu_state(&mut state),
        Site::RestoreState => {
            ok(fmu.get_fmu_state(&mut state), fmu, "fmi2GetFMUstate")?;
            // The instance frees the state it handed out when it is freed itself.
            fmu.set_fmu_state(state)
        }
        Site::Reset => fmu.reset(),
        Site::None | Site::Drop | Site::LeakInDoStep => unreachable!("no call panics at {site:?}"),
    })
}

/// The panic must be reported through the logger, as an error, with its message and location.
fn reported(instance: &str, function: &str, expected_text: &str) -> Result<(), String> {
    let log = fmi2_host::messages_of(instance);
    let line = log
        .iter()
        .find(|m| m.text.contains(function) && m.text.contains("panic caught at the FMI boundary"))
        .ok_or_else(|| format!("no log line of '{instance}' reports the panic in {function}: {log:?}"))?;
    if line.level != log::Level::Error {
        return Err(format!("fmi2Fatal must reach the logger as an error: {line:?}"));
    }
    if !line.text.contains(expected_text) {
        return Err(format!("the panic's message '{expected_text}' is not passed on: {line:?}"));
    }
    if !line.text.contains("fmu-faults/src/lib.rs:") {
        return Err(format!("the log line does not say where the panic happened: {line:?}"));
    }
    Ok(())
}

/// Runs into every panic site of [`Site::ALL`] with `lib` (the test-only binary, whose model has
/// `guid`), each in a new instance, while a bystander instance keeps stepping; and a panic in the
/// model's constructor. Returns the number of sites checked.
pub fn check_every_site(lib: &Library, guid: &str) -> Result<usize, String> {
    fmi2_host::record_messages();
    let bystander = instantiate(lib, guid, "bystander")?;
    ok(bystander.setup_experiment(None, 0.0, None), &bystander, "fmi2SetupExperiment")?;
    ok(bystander.enter_initialization_mode(), &bystander, "fmi2EnterInitializationMode")?;
    ok(bystander.exit_initialization_mode(), &bystander, "fmi2ExitInitializationMode")?;
    let mut t = 0.0;
    for site in Site::ALL {
        let fmu = instantiate(lib, guid, &format!("panic-{site:?}"))?;
        let name = fmu.name().to_string();
        ok(fmu.set_integer(&[crate::site_value_reference()], &[site as i32]), &fmu, "fault.site")?;
        let expected_text = if site == Site::SetReal { "a panic without a message" } else { "injected fault" };
        if site == Site::Drop {
            drop(fmu);
            reported(&name, "fmi2FreeInstance", expected_text)?;
        } else {
            let status = run_into(&fmu, site)?;
            if status != FATAL {
                return Err(format!("{site:?}: {} instead of fmi2Fatal: {:?}", status_name(status), fmu.messages()));
            }
            reported(&name, function_of(site), expected_text)?;
            // Fatal is final: later calls say so, and freeing still works (on drop).
            for (what, status) in [("fmi2Reset", fmu.reset()), ("fmi2GetFMUstate", fmu.get_fmu_state(&mut std::ptr::null_mut()))] {
                if status != FATAL {
                    return Err(format!("{site:?}: {what} after fmi2Fatal returned {}", status_name(status)));
                }
            }
        }
        // The other instance in the same process is untouched.
        ok(bystander.do_step(t, 1e-3), &bystander, &format!("the bystander's step after the panic at {site:?}"))?;
        t += 1e-3;
        let (status, outputs) = bystander.get_real(&[vr("Fx"), vr("Fy"), vr("Fz")]);
        ok(status, &bystander, "the bystander's outputs")?;
        if !outputs.iter().all(|v| v.is_finite()) {
            return Err(format!("the bystander's outputs after the panic at {site:?}: {outputs:?}"));
        }
    }
    // A panic in the constructor: fmi2Instantiate returns NULL, and the binary still instantiates.
    let name = unique(crate::PANIC_IN_INSTANTIATE);
    if Instance::instantiate(lib, &Instantiation::co_simulation(&name, guid)).is_some() {
        return Err("fmi2Instantiate returned an instance although the constructor panicked".into());
    }
    reported(&name, "fmi2Instantiate", "injected fault in the model's constructor")?;
    let fine = instantiate(lib, guid, "after-a-constructor-panic")?;
    ok(fine.setup_experiment(None, 0.0, None), &fine, "fmi2SetupExperiment after a constructor panic")?;
    Ok(Site::ALL.len() + 1)
}
