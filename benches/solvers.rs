//! Solver benchmark: one simulated second at a constant 0.75 rad/s with the default parameters, for
//! the adaptive Dormand–Prince solver and fixed-step RK4, plus one right-hand-side evaluation.
//!
//! Before criterion's timing, an accuracy pass prints for every configuration the largest plate-force
//! error against a fine RK4 reference (h = 1e-5 s) on the common 1 ms output grid, relative to the
//! imbalance amplitude F_b = m_p r ω², with a quick wall-time measurement, the real-time factor
//! (simulated s per wall s) and both figures as ratios against the RK4 h = 1e-4 s run measured in the
//! same process. Lines starting with `accuracy:` are machine-readable (scripts/bench.sh reads them).
//!
//! Run: `cargo bench --bench solvers` (or `scripts/bench.sh` for a summary table). Criterion's own
//! figures follow the accuracy pass; their "thrpt" line is the real-time factor (1 element = 1
//! simulated second).

use criterion::{black_box, BenchmarkId, Criterion, Throughput};
use shutter_model::numerics::solver::{OdeSystem, SolverStats};
use shutter_model::rotor::drive::SpeedProfile;
use shutter_model::rotor::dynamics::{ShutterModel, STATE_LEN};
use shutter_model::rotor::parameters::SolverMethod;
use shutter_model::{Parameters, Simulation, TimeSeries};
use std::time::{Duration, Instant};

/// Constant shaft speed of the benchmark [rad/s].
const SPEED: f64 = 0.75;
/// Simulated time per run [s].
const DURATION: f64 = 1.0;
/// Output grid on which runs are compared [s].
const SAMPLE: f64 = 1e-3;
/// Step of the RK4 reference run [s].
const REFERENCE_STEP: f64 = 1e-5;

/// One solver configuration of the benchmark.
#[derive(Clone, Copy)]
struct Config {
    /// Criterion id and the name in the summary.
    id: &'static str,
    method: SolverMethod,
    tolerance: f64,
    max_step: f64,
}

/// The configurations; the last one is the baseline the ratios refer to.
const CONFIGS: [Config; 4] = [
    Config { id: "adaptive_tol1e-8", method: SolverMethod::Adaptive, tolerance: 1e-8, max_step: 1e-3 },
    Config { id: "adaptive_tol1e-9", method: SolverMethod::Adaptive, tolerance: 1e-9, max_step: 1e-3 },
    Config { id: "rk4_h2e-4", method: SolverMethod::Rk4, tolerance: 1e-8, max_step: 2e-4 },
    Config { id: "rk4_h1e-4", method: SolverMethod::Rk4, tolerance: 1e-8, max_step: 1e-4 },
];
const BASELINE: usize = 3;

fn parameters(method: SolverMethod, tolerance: f64, max_step: f64) -> Parameters {
    let mut p = Parameters::default();
    p.solver.method = method;
    p.solver.tolerance = tolerance;
    p.solver.max_step = max_step;
    p
}

impl Config {
    fn parameters(&self) -> Parameters {
        parameters(self.method, self.tolerance, self.max_step)
    }
}

/// One simulated second from the start state, sampled every millisecond (what is timed).
fn simulate(p: &Parameters) -> (TimeSeries, SolverStats) {
    let mut sim = Simulation::new(p, SpeedProfile::Constant { speed_rad_s: SPEED }).expect("default model");
    let series = sim.run_sampled(DURATION, SAMPLE).expect("the benchmark run integrates");
    (series, sim.stats())
}

/// Largest plate-force difference (any of Fx, Fy, Fz) over the common grid [N].
fn max_force_error(run: &TimeSeries, reference: &TimeSeries) -> f64 {
    assert_eq!(run.samples.len(), reference.samples.len(), "runs on the same output grid");
    let mut worst: f64 = 0.0;
    for (a, b) in run.samples.iter().zip(&reference.samples) {
        for i in 0..3 {
            worst = worst.max((a.force_n[i] - b.force_n[i]).abs());
        }
    }
    worst
}

/// Median and minimum wall time of repeated runs, spending about `budget` (at least 5 runs).
fn quick_timing(p: &Parameters, budget: Duration) -> (f64, f64) {
    let mut times = Vec::new();
    let start = Instant::now();
    while times.len() < 5 || (start.elapsed() < budget && times.len() < 1000) {
        let t = Instant::now();
        black_box(simulate(black_box(p)));
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(|a, b| a.total_cmp(b));
    (times[times.len() / 2], times[0])
}

struct Row {
    config: Config,
    stats: SolverStats,
    error_rel: f64,
    wall_median_s: f64,
    wall_min_s: f64,
}

/// The accuracy pass, printed once before criterion's timing.
fn accuracy_pass() {
    let defaults = Parameters::default();
    let imbalance = defaults.blade.mass * defaults.blade.radius * SPEED * SPEED;
    println!("== shutter_fmu solver benchmark: {DURATION} s simulated at a constant {SPEED} rad/s, default parameters ==");
    println!(
        "accuracy: max plate-force error vs RK4 h = {REFERENCE_STEP:e} s on a {SAMPLE:e} s grid, relative to \
         F_b = m_p r w^2 = {:.4} mN",
        imbalance * 1e3
    );
    let reference_params = parameters(SolverMethod::Rk4, 1e-8, REFERENCE_STEP);
    let t = Instant::now();
    let (reference, _) = simulate(&reference_params);
    let reference_wall = t.elapsed().as_secs_f64();
    // The reference's own error, from a run at half its step.
    let (half, _) = simulate(&parameters(SolverMethod::Rk4, 1e-8, REFERENCE_STEP / 2.0));
    println!(
        "reference: RK4 h = {REFERENCE_STEP:e} s took {:.1} ms; it differs from RK4 h = {:e} s by {:.2e} F_b",
        reference_wall * 1e3,
        REFERENCE_STEP / 2.0,
        max_force_error(&reference, &half) / imbalance
    );
    let rows: Vec<Row> = CONFIGS
        .iter()
        .map(|c| {
            let p = c.parameters();
            let (series, stats) = simulate(&p);
            let error_rel = max_force_error(&series, &reference) / imbalance;
            let (wall_median_s, wall_min_s) = quick_timing(&p, Duration::from_millis(700));
            Row { config: *c, stats, error_rel, wall_median_s, wall_min_s }
        })
        .collect();
    let base = &rows[BASELINE];
    println!(
        "{:<18} {:>6} {:>7} {:>11} {:>10} {:>8} {:>9} {:>10} {:>10}",
        "configuration", "steps", "evals", "wall/sim-s", "(min)", "RTF", "ns/eval", "err/F_b", "speed-up"
    );
    for r in &rows {
        println!(
            "{:<18} {:>6} {:>7} {:>9.3}ms {:>8.3}ms {:>7.0}x {:>9.1} {:>10.2e} {:>9.2}x",
            r.config.id,
            r.stats.steps,
            r.stats.evaluations,
            r.wall_median_s * 1e3,
            r.wall_min_s * 1e3,
            DURATION / r.wall_median_s,
            r.wall_median_s * 1e9 / r.stats.evaluations as f64,
            r.error_rel,
            base.wall_median_s / r.wall_median_s,
        );
    }
    for r in &rows {
        // Machine-readable: id, error / F_b, quick median wall per simulated second [s], steps, evaluations.
        println!(
            "accuracy: {} err_rel={:.6e} quick_wall_s={:.6e} steps={} evals={}",
            r.config.id, r.error_rel, r.wall_median_s, r.stats.steps, r.stats.evaluations
        );
    }
    println!("(speed-up = wall time of {} / wall time; RTF = simulated s per wall s, from the median)", base.config.id);
    for r in rows.iter().filter(|r| r.config.method == SolverMethod::Adaptive) {
        let verdict = if r.error_rel <= base.error_rel { "at equal or better accuracy" } else { "but LESS accurate" };
        println!(
            "{} is {:.2}x faster than {} {} ({:.2e} vs {:.2e} F_b: {:.0}x smaller error); goal >= 300x real time \
             at err <= 1e-4 F_b: {}",
            r.config.id,
            base.wall_median_s / r.wall_median_s,
            base.config.id,
            verdict,
            r.error_rel,
            base.error_rel,
            base.error_rel / r.error_rel,
            if DURATION / r.wall_median_s >= 300.0 && r.error_rel <= 1e-4 { "met" } else { "NOT met" },
        );
    }
    println!();
}

fn bench_simulations(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulate_1s");
    // One iteration = one simulated second, so criterion's throughput is the real-time factor.
    group.throughput(Throughput::Elements(1));
    for config in CONFIGS {
        let p = config.parameters();
        group.bench_with_input(BenchmarkId::from_parameter(config.id), &p, |b, p| b.iter(|| simulate(black_box(p))));
    }
    group.finish();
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
    group.finish();
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    // Criterion's --list (and `cargo test --benches`' probing) should not pay for the accuracy pass.
    if !args.iter().any(|a| a == "--list") {
        accuracy_pass();
    }
    // About 5 s per benchmark, 25 s in all (command-line options such as --sample-size override).
    let mut c = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .configure_from_args();
    bench_simulations(&mut c);
    bench_derivative(&mut c);
    c.final_summary();
}
