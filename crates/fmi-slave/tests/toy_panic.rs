//! A panic inside a model, through FMI 3.0's entry points with the layer's panic hook installed (as
//! the exported instantiation installs it): fmi3Fatal, the panic's message and source location in
//! the log, every later call fatal, and the instance still freed. A test binary of its own, because
//! the hook is the process's.

mod toy;

use fmi_slave::fmi3;
use fmi_slave::fmi_sys::fmi3::*;
use std::cell::RefCell;
use std::ffi::{c_void, CStr};

thread_local! {
    static LOG: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) };
}

unsafe extern "C" fn log3(_env: *mut c_void, _status: fmi3Status, _category: fmi3String, message: fmi3String) {
    let text = unsafe { CStr::from_ptr(message) }.to_string_lossy().into_owned();
    LOG.with(|l| l.borrow_mut().push(text));
}

fn step(c: fmi3Instance, t: f64) -> fmi3Status {
    let (mut a, mut b, mut e, mut last) = (false, false, false, 0.0);
    unsafe { fmi3::do_step(c, t, 1.0, true, &mut a, &mut b, &mut e, &mut last) }
}

#[test]
fn a_panic_in_the_model_is_fatal_with_its_message_and_place_in_the_log() {
    fmi3::report_panics_through_the_logger();
    let c = toy::fmi3_co_simulation(toy::MODELS, toy::guid(), None, false, Some(log3));
    assert!(!c.is_null());
    // The toy panics at a step from t = 100 s.
    assert_eq!(unsafe { fmi3::enter_initialization_mode(c, false, 0.0, 100.0, false, 0.0) }, fmi3Status_fmi3OK);
    assert_eq!(unsafe { fmi3::exit_initialization_mode(c) }, fmi3Status_fmi3OK);
    assert_eq!(step(c, 100.0), fmi3Status_fmi3Fatal);
    let log = LOG.with(|l| std::mem::take(&mut *l.borrow_mut()));
    let wanted =
        "fmi3DoStep: internal error (panic caught at the FMI boundary): the toy panics at t = 100 s at crates/fmi-slave/tests/toy/mod.rs:";
    assert!(log.iter().any(|m| m.starts_with(wanted)), "{log:?}");
    // Fatal from here on, with a message; freeing still frees.
    assert_eq!(unsafe { fmi3::reset(c) }, fmi3Status_fmi3Fatal);
    let log = LOG.with(|l| std::mem::take(&mut *l.borrow_mut()));
    assert!(log.iter().any(|m| m.contains("the instance is in the fatal state; only fmi3FreeInstance is allowed")), "{log:?}");
    unsafe { fmi3::free_instance(c) };
}
