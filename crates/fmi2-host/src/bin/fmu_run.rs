//! Runs an FMU the way a co-simulation master on this platform does, from the `.fmu` file: unzip,
//! read modelDescription.xml, load `binaries/<platform>/<modelIdentifier>`, instantiate with the
//! resource URI, set start values, set up the experiment, initialise, step at a fixed communication
//! step to the stop time reading every Real output at each communication point, and free.
//!
//! On the way it checks what a master relies on, model-agnostically: at the middle of the run an FMU
//! state is taken, serialized and deserialized, and the next steps replayed from both copies must
//! give bit-identical outputs; after the last step an illegal call (fmi2EnterInitializationMode in
//! stepComplete) must be answered fmi2Error with a message through the logger.
//!
//! With `--interface model-exchange` it is a Model Exchange host instead: classic RK4 at
//! `--solver-step` that stops at the FMU's time events ([`fmi2_host::exchange`]), with the outputs
//! read at the same communication points and the same checks (the FMU state replayed with the host's
//! own state beside it; the illegal call made in continuous-time mode).
//!
//! Built for Windows, it is the importer the Wine tests run against the win64 binary; built for
//! Linux, the same program gives the linux64 reference.

use clap::{Parser, ValueEnum};
use fmi2_host::exchange::Integrator;
use fmi2_host::sys::fmi2FMUstate;
use fmi2_host::unpacked::{host_platform, Kind, UnpackedFmu};
use fmi2_host::{record_messages, status_name, Instance, Instantiation, Library, ERROR};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    about = "Run an FMI 2.0 FMU as a master (Co-Simulation) or a solver (Model Exchange) does, with FMU-state and illegal-call checks; write its Real outputs as CSV"
)]
struct Args {
    /// Which of the FMU's interfaces to run.
    #[arg(long, value_enum, default_value_t = Interface::CoSimulation)]
    interface: Interface,
    /// Model Exchange: the longest step of the host's RK4 [s].
    #[arg(long, default_value_t = 1e-5)]
    solver_step: f64,
    /// The .fmu file.
    #[arg(long)]
    fmu: PathBuf,
    /// Platform folder of the binary to load; default this machine's.
    #[arg(long)]
    platform: Option<String>,
    /// A start value by variable name, NAME=VALUE (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    assignments: Vec<String>,
    /// Communication step [s]; default the DefaultExperiment's stepSize.
    #[arg(long)]
    step: Option<f64>,
    /// Stop time [s]; default the DefaultExperiment's stopTime.
    #[arg(long)]
    stop: Option<f64>,
    /// Steps replayed from the FMU state taken at the middle of the run.
    #[arg(long, default_value_t = 20)]
    replay_steps: usize,
    /// CSV of time and every Real output, one row per communication point.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Interface {
    CoSimulation,
    ModelExchange,
}

/// What advances the instance from one communication point to the next.
enum Driver {
    /// fmi2DoStep.
    Steps,
    /// The host's integrator (its state is the host's, so an FMU state is restored with a copy).
    Solver(Integrator),
}

fn set_start_value(fmu: &Instance, unpacked: &UnpackedFmu, assignment: &str) -> Result<(), String> {
    let (name, text) = assignment.split_once('=').ok_or_else(|| format!("--set {assignment}: expected NAME=VALUE"))?;
    let variable = unpacked.description.variable(name.trim())?;
    let vr = [variable.value_reference];
    let bad = |e: &dyn std::fmt::Display| format!("--set {assignment}: {e}");
    let status = match variable.kind {
        Kind::Real => fmu.set_real(&vr, &[text.trim().parse::<f64>().map_err(|e| bad(&e))?]),
        Kind::Integer => fmu.set_integer(&vr, &[text.trim().parse::<i32>().map_err(|e| bad(&e))?]),
        Kind::Boolean => fmu.set_boolean(&vr, &[text.trim().parse::<bool>().map_err(|e| bad(&e))?]),
        Kind::String => return Err(bad(&"String start values are not supported")),
    };
    fmu.expect_ok(status, &format!("fmi2Set* of {name}"))
}

/// `steps` communication steps from step index `first`, returning the outputs after each.
fn run_steps(
    fmu: &Instance,
    driver: &mut Driver,
    outputs: &[u32],
    start: f64,
    step: f64,
    first: usize,
    steps: usize,
) -> Result<Vec<Vec<f64>>, String> {
    let mut rows = Vec::with_capacity(steps);
    for k in first..first + steps {
        // A master's time grid: t_k from the index, not a running sum.
        let t = start + k as f64 * step;
        match driver {
            Driver::Steps => fmu.expect_ok(fmu.do_step(t, step), &format!("fmi2DoStep at {t} s"))?,
            Driver::Solver(integrator) => integrator.advance_to(fmu, start + (k + 1) as f64 * step)?,
        }
        let (status, values) = fmu.get_real(outputs);
        fmu.expect_ok(status, "fmi2GetReal")?;
        rows.push(values);
    }
    Ok(rows)
}

fn same_bits(a: &[Vec<f64>], b: &[Vec<f64>]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()))
}

fn run(args: &Args) -> Result<String, String> {
    let unpacked = UnpackedFmu::open(&args.fmu)?;
    let description = &unpacked.description;
    let platform = args.platform.clone().unwrap_or_else(|| host_platform().to_string());
    let library = Library::load_static(&unpacked.binary(&platform)?)?;
    let experiment = description.default_experiment;
    let start = experiment.start_s.unwrap_or(0.0);
    let stop = args.stop.or(experiment.stop_s).ok_or("no --stop and no DefaultExperiment stopTime")?;
    let step = args.step.or(experiment.step_s).ok_or("no --step and no DefaultExperiment stepSize")?;
    if !(step > 0.0 && stop > start) {
        return Err(format!("--step {step} must be > 0 and the stop time {stop} after the start {start}"));
    }
    let steps = ((stop - start) / step).round() as usize;

    record_messages();
    let resources = unpacked.resource_uri();
    let kind = match args.interface {
        Interface::CoSimulation => Instantiation::co_simulation("run", &description.guid),
        Interface::ModelExchange => Instantiation::model_exchange("run", &description.guid),
    };
    let how = Instantiation { resource_uri: Some(&resources), ..kind };
    let fmu = Instance::instantiate(library, &how).ok_or_else(|| {
        format!("fmi2Instantiate returned NULL: {}", fmi2_host::last_message_of("run").map(|m| m.text).unwrap_or_default())
    })?;
    for assignment in &args.assignments {
        set_start_value(&fmu, &unpacked, assignment)?;
    }
    fmu.expect_ok(fmu.setup_experiment(None, start, Some(start + steps as f64 * step)), "fmi2SetupExperiment")?;
    fmu.expect_ok(fmu.enter_initialization_mode(), "fmi2EnterInitializationMode")?;
    fmu.expect_ok(fmu.exit_initialization_mode(), "fmi2ExitInitializationMode")?;
    let mut driver = match args.interface {
        Interface::CoSimulation => Driver::Steps,
        Interface::ModelExchange => Driver::Solver(Integrator::start(&fmu, start, description.state_count, args.solver_step)?),
    };

    let outputs: Vec<_> = description.variables.iter().filter(|v| v.causality == "output" && v.kind == Kind::Real).collect();
    let vrs: Vec<u32> = outputs.iter().map(|v| v.value_reference).collect();
    let (status, first) = fmu.get_real(&vrs);
    fmu.expect_ok(status, "fmi2GetReal after initialisation")?;
    let mut rows = vec![first];

    let middle = steps / 2;
    let replay = args.replay_steps.min(steps - middle);
    rows.extend(run_steps(&fmu, &mut driver, &vrs, start, step, 0, middle)?);
    // The round trips: a state taken here, and its serialized copy, must replay the same steps.
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    fmu.expect_ok(fmu.get_fmu_state(&mut state), "fmi2GetFMUstate")?;
    let host = match &driver {
        Driver::Solver(integrator) => Some(integrator.clone()),
        Driver::Steps => None,
    };
    let restore_host = |driver: &mut Driver| {
        if let (Driver::Solver(integrator), Some(host)) = (driver, &host) {
            *integrator = host.clone();
        }
    };
    let bytes =
        fmu.serialize_fmu_state(state).map_err(|s| format!("fmi2SerializeFMUstate returned {}: {}", status_name(s), fmu.last_message()))?;
    let mut copy: fmi2FMUstate = std::ptr::null_mut();
    fmu.expect_ok(fmu.deserialize_fmu_state(&bytes, &mut copy), "fmi2DeSerializeFMUstate")?;
    let ahead = run_steps(&fmu, &mut driver, &vrs, start, step, middle, replay)?;
    fmu.expect_ok(fmu.set_fmu_state(state), "fmi2SetFMUstate")?;
    restore_host(&mut driver);
    if !same_bits(&ahead, &run_steps(&fmu, &mut driver, &vrs, start, step, middle, replay)?) {
        return Err(format!("the {replay} steps replayed from fmi2SetFMUstate differ from the first run"));
    }
    fmu.expect_ok(fmu.set_fmu_state(copy), "fmi2SetFMUstate of the deserialized state")?;
    restore_host(&mut driver);
    if !same_bits(&ahead, &run_steps(&fmu, &mut driver, &vrs, start, step, middle, replay)?) {
        return Err(format!("the {replay} steps replayed from the deserialized FMU state differ from the first run"));
    }
    fmu.expect_ok(fmu.free_fmu_state(&mut state), "fmi2FreeFMUstate")?;
    fmu.expect_ok(fmu.free_fmu_state(&mut copy), "fmi2FreeFMUstate of the deserialized state")?;
    rows.extend(ahead);
    rows.extend(run_steps(&fmu, &mut driver, &vrs, start, step, middle + replay, steps - middle - replay)?);

    // An illegal call: initialisation after stepping (in continuous-time mode for Model Exchange).
    let status = fmu.enter_initialization_mode();
    let answer = fmu.last_message();
    if status != ERROR || !answer.contains("fmi2EnterInitializationMode") {
        return Err(format!("fmi2EnterInitializationMode after the run returned {} with the message '{answer}'", status_name(status)));
    }
    drop(fmu); // fmi2FreeInstance

    let mut csv = String::from("time");
    for v in &outputs {
        csv += &format!(",{}", v.name);
    }
    csv.push('\n');
    for (k, row) in rows.iter().enumerate() {
        csv += &format!("{:e}", start + k as f64 * step);
        for value in row {
            csv += &format!(",{value:e}");
        }
        csv.push('\n');
    }
    std::fs::File::create(&args.out)
        .and_then(|mut f| f.write_all(csv.as_bytes()))
        .map_err(|e| format!("writing {}: {e}", args.out.display()))?;
    let interface = match args.interface {
        Interface::CoSimulation => "Co-Simulation".to_string(),
        Interface::ModelExchange => format!("Model Exchange (RK4 at ≤ {} s)", args.solver_step),
    };
    Ok(format!(
        "{} ({interface}) on {platform}: {steps} steps of {step} s to {stop} s, {} outputs; FMU state and its {}-byte serialization replayed {replay} steps bit-identically; \
         the illegal call was answered fmi2Error: \"{answer}\"; wrote {}",
        description.model_name,
        outputs.len(),
        bytes.len(),
        args.out.display()
    ))
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(summary) => {
            println!("{summary}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("fmu-run: {e}");
            ExitCode::FAILURE
        }
    }
}
