//! Parameter-study throughput and accuracy (`cargo bench --bench sweep`, or `scripts/bench.sh sweep`).
//!
//! The study is studies/tolerances.toml (1000 Latin-hypercube chain samples). Measured in one run:
//!
//! 1. the baseline: the chain as `shutter-fmu chain` computes it (10 µs coupling), one sample at a
//!    time on one thread, over every 50th sample of the plan;
//! 2. the sweep's chain (its coupling step, 0.25 ms by default) on the same samples and thread: the
//!    speed ratio, and each figure's largest relative difference from the baseline;
//! 3. the whole study through `run_plan` on all cores, wall time (the goal: ≤ 20 s on two cores),
//!    as the median of `SWEEP_BENCH_REPEATS` runs (default 3), and as a ratio to the baseline's time
//!    for 1000 samples.
//!
//! A wall-time benchmark of a whole study, not criterion's: one iteration is seconds long.

use shutter_fmu::study::{run_plan, run_sample, Plan, RunOptions, Study};
use shutter_model::pointing::chain;
use std::time::Instant;

const FINE_STEP_S: f64 = 1e-5;

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

fn main() {
    // cargo bench passes --bench; a filter argument is not used by this benchmark.
    let spec = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/tolerances.toml");
    let study = Study::from_file(&spec).expect("studies/tolerances.toml is a valid study");
    let plan = Plan::draw(&study).expect("its plan draws");
    let stop = study.duration_s.expect("a chain study has a stop time");
    let subset: Vec<usize> = (0..plan.len()).step_by(50).collect();

    // 1 and 2: the same samples, fine and at the sweep's step, one thread.
    let (mut fine_s, mut sweep_s) = (0.0, 0.0);
    let names = ["peak |F|", "peak |M|", "jitter x", "jitter y", "R_EE80", "ellipticity"];
    let mut worst = [0.0_f64; 6];
    for &id in &subset {
        let p = plan.parameters(&study, id).unwrap();
        let t = Instant::now();
        let f = chain::figures(&p, &study.pointing, stop, FINE_STEP_S).unwrap();
        fine_s += t.elapsed().as_secs_f64();
        let fine = [f.peak_force_n, f.peak_moment_n_m, f.rms_arcsec[0], f.rms_arcsec[1], f.ree80_arcsec, f.ellipticity];
        let t = Instant::now();
        let run = run_sample(&study, &plan, id);
        sweep_s += t.elapsed().as_secs_f64();
        for k in 0..6 {
            worst[k] = worst[k].max((run.figures[k] / fine[k] - 1.0).abs());
        }
    }
    let n = subset.len() as f64;
    println!("sweep benchmark: {} ({} samples, run = chain, stop {stop} s)", spec.display(), plan.len());
    println!("per sample, one thread, over {} samples of the plan:", subset.len());
    println!("  baseline chain, coupling {FINE_STEP_S:e} s: {:.1} ms", 1e3 * fine_s / n);
    println!("  sweep chain, coupling {:e} s:      {:.2} ms ({:.1}× faster)", study.step_s, 1e3 * sweep_s / n, fine_s / sweep_s);
    println!("  largest relative difference from the baseline:");
    for (name, w) in names.iter().zip(worst) {
        println!("    {name:<12} {w:.2e}");
    }

    // 3: the whole study on every core.
    let jobs = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let repeats: usize = std::env::var("SWEEP_BENCH_REPEATS").ok().and_then(|s| s.parse().ok()).unwrap_or(3);
    let mut walls = Vec::new();
    for _ in 0..repeats.max(1) {
        let dir = tempfile::tempdir().unwrap();
        let options = RunOptions { jobs, progress: Box::new(|_, _| {}) };
        let t = Instant::now();
        let runs = run_plan(dir.path(), &study, &plan, Vec::new(), &options).unwrap();
        walls.push(t.elapsed().as_secs_f64());
        assert_eq!(runs.len(), plan.len());
    }
    let wall = median(walls);
    let baseline_total = fine_s / n * plan.len() as f64;
    println!(
        "whole study, {jobs} threads: {wall:.2} s for {} samples ({:.0} samples/s; median of {repeats}); \
         the baseline chain one sample at a time: {baseline_total:.0} s ({:.0}×)",
        plan.len(),
        plan.len() as f64 / wall,
        baseline_total / wall
    );
}
