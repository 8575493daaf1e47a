//! Loading the binaries, driving an instance into a given state, and reading its state back.

use fmi2_host::standard::State;
use fmi2_host::sys::*;
use fmi2_host::{status_name, Instance, Instantiation, Library, DISCARD, OK};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

pub struct Binaries {
    pub product: &'static Library,
    pub faulty: &'static Library,
    pub cycles: PathBuf,
}

/// Builds the workspace (release) once per test process and loads both FMU binaries.
pub fn binaries() -> &'static Binaries {
    static BINARIES: OnceLock<Binaries> = OnceLock::new();
    BINARIES.get_or_init(|| {
        fmi2_host::record_messages();
        let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let artifacts = fmi2_host::build_release(&workspace, &[]).unwrap_or_else(|e| panic!("{e}"));
        let find = |target, kind| fmi2_host::find_artifact(&artifacts, target, kind).unwrap_or_else(|e| panic!("{e}")).path.clone();
        let load = |path: PathBuf| Library::load_static(&path).unwrap_or_else(|e| panic!("{e}"));
        Binaries {
            product: load(find("fmu_models", "cdylib")),
            faulty: load(find("fmu_faults", "cdylib")),
            cycles: find("fmu-cycles", "bin"),
        }
    })
}

/// Which binary and model a check runs on.
#[derive(Clone, Copy)]
pub struct Target {
    pub lib: &'static Library,
    pub guid: &'static str,
}

pub fn shutter() -> Target {
    Target { lib: binaries().product, guid: shutter_fmi::shutter::guid() }
}

pub fn pointing() -> Target {
    Target { lib: binaries().product, guid: shutter_fmi::pointing::guid() }
}

pub fn faulty() -> Target {
    Target { lib: binaries().faulty, guid: fmu_faults::guid() }
}

/// A process-wide unique instance name, so each check reads only its own log lines.
pub fn unique(prefix: &str) -> String {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    format!("{prefix}-{}", COUNTER.fetch_add(1, Ordering::Relaxed))
}

pub fn instantiate(target: Target, prefix: &str) -> Instance<'static> {
    let name = unique(prefix);
    Instance::instantiate(target.lib, &Instantiation::co_simulation(&name, target.guid))
        .unwrap_or_else(|| panic!("fmi2Instantiate returned NULL: {:?}", fmi2_host::messages_of(&name)))
}

/// The value reference of a ShutterMicrovibration variable.
pub fn vr(name: &str) -> u32 {
    shutter_fmi::shutter::value_reference(name).unwrap_or_else(|| panic!("no variable '{name}'"))
}

pub fn expect(status: fmi2Status, wanted: fmi2Status, fmu: &Instance, what: &str) {
    assert_eq!(
        status,
        wanted,
        "{what}: {} instead of {}; log of '{}': {:?}",
        status_name(status),
        status_name(wanted),
        fmu.name(),
        fmu.messages()
    );
}

/// Settings under which fmi2DoStep is discarded at once: fixed-step RK4 at 50 ms is far beyond the
/// bearings' stability limit (about 0.2 ms), and a spinning blade gives it something to amplify.
fn prepare_divergence(fmu: &Instance) {
    expect(fmu.set_integer(&[vr("solver.method")], &[1]), OK, fmu, "solver.method = rk4");
    expect(fmu.set_real(&[vr("solver.max_step")], &[0.05]), OK, fmu, "solver.max_step");
    expect(fmu.set_integer(&[vr("drive.source")], &[0]), OK, fmu, "drive.source = input");
    expect(fmu.set_real(&[vr("omega")], &[2.0]), OK, fmu, "omega");
}

/// A new instance of a shutter-like target (the product's or the faulty one), brought into `state`
/// by the calls a master makes. Fatal needs the faulty binary.
pub fn in_state(target: Target, state: State, prefix: &str) -> Instance<'static> {
    in_state_with(target, state, prefix, &|_| {})
}

/// [`in_state`], with `prepare` run right after fmi2Instantiate (to set start values).
pub fn in_state_with(target: Target, state: State, prefix: &str, prepare: &dyn Fn(&Instance)) -> Instance<'static> {
    let fmu = instantiate(target, prefix);
    prepare(&fmu);
    if state == State::Instantiated {
        return fmu;
    }
    if state == State::Fatal {
        assert!(std::ptr::eq(target.lib, binaries().faulty), "only the faulty binary reaches the fatal state");
        expect(fmu.set_integer(&[fmu_faults::site_value_reference()], &[fmu_faults::Site::DoStep as i32]), OK, &fmu, "fault.site");
    }
    if state == State::StepFailed {
        prepare_divergence(&fmu);
    }
    expect(fmu.setup_experiment(None, 0.0, None), OK, &fmu, "fmi2SetupExperiment");
    expect(fmu.enter_initialization_mode(), OK, &fmu, "fmi2EnterInitializationMode");
    if state == State::InitializationMode {
        return fmu;
    }
    expect(fmu.exit_initialization_mode(), OK, &fmu, "fmi2ExitInitializationMode");
    match state {
        State::StepComplete => {}
        State::StepFailed => expect(fmu.do_step(0.0, 0.05), DISCARD, &fmu, "a diverging step"),
        State::Terminated => expect(fmu.terminate(), OK, &fmu, "fmi2Terminate"),
        State::Error => expect(fmu.exit_initialization_mode(), fmi2_host::ERROR, &fmu, "an illegal call"),
        State::Fatal => expect(fmu.do_step(0.0, 1e-3), fmi2_host::FATAL, &fmu, "a step that panics"),
        State::Instantiated | State::InitializationMode => unreachable!(),
    }
    assert_eq!(machine_state(&fmu), state, "reached {state:?}");
    fmu
}

/// The instance's state machine state, read from an FMU state it hands out: byte 16 + GUID length
/// of the layer's documented format (magic, version, GUID length, GUID, machine state). In the
/// fatal state every call but fmi2FreeInstance returns fmi2Fatal, which identifies it.
pub fn machine_state(fmu: &Instance) -> State {
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    let status = fmu.get_fmu_state(&mut state);
    if status == fmi2_host::FATAL {
        return State::Fatal;
    }
    assert_eq!(status, OK, "fmi2GetFMUstate in '{}': {:?}", fmu.name(), fmu.messages());
    let bytes = fmu.serialize_fmu_state(state).expect("a state just handed out serializes");
    assert_eq!(fmu.free_fmu_state(&mut state), OK);
    let guid_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    match bytes[16 + guid_len] {
        0 => State::Instantiated,
        1 => State::InitializationMode,
        2 => State::StepComplete,
        3 => State::StepFailed,
        4 => State::Terminated,
        5 => State::Error,
        other => panic!("machine state byte {other} in '{}'", fmu.name()),
    }
}

/// Notes how many cases a check tried (shown with `--nocapture`; docs/hardening.md's fault table quotes them).
pub fn report(check: &str, cases: usize) {
    eprintln!("hardening: {check}: {cases} cases");
}
