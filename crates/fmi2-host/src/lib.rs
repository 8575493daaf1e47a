#![allow(non_upper_case_globals)] // bindgen names the fmi2Status constants fmi2Status_fmi2OK etc.

//! The importer side of FMI 2.0 Co-Simulation, as small as the project's checks need: an FMU binary
//! loaded with `dlopen` (the bindings of fmi-sys), instances created with a logger callback, and the
//! fmi2* calls made the way a master makes them. Every message an instance logs is recorded, so a
//! test can assert that an error was explained, not only returned.
//!
//! Nothing here knows a particular model: variables are addressed by value reference.

pub use fmi_sys::fmi2 as sys;

pub mod exchange;
pub mod standard;
pub mod unpacked;

use std::collections::HashMap;
use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, Once};
use sys::*;

pub const OK: fmi2Status = fmi2Status_fmi2OK;
pub const WARNING: fmi2Status = fmi2Status_fmi2Warning;
pub const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
pub const ERROR: fmi2Status = fmi2Status_fmi2Error;
pub const FATAL: fmi2Status = fmi2Status_fmi2Fatal;

/// The name FMI 2.0 gives a status, for messages.
pub fn status_name(status: fmi2Status) -> &'static str {
    match status {
        fmi2Status_fmi2OK => "fmi2OK",
        fmi2Status_fmi2Warning => "fmi2Warning",
        fmi2Status_fmi2Discard => "fmi2Discard",
        fmi2Status_fmi2Error => "fmi2Error",
        fmi2Status_fmi2Fatal => "fmi2Fatal",
        fmi2Status_fmi2Pending => "fmi2Pending",
        _ => "not an fmi2Status",
    }
}

/// An FMU's shared library, loaded once and kept for the process's lifetime, as importers do.
pub struct Library {
    binding: Fmi2Binding,
    path: PathBuf,
}

impl Library {
    pub fn load(path: &Path) -> Result<Library, String> {
        // SAFETY: loading an FMU binary runs its initialisers; the caller names a binary it trusts.
        let binding = unsafe { Fmi2Binding::new(path) }.map_err(|e| format!("loading {}: {e}", path.display()))?;
        Ok(Library { binding, path: path.to_path_buf() })
    }

    /// Loads and never unloads: instances may hold `&'static Library`.
    pub fn load_static(path: &Path) -> Result<&'static Library, String> {
        Ok(Box::leak(Box::new(Library::load(path)?)))
    }

    /// The raw fmi2* entry points, for calls with deliberately bad arguments.
    pub fn raw(&self) -> &Fmi2Binding {
        &self.binding
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

// ---- the logger --------------------------------------------------------------------------------

/// One message an instance sent through the logger callback.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message {
    pub instance: String,
    /// fmi-sys maps fmi2OK to Info, Warning to Warn, Discard/Error/Fatal to Error (and so on).
    pub level: log::Level,
    pub text: String,
}

/// Recorded messages by instance name: a check reads its own instance's lines without scanning
/// everyone else's.
static MESSAGES: Mutex<Option<HashMap<String, Vec<Message>>>> = Mutex::new(None);

struct Recorder;

impl log::Log for Recorder {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        // fmi-sys's C logger formats the message and hands it to `log` with the instance name as target.
        let message = Message { instance: record.target().to_string(), level: record.level(), text: record.args().to_string() };
        let mut messages = MESSAGES.lock().unwrap_or_else(|e| e.into_inner());
        messages.get_or_insert_with(HashMap::new).entry(message.instance.clone()).or_default().push(message);
    }
    fn flush(&self) {}
}

static RECORDER: Recorder = Recorder;

/// Starts recording every message of every instance of this process (idempotent). Without it the
/// callback still formats each message, and drops it.
pub fn record_messages() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if log::set_logger(&RECORDER).is_ok() {
            log::set_max_level(log::LevelFilter::Trace);
        }
    });
}

/// The messages recorded for one instance name, oldest first.
pub fn messages_of(instance: &str) -> Vec<Message> {
    let messages = MESSAGES.lock().unwrap_or_else(|e| e.into_inner());
    messages.as_ref().and_then(|m| m.get(instance)).cloned().unwrap_or_default()
}

/// The last message recorded for one instance name.
pub fn last_message_of(instance: &str) -> Option<Message> {
    let messages = MESSAGES.lock().unwrap_or_else(|e| e.into_inner());
    messages.as_ref().and_then(|m| m.get(instance)).and_then(|v| v.last()).cloned()
}

/// The callback struct a well-behaved importer passes: fmi-sys's printf-style logger, no allocator
/// (FMI 2.0 lets the FMU use its own), no asynchronous step notification.
pub fn callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: Some(sys::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

// ---- an instance ----------------------------------------------------------------------------

/// What fmi2Instantiate is given, besides the library.
#[derive(Debug, Clone)]
pub struct Instantiation<'a> {
    pub name: &'a str,
    pub guid: &'a str,
    pub kind: fmi2Type,
    /// `fmuResourceLocation`; None passes NULL.
    pub resource_uri: Option<&'a str>,
    pub logging_on: bool,
}

impl<'a> Instantiation<'a> {
    /// A Co-Simulation instance without resources, debug logging off.
    pub fn co_simulation(name: &'a str, guid: &'a str) -> Self {
        Instantiation { name, guid, kind: fmi2Type_fmi2CoSimulation, resource_uri: None, logging_on: false }
    }

    /// The same for Model Exchange.
    pub fn model_exchange(name: &'a str, guid: &'a str) -> Self {
        Instantiation { kind: fmi2Type_fmi2ModelExchange, ..Self::co_simulation(name, guid) }
    }
}

/// One FMU instance; dropping it calls fmi2FreeInstance.
pub struct Instance<'l> {
    lib: &'l Library,
    component: fmi2Component,
    name: String,
    // FMI 2.0 lets the FMU keep pointers to these for the instance's lifetime.
    _name: CString,
    _callbacks: Box<fmi2CallbackFunctions>,
}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "?")).expect("NULs were replaced")
}

// The FMU-state functions pass the importer's state pointers through untouched: checking them is
// the FMU's job, and handing it bad ones on purpose is what the hardening tests do.
#[allow(clippy::not_unsafe_ptr_arg_deref)]
impl<'l> Instance<'l> {
    /// fmi2Instantiate; None when the FMU returned NULL (its reason is in the recorded messages).
    pub fn instantiate(lib: &'l Library, how: &Instantiation) -> Option<Instance<'l>> {
        let name = c_string(how.name);
        let guid = c_string(how.guid);
        let resources = how.resource_uri.map(c_string);
        let callbacks = Box::new(callbacks());
        // SAFETY: valid NUL-terminated strings and callback struct, alive for the call (and the
        // name and callbacks for the instance's lifetime).
        let component = unsafe {
            lib.binding.fmi2Instantiate(
                name.as_ptr(),
                how.kind,
                guid.as_ptr(),
                resources.as_ref().map_or(std::ptr::null(), |r| r.as_ptr()),
                &*callbacks,
                fmi2False as fmi2Boolean,
                how.logging_on as fmi2Boolean,
            )
        };
        (!component.is_null()).then(|| Instance { lib, component, name: how.name.to_string(), _name: name, _callbacks: callbacks })
    }

    pub fn lib(&self) -> &'l Library {
        self.lib
    }

    /// The raw component pointer, for calls with deliberately bad arguments.
    pub fn component(&self) -> fmi2Component {
        self.component
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// Messages this instance logged (needs [`record_messages`]).
    pub fn messages(&self) -> Vec<Message> {
        messages_of(&self.name)
    }

    pub fn last_message(&self) -> String {
        last_message_of(&self.name).map(|m| m.text).unwrap_or_default()
    }

    /// Ok for fmi2OK, else an error naming the call, the status, the instance and its last message.
    pub fn expect_ok(&self, status: fmi2Status, what: &str) -> Result<(), String> {
        if status == OK {
            Ok(())
        } else {
            Err(format!("{what} returned {} in instance '{}': {}", status_name(status), self.name, self.last_message()))
        }
    }

    fn raw(&self) -> &Fmi2Binding {
        &self.lib.binding
    }

    // Every call below passes pointers to live slices of the stated lengths: the FMU reads or writes
    // exactly those elements (FMI 2.0 §2.1.7).

    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> fmi2Status {
        let owned: Vec<CString> = categories.iter().map(|c| c_string(c)).collect();
        let pointers: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        unsafe { self.raw().fmi2SetDebugLogging(self.component, on as fmi2Boolean, pointers.len(), pointers.as_ptr()) }
    }

    pub fn setup_experiment(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> fmi2Status {
        unsafe {
            self.raw().fmi2SetupExperiment(
                self.component,
                tolerance.is_some() as fmi2Boolean,
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some() as fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn enter_initialization_mode(&self) -> fmi2Status {
        unsafe { self.raw().fmi2EnterInitializationMode(self.component) }
    }

    pub fn exit_initialization_mode(&self) -> fmi2Status {
        unsafe { self.raw().fmi2ExitInitializationMode(self.component) }
    }

    pub fn terminate(&self) -> fmi2Status {
        unsafe { self.raw().fmi2Terminate(self.component) }
    }

    pub fn reset(&self) -> fmi2Status {
        unsafe { self.raw().fmi2Reset(self.component) }
    }

    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len(), "one value per value reference");
        unsafe { self.raw().fmi2SetReal(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_real(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut values = vec![f64::NAN; vrs.len()];
        let status = unsafe { self.raw().fmi2GetReal(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        (status, values)
    }

    pub fn set_integer(&self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len(), "one value per value reference");
        unsafe { self.raw().fmi2SetInteger(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_integer(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut values = vec![i32::MIN; vrs.len()];
        let status = unsafe { self.raw().fmi2GetInteger(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        (status, values)
    }

    pub fn set_boolean(&self, vrs: &[u32], values: &[bool]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len(), "one value per value reference");
        let values: Vec<fmi2Boolean> = values.iter().map(|b| *b as fmi2Boolean).collect();
        unsafe { self.raw().fmi2SetBoolean(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_boolean(&self, vrs: &[u32]) -> (fmi2Status, Vec<bool>) {
        let mut values: Vec<fmi2Boolean> = vec![-1; vrs.len()];
        let status = unsafe { self.raw().fmi2GetBoolean(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        (status, values.iter().map(|b| *b != 0).collect())
    }

    pub fn set_real_input_derivatives(&self, vrs: &[u32], orders: &[i32], values: &[f64]) -> fmi2Status {
        assert!(vrs.len() == orders.len() && vrs.len() == values.len(), "one order and value per value reference");
        unsafe { self.raw().fmi2SetRealInputDerivatives(self.component, vrs.as_ptr(), vrs.len(), orders.as_ptr(), values.as_ptr()) }
    }

    /// fmi2DoStep with noSetFMUStatePriorToCurrentPoint = false: masters that roll back call it so.
    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { self.raw().fmi2DoStep(self.component, t, h, fmi2False as fmi2Boolean) }
    }

    pub fn last_successful_time(&self) -> (fmi2Status, f64) {
        let mut t = f64::NAN;
        let status = unsafe { self.raw().fmi2GetRealStatus(self.component, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t) };
        (status, t)
    }

    pub fn get_fmu_state(&self, state: &mut fmi2FMUstate) -> fmi2Status {
        unsafe { self.raw().fmi2GetFMUstate(self.component, state) }
    }

    pub fn set_fmu_state(&self, state: fmi2FMUstate) -> fmi2Status {
        unsafe { self.raw().fmi2SetFMUstate(self.component, state) }
    }

    pub fn free_fmu_state(&self, state: &mut fmi2FMUstate) -> fmi2Status {
        unsafe { self.raw().fmi2FreeFMUstate(self.component, state) }
    }

    /// fmi2SerializedFMUstateSize then fmi2SerializeFMUstate into a buffer of that size.
    pub fn serialize_fmu_state(&self, state: fmi2FMUstate) -> Result<Vec<u8>, fmi2Status> {
        let mut size = 0usize;
        let status = unsafe { self.raw().fmi2SerializedFMUstateSize(self.component, state, &mut size) };
        if status != OK {
            return Err(status);
        }
        let mut bytes = vec![0u8; size];
        let status = unsafe { self.raw().fmi2SerializeFMUstate(self.component, state, bytes.as_mut_ptr() as *mut fmi2Byte, size) };
        if status != OK {
            return Err(status);
        }
        Ok(bytes)
    }

    pub fn deserialize_fmu_state(&self, bytes: &[u8], state: &mut fmi2FMUstate) -> fmi2Status {
        unsafe { self.raw().fmi2DeSerializeFMUstate(self.component, bytes.as_ptr() as *const fmi2Byte, bytes.len(), state) }
    }

    // Model Exchange. A function the binary does not export is answered fmi2Error, as a missing
    // capability would be.

    pub fn enter_event_mode(&self) -> fmi2Status {
        self.raw().fmi2EnterEventMode.as_ref().map_or(ERROR, |f| unsafe { f(self.component) })
    }

    pub fn new_discrete_states(&self) -> (fmi2Status, fmi2EventInfo) {
        let mut info = fmi2EventInfo {
            newDiscreteStatesNeeded: fmi2False as fmi2Boolean,
            terminateSimulation: fmi2False as fmi2Boolean,
            nominalsOfContinuousStatesChanged: fmi2False as fmi2Boolean,
            valuesOfContinuousStatesChanged: fmi2False as fmi2Boolean,
            nextEventTimeDefined: fmi2False as fmi2Boolean,
            nextEventTime: 0.0,
        };
        let status = self.raw().fmi2NewDiscreteStates.as_ref().map_or(ERROR, |f| unsafe { f(self.component, &mut info) });
        (status, info)
    }

    pub fn enter_continuous_time_mode(&self) -> fmi2Status {
        self.raw().fmi2EnterContinuousTimeMode.as_ref().map_or(ERROR, |f| unsafe { f(self.component) })
    }

    /// fmi2CompletedIntegratorStep with noSetFMUStatePriorToCurrentPoint = true: the status, and
    /// whether the FMU asks for event mode and to terminate.
    pub fn completed_integrator_step(&self) -> (fmi2Status, bool, bool) {
        let (mut enter, mut terminate) = (fmi2False as fmi2Boolean, fmi2False as fmi2Boolean);
        let status = self
            .raw()
            .fmi2CompletedIntegratorStep
            .as_ref()
            .map_or(ERROR, |f| unsafe { f(self.component, fmi2True as fmi2Boolean, &mut enter, &mut terminate) });
        (status, enter != 0, terminate != 0)
    }

    pub fn set_time(&self, t: f64) -> fmi2Status {
        self.raw().fmi2SetTime.as_ref().map_or(ERROR, |f| unsafe { f(self.component, t) })
    }

    pub fn set_continuous_states(&self, x: &[f64]) -> fmi2Status {
        self.raw().fmi2SetContinuousStates.as_ref().map_or(ERROR, |f| unsafe { f(self.component, x.as_ptr(), x.len()) })
    }

    pub fn get_continuous_states(&self, x: &mut [f64]) -> fmi2Status {
        self.raw().fmi2GetContinuousStates.as_ref().map_or(ERROR, |f| unsafe { f(self.component, x.as_mut_ptr(), x.len()) })
    }

    pub fn get_derivatives(&self, dx: &mut [f64]) -> fmi2Status {
        self.raw().fmi2GetDerivatives.as_ref().map_or(ERROR, |f| unsafe { f(self.component, dx.as_mut_ptr(), dx.len()) })
    }

    pub fn get_nominals_of_continuous_states(&self, nominals: &mut [f64]) -> fmi2Status {
        self.raw()
            .fmi2GetNominalsOfContinuousStates
            .as_ref()
            .map_or(ERROR, |f| unsafe { f(self.component, nominals.as_mut_ptr(), nominals.len()) })
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: the component came from fmi2Instantiate and is freed exactly once, here.
        unsafe { self.raw().fmi2FreeInstance(self.component) }
    }
}

// ---- finding the binaries under test -------------------------------------------------------

/// One file cargo reported building.
#[derive(Debug, Clone)]
pub struct Artifact {
    /// The target's name (`fmu_models`, `shutter-fmu`, ...).
    pub target: String,
    /// `cdylib`, `bin`, `lib`...
    pub kinds: Vec<String>,
    pub path: PathBuf,
}

/// Runs `cargo build --release --locked` of `packages` (none: `--workspace`, which keeps the
/// feature set, and so the artifacts, those of the project's own build; prefer it: one package
/// alone unifies other features and recompiles what it shares, about 30 s a time here) in the workspace at
/// `workspace` (cargo decides what is stale) and returns what cargo reports having built, so
/// `CARGO_TARGET_DIR` and `build.target-dir` are respected. Tests call it to get the shared
/// libraries and executables they load or run. `--locked`: a stale Cargo.lock fails the build
/// instead of being rewritten by a test.
pub fn build_release(workspace: &Path, packages: &[&str]) -> Result<Vec<Artifact>, String> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut command = std::process::Command::new(cargo);
    command.current_dir(workspace).args(["build", "--release", "--locked"]);
    if packages.is_empty() {
        command.arg("--workspace");
    }
    for p in packages {
        command.args(["-p", p]);
    }
    cargo_artifacts(command)
}

/// Runs a prepared `cargo build` command (or a script that ends in one, such as the cross build's)
/// with `--message-format=json-render-diagnostics` appended, and returns what cargo reports having
/// built: executables, and the shared libraries (`.so`, `.dll`, `.dylib`) of cdylib targets.
pub fn cargo_artifacts(mut command: std::process::Command) -> Result<Vec<Artifact>, String> {
    command.arg("--message-format=json-render-diagnostics");
    let output = command.output().map_err(|e| format!("running {command:?}: {e}"))?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    if !output.status.success() {
        return Err(format!("{command:?} failed:\n{}", String::from_utf8_lossy(&output.stderr)));
    }
    let mut artifacts = Vec::new();
    for line in stdout.lines() {
        let Ok(message) = serde_json::from_str::<serde_json::Value>(line) else { continue };
        if message["reason"] != "compiler-artifact" {
            continue;
        }
        let target = message["target"]["name"].as_str().unwrap_or_default().to_string();
        let kinds: Vec<String> =
            message["target"]["kind"].as_array().into_iter().flatten().filter_map(|k| k.as_str().map(str::to_string)).collect();
        let path = if kinds.iter().any(|k| k == "bin") {
            message["executable"].as_str().map(PathBuf::from)
        } else {
            message["filenames"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|f| f.as_str())
                .find(|f| [".so", ".dll", ".dylib"].iter().any(|suffix| f.ends_with(suffix)))
                .map(PathBuf::from)
        };
        if let Some(path) = path {
            artifacts.push(Artifact { target, kinds, path });
        }
    }
    Ok(artifacts)
}

/// The artifact of `target` with `kind` among `artifacts`, or a message saying what was built.
pub fn find_artifact<'a>(artifacts: &'a [Artifact], target: &str, kind: &str) -> Result<&'a Artifact, String> {
    artifacts.iter().find(|a| a.target == target && a.kinds.iter().any(|k| k == kind)).ok_or_else(|| {
        let built: Vec<String> = artifacts.iter().map(|a| format!("{} {:?}", a.target, a.kinds)).collect();
        format!("cargo built no {kind} '{target}' (it built {})", built.join(", "))
    })
}
