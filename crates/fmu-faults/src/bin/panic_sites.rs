//! Loads the test-only binary (`fmu_faults.dll` / `libfmu_faults.so`) and runs the panic check of
//! `fmu_faults::panic_sites` against it: built for Windows, it shows under Wine that the win64 build
//! catches every panic at the FMI boundary as the linux64 build does.

use std::process::ExitCode;

fn main() -> ExitCode {
    let Some(path) = std::env::args_os().nth(1) else {
        eprintln!("usage: panic-sites <the test-only FMU binary, fmu_faults.dll or libfmu_faults.so>");
        return ExitCode::from(2);
    };
    let lib = match fmi2_host::Library::load_static(std::path::Path::new(&path)) {
        Ok(lib) => lib,
        Err(e) => {
            eprintln!("panic-sites: {e}");
            return ExitCode::FAILURE;
        }
    };
    match fmu_faults::panic_sites::check_every_site(lib, fmu_faults::guid()) {
        Ok(sites) => {
            println!("{sites} panic sites: each answered fmi2Fatal with its message and location in the log; the bystander kept stepping");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("panic-sites: {e}");
            ExitCode::FAILURE
        }
    }
}
