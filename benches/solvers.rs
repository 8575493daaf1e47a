//! Solver benchmark: the integrators on the runs this project makes, each against a fine reference.
//!
//! Scenarios (default parameters):
//! - `constant_10s`: 10 s at a constant 0.75 rad/s from rest (start transient, then steady state);
//! - `stroke`: the default trapezoid stroke (start, ramp, hold, stop) and 0.3 s of ring-down, 2.42 s
//!   (the FMU's DefaultExperiment);
//! - `waterfall_8`: `waterfall::compute` over the paper's eight speeds with its defaults (1 s settle
//!   and a 40 s record sampled at 4096 Hz per speed, 328 simulated s, spectra included);
//! - `cosim_1ms`: the stroke as a co-simulation master runs the FMU: the nominal-speed line set
//!   from the trapezoid at every 1 ms communication point, one `advance_to` per step (the same
//!   computation as the FMU's fmi2DoStep, which `benches/fmi_calls.rs` times through the FMU).
//!
//! Before criterion's timing, an accuracy pass runs every (scenario, configuration) once on a 1 ms
//! output grid against Dormand–Prince at tolerance 1e-12 (whose own error is printed against 1e-13)
//! and prints the largest plate-force error relative to the imbalance force m_p r ω² (constant
//! speed; the largest over the speeds for the waterfall) or to the peak plate force (strokes), with
//! steps, evaluations, a quick wall time per simulated second, the real-time factor, and the speed
//! ratio against the previous default (adaptive, tolerance 1e-9, max step 1 ms) in the same run. Lines starting with
//! `accuracy:` are machine-readable (scripts/bench.sh reads them).
//!
//! Run: `scripts/bench.sh` for a summary table, or `cargo bench --bench solvers`. Criterion's ids
//! are `<scenario>/<configuration>`; its "thrpt" is the real-time factor (1 element = 1 simulated s).

use criterion::{black_box, BenchmarkId, Criterion, Throughput};
use shutter_model::analysis::waterfall::{self, WaterfallSettings, PAPER_SPEEDS_RAD_S};
use shutter_model::numerics::linear::Jacobian;
use shutter_model::numerics::rosenbrock::StiffSystem;
use shutter_model::numerics::solver::{OdeSystem, SolverStats};
use shutter_model::rotor::drive::{Segment, SpeedProfile};
use shutter_model::rotor::dynamics::{ShutterModel, STATE_LEN};
use shutter_model::rotor::parameters::SolverMethod;
use shutter_model::{Parameters, Simulation, TimeSeries};
use std::time::{Duration, Instant};

type ShutterJacobian = <ShutterModel as StiffSystem<STATE_LEN>>::Jacobian;

/// The operating speed of the constant-speed scenario [rad/s].
const SPEED: f64 = 0.75;
/// Output grid on which runs are compared [s].
const GRID: f64 = 1e-3;
/// Communication step of the co-simulation scenario [s].
const COMMUNICATION_STEP: f64 = 1e-3;

/// One solver configuration.
#[derive(Clone)]
struct Config {
    id: String,
    method: SolverMethod,
    tolerance: f64,
    max_step: f64,
}

/// The previous default (Dormand–Prince alone), the baseline of the ratios.
const BASELINE_ID: &str = "adaptive_tol1e-9_h1e-3";

/// The configurations compared: (method, tolerance, max_step).
const CONFIGS: [(SolverMethod, f64, f64); 7] = [
    // The default: Dormand–Prince while the bearing modes ring, RODAS4 where it steps longer.
    (SolverMethod::Automatic, 1e-9, 1e-1),
    (SolverMethod::Adaptive, 1e-9, 1e-3),
    // Dormand–Prince is held at its stability limit: a looser tolerance buys almost nothing.
    (SolverMethod::Adaptive, 1e-6, 1e-3),
    // Rosenbrock: within 1e-4 of the peak load on a stroke; within 1e-4 of m_p r ω² at constant
    // speed; and as accurate as today's default on the stroke.
    (SolverMethod::Rosenbrock, 1e-5, 1e-1),
    (SolverMethod::Rosenbrock, 1e-7, 1e-1),
    (SolverMethod::Rosenbrock, 1e-9, 1e-1),
    // RK4 within its stability limit on the radial modes (2.2 kHz, ζ ≈ 0.66: about 1.9e-4 s).
    (SolverMethod::Rk4, 1e-9, 1.5e-4),
];

impl Config {
    fn new(method: SolverMethod, tolerance: f64, max_step: f64) -> Self {
        let name = match method {
            SolverMethod::Adaptive => "adaptive",
            SolverMethod::Rk4 => "rk4",
            SolverMethod::Rosenbrock => "rosenbrock",
            SolverMethod::Automatic => "automatic",
        };
        let id =
            if method == SolverMethod::Rk4 { format!("{name}_h{max_step:e}") } else { format!("{name}_tol{tolerance:e}_h{max_step:e}") };
        Self { id, method, tolerance, max_step }
    }

    /// "method:tolerance:max_step", e.g. rosenbrock:1e-6:0.01.
    fn parse(text: &str) -> Option<Self> {
        let mut parts = text.split(':');
        let method = match parts.next()? {
            "adaptive" => SolverMethod::Adaptive,
            "rk4" => SolverMethod::Rk4,
            "rosenbrock" => SolverMethod::Rosenbrock,
            "automatic" => SolverMethod::Automatic,
            _ => return None,
        };
        let tolerance = parts.next()?.parse().ok()?;
        let max_step = parts.next()?.parse().ok()?;
        Some(Self::new(method, tolerance, max_step))
    }

    fn parameters(&self) -> Parameters {
        let mut p = Parameters::default();
        p.solver.method = self.method;
        p.solver.tolerance = self.tolerance;
        p.solver.max_step = self.max_step;
        p
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Scenario {
    Constant10s,
    Stroke,
    Waterfall8,
    Cosim1ms,
}

const SCENARIOS: [Scenario; 4] = [Scenario::Constant10s, Scenario::Stroke, Scenario::Waterfall8, Scenario::Cosim1ms];

/// Simulated seconds of a waterfall run per speed.
fn waterfall_run_s() -> f64 {
    let s = WaterfallSettings::default();
    s.settle_s + s.record_s
}

impl Scenario {
    fn id(self) -> &'static str {
        match self {
            Scenario::Constant10s => "constant_10s",
            Scenario::Stroke => "stroke",
            Scenario::Waterfall8 => "waterfall_8",
            Scenario::Cosim1ms => "cosim_1ms",
        }
    }

    fn simulated_s(self) -> f64 {
        match self {
            Scenario::Constant10s => 10.0,
            Scenario::Stroke | Scenario::Cosim1ms => stroke_end_s(),
            Scenario::Waterfall8 => PAPER_SPEEDS_RAD_S.len() as f64 * waterfall_run_s(),
        }
    }

    /// What is timed: the scenario's whole run, its outputs where a user gets them.
    fn run(self, p: &Parameters) -> SolverStats {
        match self {
            Scenario::Constant10s => constant(p, SPEED, 10.0, GRID).1,
            Scenario::Stroke => stroke(p, GRID).1,
            Scenario::Cosim1ms => cosim(p).1,
            Scenario::Waterfall8 => {
                let w = waterfall::compute(p, &PAPER_SPEEDS_RAD_S, &WaterfallSettings::default(), &|| {}).expect("the waterfall runs");
                black_box(w);
                SolverStats::default()
            }
        }
    }

    /// The runs compared with the reference, each on the 1 ms grid with the force that scales its
    /// error, and the work they took.
    fn compared(self, p: &Parameters) -> (Vec<(TimeSeries, f64)>, SolverStats) {
        let imbalance = |w: f64| p.blade.mass * p.blade.radius * w * w;
        match self {
            Scenario::Constant10s => {
                let (series, stats) = constant(p, SPEED, 10.0, GRID);
                (vec![(series, imbalance(SPEED))], stats)
            }
            Scenario::Stroke | Scenario::Cosim1ms => {
                let (series, stats) = if self == Scenario::Stroke { stroke(p, GRID) } else { cosim(p) };
                (vec![(series, 0.0)], stats)
            }
            Scenario::Waterfall8 => {
                let mut total = SolverStats::default();
                let runs = PAPER_SPEEDS_RAD_S
                    .iter()
                    .map(|&w| {
                        let (series, stats) = constant(p, w, waterfall_run_s(), GRID);
                        total.steps += stats.steps;
                        total.rejected += stats.rejected;
                        total.evaluations += stats.evaluations;
                        total.jacobians += stats.jacobians;
                        (series, imbalance(w))
                    })
                    .collect();
                (runs, total)
            }
        }
    }
}

/// The end of the stroke and 0.3 s of ring-down: the FMU's DefaultExperiment stop time.
fn stroke_end_s() -> f64 {
    SpeedProfile::trapezoid(&Parameters::default().drive).end_time().expect("a stroke ends") + 0.3
}

fn constant(p: &Parameters, speed: f64, duration: f64, grid: f64) -> (TimeSeries, SolverStats) {
    let mut sim = Simulation::new(p, SpeedProfile::Constant { speed_rad_s: speed }).expect("default model");
    let series = sim.run_sampled(duration, grid).expect("the constant-speed run integrates");
    (series, sim.stats())
}

fn stroke(p: &Parameters, grid: f64) -> (TimeSeries, SolverStats) {
    let mut sim = Simulation::new(p, SpeedProfile::trapezoid(&p.drive)).expect("default model");
    let series = sim.run_sampled(stroke_end_s(), grid).expect("the stroke integrates");
    (series, sim.stats())
}

/// The stroke stepped as a master steps the FMU: a new line every communication point, the
/// outputs read after each step.
fn cosim(p: &Parameters) -> (TimeSeries, SolverStats) {
    let trapezoid = SpeedProfile::trapezoid(&p.drive);
    let line = |t: f64| {
        let (speed_rad_s, slope_rad_s2) = trapezoid.nominal(t);
        SpeedProfile::External { segment: Segment { start_s: t, end_s: f64::INFINITY, speed_rad_s, slope_rad_s2 } }
    };
    let mut sim = Simulation::new(p, line(0.0)).expect("default model");
    let steps = (stroke_end_s() / COMMUNICATION_STEP).round() as usize;
    let mut series = TimeSeries::default();
    series.time_s.push(0.0);
    series.samples.push(sim.outputs());
    for k in 0..steps {
        let t = k as f64 * COMMUNICATION_STEP;
        sim.set_profile(line(t));
        sim.advance_to(t + COMMUNICATION_STEP).expect("the co-simulated stroke integrates");
        series.time_s.push(sim.time_s());
        series.samples.push(sim.outputs());
    }
    (series, sim.stats())
}

/// Largest plate-force difference (any of Fx, Fy, Fz) over the common grid [N], and the largest
/// plate force of the reference [N].
fn force_error(run: &TimeSeries, reference: &TimeSeries) -> (f64, f64) {
    assert_eq!(run.samples.len(), reference.samples.len(), "runs on the same output grid");
    let (mut worst, mut peak) = (0.0f64, 0.0f64);
    for (a, b) in run.samples.iter().zip(&reference.samples) {
        for i in 0..3 {
            worst = worst.max((a.force_n[i] - b.force_n[i]).abs());
            peak = peak.max(b.force_n[i].abs());
        }
    }
    (worst, peak)
}

/// The largest error over the runs, each relative to its scale (the peak force where none is given).
fn relative_error(runs: &[(TimeSeries, f64)], references: &[(TimeSeries, f64)]) -> f64 {
    runs.iter()
        .zip(references)
        .map(|((run, scale), (reference, _))| {
            let (error, peak) = force_error(run, reference);
            error / if *scale > 0.0 { *scale } else { peak }
        })
        .fold(0.0, f64::max)
}

/// Median wall time of repeated runs, spending about `budget` (at least 3 runs).
fn quick_timing(scenario: Scenario, p: &Parameters, budget: Duration) -> f64 {
    let mut times = Vec::new();
    let start = Instant::now();
    while times.len() < 3 || (start.elapsed() < budget && times.len() < 1000) {
        let t = Instant::now();
        black_box(scenario.run(black_box(p)));
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(|a, b| a.total_cmp(b));
    times[times.len() / 2]
}

struct Row {
    config: Config,
    stats: SolverStats,
    error: f64,
    wall_s: f64,
}

/// The scenarios to run: all, or those named in SOLVER_BENCH_SCENARIOS=id,id,...
fn scenarios() -> Vec<Scenario> {
    match std::env::var("SOLVER_BENCH_SCENARIOS") {
        Ok(list) => SCENARIOS.iter().copied().filter(|s| list.split(',').any(|id| id == s.id())).collect(),
        Err(_) => SCENARIOS.to_vec(),
    }
}

fn accuracy_pass(configs: &[Config]) {
    println!("== shutter_fmu solver benchmark: default parameters; errors vs Dormand-Prince at tolerance 1e-12 on a 1 ms grid ==");
    for scenario in scenarios() {
        let simulated = scenario.simulated_s();
        let (reference, _) = scenario.compared(&Config::new(SolverMethod::Adaptive, 1e-12, 1e-3).parameters());
        let (check, _) = scenario.compared(&Config::new(SolverMethod::Adaptive, 1e-13, 1e-3).parameters());
        let scale_name = match scenario {
            Scenario::Constant10s => "F_b = m_p r w^2",
            Scenario::Waterfall8 => "F_b at each speed (largest)",
            _ => "the peak plate force",
        };
        println!("scenario: {} sim_s={simulated}", scenario.id());
        println!(
            "-- {} ({simulated:.2} simulated s); error relative to {scale_name}; the reference differs from tolerance 1e-13 by {:.1e}",
            scenario.id(),
            relative_error(&reference, &check)
        );
        let rows: Vec<Row> = configs
            .iter()
            .map(|c| {
                let p = c.parameters();
                let (runs, stats) = scenario.compared(&p);
                let error = relative_error(&runs, &reference);
                let wall_s = quick_timing(scenario, &p, Duration::from_millis(1500));
                Row { config: c.clone(), stats, error, wall_s }
            })
            .collect();
        let base = rows.iter().find(|r| r.config.id == BASELINE_ID).map(|r| r.wall_s).unwrap_or(f64::NAN);
        println!(
            "{:<28} {:>8} {:>8} {:>6} {:>12} {:>8} {:>10} {:>10}",
            "configuration", "steps", "evals", "jacs", "wall/sim-s", "RTF", "error", "vs previous"
        );
        for r in &rows {
            let per_s = r.wall_s / simulated;
            println!(
                "{:<28} {:>8} {:>8} {:>6} {:>10.3}ms {:>7.0}x {:>10.2e} {:>9.2}x",
                r.config.id,
                r.stats.steps,
                r.stats.evaluations,
                r.stats.jacobians,
                per_s * 1e3,
                1.0 / per_s,
                r.error,
                base / r.wall_s
            );
        }
        for r in &rows {
            println!(
                "accuracy: {} {} err_rel={:.6e} quick_wall_per_sim_s={:.6e} steps={} evals={} jacobians={}",
                scenario.id(),
                r.config.id,
                r.error,
                r.wall_s / simulated,
                r.stats.steps,
                r.stats.evaluations,
                r.stats.jacobians
            );
        }
    }
    println!("(vs default = wall time of {BASELINE_ID} / wall time, from quick medians; RTF = simulated s per wall s)");
    println!();
}

fn bench_scenarios(c: &mut Criterion, configs: &[Config]) {
    for scenario in scenarios() {
        let mut group = c.benchmark_group(scenario.id());
        // One element per simulated second: criterion's throughput is the real-time factor.
        group.throughput(Throughput::Elements(scenario.simulated_s().round().max(1.0) as u64));
        if scenario == Scenario::Waterfall8 {
            group.sample_size(10);
        }
        for config in configs {
            let p = config.parameters();
            group.bench_with_input(BenchmarkId::from_parameter(&config.id), &p, |b, p| b.iter(|| scenario.run(black_box(p))));
        }
        group.finish();
    }
}

fn bench_derivative(c: &mut Criterion) {
    let p = Parameters::default();
    let profile = SpeedProfile::Constant { speed_rad_s: SPEED };
    // A representative state: half a second into the run (imbalance loaded, modes ringing down).
    let mut sim = Simulation::new(&p, profile.clone()).expect("default model");
    sim.advance_to(0.5).expect("integrates");
    let (t, y) = (sim.time_s(), *sim.state());
    let mut model = ShutterModel::new(&p).expect("default model");
    model.set_segment(profile.segment_after(t));
    let mut group = c.benchmark_group("derivative");
    group.bench_function("single", |b| {
        let mut dydt = [0.0; STATE_LEN];
        b.iter(|| {
            model.derivative(black_box(t), black_box(&y), &mut dydt);
            black_box(dydt)
        })
    });
    group.bench_function("linearize", |b| {
        let mut dydt = [0.0; STATE_LEN];
        let mut dfdt = [0.0; STATE_LEN];
        let mut jacobian = <<ShutterModel as StiffSystem<STATE_LEN>>::Jacobian as Jacobian<STATE_LEN>>::zero();
        b.iter(|| {
            model.linearize(black_box(t), black_box(&y), &mut dydt, &mut dfdt, &mut jacobian);
            black_box(&jacobian);
        })
    });
    // The linear algebra of one Rosenbrock step at a 0.1 ms step: one factorisation, six solves.
    let mut dydt = [0.0; STATE_LEN];
    let mut dfdt = [0.0; STATE_LEN];
    let mut jacobian = <<ShutterModel as StiffSystem<STATE_LEN>>::Jacobian as Jacobian<STATE_LEN>>::zero();
    model.linearize(t, &y, &mut dydt, &mut dfdt, &mut jacobian);
    let c_shift = 1.0 / (0.25 * 1e-4);
    group.bench_function("factor", |b| b.iter(|| black_box(Jacobian::<STATE_LEN>::factor(black_box(&jacobian), black_box(c_shift)))));
    let factors = Jacobian::<STATE_LEN>::factor(&jacobian, c_shift).expect("regular");
    let mut reduced = -jacobian.a_v * c_shift - jacobian.a_x;
    for i in 0..5 {
        reduced[(i, i)] += c_shift * c_shift;
    }
    group.bench_function("inverse5_nalgebra", |b| b.iter(|| black_box(black_box(reduced).try_inverse())));
    group.bench_function("lu5_nalgebra", |b| b.iter(|| black_box(black_box(reduced).lu())));
    group.bench_function("solve", |b| {
        let mut x = dydt;
        b.iter(|| {
            <ShutterJacobian as Jacobian<STATE_LEN>>::solve(black_box(&factors), &mut x);
            black_box(&x);
        })
    });
    group.finish();
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    // SOLVER_BENCH_CONFIGS=method:tolerance:max_step,... replaces the configurations (the baseline
    // always runs first).
    let configs: Vec<Config> = match std::env::var("SOLVER_BENCH_CONFIGS") {
        Ok(list) => {
            let mut configs = vec![Config::new(SolverMethod::Adaptive, 1e-9, 1e-3)];
            for item in list.split(',') {
                configs
                    .push(Config::parse(item).unwrap_or_else(|| panic!("SOLVER_BENCH_CONFIGS: {item:?} is not method:tolerance:max_step")));
            }
            configs
        }
        Err(_) => CONFIGS.iter().map(|&(m, tol, h)| Config::new(m, tol, h)).collect(),
    };
    // Criterion's --list (and `cargo test --benches`' probing) should not pay for the accuracy pass;
    // SOLVER_BENCH_TIMING_ONLY=1 skips it too (for perf record).
    if !args.iter().any(|a| a == "--list") && std::env::var_os("SOLVER_BENCH_TIMING_ONLY").is_none() {
        accuracy_pass(&configs);
    }
    if std::env::var_os("SOLVER_BENCH_ACCURACY_ONLY").is_some() {
        return;
    }
    let mut c = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .configure_from_args();
    bench_scenarios(&mut c, &configs);
    bench_derivative(&mut c);
    c.final_summary();
}
