//! Checks of the spectra of docs/model.md §9: amplitude correction, scalloping, Welch scaling (Parseval),
//! characteristic frequencies for the §10 reference set, and input validation.

use std::f64::consts::PI;

use shutter_model::analysis::spectrum::*;

fn tone(n: usize, fs: f64, f: f64, amplitude: f64, phase: f64) -> Vec<f64> {
    (0..n).map(|i| amplitude * (2.0 * PI * f * i as f64 / fs + phase).sin()).collect()
}

fn rel_err(got: f64, want: f64) -> f64 {
    ((got - want) / want).abs()
}

/// Deterministic pseudo-random samples uniform in [−1, 1) (Numerical Recipes 32-bit LCG, top bits).
fn lcg_noise(n: usize, seed: u32) -> Vec<f64> {
    let mut state = seed;
    (0..n)
        .map(|_| {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as f64 / (1u32 << 24) as f64 * 2.0 - 1.0
        })
        .collect()
}

fn variance(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len() as f64
}

#[test]
fn on_bin_sinusoid_reads_its_amplitude_exactly_and_dc_offset_is_removed() {
    // fs = N = 1024 gives 1 Hz bins; 100 Hz is bin 100, far from DC (the flat-top main lobe is ±5 bins).
    let (n, fs, f0, a) = (1024, 1024.0, 100.0, 0.37);
    let x: Vec<f64> = tone(n, fs, f0, a, 0.7).iter().map(|v| v + 5.0).collect();
    for window in Window::ALL {
        let s = amplitude_spectrum(&x, fs, window).unwrap();
        assert_eq!(s.window, window);
        assert_eq!(s.frequency_hz.len(), n / 2 + 1);
        assert_eq!(s.amplitude.len(), n / 2 + 1);
        assert!((s.resolution_hz - 1.0).abs() < 1e-15);
        // Periodic cosine-sum windows have a DFT nonzero on only ±1 (Hann) or ±4 (flat-top) bins, so an
        // on-bin tone is read without scalloping or leakage: only rounding remains, far below 1e-9.
        let (f_peak, a_peak) = s.peak_in(0.0, fs / 2.0).unwrap();
        assert_eq!(f_peak, f0, "{window}: peak at {f_peak} Hz");
        assert!(rel_err(a_peak, a) < 1e-9, "{window}: peak {a_peak}, want {a}");
        assert!(rel_err(s.amplitude_at(100.2), a) < 1e-9);
        // The 5.0 offset must be gone: without mean removal bin 0 would read 5.0. What remains is
        // rounding (the tone has an integer number of periods and does not reach bin 0).
        assert!(s.amplitude_at(0.0) < 1e-9 * a, "{window}: DC reads {}", s.amplitude_at(0.0));
    }
}

#[test]
fn off_bin_flat_top_within_0p05_percent_hann_within_scalloping_loss() {
    // 200.5 Hz with 1 Hz bins: exactly between bins 200 and 201, the worst case for Hann.
    let (n, fs, f0, a) = (1000, 1000.0, 200.5, 2.5);
    let x = tone(n, fs, f0, a, 0.3);

    let flat = amplitude_spectrum(&x, fs, Window::FlatTop).unwrap();
    let (f_peak, a_peak) = flat.peak_in(190.0, 210.0).unwrap();
    assert!(f_peak == 200.0 || f_peak == 201.0, "flat-top peak at {f_peak} Hz");
    // HFT90D scalloping loss is within ±0.0039 dB (±0.045 %); the image at −200.5 Hz is 400 bins away
    // under −90 dB side lobes. docs/cli.md promises 0.05 % off-bin: that is the bound.
    assert!(rel_err(a_peak, a) < 5e-4, "flat-top reads {a_peak}, want {a}");
    // And at every offset from on-bin to the next bin, in twentieths of a bin.
    let worst = (0..=20)
        .map(|k| {
            let f = 200.0 + k as f64 / 20.0;
            let s = amplitude_spectrum(&tone(n, fs, f, a, 0.3), fs, Window::FlatTop).unwrap();
            rel_err(s.peak_in(190.0, 210.0).unwrap().1, a)
        })
        .fold(0.0, f64::max);
    assert!(worst < 5e-4, "flat-top amplitude error up to {worst} over one bin of offsets");

    let hann = amplitude_spectrum(&x, fs, Window::Hann).unwrap();
    let (f_peak, a_peak) = hann.peak_in(190.0, 210.0).unwrap();
    assert!(f_peak == 200.0 || f_peak == 201.0, "Hann peak at {f_peak} Hz");
    // Hann's worst-case scalloping loss is −1.42 dB (factor 8/(3π) = 0.8488 at half a bin): the reading
    // must lie between 0.84·A and A, and indeed near 0.8488·A (0.5 % allows for leakage of the image).
    assert!(a_peak >= 0.84 * a && a_peak < a, "Hann reads {a_peak}, want in [0.84, 1)·{a}");
    assert!(rel_err(a_peak / a, 8.0 / (3.0 * PI)) < 5e-3, "Hann reads {}·A", a_peak / a);
}

#[test]
fn two_tones_of_different_amplitude_are_resolved() {
    // 1.0 at 50.25 Hz and 0.05 at 120.4 Hz (26 dB apart, both off-bin), 1 Hz bins, 2000 samples.
    let (n, fs) = (2000, 2000.0);
    let (f1, a1, f2, a2) = (50.25, 1.0, 120.4, 0.05);
    let x: Vec<f64> = tone(n, fs, f1, a1, 0.1).iter().zip(tone(n, fs, f2, a2, 1.9)).map(|(u, v)| u + v).collect();
    let s = amplitude_spectrum(&x, fs, Window::FlatTop).unwrap();
    let (p1, r1) = s.peak_in(40.0, 60.0).unwrap();
    let (p2, r2) = s.peak_in(110.0, 130.0).unwrap();
    // Peaks on the bin nearest each tone. The strong tone within the 0.05 % of a lone sinusoid; the
    // weak one also carries the strong one's leakage, 70 bins away under side lobes below −90 dB
    // (< 3e-5 of 1.0 = 0.06 % of 0.05): 0.05 % + 0.06 %.
    assert_eq!(p1, 50.0);
    assert_eq!(p2, 120.0);
    assert!(rel_err(r1, a1) < 5e-4, "tone 1 reads {r1}");
    assert!(rel_err(r2, a2) < 1.1e-3, "tone 2 reads {r2}");
    // Resolved: midway between them the spectrum is at the side-lobe floor, < 1 % of the small tone.
    let valley = s.amplitude_at(85.0);
    assert!(valley < 0.01 * a2, "valley at 85 Hz reads {valley}");
}

#[test]
fn welch_psd_satisfies_parseval_for_pseudo_random_noise() {
    let (n, fs, l) = (16384, 100.0, 256);
    let x = lcg_noise(n, 12345);
    let var = variance(&x);
    // Uniform on [−1, 1): variance 1/3; a sanity check of the generator (2 % ≫ its sampling scatter of
    // sqrt(0.8/16384) ≈ 0.7 %).
    assert!(rel_err(var, 1.0 / 3.0) < 0.02, "noise variance {var}");
    for window in Window::ALL {
        let p = welch_psd(&x, fs, l, window).unwrap();
        assert_eq!(p.segment_length, l);
        assert_eq!(p.segments, (n - l) / (l / 2) + 1);
        assert_eq!(p.frequency_hz.len(), l / 2 + 1);
        assert_eq!(p.psd.len(), l / 2 + 1);
        assert!((p.resolution_hz() - fs / l as f64).abs() < 1e-15);
        let power: f64 = p.psd.iter().sum::<f64>() * p.resolution_hz();
        // For white noise the window-normalised Welch sum is an unbiased variance estimate apart from
        // the 1/L lost to per-segment mean removal (0.4 %); its scatter with ~127 half-overlapping
        // segments is ~1 %. 3 % fails any scaling error (e.g. a missing doubling, fs or Σw² factor).
        assert!(rel_err(power, var) < 0.03, "{window}: Σpsd·Δf = {power}, variance {var}");
    }
}

#[test]
fn welch_psd_of_sinusoid_integrates_to_half_amplitude_squared() {
    // 13.1 Hz with Δf = 100/256 = 0.39 Hz: bin 33.5, off-bin, so the power is spread over the lobe.
    let (n, fs, l, f0, a) = (8192, 100.0, 256, 13.1, 2.0);
    let x = tone(n, fs, f0, a, 0.4);
    // Without a taper an off-bin tone leaks far beyond its lobe (sinc² tails): the whole spectrum
    // still holds its power (Parseval, per segment of 33.5 periods to 0.5 %).
    let uniform = welch_psd(&x, fs, l, Window::Uniform).unwrap();
    let total: f64 = uniform.psd.iter().sum::<f64>() * uniform.resolution_hz();
    assert!(rel_err(total, a * a / 2.0) < 0.01, "uniform: integrated {total}, want {}", a * a / 2.0);
    for window in [Window::Hann, Window::FlatTop] {
        let p = welch_psd(&x, fs, l, window).unwrap();
        let df = p.resolution_hz();
        let k0 = (f0 / df).round() as usize;
        // ±8 bins covers the main lobe (±2 Hann, ±5 flat-top); the power outside is side-lobe leakage
        // below 1e-4 of the total. Mean removal of a segment holding 33.5 periods takes < 1e-4 too.
        let power: f64 = p.psd[k0 - 8..=k0 + 8].iter().sum::<f64>() * df;
        assert!(rel_err(power, a * a / 2.0) < 0.01, "{window}: integrated {power}, want {}", a * a / 2.0);
        let (i_max, _) = p.psd.iter().enumerate().fold((0, 0.0), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
        assert!(i_max == 33 || i_max == 34, "{window}: PSD peak at bin {i_max}");
    }
}

#[test]
fn characteristic_frequencies_of_the_reference_set() {
    // docs/model.md §10: ω = 0.75 rad/s, Z = 10, D_b = 4.7625 mm, D_m = 18 mm, α_c = 15°; ripple order 3.
    let omega = 0.75;
    let z = 10;
    let gamma = 4.7625 / 18.0 * 15f64.to_radians().cos();
    let kappa_c = 0.5 * (1.0 - gamma);
    let c = CharacteristicFrequencies::new(omega, kappa_c, z, gamma, 3.0);

    // Hand formulas, same inputs: must agree to rounding.
    let f_shaft = omega / (2.0 * PI);
    assert!(rel_err(c.shaft_hz, f_shaft) < 1e-14);
    assert!(rel_err(c.cage_hz, kappa_c * f_shaft) < 1e-14);
    assert!(rel_err(c.ball_pass_outer_hz, 10.0 * kappa_c * f_shaft) < 1e-14);
    assert!(rel_err(c.ball_pass_inner_hz, 5.0 * (1.0 + gamma) * f_shaft) < 1e-14);
    assert!(rel_err(c.ripple_hz, 3.0 * f_shaft) < 1e-14);

    // Independently computed numbers (γ = 0.255568, κ_c = 0.372216), to 1e-5 relative; f_shaft agrees
    // with docs/model.md §10's 0.119 Hz. These catch a formula that is wrong the same way in both places.
    assert!(rel_err(c.shaft_hz, 0.119_366_207) < 1e-5);
    assert!(rel_err(c.cage_hz, 0.044_430_020) < 1e-5);
    assert!(rel_err(c.ball_pass_outer_hz, 0.444_300_197) < 1e-5);
    assert!(rel_err(c.ball_pass_inner_hz, 0.749_361_876) < 1e-5);
    assert!(rel_err(c.ripple_hz, 0.358_098_622) < 1e-5);
    // BPFO + BPFI = Z f_shaft for inner-ring rotation with this κ_c.
    assert!(rel_err(c.ball_pass_outer_hz + c.ball_pass_inner_hz, 10.0 * f_shaft) < 1e-14);
}

#[test]
fn window_names_parse_display_and_serialise() {
    assert_eq!("hann".parse::<Window>().unwrap(), Window::Hann);
    assert_eq!(" Hann ".parse::<Window>().unwrap(), Window::Hann);
    assert_eq!("flat-top".parse::<Window>().unwrap(), Window::FlatTop);
    assert_eq!("FlatTop".parse::<Window>().unwrap(), Window::FlatTop);
    for w in Window::ALL {
        assert_eq!(w.to_string().parse::<Window>().unwrap(), w);
        assert_eq!(serde_json::to_string(&w).unwrap(), format!("\"{w}\""));
        assert_eq!(serde_json::from_str::<Window>(&format!("\"{w}\"")).unwrap(), w);
    }
    assert_eq!(Window::Hann.label(), "Hann");
    assert!(Window::FlatTop.label().starts_with("flat-top"));
}

#[test]
fn window_coefficients_are_periodic_and_peak_at_one() {
    for w in Window::ALL {
        let c = w.coefficients(16);
        assert_eq!(c.len(), 16);
        // Periodic form: symmetric about n/2 with w[i] = w[n−i], maximum 1 at i = n/2.
        for i in 1..16 {
            assert!((c[i] - c[16 - i]).abs() < 1e-15, "{w}: w[{i}] ≠ w[{}]", 16 - i);
        }
        assert!((c[8] - 1.0).abs() < 1e-15);
        assert!(c.iter().all(|&v| v <= 1.0 + 1e-15));
        assert!(w.coefficients(0).is_empty());
        assert_eq!(w.coefficients(1), vec![1.0]);
    }
    assert!(Window::Hann.coefficients(16)[0].abs() < 1e-15);
}

#[test]
fn odd_length_signals_work() {
    // N = 999 (odd, not a power of two): no Nyquist bin, bins 1..=499 all doubled. fs = 999 → 1 Hz bins.
    let (n, fs, a) = (999, 999.0, 0.8);
    let x = tone(n, fs, 123.0, a, 0.2);
    let s = amplitude_spectrum(&x, fs, Window::Hann).unwrap();
    assert_eq!(s.amplitude.len(), 500);
    assert!(rel_err(s.amplitude_at(123.0), a) < 1e-9);
    let p = welch_psd(&x, fs, 333, Window::Hann).unwrap();
    assert_eq!(p.psd.len(), 167);
    assert_eq!(p.segments, (999 - 333) / 167 + 1);
}

#[test]
fn lookups_do_not_panic_on_odd_queries() {
    let s = amplitude_spectrum(&tone(64, 64.0, 10.0, 1.0, 0.0), 64.0, Window::Hann).unwrap();
    assert_eq!(s.peak_in(f64::NAN, 10.0), None);
    assert_eq!(s.peak_in(20.0, 10.0), None);
    assert_eq!(s.peak_in(10.1, 10.9), None);
    assert!(s.amplitude_at(f64::NAN).is_nan());
    assert_eq!(s.amplitude_at(-5.0), s.amplitude[0]);
    assert_eq!(s.amplitude_at(1e9), *s.amplitude.last().unwrap());
}

fn err_text<T: std::fmt::Debug>(r: Result<T, SpectrumError>) -> String {
    r.expect_err("expected an error").to_string()
}

#[test]
fn invalid_inputs_return_errors_naming_the_value() {
    let ok = tone(64, 64.0, 10.0, 1.0, 0.0);

    let m = err_text(amplitude_spectrum(&ok[..7], 64.0, Window::Hann));
    assert!(m.contains('7') && m.contains('8'), "{m}");
    let m = err_text(welch_psd(&ok[..5], 64.0, 8, Window::Hann));
    assert!(m.contains('5') && m.contains('8'), "{m}");

    let mut bad = ok.clone();
    bad[13] = f64::NAN;
    let m = err_text(amplitude_spectrum(&bad, 64.0, Window::Hann));
    assert!(m.contains("13") && m.contains("NaN"), "{m}");
    bad[13] = f64::INFINITY;
    let m = err_text(welch_psd(&bad, 64.0, 16, Window::FlatTop));
    assert!(m.contains("13") && m.contains("inf"), "{m}");

    for fs in [0.0, -3.5, f64::NAN, f64::INFINITY] {
        let m = err_text(amplitude_spectrum(&ok, fs, Window::Hann));
        assert!(m.contains(&fs.to_string()), "{m}");
        let m = err_text(welch_psd(&ok, fs, 16, Window::Hann));
        assert!(m.contains(&fs.to_string()), "{m}");
    }

    for l in [0, 4, 65, usize::MAX] {
        let m = err_text(welch_psd(&ok, 64.0, l, Window::Hann));
        assert!(m.contains(&l.to_string()) && m.contains("64"), "{m}");
    }
    assert!(welch_psd(&ok, 64.0, 64, Window::Hann).is_ok());
    assert!(welch_psd(&ok, 64.0, 8, Window::Hann).is_ok());

    let m = err_text("blackman".parse::<Window>());
    assert!(m.contains("blackman") && m.contains("hann") && m.contains("flat-top"), "{m}");
}

#[test]
fn the_sample_rate_of_a_uniform_time_column_and_what_is_refused() {
    let uniform: Vec<f64> = (0..1001).map(|i| 0.25 + i as f64 * 1e-3).collect();
    assert!(rel_err(sample_rate_of(&uniform).unwrap(), 1000.0) < 1e-12);
    // Moving one time by δ changes two intervals by ±δ: 5e-7 of the step is within the tolerance
    // of 1e-6, 2e-6 is not, and the error names the first interval off the grid.
    let mut jittered = uniform.clone();
    jittered[500] += 0.5e-9;
    assert!(rel_err(sample_rate_of(&jittered).unwrap(), 1000.0) < 1e-12);
    jittered[500] += 1.5e-9;
    match sample_rate_of(&jittered) {
        Err(SpectrumError::NonUniformTime { index, step_s, mean_step_s }) => {
            assert_eq!(index, 499);
            assert!((step_s - 1.000002e-3).abs() < 1e-15 && (mean_step_s - 1e-3).abs() < 1e-15, "{step_s} {mean_step_s}");
        }
        other => panic!("2e-6 of a step off the grid was accepted: {other:?}"),
    }
    let decreasing: Vec<f64> = uniform.iter().rev().copied().collect();
    assert!(matches!(sample_rate_of(&decreasing), Err(SpectrumError::NonUniformTime { .. })));
    assert!(matches!(sample_rate_of(&[1.0, 1.0, 1.0]), Err(SpectrumError::NonUniformTime { index: 0, .. })));
    let mut gap = uniform.clone();
    gap[10] = f64::NAN;
    assert!(matches!(sample_rate_of(&gap), Err(SpectrumError::NonUniformTime { index: 9, .. })));
    assert!(matches!(sample_rate_of(&[0.0]), Err(SpectrumError::TooFewSamples { got: 1, min: 2 })));
    assert_eq!(sample_rate_of(&[1.0, 1.5]).unwrap(), 2.0, "two samples make an interval");
    let message = sample_rate_of(&jittered).unwrap_err().to_string();
    assert!(message.contains("uniformly spaced") && message.contains("step 499"), "{message}");
}

#[test]
fn a_tone_at_nyquist_has_no_twin_to_fold_in() {
    // x = A·(−1)ⁿ is the Nyquist tone of an even-length record: one bin, no negative-frequency twin,
    // so the single-sided amplitude reads A there (not 2A).
    let (n, fs, a) = (64, 64.0, 0.7);
    let x: Vec<f64> = (0..n).map(|i| if i % 2 == 0 { a } else { -a }).collect();
    for window in [Window::Hann, Window::FlatTop] {
        let s = amplitude_spectrum(&x, fs, window).unwrap();
        assert_eq!(s.frequency_hz[n / 2], fs / 2.0);
        assert!(rel_err(s.amplitude[n / 2], a) < 1e-12, "{window:?}: {} at Nyquist", s.amplitude[n / 2]);
    }
}

#[test]
fn the_shortest_record_allowed_is_min_samples() {
    let x: Vec<f64> = (0..MIN_SAMPLES).map(|i| (i as f64).sin()).collect();
    assert!(amplitude_spectrum(&x, 8.0, Window::Hann).is_ok(), "{MIN_SAMPLES} samples are enough");
    assert!(matches!(amplitude_spectrum(&x[1..], 8.0, Window::Hann), Err(SpectrumError::TooFewSamples { .. })));
}

/// A ring x(t) = A e^{−σ(t − t₀)} sin(ω_d (t − t₀)) from t₀ on, sampled over a record of `n` samples.
fn ring(n: usize, fs: f64, t0: f64, f_d: f64, sigma: f64, amplitude: f64) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let t = i as f64 / fs - t0;
            if t < 0.0 {
                0.0
            } else {
                amplitude * (-sigma * t).exp() * (2.0 * PI * f_d * t).sin()
            }
        })
        .collect()
}

#[test]
fn the_stroke_settings_read_an_impact_ring_at_its_fourier_magnitude_wherever_it_falls_in_the_record() {
    // A 120 Hz ring (the rocking mode of docs/model.md) damped at σ = 8 /s (ζ ≈ 1 %), placed where
    // a stroke's start impact (0.1 s) and its stop impact (2.1 s) fall in a 3 s record. Its Fourier
    // transform at ω_d is X = A ω_d / ((σ + iω_d)² + ω_d²) = A ω_d / (σ² + 2iσω_d); an amplitude
    // spectrum (2 |DFT| / (N · coherent gain)) of a record of length T reads 2 |X| / T there.
    let settings = shutter_model::analysis::waterfall::WaterfallSettings::stroke();
    assert_eq!((settings.window, settings.record_s), (Window::Uniform, 3.0));
    // The whole stroke from its start: nothing dropped.
    assert_eq!((settings.run, settings.settle_s), (shutter_model::analysis::waterfall::WaterfallRun::Stroke, 0.0));
    let fs = settings.sample_rate_hz;
    let n = (settings.record_s * fs).round() as usize;
    let (f_d, sigma, a) = (120.0, 8.0, 0.02);
    let w_d = 2.0 * PI * f_d;
    let analytic = 2.0 * a * w_d / (sigma * (sigma * sigma + 4.0 * w_d * w_d).sqrt()) / settings.record_s;
    for t0 in [0.1, 2.1] {
        let x = ring(n, fs, t0, f_d, sigma, a);
        let read = amplitude_spectrum(&x, fs, settings.window).unwrap().amplitude_at(f_d);
        assert!(rel_err(read, analytic) < 0.01, "ring at {t0} s: {read} against {analytic}");
        // Hann, as the stroke waterfall used before, weighs the start impact by the taper's foot.
        let hann = amplitude_spectrum(&x, fs, Window::Hann).unwrap().amplitude_at(f_d);
        if t0 == 0.1 {
            assert!(hann < 0.2 * analytic, "Hann reads the start ring at {hann}, the transform says {analytic}");
        }
    }
}

#[test]
fn the_uniform_window_is_a_window_of_ones_with_unit_gain() {
    assert_eq!(Window::Uniform.coefficients(5), vec![1.0; 5]);
    assert_eq!("rectangular".parse::<Window>().unwrap(), Window::Uniform);
    assert_eq!("Uniform".parse::<Window>().unwrap(), Window::Uniform);
    // On a bin, a tone reads its amplitude with it too.
    let fs = 1000.0;
    let read = amplitude_spectrum(&tone(1000, fs, 50.0, 0.3, 0.4), fs, Window::Uniform).unwrap().amplitude_at(50.0);
    assert!(rel_err(read, 0.3) < 1e-12, "{read}");
}

#[test]
fn a_strokes_events_are_where_the_speed_leaves_rest_and_comes_back() {
    // A trapezoid from 0.1 s: 0.2 s up to 1 rad/s, held 1 s, 0.2 s down; sampled at 1 kHz to 2 s.
    let time: Vec<f64> = (0..=2000).map(|i| i as f64 * 1e-3).collect();
    let speed: Vec<f64> = time
        .iter()
        .map(|&t| match t {
            t if t <= 0.1 => 0.0,
            t if t <= 0.3 => (t - 0.1) / 0.2,
            t if t <= 1.3 => 1.0,
            t if t <= 1.5 => (1.5 - t) / 0.2,
            _ => 0.0,
        })
        .collect();
    let (start, stop) = stroke_events(&time, &speed).unwrap();
    assert!((start - 0.1).abs() < 1.5e-3 && (stop - 1.5).abs() < 1.5e-3, "{start} {stop}");
    // Never moving, or not back at rest by the record's end: no events.
    assert_eq!(stroke_events(&time, &vec![0.0; time.len()]), None);
    assert_eq!(stroke_events(&time[..1400], &speed[..1400]), None);
    // Turning backwards counts the same.
    let backwards: Vec<f64> = speed.iter().map(|w| -w).collect();
    assert_eq!(stroke_events(&time, &backwards), Some((start, stop)));
    // "Rest" is within a thousandth of the record's largest |ω|: on a slow start to 1.5 rad/s (1 rad/s
    // per second) the first sample beyond 1.5 mrad/s is at 0.102 s, and the stroke starts one sample
    // before it.
    let slow: Vec<f64> = time.iter().map(|&t| (t - 0.1).clamp(0.0, 1.5) * if t < 1.9 { 1.0 } else { 0.0 }).collect();
    assert_eq!(stroke_events(&time, &slow).map(|(s, _)| s), Some(time[101]));
}

#[test]
fn the_cumulative_rms_ends_at_the_records_rms_and_the_bands_add_up_to_it() {
    // Tones at 4, 50 and 500 Hz (one per decade band, on the 2 Hz grid of 2048-sample segments: a
    // Δf other than 1 Hz, so that the sums must carry it) and noise: each band holds its tone's
    // A/√2, the bands add in quadrature to the total, and the total is the time-domain RMS (Parseval).
    let (n, fs) = (1 << 16, 4096.0);
    let noise = lcg_noise(n, 7);
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            1.0 * (2.0 * PI * 4.0 * t).sin() + 0.3 * (2.0 * PI * 50.0 * t).sin() + 0.1 * (2.0 * PI * 500.0 * t).sin() + 0.01 * noise[i]
        })
        .collect();
    let rms = variance(&x).sqrt();
    for window in [Window::Hann, Window::Uniform] {
        let p = welch_psd(&x, fs, 2048, window).unwrap();
        assert_eq!(p.resolution_hz(), 2.0);
        let cumulative = p.cumulative_rms();
        assert!(rel_err(*cumulative.last().unwrap(), rms) < 0.01, "{window}: {} against {rms}", cumulative.last().unwrap());
        assert!(cumulative.windows(2).all(|w| w[1] >= w[0]), "never falls");
        let bands: Vec<f64> = RMS_BANDS_HZ.iter().map(|(lo, hi)| p.band_rms(*lo, *hi)).collect();
        for (band, tone) in bands.iter().zip([1.0, 0.3, 0.1]) {
            assert!(rel_err(*band, tone / 2f64.sqrt()) < 0.02, "{window}: band {band} against {}", tone / 2f64.sqrt());
        }
        let quadrature = bands.iter().map(|b| b * b).sum::<f64>().sqrt();
        assert!(rel_err(quadrature, *cumulative.last().unwrap()) < 1e-12);
        // A band without bins holds nothing, and prints as 0, not −0.
        let empty = p.band_rms(3000.0, 4000.0);
        assert!(empty == 0.0 && empty.is_sign_positive(), "{empty}");
    }
}
