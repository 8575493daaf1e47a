//! The checks of docs/model.md §11 and the closed forms of §2, §8 and §10, each with its tolerance and why.

use shutter_model::analysis::modes;
use shutter_model::analysis::spectrum::{amplitude_spectrum, Window};
use shutter_model::rotor::bearing::{cage_ratio, contact_hertz_constant, series_hertz_constant, BallSet};
use shutter_model::rotor::drive::SpeedProfile;
use shutter_model::rotor::dynamics::{ShutterModel, State, ANGLE};
use shutter_model::rotor::outputs::channel_index;
use shutter_model::rotor::parameters::{Arrangement, CageFormula, Parameters, SolverMethod};
use shutter_model::{Simulation, TimeSeries};
use std::f64::consts::PI;

mod common;
use common::{bearing_force_by_hand, bearing_potential_by_hand, hertz_by_hand, preload_deflection_by_hand};

fn run(p: &Parameters, profile: SpeedProfile, t_end: f64, dt: f64) -> TimeSeries {
    let mut sim = Simulation::new(p, profile).expect("valid parameters");
    sim.run_sampled(t_end, dt).expect("integration succeeds")
}

fn column(series: &TimeSeries, name: &str) -> Vec<f64> {
    series.channel(channel_index(name).unwrap_or_else(|| panic!("no channel {name}")))
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Model parameters with every forcing switched off (no blade, cage imbalance or gravity).
fn unforced() -> Parameters {
    let mut p = Parameters::default();
    // The default totals m, I₁, I₂, I_p with the centre of mass at O: no blade mass to be out of
    // balance (docs/model.md §3).
    common::rotor_at_o(&mut p, 1.5, 0.0365, 0.0547, 0.0183);
    p.bearing.cage_imbalance = 0.0;
    p
}

// ---- closed forms of §2, §8 and the reference figures of §10 ------------------------------------

#[test]
fn hertz_constants_and_derived_values_match_closed_forms_and_model_md() {
    let p = Parameters::default();
    let set = BallSet::new(&p.bearing);
    let d = set.properties();
    let (kii, kio, kb) = hertz_by_hand(&p.bearing);
    // Same formulas, different code: agreement to round-off.
    assert!(relative(d.hertz.inner, kii) < 1e-12 && relative(d.hertz.outer, kio) < 1e-12);
    assert!(relative(d.hertz.ball, kb) < 1e-12);
    assert!(relative(series_hertz_constant(kii, kio), kb) < 1e-12);
    // docs/model.md §10 prints three significant digits (some truncated rather than rounded): 0.5 %.
    let printed = |value: f64, quoted: f64| relative(value, quoted) < 5e-3;
    assert!(printed(d.hertz.inner, 2.00e10), "k_ii = {}", d.hertz.inner);
    assert!(printed(d.hertz.outer, 1.84e10), "k_io = {}", d.hertz.outer);
    assert!(printed(d.hertz.ball, 6.78e9), "K_b = {}", d.hertz.ball);
    assert!(printed(d.ball_preload_n, 19.3), "Q0 = {}", d.ball_preload_n);
    assert!(printed(d.preload_deflection_m, 2.01e-6), "δ0 = {}", d.preload_deflection_m);
    assert!(printed(d.ball_stiffness_n_per_m, 1.44e7), "k_b = {}", d.ball_stiffness_n_per_m);
    assert!(printed(d.pair_axial_stiffness_n_per_m, 1.93e7));
    assert!(printed(d.pair_radial_stiffness_n_per_m, 1.34e8));
    assert!(printed(d.pair_tilt_stiffness_n_m_per_rad, 2.07e4));

    // Preload closed forms (§2) from the hand-computed K_b.
    let alpha = p.bearing.contact_angle;
    let q0 = p.bearing.preload / (10.0 * alpha.sin());
    let delta0 = (q0 / kb).powf(2.0 / 3.0);
    let kball = 1.5 * kb.powf(2.0 / 3.0) * q0.cbrt();
    assert!(relative(d.ball_preload_n, q0) < 1e-12);
    assert!(relative(d.preload_deflection_m, delta0) < 1e-12);
    assert!(relative(d.ball_stiffness_n_per_m, kball) < 1e-12);
    // k_b is the slope of the Hertz law at Q0: check by a central difference of K δ^1.5.
    let h = 1e-4 * delta0;
    let slope = kb * ((delta0 + h).powf(1.5) - (delta0 - h).powf(1.5)) / (2.0 * h);
    assert!(relative(slope, kball) < 1e-7, "difference error O(h²) ≈ 1e-9");
    // A user-given K_b replaces the derived one.
    let mut given = p.bearing.clone();
    given.hertz_constant = 5e9;
    assert_eq!(BallSet::new(&given).properties().hertz.ball, 5e9);
    // The contact formula with equal radii (a sphere on a plane of radius ∞ ≈ huge) stays finite.
    assert!(contact_hertz_constant(1e-3, 1e-3, 2e11).is_finite());
}

#[test]
fn linear_stiffness_matrix_has_the_pair_closed_forms() {
    let p = Parameters::default();
    let model = ShutterModel::new(&p).unwrap();
    let d = model.balls().properties().clone();
    let alpha = p.bearing.contact_angle;
    let z = p.bearing.balls as f64;
    let kb = d.ball_stiffness_n_per_m;
    let lambda = (p.bearing.pitch_diameter / 2.0) * alpha.sin() + (p.bearing.span / 2.0) * alpha.cos();
    for cage_angle in [0.0, 0.3, 1.1] {
        let (k, _) = model.linear_stiffness_damping(cage_angle);
        // Sums of cos² over Z ≥ 3 equally spaced balls are exactly Z/2: independent of φ_c.
        assert!(relative(k[(0, 0)], 2.0 * z * kb * alpha.sin().powi(2)) < 1e-12);
        assert!(relative(k[(1, 1)], z * kb * alpha.cos().powi(2)) < 1e-12);
        assert!(relative(k[(2, 2)], z * kb * alpha.cos().powi(2)) < 1e-12);
        assert!(relative(k[(3, 3)], z * kb * lambda * lambda) < 1e-12);
        assert!(relative(k[(4, 4)], z * kb * lambda * lambda) < 1e-12);
        // A symmetric DB pair decouples translation and tilt.
        for i in 0..5 {
            for j in 0..5 {
                if i != j {
                    assert!(k[(i, j)].abs() < 1e-9 * k[(1, 1)], "K[{i}][{j}] = {}", k[(i, j)]);
                }
            }
        }
    }
}

#[test]
fn face_to_face_pair_is_softer_in_tilt_by_the_lever_ratio() {
    let db = Parameters::default();
    let mut df = Parameters::default();
    df.bearing.arrangement = Arrangement::DF;
    let (a, rho, half) = (db.bearing.contact_angle, db.bearing.pitch_diameter / 2.0, db.bearing.span / 2.0);
    let lambda_db = rho * a.sin() + half * a.cos();
    let lambda_df = rho * a.sin() - half * a.cos();
    let kt_db = BallSet::new(&db.bearing).properties().pair_tilt_stiffness_n_m_per_rad;
    let kt_df = BallSet::new(&df.bearing).properties().pair_tilt_stiffness_n_m_per_rad;
    assert!(relative(kt_df / kt_db, (lambda_df / lambda_db).powi(2)) < 1e-12);
    assert!(kt_df < 0.5 * kt_db, "DF is much softer in tilt: {kt_df} vs {kt_db}");
    // The arrangement leaves axial and radial stiffness alone and lowers the rocking modes by √ratio.
    let m_db = modes::analyse(&db, 0.0, 0.0).unwrap();
    let m_df = modes::analyse(&df, 0.0, 0.0).unwrap();
    let ratio = (lambda_df / lambda_db).abs();
    // With C the rocking pair is not exactly √ratio apart (the radial mode repels each a little);
    // each follows the coupled closed form on its own tilt stiffness, and the ratio holds to 0.5 %.
    let d = BallSet::new(&df.bearing).properties().clone();
    let expected = common::modes_by_hand(&df, d.pair_axial_stiffness_n_per_m, d.pair_radial_stiffness_n_per_m, kt_df);
    for ((df_mode, db_mode), by_hand) in m_df.modes.iter().zip(&m_db.modes).zip(&expected).take(2) {
        assert!(relative(df_mode.frequency_hz, *by_hand) < 1e-9, "{} vs {by_hand} Hz", df_mode.frequency_hz);
        assert!(relative(df_mode.frequency_hz, db_mode.frequency_hz * ratio) < 5e-3);
    }
    let axial = |m: &modes::ModalAnalysis| m.modes.iter().find(|x| x.kind.starts_with('x')).unwrap().frequency_hz;
    // The axial mode couples with the tilt about t through m_p r: it moves a little with k_t.
    assert!(relative(axial(&m_df), expected[2]) < 1e-9 && relative(axial(&m_df), axial(&m_db)) < 0.02);
}

#[test]
fn modes_match_the_closed_forms_and_model_md() {
    let p = Parameters::default();
    let a = modes::analyse(&p, 0.0, 0.0).unwrap();
    let d = &a.derived;
    // The rigid rotor of §3 with its translation–tilt coupling, in closed form (common::modes_by_hand).
    let expected =
        common::modes_by_hand(&p, d.pair_axial_stiffness_n_per_m, d.pair_radial_stiffness_n_per_m, d.pair_tilt_stiffness_n_m_per_rad);
    for (m, e) in a.modes.iter().zip(expected) {
        assert!(relative(m.frequency_hz, e) < 1e-9, "{} vs {e}", m.frequency_hz);
    }
    // docs/model.md §10: 97.64 and 119.71 Hz (±0.02), 622.8 Hz (±0.5), 1999 and 2197 Hz (±1),
    // ζ ≈ 0.029 and 0.036 (±0.0008).
    assert!((a.modes[0].frequency_hz - 97.64).abs() < 0.02, "{}", a.modes[0].frequency_hz);
    assert!((a.modes[1].frequency_hz - 119.71).abs() < 0.02, "{}", a.modes[1].frequency_hz);
    assert!((a.modes[2].frequency_hz - 622.8).abs() < 0.5, "{}", a.modes[2].frequency_hz);
    assert!((a.modes[3].frequency_hz - 1999.0).abs() < 1.0, "{}", a.modes[3].frequency_hz);
    assert!((a.modes[4].frequency_hz - 2197.0).abs() < 1.0, "{}", a.modes[4].frequency_hz);
    assert!((a.modes[0].damping_ratio - 0.029).abs() < 0.0008, "ζ₁ = {}", a.modes[0].damping_ratio);
    assert!((a.modes[1].damping_ratio - 0.036).abs() < 0.0008, "ζ₂ = {}", a.modes[1].damping_ratio);
    // Proportional contact damping: ζ = c ω / (2k) with c/k = c_b/k_b for every mode.
    let ratio = p.bearing.contact_damping / d.ball_stiffness_n_per_m;
    for m in &a.modes {
        let zeta = ratio * 2.0 * PI * m.frequency_hz / 2.0;
        assert!(relative(m.damping_ratio, zeta) < 1e-6, "{}: ζ {} vs {zeta}", m.kind, m.damping_ratio);
    }
    // The lower rocking mode turns about the blade's normal t(α): at α = π/2 that is −y.
    let turned = modes::analyse(&p, PI / 2.0, 0.0).unwrap();
    assert!(turned.modes[0].shape[3].abs() > 0.99 && turned.modes[0].shape[4].abs() < 1e-6);
}

#[test]
fn cage_formula_option_changes_the_cage_line() {
    let standard = Parameters::default();
    let mut paper = Parameters::default();
    paper.bearing.cage_formula = CageFormula::Paper;
    let gamma = standard.bearing.ball_diameter * standard.bearing.contact_angle.cos() / standard.bearing.pitch_diameter;
    assert!(relative(cage_ratio(&standard.bearing), 0.5 * (1.0 - gamma)) < 1e-15);
    assert!(relative(cage_ratio(&paper.bearing), 0.5 * (1.0 + gamma)) < 1e-15);
    // The cage imbalance alone (no blade) shows a line at κ_c f_shaft of amplitude 2 U_b (κ_c ω)².
    let omega = 2.0;
    for p in [standard, paper] {
        let mut p = p;
        p.blade.mass = 0.0;
        p.bearing.cage_imbalance = 1e-3;
        let kappa = cage_ratio(&p.bearing);
        let f_cage = kappa * omega / (2.0 * PI);
        // Record two cage revolutions after 0.5 s of settling, so the line sits on bin 2.
        let record = 2.0 / f_cage;
        let fs = 64.0;
        let mut sim = Simulation::new(&p, SpeedProfile::Constant { speed_rad_s: omega }).unwrap();
        sim.advance_to(0.5).unwrap();
        let n = (record * fs).round() as usize;
        let s = sim.run_sampled(0.5 + (n as f64 - 0.5) / fs, 1.0 / fs).unwrap();
        let spec = amplitude_spectrum(&column(&s, "Fy"), fs, Window::Hann).unwrap();
        let (f_peak, a_peak) = spec.peak_in(0.01, 5.0).unwrap();
        assert!((f_peak - f_cage).abs() < 0.5 * spec.resolution_hz, "{f_peak} vs {f_cage}");
        // Amplitude on-bin; quasi-static (f ≪ modes), record not an exact multiple: 1e-3.
        let expected = 2.0 * 1e-3 * (kappa * omega).powi(2);
        assert!(relative(a_peak, expected) < 1e-3, "{a_peak} vs {expected}");
    }
}

// ---- §11 -----------------------------------------------------------------------------------------

#[test]
fn check_1_preload_state_is_an_equilibrium() {
    // Fixed-step RK4 below its stability limit shows the model itself: summing twenty 19 N ball loads
    // that cancel leaves round-off of ~20 · 19 N · 1e-16 ≈ 4e-14 N, and the shaft does not move.
    let mut p = Parameters::default();
    p.solver.method = SolverMethod::Rk4;
    p.solver.max_step = 1e-4;
    let preload_deflection = preload_deflection_by_hand(&p.bearing);
    let s = run(&p, SpeedProfile::Constant { speed_rad_s: 0.0 }, 0.5, 1e-3);
    for sample in &s.samples {
        for v in sample.force_n.iter().chain(&sample.moment_n_m) {
            assert!(v.abs() < 1e-12, "plate load {v} at rest");
        }
        for q in &sample.displacement {
            assert!(q.abs() < 1e-18, "the shaft moved by {q} at rest");
        }
        // Every ball at δ₀ = (Q₀/K_b)^(2/3) of the hand-computed constants.
        assert!(relative(sample.min_deflection_m, preload_deflection) < 1e-12, "min δ {}", sample.min_deflection_m);
    }
    // The default adaptive solver runs at the stability limit of the 1.5 kHz radial modes, where the
    // error controller holds those components at the level of its absolute tolerance (tol · δ₀ for
    // displacements): the rest state is kept to that level, ≲ 1e-6 of the imbalance force.
    let p = Parameters::default();
    let delta0 = BallSet::new(&p.bearing).properties().preload_deflection_m;
    let k_radial = BallSet::new(&p.bearing).properties().pair_radial_stiffness_n_per_m;
    let s = run(&p, SpeedProfile::Constant { speed_rad_s: 0.0 }, 0.5, 1e-3);
    let floor = 10.0 * p.solver.tolerance * delta0;
    for sample in &s.samples {
        assert!(sample.displacement.iter().take(3).all(|q| q.abs() < floor), "{:?}", sample.displacement);
        assert!(sample.force_n.iter().all(|f| f.abs() < floor * k_radial), "{:?}", sample.force_n);
    }
}

/// Constant-speed run after the start transient has died out (rocking ζω ≈ 18 /s: 1 s is e⁻¹⁸).
fn steady(p: &Parameters, omega: f64, revolutions: f64, fs: f64) -> TimeSeries {
    let mut sim = Simulation::new(p, SpeedProfile::Constant { speed_rad_s: omega }).unwrap();
    sim.advance_to(1.0).unwrap();
    let n = (revolutions * 2.0 * PI / omega * fs).round() as usize;
    sim.run_sampled(1.0 + (n as f64 - 0.5) / fs, 1.0 / fs).unwrap()
}

#[test]
fn check_2_quasi_static_imbalance_force_and_moment() {
    let mut p = Parameters::default();
    p.bearing.cage_imbalance = 0.0; // The cage line is another order; here only the blade counts.
    let omega = 0.75;
    let fs = 64.0;
    let s = steady(&p, omega, 2.0, fs);
    let force = p.blade.mass * p.blade.radius * omega * omega;
    let moment = force * p.blade.axial_offset;
    // Time domain: F = m_p r ω² e(α), (My, Mz) = d (−F_z, F_y), up to the dynamic amplification
    // (f_shaft/f_mode)² ≤ (0.12/98)² ≈ 1.5e-6 and the solver tolerance: 1e-5 of the amplitude.
    for (t, o) in s.time_s.iter().zip(&s.samples) {
        let (sa, ca) = o.angle_rad.sin_cos();
        assert!((o.force_n[1] - force * ca).abs() < 1e-5 * force, "Fy at {t}");
        assert!((o.force_n[2] - force * sa).abs() < 1e-5 * force, "Fz at {t}");
        assert!((o.moment_n_m[1] + moment * sa).abs() < 1e-5 * moment, "My at {t}");
        assert!((o.moment_n_m[2] - moment * ca).abs() < 1e-5 * moment, "Mz at {t}");
        assert!(o.force_n[0].abs() < 1e-6 * force, "axial force {} at {t}", o.force_n[0]);
    }
    // Frequency domain, as docs/model.md §9 states it: the line at f_shaft (on bin 2 of a 2-revolution
    // record, Hann exact on-bin) has the amplitude m_p r ω² and d m_p r ω².
    let f_shaft = omega / (2.0 * PI);
    for (name, expected) in [("Fy", force), ("Fz", force), ("My", moment), ("Mz", moment)] {
        let spec = amplitude_spectrum(&column(&s, name), fs, Window::Hann).unwrap();
        let a = spec.amplitude_at(f_shaft);
        assert!(relative(a, expected) < 1e-5, "{name}: {a} vs {expected}");
    }
    let fx = amplitude_spectrum(&column(&s, "Fx"), fs, Window::Hann).unwrap();
    assert!(fx.amplitude_at(f_shaft) < 1e-6 * force);
}

#[test]
fn check_3_newton_invariant_at_every_sample() {
    // The start impact is the hardest case: the ramp, the ringing and contact loads far from preload.
    let mut p = Parameters::default();
    p.solver.tolerance = 1e-11;
    let mut sim = Simulation::new(&p, SpeedProfile::trapezoid(&p.drive)).unwrap();
    sim.advance_to(0.099).unwrap();
    let h = 2e-6;
    let mut states: Vec<(f64, State)> = Vec::new();
    let mut outs = Vec::new();
    for k in 0..15000 {
        let t = 0.099 + k as f64 * h;
        sim.advance_to(t).unwrap();
        states.push((t, *sim.state()));
        outs.push(sim.outputs());
    }
    let (mp, r, d) = (p.blade.mass, p.blade.radius, p.blade.axial_offset);
    let rotor = common::rotor_by_hand(&p);
    let (m, sx, i1, i2, ip) = (rotor.m, rotor.sx, rotor.i1, rotor.i2, rotor.ip);
    let u_b = p.bearing.cage_imbalance;
    let kappa = cage_ratio(&p.bearing);
    let profile = SpeedProfile::trapezoid(&p.drive);
    let mut worst_force: f64 = 0.0;
    let mut worst_moment: f64 = 0.0;
    let mut peak_force: f64 = 0.0;
    let mut peak_moment: f64 = 0.0;
    let corners = profile.corners();
    for k in 1..states.len() - 1 {
        let (t, y) = states[k];
        // A difference quotient across a drive corner straddles the jump of ω̇ (and of q̈).
        if corners.iter().any(|c| (states[k - 1].0..=states[k + 1].0).contains(c)) {
            continue;
        }
        // Accelerations by central differences of the integrated velocities (error (ωh)²/6 ≤ 6e-5
        // for the 1507 Hz modes).
        let acc: Vec<f64> = (5..10).map(|i| (states[k + 1].1[i] - states[k - 1].1[i]) / (2.0 * h)).collect();
        let (omega, omega_dot) = profile.nominal(t);
        let alpha = y[ANGLE];
        let (sa, ca) = alpha.sin_cos();
        let (sc, cc) = (kappa * alpha).sin_cos();
        // Q_ext from docs/model.md §4, written out here.
        let fby = mp * r * (omega * omega * ca + omega_dot * sa);
        let fbz = mp * r * (omega * omega * sa - omega_dot * ca);
        let wc = kappa * omega;
        let fcy = 2.0 * u_b * (wc * wc * cc + kappa * omega_dot * sc);
        let fcz = 2.0 * u_b * (wc * wc * sc - kappa * omega_dot * cc);
        let ext = [0.0, fby + fcy, fbz + fcz, -d * fbz, d * fby];
        let o = &outs[k];
        // docs/model.md §7: F = Q_ext − (m ü + C θ̈), C = [[S_z, −S_y], [0, S_x], [−S_x, 0]].
        let (sy, sz) = (mp * r * ca, mp * r * sa);
        let c_theta = [sz * acc[3] - sy * acc[4], sx * acc[4], -sx * acc[3]];
        for i in 0..3 {
            let newton = ext[i] - (m * acc[i] + c_theta[i]);
            worst_force = worst_force.max((o.force_n[i] - newton).abs());
            peak_force = peak_force.max(o.force_n[i].abs());
        }
        let jyy = i1 * ca * ca + i2 * sa * sa;
        let jyz = (i1 - i2) * ca * sa;
        let jzz = i1 * sa * sa + i2 * ca * ca;
        // (M_y, M_z) = Q_ext − (Cᵀ ü + J θ̈) − G θ̇, Cᵀ = [[S_z, 0, −S_x], [−S_y, S_x, 0]].
        let ct_u = [sz * acc[0] - sx * acc[2], -sy * acc[0] + sx * acc[1]];
        let my = ext[3] - (ct_u[0] + jyy * acc[3] + jyz * acc[4]) - ip * omega * y[9];
        let mz = ext[4] - (ct_u[1] + jyz * acc[3] + jzz * acc[4]) + ip * omega * y[8];
        worst_moment = worst_moment.max((o.moment_n_m[1] - my).abs()).max((o.moment_n_m[2] - mz).abs());
        peak_moment = peak_moment.max(o.moment_n_m[1].abs()).max(o.moment_n_m[2].abs());
        assert!((o.moment_n_m[0] + ip * omega_dot).abs() < 1e-12, "Mx = −I_p ω̇");
    }
    assert!(peak_force > 5.0 && peak_moment > 1.0, "the window holds the start impact");
    // Difference-quotient error bound above, on loads that peak at ~10 N and ~3 N·m: 1e-4 of peak.
    assert!(worst_force < 1e-4 * peak_force, "force residual {worst_force} of {peak_force}");
    assert!(worst_moment < 1e-4 * peak_moment, "moment residual {worst_moment} of {peak_moment}");
}

#[test]
fn check_4_free_decay_peaks_sit_at_the_linear_modes() {
    // Undamped, unforced, at rest; a small velocity kick in every coordinate (amplitude ~1 % of δ₀
    // at the balls keeps the Hertz contacts linear to ~1e-4).
    let mut p = unforced();
    p.bearing.contact_damping = 0.0;
    let model = ShutterModel::new(&p).unwrap();
    let analysis = modes::analyse(&p, 0.0, 0.0).unwrap();
    let omega_n: Vec<f64> = analysis.modes.iter().map(|m| 2.0 * PI * m.frequency_hz).collect();
    let scales = model.state_scales();
    let mut y: State = [0.0; 11];
    // Axial, radial y and z, tilts: kicks sized by the scales of the solver (δ₀ and δ₀/λ).
    y[5] = 0.01 * scales[0] * omega_n[2];
    y[6] = 0.01 * scales[1] * omega_n[3];
    y[7] = 0.005 * scales[2] * omega_n[4];
    y[8] = 0.01 * scales[3] * omega_n[1];
    y[9] = 0.01 * scales[4] * omega_n[0];
    let mut sim = Simulation::new(&p, SpeedProfile::Constant { speed_rad_s: 0.0 }).unwrap();
    sim.set_state(0.0, y);
    let fs = 8192.0;
    let record = 4.0;
    let s = sim.run_sampled(record - 0.5 / fs, 1.0 / fs).unwrap();
    let peak = |channel: &str, f: f64| {
        let spec = amplitude_spectrum(&column(&s, channel), fs, Window::Hann).unwrap();
        spec.peak_in(0.8 * f, 1.2 * f).unwrap().0
    };
    let resolution = 1.0 / record;
    let checks = [
        ("shaft.theta_z", analysis.modes[0].frequency_hz),
        ("shaft.theta_y", analysis.modes[1].frequency_hz),
        ("shaft.x", analysis.modes[2].frequency_hz),
        ("shaft.y", analysis.modes[3].frequency_hz),
        ("Mz", analysis.modes[0].frequency_hz),
        ("My", analysis.modes[1].frequency_hz),
        ("Fx", analysis.modes[2].frequency_hz),
        ("Fz", analysis.modes[4].frequency_hz),
    ];
    for (channel, f) in checks {
        let found = peak(channel, f);
        assert!((found - f).abs() <= resolution, "{channel}: peak {found} Hz, mode {f} Hz, Δf {resolution}");
    }
}

#[test]
fn check_5_energy_is_conserved_without_damping_and_forcing() {
    let mut p = unforced();
    p.bearing.contact_damping = 0.0;
    p.solver.tolerance = 1e-11;
    let model = ShutterModel::new(&p).unwrap();
    let delta0 = model.balls().properties().preload_deflection_m;
    // A moderate case and one where the balls on one side lose contact (|y| > δ₀ / cos α).
    for (amplitude, label) in [(0.3, "linear-ish"), (1.6, "contact loss")] {
        let mut y: State = [0.0; 11];
        y[1] = amplitude * delta0;
        y[0] = 0.2 * delta0;
        y[3] = 0.2 * delta0 / 0.012;
        let mut sim = Simulation::new(&p, SpeedProfile::Constant { speed_rad_s: 0.0 }).unwrap();
        sim.set_state(0.0, y);
        let e0 = model.energy(&y);
        let vibration = e0 - model.energy(&[0.0; 11]);
        // The start is at rest: the vibration energy is the Hertz potential's rise, by hand.
        let q: [f64; 5] = y[..5].try_into().unwrap();
        let potential = |q: &[f64; 5]| bearing_potential_by_hand(&p.bearing, q, 0.0);
        assert!((vibration - (potential(&q) - potential(&[0.0; 5]))).abs() <= 1e-9 * vibration, "{label}: vibration energy {vibration} J");
        let mut lost_contact = false;
        let mut worst: f64 = 0.0;
        for k in 1..=2000 {
            sim.advance_to(k as f64 * 1e-4).unwrap();
            let e = model.energy(sim.state());
            // Drift relative to the vibration energy: the tolerance 1e-11 on states gives ≲ 1e-8;
            // 1e-6 leaves room for the reduced smoothness at contact loss (force ∝ δ^1.5).
            worst = worst.max((e - e0).abs() / vibration);
            lost_contact |= sim.outputs().min_deflection_m < 0.0;
        }
        // Smooth contacts: the state tolerance 1e-11 gives a drift ~1e-8; across contact loss and
        // re-engagement the force is only C¹ (δ^1.5), costing the steps there orders of accuracy.
        let allowed = if amplitude > 1.0 { 1e-5 } else { 1e-7 };
        assert!(worst.is_finite() && worst < allowed, "{label}: energy drift {worst:e} of the vibration energy {vibration} J");
        assert_eq!(lost_contact, amplitude > 1.0, "{label}: contact loss as designed");
    }
}

#[test]
fn check_6_results_converge_and_the_adaptive_solvers_agree_with_fine_rk4() {
    // The stroke's start (0.09 s to 0.16 s) holds the ramp and the strongest ringing.
    let base = Parameters::default();
    let force_scale = base.blade.mass * base.blade.radius * base.drive.speed.powi(2);
    let sampled = |method: SolverMethod, step: f64, tolerance: f64| {
        let mut p = base.clone();
        p.solver.method = method;
        p.solver.max_step = step;
        if method != SolverMethod::Rk4 {
            p.solver.tolerance = tolerance;
        }
        run(&p, SpeedProfile::trapezoid(&p.drive), 0.16, 1e-3)
    };
    let reference = sampled(SolverMethod::Rk4, 2.5e-6, 0.0);
    let error = |s: &TimeSeries| {
        s.samples
            .iter()
            .zip(&reference.samples)
            .map(|(a, b)| (0..3).map(|i| (a.force_n[i] - b.force_n[i]).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max)
    };
    let errors: Vec<f64> = [8e-5, 4e-5, 2e-5].iter().map(|h| error(&sampled(SolverMethod::Rk4, *h, 0.0))).collect();
    // Fourth order: halving the step divides the error by 16; accept ≥ 10 (not yet asymptotic).
    assert!(errors[0] / errors[1] > 10.0 && errors[1] / errors[2] > 10.0, "RK4 errors {errors:?}");
    // The adaptive solver at its default tolerance: within 1e-4 of the stroke's peak force.
    let peak = reference.samples.iter().map(|o| o.force_n.iter().fold(0.0f64, |m, f| m.max(f.abs()))).fold(0.0, f64::max);
    let adaptive = error(&sampled(SolverMethod::Adaptive, base.solver.max_step, base.solver.tolerance));
    assert!(adaptive < 1e-4 * peak, "adaptive error {adaptive} N of peak {peak} N");
    // Tight tolerance: within 1e-4 of the imbalance amplitude m_p r ω², the benchmark's target.
    let tight = error(&sampled(SolverMethod::Adaptive, 1e-3, 1e-10));
    assert!(tight < 1e-4 * force_scale, "adaptive at 1e-10: {tight} N");
    // The Rosenbrock method with steps up to 0.1 s: its error falls with the tolerance, by about
    // the tenfold of each tenfold (a global error ∝ tol for a step controlled per unit step), is
    // within 1e-4 of the peak from 1e-6 and within 1e-4 of m_p r ω² at 1e-8.
    let rosenbrock: Vec<f64> = [1e-6, 1e-7, 1e-8].iter().map(|tol| error(&sampled(SolverMethod::Rosenbrock, 0.1, *tol))).collect();
    assert!(rosenbrock[0] / rosenbrock[1] > 4.0 && rosenbrock[1] / rosenbrock[2] > 4.0, "Rosenbrock errors {rosenbrock:?}");
    assert!(rosenbrock[0] < 1e-4 * peak, "Rosenbrock at 1e-6: {} N of peak {peak} N", rosenbrock[0]);
    assert!(rosenbrock[2] < 1e-4 * force_scale, "Rosenbrock at 1e-8: {} N", rosenbrock[2]);
}

#[test]
fn check_7_radial_gravity_load_shows_the_varying_compliance_line() {
    // With every ball loaded, the radial compliance varies with the ball positions only through
    // terms of order (Δ/δ₀)^(Z−2), Δ the radial approach: at the default 50 N preload and 1 g that is
    // ~(0.05)⁸ and the line is at round-off. A ground test with a light preload (5 N, Δ/δ₀ ≈ 0.5)
    // shows it clearly; so does any load that unloads balls.
    let omega = 0.75;
    let light = |gravity_z: f64, preload: f64| {
        let mut p = unforced();
        p.environment.gravity_z = gravity_z;
        p.bearing.preload = preload;
        p.solver.tolerance = 1e-11;
        p
    };
    let p = light(-9.81, 5.0);
    let kappa = cage_ratio(&p.bearing);
    let f_bpfo = p.bearing.balls as f64 * kappa * omega / (2.0 * PI);
    // Start from the static equilibrium: the plate carries m g from t = 0, no drop transient.
    let mut sim = Simulation::new(&p, SpeedProfile::Constant { speed_rad_s: 0.0 }).unwrap();
    let weight = common::rotor_by_hand(&p).m * 9.81;
    for _ in 0..100 {
        let t = sim.time_s() + 1e-3;
        sim.advance_to(t).unwrap();
        let o = sim.outputs();
        assert!((o.force_n[2] + weight).abs() < 1e-9 * weight, "drop transient: Fz = {}", o.force_n[2]);
    }
    // Nine ball passes after the settling time put the BPFO line on bin 9.
    let fs = 32.0;
    let line = |p: &Parameters| {
        let mut sim = Simulation::new(p, SpeedProfile::Constant { speed_rad_s: omega }).unwrap();
        sim.advance_to(1.0).unwrap();
        let n = (9.0 / f_bpfo * fs).round() as usize;
        let s = sim.run_sampled(1.0 + (n as f64 - 0.5) / fs, 1.0 / fs).unwrap();
        amplitude_spectrum(&column(&s, "shaft.z"), fs, Window::Hann).unwrap()
    };
    let loaded = line(&p);
    let (f_peak, a_peak) = loaded.peak_in(0.05, 5.0).unwrap();
    assert!((f_peak - f_bpfo).abs() < 0.5 * loaded.resolution_hz, "peak at {f_peak} Hz, BPFO {f_bpfo} Hz");
    // Ten orders of magnitude above the round-off of a 1e-7 m displacement (1e-23 m), and the size
    // docs/model-notes.md states: the quasi-static equilibrium of the ball set of docs/model.md §2, solved here ball by ball
    // for the cage positions over one ball pass (f_BPFO = 0.5 Hz is 1e-4 of the lowest mode, so the
    // dynamic response is static to 1e-7). 1e-4 (measured 5e-6): the on-bin Hann reading, the solver.
    let static_line = varying_compliance_line_by_hand(&p, 64);
    assert!((a_peak - static_line).abs() <= 1e-4 * static_line, "line amplitude {a_peak} m, quasi-static {static_line} m");
    assert!((1.45e-14..1.55e-14).contains(&a_peak), "docs/model-notes.md states 1.5e-14 m: {a_peak} m");
    let unloaded = line(&light(0.0, 5.0));
    assert!(unloaded.amplitude_at(f_bpfo) < 1e-6 * a_peak, "no line without a radial load");
    let stiff = line(&light(-9.81, 50.0));
    assert!(stiff.amplitude_at(f_bpfo) < 1e-3 * a_peak, "a tenfold preload all but removes the line");
}

#[test]
fn check_8_start_impact_and_rocking_ring() {
    let p = Parameters::default();
    let d = &p.drive;
    let s = run(&p, SpeedProfile::trapezoid(d), d.start_time + d.accel_time + 1.0, 1.0 / 4096.0);
    let impulse = p.blade.mass * p.blade.radius * d.speed / d.accel_time;
    // During the ramp the blade is near α = 0, where the tangential force is along −z. The radial
    // modes settle in ~0.5 ms, so from 3 ms into the ramp the plate reads the tangential load.
    let fz = column(&s, "Fz");
    let during: Vec<f64> = s
        .time_s
        .iter()
        .zip(&fz)
        .filter(|(t, _)| **t > d.start_time + 0.003 && **t < d.start_time + d.accel_time)
        .map(|(_, f)| *f)
        .collect();
    let mean = during.iter().sum::<f64>() / during.len() as f64;
    // The rocking ring adds ±(d·F)/k_tilt coupled back only through nonlinearity: 2 %.
    assert!(relative(-mean, impulse) < 0.02, "mean Fz in the ramp {mean} N vs −{impulse} N");
    // The moment about the blade's radial direction rings the I₁ rocking mode; its spectral peak
    // (1 s ring-down after the ramp, Δf = 1 Hz) sits at that mode's damped frequency.
    let analysis = modes::analyse(&p, 0.0, 0.0).unwrap();
    let rocking = &analysis.modes[1];
    let after: Vec<f64> =
        s.time_s.iter().zip(column(&s, "My")).filter(|(t, _)| **t >= d.start_time + d.accel_time).map(|(_, m)| m).collect();
    let spec = amplitude_spectrum(&after, 4096.0, Window::Hann).unwrap();
    let (f_peak, _) = spec.peak_in(50.0, 200.0).unwrap();
    assert!(
        (f_peak - rocking.damped_frequency_hz).abs() <= spec.resolution_hz,
        "ring at {f_peak} Hz, mode {} Hz",
        rocking.damped_frequency_hz
    );
    // Once the ring is small (linear contacts) it decays at the mode's rate ζωₙ. Measured about the
    // blade's radial axis e(α), which turns with the shaft, where the centrifugal moment
    // d m_p r ω² t(α) has no component: M_e = My cos α + Mz sin α is the ring alone.
    let (angle, mz) = (column(&s, "shaft.angle"), column(&s, "Mz"));
    let k_after = s.time_s.iter().position(|t| *t >= d.start_time + d.accel_time).unwrap();
    let ring: Vec<f64> = (k_after..s.time_s.len()).map(|k| after[k - k_after] * angle[k].cos() + mz[k] * angle[k].sin()).collect();
    let envelope = |from: f64| {
        let k0 = (from * 4096.0) as usize;
        ring[k0..k0 + 205].iter().fold(0.0f64, |m, v| m.max(v.abs()))
    };
    let decay = envelope(0.4) / envelope(0.2);
    let expected = (-rocking.damping_ratio * 2.0 * PI * rocking.frequency_hz * 0.2).exp();
    // Sampling a 120 Hz ring at 4 kHz catches its peaks to 1 − cos(π·120/4096) ≈ 0.4 %; the 98 Hz
    // mode, weakly excited by the centrifugal onset, adds a little: 5 %.
    assert!(relative(decay, expected) < 0.05, "ring decay {decay} vs e^(−ζωₙΔt) = {expected}");
}

/// The amplitude of the varying-compliance line at f_BPFO (docs/model.md §11.7) by quasi-statics: the
/// static equilibrium Q_b(q) + m g = 0 of the ball set written out in `common` (no crate function),
/// solved by Newton at `points` cage angles over one ball pass, and the first Fourier coefficient of
/// the shaft's z over that period.
fn varying_compliance_line_by_hand(p: &Parameters, points: usize) -> f64 {
    let b = &p.bearing;
    let weight = [p.environment.gravity_x, p.environment.gravity_y, p.environment.gravity_z].map(|g| common::rotor_by_hand(p).m * g);
    let residual = |q: &[f64; 5], cage: f64| -> [f64; 5] {
        let f = bearing_force_by_hand(b, q, &[0.0; 5], cage).force;
        [f[0] + weight[0], f[1] + weight[1], f[2] + weight[2], f[3], f[4]]
    };
    let pass = 2.0 * PI / b.balls as f64;
    let mut q = [0.0; 5];
    let mut z = Vec::with_capacity(points);
    for k in 0..points {
        let cage = pass * k as f64 / points as f64;
        for _ in 0..60 {
            let r = residual(&q, cage);
            // Central-difference Jacobian; steps of 1e-10 m (1e-8 rad) are far inside the contacts.
            let mut jacobian = nalgebra::Matrix5::zeros();
            for j in 0..5 {
                let step = if j < 3 { 1e-10 } else { 1e-8 };
                let (mut plus, mut minus) = (q, q);
                plus[j] += step;
                minus[j] -= step;
                let (rp, rm) = (residual(&plus, cage), residual(&minus, cage));
                for i in 0..5 {
                    jacobian[(i, j)] = (rp[i] - rm[i]) / (2.0 * step);
                }
            }
            let update = jacobian.lu().solve(&nalgebra::Vector5::from(r)).expect("the ball set carries the load");
            for i in 0..5 {
                q[i] -= update[i];
            }
            if update.iter().take(3).all(|u| u.abs() < 1e-25) {
                break;
            }
        }
        z.push(q[2]);
    }
    let (re, im) = z.iter().enumerate().fold((0.0, 0.0), |(re, im), (k, v)| {
        let phase = 2.0 * PI * k as f64 / points as f64;
        (re + v * phase.cos(), im - v * phase.sin())
    });
    2.0 * (re * re + im * im).sqrt() / points as f64
}

/// The adaptive solver's error weights (`state_scales`), by their definition: the preload
/// deflection δ₀ for the translations, δ₀ over the ball's tilt lever for the tilts, each times the
/// coordinate's √(k/m) for its velocity (for the axial one √(2 Z k_b sin²α / m), by hand), one radian
/// for the shaft angle. A weight off by orders of magnitude moves the accuracy by less than the
/// convergence checks see, so it is held to the definition here.
#[test]
fn the_solver_weights_are_the_preload_deflection_and_its_rates() {
    let p = Parameters::default();
    let model = ShutterModel::new(&p).unwrap();
    let scales = model.state_scales();
    let b = &p.bearing;
    let delta0 = common::preload_deflection_by_hand(b);
    let lever = model.balls().properties().stations[0].tilt_lever_m.abs();
    let close =
        |got: f64, expected: f64, what: &str| assert!((got - expected).abs() <= 1e-9 * expected, "{what}: {got}, by hand {expected}");
    for translation in &scales[..3] {
        close(*translation, delta0, "translation");
    }
    for tilt in &scales[3..5] {
        close(*tilt, delta0 / lever, "tilt");
    }
    let axial_rate =
        (2.0 * b.balls as f64 * common::ball_stiffness_by_hand(b) * b.contact_angle.sin().powi(2) / common::rotor_by_hand(&p).m).sqrt();
    close(scales[5], delta0 * axial_rate, "axial velocity");
    assert_eq!(scales[ANGLE], 1.0, "the shaft angle");
}

/// In orbit the residual acceleration is micro-g. The static deflection under it is linear in g down
/// to 1e-9 m/s² (the preloaded bearings are linear for deflections far below δ₀): the equilibrium
/// converges even where the load is far below the round-off of the ball loads that cancel in it.
#[test]
fn the_equilibrium_under_micro_gravity_is_linear_in_g() {
    let deflection = |g: f64| {
        let mut p = Parameters::default();
        p.environment.gravity_z = g;
        let y = ShutterModel::new(&p).unwrap().initial_state(0.0).unwrap_or_else(|e| panic!("g = {g} m/s²: {e}"));
        y[2]
    };
    let compliance = deflection(1e-3) / 1e-3;
    assert!(compliance > 0.0, "the shaft sags along +z under +z gravity: {compliance} m per m/s²");
    for g in [1e-5, 1e-7, 1e-9] {
        let c = deflection(g) / g;
        assert!((c - compliance).abs() <= 1e-4 * compliance, "g = {g} m/s²: {c} m per m/s², at 1e-3 m/s² {compliance}");
    }
}

/// docs/model.md §11.9: after the default start, the 120 Hz rocking line (the rocking about the
/// blade's radial direction e, I₁) is in the plate's radial force as S_x θ̈: |Fz| ≈ S_x |My| / I₁ at
/// that line, to within the small translation of O. Read off the spectra of 0.5 s of ring-down
/// after the ramp (α turns by 0.37 rad in it: e stays within 22° of y), and off the ring's envelope
/// in its first 20 ms. With C = 0 the force would carry only the translation's m ü, ≈ 0.
#[test]
fn check_9_the_rocking_lines_are_in_the_radial_forces() {
    let p = Parameters::default();
    let d = &p.drive;
    let fs = 8192.0;
    let from = d.start_time + d.accel_time;
    let s = run(&p, SpeedProfile::trapezoid(d), from + 0.5, 1.0 / fs);
    let after = |name: &str| -> Vec<f64> {
        s.time_s.iter().zip(column(&s, name)).filter(|(t, _)| **t >= from).map(|(_, v)| v).take(4096).collect()
    };
    let analysis = modes::analyse(&p, 0.0, 0.0).unwrap();
    let f_mode = analysis.modes[1].damped_frequency_hz;
    let line = |name: &str| {
        let spectrum = amplitude_spectrum(&after(name), fs, Window::FlatTop).unwrap();
        let (f, a) = spectrum.peak_in(f_mode - 8.0, f_mode + 8.0).unwrap();
        assert!((f - f_mode).abs() <= 2.0 * spectrum.resolution_hz, "{name}: line at {f} Hz, mode at {f_mode} Hz");
        a
    };
    let (fz, my) = (line("Fz"), line("My"));
    let r = common::rotor_by_hand(&p);
    let rigid = r.sx * my / r.i1;
    assert!(relative(fz, rigid) < 0.05, "Fz at the rocking line {fz} N; S_x |My| / I₁ = {rigid} N (|My| = {my} N·m)");
    // The ring's own size, in the time domain just after the ramp (the radial modes settled, 2 ms):
    // the envelope of |Fz| and of |My| over the first 20 ms, where the 120 Hz ring dominates both.
    let early = |name: &str| {
        s.time_s
            .iter()
            .zip(column(&s, name))
            .filter(|(t, _)| **t >= from + 0.002 && **t <= from + 0.022)
            .fold(0.0f64, |m, (_, v)| m.max(v.abs()))
    };
    let (fz_ring, my_ring) = (early("Fz"), early("My"));
    assert!(relative(fz_ring, r.sx * my_ring / r.i1) < 0.05, "ring |Fz| {fz_ring} N against S_x |My| / I₁ = {} N", r.sx * my_ring / r.i1);
    // Measured 5.9 N and 1.27 N·m (the line over this window: 0.031 N, 6.6e-3 N·m). The absolute
    // figure depends on the window a reading takes (the ring decays in 37 ms); the ratio does not.
    // With C = 0 the line would be the leakage of the old model, 1.7e-4 N.
    assert!((4.0..8.0).contains(&fz_ring) && fz > 100.0 * 1.7e-4, "ring |Fz| {fz_ring} N, line {fz} N");
}

/// docs/model.md §11.10: the blade's mass moves the rocking modes as the composed rotor says. At
/// several blade masses, the modal analysis gives the closed form of the rigid rotor on the pair's
/// stiffness (common::modes_by_hand, with the coupling C through the characteristic equation), and
/// the rocking mode about e sits just below the rotor pinned at O, √(k_t/I₁), by the first-order
/// coupling through S_x. (The free–free limit k_r → 0 would instead give √(k_t/I_G), I_G = I₁ − S_x²/m
/// the Schur complement J − CᵀC/m, the inertia about the centre of mass.)
#[test]
fn check_10_the_blade_mass_moves_the_rocking_modes_by_the_composed_inertias() {
    let mut previous = [f64::INFINITY; 2];
    for mass in [0.25, 0.5, 1.0, 2.0, 3.0] {
        let mut p = Parameters::default();
        p.blade.mass = mass;
        let a = modes::analyse(&p, 0.0, 0.0).unwrap();
        let d = &a.derived;
        let (ka, kr, kt) = (d.pair_axial_stiffness_n_per_m, d.pair_radial_stiffness_n_per_m, d.pair_tilt_stiffness_n_m_per_rad);
        let expected = common::modes_by_hand(&p, ka, kr, kt);
        for (m, e) in a.modes.iter().zip(expected) {
            assert!(relative(m.frequency_hz, e) < 1e-9, "blade {mass} kg: {} Hz vs {e} Hz by hand", m.frequency_hz);
        }
        let r = common::rotor_by_hand(&p);
        let hz = |k: f64, i: f64| (k / i).sqrt() / (2.0 * PI);
        // Rocking about e (θy at α = 0, I₁) couples with z only, through S_x: the pair's stiff
        // radial support all but pins O, and the coupling pushes the rocking mode below the pinned
        // rotor's √(k_t/I₁) (by the Rayleigh quotient of a pure tilt) by (S_x² / (m I₁)) (ω_t/ω_r)²
        // to first order: 0.2 % with the defaults.
        let pinned = hz(kt, r.i1);
        let (wt2, wr2) = (kt / r.i1, kr / r.m);
        let first_order = pinned * (1.0 - 0.5 * r.sx * r.sx / (r.m * r.i1) * wt2 / (wr2 - wt2));
        let rocking_e = a.modes[1].frequency_hz;
        assert!(rocking_e < pinned, "blade {mass} kg: {rocking_e} Hz above the pinned rotor's {pinned} Hz");
        assert!(
            (rocking_e - first_order).abs() < 0.05 * (pinned - first_order),
            "blade {mass} kg: {rocking_e} Hz; pinned {pinned} Hz, to first order in the coupling {first_order} Hz"
        );
        let rocking = [a.modes[0].frequency_hz, a.modes[1].frequency_hz];
        assert!(rocking[0] < previous[0] && rocking[1] < previous[1], "a heavier blade lowers both: {rocking:?} after {previous:?}");
        previous = rocking;
    }
}
