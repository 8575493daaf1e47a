//! The `TelescopePointing` physics (crates/shutter-model/src/pointing/): exact discretisation of the modal LOS model,
//! jitter time integrals over the exposure window, PSF figures of the blurred Gaussian, validation and
//! state snapshots. Every tolerance says where it comes from.

use shutter_model::pointing::*;
use shutter_model::rotor::drive::SpeedProfile;
use shutter_model::{Parameters, Simulation};
use std::f64::consts::PI;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

/// A one-mode model: f [Hz], ζ, input gain on load `j`, LOS gain `c`; exposure window [start, start + dur].
fn one_mode(f: f64, zeta: f64, j: usize, b: f64, c: [f64; 2], start: f64, dur: f64) -> PointingParameters {
    let mut input_gain = [0.0; 6];
    input_gain[j] = b;
    PointingParameters {
        modes: vec![PointingMode { frequency_hz: f, damping_ratio: zeta, input_gain, los_gain: c }],
        exposure_start_s: start,
        exposure_duration_s: dur,
        ..PointingParameters::default()
    }
}

/// A synthetic load history (sinusoids, a pulse, a drift) as (t, u) samples on a uniform grid.
fn synthetic_loads(n: usize, h: f64, scale: f64) -> Vec<[f64; 6]> {
    (0..=n)
        .map(|i| {
            let t = i as f64 * h;
            let pulse = if (0.1..0.11).contains(&t) { -9.0 } else { 0.0 };
            [
                0.3 * (2.0 * PI * 45.0 * t).sin(),
                pulse + 0.066 * (0.75 * t).cos(),
                0.066 * (0.75 * t).sin() + 0.5 * t,
                1.4 * (-(t - 0.1) * 20.0).exp() * (t > 0.1) as i32 as f64,
                2.7 * (2.0 * PI * 120.0 * t).sin() * (-(t * 30.0)).exp(),
                -1.1 * (2.0 * PI * 98.0 * t + 0.3).cos() + 0.011,
            ]
            .map(|v| v * scale)
        })
        .collect()
}

/// Steps the model through samples `u` on a grid of spacing h, the input linear between samples.
/// Returns the LOS after every step.
fn drive(model: &mut PointingModel, h: f64, u: &[[f64; 6]]) -> Vec<[f64; 2]> {
    let mut out = Vec::with_capacity(u.len());
    for w in u.windows(2) {
        let slope: [f64; 6] = std::array::from_fn(|j| (w[1][j] - w[0][j]) / h);
        model.step(h, &w[0], &slope).unwrap();
        out.push(model.los_arcsec());
    }
    out
}

fn max_abs(v: &[[f64; 2]]) -> f64 {
    v.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()))
}

fn max_abs_cov(c: &[[f64; 2]; 2]) -> f64 {
    c.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()))
}

/// Closed-form free + forced response of η̈ + 2ζωη̇ + ω²η = f (f constant) from (η₀, v₀) after time t.
fn oscillator_constant(omega: f64, zeta: f64, f: f64, eta0: f64, v0: f64, t: f64) -> (f64, f64) {
    let sigma = zeta * omega;
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    let xs = f / (omega * omega);
    let a = eta0 - xs;
    let b = (v0 + sigma * a) / wd;
    let e = (-sigma * t).exp();
    let (s, c) = (wd * t).sin_cos();
    let eta = xs + e * (a * c + b * s);
    let v = e * ((-sigma * a + wd * b) * c + (-sigma * b - wd * a) * s);
    (eta, v)
}

// ---------------------------------------------------------------------------------------------
// Zero input, linearity
// ---------------------------------------------------------------------------------------------

#[test]
fn zero_input_gives_zero_los_zero_jitter_and_the_optics_alone() {
    let p = PointingParameters::default();
    let mut m = PointingModel::new(&p).unwrap();
    let zero = [0.0; 6];
    for i in 0..3000 {
        let h = if i % 3 == 0 { 1e-3 } else { 7e-4 };
        m.step(h, &zero, &zero).unwrap();
        // Exactly zero: every operation is a product with a zero state or load.
        assert_eq!(m.los_arcsec(), [0.0, 0.0]);
    }
    let j = m.jitter();
    assert_eq!(j.mean_arcsec, [0.0; 2]);
    assert_eq!(j.covariance_arcsec2, [[0.0; 2]; 2]);
    assert_eq!((j.rms_x_arcsec, j.rms_y_arcsec), (0.0, 0.0));
    assert!((j.duration_s - m.time_s()).abs() < 1e-12, "window covers the whole run: {}", j.duration_s);
    let psf = m.psf();
    // The optical covariance and back through the root finder: 1e-12 relative.
    assert!((psf.ree80_arcsec - p.optics_ree80_arcsec).abs() <= 1e-12 * p.optics_ree80_arcsec, "{psf:?}");
    assert_eq!(psf.ellipticity, 0.0);
    assert!(psf.ree80_within_budget && psf.ellipticity_within_budget);
}

#[test]
fn the_response_is_linear_in_the_loads() {
    let p = PointingParameters::default();
    let h = 2e-4;
    let n = 6000; // 1.2 s, inside the default window
    let u = synthetic_loads(n, h, 1.0);
    let u2 = synthetic_loads(n, h, 2.0);
    let v: Vec<[f64; 6]> = u.iter().enumerate().map(|(i, x)| x.map(|y| y * (1.0 + (i as f64 * 1e-3).sin()))).collect();
    let uv: Vec<[f64; 6]> = u.iter().zip(&v).map(|(a, b)| std::array::from_fn(|j| a[j] + b[j])).collect();

    let run = |loads: &[[f64; 6]]| {
        let mut m = PointingModel::new(&p).unwrap();
        let los = drive(&mut m, h, loads);
        (los, m.jitter())
    };
    let (l1, j1) = run(&u);
    let (l2, j2) = run(&u2);
    let (lv, _) = run(&v);
    let (luv, juv) = run(&uv);
    let scale = max_abs(&l1);
    assert!(scale > 1e-4, "the loads excite the model: {scale}");
    // Round-off of a linear recursion over 6000 steps: far below 1e-12 of the largest LOS.
    for i in 0..l1.len() {
        for a in 0..2 {
            assert!((l2[i][a] - 2.0 * l1[i][a]).abs() <= 1e-12 * scale, "doubling, step {i}");
            let sup = l1[i][a] + lv[i][a];
            assert!((luv[i][a] - sup).abs() <= 1e-12 * max_abs(&luv), "superposition, step {i}");
        }
    }
    let cs = max_abs_cov(&j1.covariance_arcsec2);
    assert!(cs > 0.0);
    for a in 0..2 {
        for b in 0..2 {
            let d = j2.covariance_arcsec2[a][b] - 4.0 * j1.covariance_arcsec2[a][b];
            assert!(d.abs() <= 1e-12 * 4.0 * cs, "covariance quadruples: {a}{b}");
        }
        assert!((j2.mean_arcsec[a] - 2.0 * j1.mean_arcsec[a]).abs() <= 1e-12 * scale);
    }
    // The jitter is quadratic: the superposed run's covariance is not the sum of the two.
    let (_, jv) = run(&v);
    let sum = j1.covariance_arcsec2[0][0] + jv.covariance_arcsec2[0][0];
    assert!((juv.covariance_arcsec2[0][0] - sum).abs() > 1e-6 * sum);
}

// ---------------------------------------------------------------------------------------------
// Exact discretisation
// ---------------------------------------------------------------------------------------------

/// Step sizes that vary over four decades, including ωh ≪ 1 (Taylor branch) and ωh ≫ 1.
const VARIED_STEPS: [f64; 7] = [1e-4, 3.7e-3, 2.1e-2, 5e-4, 0.11, 1.3e-5, 0.047];

#[test]
fn constant_load_follows_the_closed_form_step_response_over_varied_steps() {
    let (f, zeta, b, u) = (7.0, 0.03, 2.5, 1.3);
    let omega = 2.0 * PI * f;
    let p = one_mode(f, zeta, 4, b, [1.0, 0.0], 0.0, 100.0);
    let mut m = PointingModel::new(&p).unwrap();
    let mut load = [0.0; 6];
    load[4] = u;
    let xs = b * u / (omega * omega);
    let sigma = zeta * omega;
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    let mut steps = 0;
    while m.time_s() < 3.0 {
        m.step(VARIED_STEPS[steps % VARIED_STEPS.len()], &load, &[0.0; 6]).unwrap();
        steps += 1;
        let t = m.time_s();
        let e = (-sigma * t).exp();
        let eta = xs * (1.0 - e * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()));
        let v = xs * omega * omega / wd * e * (wd * t).sin();
        let x = m.modal_state()[0];
        // Each step is exact; what is left is round-off, a few ulps per step of the static deflection.
        assert!((x[0] - eta).abs() <= 1e-12 * xs, "t = {t}: η {} vs {eta}", x[0]);
        assert!((x[1] - v).abs() <= 1e-12 * xs * omega, "t = {t}: η̇ {} vs {v}", x[1]);
        assert_eq!(m.los_arcsec(), [x[0], 0.0]);
    }
    assert!(steps > 50);
}

#[test]
fn ramp_load_follows_the_closed_form_ramp_response_over_varied_steps() {
    // u(t) = k t. Particular solution η_p = (bk/ω²)(t − 2ζ/ω); the homogeneous part cancels
    // η_p(0) = −2ζbk/ω³, η̇_p(0) = bk/ω², which gives (derived here, independently of the model)
    // η = (bk/ω²)[t − 2ζ/ω + e^{−σt}((2ζ/ω) cos ω_d t + ((2ζ² − 1)/ω_d) sin ω_d t)].
    let (f, zeta, b, k) = (11.0, 0.2, 1.7, 4.0);
    let omega = 2.0 * PI * f;
    let p = one_mode(f, zeta, 1, b, [0.0, 2.0], 0.0, 100.0);
    let mut m = PointingModel::new(&p).unwrap();
    let sigma = zeta * omega;
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    let a = b * k / (omega * omega);
    let mut steps = 0;
    while m.time_s() < 2.0 {
        let t0 = m.time_s();
        let mut u0 = [0.0; 6];
        let mut u1 = [0.0; 6];
        u0[1] = k * t0;
        u1[1] = k;
        m.step(VARIED_STEPS[steps % VARIED_STEPS.len()], &u0, &u1).unwrap();
        steps += 1;
        let t = m.time_s();
        let e = (-sigma * t).exp();
        let eta =
            a * (t - 2.0 * zeta / omega + e * (2.0 * zeta / omega * (wd * t).cos() + (2.0 * zeta * zeta - 1.0) / wd * (wd * t).sin()));
        // The response grows like a·t: compare relative to a(t + 1/ω).
        let scale = a * (t + 1.0 / omega);
        let x = m.modal_state()[0];
        assert!((x[0] - eta).abs() <= 1e-12 * scale, "t = {t}: η {} vs {eta}", x[0]);
        assert!((m.los_arcsec()[1] - 2.0 * x[0]).abs() <= 1e-15 * scale);
    }
}

#[test]
fn short_steps_of_a_slow_mode_are_accurate_relative_to_the_response_itself() {
    // ωh ≪ 1: the closed forms ω²G₁ = 1 − g' − 2σg and ω²G₂ = τ − g − 2σG₁ would cancel to a relative
    // error of ~ε/(ωh)² ≈ 1e-9 and ~ε/(ωh)³ ≈ 4e-6 here; the model sums their Taylor series instead.
    // Reference: the Taylor series of the forced ODE itself about t = 0 from rest,
    // (n+2)(n+1)eₙ₊₂ = Fₙ − 2σ(n+1)eₙ₊₁ − ω²eₙ with F₀ = f₀, F₁ = f₁, summed to convergence
    // (ωt ≤ 3e-3: 40 terms are far more than enough).
    let (f, zeta, b) = (0.05, 0.1, 3.0);
    let omega = 2.0 * PI * f;
    let sigma = zeta * omega;
    let p = one_mode(f, zeta, 2, b, [1.0, 0.0], 0.0, 1.0);
    for &(u0, u1) in &[(1.0, 0.0), (0.0, 50.0), (0.7, -20.0)] {
        let mut m = PointingModel::new(&p).unwrap();
        let (f0, f1) = (b * u0, b * u1);
        let mut e = [0.0_f64; 42];
        for n in 0..40 {
            let forcing = [f0, f1].get(n).copied().unwrap_or(0.0);
            e[n + 2] = (forcing - 2.0 * sigma * (n + 1) as f64 * e[n + 1] - omega * omega * e[n]) / ((n + 2) as f64 * (n + 1) as f64);
        }
        for _ in 0..10 {
            let t0 = m.time_s();
            let mut a = [0.0; 6];
            let mut s = [0.0; 6];
            a[2] = u0 + u1 * t0;
            s[2] = u1;
            m.step(1e-3, &a, &s).unwrap();
            let t = m.time_s();
            let eta: f64 = (0..42).map(|n| e[n] * t.powi(n as i32)).sum();
            let v: f64 = (1..42).map(|n| n as f64 * e[n] * t.powi(n as i32 - 1)).sum();
            let x = m.modal_state()[0];
            assert!((x[0] - eta).abs() <= 1e-12 * eta.abs(), "u {u0} + {u1}t, t = {t}: η {} vs {eta}", x[0]);
            assert!((x[1] - v).abs() <= 1e-12 * v.abs(), "u {u0} + {u1}t, t = {t}: η̇ {} vs {v}", x[1]);
        }
    }
}

#[test]
fn one_step_of_a_second_equals_a_thousand_steps_of_a_millisecond() {
    let p = PointingParameters { exposure_start_s: 0.25, exposure_duration_s: 0.6, ..PointingParameters::default() };
    let u0 = [0.3, -2.0, 1.5, 0.4, 2.0, -1.0];
    let u1 = [0.5, 3.0, -1.0, -0.2, -4.0, 1.5];
    let mut fine = PointingModel::new(&p).unwrap();
    for _ in 0..999 {
        let t = fine.time_s();
        let u: [f64; 6] = std::array::from_fn(|j| u0[j] + t * u1[j]);
        fine.step(1e-3, &u, &u1).unwrap();
    }
    // The last step closes exactly on t = 1 (999 sums of 1e-3 are not exactly 0.999).
    let t = fine.time_s();
    let u: [f64; 6] = std::array::from_fn(|j| u0[j] + t * u1[j]);
    fine.step(1.0 - t, &u, &u1).unwrap();
    assert_eq!(fine.time_s(), 1.0);

    let mut coarse = PointingModel::new(&p).unwrap();
    coarse.step(1.0, &u0, &u1).unwrap();

    // Exactness: only round-off of 1000 steps separates the two (≈ 1000 ulps ≈ 2e-13 relative).
    for (k, (a, b)) in fine.modal_state().iter().zip(coarse.modal_state()).enumerate() {
        let omega = 2.0 * PI * p.modes[k].frequency_hz;
        let scale = b[0].abs() + b[1].abs() / omega;
        assert!(scale > 0.0);
        assert!((a[0] - b[0]).abs() <= 1e-12 * scale, "mode {k}: η {} vs {}", a[0], b[0]);
        assert!((a[1] - b[1]).abs() <= 1e-12 * scale * omega, "mode {k}: η̇ {} vs {}", a[1], b[1]);
    }
    let (lf, lc) = (fine.los_arcsec(), coarse.los_arcsec());
    let norm = lc[0].hypot(lc[1]);
    assert!(norm > 1e-3, "the ramp moves the LOS: {norm}");
    for a in 0..2 {
        assert!((lf[a] - lc[a]).abs() <= 1e-12 * norm, "LOS {a}: {} vs {}", lf[a], lc[a]);
    }
    // The jitter integrals: 600 quadratures of 1 ms vs one of 0.6 s (1131 panels), both at round-off;
    // the window [0.25, 0.85] starts and ends inside the single coarse step.
    let (jf, jc) = (fine.jitter(), coarse.jitter());
    assert!((jc.duration_s - 0.6).abs() < 1e-15 && (jf.duration_s - 0.6).abs() < 1e-12);
    let cs = max_abs_cov(&jc.covariance_arcsec2);
    assert!(cs > 0.0);
    for a in 0..2 {
        assert!((jf.mean_arcsec[a] - jc.mean_arcsec[a]).abs() <= 1e-11 * norm);
        for b in 0..2 {
            let d = jf.covariance_arcsec2[a][b] - jc.covariance_arcsec2[a][b];
            assert!(d.abs() <= 1e-10 * cs, "covariance {a}{b}: {d}");
        }
    }
}

#[test]
fn a_mode_driven_at_its_natural_frequency_reaches_the_analytic_amplitude() {
    // η̈ + 2ζωη̇ + ω²η = bA sin ωt: steady amplitude bA/(2ζω²) (|H(iω)| = 1/(2ζω²) exactly at ω_n).
    let (f, zeta, b, amp) = (10.0, 0.05, 3.0, 2.0);
    let c = [0.6, 0.8]; // |C| = 1
    let omega = 2.0 * PI * f;
    let p = one_mode(f, zeta, 1, b, c, 0.0, 1.0);
    let mut m = PointingModel::new(&p).unwrap();
    let period = 1.0 / f;
    let h = period / 2000.0;
    let n = (6.0 / h).round() as usize; // 6 s: the start transient has decayed by e^{−ζω·6} = 6.5e-9
    let input = |i: usize| amp * (omega * i as f64 * h).sin();
    let mut peak = 0.0_f64;
    for i in 0..n {
        let (a, z) = (input(i), input(i + 1));
        let mut u0 = [0.0; 6];
        let mut u1 = [0.0; 6];
        u0[1] = a;
        u1[1] = (z - a) / h;
        m.step(h, &u0, &u1).unwrap();
        if i + 2000 >= n {
            let l = m.los_arcsec();
            peak = peak.max(l[0].hypot(l[1]));
        }
    }
    let expected = b * amp / (2.0 * zeta * omega * omega) * c[0].hypot(c[1]);
    // Amplitude of the steady sinusoid from the state: √(η² + (η̇/ω)²)·|C|.
    let x = m.modal_state()[0];
    let measured = x[0].hypot(x[1] / omega) * c[0].hypot(c[1]);
    let rel = measured / expected - 1.0;
    // The model is exact for the piecewise-linear input it is given; that interpolant of A sin ωt has
    // the fundamental A·sinc²(ωh/2) ≈ A(1 − (ωh)²/12) = A(1 − 8.2e-7) (its other lines lie near
    // multiples of 2000ω, where the mode does not respond). So the amplitude is low by 8.2e-7, to
    // within the 6.5e-9 transient.
    let x2 = omega * h / 2.0;
    let predicted = (x2.sin() / x2).powi(2) - 1.0;
    println!("relative amplitude error {rel:.3e}, predicted {predicted:.3e}");
    assert!(rel.abs() < 1e-3, "within 1e-3 of bA/(2ζω²)·|C|: {rel}");
    assert!((rel - predicted).abs() < 3e-8, "the error is the interpolation's: {rel} vs {predicted}");
    // The sampled peak over the last period agrees too (2000 samples per period: 1 − cos(π/2000) = 1.2e-6).
    assert!((peak / expected - 1.0).abs() < 3e-6, "sampled peak {peak} vs {expected}");
}

// ---------------------------------------------------------------------------------------------
// Jitter statistics
// ---------------------------------------------------------------------------------------------

#[test]
fn jitter_time_integrals_match_a_dense_evaluation_of_the_exact_solution() {
    // Two modes, a constant load on Fy for 0 ≤ t < 0.05 s, then free until 1.2 s; the window
    // [0.0123, 0.8765] starts and ends inside steps.
    let modes = [(5.0, 0.02, 1.5, [1.0, 0.3]), (13.0, 0.05, -2.0, [-0.4, 1.0])];
    let p = PointingParameters {
        modes: modes
            .iter()
            .map(|&(f, z, b, c)| PointingMode { frequency_hz: f, damping_ratio: z, input_gain: [0.0, b, 0.0, 0.0, 0.0, 0.0], los_gain: c })
            .collect(),
        exposure_start_s: 0.0123,
        exposure_duration_s: 0.8765 - 0.0123,
        ..PointingParameters::default()
    };
    let (w0, w1) = (p.exposure_start_s, p.exposure_start_s + p.exposure_duration_s);
    let (t_off, t_end, force) = (0.05, 1.2, 4.0);
    let mut m = PointingModel::new(&p).unwrap();
    let on = [0.0, force, 0.0, 0.0, 0.0, 0.0];
    let loaded_steps = [0.013, 0.017];
    for h in loaded_steps {
        m.step(h, &on, &[0.0; 6]).unwrap();
    }
    m.step(t_off - m.time_s(), &on, &[0.0; 6]).unwrap();
    let free_steps: [f64; 4] = [0.0071, 0.033, 0.0149, 0.052];
    let mut i = 0;
    while m.time_s() < t_end {
        let h = free_steps[i % 4].min(t_end - m.time_s());
        m.step(h, &[0.0; 6], &[0.0; 6]).unwrap();
        i += 1;
    }
    let j = m.jitter();
    assert!((j.duration_s - (w1 - w0)).abs() <= 1e-12, "duration {} vs {}", j.duration_s, w1 - w0);

    // Reference: the closed-form solution sampled densely, composite Simpson on the two smooth pieces
    // [w0, t_off] and [t_off, w1] (η'' jumps at t_off). Error ~ (Ωh)⁴/180 with Ω = 2·2π·13 Hz and
    // h ≈ 9e-6: ~1e-14 relative; the model's quadrature is at round-off, so 1e-9 is generous.
    let los_at = |t: f64| -> [f64; 2] {
        let mut los = [0.0; 2];
        for &(f, z, b, c) in &modes {
            let w = 2.0 * PI * f;
            let eta = if t <= t_off {
                oscillator_constant(w, z, b * force, 0.0, 0.0, t).0
            } else {
                let (e1, v1) = oscillator_constant(w, z, b * force, 0.0, 0.0, t_off);
                oscillator_constant(w, z, 0.0, e1, v1, t - t_off).0
            };
            los[0] += c[0] * eta;
            los[1] += c[1] * eta;
        }
        los
    };
    let simpson = |a: f64, b: f64, n: usize, g: &dyn Fn([f64; 2]) -> f64| -> f64 {
        let h = (b - a) / n as f64;
        let mut s = g(los_at(a)) + g(los_at(b));
        for k in 1..n {
            s += if k % 2 == 1 { 4.0 } else { 2.0 } * g(los_at(a + k as f64 * h));
        }
        s * h / 3.0
    };
    let integral = |g: &dyn Fn([f64; 2]) -> f64| simpson(w0, t_off, 4_000, g) + simpson(t_off, w1, 96_000, g);
    let dur = w1 - w0;
    let mean = [integral(&|l| l[0]) / dur, integral(&|l| l[1]) / dur];
    let cov = [
        [integral(&|l| (l[0] - mean[0]) * (l[0] - mean[0])) / dur, integral(&|l| (l[0] - mean[0]) * (l[1] - mean[1])) / dur],
        [0.0, integral(&|l| (l[1] - mean[1]) * (l[1] - mean[1])) / dur],
    ];
    let cov = [[cov[0][0], cov[0][1]], [cov[0][1], cov[1][1]]];
    let rms = (cov[0][0] + cov[1][1]).sqrt();
    let cs = max_abs_cov(&cov);
    println!("mean {mean:?} vs {:?}\ncov {cov:?} vs {:?}", j.mean_arcsec, j.covariance_arcsec2);
    for a in 0..2 {
        assert!((j.mean_arcsec[a] - mean[a]).abs() <= 1e-9 * (mean[a].abs() + rms), "mean {a}");
        for (b, &reference) in cov[a].iter().enumerate() {
            assert!((j.covariance_arcsec2[a][b] - reference).abs() <= 1e-9 * cs, "covariance {a}{b}");
        }
    }
    assert!((j.rms_x_arcsec - cov[0][0].sqrt()).abs() <= 1e-9 * cov[0][0].sqrt());
    assert!((j.rms_y_arcsec - cov[1][1].sqrt()).abs() <= 1e-9 * cov[1][1].sqrt());
    // A real, correlated 2-D jitter (not degenerate, not diagonal).
    assert!(cov[0][1].abs() > 0.05 * cs && cov[0][0] * cov[1][1] - cov[0][1] * cov[0][1] > 0.01 * cs * cs);
}

#[test]
fn the_window_is_clipped_to_the_simulated_span() {
    let p = one_mode(3.0, 0.1, 0, 1.0, [1.0, 1.0], 0.35, 10.0);
    let mut m = PointingModel::new(&p).unwrap();
    let u = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    // Before the window: nothing counted.
    for _ in 0..3 {
        m.step(0.1, &u, &[0.0; 6]).unwrap();
    }
    assert_eq!(m.jitter().duration_s, 0.0);
    assert_eq!(m.jitter().covariance_arcsec2, [[0.0; 2]; 2]);
    // A step from 0.3 to 0.425 covers 0.075 s of the window.
    m.step(0.125, &u, &[0.0; 6]).unwrap();
    assert!((m.jitter().duration_s - (m.time_s() - 0.35)).abs() <= 1e-15);
    for _ in 0..10 {
        m.step(0.0625, &u, &[0.0; 6]).unwrap();
    }
    // The window extends past the end: covered = simulated end − start.
    assert!((m.jitter().duration_s - (m.time_s() - 0.35)).abs() <= 1e-12);
    // LOS x = LOS y here: the covariance is rank one, equal entries.
    let c = m.jitter().covariance_arcsec2;
    assert!(c[0][0] > 0.0 && (c[0][0] - c[1][1]).abs() <= 1e-15 * c[0][0] && (c[0][1] - c[0][0]).abs() <= 1e-14 * c[0][0]);

    // A short window [0.35, 0.36] inside one step of [0.3, 0.6] is counted exactly.
    let p = one_mode(3.0, 0.1, 0, 1.0, [1.0, 0.0], 0.35, 0.01);
    let mut m = PointingModel::new(&p).unwrap();
    m.step(0.3, &u, &[0.0; 6]).unwrap();
    m.step(0.3, &u, &[0.0; 6]).unwrap();
    assert!((m.jitter().duration_s - 0.01).abs() <= 1e-15, "{}", m.jitter().duration_s);
}

// ---------------------------------------------------------------------------------------------
// PSF figures
// ---------------------------------------------------------------------------------------------

fn rotate(cov: [[f64; 2]; 2], phi: f64) -> [[f64; 2]; 2] {
    let (s, c) = phi.sin_cos();
    let r = [[c, -s], [s, c]];
    let mut out = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            for k in 0..2 {
                for l in 0..2 {
                    out[i][j] += r[i][k] * cov[k][l] * r[j][l];
                }
            }
        }
    }
    out
}

/// Energy of N(0, cov) inside radius R by direct 2-D integration of the density in polar coordinates:
/// periodic trapezoid in θ (512 points: exponentially convergent for this smooth periodic integrand)
/// and composite Simpson in r (4000 intervals: error ~ (R/4000)⁴ ≈ 1e-14 of the integral).
fn ee_polar_reference(cov: [[f64; 2]; 2], radius: f64) -> f64 {
    let det = cov[0][0] * cov[1][1] - cov[0][1] * cov[1][0];
    let inv = [[cov[1][1] / det, -cov[0][1] / det], [-cov[1][0] / det, cov[0][0] / det]];
    let norm = 1.0 / (2.0 * PI * det.sqrt());
    let ring = |r: f64| -> f64 {
        let n = 512;
        let mut s = 0.0;
        for k in 0..n {
            let th = 2.0 * PI * k as f64 / n as f64;
            let (x, y) = (r * th.cos(), r * th.sin());
            let q = inv[0][0] * x * x + (inv[0][1] + inv[1][0]) * x * y + inv[1][1] * y * y;
            s += (-0.5 * q).exp();
        }
        norm * r * s * 2.0 * PI / n as f64
    };
    let n = 4000;
    let h = radius / n as f64;
    let mut s = ring(0.0) + ring(radius);
    for k in 1..n {
        s += if k % 2 == 1 { 4.0 } else { 2.0 } * ring(k as f64 * h);
    }
    s * h / 3.0
}

#[test]
fn circular_gaussian_closed_forms() {
    let k80 = (-2.0 * 0.2_f64.ln()).sqrt();
    for &sigma in &[1e-3, 0.0836, 1.0, 7.5] {
        let cov = [[sigma * sigma, 0.0], [0.0, sigma * sigma]];
        let r = encircled_energy_radius(cov, 0.8);
        assert!((r - sigma * k80).abs() <= 1e-12 * sigma * k80, "σ {sigma}: {r} vs {}", sigma * k80);
        for &x in &[0.1, 0.7, 1.3, 2.0, 3.5] {
            let rr = x * sigma;
            let ee = encircled_energy(cov, rr);
            let exact = 1.0 - (-rr * rr / (2.0 * sigma * sigma)).exp();
            assert!((ee - exact).abs() <= 1e-14, "σ {sigma}, R {rr}: {ee} vs {exact}");
        }
        assert_eq!(ellipticity(cov), 0.0);
    }
    // The optical covariance inverts R_EE80.
    let o = optical_covariance(0.15);
    assert!((encircled_energy_radius(o, 0.8) - 0.15).abs() <= 1e-12 * 0.15);
    assert!((encircled_energy(o, 0.15) - 0.8).abs() <= 1e-14);
    assert_eq!(o[0][1], 0.0);
}

#[test]
fn elliptical_gaussian_against_a_direct_2d_integration() {
    let cov = [[4.0, 1.2], [1.2, 1.0]];
    for &r in &[0.5, 1.5, 3.0, 5.0] {
        let ee = encircled_energy(cov, r);
        let reference = ee_polar_reference(cov, r);
        assert!((ee - reference).abs() <= 1e-10, "R {r}: {ee} vs {reference}");
    }
    // R_EE for fractions on both sides of 1 − e^(−1/2) ≈ 0.39, where the bracket's factor
    // √(−2 ln(1 − fraction)) passes 1.
    for fraction in [0.8, 0.2, 0.05] {
        let r = encircled_energy_radius(cov, fraction);
        let ee = ee_polar_reference(cov, r);
        assert!((ee - fraction).abs() <= 1e-10, "EE(R_EE{fraction}) by direct integration: {ee}");
    }
    let r80 = encircled_energy_radius(cov, 0.8);
    // And R80 is strictly between the circular radii of the two eigenvalues.
    let (l1, l2) = (2.5 + (2.25_f64 + 1.44).sqrt(), 2.5 - (2.25_f64 + 1.44).sqrt());
    let k80 = (-2.0 * 0.2_f64.ln()).sqrt();
    assert!(r80 > l2.sqrt() * k80 && r80 < l1.sqrt() * k80);
    // Not the circular shortcut of the mean variance: that one is off by percent.
    let shortcut = (2.5_f64).sqrt() * k80;
    assert!((r80 / shortcut - 1.0).abs() > 0.005, "{r80} vs shortcut {shortcut}");
}

#[test]
fn ellipticity_and_rotation_invariance() {
    let d = [[4.0, 0.0], [0.0, 1.0]];
    assert!((ellipticity(d) - 0.6).abs() <= 1e-15);
    let r0 = encircled_energy_radius(d, 0.8);
    for &phi in &[0.3, 0.7, PI / 4.0, 2.0, -1.1] {
        let c = rotate(d, phi);
        assert!(c[0][1].abs() > 0.1, "φ {phi}: the rotated covariance is not diagonal");
        assert!((ellipticity(c) - 0.6).abs() <= 1e-12, "φ {phi}: {}", ellipticity(c));
        let r = encircled_energy_radius(c, 0.8);
        assert!((r - r0).abs() <= 1e-12 * r0, "φ {phi}: {r} vs {r0}");
    }
}

#[test]
fn degenerate_and_extreme_ellipses() {
    // A line PSF (σ₂ = 0): R80 is the 1-D two-sided 80 % point, z₀.₉ = 1.2815515655446004 σ₁.
    let z90 = 1.281_551_565_544_600_4;
    let r = encircled_energy_radius([[1.0, 0.0], [0.0, 0.0]], 0.8);
    // The Newton iteration ends on its last step, so the root is at round-off (a few ulps).
    assert!((r - z90).abs() <= 4.0 * f64::EPSILON * z90, "line: {r} against {z90}, {:e} off", r - z90);
    // Aspect ratio 1e4: within O(σ₂²/σ₁²) = 1e-8 of the line.
    let r = encircled_energy_radius([[1.0, 0.0], [0.0, 1e-8]], 0.8);
    assert!((r / z90 - 1.0).abs() <= 1e-7, "aspect 1e4: {r}");
    assert_eq!(encircled_energy_radius([[0.0, 0.0], [0.0, 0.0]], 0.8), 0.0);
    assert!(encircled_energy_radius([[1.0, 0.0], [0.0, -1.0]], 0.8).is_nan());
    assert!(encircled_energy_radius([[1.0, 0.0], [0.0, 1.0]], 1.0).is_nan());
    assert!(encircled_energy_radius([[1.0, 0.0], [0.0, 1.0]], 0.0).is_nan());
    assert!(encircled_energy_radius([[f64::INFINITY, 0.0], [0.0, 1.0]], 0.8).is_nan());
    assert!(encircled_energy([[1.0, 0.0], [0.0, f64::INFINITY]], 1.0).is_nan());
    assert!(encircled_energy([[f64::NAN, 0.0], [0.0, 1.0]], 1.0).is_nan());
    assert_eq!(encircled_energy([[1.0, 0.0], [0.0, 1.0]], 0.0), 0.0);
}

// ---------------------------------------------------------------------------------------------
// Validation, snapshots
// ---------------------------------------------------------------------------------------------

#[test]
fn validation_errors_name_the_parameter_and_the_range() {
    let base = PointingParameters::default();
    let msg = |f: &dyn Fn(&mut PointingParameters)| {
        let mut p = base.clone();
        f(&mut p);
        let e = p.validate().unwrap_err();
        assert_eq!(PointingModel::new(&p).unwrap_err(), e);
        e.to_string()
    };
    assert_eq!(msg(&|p| p.modes[0].frequency_hz = 0.0), "mode[1].frequency = 0 is out of range: allowed 1e-6 ≤ value ≤ 100000 (Hz)");
    assert!(msg(&|p| p.modes[2].frequency_hz = 2e5).starts_with("mode[3].frequency = 200000 is out of range"));
    assert!(msg(&|p| p.modes[0].frequency_hz = f64::NAN).starts_with("mode[1].frequency = NaN"));
    assert_eq!(
        msg(&|p| p.modes[1].damping_ratio = 1.5),
        "mode[2].damping_ratio = 1.5 is out of range: allowed 0 ≤ value < 1 (underdamped modes only)"
    );
    assert!(msg(&|p| p.modes[1].damping_ratio = 1.0).starts_with("mode[2].damping_ratio = 1 is out of range"));
    assert!(msg(&|p| p.modes[3].damping_ratio = -0.1).starts_with("mode[4].damping_ratio = -0.1"));
    assert!(msg(&|p| p.modes[0].input_gain[4] = f64::INFINITY).starts_with("mode[1].input_gain_My = inf is out of range"));
    assert!(msg(&|p| p.modes[1].los_gain[1] = f64::NAN).starts_with("mode[2].los_gain_y = NaN is out of range"));
    assert!(msg(&|p| p.modes.clear()).contains("modes = 0 modes is out of range: allowed 1 ≤ number of modes ≤ 10000"));
    assert!(msg(&|p| p.modes = vec![base.modes[0].clone(); 10_001]).starts_with("modes = 10001 modes"));
    assert!(msg(&|p| p.damping_scale = -1.0).starts_with("structure.damping_scale = -1 is out of range: allowed 0 ≤ value"));
    // The default's most damped mode has ζ = 0.7: a scale that takes it to 1 or above is refused.
    assert!(msg(&|p| p.damping_scale = 1.0 / 0.7).starts_with(
        "structure.damping_scale = 1.4285714285714286 is out of range: allowed 0 ≤ value < 1.4285714285714286 (mode[1].damping_ratio 0.7"
    ));
    assert!(msg(&|p| p.exposure_start_s = -1.0).starts_with("exposure.start = -1 is out of range: allowed 0 ≤ value"));
    assert!(msg(&|p| p.exposure_duration_s = 0.0).starts_with("exposure.duration = 0 is out of range: allowed 0 < value"));
    assert!(msg(&|p| p.optics_ree80_arcsec = 0.0).starts_with("optics.ree80 = 0 is out of range"));
    assert!(msg(&|p| p.budget_ree80_arcsec = -0.17).starts_with("budget.ree80 = -0.17 is out of range"));
    assert!(msg(&|p| p.budget_ellipticity = f64::NAN).starts_with("budget.ellipticity = NaN is out of range"));
    base.validate().unwrap();

    // Steps and inputs.
    let mut m = PointingModel::new(&base).unwrap();
    let z = [0.0; 6];
    assert_eq!(m.step(0.0, &z, &z).unwrap_err().to_string(), "step size h = 0 s is out of range: allowed 0 < h, finite");
    assert!(m.step(f64::NAN, &z, &z).is_err() && m.step(-1e-3, &z, &z).is_err());
    let mut bad = z;
    bad[1] = f64::NAN;
    assert_eq!(m.step(1e-3, &bad, &z).unwrap_err().to_string(), "input Fy = NaN is not finite");
    let mut bad = z;
    bad[5] = f64::INFINITY;
    assert_eq!(m.step(1e-3, &z, &bad).unwrap_err().to_string(), "input der(Mz) = inf is not finite");
    assert_eq!(m.time_s(), 0.0, "a refused step changes nothing");
    // Overflow is refused and leaves the state alone.
    let huge = [1e308; 6];
    assert!(matches!(m.step(1.0, &huge, &huge), Err(PointingError::NonFiniteState { .. })));
    assert_eq!(m.time_s(), 0.0);
    assert_eq!(m.los_arcsec(), [0.0, 0.0]);
}

#[test]
fn snapshot_and_restore_continue_bit_identically() {
    let p = PointingParameters { exposure_start_s: 0.05, exposure_duration_s: 0.3, ..PointingParameters::default() };
    let h = 1e-3;
    let u = synthetic_loads(600, h, 1.0);
    let mut a = PointingModel::new(&p).unwrap();
    drive(&mut a, h, &u[..=250]);
    let snap = a.snapshot();
    let json = serde_json::to_string(&snap).unwrap();
    let back: PointingSnapshot = serde_json::from_str(&json).unwrap();
    assert_eq!(back, snap, "JSON round trip is exact");

    // Continue the original; continue a fresh model restored from the JSON copy; and rewind the
    // original itself (its step cache is warm, the fresh one's is cold: results must not depend on it).
    let la = drive(&mut a, h, &u[250..]);
    let (ja, sa) = (a.jitter(), a.snapshot());
    let mut b = PointingModel::new(&p).unwrap();
    b.restore(&back).unwrap();
    let lb = drive(&mut b, h, &u[250..]);
    assert_eq!(la, lb);
    assert_eq!(b.jitter(), ja);
    assert_eq!(b.snapshot(), sa);
    assert_eq!(b.psf(), a.psf());
    a.restore(&snap).unwrap();
    let la2 = drive(&mut a, h, &u[250..]);
    assert_eq!(la, la2);
    assert_eq!(a.snapshot(), sa);
    assert!(ja.duration_s > 0.29, "the continuation crossed the window: {}", ja.duration_s);

    // A snapshot of another model is refused by name.
    let one = PointingModel::new(&one_mode(5.0, 0.1, 0, 1.0, [1.0, 0.0], 0.0, 1.0)).unwrap();
    let e = a.restore(&one.snapshot()).unwrap_err().to_string();
    assert_eq!(e, "state snapshot: it has 1 modes, the model has 4");
    let mut broken = snap.clone();
    broken.modal_state[2][1] = f64::NAN;
    assert!(a.restore(&broken).is_err());
}

// ---------------------------------------------------------------------------------------------
// The default stroke through the default modes
// ---------------------------------------------------------------------------------------------

#[test]
fn the_default_stroke_gives_milliarcsecond_jitter_within_budget() {
    let sp = Parameters::default();
    let mut sim = Simulation::new(&sp, SpeedProfile::trapezoid(&sp.drive)).unwrap();
    let dt = 1e-4;
    let series = sim.run_sampled(2.42, dt).unwrap();
    let loads: Vec<[f64; 6]> = series
        .samples
        .iter()
        .map(|o| [o.force_n[0], o.force_n[1], o.force_n[2], o.moment_n_m[0], o.moment_n_m[1], o.moment_n_m[2]])
        .collect();
    let p = PointingParameters::default();
    let mut m = PointingModel::new(&p).unwrap();
    let mut peak = 0.0_f64;
    for (w, t) in loads.windows(2).zip(series.time_s.windows(2)) {
        let h = t[1] - t[0];
        let slope: [f64; 6] = std::array::from_fn(|j| (w[1][j] - w[0][j]) / h);
        m.step(h, &w[0], &slope).unwrap();
        let l = m.los_arcsec();
        peak = peak.max(l[0].hypot(l[1]));
    }
    let j = m.jitter();
    let psf = m.psf();
    println!("peak LOS {peak:.3e}″, {j:?}\n{psf:?}");
    assert!((j.duration_s - 2.42).abs() < 1e-9);
    // The jitter against the modal equations integrated here independently (RK4 at a fifth of the
    // sample step, Simpson's rule for the window integrals): the model's exact discretisation must
    // agree to the reference's own error, about 1e-9 (RK4 at ωh ≤ 0.04, the 300 Hz mode): 1e-8.
    let reference = jitter_by_rk4(&p, &loads, dt);
    for (axis, (got, want)) in [(j.rms_x_arcsec, reference[0]), (j.rms_y_arcsec, reference[1])].into_iter().enumerate() {
        assert!((got - want).abs() <= 1e-8 * want, "axis {axis}: rms {got}″ against {want}″ integrated independently");
    }
    // docs/chain.md's word for it: milliarcsecond jitter (1–10 mas per axis), peaks under 30 mas.
    for rms in [j.rms_x_arcsec, j.rms_y_arcsec] {
        assert!((1e-3..1e-2).contains(&rms), "rms {rms}″");
    }
    assert!(peak > 1e-3 && peak < 3e-2, "peak {peak}″");
    // Inside the budget, and the figures are those of optics + jitter covariance.
    assert!(psf.ree80_within_budget && psf.ellipticity_within_budget);
    assert!(psf.ree80_arcsec > p.optics_ree80_arcsec && psf.ellipticity > 0.0);
    let o = optical_covariance(p.optics_ree80_arcsec);
    let c = j.covariance_arcsec2;
    let total = [[o[0][0] + c[0][0], c[0][1]], [c[1][0], o[1][1] + c[1][1]]];
    assert_eq!(psf.ree80_arcsec, encircled_energy_radius(total, 0.8));
    assert_eq!(psf.ellipticity, ellipticity(total));
    // A budget tighter than the result fails.
    let strict =
        PointingParameters { budget_ree80_arcsec: psf.ree80_arcsec * (1.0 - 1e-9), budget_ellipticity: psf.ellipticity * 0.5, ..p };
    let mut m2 = PointingModel::new(&strict).unwrap();
    m2.restore(&m.snapshot()).unwrap();
    let f2 = m2.psf();
    assert!(!f2.ree80_within_budget && !f2.ellipticity_within_budget);
}

/// RMS of LOS x and y over the whole record, from the modal equations of `p` driven by `loads`
/// (samples every `dt`, straight lines between them), integrated by classical RK4 with five steps
/// per sample and the window integrals by Simpson's rule over those steps. Written from the model's
/// equations only: η̈ + 2ζω η̇ + ω² η = b·u, LOS = Σ C η.
fn jitter_by_rk4(p: &PointingParameters, loads: &[[f64; 6]], dt: f64) -> [f64; 2] {
    const SUB: usize = 4; // even, for Simpson
    let h = dt / SUB as f64;
    let mut eta: Vec<[f64; 2]> = vec![[0.0; 2]; p.modes.len()];
    let los = |eta: &[[f64; 2]]| -> [f64; 2] {
        let mut l = [0.0; 2];
        for (m, e) in p.modes.iter().zip(eta) {
            l[0] += m.los_gain[0] * e[0];
            l[1] += m.los_gain[1] * e[0];
        }
        l
    };
    let mut samples: Vec<[f64; 2]> = vec![los(&eta)];
    for w in loads.windows(2) {
        for s in 0..SUB {
            let t0 = s as f64 * h;
            let force =
                |t: f64, m: &PointingMode| -> f64 { (0..6).map(|j| m.input_gain[j] * (w[0][j] + (w[1][j] - w[0][j]) * t / dt)).sum() };
            for (m, e) in p.modes.iter().zip(eta.iter_mut()) {
                let omega = 2.0 * std::f64::consts::PI * m.frequency_hz;
                let rhs = |t: f64, y: [f64; 2]| [y[1], force(t, m) - 2.0 * m.damping_ratio * omega * y[1] - omega * omega * y[0]];
                let k1 = rhs(t0, *e);
                let k2 = rhs(t0 + h / 2.0, [e[0] + h / 2.0 * k1[0], e[1] + h / 2.0 * k1[1]]);
                let k3 = rhs(t0 + h / 2.0, [e[0] + h / 2.0 * k2[0], e[1] + h / 2.0 * k2[1]]);
                let k4 = rhs(t0 + h, [e[0] + h * k3[0], e[1] + h * k3[1]]);
                for i in 0..2 {
                    e[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
            samples.push(los(&eta));
        }
    }
    let simpson = |f: &dyn Fn(&[f64; 2]) -> f64| -> f64 {
        let n = samples.len() - 1;
        let mut sum = f(&samples[0]) + f(&samples[n]);
        for (k, s) in samples.iter().enumerate().take(n).skip(1) {
            sum += if k % 2 == 1 { 4.0 } else { 2.0 } * f(s);
        }
        sum * h / 3.0
    };
    let duration = (samples.len() - 1) as f64 * h;
    let mean = [simpson(&|l| l[0]) / duration, simpson(&|l| l[1]) / duration];
    [0, 1].map(|a| (simpson(&|l| (l[a] - mean[a]).powi(2)) / duration).sqrt())
}

// ---------------------------------------------------------------------------------------------
// Edges the campaign found unguarded
// ---------------------------------------------------------------------------------------------

/// A snapshot that puts a model's modes at `state` at t = `time_s`, nothing integrated yet.
fn at_state(time_s: f64, state: Vec<[f64; 2]>) -> PointingSnapshot {
    PointingSnapshot { time_s, modal_state: state, window_duration_s: 0.0, window_mean_arcsec: [0.0; 2], window_m2: [[0.0; 2]; 2] }
}

#[test]
fn the_limits_of_the_parameters_are_where_the_messages_say() {
    let base = PointingParameters::default();
    let with = |f: &dyn Fn(&mut PointingParameters)| {
        let mut p = base.clone();
        f(&mut p);
        p.validate()
    };
    assert!(with(&|p| p.modes = vec![base.modes[0].clone(); MAX_MODES]).is_ok(), "64 modes are allowed");
    // The window's end must be finite: 1e308 + 1e308 overflows; 1e200 + 1e200 does not.
    let e = with(&|p| (p.exposure_start_s, p.exposure_duration_s) = (1e308, 1e308)).unwrap_err().to_string();
    assert!(e.starts_with("exposure.duration = 1e308 is out of range: allowed exposure.start + value finite"), "{e}");
    assert!(with(&|p| (p.exposure_start_s, p.exposure_duration_s) = (1e200, 1e200)).is_ok());
    let p = one_mode(7.0, 0.2, 3, 2.0, [0.5, -0.25], 0.1, 0.2);
    assert_eq!(PointingModel::new(&p).unwrap().parameters(), &p, "the model keeps the parameters it was made from");
}

#[test]
fn a_large_static_offset_does_not_cancel_the_jitter() {
    // One undamped 10 Hz mode held at a static deflection S = 1000 by a constant load, released
    // from S + a (a = 1e-3): η = S + a cos ωt. One step covers the whole window of ten periods
    // (63 quadrature panels), so the mean is S and the variance a²/2 exactly. Summed about zero
    // instead of about the LOS at the window's start, S² would cancel against the mean square and
    // leave 4e-4 of the variance; shifted, the error is the round-off of η itself, 1e-13·S.
    let (f, s, a) = (10.0, 1e3, 1e-3);
    let omega = 2.0 * PI * f;
    let p = one_mode(f, 0.0, 0, 1.0, [1.0, 0.0], 0.0, 1.0);
    let mut m = PointingModel::new(&p).unwrap();
    m.restore(&at_state(0.0, vec![[s + a, 0.0]])).unwrap();
    let u = [omega * omega * s, 0.0, 0.0, 0.0, 0.0, 0.0];
    m.step(1.0, &u, &[0.0; 6]).unwrap();
    let j = m.jitter();
    assert_eq!(j.duration_s, 1.0);
    assert!((j.mean_arcsec[0] - s).abs() < 1e-12 * s, "mean {}", j.mean_arcsec[0]);
    let rms = a / 2f64.sqrt();
    assert!((j.rms_x_arcsec - rms).abs() < 1e-7 * rms, "RMS {} against a/√2 = {rms}", j.rms_x_arcsec);
    assert!((m.modal_state()[0][0] - (s + a)).abs() < 1e-12 * s, "ten periods bring the mode back: {:?}", m.modal_state());
}

#[test]
fn steps_that_touch_the_window_at_one_instant_add_nothing() {
    // Window [0.5, 1.0] and steps of 0.25 s: one step ends exactly where the window starts, one
    // starts exactly where it ends. Those add no time (and no 0/0) to the statistics.
    let p = one_mode(3.0, 0.05, 1, 1.0, [1.0, 1.0], 0.5, 0.5);
    let mut m = PointingModel::new(&p).unwrap();
    let u = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
    for k in 0..6 {
        m.step(0.25, &u, &[0.0; 6]).unwrap_or_else(|e| panic!("step {k} from t = {}: {e}", m.time_s()));
        let covered = (m.time_s().min(1.0) - 0.5).max(0.0);
        assert_eq!(m.jitter().duration_s, covered, "after step {k}");
    }
}

#[test]
fn a_step_too_long_for_the_window_quadrature_is_refused_with_its_figures() {
    // A 100 Hz mode: ω = 628.3 rad/s, so at most 2e4 panels allow steps of 2e4/ω = 31.83 s inside
    // the window (here [10, 1010] s).
    let p = one_mode(100.0, 0.01, 0, 1.0, [1.0, 0.0], 10.0, 1e3);
    let omega = 2.0 * PI * 100.0;
    let mut m = PointingModel::new(&p).unwrap();
    let z = [0.0; 6];
    m.step(10.0, &z, &z).unwrap(); // before the window: no quadrature
    m.step(30.0, &z, &z).unwrap(); // 18,850 panels
    let exact = 19_999.5 / omega; // ⌈h·ω⌉ = 20,000 panels: the most allowed
    m.step(exact, &z, &z).unwrap();
    let t = m.time_s();
    match m.step(40.0, &z, &z) {
        Err(PointingError::StepTooLong { window_s, panels, max_step_s }) => {
            assert!((window_s - 40.0).abs() < 1e-12, "window_s {window_s}");
            assert_eq!(panels, (40.0 * omega).ceil());
            assert!((max_step_s - MAX_QUADRATURE_PANELS / omega).abs() < 1e-12, "max_step_s {max_step_s}");
        }
        other => panic!("a 40 s step in the window needs 25,133 panels and must be refused: {other:?}"),
    }
    assert_eq!(m.time_s(), t, "the refused step changed nothing");
}

#[test]
fn non_finite_states_and_moments_are_refused_and_the_state_kept() {
    // A velocity that overflows while the displacement stays finite: the fastest mode (1e5 Hz,
    // ω² = 3.9e11) from η = 1e307 for 1 ns gives η̇ = −ω²·h·η = −4e309.
    let fast = one_mode(MAX_FREQUENCY_HZ, 0.0, 0, 1.0, [1.0, 0.0], 100.0, 1.0);
    let mut m = PointingModel::new(&fast).unwrap();
    m.restore(&at_state(0.0, vec![[1e307, 0.0]])).unwrap();
    assert!(matches!(m.step(1e-9, &[0.0; 6], &[0.0; 6]), Err(PointingError::NonFiniteState { .. })));
    assert_eq!((m.time_s(), m.modal_state()), (0.0, vec![[1e307, 0.0]]));
    // Moments that overflow while the state and the mean stay finite: a LOS of 1e200 arcsec moving
    // by 2e197 over the step squares past f64's range.
    let wide = one_mode(1.0, 0.0, 0, 1.0, [1e200, 0.0], 0.0, 1.0);
    let mut m = PointingModel::new(&wide).unwrap();
    m.restore(&at_state(0.0, vec![[1.0, 0.0]])).unwrap();
    assert!(matches!(m.step(0.01, &[0.0; 6], &[0.0; 6]), Err(PointingError::NonFiniteState { .. })));
    assert_eq!((m.time_s(), m.jitter().duration_s), (0.0, 0.0));
}

#[test]
fn snapshots_with_negative_times_are_refused() {
    let p = one_mode(5.0, 0.1, 0, 1.0, [1.0, 0.0], 0.0, 1.0);
    let mut m = PointingModel::new(&p).unwrap();
    let with = |time_s: f64, window_duration_s: f64| PointingSnapshot { window_duration_s, ..at_state(time_s, vec![[0.0, 0.0]]) };
    m.restore(&with(0.0, 0.0)).expect("the start is a valid state");
    for (t, d) in [(-1.0, 0.0), (0.0, -1.0), (-1.0, -1.0)] {
        let e = m.restore(&with(t, d)).unwrap_err().to_string();
        assert!(e.contains("must not be negative"), "time {t}, window {d}: {e}");
    }
}
