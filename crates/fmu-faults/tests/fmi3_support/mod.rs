//! What the FMI 3.0 matrices share: the log callback that records the messages of this thread, the
//! machine-state byte read back from an FMU state, and the macro that declares a matrix's calls.

use fmi_slave::fmi3::*;
use fmi_slave::fmi_sys::fmi3::*;
use std::cell::RefCell;
use std::ffi::CStr;

/// Declares the calls of a matrix and `CALLS`, all of them in order: one list, so that a call
/// added to the enum is in the matrix too.
macro_rules! calls {
    ($($(#[$doc:meta])* $call:ident,)*) => {
        /// The calls of the matrix, with the arguments each is made with.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        enum Call {
            $($(#[$doc])* $call,)*
        }

        const CALLS: &[Call] = &[$(Call::$call,)*];
    };
}
pub(crate) use calls;

thread_local! {
    static LOG: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) };
}

pub unsafe extern "C" fn log_message(_env: fmi3InstanceEnvironment, _status: fmi3Status, _category: fmi3String, message: fmi3String) {
    let text = unsafe { CStr::from_ptr(message) }.to_string_lossy().into_owned();
    LOG.with(|log| log.borrow_mut().push(text));
}

/// The messages logged since the last call, cleared.
pub fn take_log() -> Vec<String> {
    LOG.with(|log| std::mem::take(&mut *log.borrow_mut()))
}

/// The machine-state byte an FMU state of the instance records (the layer's documented format,
/// shared with FMI 2.0), or the status of fmi3GetFMUState where it gives none (the fatal state).
pub fn machine_state_byte(c: fmi3Instance) -> Result<u8, fmi3Status> {
    let mut s: fmi3FMUState = std::ptr::null_mut();
    let status = unsafe { get_fmu_state(c, &mut s) };
    if status != fmi3Status_fmi3OK {
        return Err(status);
    }
    let mut size = 0;
    unsafe { serialized_fmu_state_size(c, s, &mut size) };
    let mut bytes = vec![0u8; size];
    unsafe { serialize_fmu_state(c, s, bytes.as_mut_ptr(), size) };
    unsafe { free_fmu_state(c, &mut s) };
    let guid_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    Ok(bytes[16 + guid_len])
}

pub fn status_name(s: fmi3Status) -> &'static str {
    ["fmi3OK", "fmi3Warning", "fmi3Discard", "fmi3Error", "fmi3Fatal"].get(s as usize).copied().unwrap_or("?")
}
