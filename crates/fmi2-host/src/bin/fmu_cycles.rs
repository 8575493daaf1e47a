//! Instantiates, runs and frees an FMU's instances many times over, the way a master that restarts
//! (or a parameter sweep) does, and reports the process's resident memory: run it under valgrind's
//! memcheck for leaks, or natively with `--max-growth-kib` for growth.
//!
//! Each cycle: fmi2Instantiate, the `--set-integer` start values, fmi2SetupExperiment, initialisation, three steps, fmi2GetReal of the
//! given value references, an FMU state taken, serialized, deserialized, restored and both freed,
//! one state left unfreed (the instance must free it), one illegal call (fmi2Error), fmi2Reset, a
//! second initialisation and step, fmi2FreeInstance. With `--model-exchange` the instance is made for
//! Model Exchange and the importer's RK4 host ([`fmi2_host::exchange`]) takes the steps.

use clap::Parser;
use fmi2_host::exchange::Integrator;
use fmi2_host::{status_name, Instance, Instantiation, Library, OK};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::OnceLock;

#[derive(Parser)]
#[command(about = "Repeated instantiate/step/free cycles of an FMU binary, with a memory report")]
struct Args {
    /// The FMU's shared library (binaries/<platform>/<modelIdentifier>.so).
    #[arg(long)]
    library: PathBuf,
    /// The model's GUID (modelDescription.xml's guid).
    #[arg(long)]
    guid: String,
    #[arg(long, default_value_t = 10_000)]
    cycles: usize,
    /// Value references read with fmi2GetReal after the steps (comma-separated).
    #[arg(long, value_delimiter = ',')]
    reals: Vec<u32>,
    /// Integer start values set right after fmi2Instantiate, as VR=VALUE (repeatable).
    #[arg(long = "set-integer", value_parser = parse_assignment)]
    integers: Vec<(u32, i32)>,
    /// Communication step, s.
    #[arg(long, default_value_t = 1e-3)]
    step: f64,
    /// Instantiate for Model Exchange, with this many continuous states, and integrate with RK4.
    #[arg(long, value_name = "STATES")]
    model_exchange: Option<usize>,
    /// Model Exchange: the longest RK4 step, s.
    #[arg(long, default_value_t = 1e-5)]
    solver_step: f64,
    /// Fail if the resident set grows by more than this between the end of the warm-up (a tenth of
    /// the cycles) and the last cycle.
    #[arg(long)]
    max_growth_kib: Option<u64>,
}

fn parse_assignment(text: &str) -> Result<(u32, i32), String> {
    let (vr, value) = text.split_once('=').ok_or_else(|| format!("'{text}' is not VR=VALUE"))?;
    let vr = vr.trim().parse().map_err(|e| format!("value reference '{vr}': {e}"))?;
    let value = value.trim().parse().map_err(|e| format!("value '{value}': {e}"))?;
    Ok((vr, value))
}

fn resident_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn cycle(lib: &Library, args: &Args, k: usize) -> Result<(), String> {
    let name = format!("cycle-{k}");
    let how = match args.model_exchange {
        Some(_) => Instantiation::model_exchange(&name, &args.guid),
        None => Instantiation::co_simulation(&name, &args.guid),
    };
    let fmu = Instance::instantiate(lib, &how).ok_or_else(|| format!("fmi2Instantiate returned NULL for '{name}'"))?;
    // The steps: fmi2DoStep, or the host's integrator started after each initialisation.
    let start = |fmu: &Instance| args.model_exchange.map(|n| Integrator::start(fmu, 0.0, n, args.solver_step)).transpose();
    let step = |fmu: &Instance, host: &mut Option<Integrator>, t: f64| match host {
        Some(host) => host.advance_to(fmu, t + args.step),
        None => fmu.expect_ok(fmu.do_step(t, args.step), "fmi2DoStep"),
    };
    for (vr, value) in &args.integers {
        fmu.expect_ok(fmu.set_integer(&[*vr], &[*value]), "fmi2SetInteger")?;
    }
    fmu.expect_ok(fmu.setup_experiment(None, 0.0, None), "fmi2SetupExperiment")?;
    fmu.expect_ok(fmu.enter_initialization_mode(), "fmi2EnterInitializationMode")?;
    fmu.expect_ok(fmu.exit_initialization_mode(), "fmi2ExitInitializationMode")?;
    let mut host = start(&fmu)?;
    let mut t = 0.0;
    for _ in 0..3 {
        step(&fmu, &mut host, t)?;
        t += args.step;
    }
    let (status, values) = fmu.get_real(&args.reals);
    fmu.expect_ok(status, "fmi2GetReal")?;
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(format!("fmi2GetReal gave {v}"));
    }
    let mut state = std::ptr::null_mut();
    fmu.expect_ok(fmu.get_fmu_state(&mut state), "fmi2GetFMUstate")?;
    let bytes = fmu.serialize_fmu_state(state).map_err(|s| format!("serializing: {}", status_name(s)))?;
    let mut copy = std::ptr::null_mut();
    fmu.expect_ok(fmu.deserialize_fmu_state(&bytes, &mut copy), "fmi2DeSerializeFMUstate")?;
    fmu.expect_ok(fmu.set_fmu_state(copy), "fmi2SetFMUstate")?;
    fmu.expect_ok(fmu.free_fmu_state(&mut copy), "fmi2FreeFMUstate")?;
    fmu.expect_ok(fmu.free_fmu_state(&mut state), "fmi2FreeFMUstate")?;
    let mut forgotten = std::ptr::null_mut();
    fmu.expect_ok(fmu.get_fmu_state(&mut forgotten), "fmi2GetFMUstate")?;
    // An illegal call: the error path (message, error state) must not leak either. (A step with a
    // gap in Co-Simulation; in Model Exchange any fmi2DoStep.)
    if fmu.do_step(t + 1.0, args.step) == OK {
        return Err("an fmi2DoStep with a gap was accepted".into());
    }
    fmu.expect_ok(fmu.reset(), "fmi2Reset")?;
    fmu.expect_ok(fmu.setup_experiment(None, 0.0, None), "fmi2SetupExperiment after reset")?;
    fmu.expect_ok(fmu.enter_initialization_mode(), "fmi2EnterInitializationMode after reset")?;
    fmu.expect_ok(fmu.exit_initialization_mode(), "fmi2ExitInitializationMode after reset")?;
    let mut host = start(&fmu)?;
    step(&fmu, &mut host, 0.0)?;
    Ok(())
}

fn main() -> ExitCode {
    let args = Args::parse();
    // Kept loaded to the end, in a static, as importers keep an FMU's library while it may be used:
    // unloading it would turn the binary's one-time statics into reports of lost blocks.
    static LIBRARY: OnceLock<Library> = OnceLock::new();
    let lib = match Library::load(&args.library) {
        Ok(lib) => LIBRARY.get_or_init(|| lib),
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    let warm_up = (args.cycles / 10).max(1);
    let mut after_warm_up = None;
    for k in 0..args.cycles {
        if let Err(e) = cycle(lib, &args, k) {
            eprintln!("cycle {k}: {e}");
            return ExitCode::FAILURE;
        }
        if k + 1 == warm_up {
            after_warm_up = resident_kib();
        }
    }
    let end = resident_kib();
    println!("cycles: {}", args.cycles);
    match (after_warm_up, end) {
        (Some(a), Some(b)) => {
            println!("resident after {warm_up} cycles: {a} KiB; after {}: {b} KiB", args.cycles);
            if let Some(limit) = args.max_growth_kib {
                if b > a + limit {
                    eprintln!("resident memory grew by {} KiB, more than the allowed {limit} KiB", b - a);
                    return ExitCode::FAILURE;
                }
            }
        }
        _ => println!("resident memory not readable on this platform"),
    }
    ExitCode::SUCCESS
}
