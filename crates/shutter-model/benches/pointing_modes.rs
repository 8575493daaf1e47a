//! TelescopePointing's cost against its number of modes (`cargo bench -p shutter-model --bench
//! pointing_modes`, or `scripts/bench.sh pointing`). Measured in one run, each the median of
//! `POINTING_BENCH_REPEATS` (default 5) timings (`POINTING_BENCH_MODES=1000` runs one count alone, for
//! a profile):
//!
//! 1. the pointing model alone, stepped at 1 ms through a 2.42 s exposure with loads linear over each
//!    step (what the FMU's fmi2DoStep does), N = 4, 100, 1,000 modes;
//! 2. the whole chain in-process (the shutter's default stroke and the pointing model coupled at
//!    1 ms, `chain::figures`), the same N;
//!
//! each as time per simulated second, real-time factor, and ratio to N = 4 of the same run. The
//! structures are synthetic: frequencies log-uniform from 2 Hz to 3 kHz (the band a telescope model
//! truncated above the shutter's 2.2 kHz mode keeps), damping 0.01, shapes and LOS gains seeded.
//!
//! A wall-time benchmark with its own table, not criterion's: the figures asked for are ratios of
//! whole runs.

use shutter_model::pointing::chain;
use shutter_model::pointing::{PointingMode, PointingModel, PointingParameters};
use shutter_model::Parameters;
use std::time::Instant;

const STEP_S: f64 = 1e-3;
const COUNTS: [usize; 3] = [4, 100, 1000];

/// A small deterministic generator (SplitMix64): the benchmark needs no statistics, only the same
/// structure every run.
struct Seeded(u64);

impl Seeded {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

fn structure(n: usize) -> PointingParameters {
    let mut rng = Seeded(n as u64);
    let modes = (0..n)
        .map(|k| {
            let f = 2.0 * (1500.0_f64).powf(k as f64 / (n - 1) as f64);
            let w2 = (2.0 * std::f64::consts::PI * f).powi(2);
            PointingMode {
                frequency_hz: f,
                damping_ratio: 0.01,
                input_gain: std::array::from_fn(|_| rng.next() * 0.1),
                los_gain: [rng.next() * w2 * 1e-6, rng.next() * w2 * 1e-6],
            }
        })
        .collect();
    PointingParameters { modes, ..PointingParameters::default() }
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

fn main() {
    let repeats: usize = std::env::var("POINTING_BENCH_REPEATS").ok().and_then(|v| v.parse().ok()).unwrap_or(5);
    let shutter = Parameters::default();
    let exposure = PointingParameters::default();
    let stop = exposure.exposure_start_s + exposure.exposure_duration_s;
    let steps = (stop / STEP_S).round() as usize;
    println!("TelescopePointing against its modes: {stop} s at a {STEP_S:e} s step, median of {repeats}");
    println!(
        "{:>6} | {:>14} {:>10} {:>8} | {:>14} {:>10} {:>8}",
        "modes", "pointing s/s", "× real", "÷ N=4", "chain s/s", "× real", "÷ N=4"
    );
    let mut base: Option<(f64, f64)> = None;
    let only: Option<usize> = std::env::var("POINTING_BENCH_MODES").ok().and_then(|v| v.parse().ok());
    for n in COUNTS.into_iter().filter(|&n| only.map_or(true, |m| m == n)) {
        let p = structure(n);
        let pointing = median(
            (0..repeats)
                .map(|_| {
                    let mut model = PointingModel::new(&p).unwrap();
                    let t = Instant::now();
                    for k in 0..steps {
                        let s = k as f64 * STEP_S;
                        let u0 = [(60.0 * s).sin(), (97.0 * s).cos(), 0.3, 0.01 * s, (120.0 * s).sin() * 0.2, 0.05];
                        model.step(STEP_S, &u0, &[1.0, -0.5, 0.0, 0.0, 0.2, 0.0]).unwrap();
                    }
                    std::hint::black_box(model.psf());
                    t.elapsed().as_secs_f64() / stop
                })
                .collect(),
        );
        let whole = median(
            (0..repeats)
                .map(|_| {
                    let t = Instant::now();
                    std::hint::black_box(chain::figures(&shutter, &p, stop, STEP_S).unwrap());
                    t.elapsed().as_secs_f64() / stop
                })
                .collect(),
        );
        let (p4, c4) = *base.get_or_insert((pointing, whole));
        println!(
            "{n:>6} | {:>14.3e} {:>10.0} {:>8.1} | {:>14.3e} {:>10.0} {:>8.1}",
            pointing,
            1.0 / pointing,
            pointing / p4,
            whole,
            1.0 / whole,
            whole / c4
        );
    }
}
