//! The messages an instance logs during one call. The instances get fmi-sys's C logger, which hands
//! every message to the `log` crate with the instance name as target; this `log::Log` keeps them
//! per thread, so that tests replaying inputs in parallel threads do not see each other's messages.

use std::cell::RefCell;
use std::sync::Once;

/// One message: the instance that sent it, the level fmi-sys maps its status to (Info for fmi2OK,
/// Warn for fmi2Warning, Trace for fmi2Discard, Error for fmi2Error and fmi2Fatal), and its text
/// (for the report of a finding).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message {
    pub instance: String,
    pub level: log::Level,
    pub text: String,
}

thread_local! {
    static MESSAGES: RefCell<Vec<Message>> = const { RefCell::new(Vec::new()) };
}

struct Capture;

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }

    fn log(&self, record: &log::Record) {
        // Informational messages (traces of successful calls) are never checked: not kept.
        if record.level() != log::Level::Info {
            let message = Message { instance: record.target().to_string(), level: record.level(), text: record.args().to_string() };
            MESSAGES.with(|m| m.borrow_mut().push(message));
        }
    }

    fn flush(&self) {}
}

static CAPTURE: Capture = Capture;

/// Installs the capture as the process's logger (once).
pub fn install() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        log::set_logger(&CAPTURE).expect("another logger is installed: the message oracle needs its own");
        log::set_max_level(log::LevelFilter::Trace);
    });
}

/// Runs `call` and returns what it returned and the messages logged meanwhile on this thread.
pub fn during<R>(call: impl FnOnce() -> R) -> (R, Vec<Message>) {
    MESSAGES.with(|m| m.borrow_mut().clear());
    let result = call();
    (result, MESSAGES.with(|m| std::mem::take(&mut *m.borrow_mut())))
}
