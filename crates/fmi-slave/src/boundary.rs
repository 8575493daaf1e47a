//! What both versions' C functions do at the boundary: read C strings and arrays (NULL and absurd
//! lengths refused), catch panics and report them through the importer's logger, and run a call on
//! an instance with its outcome logged.

use crate::description::ModelInfo;
use crate::instance::{Api, FsmState, Instance, Logger, Outcome, Sink, Status};
use crate::slave::{Configured, InstantiateContext, ModelFactory, Slave};
use std::ffi::{c_char, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

/// Largest array length accepted from an importer: beyond this a length is a corrupted argument.
pub(crate) const MAX_ARRAY: usize = 1 << 24;

thread_local! {
    /// The message and source location of the last panic on this thread, left by the hook that
    /// [`report_panics_through_the_logger`] installs, for the FMI logger instead of stderr.
    static LAST_PANIC: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

fn payload_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

pub(crate) fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    LAST_PANIC.with(|last| last.borrow_mut().take()).unwrap_or_else(|| payload_text(payload))
}

/// Makes panics of this binary silent on stderr: their message and location go to the FMI logger
/// of the instance, with fmi2Fatal. A shared library links its own copy of std, so the hook sees only
/// the FMU's panics, never the host's; `export_fmi2!` calls this from fmi2Instantiate.
pub fn report_panics_through_the_logger() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            let location = info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
            let text = format!("{}{location}", payload_text(info.payload()));
            LAST_PANIC.with(|last| *last.borrow_mut() = Some(text));
        }));
    });
}

/// Reads a C string argument; None for NULL.
pub(crate) unsafe fn text(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: the importer passes NUL-terminated strings (FMI 2.0 §2.1.2, FMI 3.0 §2.2.3).
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

/// One value the importer receives through a pointer argument (a flag, a time). Written through
/// the pointer itself, never through a Rust reference: an importer may pass the same address for
/// two flags it ignores, which is legal C, and two `&mut` to one place would not be.
pub(crate) struct Out<T>(*mut T);

impl<T> Out<T> {
    pub fn write(&self, value: T) {
        // SAFETY: non-null (checked by `out`), and the importer promises a writable T there.
        unsafe { self.0.write(value) }
    }
}

/// Checks a one-value output argument before anything is computed, so that a refused call writes
/// nothing.
pub(crate) fn out<T>(p: *mut T, what: &str) -> Result<Out<T>, (Status, String)> {
    if p.is_null() {
        Err((Status::Error, format!("{what} is NULL")))
    } else {
        Ok(Out(p))
    }
}

/// An input array of `n` elements; NULL is allowed only for n = 0.
pub(crate) unsafe fn input<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], (Status, String)> {
    if n == 0 {
        return Ok(&[]);
    }
    if n > MAX_ARRAY {
        return Err((Status::Error, format!("{what}: length {n} is implausible (allowed ≤ {MAX_ARRAY})")));
    }
    if p.is_null() {
        return Err((Status::Error, format!("{what} is NULL for {n} elements")));
    }
    // SAFETY: non-null, and the importer promises n elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

pub(crate) unsafe fn output<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], (Status, String)> {
    if n == 0 {
        return Ok(&mut []);
    }
    if n > MAX_ARRAY {
        return Err((Status::Error, format!("{what}: length {n} is implausible (allowed ≤ {MAX_ARRAY})")));
    }
    if p.is_null() {
        return Err((Status::Error, format!("{what} is NULL for {n} elements")));
    }
    // SAFETY: non-null, and the importer promises n writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// Runs `body` on the instance behind `c`: panics become fatal, errors are logged.
#[inline]
pub unsafe fn with_instance(c: *mut c_void, function: &str, body: impl FnOnce(&mut Instance) -> Outcome) -> Status {
    if c.is_null() {
        return Status::Error;
    }
    // SAFETY: a non-null instance is one that the instantiation returned and that is not yet freed.
    let instance = unsafe { &mut *(c as *mut Instance) };
    if instance.state == FsmState::Fatal {
        instance.logger.log(
            Status::Fatal,
            &format!("{function}: the instance is in the fatal state; only {} is allowed", instance.api.names.free_instance),
        );
        return Status::Fatal;
    }
    match catch_unwind(AssertUnwindSafe(|| body(&mut *instance))) {
        Ok(outcome) => instance.finish(function, outcome),
        Err(payload) => {
            let message = format!("internal error (panic caught at the FMI boundary): {}", panic_text(&*payload));
            instance.finish(function, Err((Status::Fatal, message)))
        }
    }
}

/// What an importer asked to instantiate, read from the version's arguments.
pub(crate) struct Request<'a> {
    pub api: &'static Api,
    pub registry: &'a [ModelFactory],
    pub sink: Sink,
    pub name: String,
    /// The version's own checks of its arguments (instance name, interface type, event mode).
    pub precondition: Result<(), String>,
    /// FMI 2.0's GUID, FMI 3.0's instantiationToken.
    pub token: Option<String>,
    /// The resource folder, or why the importer's location names none.
    pub resources: Option<Result<PathBuf, String>>,
    pub logging_on: bool,
}

/// The instantiation both versions share: the model picked by its token, its slave created, the
/// instance boxed for the importer; NULL with the reason logged when any of it fails.
pub(crate) fn instantiate(request: Request) -> *mut c_void {
    let Request { api, registry, sink, name, precondition, token, resources, logging_on } = request;
    let function = api.names.instantiate;
    let token_name = if api.has_time_variable { "instantiationToken" } else { "fmuGUID" };
    let result = catch_unwind(AssertUnwindSafe(|| {
        let early = |message: &str| {
            let logger = Logger::new(sink.clone(), &name, &[], true);
            logger.log(Status::Error, &format!("{function}: {message}"));
            std::ptr::null_mut()
        };
        if let Err(message) = &precondition {
            return early(message);
        }
        let Some(token) = token else {
            return early(&format!("{token_name} is NULL"));
        };
        let (resource_dir, resource_problem) = match resources {
            None => (None, None),
            Some(Ok(dir)) => (Some(dir), None),
            Some(Err(message)) => (None, Some(message)),
        };
        let chosen = match choose(registry, &token, resource_dir.as_deref(), token_name) {
            Ok(chosen) => chosen,
            Err(message) => return early(&message),
        };
        let (info, guid) = chosen.interface();
        let logger = Logger::new(sink.clone(), &name, &info.log_categories, logging_on);
        if let Some(message) = resource_problem {
            logger.log(Status::Warning, &format!("{function}: {message}; continuing without resources"));
        }
        let context = InstantiateContext { instance_name: name.clone(), resource_dir, model_exchange: api.model_exchange };
        let created = chosen.create(&context).and_then(|mut slave| {
            if !api.model_exchange {
                return Ok(slave);
            }
            // The interface the description declares, with the states it lists, or none.
            let declared = info.capabilities.model_exchange.then(|| info.continuous_states().len());
            match (declared, slave.exchange().map(|e| e.continuous_state_count())) {
                (Some(listed), Some(count)) if listed == count => Ok(slave),
                (Some(listed), Some(count)) => {
                    Err(format!("{} has {count} continuous states, but its description lists {listed}", info.model_identifier))
                }
                _ => Err(format!("{} implements Co-Simulation only", info.model_identifier)),
            }
        });
        match created {
            Ok(slave) => {
                let instance = Box::new(Instance::new(api, info, guid, logger, slave));
                if instance.logger.is_on(Status::Ok) {
                    instance.logger.log(Status::Ok, &format!("{function}: {} instance '{name}'", info.model_identifier));
                }
                Box::into_raw(instance) as *mut c_void
            }
            Err(message) => {
                logger.log(Status::Error, &format!("{function}: {message}"));
                std::ptr::null_mut()
            }
        }
    }));
    result.unwrap_or_else(|payload| {
        let logger = Logger::new(sink.clone(), &name, &[], true);
        let message = format!("{function}: internal error (panic caught at the FMI boundary): {}", panic_text(&*payload));
        logger.log(Status::Fatal, &message);
        std::ptr::null_mut()
    })
}

/// The interface an instantiation gets: a model's own, or the one a resource file of it makes.
enum Chosen<'r> {
    Own(&'r ModelFactory),
    Configured(&'static Configured),
}

impl Chosen<'_> {
    fn interface(&self) -> (&'static ModelInfo, &'static str) {
        match self {
            Chosen::Own(f) => ((f.info)(), (f.guid)()),
            Chosen::Configured(c) => (&c.info, &c.guid),
        }
    }

    fn create(&self, context: &InstantiateContext) -> Result<Box<dyn Slave>, String> {
        match self {
            Chosen::Own(f) => (f.create)(context),
            Chosen::Configured(c) => (c.create)(context),
        }
    }
}

/// The model whose interface has the importer's token. A model configured by a resource file is
/// taken with the interface its file makes when the FMU holds the file, and with its own when not;
/// a token that names neither, or a file that does not make the token's interface, is refused with
/// what the file makes (a resource that does not match its modelDescription.xml).
fn choose<'r>(registry: &'r [ModelFactory], token: &str, resources: Option<&Path>, token_name: &str) -> Result<Chosen<'r>, String> {
    let mut mismatches = Vec::new();
    for factory in registry {
        let identifier = &(factory.info)().model_identifier;
        let configured = match (factory.configured_by, resources) {
            (Some(by), Some(dir)) => match std::fs::read(dir.join(by.resource)) {
                Ok(bytes) => Some((by, (by.configure)(&bytes))),
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
                Err(e) => Some((by, Err(format!("cannot read it: {e}")))),
            },
            _ => None,
        };
        match configured {
            None if (factory.guid)() == token => return Ok(Chosen::Own(factory)),
            None => {}
            Some((_, Ok(c))) if c.guid == token => return Ok(Chosen::Configured(c)),
            Some((by, Ok(c))) => mismatches.push(format!(
                "resources/{} makes the {identifier} interface {}, not {token_name} {token}: the resource does not match \
                 modelDescription.xml (package the FMU again rather than replace the file)",
                by.resource, c.guid
            )),
            Some((by, Err(message))) => mismatches.push(format!("{identifier}'s resources/{}: {message}", by.resource)),
        }
    }
    if !mismatches.is_empty() {
        return Err(mismatches.join("; "));
    }
    let known: Vec<String> = registry.iter().map(|f| format!("{} {}", (f.info)().model_identifier, (f.guid)())).collect();
    let mut message = format!("{token_name} {token} does not match this binary's models ({})", known.join(", "));
    if resources.is_none() {
        if let Some(by) = registry.iter().find_map(|f| f.configured_by) {
            message += &format!(
                "; an FMU configured by resources/{} is known by that file, and the importer passed no resource folder",
                by.resource
            );
        }
    }
    Err(message)
}

pub(crate) unsafe fn free_instance(c: *mut c_void) {
    if c.is_null() {
        return;
    }
    // SAFETY: the instance came from Box::into_raw in instantiate; the importer frees it once.
    let instance = unsafe { Box::from_raw(c as *mut Instance) };
    let logger = instance.logger.clone();
    let function = instance.api.names.free_instance;
    logger.log(Status::Ok, function);
    // A model whose destructor panics is still freed: unwinding drops the remaining fields.
    if let Err(payload) = catch_unwind(AssertUnwindSafe(|| drop(instance))) {
        let message = format!("{function}: internal error (panic caught at the FMI boundary): {}", panic_text(&*payload));
        logger.log(Status::Fatal, &message);
    }
}

/// fmiSetDebugLogging of both versions.
pub(crate) unsafe fn set_debug_logging(c: *mut c_void, on: bool, n: usize, categories: *const *const c_char) -> Status {
    let function = |c: *mut c_void| if c.is_null() { "" } else { unsafe { &*(c as *const Instance) }.api.names.set_debug_logging };
    unsafe {
        with_instance(c, function(c), |i| {
            i.check_state(i.api.names.set_debug_logging, i.api.allowed.not_fatal)?;
            let pointers = input(categories, n, "categories")?;
            let mut names = Vec::with_capacity(n);
            for p in pointers {
                names.push(text(*p).ok_or((Status::Error, "a category name is NULL".to_string()))?);
            }
            i.logger.set_debug_logging(on, &names).map_err(|m| (Status::Error, m))?;
            Ok(Status::Ok)
        })
    }
}
