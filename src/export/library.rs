//! What a shared library must be before it goes into an FMU: a shared library of its platform's
//! format and machine that exports the FMI functions a master calls, and, when it is the host's,
//! one that instantiates each packaged model by its GUID. A zip of any other file is an FMU that
//! validators accept (they read only the XML) and no importer can load.

use super::fmu::{FmiVersion, Platform};
use crate::error::{Error, Result};
use crate::io::FileError;
use fmi_slave::fmi_sys::fmi2::{self, Fmi2Binding};
use fmi_slave::fmi_sys::fmi3::{self, Fmi3Binding};
use fmi_slave::ModelInfo;
use object::read::macho::{FatArch, LoadCommandVariant, MachOFatFile32, MachOFatFile64, MachOFile64};
use object::{Architecture, BinaryFormat, Endianness, FileKind, Object, ObjectKind};
use std::ffi::{c_void, CStr, CString};
use std::path::Path;
use std::sync::{Mutex, Once};

/// The fmi2* functions a master calls to run these FMUs: the lifecycle, one step, and the Real,
/// Integer and Boolean values of their variables. A library without one of them cannot be run.
pub const FMI2_REQUIRED: &[&str] = &[
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2DoStep",
    "fmi2Terminate",
    "fmi2GetReal",
    "fmi2SetReal",
    "fmi2GetInteger",
    "fmi2SetInteger",
    "fmi2GetBoolean",
    "fmi2SetBoolean",
];

/// What an FMI 2.0 master also calls when it integrates a model that declares Model Exchange.
pub const FMI2_MODEL_EXCHANGE_REQUIRED: &[&str] = &[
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

/// FMI 3.0's counterparts: Float64, Int32, Boolean and the Int64 of the Enumerations.
pub const FMI3_REQUIRED: &[&str] = &[
    "fmi3GetVersion",
    "fmi3InstantiateCoSimulation",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3DoStep",
    "fmi3Terminate",
    "fmi3GetFloat64",
    "fmi3SetFloat64",
    "fmi3GetInt32",
    "fmi3SetInt32",
    "fmi3GetInt64",
    "fmi3SetInt64",
    "fmi3GetBoolean",
    "fmi3SetBoolean",
];

fn version_name(version: FmiVersion) -> &'static str {
    match version {
        FmiVersion::V2 => "FMI 2.0",
        FmiVersion::V3 => "FMI 3.0",
    }
}

fn format_name(format: BinaryFormat) -> String {
    match format {
        BinaryFormat::Elf => "ELF".into(),
        BinaryFormat::Pe => "PE".into(),
        BinaryFormat::MachO => "Mach-O".into(),
        BinaryFormat::Coff => "COFF".into(),
        other => format!("{other:?}"),
    }
}

fn machine_name(machine: Architecture) -> String {
    match machine {
        Architecture::I386 => "i386".into(),
        Architecture::X86_64 => "x86_64".into(),
        Architecture::Aarch64 => "aarch64".into(),
        other => format!("{other:?}").to_lowercase(),
    }
}

/// What each format calls a library that a program loads at run time.
fn shared_library_name(format: BinaryFormat) -> &'static str {
    match format {
        BinaryFormat::Pe => "DLL",
        BinaryFormat::MachO => "dynamic library",
        _ => "shared object",
    }
}

/// "an ELF x86_64 shared object", "a PE i386 executable": a file as the messages name it.
fn describe(format: BinaryFormat, machines: &[Architecture], kind: ObjectKind) -> String {
    let what = match kind {
        ObjectKind::Dynamic => shared_library_name(format),
        ObjectKind::Executable => "executable",
        ObjectKind::Relocatable => "relocatable object",
        ObjectKind::Core => "core file",
        _ => "file of unknown kind",
    };
    let machines: Vec<String> = machines.iter().map(|m| machine_name(*m)).collect();
    let format = format_name(format);
    let article = if format.starts_with(['E', 'A', 'I', 'O', 'U']) { "an" } else { "a" };
    format!("{article} {format} {} {what}", machines.join(" or "))
}

/// The machines a library holds, each with its bytes: the parts of a universal Mach-O, or the
/// file itself.
pub fn machine_parts(data: &[u8]) -> object::Result<Vec<(Architecture, &[u8])>> {
    fn parts<'data, Fat: FatArch>(arches: &[Fat], data: &'data [u8]) -> object::Result<Vec<(Architecture, &'data [u8])>> {
        arches.iter().map(|a| Ok((a.architecture(), a.data(data)?))).collect()
    }
    match FileKind::parse(data)? {
        FileKind::MachOFat32 => parts(MachOFatFile32::parse(data)?.arches(), data),
        FileKind::MachOFat64 => parts(MachOFatFile64::parse(data)?.arches(), data),
        _ => Ok(vec![(object::File::parse(data)?.architecture(), data)]),
    }
}

/// Checks that `path` is a shared library for `platform` that exports the functions of `version`,
/// and those of Model Exchange when a model packaged from it declares that interface; of a
/// universal Mach-O, every part for one of the platform's machines. `given_as` names the file as
/// the user gave it (`--binary FILE`, `--add-binary win64=FILE` or its path), and every refusal is
/// one line: that, the platform, what was found and what was expected. Returns what a library
/// that passes still gets wrong, as warnings.
pub fn check_format(given_as: &str, path: &Path, platform: &Platform, version: FmiVersion, model_exchange: bool) -> Result<Vec<String>> {
    let data = std::fs::read(path).map_err(|e| FileError::new(path, e))?;
    let accepted: Vec<Architecture> = platform.machines.iter().map(|(m, _)| *m).collect();
    let expected = describe(platform.format, &accepted, ObjectKind::Dynamic);
    let refuse = |found: String| {
        Error::Input(format!("{given_as}: not a shared library for {} (found: {found}; expected {expected})", platform.name))
    };
    let universal = match FileKind::parse(&*data) {
        Ok(kind) => matches!(kind, FileKind::MachOFat32 | FileKind::MachOFat64),
        Err(_) => return Err(refuse("unknown file format".into())),
    };
    let parts = machine_parts(&data).map_err(|e| {
        refuse(if universal {
            format!("a universal Mach-O whose parts do not read ({e})")
        } else {
            format!("a file that does not read as an object file ({e})")
        })
    })?;
    // A thin file is checked whatever its machine, so that a wrong one is named in the refusal.
    let libraries: Vec<&[u8]> =
        if universal { parts.iter().filter(|(m, _)| platform.accepts(*m)).map(|(_, bytes)| *bytes).collect() } else { vec![&data[..]] };
    if libraries.is_empty() {
        let found: Vec<String> = parts.iter().map(|(m, _)| machine_name(*m)).collect();
        return Err(refuse(format!("a universal Mach-O of {}", found.join(", "))));
    }
    let mut warnings = Vec::new();
    for library in libraries {
        check_library(given_as, library, platform, version, model_exchange, &refuse)?;
        if let Some(name) = install_name(library).filter(|name| name.starts_with('/')) {
            let machine = object::File::parse(library).map(|f| machine_name(f.architecture())).unwrap_or_default();
            warnings.push(format!(
                "{given_as}: the {machine} library's install name is the absolute path {name}: dyld takes a second \
                 library of the same absolute install name for the one already loaded, so FMUs of two builds would run \
                 one binary in one process; link it with -install_name @rpath/{} (docs/platforms.md)",
                name.rsplit('/').next().unwrap_or_default()
            ));
        }
    }
    Ok(warnings)
}

/// A Mach-O library's install name (its LC_ID_DYLIB); None for any other file.
fn install_name(library: &[u8]) -> Option<String> {
    let file = MachOFile64::<Endianness>::parse(library).ok()?;
    let mut commands = file.macho_load_commands().ok()?;
    while let Ok(Some(command)) = commands.next() {
        if let Ok(LoadCommandVariant::IdDylib(dylib)) = command.variant() {
            return command.string(file.endian(), dylib.dylib.name).ok().map(|name| String::from_utf8_lossy(name).into_owned());
        }
    }
    None
}

/// One machine's library: its format, machine, kind and exports.
fn check_library(
    given_as: &str,
    library: &[u8],
    platform: &Platform,
    version: FmiVersion,
    model_exchange: bool,
    refuse: &dyn Fn(String) -> Error,
) -> Result<()> {
    let file = object::File::parse(library).map_err(|e| refuse(format!("a file that does not read as an object file ({e})")))?;
    let found = describe(file.format(), &[file.architecture()], file.kind());
    if file.format() != platform.format || !platform.accepts(file.architecture()) || file.kind() != ObjectKind::Dynamic {
        return Err(refuse(found));
    }
    let exports = file.exports().map_err(|e| refuse(format!("{found} whose export table does not read ({e})")))?;
    // Mach-O prefixes C symbols with an underscore; ELF and PE export them as written.
    let exported: Vec<&[u8]> = exports
        .iter()
        .map(|e| match platform.format {
            BinaryFormat::MachO => e.name().strip_prefix(b"_").unwrap_or(e.name()),
            _ => e.name(),
        })
        .collect();
    // FMI 3.0 binaries export all of fmi3Functions.h whatever they implement: the Co-Simulation
    // set names a binary of the version; Model Exchange shows in the instantiation check.
    let required: Vec<&str> = match version {
        FmiVersion::V2 if model_exchange => FMI2_REQUIRED.iter().chain(FMI2_MODEL_EXCHANGE_REQUIRED).copied().collect(),
        FmiVersion::V2 => FMI2_REQUIRED.to_vec(),
        FmiVersion::V3 => FMI3_REQUIRED.to_vec(),
    };
    let missing: Vec<&str> = required.iter().copied().filter(|name| !exported.contains(&name.as_bytes())).collect();
    if !missing.is_empty() {
        let lacking = if missing.len() == required.len() {
            "that exports none of the functions a master calls".to_string()
        } else {
            format!("without {}", missing.join(", "))
        };
        return Err(Error::Input(format!(
            "{given_as}: not an {} library for {} (found: {found} {lacking}; expected one that exports {})",
            version_name(version),
            platform.name,
            required.join(", ")
        )));
    }
    Ok(())
}

/// The instance name of the check's instances; FMI 2.0's log records carry it as their target.
const CHECK_INSTANCE: &str = "shutter-fmu package check";

/// FMI 2.0's logger is variadic, which stable Rust cannot define: fmi-sys's C logger formats each
/// message and hands it to the `log` crate, where this recorder keeps the check's own.
struct Fmi2Messages;

static FMI2_MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

impl log::Log for Fmi2Messages {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.target() == CHECK_INSTANCE
    }

    // Called from inside the C logger: it must not panic, so a poisoned lock is taken over.
    fn log(&self, record: &log::Record) {
        if self.enabled(record.metadata()) {
            FMI2_MESSAGES.lock().unwrap_or_else(|e| e.into_inner()).push(record.args().to_string());
        }
    }

    fn flush(&self) {}
}

fn take_fmi2_messages() -> Vec<String> {
    std::mem::take(&mut *FMI2_MESSAGES.lock().unwrap_or_else(|e| e.into_inner()))
}

/// FMI 3.0's logger takes the message whole; its environment is the check's message list.
unsafe extern "C" fn record_fmi3_message(
    environment: fmi3::fmi3InstanceEnvironment,
    _status: fmi3::fmi3Status,
    _category: fmi3::fmi3String,
    message: fmi3::fmi3String,
) {
    // A panic must not unwind into the library's C frames.
    let _ = std::panic::catch_unwind(|| {
        if environment.is_null() || message.is_null() {
            return;
        }
        // SAFETY: the environment is the Mutex this module passed to fmi3InstantiateCoSimulation,
        // alive for the call; the message a NUL-terminated string, as FMI 3.0 requires.
        let (messages, text) = unsafe { (&*(environment as *const Mutex<Vec<String>>), CStr::from_ptr(message)) };
        messages.lock().unwrap_or_else(|e| e.into_inner()).push(text.to_string_lossy().into_owned());
    });
}

/// Loads the host's library at `path` and, for each model, instantiates it by its GUID through
/// `version`'s entry point as an importer would, then frees the instance. A library that returns
/// NULL is another model's, a test build's or an outdated one, whose FMU no importer could run.
/// The library is unloaded before this returns.
/// `infos` pairs each model's interface with the resource folder its instances need (a model that a
/// resource configures is only found with it).
pub fn check_instantiates(
    given_as: &str,
    path: &Path,
    platform: &Platform,
    infos: &[(&ModelInfo, Option<&Path>)],
    version: FmiVersion,
) -> Result<()> {
    // dlopen looks a bare file name up in the library search path, not in the current folder.
    let path = std::path::absolute(path).map_err(|e| FileError::new(path, e))?;
    let does_not_load = |e: &dyn std::fmt::Display| Error::Input(format!("{given_as}: the {} library does not load ({e})", platform.name));
    let refuse = |info: &ModelInfo, function: &str, messages: Vec<String>| {
        let logged = if messages.is_empty() { String::new() } else { format!(", logging \"{}\"", messages.join(" / ")) };
        Error::Input(format!(
            "{given_as}: not a library of {} for {} (found: {function} returned NULL for its GUID {}{logged}; expected an instance of {})",
            info.model_identifier,
            platform.name,
            info.guid(),
            info.model_identifier
        ))
    };
    let name = CString::new(CHECK_INSTANCE).map_err(|e| does_not_load(&e))?;
    match version {
        FmiVersion::V2 => {
            static RECORDER: Once = Once::new();
            // Another logger already set (a test's) only means the reason is not quoted.
            RECORDER.call_once(|| {
                let _ = log::set_logger(&Fmi2Messages);
            });
            // SAFETY: loading runs the library's initialisers; the user named it as the FMU's binary,
            // and check_format found it a shared library of this machine with FMI's functions.
            let library = unsafe { Fmi2Binding::new(&path) }.map_err(|e| does_not_load(&e))?;
            let (Ok(instantiate), Ok(free_instance)) = (&library.fmi2Instantiate, &library.fmi2FreeInstance) else {
                return Err(does_not_load(&"fmi2Instantiate or fmi2FreeInstance does not resolve"));
            };
            let callbacks = fmi2::fmi2CallbackFunctions {
                logger: Some(fmi2::logger::callback_logger_handler),
                allocateMemory: None,
                freeMemory: None,
                stepFinished: None,
                componentEnvironment: std::ptr::null_mut(),
            };
            for (info, resources) in infos {
                let guid = CString::new(info.guid()).map_err(|e| does_not_load(&e))?;
                let location = match resources {
                    Some(dir) => Some(resource_uri(dir).and_then(|uri| CString::new(uri).map_err(|e| does_not_load(&e)))?),
                    None => None,
                };
                // Each interface the description declares must instantiate.
                let mut kinds = vec![(fmi2::fmi2Type_fmi2CoSimulation, "fmi2Instantiate")];
                if info.capabilities.model_exchange {
                    kinds.push((fmi2::fmi2Type_fmi2ModelExchange, "fmi2Instantiate(fmi2ModelExchange)"));
                }
                for (kind, function) in kinds {
                    take_fmi2_messages();
                    // SAFETY: the strings and the callback struct outlive the instance, which is
                    // freed before they are; a resource location or none (NULL is allowed), logging off.
                    let instance = unsafe {
                        instantiate(
                            name.as_ptr(),
                            kind,
                            guid.as_ptr(),
                            location.as_ref().map_or(std::ptr::null(), |l| l.as_ptr()),
                            &callbacks,
                            0,
                            0,
                        )
                    };
                    if instance.is_null() {
                        return Err(refuse(info, function, take_fmi2_messages()));
                    }
                    // SAFETY: the instance fmi2Instantiate just returned, freed once.
                    unsafe { free_instance(instance) };
                }
            }
            drop(library);
        }
        FmiVersion::V3 => {
            // SAFETY: as above.
            let library = unsafe { Fmi3Binding::new(&path) }.map_err(|e| does_not_load(&e))?;
            let (Ok(instantiate), Ok(free_instance)) = (&library.fmi3InstantiateCoSimulation, &library.fmi3FreeInstance) else {
                return Err(does_not_load(&"fmi3InstantiateCoSimulation or fmi3FreeInstance does not resolve"));
            };
            for (info, resources) in infos {
                let token = CString::new(info.guid()).map_err(|e| does_not_load(&e))?;
                let messages: Mutex<Vec<String>> = Mutex::new(Vec::new());
                let environment = &messages as *const Mutex<Vec<String>> as *mut c_void;
                // FMI 3.0 passes the folder as a path ending in a separator.
                let location = match resources {
                    Some(dir) => {
                        let dir = std::path::absolute(dir).map_err(|e| FileError::new(dir, e))?;
                        let text = format!("{}{}", dir.display(), std::path::MAIN_SEPARATOR);
                        Some(CString::new(text).map_err(|e| does_not_load(&e))?)
                    }
                    None => None,
                };
                // SAFETY: the strings and the message list outlive the instance; no event mode,
                // early return or intermediate variables.
                let instance = unsafe {
                    instantiate(
                        name.as_ptr(),
                        token.as_ptr(),
                        location.as_ref().map_or(std::ptr::null(), |l| l.as_ptr()),
                        false,
                        false,
                        false,
                        false,
                        std::ptr::null(),
                        0,
                        environment,
                        Some(record_fmi3_message),
                        None,
                    )
                };
                if instance.is_null() {
                    return Err(refuse(info, "fmi3InstantiateCoSimulation", messages.into_inner().unwrap_or_else(|e| e.into_inner())));
                }
                // SAFETY: the instance just returned, freed once.
                unsafe { free_instance(instance) };
                if info.capabilities.model_exchange {
                    let Ok(instantiate) = &library.fmi3InstantiateModelExchange else {
                        return Err(does_not_load(&"fmi3InstantiateModelExchange does not resolve"));
                    };
                    // SAFETY: as for Co-Simulation.
                    let instance = unsafe {
                        instantiate(
                            name.as_ptr(),
                            token.as_ptr(),
                            location.as_ref().map_or(std::ptr::null(), |l| l.as_ptr()),
                            false,
                            false,
                            environment,
                            Some(record_fmi3_message),
                        )
                    };
                    if instance.is_null() {
                        let logged = messages.into_inner().unwrap_or_else(|e| e.into_inner());
                        return Err(refuse(info, "fmi3InstantiateModelExchange", logged));
                    }
                    // SAFETY: the instance just returned, freed once.
                    unsafe { free_instance(instance) };
                }
            }
            drop(library);
        }
    }
    Ok(())
}

/// The file URI of a folder, as FMI 2.0's fmuResourceLocation wants it.
fn resource_uri(dir: &Path) -> Result<String> {
    let absolute = std::path::absolute(dir).map_err(|e| FileError::new(dir, e))?;
    url::Url::from_directory_path(&absolute)
        .map(|u| u.to_string())
        .map_err(|_| Error::Input(format!("{}: not a folder a file URI can name", absolute.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_required_functions_are_standard_ones() {
        for name in FMI2_REQUIRED {
            assert!(fmi2_host::standard::CO_SIMULATION_FUNCTIONS.contains(name), "{name} is no FMI 2.0 Co-Simulation function");
        }
        for name in FMI3_REQUIRED {
            assert!(fmi2_host::standard::FMI3_FUNCTIONS.contains(name), "{name} is no FMI 3.0 function");
        }
        assert_eq!(FMI2_MODEL_EXCHANGE_REQUIRED, fmi2_host::standard::MODEL_EXCHANGE_FUNCTIONS);
    }
}
