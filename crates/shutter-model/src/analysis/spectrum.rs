//! Spectra of sampled channels (docs/model.md §9): amplitude-corrected single-sided amplitude spectra, Welch
//! power spectral densities, and the characteristic frequencies of a rotor on a ball bearing.
//!
//! Amplitude spectra are scaled by the window's coherent gain, so a sinusoid of amplitude A on a bin
//! reads A; the flat-top window keeps that true off-bin too, which is why amplitudes are read with it.
//! Every function validates its input and returns a [`SpectrumError`] instead of panicking.

use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

use crate::rotor::bearing::cage_ratio;
use crate::rotor::parameters::Parameters;

/// Fewest samples a spectrum (or a Welch segment) may have: below this the windows are meaningless.
pub const MIN_SAMPLES: usize = 8;

/// Spectral window. Hann for general use on steady records (narrow main lobe); flat-top where
/// amplitudes are read (scalloping loss below 0.004 dB, so off-bin tones read within 0.05 % of their
/// amplitude); uniform (no taper) for a record that is a whole transient, starting and ending at
/// rest, such as a stroke with its ring-down: a taper would weight its events by where they fall
/// (Hann weighs the start impact of a 3 s stroke at 0.1 s by sin²(π·0.1/3) ≈ 0.011).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Window {
    Hann,
    FlatTop,
    Uniform,
}

/// Cosine-sum coefficients a_k of w(z) = Σ (−1)^k a_k cos(k z), z = 2π i / N.
const HANN_COEFFS: [f64; 2] = [0.5, 0.5];
/// Heinzel, Rüdiger & Schilling (2002), "Spectrum and spectral density estimation by the DFT", HFT90D:
/// 5-term flat-top, highest side lobe −90.2 dB, side lobes falling 60 dB/decade, scalloping loss
/// ±0.0039 dB. Chosen over the SRS flat-top (−0.0156 dB, i.e. 0.18 % at half-bin) so that off-bin
/// readings stay within 0.1 %.
const FLAT_TOP_COEFFS: [f64; 5] = [1.0, 1.942604, 1.340318, 0.440811, 0.043097];
/// The rectangular window: w = 1.
const UNIFORM_COEFFS: [f64; 1] = [1.0];

impl Window {
    /// Every window, for listing the allowed names.
    pub const ALL: [Window; 3] = [Window::Hann, Window::FlatTop, Window::Uniform];

    /// The name used in files and on the command line (the serde name); `FromStr` accepts it back.
    pub fn name(self) -> &'static str {
        match self {
            Window::Hann => "hann",
            Window::FlatTop => "flat-top",
            Window::Uniform => "uniform",
        }
    }

    /// Human-readable name for plot titles and reports.
    pub fn label(self) -> &'static str {
        match self {
            Window::Hann => "Hann",
            Window::FlatTop => "flat-top (HFT90D, 5-term)",
            Window::Uniform => "uniform",
        }
    }

    fn cosine_sum(self) -> &'static [f64] {
        match self {
            Window::Hann => &HANN_COEFFS,
            Window::FlatTop => &FLAT_TOP_COEFFS,
            Window::Uniform => &UNIFORM_COEFFS,
        }
    }

    /// `n` window coefficients in the periodic form (period `n`, w[0] at the window's edge), the right
    /// form for spectral analysis: its DFT is nonzero on only a few bins, so on-bin tones read exactly.
    /// Scaled so the largest coefficient is 1. `n = 1` gives `[1.0]`, `n = 0` an empty vector.
    pub fn coefficients(self, n: usize) -> Vec<f64> {
        if n == 1 {
            return vec![1.0];
        }
        let a = self.cosine_sum();
        // Value at the centre z = π, where every term adds: Σ a_k.
        let peak: f64 = a.iter().sum();
        (0..n)
            .map(|i| {
                let z = 2.0 * PI * i as f64 / n as f64;
                let w: f64 = a
                    .iter()
                    .enumerate()
                    .map(|(k, &ak)| {
                        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                        sign * ak * (k as f64 * z).cos()
                    })
                    .sum();
                w / peak
            })
            .collect()
    }
}

impl fmt::Display for Window {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Window {
    type Err = SpectrumError;

    /// Case-insensitive; accepts "hann", "flat-top" ("flattop", "flat_top") and "uniform"
    /// ("rectangular").
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "hann" => Ok(Window::Hann),
            "flat-top" | "flattop" | "flat_top" => Ok(Window::FlatTop),
            "uniform" | "rectangular" => Ok(Window::Uniform),
            _ => Err(SpectrumError::UnknownWindow { name: s.to_string() }),
        }
    }
}

/// Why a spectrum could not be computed; each variant names the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpectrumError {
    #[error("signal has {got} samples; at least {min} are needed for a spectrum")]
    TooFewSamples { got: usize, min: usize },
    #[error("sample {index} is {value}; all samples must be finite")]
    NonFiniteSample { index: usize, value: f64 },
    #[error("sample rate {value} Hz is invalid; it must be finite and > 0")]
    InvalidSampleRate { value: f64 },
    #[error("segment length {value} is outside the allowed range {min}..={max} (at least {min}, at most the signal length)")]
    InvalidSegmentLength { value: usize, min: usize, max: usize },
    #[error("unknown window {name:?}; allowed: \"hann\", \"flat-top\" (or \"flattop\"), \"uniform\" (or \"rectangular\")")]
    UnknownWindow { name: String },
    #[error("the sample times must be uniformly spaced and increasing: step {index} is {step_s} s against a mean of {mean_step_s} s (allowed within 1e-6 of it)")]
    NonUniformTime { index: usize, step_s: f64, mean_step_s: f64 },
}

/// Relative deviation of one sample interval from the mean that still counts as a uniform grid:
/// far above the round-off of times printed to 17 digits, far below any real jitter of a clock.
const UNIFORM_TIME_TOLERANCE: f64 = 1e-6;

/// The sample rate of uniformly spaced, increasing sample times (the time column of a simulation's
/// CSV): 1 / the mean interval, each interval within 1e-6 of the mean.
pub fn sample_rate_of(time_s: &[f64]) -> Result<f64, SpectrumError> {
    if time_s.len() < 2 {
        return Err(SpectrumError::TooFewSamples { got: time_s.len(), min: 2 });
    }
    let mean_step_s = (time_s[time_s.len() - 1] - time_s[0]) / (time_s.len() - 1) as f64;
    let bad = time_s.windows(2).position(|w| !(((w[1] - w[0]) - mean_step_s).abs() <= UNIFORM_TIME_TOLERANCE * mean_step_s));
    match bad {
        None if mean_step_s > 0.0 => Ok(1.0 / mean_step_s),
        _ => {
            let index = bad.unwrap_or(0);
            Err(SpectrumError::NonUniformTime { index, step_s: time_s[index + 1] - time_s[index], mean_step_s })
        }
    }
}

/// Single-sided, amplitude-corrected spectrum: a sinusoid of amplitude A on bin k reads A at
/// `frequency_hz[k]`. Units of `amplitude` are those of the signal.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AmplitudeSpectrum {
    /// Bin frequencies k·fs/N, k = 0..=N/2.
    pub frequency_hz: Vec<f64>,
    pub amplitude: Vec<f64>,
    pub window: Window,
    /// Bin spacing fs/N.
    pub resolution_hz: f64,
    pub sample_rate_hz: f64,
}

impl AmplitudeSpectrum {
    /// (frequency, amplitude) of the largest bin with lo_hz ≤ f ≤ hi_hz; `None` if no bin lies there
    /// (including NaN bounds). NaN amplitudes are skipped; on a tie the lower frequency wins.
    pub fn peak_in(&self, lo_hz: f64, hi_hz: f64) -> Option<(f64, f64)> {
        self.frequency_hz.iter().zip(&self.amplitude).filter(|(&f, a)| f >= lo_hz && f <= hi_hz && !a.is_nan()).fold(
            None,
            |best: Option<(f64, f64)>, (&f, &a)| match best {
                Some((_, ba)) if ba >= a => best,
                _ => Some((f, a)),
            },
        )
    }

    /// Amplitude of the bin nearest `f_hz` (frequencies beyond the ends read the end bins);
    /// NaN if `f_hz` is NaN or the spectrum is empty.
    pub fn amplitude_at(&self, f_hz: f64) -> f64 {
        nearest_index(&self.frequency_hz, f_hz).and_then(|i| self.amplitude.get(i).copied()).unwrap_or(f64::NAN)
    }
}

/// Index of the entry of ascending `grid` nearest `x`; `None` for an empty grid or NaN `x`.
fn nearest_index(grid: &[f64], x: f64) -> Option<usize> {
    if grid.is_empty() || x.is_nan() {
        return None;
    }
    let i = grid.partition_point(|&g| g < x);
    if i == 0 {
        return Some(0);
    }
    if i == grid.len() {
        return Some(grid.len() - 1);
    }
    // Ties go to the lower bin.
    if (x - grid[i - 1]) <= (grid[i] - x) {
        Some(i - 1)
    } else {
        Some(i)
    }
}

/// Single-sided Welch power spectral density, unit²/Hz: Σ psd·Δf ≈ variance of the signal.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PowerSpectralDensity {
    /// Bin frequencies k·fs/L, k = 0..=L/2, L = segment length.
    pub frequency_hz: Vec<f64>,
    pub psd: Vec<f64>,
    pub segment_length: usize,
    /// Number of segments averaged (50 % overlap).
    pub segments: usize,
    pub window: Window,
    pub sample_rate_hz: f64,
}

impl PowerSpectralDensity {
    /// Bin spacing fs/L, the Δf of the Parseval sum.
    pub fn resolution_hz(&self) -> f64 {
        self.sample_rate_hz / self.segment_length as f64
    }

    /// The RMS of everything up to each bin, √(Σ_{f' ≤ f} psd·Δf): the curve a jitter analyst reads
    /// to see which band makes the total. Its last value is the record's RMS (mean removed), by
    /// Parseval, up to the Welch estimate's scatter.
    pub fn cumulative_rms(&self) -> Vec<f64> {
        let df = self.resolution_hz();
        let mut sum = 0.0;
        self.psd
            .iter()
            .map(|p| {
                sum += p * df;
                sum.sqrt()
            })
            .collect()
    }

    /// The RMS of the bins in `low_hz ≤ f < high_hz`.
    pub fn band_rms(&self, low_hz: f64, high_hz: f64) -> f64 {
        let df = self.resolution_hz();
        // + 0.0: an empty band's sum is −0.0, whose root would print as "−0".
        (self.frequency_hz.iter().zip(&self.psd).filter(|(f, _)| **f >= low_hz && **f < high_hz).map(|(_, p)| p * df).sum::<f64>() + 0.0)
            .sqrt()
    }
}

/// The bands of a band-RMS table [Hz]: decades to 1 kHz, then the rest to Nyquist.
pub const RMS_BANDS_HZ: [(f64, f64); 4] = [(0.0, 10.0), (10.0, 100.0), (100.0, 1000.0), (1000.0, f64::INFINITY)];

fn check_sample_rate(sample_rate_hz: f64) -> Result<(), SpectrumError> {
    if sample_rate_hz.is_finite() && sample_rate_hz > 0.0 {
        Ok(())
    } else {
        Err(SpectrumError::InvalidSampleRate { value: sample_rate_hz })
    }
}

fn check_signal(signal: &[f64]) -> Result<(), SpectrumError> {
    if signal.len() < MIN_SAMPLES {
        return Err(SpectrumError::TooFewSamples { got: signal.len(), min: MIN_SAMPLES });
    }
    match signal.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(SpectrumError::NonFiniteSample { index, value: signal[index] }),
        None => Ok(()),
    }
}

/// Single-sided factor for bin k of an N-point DFT: the negative-frequency twin is folded in for every
/// bin except DC and (N even) Nyquist, which have no twin.
fn one_sided_factor(k: usize, n: usize) -> f64 {
    if k == 0 || 2 * k == n {
        1.0
    } else {
        2.0
    }
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Fills `buf` with the mean-removed, windowed `x` (same length as `w`).
fn load_windowed(buf: &mut [Complex<f64>], x: &[f64], w: &[f64]) {
    let m = mean(x);
    for ((b, &xi), &wi) in buf.iter_mut().zip(x).zip(w) {
        *b = Complex::new((xi - m) * wi, 0.0);
    }
}

fn bin_frequencies(n: usize, sample_rate_hz: f64) -> Vec<f64> {
    let df = sample_rate_hz / n as f64;
    (0..=n / 2).map(|k| k as f64 * df).collect()
}

/// Amplitude spectrum of `signal` sampled at `sample_rate_hz` (docs/model.md §9): mean removed, windowed,
/// single-sided and divided by the window sum, so a sinusoid of amplitude A on a bin reads A.
/// Any length N ≥ 8 works (not only powers of two); bins are k·fs/N, k = 0..=N/2.
pub fn amplitude_spectrum(signal: &[f64], sample_rate_hz: f64, window: Window) -> Result<AmplitudeSpectrum, SpectrumError> {
    check_sample_rate(sample_rate_hz)?;
    check_signal(signal)?;
    let n = signal.len();
    let w = window.coefficients(n);
    let w_sum: f64 = w.iter().sum();

    let mut buf = vec![Complex::new(0.0, 0.0); n];
    load_windowed(&mut buf, signal, &w);
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);

    let amplitude = buf[..=n / 2].iter().enumerate().map(|(k, x)| one_sided_factor(k, n) * x.norm() / w_sum).collect();
    Ok(AmplitudeSpectrum {
        frequency_hz: bin_frequencies(n, sample_rate_hz),
        amplitude,
        window,
        resolution_hz: sample_rate_hz / n as f64,
        sample_rate_hz,
    })
}

/// Welch PSD of `signal`: segments of `segment_length` samples with 50 % overlap, each mean-removed and
/// windowed, |X_k|²/(fs Σw²) doubled for 0 < k < L/2, averaged. Trailing samples that do not fill a
/// segment are dropped. `segment_length` must lie in 8..=signal.len().
pub fn welch_psd(
    signal: &[f64],
    sample_rate_hz: f64,
    segment_length: usize,
    window: Window,
) -> Result<PowerSpectralDensity, SpectrumError> {
    check_sample_rate(sample_rate_hz)?;
    check_signal(signal)?;
    let n = signal.len();
    let l = segment_length;
    if !(MIN_SAMPLES..=n).contains(&l) {
        return Err(SpectrumError::InvalidSegmentLength { value: l, min: MIN_SAMPLES, max: n });
    }
    // 50 % overlap: advance by ceil(L/2), so consecutive segments share floor(L/2) samples.
    let step = l - l / 2;
    let segments = (n - l) / step + 1;

    let w = window.coefficients(l);
    let w_sq_sum: f64 = w.iter().map(|x| x * x).sum();
    let fft = FftPlanner::new().plan_fft_forward(l);
    let mut buf = vec![Complex::new(0.0, 0.0); l];
    let mut scratch = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];
    let mut acc = vec![0.0; l / 2 + 1];

    for s in 0..segments {
        let start = s * step;
        load_windowed(&mut buf, &signal[start..start + l], &w);
        fft.process_with_scratch(&mut buf, &mut scratch);
        for (a, x) in acc.iter_mut().zip(&buf) {
            *a += x.norm_sqr();
        }
    }

    let scale = 1.0 / (sample_rate_hz * w_sq_sum * segments as f64);
    let psd = acc.iter().enumerate().map(|(k, a)| one_sided_factor(k, l) * a * scale).collect();
    Ok(PowerSpectralDensity { frequency_hz: bin_frequencies(l, sample_rate_hz), psd, segment_length: l, segments, window, sample_rate_hz })
}

/// Characteristic frequencies of a rotor on a ball bearing (docs/model.md §9), all in Hz: the order lines
/// drawn on waterfalls and searched for in spectra.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CharacteristicFrequencies {
    pub shaft_hz: f64,
    pub cage_hz: f64,
    pub ball_pass_outer_hz: f64,
    pub ball_pass_inner_hz: f64,
    pub ripple_hz: f64,
}

impl CharacteristicFrequencies {
    /// `cage_ratio` κ_c (cage speed / shaft speed), `balls` Z, `diameter_ratio_cos` = (D_b/D_m)·cos α_c,
    /// `ripple_order` n_r. f_shaft = ω/2π, f_cage = κ_c f_shaft, BPFO = Z κ_c f_shaft,
    /// BPFI = (Z/2)(1 + (D_b/D_m) cos α_c) f_shaft, ripple = n_r f_shaft. Plain arithmetic: a negative
    /// speed gives negative frequencies, non-finite input non-finite output.
    pub fn new(shaft_speed_rad_s: f64, cage_ratio: f64, balls: u32, diameter_ratio_cos: f64, ripple_order: f64) -> Self {
        let shaft_hz = shaft_speed_rad_s / (2.0 * PI);
        let z = f64::from(balls);
        Self {
            shaft_hz,
            cage_hz: cage_ratio * shaft_hz,
            ball_pass_outer_hz: z * cage_ratio * shaft_hz,
            ball_pass_inner_hz: 0.5 * z * (1.0 + diameter_ratio_cos) * shaft_hz,
            ripple_hz: ripple_order * shaft_hz,
        }
    }

    /// The frequencies of the shutter's bearings and drive at shaft speed ω.
    pub fn of_shutter(p: &Parameters, shaft_speed_rad_s: f64) -> Self {
        let b = &p.bearing;
        Self::new(shaft_speed_rad_s, cage_ratio(b), b.balls, b.gamma(), p.drive.ripple_order)
    }
}

/// The instants a stroke starts and stops in a record of the shaft speed: the first sample where
/// the speed leaves rest and the first sample back at rest after the last one away from it ("rest":
/// within 1e-3 of the record's largest |ω|). None for a record that never moves, or that does not
/// come back to rest within it (its stop is not in the record).
pub fn stroke_events(time_s: &[f64], speed_rad_s: &[f64]) -> Option<(f64, f64)> {
    // A record at rest throughout (peak 0) has no sample above its threshold: no events.
    let peak = speed_rad_s.iter().fold(0.0f64, |m, w| m.max(w.abs()));
    let moving = |w: &f64| w.abs() > 1e-3 * peak;
    let first = speed_rad_s.iter().position(moving)?;
    let last = speed_rad_s.iter().rposition(moving)?;
    let start = time_s[first.saturating_sub(1)];
    let stop = *time_s.get(last + 1)?;
    Some((start, stop))
}
