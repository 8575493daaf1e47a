//! Panic safety: the test-only binary panics inside the model at each site that `fault.site` can
//! name. Each panic must come back as fmi2Fatal with a log line that carries the panic's message
//! and source location, leave the host process running, leave a second instance in the same
//! process stepping normally, and the faulted instance must still free. The check itself is
//! `fmu_faults::panic_sites`, which the Wine tests also run against the win64 build.

use crate::common::*;

#[test]
fn a_panic_anywhere_in_the_model_is_fatal_for_its_instance_only() {
    let target = faulty();
    let sites = fmu_faults::panic_sites::check_every_site(target.lib, target.guid).unwrap_or_else(|e| panic!("{e}"));
    report("panics", sites);
}
