//! Waterfalls over shaft speed (docs/model.md §9, the paper's §3): one constant-speed run per speed, the
//! settling time dropped, the amplitude spectrum of each plate channel; with the order lines and
//! natural frequencies that explain the ridges. Speeds run in parallel across cores
//! (feature `parallel`, on by default).

use crate::analysis::modes;
use crate::analysis::spectrum::{amplitude_spectrum, Window};
use crate::error::{Error, Result};
use crate::rotor::drive::SpeedProfile;
use crate::rotor::outputs::PLATE_CHANNELS;
use crate::rotor::parameters::Parameters;
use crate::rotor::simulation::Simulation;
#[cfg(feature = "parallel")]
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

/// The paper's eight speeds, 0.25 to 2 rad/s.
pub const PAPER_SPEEDS_RAD_S: [f64; 8] = [0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0];

/// What is run at each speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WaterfallRun {
    /// Constant speed from t = 0; the first `settle_s` are dropped (docs/model.md §9).
    Constant,
    /// One trapezoid stroke (drive.* parameters, drive.speed set to each speed) from t = 0, the
    /// start and stop impacts included, as the paper's measurements are; `settle_s` is not dropped.
    Stroke,
}

impl WaterfallRun {
    /// The window a run's record calls for: Hann for a steady record at constant speed; none
    /// (uniform) for a stroke, which starts and ends at rest, so that its start and stop impacts
    /// count alike wherever they fall in the record.
    pub fn default_window(self) -> Window {
        match self {
            WaterfallRun::Constant => Window::Hann,
            WaterfallRun::Stroke => Window::Uniform,
        }
    }
}

/// How each run is made and analysed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WaterfallSettings {
    pub run: WaterfallRun,
    /// Time dropped at the start of each run so the start transient has died out [s].
    pub settle_s: f64,
    /// Length of the analysed record [s]; the frequency resolution is its inverse.
    pub record_s: f64,
    pub sample_rate_hz: f64,
    pub window: Window,
}

impl Default for WaterfallSettings {
    fn default() -> Self {
        Self { run: WaterfallRun::Constant, settle_s: 1.0, record_s: 40.0, sample_rate_hz: 4096.0, window: Window::Hann }
    }
}

impl WaterfallSettings {
    /// The stroke waterfall: the first 3 s of each stroke (the default stroke and its ring-down), no
    /// taper.
    pub fn stroke() -> Self {
        Self { run: WaterfallRun::Stroke, settle_s: 0.0, record_s: 3.0, window: WaterfallRun::Stroke.default_window(), ..Self::default() }
    }
}

/// A line f = hz_per_rad_s · ω on the waterfall.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Order {
    pub label: String,
    pub hz_per_rad_s: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Waterfall {
    pub speeds_rad_s: Vec<f64>,
    pub frequency_hz: Vec<f64>,
    /// amplitude[channel][speed][bin] for the six plate channels Fx..Mz.
    pub amplitude: Vec<Vec<Vec<f64>>>,
    pub orders: Vec<Order>,
    pub natural_frequencies_hz: Vec<f64>,
    pub settings: WaterfallSettings,
    /// The amplitude along every order line at every speed (speed-major), tracked in each run's
    /// record (see [`order_amplitude`]).
    pub order_amplitudes: Vec<OrderAmplitude>,
}

/// The amplitude along one order line at one speed, read at the order's own frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrderAmplitude {
    pub speed_rad_s: f64,
    pub order: String,
    /// The order's frequency k·|ω|/2π [Hz].
    pub frequency_hz: f64,
    /// Whole periods of the order in the record read; 0 when the record is shorter than one, and
    /// the reading is then biased by the other lines (see [`order_amplitude`]).
    pub periods: u64,
    /// Fx … Mz [N, N·m].
    pub amplitude: [f64; PLATE_CHANNELS],
}

/// The amplitude of the component of `x` (sampled at `fs`) at exactly `f_hz`, as order-tracking
/// analysers read it: the Fourier coefficient at f over the longest prefix of the record holding a
/// whole number of periods of `period_hz` (the shaft's revolution for its orders, the order's own
/// period otherwise), mean removed, without a window. A line at f is read at its amplitude wherever
/// it falls between the spectrum's bins (no scalloping), and every line at a whole number of
/// cycles of `period_hz` (all the shaft's orders, for a shaft order) adds nothing. Returns the
/// amplitude and the periods read; a record shorter than one period is read whole (0 periods).
pub fn order_amplitude(x: &[f64], fs: f64, f_hz: f64, period_hz: f64) -> (f64, u64) {
    let periods = (x.len() as f64 / fs * period_hz).floor();
    let n = if periods >= 1.0 { ((periods / period_hz * fs).round() as usize).clamp(1, x.len()) } else { x.len() };
    let x = &x[..n];
    let mean = x.iter().sum::<f64>() / n as f64;
    let (mut re, mut im) = (0.0, 0.0);
    for (i, v) in x.iter().enumerate() {
        let phase = 2.0 * PI * f_hz * i as f64 / fs;
        re += (v - mean) * phase.cos();
        im -= (v - mean) * phase.sin();
    }
    (2.0 * re.hypot(im) / n as f64, periods as u64)
}

/// Below this fraction of the largest peak among a channel's siblings (forces, or moments), a
/// channel's spectrum is round-off.
const ROUND_OFF_FRACTION: f64 = 1e-9;

impl Waterfall {
    /// The natural frequencies, each repeated one (the two radial modes of a symmetric rotor) once.
    pub fn distinct_natural_frequencies_hz(&self) -> Vec<f64> {
        let mut distinct: Vec<f64> = Vec::new();
        for &f in &self.natural_frequencies_hz {
            if !distinct.iter().any(|d| (d - f).abs() <= 1e-6 * f.abs()) {
                distinct.push(f);
            }
        }
        distinct
    }

    /// Whether a plate channel has nothing to show at any speed: zero, or at round-off beside its
    /// siblings (Fx next to Fy and Fz, Mx next to My and Mz). M_x = −I_p ω̇ vanishes at constant speed
    /// without ripple, and Fx of a symmetric pair is ~1e-15 N: a colour map of that would mislead.
    pub fn is_round_off(&self, channel: usize) -> bool {
        let peak = |ch: usize| {
            self.amplitude[ch]
                .iter()
                .flat_map(|row| row.iter().zip(&self.frequency_hz).filter(|(_, f)| **f > 0.0).map(|(a, _)| *a))
                .fold(0.0, f64::max)
        };
        let siblings = if channel < 3 { 0..3 } else { 3..PLATE_CHANNELS };
        let largest = siblings.map(peak).fold(0.0, f64::max);
        let own = peak(channel);
        own == 0.0 || own < ROUND_OFF_FRACTION * largest
    }
}

/// Order lines of docs/model.md §9 for these parameters.
pub fn order_lines(p: &Parameters) -> Vec<Order> {
    let b = &p.bearing;
    let cage = crate::rotor::bearing::cage_ratio(b);
    let z = b.balls as f64;
    let per = 1.0 / (2.0 * PI);
    let mut orders = vec![
        Order { label: "1× shaft".into(), hz_per_rad_s: per },
        Order { label: "2× shaft".into(), hz_per_rad_s: 2.0 * per },
        Order { label: format!("cage {cage:.3}×"), hz_per_rad_s: cage * per },
        Order { label: format!("BPFO {:.2}×", z * cage), hz_per_rad_s: z * cage * per },
    ];
    if p.drive.ripple_amplitude > 0.0 {
        orders.push(Order { label: format!("ripple {}×", p.drive.ripple_order), hz_per_rad_s: p.drive.ripple_order * per });
    }
    orders
}

/// The period an order is tracked over at shaft speed `speed_rad_s`: whole revolutions for the
/// shaft's own orders (1×, 2×, the ripple's n_r×), so that they leave each other's readings alone;
/// whole periods of the order otherwise (cage, BPFO).
pub fn tracking_period_hz(hz_per_rad_s: f64, speed_rad_s: f64) -> f64 {
    let per_revolution = hz_per_rad_s * 2.0 * PI;
    let shaft_order = (per_revolution - per_revolution.round()).abs() < 1e-9 && per_revolution.round() >= 1.0;
    if shaft_order {
        speed_rad_s.abs() / (2.0 * PI)
    } else {
        hz_per_rad_s * speed_rad_s.abs()
    }
}

/// One speed's run: the frequency grid, each plate channel's spectrum, the orders tracked.
type RunResult = (Vec<f64>, Vec<Vec<f64>>, Vec<OrderAmplitude>);

/// Refuses a record so short that, at some speed, every order line lies below the first frequency
/// bin 1/T above DC: that row of the waterfall would show nothing but the mean.
fn check_orders_resolved(orders: &[Order], speeds_rad_s: &[f64], record_s: f64) -> Result<()> {
    let resolution_hz = 1.0 / record_s;
    let Some(highest) = orders.iter().max_by(|a, b| a.hz_per_rad_s.total_cmp(&b.hz_per_rad_s)) else {
        return Ok(());
    };
    let slowest = speeds_rad_s.iter().map(|w| w.abs()).fold(f64::INFINITY, f64::min);
    let f_hz = highest.hz_per_rad_s * slowest;
    if f_hz < resolution_hz {
        return Err(Error::Input(format!(
            "waterfall: record length = {record_s} s is too short: its resolution 1/T = {resolution_hz:.4} Hz lies above \
             every order at {slowest} rad/s (the highest, {}, is at {f_hz:.4} Hz), so all of them fall in the DC bin; \
             need record length ≥ {:.4} s",
            highest.label,
            1.0 / f_hz
        )));
    }
    Ok(())
}

/// Checks the speeds and settings of a waterfall without running it (compute checks them too): a
/// caller can refuse bad input before it does anything else.
pub fn check(params: &Parameters, speeds_rad_s: &[f64], settings: &WaterfallSettings) -> Result<()> {
    if speeds_rad_s.is_empty() {
        return Err(Error::Input("waterfall: no speeds given".into()));
    }
    let out_of_range =
        |name: &str, v: f64, allowed: &str| Err(Error::Input(format!("waterfall: {name} = {v} is out of range: allowed {allowed}")));
    let s = settings;
    if !(s.settle_s.is_finite() && (0.0..=1e4).contains(&s.settle_s)) {
        return out_of_range("settle time [s]", s.settle_s, "0 ≤ value ≤ 10000");
    }
    if !(s.record_s.is_finite() && s.record_s > 0.0 && s.record_s <= 1e4) {
        return out_of_range("record length [s]", s.record_s, "0 < value ≤ 10000");
    }
    if !(s.sample_rate_hz.is_finite() && s.sample_rate_hz > 0.0 && s.sample_rate_hz <= 1e6) {
        return out_of_range("sample rate [Hz]", s.sample_rate_hz, "0 < value ≤ 1e6");
    }
    for &w in speeds_rad_s {
        // Either direction of turning; a shaft at rest has no orders to show.
        if !(w.is_finite() && w != 0.0 && w.abs() <= 50.0) {
            return out_of_range("speed [rad/s]", w, "-50 ≤ value ≤ 50, not 0");
        }
    }
    // Samples are taken every 1/fs from the settle time on: exactly `count` of them.
    let count = (settings.record_s * settings.sample_rate_hz).round() as usize;
    if count < 16 {
        return Err(Error::Input(format!("waterfall: record length × sample rate = {count} samples is too few: need at least 16")));
    }
    check_orders_resolved(&order_lines(params), speeds_rad_s, settings.record_s)
}

/// Runs the waterfall: `progress` is called once per finished speed (from worker threads).
pub fn compute(params: &Parameters, speeds_rad_s: &[f64], settings: &WaterfallSettings, progress: &(dyn Fn() + Sync)) -> Result<Waterfall> {
    check(params, speeds_rad_s, settings)?;
    let count = (settings.record_s * settings.sample_rate_hz).round() as usize;
    let orders = order_lines(params);
    let dt = 1.0 / settings.sample_rate_hz;
    let run_at = |&w: &f64| -> Result<RunResult> {
        let (mut sim, start) = match settings.run {
            WaterfallRun::Constant => (Simulation::new(params, SpeedProfile::Constant { speed_rad_s: w })?, settings.settle_s),
            WaterfallRun::Stroke => {
                let mut stroke = params.clone();
                stroke.set("drive.speed", w)?;
                (Simulation::new(&stroke, SpeedProfile::trapezoid(&stroke.drive))?, 0.0)
            }
        };
        sim.advance_to(start)?;
        let series = sim.run_sampled(start + (count as f64 - 0.5) * dt, dt)?;
        let mut freq = Vec::new();
        let mut spectra = Vec::with_capacity(PLATE_CHANNELS);
        let channels: Vec<Vec<f64>> = (0..PLATE_CHANNELS).map(|ch| series.channel(ch)).collect();
        for channel in &channels {
            let s = amplitude_spectrum(channel, settings.sample_rate_hz, settings.window)?;
            freq = s.frequency_hz;
            spectra.push(s.amplitude);
        }
        let tracked = orders
            .iter()
            .map(|order| {
                let f_hz = order.hz_per_rad_s * w.abs();
                let period_hz = tracking_period_hz(order.hz_per_rad_s, w);
                let read: Vec<(f64, u64)> = channels.iter().map(|c| order_amplitude(c, settings.sample_rate_hz, f_hz, period_hz)).collect();
                OrderAmplitude {
                    speed_rad_s: w,
                    order: order.label.clone(),
                    frequency_hz: f_hz,
                    periods: read[0].1,
                    amplitude: std::array::from_fn(|ch| read[ch].0),
                }
            })
            .collect();
        progress();
        Ok((freq, spectra, tracked))
    };
    #[cfg(feature = "parallel")]
    let runs: Vec<_> = speeds_rad_s.par_iter().map(run_at).collect();
    #[cfg(not(feature = "parallel"))]
    let runs: Vec<_> = speeds_rad_s.iter().map(run_at).collect();
    let mut frequency_hz = Vec::new();
    let mut amplitude: Vec<Vec<Vec<f64>>> = (0..PLATE_CHANNELS).map(|_| Vec::with_capacity(speeds_rad_s.len())).collect();
    let mut order_amplitudes = Vec::with_capacity(speeds_rad_s.len() * orders.len());
    for run in runs {
        let (freq, spectra, tracked) = run?;
        frequency_hz = freq;
        order_amplitudes.extend(tracked);
        for (ch, s) in spectra.into_iter().enumerate() {
            amplitude[ch].push(s);
        }
    }
    let modal = modes::analyse(params, params.initial.angle, 0.0)?;
    Ok(Waterfall {
        speeds_rad_s: speeds_rad_s.to_vec(),
        frequency_hz,
        amplitude,
        orders,
        natural_frequencies_hz: modal.modes.iter().map(|m| m.frequency_hz).collect(),
        settings: *settings,
        order_amplitudes,
    })
}
