//! The cost of the FMI layer, per call, through the packaged FMU as an importer sees it: the release
//! `fmu_models` library is built, packaged into `ShutterMicrovibration.fmu` and `TelescopePointing.fmu`
//! by the same code as `shutter-fmu package`, unzipped, loaded with dlopen by the project's importer
//! crate (fmi2-host) and called through its exported fmi2* functions with a logger callback and
//! logging off, as a co-simulation master runs it.
//!
//! Rows (criterion ids `fmi/<call>/<model>`): fmi2GetReal of 1 and of 6 values, fmi2SetReal of one
//! input, fmi2GetFMUstate + fmi2SetFMUstate into a state slot already handed out, fmi2SerializeFMUstate
//! (with its size query) + fmi2DeSerializeFMUstate, fmi2Instantiate + fmi2FreeInstance.
//!
//! Baseline in the same run: set `REFERENCE_FMUS` to a folder of FMI 2.0 Co-Simulation FMUs (the
//! Reference FMUs VanDerPol, Dahlquist, Feedthrough built from modelica/Reference-FMUs with -O3) and
//! each gets the same rows where it has the variables for them: its first six Real variables, its
//! first Real input.
//!
//! Co-simulation throughput (`cosim/<step>/<path>`): the default stroke and its ring-down
//! (the model's DefaultExperiment, 2.62 s) with drive.source = 0, the master setting ω_nom and its
//! slope from the trapezoid at every communication point, stepping and reading the six plate loads;
//! beside it the library's Simulation driven with the same lines and steps. One iteration is the whole
//! run (instantiation and the equilibrium included in both). Each runs with the previous default
//! solver (adaptive, ids `cosim/<step>/fmu` and `…/direct`), with today's (automatic, tolerance 1e-9,
//! max_step 0.1 s, ids suffixed `_automatic`) and with the Rosenbrock method at tolerance 1e-7,
//! max_step 0.1 s (ids suffixed `_rosenbrock`), set through the FMU's solver.* parameters.
//!
//! Model Exchange (`me/<what>/<path>`): a right-hand side through the FMU against the library's,
//! and an 11 × 11 Jacobian by directional derivatives against by finite differences.
//!
//! Run: `scripts/bench.sh fmi` for a summary table, or `cargo bench --bench fmi_calls`. To profile,
//! `FMI_BENCH_KEEP=1 perf record target/release/deps/fmi_calls-… --bench <filter>`: the unpacked
//! FMUs are then kept for perf to read their symbols (`FMI_BENCH_PAIRED=0.1ms/automatic` keeps the
//! paired rounds to that configuration).

#![allow(non_upper_case_globals)]

use criterion::{black_box, Criterion};
use fmi2_host::sys::*;
use fmi2_host::unpacked::{host_platform, Kind, ModelDescription, UnpackedFmu};
use fmi2_host::Library;
use shutter_model::rotor::drive::{Segment, SpeedProfile};
use shutter_model::rotor::outputs::channel_index;
use shutter_model::{Parameters, Simulation};
use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const OK: fmi2Status = fmi2Status_fmi2OK;
const LOADS: [&str; 6] = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];

/// One FMU under test: its library, loaded for the process's lifetime, and the variables each row uses.
struct Subject {
    label: String,
    lib: &'static Library,
    guid: CString,
    get_one: Vec<u32>,
    get_six: Vec<u32>,
    /// A Real input and a value for it.
    set_one: Option<(u32, f64)>,
    /// The unzipped FMU: removed at the end of the run.
    _unpacked: UnpackedFmu,
}

fn callbacks() -> &'static fmi2CallbackFunctions {
    Box::leak(Box::new(fmi2_host::callbacks()))
}

fn check(status: fmi2Status, what: &str) {
    assert_eq!(status, OK, "{what}: {}", fmi2_host::status_name(status));
}

impl Subject {
    fn open(fmu: &Path, label: String, pick: impl Fn(&ModelDescription) -> (Vec<u32>, Vec<u32>, Option<(u32, f64)>)) -> Subject {
        let unpacked = UnpackedFmu::open(fmu).unwrap_or_else(|e| panic!("{e}"));
        let platform = host_platform();
        let binary = unpacked.binary(platform).unwrap_or_else(|e| panic!("{e}"));
        let lib = Library::load_static(&binary).unwrap_or_else(|e| panic!("{e}"));
        let (get_one, get_six, set_one) = pick(&unpacked.description);
        let guid = CString::new(unpacked.description.guid.clone()).expect("a GUID without NUL");
        Subject { label, lib, guid, get_one, get_six, set_one, _unpacked: unpacked }
    }

    fn instantiate(&self) -> fmi2Component {
        static NAME: &std::ffi::CStr = c"bench";
        // SAFETY: NUL-terminated strings and a callback struct that live for the whole process.
        let c = unsafe {
            self.lib.raw().fmi2Instantiate(
                NAME.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                self.guid.as_ptr(),
                std::ptr::null(),
                callbacks(),
                fmi2False as fmi2Boolean,
                fmi2False as fmi2Boolean,
            )
        };
        assert!(!c.is_null(), "{}: fmi2Instantiate returned NULL", self.label);
        c
    }

    /// An instance initialised and stepped once, as during a run.
    fn running(&self) -> fmi2Component {
        let c = self.instantiate();
        let f = self.lib.raw();
        // SAFETY: a live component of this library.
        unsafe {
            check(f.fmi2SetupExperiment(c, fmi2False as fmi2Boolean, 0.0, 0.0, fmi2False as fmi2Boolean, 0.0), "fmi2SetupExperiment");
            check(f.fmi2EnterInitializationMode(c), "fmi2EnterInitializationMode");
            check(f.fmi2ExitInitializationMode(c), "fmi2ExitInitializationMode");
            check(f.fmi2DoStep(c, 0.0, 1e-3, fmi2True as fmi2Boolean), "fmi2DoStep");
        }
        c
    }
}

fn value_references(d: &ModelDescription, names: &[&str]) -> Vec<u32> {
    names.iter().map(|n| d.variable(n).unwrap_or_else(|e| panic!("{e}")).value_reference).collect()
}

/// Builds the release library (cargo decides what is stale) and packages both models.
fn project_subjects(out_dir: &Path) -> Vec<Subject> {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR"));
    // The whole workspace, as scripts/build.sh builds it (one package alone recompiles shared crates).
    let built = fmi2_host::build_release(workspace, &[]).unwrap_or_else(|e| panic!("{e}"));
    let library = fmi2_host::find_artifact(&built, "fmu_models", "cdylib").unwrap_or_else(|e| panic!("{e}")).path.clone();
    let platform = shutter_fmu::export::fmu::host_platform().expect("a platform FMI 2.0 names").to_string();
    let binaries = vec![(platform, library)];
    let package = |info| {
        shutter_fmu::export::fmu::write_fmu(info, shutter_fmu::export::fmu::FmiVersion::V2, &binaries, Default::default(), out_dir)
            .unwrap_or_else(|e| panic!("{e}"))
            .path
    };
    let shutter = package(shutter_fmi::shutter::model_info());
    let pointing = package(shutter_fmi::pointing::model_info());
    vec![
        Subject::open(&shutter, "ShutterMicrovibration".into(), |d| {
            (value_references(d, &["Fx"]), value_references(d, &LOADS), Some((value_references(d, &["omega"])[0], 0.75)))
        }),
        Subject::open(&pointing, "TelescopePointing".into(), |d| {
            let outputs = ["los.x", "los.y", "jitter.rms_x", "jitter.rms_y", "psf.ree80", "psf.ellipticity"];
            (value_references(d, &["los.x"]), value_references(d, &outputs), Some((value_references(d, &["Fx"])[0], 0.25)))
        }),
    ]
}

/// The FMUs of `REFERENCE_FMUS`, if set: the same rows on their first Real variables and input.
fn reference_subjects() -> Vec<Subject> {
    let Some(dir) = std::env::var_os("REFERENCE_FMUS") else { return vec![] };
    let mut fmus: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("REFERENCE_FMUS = {}: {e}", PathBuf::from(&dir).display()))
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "fmu"))
        .collect();
    fmus.sort();
    fmus.iter()
        .map(|fmu| {
            let name = fmu.file_stem().expect("a file name").to_string_lossy().into_owned();
            Subject::open(fmu, format!("{name} (Reference FMU)"), |d| {
                let real: Vec<u32> = d.variables.iter().filter(|v| v.kind == Kind::Real).map(|v| v.value_reference).collect();
                let six = (0..6).map(|i| real[i % real.len()]).collect();
                let input = d.variables.iter().find(|v| v.kind == Kind::Real && v.causality == "input").map(|v| (v.value_reference, 0.5));
                (vec![real[real.len().min(2) - 1]], six, input)
            })
        })
        .collect()
}

fn bench_calls(c: &mut Criterion, s: &Subject) {
    let f = s.lib.raw();
    let id = |call: &str| format!("fmi/{call}/{}", s.label.split(' ').next().unwrap_or(&s.label));
    let component = s.running();
    let mut values = [0.0; 6];
    // SAFETY (every block below): a live component, arrays of the lengths passed.
    for (call, vrs) in [("get_real_1", &s.get_one), ("get_real_6", &s.get_six)] {
        check(unsafe { f.fmi2GetReal(component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) }, "fmi2GetReal");
        c.bench_function(&id(call), |b| {
            b.iter(|| unsafe { f.fmi2GetReal(component, black_box(vrs.as_ptr()), vrs.len(), values.as_mut_ptr()) })
        });
    }
    if let Some((vr, value)) = s.set_one {
        check(unsafe { f.fmi2SetReal(component, &vr, 1, &value) }, "fmi2SetReal");
        c.bench_function(&id("set_real_1"), |b| b.iter(|| unsafe { f.fmi2SetReal(component, &vr, 1, &black_box(value)) }));
    }
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    check(unsafe { f.fmi2GetFMUstate(component, &mut state) }, "fmi2GetFMUstate");
    check(unsafe { f.fmi2SetFMUstate(component, state) }, "fmi2SetFMUstate");
    c.bench_function(&id("state_get_set"), |b| {
        b.iter(|| unsafe {
            f.fmi2GetFMUstate(component, &mut state);
            f.fmi2SetFMUstate(component, black_box(state))
        })
    });
    let mut size = 0;
    check(unsafe { f.fmi2SerializedFMUstateSize(component, state, &mut size) }, "fmi2SerializedFMUstateSize");
    let mut bytes = vec![0 as fmi2Byte; size];
    let mut copy: fmi2FMUstate = std::ptr::null_mut();
    check(unsafe { f.fmi2SerializeFMUstate(component, state, bytes.as_mut_ptr(), size) }, "fmi2SerializeFMUstate");
    check(unsafe { f.fmi2DeSerializeFMUstate(component, bytes.as_ptr(), size, &mut copy) }, "fmi2DeSerializeFMUstate");
    c.bench_function(&id("serialize_deserialize"), |b| {
        b.iter(|| unsafe {
            f.fmi2SerializedFMUstateSize(component, state, &mut size);
            f.fmi2SerializeFMUstate(component, state, bytes.as_mut_ptr(), size);
            f.fmi2DeSerializeFMUstate(component, bytes.as_ptr(), size, &mut copy)
        })
    });
    unsafe {
        f.fmi2FreeFMUstate(component, &mut state);
        f.fmi2FreeFMUstate(component, &mut copy);
        f.fmi2FreeInstance(component);
    }
    c.bench_function(&id("instantiate_free"), |b| {
        b.iter(|| {
            let component = s.instantiate();
            unsafe { f.fmi2FreeInstance(black_box(component)) }
        })
    });
}

/// The master's line at a communication point: ω_nom and its slope from the trapezoid.
fn line_at(profile: &SpeedProfile, t: f64) -> (f64, f64) {
    profile.nominal(t)
}

/// A solver setting of the co-simulation rows: the FMU's solver.* parameters.
#[derive(Clone, Copy)]
struct SolverSetting {
    label: &'static str,
    /// solver.method (0 = adaptive, 2 = rosenbrock, 3 = automatic), solver.tolerance, solver.max_step.
    method: i32,
    tolerance: f64,
    max_step_s: f64,
}

/// The previous default (Dormand–Prince alone), today's (automatic), and the Rosenbrock method at the
/// tolerance that keeps a constant-speed run within 1e-4 of m_p r ω² (docs/solvers.md).
const SOLVERS: [SolverSetting; 3] = [
    SolverSetting { label: "adaptive", method: 0, tolerance: 1e-9, max_step_s: 1e-3 },
    SolverSetting { label: "automatic", method: 3, tolerance: 1e-9, max_step_s: 0.1 },
    SolverSetting { label: "rosenbrock", method: 2, tolerance: 1e-7, max_step_s: 0.1 },
];

impl SolverSetting {
    fn parameters(&self) -> Parameters {
        let mut p = Parameters::default();
        p.set("solver.method", f64::from(self.method)).expect("a solver.method");
        p.solver.tolerance = self.tolerance;
        p.solver.max_step = self.max_step_s;
        p
    }
}

/// The value references the co-simulation rows set and read.
struct CosimVariables {
    source: u32,
    omega: u32,
    loads: Vec<u32>,
    method: u32,
    tolerance: u32,
    max_step: u32,
}

/// The stroke through the FMU: set the line, step, read the six loads; returns the last Fx.
fn stroke_through_fmu(s: &Subject, v: &CosimVariables, solver: &SolverSetting, h: f64, stop: f64) -> f64 {
    let f = s.lib.raw();
    let profile = SpeedProfile::trapezoid(&Parameters::default().drive);
    let c = s.instantiate();
    let mut values = [0.0; 6];
    let steps = (stop / h).round() as usize;
    // SAFETY: a live component, arrays of the lengths passed.
    unsafe {
        check(f.fmi2SetInteger(c, &v.source, 1, &0), "fmi2SetInteger drive.source");
        check(f.fmi2SetInteger(c, &v.method, 1, &solver.method), "fmi2SetInteger solver.method");
        check(f.fmi2SetReal(c, &v.tolerance, 1, &solver.tolerance), "fmi2SetReal solver.tolerance");
        check(f.fmi2SetReal(c, &v.max_step, 1, &solver.max_step_s), "fmi2SetReal solver.max_step");
        check(f.fmi2SetupExperiment(c, fmi2False as fmi2Boolean, 0.0, 0.0, fmi2False as fmi2Boolean, 0.0), "fmi2SetupExperiment");
        check(f.fmi2EnterInitializationMode(c), "fmi2EnterInitializationMode");
        check(f.fmi2ExitInitializationMode(c), "fmi2ExitInitializationMode");
        for k in 0..steps {
            let t = k as f64 * h;
            let (speed, slope) = line_at(&profile, t);
            f.fmi2SetReal(c, &v.omega, 1, &speed);
            f.fmi2SetRealInputDerivatives(c, &v.omega, 1, &1, &slope);
            check(f.fmi2DoStep(c, t, h, fmi2True as fmi2Boolean), "fmi2DoStep");
            f.fmi2GetReal(c, v.loads.as_ptr(), v.loads.len(), values.as_mut_ptr());
        }
        f.fmi2Terminate(c);
        f.fmi2FreeInstance(c);
    }
    values[0]
}

/// The same run with the library alone: the same lines, steps and outputs, and with `means` the
/// loads' step means the FMU integrates at every step (without, what they cost shows).
fn stroke_direct(solver: &SolverSetting, h: f64, stop: f64, means: bool) -> f64 {
    let p = solver.parameters();
    let profile = SpeedProfile::trapezoid(&p.drive);
    let line = |t: f64| {
        let (speed_rad_s, slope_rad_s2) = line_at(&profile, t);
        SpeedProfile::External { segment: Segment { start_s: t, end_s: f64::INFINITY, speed_rad_s, slope_rad_s2 } }
    };
    let mut sim = Simulation::new(&p, line(0.0)).expect("the default model builds");
    let fx = channel_index("Fx").expect("a channel Fx");
    let mut last = 0.0;
    let steps = (stop / h).round() as usize;
    for k in 0..steps {
        let t = k as f64 * h;
        sim.set_profile(line(t));
        if means {
            black_box(sim.advance_to_with_impulse(t + h).expect("the stroke integrates"));
        } else {
            sim.advance_to(t + h).expect("the stroke integrates");
        }
        last = sim.outputs().to_array()[fx];
    }
    last
}

/// Rounds of the paired FMU/library measurement: enough for quartiles of the ratio.
const PAIRED_ROUNDS: usize = 21;

/// The FMU over the library alone, measured in pairs: each round times one FMU run and one library
/// run back to back, in alternating order, and the ratio is taken per round. A shared host's load
/// drifts over the seconds a criterion group takes; within a pair it hardly does, so the pairs'
/// median ratio is steadier than the ratio of two medians taken minutes apart. Prints a
/// `cosim-paired:` line (read by scripts/bench_summary.py).
fn paired_ratio(shutter: &Subject, v: &CosimVariables, solver: &SolverSetting, (label, h): (&str, f64), stop: f64) {
    let time = |f: &mut dyn FnMut() -> f64| {
        let started = Instant::now();
        black_box(f());
        started.elapsed().as_secs_f64()
    };
    let (mut ratios, mut fmu_s, mut library_s) = (Vec::new(), Vec::new(), Vec::new());
    for round in 0..PAIRED_ROUNDS {
        let mut through = || stroke_through_fmu(shutter, v, solver, h, stop);
        let mut direct = || stroke_direct(solver, h, stop, true);
        let (a, b) = if round % 2 == 0 {
            let a = time(&mut through);
            (a, time(&mut direct))
        } else {
            let b = time(&mut direct);
            (time(&mut through), b)
        };
        ratios.push(a / b);
        fmu_s.push(a);
        library_s.push(b);
    }
    let quantile = |x: &mut Vec<f64>, q: f64| {
        x.sort_by(f64::total_cmp);
        x[((x.len() - 1) as f64 * q).round() as usize]
    };
    println!(
        "cosim-paired: step={label} solver={} rounds={PAIRED_ROUNDS} ratio_median={:.4} ratio_q1={:.4} ratio_q3={:.4} fmu_s={:.6} library_s={:.6}",
        solver.label,
        quantile(&mut ratios, 0.5),
        quantile(&mut ratios, 0.25),
        quantile(&mut ratios, 0.75),
        quantile(&mut fmu_s, 0.5),
        quantile(&mut library_s, 0.5)
    );
}

fn bench_cosimulation(c: &mut Criterion, shutter: &Subject) {
    let d = &shutter._unpacked.description;
    let stop = d.default_experiment.stop_s.expect("the shutter FMU states its stop time");
    let one = |name: &str| value_references(d, &[name])[0];
    let v = CosimVariables {
        source: one("drive.source"),
        omega: one("omega"),
        loads: value_references(d, &LOADS),
        method: one("solver.method"),
        tolerance: one("solver.tolerance"),
        max_step: one("solver.max_step"),
    };
    // FMI_BENCH_PAIRED=<step>/<solver> (say 0.1ms/automatic) runs the paired rounds of that one
    // configuration only: a profile (perf, callgrind) of one path then takes seconds, not minutes.
    let paired = std::env::var("FMI_BENCH_PAIRED").ok();
    let mut group = c.benchmark_group("cosim");
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    for (label, h) in [("1ms", 1e-3), ("0.1ms", 1e-4)] {
        for solver in &SOLVERS {
            // Both paths compute the same run: the last load agrees as tests/fmu_importer.rs bounds
            // the two (1e-8 of Fx's mN-scale peak; 1e-6 where the automatic method may hand over
            // between its methods at other instants).
            let (through, direct) = (stroke_through_fmu(shutter, &v, solver, h, stop), stroke_direct(solver, h, stop, true));
            let bound = if solver.method == 3 { 1e-6 } else { 1e-8 };
            assert!(
                (through - direct).abs() <= bound * direct.abs().max(1e-3),
                "{}: Fx at the end: FMU {through}, direct {direct}",
                solver.label
            );
            println!("cosim: step={label} solver={} sim_s={stop}", solver.label);
            if paired.as_deref().map_or(true, |only| only == format!("{label}/{}", solver.label)) {
                paired_ratio(shutter, &v, solver, (label, h), stop);
            }
            // The previous default keeps its historical ids (cosim/<step>/fmu), the others are suffixed.
            let suffix = if solver.method == 0 { String::new() } else { format!("_{}", solver.label) };
            group.bench_function(format!("{label}/fmu{suffix}"), |b| b.iter(|| stroke_through_fmu(shutter, &v, solver, h, stop)));
            group.bench_function(format!("{label}/direct{suffix}"), |b| b.iter(|| stroke_direct(solver, black_box(h), stop, true)));
            group.bench_function(format!("{label}/direct_no_means{suffix}"), |b| {
                b.iter(|| stroke_direct(solver, black_box(h), stop, false))
            });
        }
    }
    group.finish();
}

/// Model Exchange's calls (`me/<what>/<path>`), on an instance 3 ms into the stroke's ramp (the
/// balls unevenly loaded, the shaft ringing), as a host's solver makes them:
/// - `derivatives/fmu`: one right-hand side through the FMU, fmi2SetTime + fmi2SetContinuousStates +
///   fmi2GetDerivatives; `derivatives/library`: the same evaluation of the library's ExchangeModel;
/// - `jacobian/directional`: the 11 × 11 Jacobian an implicit solver needs, one
///   fmi2GetDirectionalDerivative per column; `jacobian/differences`: the same by forward
///   differences, 11 evaluations beside the one the solver already has.
fn bench_model_exchange(c: &mut Criterion, shutter: &Subject) {
    use shutter_model::rotor::exchange::{ExchangeDrive, ExchangeModel};
    const STATES: usize = 11;
    let guid = shutter.guid.to_str().expect("a UTF-8 GUID");
    let how = fmi2_host::Instantiation::model_exchange("bench-me", guid);
    let fmu = fmi2_host::Instance::instantiate(shutter.lib, &how).expect("the shutter instantiates for Model Exchange");
    check(fmu.setup_experiment(None, 0.0, None), "fmi2SetupExperiment");
    check(fmu.enter_initialization_mode(), "fmi2EnterInitializationMode");
    check(fmu.exit_initialization_mode(), "fmi2ExitInitializationMode");
    let p = Parameters::default();
    let mut host = fmi2_host::exchange::Integrator::start(&fmu, 0.0, STATES, 1e-5).unwrap_or_else(|e| panic!("{e}"));
    let at = p.drive.start_time + 3e-3;
    host.advance_to(&fmu, at).unwrap_or_else(|e| panic!("{e}"));
    let x = host.states.clone();
    let mut nominals = [0.0; STATES];
    check(fmu.get_nominals_of_continuous_states(&mut nominals), "fmi2GetNominalsOfContinuousStates");
    // The library's model at the same time and state (FMI's order puts the angle first).
    let mut library = ExchangeModel::new(&p, ExchangeDrive::Profile(SpeedProfile::trapezoid(&p.drive))).expect("the default model");
    library.set_time(at);
    library.update_discrete_states();
    let mut state = [0.0; STATES];
    state[10] = x[0];
    state[..10].copy_from_slice(&x[1..]);
    let info = shutter_fmi::shutter::model_info();
    let states = info.continuous_states();
    let derivatives: Vec<u32> =
        states.iter().map(|s| info.variables.iter().find(|v| v.derivative_of == Some(*s)).expect("a derivative").value_reference).collect();

    let mut group = c.benchmark_group("me");
    let mut dx = [0.0; STATES];
    group.bench_function("derivatives/fmu", |b| {
        b.iter(|| {
            fmu.set_time(black_box(at));
            fmu.set_continuous_states(black_box(&x));
            fmu.get_derivatives(&mut dx);
            dx[1]
        })
    });
    group.bench_function("derivatives/library", |b| {
        b.iter(|| {
            library.set_time(black_box(at));
            library.set_state(black_box(&state)).expect("finite");
            library.derivatives()[0]
        })
    });
    let mut column = [0.0; STATES];
    group.bench_function("jacobian/directional", |b| {
        b.iter(|| {
            fmu.set_continuous_states(black_box(&x));
            let mut sum = 0.0;
            for known in &states {
                // SAFETY: a live Model Exchange component; arrays of the lengths passed.
                let status = unsafe {
                    fmu.lib().raw().fmi2GetDirectionalDerivative(
                        fmu.component(),
                        derivatives.as_ptr(),
                        STATES,
                        known,
                        1,
                        &1.0,
                        column.as_mut_ptr(),
                    )
                };
                assert_eq!(status, OK);
                sum += column[0];
            }
            sum
        })
    });
    group.bench_function("jacobian/differences", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            let mut shifted = x.clone();
            for j in 0..STATES {
                shifted[j] = x[j] + 1e-7 * nominals[j];
                fmu.set_continuous_states(&shifted);
                fmu.get_derivatives(&mut column);
                shifted[j] = x[j];
                sum += column[0];
            }
            sum
        })
    });
    group.finish();
}

fn main() {
    let out = tempfile::tempdir().expect("a temporary folder");
    let mut subjects = project_subjects(out.path());
    subjects.extend(reference_subjects());
    let mut c = Criterion::default().configure_from_args();
    for s in &subjects {
        bench_calls(&mut c, s);
    }
    bench_cosimulation(&mut c, &subjects[0]);
    bench_model_exchange(&mut c, &subjects[0]);
    c.final_summary();
    // perf resolves the FMU's symbols from the mapped file after the run: keep it when asked.
    if std::env::var_os("FMI_BENCH_KEEP").is_some() {
        let kept: Vec<String> = subjects.iter().map(|s| s._unpacked.folder().display().to_string()).collect();
        eprintln!("FMI_BENCH_KEEP: the unpacked FMUs stay in {}", kept.join(", "));
        std::mem::forget(subjects);
        std::mem::forget(out);
    }
}
