//! Features the checks of docs/model.md §11 do not reach, each against a reference that does not come
//! from the crate: the ball loop against docs/model.md §2 written out ball by ball, the plate transfer
//! M_P = M_O − p × F, the mounts in the equations of motion, the speed ripple's ω and ω̇, and the
//! gyroscopic split of the rocking pair. Each test names the wrong model it rules out.

// Component loops index the crate's vector, the reference and the scale by the same DOF.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{
    ball_constant_by_hand, ball_stiffness_by_hand, bearing_force_by_hand, bearing_potential_by_hand, cage_ratio_by_hand, hertz_by_hand,
    imbalance_force_by_hand, mass_matrix_by_hand, preload_deflection_by_hand, rotor_at_o, rotor_by_hand, stations_by_hand,
    tilt_inertia_by_hand, tilt_stiffness_by_hand, SplitMix,
};
use shutter_model::analysis::modes;
use shutter_model::analysis::spectrum::{amplitude_spectrum, Window};
use shutter_model::rotor::bearing::BallSet;
use shutter_model::rotor::drive::SpeedProfile;
use shutter_model::rotor::outputs::channel_index;
use shutter_model::rotor::parameters::{Arrangement, BearingParameters, Parameters};
use shutter_model::{Simulation, TimeSeries};
use std::f64::consts::PI;

fn matrix(rows: [[f64; 5]; 5]) -> nalgebra::Matrix5<f64> {
    nalgebra::Matrix5::from_fn(|i, j| rows[i][j])
}

fn run(p: &Parameters, profile: SpeedProfile, t_end: f64, dt: f64) -> TimeSeries {
    Simulation::new(p, profile).expect("valid parameters").run_sampled(t_end, dt).expect("integration succeeds")
}

fn column(series: &TimeSeries, name: &str) -> Vec<f64> {
    series.channel(channel_index(name).unwrap_or_else(|| panic!("no channel {name}")))
}

fn peak(values: &[f64]) -> f64 {
    values.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

// ---- the ball loop against docs/model.md §2 ------------------------------------------------------------

/// Random shaft states around the preload state, from well inside contact to balls unloaded on one
/// side (translations and tilts up to 3 δ₀ at the balls), with contact velocities large enough that
/// the damping term alone can pull a ball's force to zero.
#[test]
fn the_ball_loop_is_the_sum_of_model_md_ball_forces_at_random_states() {
    for arrangement in [Arrangement::DB, Arrangement::DF] {
        for balls in [10, 7] {
            let mut p = Parameters::default();
            p.bearing.arrangement = arrangement;
            p.bearing.balls = balls;
            // DF with the default span puts the contact lines close to the axis; a longer span keeps
            // its tilt stiffness well away from zero.
            p.bearing.span = 0.04;
            let b = &p.bearing;
            let set = BallSet::new(b);
            let delta0 = preload_deflection_by_hand(b);
            let lever = stations_by_hand(b)[0].2.abs();
            let kb = hertz_by_hand(b).2;
            let q0 = kb * delta0.powf(1.5);
            // Contact velocity at which damping equals the preload ball load.
            let v0 = q0 / b.contact_damping;
            let mut rng = SplitMix(0x5eed ^ balls as u64 ^ ((arrangement as u64) << 8));
            let (mut unloaded, mut damping_clamped, mut cases) = (0, 0, 0);
            for k in 0..400 {
                let reach = 3.0 * (k as f64 / 400.0);
                let q: [f64; 5] = std::array::from_fn(|i| rng.symmetric() * reach * if i < 3 { delta0 } else { delta0 / lever });
                let qd: [f64; 5] = std::array::from_fn(|i| rng.symmetric() * 2.0 * v0 * if i < 3 { 1.0 } else { 1.0 / lever });
                let cage = rng.symmetric() * 4.0 * PI;
                let reference = bearing_force_by_hand(b, &q, &qd, cage);
                let got = set.load(&q, &qd, cage.cos(), cage.sin());
                // Summation order and the azimuths' rotation differ from the reference: round-off
                // of the largest term, Z balls of up to a few Q₀ each.
                let scale = [1.0, 1.0, 1.0, lever, lever].map(|l| 10.0 * balls as f64 * q0 * l);
                for i in 0..5 {
                    assert!(
                        (got.force[i] - reference.force[i]).abs() <= 1e-12 * scale[i],
                        "{arrangement:?}, Z = {balls}, case {k}: Q_b[{i}] = {} against {} by hand (q = {q:?}, q̇ = {qd:?}, φ_c = {cage})",
                        got.force[i],
                        reference.force[i]
                    );
                }
                let min_error = (got.min_deflection_m - reference.min_deflection).abs();
                assert!(
                    min_error <= 1e-12 * delta0 * (1.0 + reach),
                    "case {k}: min δ {} against {}",
                    got.min_deflection_m,
                    reference.min_deflection
                );
                let load_error = (got.max_ball_load_n - reference.max_load).abs();
                assert!(load_error <= 1e-12 * 10.0 * q0, "case {k}: max load {} against {}", got.max_ball_load_n, reference.max_load);
                unloaded += (reference.unloaded > 0) as usize;
                damping_clamped += (reference.clamped > 0) as usize;
                cases += 1;
            }
            // The random states did reach the regimes they are meant to cover.
            assert!(unloaded > cases / 4, "{arrangement:?}: only {unloaded} of {cases} states unload a ball");
            assert!(damping_clamped > cases / 10, "{arrangement:?}: only {damping_clamped} of {cases} states clamp a damped ball");
        }
    }
}

/// The tangent stiffness the static-equilibrium solver uses, against the central-difference
/// Jacobian of the hand-written ball set; and the Hertz potential against Σ (2/5) K_b δ^(5/2).
#[test]
fn the_tangent_stiffness_and_hertz_potential_are_those_of_the_hand_written_ball_set() {
    let p = Parameters::default();
    let b = &p.bearing;
    let set = BallSet::new(b);
    let delta0 = preload_deflection_by_hand(b);
    let lever = stations_by_hand(b)[0].2.abs();
    let kb = hertz_by_hand(b).2;
    let mut rng = SplitMix(17);
    let mut unloaded = 0;
    for k in 0..100 {
        let reach = 2.0 * k as f64 / 100.0;
        let q: [f64; 5] = std::array::from_fn(|i| rng.symmetric() * reach * if i < 3 { delta0 } else { delta0 / lever });
        let cage = rng.symmetric() * PI;
        let tangent = set.tangent_stiffness(&q, cage);
        let scale = [1.0, 1.0, 1.0, lever, lever];
        let k_ball = 1.5 * kb * delta0.sqrt();
        for j in 0..5 {
            // Steps of 1e-4 δ₀: the central difference's error (step² |∂³Q|) is 1e-8 of k_b there,
            // except where a ball crosses δ = 0 inside the step, which the loop skips.
            let step = 1e-4 * delta0 / scale[j];
            let (mut plus, mut minus) = (q, q);
            plus[j] += step;
            minus[j] -= step;
            let (fp, fm) = (bearing_force_by_hand(b, &plus, &[0.0; 5], cage), bearing_force_by_hand(b, &minus, &[0.0; 5], cage));
            if fp.unloaded != fm.unloaded {
                continue;
            }
            for i in 0..5 {
                let fd = -(fp.force[i] - fm.force[i]) / (2.0 * step);
                let allowed = 1e-6 * 20.0 * k_ball * scale[i] * scale[j];
                assert!((tangent[(i, j)] - fd).abs() <= allowed, "case {k}: K[{i}][{j}] = {} against {fd} by differences", tangent[(i, j)]);
            }
        }
        let hand = bearing_force_by_hand(b, &q, &[0.0; 5], cage);
        unloaded += (hand.unloaded > 0) as usize;
        let potential = bearing_potential_by_hand(b, &q, cage);
        let energy = set.potential_energy(&q, cage);
        assert!((energy - potential).abs() <= 1e-12 * potential, "case {k}: potential {energy} J against {potential} J");
    }
    assert!(unloaded > 10, "only {unloaded} states unload a ball");
}

/// A state [q, q̇, α] of the shaft on bearing `b` with displacements up to `reach` δ₀ at the balls
/// (tilts δ₀/λ), velocities of a few mm/s (0.1 rad/s for tilts) and any shaft angle; also split
/// into q, q̇ and α.
fn random_shaft_state(rng: &mut SplitMix, reach: f64, b: &BearingParameters) -> ([f64; 11], [f64; 5], [f64; 5], f64) {
    let delta0 = preload_deflection_by_hand(b);
    let lever = stations_by_hand(b)[0].2.abs();
    let mut y = [0.0; 11];
    for i in 0..5 {
        y[i] = rng.symmetric() * reach * if i < 3 { delta0 } else { delta0 / lever };
        y[5 + i] = rng.symmetric() * if i < 3 { 1e-3 } else { 0.1 };
    }
    y[10] = 7.0 * rng.symmetric();
    (y, y[..5].try_into().unwrap(), y[5..10].try_into().unwrap(), y[10])
}

/// docs/model.md §3, §11.5: the model's energy is ½ q̇ᵀ M(α) q̇ with J(α) = R diag(I₁, I₂) Rᵀ, plus the
/// mounts' ½ k q² and the Hertz potential, at random states with velocities, mounts and spin angle.
#[test]
fn the_energy_is_kinetic_plus_mount_plus_hertz_by_hand() {
    let mut p = Parameters::default();
    (p.mount.axial_stiffness, p.mount.radial_stiffness, p.mount.tilt_stiffness) = (3e7, 5e7, 2e4);
    let model = shutter_model::rotor::dynamics::ShutterModel::new(&p).unwrap();
    let b = &p.bearing;
    let kappa = cage_ratio_by_hand(b);
    let mut rng = SplitMix(99);
    for k in 0..200 {
        let (y, q, qd, alpha) = random_shaft_state(&mut rng, 1.5, b);
        // ½ q̇ᵀ M(α) q̇ with the translation–tilt coupling u̇ · (θ̇ × S(α)) written out.
        let r = rotor_by_hand(&p);
        let j = tilt_inertia_by_hand(r.i1, r.i2, alpha);
        let s_ = [r.sx, r.u * alpha.cos(), r.u * alpha.sin()];
        let theta_cross_s = [qd[3] * s_[2] - qd[4] * s_[1], qd[4] * s_[0], -qd[3] * s_[0]];
        let kinetic = 0.5 * r.m * (qd[0] * qd[0] + qd[1] * qd[1] + qd[2] * qd[2])
            + (qd[0] * theta_cross_s[0] + qd[1] * theta_cross_s[1] + qd[2] * theta_cross_s[2])
            + 0.5 * (j[0][0] * qd[3] * qd[3] + 2.0 * j[0][1] * qd[3] * qd[4] + j[1][1] * qd[4] * qd[4]);
        let m = &p.mount;
        let mount = 0.5
            * (m.axial_stiffness * q[0] * q[0]
                + m.radial_stiffness * (q[1] * q[1] + q[2] * q[2])
                + m.tilt_stiffness * (q[3] * q[3] + q[4] * q[4]));
        let hertz = bearing_potential_by_hand(b, &q, kappa * alpha);
        let want = kinetic + mount + hertz;
        let got = model.energy(&y);
        assert!((got - want).abs() <= 1e-12 * want, "case {k}: energy {got} J against {want} J by hand");
        // Each part matters at these states.
        assert!(kinetic > 1e-6 * want && mount > 1e-6 * want, "case {k}: kinetic {kinetic}, mount {mount}, Hertz {hertz}");
    }
}

// ---- the excitation ------------------------------------------------------------------------------

/// docs/model.md §4 written out: the blade's F_b = m_p r (ω² e(α) − ω̇ t(α)) at axial offset d, each
/// cage's F_c = U_b (Ω_c² e(φ_c) − Ω̇_c t(φ_c)) at its station a_n, gravity m g at the centre of mass
/// (its moment S(α) × g about O); at random kinematics,
/// with stations off-centre and a cage imbalance as large as the blade's so every term shows.
#[test]
fn the_external_load_is_model_md_blade_cage_and_gravity() {
    use shutter_model::rotor::excitation::{Excitation, Kinematics};
    let mut rng = SplitMix(23);
    for k in 0..200 {
        let mut p = Parameters::default();
        p.blade.mass = 1.0 + rng.symmetric() * 0.5;
        p.blade.radius = 0.1 + 0.05 * rng.symmetric();
        p.blade.axial_offset = 0.2 * rng.symmetric();
        p.bearing.cage_imbalance = 0.05 * (1.0 + rng.symmetric());
        (p.environment.gravity_x, p.environment.gravity_y, p.environment.gravity_z) =
            (9.0 * rng.symmetric(), 9.0 * rng.symmetric(), 9.0 * rng.symmetric());
        let (kappa, stations) = (0.4 + 0.1 * rng.symmetric(), [-0.01 + 0.005 * rng.symmetric(), 0.012 + 0.005 * rng.symmetric()]);
        let (alpha, phi_c, w, w_dot) = (7.0 * rng.symmetric(), 7.0 * rng.symmetric(), 3.0 * rng.symmetric(), 300.0 * rng.symmetric());
        let load = Excitation::new(&p, kappa, stations).generalized_force(&Kinematics {
            shaft_cos: alpha.cos(),
            shaft_sin: alpha.sin(),
            cage_cos: phi_c.cos(),
            cage_sin: phi_c.sin(),
            omega_rad_s: w,
            omega_dot_rad_s2: w_dot,
        });
        let blade = imbalance_force_by_hand(p.blade.mass * p.blade.radius, alpha, w, w_dot);
        let cage = imbalance_force_by_hand(p.bearing.cage_imbalance, phi_c, kappa * w, kappa * w_dot);
        let d = p.blade.axial_offset;
        let m = rotor_by_hand(&p).m;
        // Gravity on each part at its centre: Σ p_i × m_i g, the shaft part on the axis at x_s.
        let g = [p.environment.gravity_x, p.environment.gravity_y, p.environment.gravity_z];
        let centre = [d, p.blade.radius * alpha.cos(), p.blade.radius * alpha.sin()];
        let (mb, ms, xs) = (p.blade.mass, p.shaft.mass, p.shaft.center_x);
        let gravity_my = mb * (centre[2] * g[0] - centre[0] * g[2]) - ms * xs * g[2];
        let gravity_mz = mb * (centre[0] * g[1] - centre[1] * g[0]) + ms * xs * g[1];
        let mut want = [
            m * p.environment.gravity_x,
            blade[0] + m * p.environment.gravity_y,
            blade[1] + m * p.environment.gravity_z,
            -d * blade[1] + gravity_my,
            d * blade[0] + gravity_mz,
        ];
        for a in stations {
            want[1] += cage[0];
            want[2] += cage[1];
            want[3] -= a * cage[1];
            want[4] += a * cage[0];
        }
        let scale = want.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        for i in 0..5 {
            assert!((load[i] - want[i]).abs() <= 1e-13 * scale, "case {k}: Q_ext[{i}] = {} against {} by hand", load[i], want[i]);
        }
    }
}

/// docs/model.md §6 at one instant, all by hand: M(α) q̈ + G(ω) q̇ = Q_b + Q_m + Q_ext, with the ball
/// set, mounts (stiffness and damping), blade, cages, gravity and a rippled speed, at random
/// states; against the model's right-hand side.
#[test]
fn the_equations_of_motion_are_model_md_section_6_at_random_states() {
    use shutter_model::numerics::solver::OdeSystem;
    use shutter_model::rotor::dynamics::{ShutterModel, STATE_LEN};
    let mut p = Parameters::default();
    (p.mount.axial_stiffness, p.mount.radial_stiffness, p.mount.tilt_stiffness) = (3e7, 5e7, 2e4);
    (p.mount.axial_damping, p.mount.radial_damping, p.mount.tilt_damping) = (400.0, 700.0, 3.0);
    p.bearing.cage_imbalance = 0.02;
    (p.environment.gravity_y, p.environment.gravity_z) = (4.0, -7.0);
    (p.drive.ripple_amplitude, p.drive.ripple_order, p.drive.ripple_phase) = (0.1, 2.0, 0.3);
    let mut model = ShutterModel::new(&p).unwrap();
    let (w_nom, slope) = (1.5, 20.0);
    model.set_segment(shutter_model::rotor::drive::Segment { start_s: 0.0, end_s: f64::INFINITY, speed_rad_s: w_nom, slope_rad_s2: slope });
    let b = &p.bearing;
    let kappa = cage_ratio_by_hand(b);
    let mut rng = SplitMix(31);
    for k in 0..200 {
        let t = 0.5 * (1.0 + rng.symmetric());
        let (y, q, qd, alpha) = random_shaft_state(&mut rng, 1.0, b);
        // The speed (docs/model.md §5) on the line ω_nom + slope·t.
        let (wn, wn_dot) = (w_nom + slope * t, slope);
        let phi = p.drive.ripple_order * alpha + p.drive.ripple_phase;
        let w = wn * (1.0 + p.drive.ripple_amplitude * phi.sin());
        let w_dot =
            wn_dot * (1.0 + p.drive.ripple_amplitude * phi.sin()) + wn * p.drive.ripple_amplitude * p.drive.ripple_order * w * phi.cos();
        // Q = Q_b + Q_m + Q_ext.
        let mut total = bearing_force_by_hand(b, &q, &qd, kappa * alpha).force;
        let m = &p.mount;
        let (km, cm) = (
            [m.axial_stiffness, m.radial_stiffness, m.radial_stiffness, m.tilt_stiffness, m.tilt_stiffness],
            [m.axial_damping, m.radial_damping, m.radial_damping, m.tilt_damping, m.tilt_damping],
        );
        for i in 0..5 {
            total[i] -= km[i] * q[i] + cm[i] * qd[i];
        }
        let blade = imbalance_force_by_hand(p.blade.mass * p.blade.radius, alpha, w, w_dot);
        let cage = imbalance_force_by_hand(b.cage_imbalance, kappa * alpha, kappa * w, kappa * w_dot);
        let r = rotor_by_hand(&p);
        let mass = r.m;
        let s_ = [r.sx, r.u * alpha.cos(), r.u * alpha.sin()];
        let g = [p.environment.gravity_x, p.environment.gravity_y, p.environment.gravity_z];
        total[0] += mass * g[0];
        total[1] += blade[0] + 2.0 * cage[0] + mass * g[1];
        total[2] += blade[1] + 2.0 * cage[1] + mass * g[2];
        total[3] += -p.blade.axial_offset * blade[1] + (s_[2] * g[0] - s_[0] * g[2]);
        total[4] += p.blade.axial_offset * blade[0] + (s_[0] * g[1] - s_[1] * g[0]);
        for (a, _, _) in stations_by_hand(b) {
            total[3] -= a * cage[1];
            total[4] += a * cage[0];
        }
        // M(α) q̈ = Q − G q̇, G = I_p ω [[0, 1], [−1, 0]] on the tilts, by a general LU of the
        // hand-written 5×5 M (no block elimination here).
        let ip = r.ip;
        let rhs = nalgebra::Vector5::new(total[0], total[1], total[2], total[3] - ip * w * qd[4], total[4] + ip * w * qd[3]);
        let solved = matrix(mass_matrix_by_hand(&p, alpha)).lu().solve(&rhs).expect("M is positive definite");
        let want: [f64; 5] = std::array::from_fn(|i| solved[i]);
        let mut dydt = [0.0; STATE_LEN];
        model.derivative(t, &y, &mut dydt);
        assert_eq!(&dydt[..5], &qd, "case {k}: q̇");
        assert!((dydt[10] - w).abs() <= 1e-14 * w.abs().max(1.0), "case {k}: α̇ = {} against ω = {w}", dydt[10]);
        for i in 0..5 {
            let scale = want.iter().take(if i < 3 { 3 } else { 5 }).skip(if i < 3 { 0 } else { 3 }).fold(0.0f64, |m, v| m.max(v.abs()));
            assert!((dydt[5 + i] - want[i]).abs() <= 1e-11 * scale, "case {k}: q̈[{i}] = {} against {} by hand", dydt[5 + i], want[i]);
        }
    }
}

// ---- the plate reference point ---------------------------------------------------------------------

/// docs/model.md §7: moving the reference point leaves the force and changes the moment by −p × F.
#[test]
fn the_plate_moment_at_p_is_the_moment_at_o_minus_p_cross_f() {
    let mut at_o = Parameters::default();
    at_o.drive.hold_time = 0.2;
    // A ripple gives Mx a value of its own, so the x row of the transfer is tested too.
    at_o.drive.ripple_amplitude = 0.05;
    at_o.drive.ripple_order = 3.0;
    let mut at_p = at_o.clone();
    let p = [0.031, -0.052, 0.077];
    (at_p.plate.offset_x, at_p.plate.offset_y, at_p.plate.offset_z) = (p[0], p[1], p[2]);
    let profile = SpeedProfile::trapezoid(&at_o.drive);
    let (o, moved) = (run(&at_o, profile.clone(), 0.4, 1e-3), run(&at_p, profile, 0.4, 1e-3));
    let f: Vec<[f64; 3]> = (0..o.samples.len()).map(|k| ["Fx", "Fy", "Fz"].map(|c| column(&o, c)[k])).collect();
    for name in ["Fx", "Fy", "Fz"] {
        assert_eq!(column(&o, name), column(&moved, name), "{name} does not depend on the reference point");
    }
    let m_o: Vec<[f64; 3]> = (0..o.samples.len()).map(|k| ["Mx", "My", "Mz"].map(|c| column(&o, c)[k])).collect();
    let m_p: Vec<[f64; 3]> = (0..o.samples.len()).map(|k| ["Mx", "My", "Mz"].map(|c| column(&moved, c)[k])).collect();
    let transfer = |f: &[f64; 3]| [p[1] * f[2] - p[2] * f[1], p[2] * f[0] - p[0] * f[2], p[0] * f[1] - p[1] * f[0]];
    let largest_shift = f.iter().map(|f| transfer(f).iter().fold(0.0f64, |m, v| m.max(v.abs()))).fold(0.0, f64::max);
    assert!(largest_shift > 0.1, "the offset must move the moment visibly (|p × F| up to {largest_shift} N·m)");
    for k in 0..o.samples.len() {
        let pxf = transfer(&f[k]);
        for i in 0..3 {
            let expected = m_o[k][i] - pxf[i];
            assert!(
                (m_p[k][i] - expected).abs() <= 1e-13 * largest_shift.max(peak(&column(&o, "My"))),
                "sample {k}, M[{i}]: {} against {expected}",
                m_p[k][i]
            );
        }
    }
}

// ---- the static equilibrium with gravity -----------------------------------------------------------

/// Q_b(q) + m g = 0 solved by hand (docs/model.md §6, no mounts): the load applied in `increments` equal
/// steps, each solved by plain Newton on the hand-written ball set with a central-difference
/// Jacobian, so no step is far from its start and none needs damping.
fn static_equilibrium_by_hand(p: &Parameters, increments: usize) -> [f64; 5] {
    let b = &p.bearing;
    let cage = cage_ratio_by_hand(b) * p.initial.angle;
    let r = rotor_by_hand(p);
    let g = [p.environment.gravity_x, p.environment.gravity_y, p.environment.gravity_z];
    let s_ = [r.sx, r.u * p.initial.angle.cos(), r.u * p.initial.angle.sin()];
    // m g and the tilt components of S(α₀) × g.
    let load = [r.m * g[0], r.m * g[1], r.m * g[2], s_[2] * g[0] - s_[0] * g[2], s_[0] * g[1] - s_[1] * g[0]];
    let weight = [load[0], load[1], load[2]];
    let residual = |q: &[f64; 5], share: f64| -> nalgebra::Vector5<f64> {
        let f = bearing_force_by_hand(b, q, &[0.0; 5], cage).force;
        nalgebra::Vector5::from_fn(|i, _| f[i] + share * load[i])
    };
    // The length the contacts work at: δ₀, or the sag of one ball carrying the whole weight.
    let weight_norm = weight.iter().map(|w| w * w).sum::<f64>().sqrt();
    let length = preload_deflection_by_hand(b).max((weight_norm / ball_constant_by_hand(b)).powf(2.0 / 3.0));
    let lever = stations_by_hand(b)[0].2.abs();
    let mut q = [0.0; 5];
    for n in 1..=increments {
        let share = n as f64 / increments as f64;
        for _ in 0..50 {
            let r = residual(&q, share);
            let mut jacobian = nalgebra::Matrix5::zeros();
            for j in 0..5 {
                let step = if j < 3 { 1e-6 * length } else { 1e-6 * length / lever };
                let (mut plus, mut minus) = (q, q);
                plus[j] += step;
                minus[j] -= step;
                jacobian.set_column(j, &((residual(&plus, share) - residual(&minus, share)) / (2.0 * step)));
            }
            let update = jacobian.lu().solve(&r).expect("the ball set carries the load");
            for i in 0..5 {
                q[i] -= update[i];
            }
            if update.iter().take(3).all(|u| u.abs() < 1e-13 * length) {
                break;
            }
        }
    }
    q
}

/// A bearing pair whose preload is all but gone (1e-10 N), under the shaft's weight on the ground:
/// at the centred shaft the balls are so soft that the whole Newton step would throw the shaft out
/// of its races (the test checks that first), while the stiffening Hertz contacts hold it a few µm
/// lower. The start must be the equilibrium the load continuation by hand finds: a Newton iteration
/// without its step control refuses the start, and one whose control is broken never ends.
#[test]
fn a_shaft_on_unpreloaded_bearings_settles_where_the_hand_written_ball_set_holds_its_weight() {
    let mut p = Parameters::default();
    // No imbalance, the default totals with the centre of mass at O.
    rotor_at_o(&mut p, 1.5, 0.0365, 0.0547, 0.0183);
    p.bearing.cage_imbalance = 0.0;
    p.bearing.preload = 1e-10;
    p.environment.gravity_y = -9.81;
    p.initial.angle = 0.4;
    let b = &p.bearing;
    let weight = rotor_by_hand(&p).m * p.environment.gravity_y;
    let k_radial = b.balls as f64 * ball_stiffness_by_hand(b) * b.contact_angle.cos().powi(2);
    let limit = 0.1 * b.ball_diameter;
    assert!((weight / k_radial).abs() > limit, "the whole Newton step, {} m, stays inside the races", weight / k_radial);

    let expected = static_equilibrium_by_hand(&p, 200);
    let model = shutter_model::rotor::dynamics::ShutterModel::new(&p).expect("valid parameters");
    let start = model.initial_state(p.initial.angle).expect("the bearings carry this load");
    assert!(expected[1].abs() < 0.01 * limit, "the weight sinks the shaft by {} m", expected[1]);
    for i in 0..5 {
        let scale = if i < 3 { expected[1].abs() } else { expected[1].abs() / stations_by_hand(b)[0].2.abs() };
        assert!((start[i] - expected[i]).abs() <= 1e-9 * scale, "q[{i}] = {} at the start, {} by hand", start[i], expected[i]);
    }
    assert!(start[5..10].iter().all(|v| *v == 0.0), "the shaft starts at rest: {:?}", &start[5..10]);
    assert_eq!(start[10], p.initial.angle);
}

/// A load the bearings cannot carry (the shaft would have to sink by more than a tenth of the ball
/// diameter) is refused at the start, by name and with the load, not run until the integrator gives up.
#[test]
fn a_load_beyond_the_bearings_is_refused_with_the_load_and_the_reason() {
    let mut p = Parameters::default();
    p.shaft.mass = 1.0e4 - p.blade.mass;
    p.environment.gravity_z = -100.0;
    // A single ball carrying the whole weight at the limit sag Δ = 0.1 D_b needs K_b = m g/Δ^1.5;
    // with a tenth of that K_b every ball together cannot hold the shaft inside the limit.
    let limit = 0.1 * p.bearing.ball_diameter;
    p.bearing.hertz_constant = 0.1 * (rotor_by_hand(&p).m * 100.0) / limit.powf(1.5);
    let err = match shutter_model::rotor::dynamics::ShutterModel::new(&p).and_then(|m| m.initial_state(0.0)) {
        Ok(q) => panic!("a start at {:?} m was accepted", &q[..3]),
        Err(e) => e.to_string(),
    };
    assert!(err.contains("cannot carry the load"), "{err}");
    assert!(err.contains("-1000000"), "the message names the load, m g = -1e6 N: {err}");
}

// ---- the mounts ----------------------------------------------------------------------------------

/// A radial mount in parallel with the bearings carries gravity with them: the shaft settles at
/// m g / (k_radial + k_m) (to the Hertz contacts' second-order nonlinearity) and stays there. A model
/// that leaves the mount out of the equilibrium, or out of the equations of motion, fails one of the two.
#[test]
fn a_radial_mount_shares_the_static_load_and_the_shaft_stays_at_that_equilibrium() {
    let mut p = Parameters::default();
    p.blade.mass = 0.0;
    p.bearing.cage_imbalance = 0.0;
    p.environment.gravity_y = -9.81;
    p.mount.radial_stiffness = 1.0e8;
    let b = &p.bearing;
    let k_radial = b.balls as f64 * ball_stiffness_by_hand(b) * b.contact_angle.cos().powi(2);
    let expected = rotor_by_hand(&p).m * p.environment.gravity_y / (k_radial + p.mount.radial_stiffness);
    let series = run(&p, SpeedProfile::Constant { speed_rad_s: 0.0 }, 0.05, 1e-4);
    let y = column(&series, "shaft.y");
    // The radial approach is a few percent of δ₀; the first-order change of the ball stiffnesses
    // cancels between opposite balls, the second order is (Δ/δ₀)² ≈ 1e-3.
    let ratio = (expected / preload_deflection_by_hand(b)).abs();
    assert!((y[0] - expected).abs() <= 2.0 * ratio * ratio * expected.abs(), "settled at {} m, closed form {expected} m", y[0]);
    // At rest the solver's error per step is held to 1e-9 of δ₀ (2e-15 m); without the mount in the
    // equations of motion the shaft would sink by m g/k_radial − m g/(k_radial + k_m) ≈ 5e-8 m.
    let drift = y.iter().map(|v| (v - y[0]).abs()).fold(0.0, f64::max);
    assert!(drift <= 1e-7 * preload_deflection_by_hand(b), "the shaft moved {drift} m from its equilibrium");
    // And the plate carries the weight, to the force of that drift on both supports.
    let fy = column(&series, "Fy");
    let weight = rotor_by_hand(&p).m * p.environment.gravity_y;
    let allowed = 1e-7 * preload_deflection_by_hand(b) * (k_radial + p.mount.radial_stiffness);
    assert!(
        fy.iter().all(|f| (f - weight).abs() <= allowed),
        "Fy from {:?} N, the weight {weight} N",
        fy.iter().fold((f64::MAX, f64::MIN), |(a, z), f| (a.min(*f), z.max(*f)))
    );
}

/// A tilt mount as stiff as the bearing pair moves the rocking mode the start impact rings from
/// √(k_tilt/I₁) to √(2 k_tilt/I₁): the stroke's spectrum shows it there, not at 120 Hz.
#[test]
fn a_tilt_mount_stiffens_the_rocking_mode_the_stroke_rings() {
    let mut p = Parameters::default();
    let b = &p.bearing;
    let k_tilt = tilt_stiffness_by_hand(b);
    p.mount.tilt_stiffness = k_tilt;
    p.drive.hold_time = 1.0;
    let f_mounted = ((k_tilt + p.mount.tilt_stiffness) / rotor_by_hand(&p).i1).sqrt() / (2.0 * PI);
    let f_bare = (k_tilt / rotor_by_hand(&p).i1).sqrt() / (2.0 * PI);
    let dt = 2e-4;
    let series = run(&p, SpeedProfile::trapezoid(&p.drive), 1.11, dt);
    // One second of ringing after the start ramp, 1 Hz bins.
    let from = (0.11 / dt).round() as usize;
    let my: Vec<f64> = column(&series, "My")[from..from + 5000].to_vec();
    let spectrum = amplitude_spectrum(&my, 1.0 / dt, Window::Hann).unwrap();
    let (f_peak, _) = spectrum.peak_in(0.7 * f_bare, 1.5 * f_mounted).unwrap();
    assert!(
        (f_peak - f_mounted).abs() <= spectrum.resolution_hz,
        "peak at {f_peak} Hz; mounted mode {f_mounted} Hz, without the mount {f_bare} Hz"
    );
}

// ---- the speed ripple ----------------------------------------------------------------------------

/// docs/model.md §5 at constant ω_nom: ω = ω_nom (1 + ε sin(n_r α + ψ_r)) and the drive reaction
/// Mx = −I_p ω̇ with ω̇ = ω_nom ε n_r ω cos(n_r α + ψ_r), checked against the closed form at the
/// output's own α and against the derivative of the output ω itself.
#[test]
fn the_ripple_gives_the_speed_and_drive_torque_of_its_closed_form() {
    let mut p = Parameters::default();
    let (w_nom, eps, order, phase) = (1.3, 0.04, 3.0, 0.4);
    (p.drive.ripple_amplitude, p.drive.ripple_order, p.drive.ripple_phase) = (eps, order, phase);
    let dt = 1e-3;
    let series = run(&p, SpeedProfile::Constant { speed_rad_s: w_nom }, 2.0, dt);
    let (alpha, omega, mx) = (column(&series, "shaft.angle"), column(&series, "shaft.speed"), column(&series, "Mx"));
    let ip = rotor_by_hand(&p).ip;
    let mx_peak = ip * w_nom * eps * order * w_nom * (1.0 + eps);
    for k in 0..alpha.len() {
        let arg = order * alpha[k] + phase;
        let w = w_nom * (1.0 + eps * arg.sin());
        assert!((omega[k] - w).abs() <= 1e-12 * w_nom, "sample {k}: ω = {} against {w}", omega[k]);
        let mx_closed = -ip * w_nom * eps * order * w * arg.cos();
        assert!((mx[k] - mx_closed).abs() <= 1e-12 * mx_peak, "sample {k}: Mx = {} against {mx_closed}", mx[k]);
    }
    // Central differences of the output speed: error (dt²/6) |ω⃛| ≈ 2e-7 |ω̇|.
    let mut largest: f64 = 0.0;
    for k in 1..alpha.len() - 1 {
        let w_dot = (omega[k + 1] - omega[k - 1]) / (2.0 * dt);
        largest = largest.max((mx[k] + ip * w_dot).abs());
    }
    assert!(largest <= 1e-5 * mx_peak, "Mx differs from −I_p dω/dt by {largest} N·m (peak {mx_peak})");
    // α̇ = ω: the angle is the integral of the speed (trapezoid rule, error (dt²/12) |ω̈| per step).
    let mut integral = alpha[0];
    for k in 1..alpha.len() {
        integral += 0.5 * dt * (omega[k] + omega[k - 1]);
        assert!((integral - alpha[k]).abs() <= 1e-6, "sample {k}: α = {} against ∫ω = {integral}", alpha[k]);
    }
}

// ---- the gyroscopic split ------------------------------------------------------------------------

/// docs/model.md §3, §8: with I₁ = I₂ = I, no damping and a spinning shaft, the rocking pair splits into
/// forward and backward whirl, I ω² ∓ I_p Ω ω − k_tilt = 0, ω± = (√(I_p²Ω² + 4 I k_tilt) ± I_p Ω)/(2I).
#[test]
fn the_rocking_pair_splits_into_forward_and_backward_whirl_by_the_gyroscopic_term() {
    let mut p = Parameters::default();
    // The rotor with its centre of mass at O (C = 0): the closed form below is of that rotor.
    rotor_at_o(&mut p, 1.5, 0.0365, 0.0365, 0.0183);
    p.bearing.contact_damping = 0.0;
    let b = &p.bearing;
    let k_tilt = tilt_stiffness_by_hand(b);
    let (i, ip) = (rotor_by_hand(&p).i1, rotor_by_hand(&p).ip);
    for spin in [0.0, 20.0, -50.0] {
        let analysis = modes::analyse(&p, 0.3, spin).unwrap();
        let mut rocking: Vec<f64> = analysis.modes.iter().filter(|m| m.kind.contains("rocking")).map(|m| m.damped_frequency_hz).collect();
        rocking.sort_by(f64::total_cmp);
        let root = (ip * ip * spin * spin + 4.0 * i * k_tilt).sqrt();
        let expected = [(root - ip * spin.abs()) / (2.0 * i), (root + ip * spin.abs()) / (2.0 * i)].map(|w| w / (2.0 * PI));
        assert_eq!(rocking.len(), 2, "{:?}", analysis.modes);
        // The Schur iteration resolves the double root at Ω = 0 to about √ε: 1e-7 relative.
        for (got, want) in rocking.iter().zip(expected) {
            assert!((got - want).abs() <= 1e-7 * want, "Ω = {spin} rad/s: rocking at {rocking:?} Hz, whirl closed form {expected:?} Hz");
        }
        if spin != 0.0 {
            // The split itself (≈ I_p Ω / (2π I)) is what a model without G would miss.
            let split = rocking[1] - rocking[0];
            assert!((split - ip * spin.abs() / (2.0 * PI * i)).abs() <= 1e-6 * split, "split {split} Hz");
        }
    }
}

/// Undamped, with I₁ ≠ I₂ and J(α) = R diag(I₁, I₂) Rᵀ (G commutes with R), the rocking pair solves
/// (k − ω² I₁)(k − ω² I₂) = ω² (I_p Ω)²: the mode about the larger inertia (lower at rest) goes down as
/// backward whirl, the other up as forward whirl. At 1e4 rad/s the forward whirl (670 Hz) passes the
/// axial mode (571 Hz, left alone by G), so pairing by sort order gave the θy mode the axial frequency.
#[test]
fn each_rocking_mode_keeps_its_own_whirl_when_the_forward_whirl_passes_the_axial_mode() {
    let mut p = Parameters::default();
    // The rotor with its centre of mass at O (C = 0): the closed form below is of that rotor.
    rotor_at_o(&mut p, 1.5, 0.0365, 0.0547, 0.0183);
    p.bearing.contact_damping = 0.0;
    let b = &p.bearing;
    let k = tilt_stiffness_by_hand(b);
    let k_axial = 2.0 * b.balls as f64 * ball_stiffness_by_hand(b) * b.contact_angle.sin().powi(2);
    let f_axial = (k_axial / rotor_by_hand(&p).m).sqrt() / (2.0 * PI);
    let (i1, i2, ip) = (rotor_by_hand(&p).i1, rotor_by_hand(&p).i2, rotor_by_hand(&p).ip);
    assert!(i2 > i1, "the defaults put the larger inertia about the blade normal");
    for (alpha, spin) in [(0.0, 20.0), (0.7, 3e3), (0.0, 1e4), (0.7, 1e4), (0.0, -1e4)] {
        let analysis = modes::analyse(&p, alpha, spin).unwrap();
        let g = ip * spin;
        let (qa, qb, qc) = (i1 * i2, k * (i1 + i2) + g * g, k * k);
        let high2 = (qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        let (low, high) = ((qc / qa / high2).sqrt() / (2.0 * PI), high2.sqrt() / (2.0 * PI));
        let (lower, upper) = (&analysis.modes[0], &analysis.modes[1]);
        let near = |x: f64, y: f64| (x - y).abs() <= 1e-9 * y;
        assert!(near(lower.frequency_hz, (k / i2).sqrt() / (2.0 * PI)) && near(upper.frequency_hz, (k / i1).sqrt() / (2.0 * PI)));
        assert!(near(lower.damped_frequency_hz, low), "α = {alpha}, Ω = {spin}: {} Hz, closed form {low} Hz", lower.damped_frequency_hz);
        assert!(near(upper.damped_frequency_hz, high), "α = {alpha}, Ω = {spin}: {} Hz, closed form {high} Hz", upper.damped_frequency_hz);
        assert_eq!((lower.whirl, upper.whirl), (Some(modes::Whirl::Backward), Some(modes::Whirl::Forward)), "α = {alpha}, Ω = {spin}");
        let axial = analysis.modes.iter().find(|m| m.kind.contains("axial")).unwrap();
        assert!(near(axial.damped_frequency_hz, f_axial) && axial.whirl.is_none(), "α = {alpha}, Ω = {spin}: {axial:?}");
        assert!(analysis.modes.iter().all(|m| m.damping_ratio.abs() <= 1e-9), "undamped: {:?}", analysis.modes);
        if spin.abs() == 1e4 {
            assert!(high > f_axial, "the premise: the forward whirl ({high} Hz) passes the axial mode ({f_axial} Hz)");
        }
    }
}

/// With no mounts the contact damping is proportional to the contact stiffness, C = (c_b/k_b) K, and
/// G couples only θy with θz: the axial and radial modes keep ζ = (c_b/k_b) ωₙ/2 and ω_d = ωₙ √(1 − ζ²)
/// at any speed, and at rest every mode does. Sorting the damped modes gave the axial mode a rocking
/// mode's ζ (0.0105 instead of 0.172) at 1e4 rad/s.
#[test]
fn each_damping_ratio_belongs_to_its_shape_at_any_speed() {
    let mut p = Parameters::default();
    // The rotor with its centre of mass at O (C = 0): the closed form below is of that rotor.
    rotor_at_o(&mut p, 1.5, 0.0365, 0.0547, 0.0183);
    let b = &p.bearing;
    let kb = ball_stiffness_by_hand(b);
    let beta = b.contact_damping / kb;
    let z = b.balls as f64;
    let (sa, ca) = (b.contact_angle.sin(), b.contact_angle.cos());
    let w_axial = (2.0 * z * kb * sa * sa / rotor_by_hand(&p).m).sqrt();
    let w_radial = (z * kb * ca * ca / rotor_by_hand(&p).m).sqrt();
    let k_tilt = tilt_stiffness_by_hand(b);
    for spin in [0.0, 50.0, -50.0, 5e3, 1e4, -1e4] {
        let analysis = modes::analyse(&p, 0.4, spin).unwrap();
        for m in &analysis.modes {
            let w = if m.kind.contains("axial") {
                w_axial
            } else if m.kind.contains("radial") {
                w_radial
            } else if spin == 0.0 {
                2.0 * PI * m.frequency_hz
            } else {
                continue;
            };
            let zeta = beta * w / 2.0;
            assert!((m.damping_ratio - zeta).abs() <= 1e-9 * zeta, "Ω = {spin}, {}: ζ = {} against {zeta}", m.kind, m.damping_ratio);
            let f_d = w * (1.0 - zeta * zeta).sqrt() / (2.0 * PI);
            assert!(
                (m.damped_frequency_hz - f_d).abs() <= 1e-9 * f_d,
                "Ω = {spin}, {}: {} Hz against {f_d} Hz",
                m.kind,
                m.damped_frequency_hz
            );
        }
        // The rocking frequencies at rest, so that the loop above checked the right two.
        if spin == 0.0 {
            let f = |i: f64| (k_tilt / i).sqrt() / (2.0 * PI);
            let rocking: Vec<f64> = analysis.modes.iter().filter(|m| m.kind.contains("rocking")).map(|m| m.frequency_hz).collect();
            assert!(
                (rocking[0] - f(rotor_by_hand(&p).i2)).abs() <= 1e-9 * rocking[0]
                    && (rocking[1] - f(rotor_by_hand(&p).i1)).abs() <= 1e-9 * rocking[1]
            );
        }
    }
}

/// An isotropic rotor (I₁ = I₂ = I) with C = β K: r = θy + i θz obeys I r̈ + (β k − i I_p Ω) ṙ + k r = 0,
/// so its two roots λ give the rocking pair's ζ = −Re λ/|λ| and ω_d = |Im λ|; a root with Im λ > 0 turns
/// r, and the axis' tip (θz, −θy), the way +x does: with the spin when Ω > 0.
#[test]
fn a_damped_isotropic_rotor_whirls_by_the_complex_closed_form() {
    use nalgebra::Complex;
    let mut p = Parameters::default();
    // The rotor with its centre of mass at O (C = 0): the closed form below is of that rotor.
    rotor_at_o(&mut p, 1.5, 0.0365, 0.0365, 0.0183);
    let b = &p.bearing;
    let (k, beta) = (tilt_stiffness_by_hand(b), b.contact_damping / ball_stiffness_by_hand(b));
    let (i, ip) = (rotor_by_hand(&p).i1, rotor_by_hand(&p).ip);
    for spin in [30.0, -30.0, 1e4, -1e4] {
        let analysis = modes::analyse(&p, 1.1, spin).unwrap();
        let c = Complex::new(beta * k, -ip * spin);
        let root = (c * c - 4.0 * i * k).sqrt();
        let expected: Vec<(f64, f64, modes::Whirl)> = [(-c + root) / (2.0 * i), (-c - root) / (2.0 * i)]
            .iter()
            .map(|l| {
                let turns_with_x = l.im > 0.0;
                let whirl = if turns_with_x == (spin > 0.0) { modes::Whirl::Forward } else { modes::Whirl::Backward };
                (-l.re / l.norm(), l.im.abs() / (2.0 * PI), whirl)
            })
            .collect();
        let rocking: Vec<&modes::Mode> = analysis.modes.iter().filter(|m| m.kind.contains("rocking")).collect();
        assert_eq!(rocking.len(), 2);
        for m in &rocking {
            let &(zeta, f_d, _) = expected.iter().find(|e| Some(e.2) == m.whirl).unwrap_or_else(|| panic!("Ω = {spin}: {m:?}"));
            assert!((m.damping_ratio - zeta).abs() <= 1e-7 * zeta, "Ω = {spin}: ζ = {} against {zeta} ({expected:?})", m.damping_ratio);
            assert!((m.damped_frequency_hz - f_d).abs() <= 1e-7 * f_d, "Ω = {spin}: {} Hz against {f_d} Hz", m.damped_frequency_hz);
        }
        assert_ne!(rocking[0].whirl, rocking[1].whirl, "Ω = {spin}: one forward, one backward");
    }
}

/// docs/model.md §8: every mode shape solves (K_lin − ωₙ² M(α)) v = 0 with K_lin = Σ k_b NᵀN and M
/// written here from §2 and §3 (with the coupling C(α)), is scaled so its largest component is +1, and
/// is named after the coordinate of the largest kinetic energy; at an angle where J(α) is not diagonal, with both arrangements.
#[test]
fn every_mode_shape_is_an_eigenvector_of_the_hand_written_stiffness_and_mass() {
    for arrangement in [Arrangement::DB, Arrangement::DF] {
        let mut p = Parameters::default();
        p.bearing.arrangement = arrangement;
        let alpha = 0.7;
        let b = &p.bearing;
        let (sa, ca) = (b.contact_angle.sin(), b.contact_angle.cos());
        let kb = ball_stiffness_by_hand(b);
        let mut k = nalgebra::Matrix5::<f64>::zeros();
        for (_a, s, lambda) in stations_by_hand(b) {
            for j in 0..b.balls {
                let phi = 2.0 * PI * j as f64 / b.balls as f64;
                let n = nalgebra::Vector5::new(s * sa, ca * phi.cos(), ca * phi.sin(), lambda * phi.sin(), -lambda * phi.cos());
                k += kb * n * n.transpose();
            }
        }
        let mass = matrix(mass_matrix_by_hand(&p, alpha));
        let names = ["x (axial)", "y (radial)", "z (radial)", "θy (rocking)", "θz (rocking)"];
        let analysis = modes::analyse(&p, alpha, 0.0).unwrap();
        for mode in &analysis.modes {
            let v = nalgebra::Vector5::from(mode.shape);
            let w2 = (2.0 * PI * mode.frequency_hz).powi(2);
            let residual = (k * v - w2 * mass * v).norm();
            assert!(
                residual <= 1e-8 * (k * v).norm(),
                "{arrangement:?}: the {} Hz shape {:?} leaves (K − ω²M)v = {residual}",
                mode.frequency_hz,
                mode.shape
            );
            let largest = (0..5).max_by(|&a, &c| mode.shape[a].abs().total_cmp(&mode.shape[c].abs())).unwrap();
            assert_eq!(mode.shape[largest], 1.0, "{arrangement:?}: {:?}", mode.shape);
            // Named by kinetic energy M_ii v_i² (the components are in m and rad).
            let energy = |i: usize| mass[(i, i)] * mode.shape[i].powi(2);
            let dominant = (0..5).max_by(|&a, &c| energy(a).total_cmp(&energy(c))).unwrap();
            assert_eq!(mode.kind, names[dominant]);
        }
    }
}

// ---- the drive -----------------------------------------------------------------------------------

/// docs/model.md §5's trapezoid (Fig. 12), right-continuous in ω̇: (ω_nom, ω̇_nom) at t.
fn trapezoid_by_hand(t: f64, w: f64, t0: f64, ta: f64, th: f64, td: f64) -> (f64, f64) {
    let (t1, t2, t3) = (t0 + ta, t0 + ta + th, t0 + ta + th + td);
    if t < t0 || t >= t3 {
        (0.0, 0.0)
    } else if t < t1 {
        (w * (t - t0) / ta, w / ta)
    } else if t < t2 {
        (w, 0.0)
    } else {
        (w * (t3 - t) / td, -w / td)
    }
}

#[test]
fn the_trapezoid_is_the_closed_form_with_its_corners_and_segments() {
    let (w, t0, ta, th, td) = (-1.7, 0.25, 0.04, 0.5, 0.08);
    let profile = SpeedProfile::Trapezoid { speed_rad_s: w, start_s: t0, accel_s: ta, hold_s: th, decel_s: td };
    let corners = [t0, t0 + ta, t0 + ta + th, t0 + ta + th + td];
    assert_eq!(profile.corners(), corners);
    assert_eq!(profile.end_time(), Some(corners[3]));
    let mut times: Vec<f64> = (0..=1000).map(|k| k as f64 * 1e-3).collect();
    times.extend(corners.iter().flat_map(|&c| [c, c.next_down(), c.next_up()]));
    for &t in &times {
        let (speed, slope) = profile.nominal(t);
        let (want, want_slope) = trapezoid_by_hand(t, w, t0, ta, th, td);
        assert!(
            (speed - want).abs() <= 1e-12 && (slope - want_slope).abs() <= 1e-9,
            "t = {t}: ({speed}, {slope}) against ({want}, {want_slope})"
        );
        // The segment after t covers t, ends at the next corner, and its line is the profile's.
        let segment = profile.segment_after(t);
        assert!(segment.start_s <= t && t < segment.end_s, "t = {t}: segment {segment:?}");
        let next = corners.iter().copied().find(|&c| c > t).unwrap_or(f64::INFINITY);
        assert_eq!(segment.end_s, next, "t = {t}: the segment must end at the next corner");
        let mid = if next.is_finite() { 0.5 * (t + next) } else { t + 1.0 };
        let (on_line, _) = segment.nominal(mid);
        assert!((on_line - trapezoid_by_hand(mid, w, t0, ta, th, td).0).abs() <= 1e-12, "t = {t}: the line at {mid}");
    }
    for open in [
        SpeedProfile::Constant { speed_rad_s: 0.3 },
        SpeedProfile::External { segment: shutter_model::rotor::drive::Segment::constant(0.0, 0.3) },
    ] {
        assert_eq!(open.end_time(), None, "{open:?} never ends");
        assert_eq!(open.nominal(12.0), (0.3, 0.0));
    }
}

#[test]
fn a_table_interpolates_linearly_holds_its_ends_and_refuses_bad_rows() {
    let points = vec![(0.1, 0.0), (0.3, 1.2), (0.35, 1.2), (0.9, -0.4), (1.0, 0.0)];
    let profile = SpeedProfile::table(points.clone()).unwrap();
    assert_eq!(profile.corners(), points.iter().map(|p| p.0).collect::<Vec<_>>());
    assert_eq!(profile.end_time(), Some(1.0));
    let by_hand = |t: f64| -> (f64, f64) {
        if t < points[0].0 {
            return (points[0].1, 0.0);
        }
        for w in points.windows(2) {
            let ((t0, w0), (t1, w1)) = (w[0], w[1]);
            if t < t1 {
                let slope = (w1 - w0) / (t1 - t0);
                return (w0 + slope * (t - t0), slope);
            }
        }
        (points[points.len() - 1].1, 0.0)
    };
    let mut times: Vec<f64> = (0..=1200).map(|k| -0.05 + k as f64 * 1e-3).collect();
    times.extend(points.iter().flat_map(|&(c, _)| [c, c.next_down(), c.next_up()]));
    for t in times {
        let (speed, slope) = profile.nominal(t);
        let (want, want_slope) = by_hand(t);
        assert!(
            (speed - want).abs() <= 1e-12 && (slope - want_slope).abs() <= 1e-9,
            "t = {t}: ({speed}, {slope}) against ({want}, {want_slope})"
        );
        let segment = profile.segment_after(t);
        assert!(segment.start_s <= t && t < segment.end_s, "t = {t}: segment {segment:?}");
    }
    // Limits are inclusive: ±50 rad/s is allowed, a row at the same time as the previous is not.
    assert!(SpeedProfile::table(vec![(0.0, 50.0), (1.0, -50.0)]).is_ok());
    assert!(SpeedProfile::table(vec![(0.0, 1.0)]).is_ok(), "one row: a constant speed");
    let refused = |rows: Vec<(f64, f64)>, fragment: &str| {
        let message = SpeedProfile::table(rows.clone()).unwrap_err().to_string();
        assert!(message.contains(fragment), "{rows:?}: '{message}' should say '{fragment}'");
    };
    refused(vec![], "no (time, speed) rows");
    refused(vec![(0.0, 0.0), (f64::NAN, 1.0)], "row 2");
    refused(vec![(0.0, 0.0), (1.0, f64::INFINITY)], "must be finite");
    refused(vec![(0.0, 0.0), (1.0, 50.5)], "allowed -50 ≤ speed ≤ 50");
    refused(vec![(0.0, 0.0), (1.0, -50.5)], "row 2: speed -50.5");
    refused(vec![(0.0, 0.0), (0.5, 1.0), (0.5, 2.0)], "row 3: time 0.5 s must be greater");
    refused(vec![(0.0, 0.0), (0.5, 1.0), (0.4, 2.0)], "row 3");
}

/// docs/model.md §5's ripple on any nominal line: ω = ω_nom (1 + ε sin φ), ω̇ = ω̇_nom (1 + ε sin φ) +
/// ω_nom ε n_r ω cos φ with φ = n_r α + ψ_r, at random lines and angles (ramps included).
#[test]
fn the_ripple_applies_model_md_on_ramps_as_on_holds() {
    let mut rng = SplitMix(5);
    for _ in 0..200 {
        let ripple = shutter_model::rotor::drive::Ripple {
            amplitude: 0.5 * (rng.symmetric() + 1.0),
            order: 1.0 + 5.0 * (rng.symmetric() + 1.0),
            phase_rad: 3.0 * rng.symmetric(),
        };
        let (w_nom, w_nom_dot, alpha) = (2.0 * rng.symmetric(), 40.0 * rng.symmetric(), 10.0 * rng.symmetric());
        let phi = ripple.order * alpha + ripple.phase_rad;
        let w = w_nom * (1.0 + ripple.amplitude * phi.sin());
        let w_dot = w_nom_dot * (1.0 + ripple.amplitude * phi.sin()) + w_nom * ripple.amplitude * ripple.order * w * phi.cos();
        let (got, got_dot) = ripple.apply((w_nom, w_nom_dot), alpha);
        assert!(
            (got - w).abs() <= 1e-14 * (1.0 + w.abs()) && (got_dot - w_dot).abs() <= 1e-12 * (1.0 + w_dot.abs()),
            "{ripple:?} at ({w_nom}, {w_nom_dot}), α = {alpha}"
        );
    }
    let none = shutter_model::rotor::drive::Ripple { amplitude: 0.0, order: 3.0, phase_rad: 1.0 };
    assert_eq!(none.apply((0.7, -2.0), 1.3), (0.7, -2.0));
}

/// docs/model.md §8 with mounts: the axial mode is decoupled, K = 2 Z k_b sin² α_c + k_m and
/// C = 2 Z c_b sin² α_c + c_m, so ωₙ = √(K/m) and ζ = C / (2 √(K m)), ω_d = ωₙ √(1 − ζ²); a damper
/// past critical makes it overdamped (two real roots, ζ > 1, no damped frequency), and still ωₙ, ζ.
#[test]
fn an_axial_mount_spring_and_damper_set_the_axial_mode_by_its_closed_form() {
    for mount_damping in [900.0, 5.0e4] {
        let mut p = Parameters::default();
        // The rotor with its centre of mass at O (C = 0): the closed form below is of that rotor.
        rotor_at_o(&mut p, 1.5, 0.0365, 0.0547, 0.0183);
        (p.mount.axial_stiffness, p.mount.axial_damping) = (1.2e7, mount_damping);
        let b = &p.bearing;
        let sin2 = b.contact_angle.sin().powi(2);
        let stiffness = 2.0 * b.balls as f64 * ball_stiffness_by_hand(b) * sin2 + p.mount.axial_stiffness;
        let damping = 2.0 * b.balls as f64 * b.contact_damping * sin2 + p.mount.axial_damping;
        let analysis = modes::analyse(&p, 0.0, 0.0).unwrap();
        let axial: Vec<_> = analysis.modes.iter().filter(|m| m.kind.contains("axial")).collect();
        assert_eq!(axial.len(), 1, "one axial mode: {:?}", analysis.modes);
        let axial = axial[0];
        let f = (stiffness / rotor_by_hand(&p).m).sqrt() / (2.0 * PI);
        let zeta = damping / (2.0 * (stiffness * rotor_by_hand(&p).m).sqrt());
        assert!((axial.frequency_hz - f).abs() <= 1e-9 * f, "axial mode at {} Hz, closed form {f} Hz", axial.frequency_hz);
        assert!((axial.damping_ratio - zeta).abs() <= 1e-9 * zeta, "axial damping ratio {}, closed form {zeta}", axial.damping_ratio);
        let damped = if zeta < 1.0 { f * (1.0 - zeta * zeta).sqrt() } else { 0.0 };
        assert!(
            (axial.damped_frequency_hz - damped).abs() <= 1e-9 * f,
            "damped frequency {} Hz, closed form {damped} Hz",
            axial.damped_frequency_hz
        );
        assert_eq!(zeta > 1.0, mount_damping > 1e4, "the second case is overdamped: ζ = {zeta}");
        // The other four modes stay underdamped and keep their frequencies' count.
        assert_eq!(analysis.modes.len(), 5);
    }
}

/// Two overdamped modes at once, the axial (ζ ≈ 9.5) and the repeated radial pair (ζ ≈ 5.7), by their
/// mount dampers: six real roots, the slow ones of the radial pair faster than the axial's slow one
/// and slower than its fast one. Each mode's two roots are found by shape: pairing the sorted roots
/// two by two gave ωₙ and ζ of no mode.
#[test]
fn two_overdamped_modes_each_keep_their_closed_form() {
    let mut p = Parameters::default();
    // The rotor with its centre of mass at O (C = 0): the closed form below is of that rotor.
    rotor_at_o(&mut p, 1.5, 0.0365, 0.0547, 0.0183);
    (p.mount.axial_damping, p.mount.radial_damping) = (1e5, 1.5e5);
    let b = &p.bearing;
    let (z, kb, m) = (b.balls as f64, ball_stiffness_by_hand(b), rotor_by_hand(&p).m);
    let (sin2, cos2) = (b.contact_angle.sin().powi(2), b.contact_angle.cos().powi(2));
    let cases = [
        ("axial", 2.0 * z * kb * sin2, 2.0 * z * b.contact_damping * sin2 + p.mount.axial_damping),
        ("radial", z * kb * cos2, z * b.contact_damping * cos2 + p.mount.radial_damping),
    ];
    for spin in [0.0, 1e4] {
        let analysis = modes::analyse(&p, 0.2, spin).unwrap();
        for (kind, stiffness, damping) in cases {
            let f = (stiffness / m).sqrt() / (2.0 * PI);
            let zeta = damping / (2.0 * (stiffness * m).sqrt());
            assert!(zeta > 5.0, "{kind}: the premise, overdamped: ζ = {zeta}");
            let found: Vec<_> = analysis.modes.iter().filter(|x| x.kind.contains(kind)).collect();
            assert_eq!(found.len(), if kind == "axial" { 1 } else { 2 });
            for mode in found {
                assert!((mode.frequency_hz - f).abs() <= 1e-9 * f, "Ω = {spin}, {kind}: {} Hz against {f} Hz", mode.frequency_hz);
                assert!((mode.damping_ratio - zeta).abs() <= 1e-8 * zeta, "Ω = {spin}, {kind}: ζ = {} against {zeta}", mode.damping_ratio);
                assert_eq!(mode.damped_frequency_hz, 0.0, "{kind}: overdamped");
            }
        }
    }
}

// ---- the rotor as a rigid body of parts (docs/model.md §3) ------------------------------------------

/// Newton for each part, by point kinematics and no mass matrix: at rest in spin (ω = 0), the centre
/// c_i of each part accelerates at ü + θ̈ × c_i, so Σ m_i (ü + θ̈ × c_i) = F_support + m g and, about O,
/// Σ c_i × m_i (ü + θ̈ × c_i) + I_st θ̈ = M_support + Σ c_i × m_i g (tilt components), with the blade a
/// point mass (no own inertia) and the shaft part off O. A model that leaves the first moment out of
/// M (C = 0) puts the blade's centre where its acceleration does not match the force.
#[test]
fn each_part_obeys_newton_by_the_point_kinematics_of_its_centre() {
    use shutter_model::rotor::dynamics::ShutterModel;
    let mut p = Parameters::default();
    p.shaft.center_x = -0.02;
    (p.blade.inertia_axial, p.blade.inertia_radial, p.blade.inertia_normal) = (0.0, 0.0, 0.0);
    (p.environment.gravity_x, p.environment.gravity_y, p.environment.gravity_z) = (1.0, 2.0, -9.81);
    p.mount.tilt_stiffness = 3e3;
    let model = ShutterModel::new(&p).unwrap();
    let g = [p.environment.gravity_x, p.environment.gravity_y, p.environment.gravity_z];
    let cross = |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let mut rng = SplitMix(77);
    for k in 0..200 {
        let (y, _, _, alpha) = random_shaft_state(&mut rng, 1.2, &p.bearing);
        let e = model.evaluate(0.0, &y);
        let a = e.acceleration;
        let (u_dd, theta_dd) = ([a[0], a[1], a[2]], [0.0, a[3], a[4]]);
        let parts = [
            (p.shaft.mass, [p.shaft.center_x, 0.0, 0.0]),
            (p.blade.mass, [p.blade.axial_offset, p.blade.radius * alpha.cos(), p.blade.radius * alpha.sin()]),
        ];
        let (mut force, mut moment) = ([0.0; 3], [0.0; 3]);
        for (m, c) in parts {
            let turn = cross(theta_dd, c);
            let acc: [f64; 3] = std::array::from_fn(|i| u_dd[i] + turn[i]);
            // m a − m g: what the supports must give this part.
            let need: [f64; 3] = std::array::from_fn(|i| m * (acc[i] - g[i]));
            let lever = cross(c, need);
            for i in 0..3 {
                force[i] += need[i];
                moment[i] += lever[i];
            }
        }
        moment[1] += p.shaft.inertia_transverse * a[3];
        moment[2] += p.shaft.inertia_transverse * a[4];
        let s = e.support_force;
        let scale = s.iter().take(3).fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..3 {
            assert!((force[i] - s[i]).abs() <= 1e-9 * scale, "case {k}: Σ m a − m g [{i}] = {} against the support {}", force[i], s[i]);
        }
        let scale = s[3].abs().max(s[4].abs()).max(0.05 * scale);
        for i in 1..3 {
            assert!(
                (moment[i] - s[2 + i]).abs() <= 1e-9 * scale,
                "case {k}: moment [{i}] = {} against the support {}",
                moment[i],
                s[2 + i]
            );
        }
    }
}

/// The rigid body's momenta (docs/model.md §3): P = ∂T/∂u̇ = m u̇ + θ̇ × S(α) and p_θ = ∂T/∂θ̇ = Cᵀ u̇ +
/// J θ̇. At ω = 0 with no forcing, T does not depend on q, so each changes by the impulse of the
/// supports: P(t) − P(0) = −∫ F dt and p_θ(t) − p_θ(0) = −∫ (M_y, M_z) dt, F and M the loads on the
/// plate. Checked over 20 ms of free vibration from a random start, with the shaft part off O.
#[test]
fn the_rigid_bodys_momenta_change_by_the_impulse_of_the_supports() {
    let mut p = Parameters::default();
    p.shaft.center_x = 0.015;
    p.bearing.cage_imbalance = 0.0;
    p.solver.tolerance = 1e-12;
    let r = rotor_by_hand(&p);
    let alpha = 0.6;
    p.initial.angle = alpha;
    let s_ = [r.sx, r.u * alpha.cos(), r.u * alpha.sin()];
    let j = tilt_inertia_by_hand(r.i1, r.i2, alpha);
    let momenta = |y: &[f64; 11]| -> [f64; 5] {
        let (ud, td) = ([y[5], y[6], y[7]], [0.0, y[8], y[9]]);
        let turn = [td[1] * s_[2] - td[2] * s_[1], td[2] * s_[0] - td[0] * s_[2], td[0] * s_[1] - td[1] * s_[0]];
        // p_θ = Cᵀ u̇ + J θ̇ with Cᵀ u̇ = S × u̇ (tilt components): u̇ · (θ̇ × S) = θ̇ · (S × u̇).
        let s_cross_u = [s_[1] * ud[2] - s_[2] * ud[1], s_[2] * ud[0] - s_[0] * ud[2], s_[0] * ud[1] - s_[1] * ud[0]];
        [
            r.m * ud[0] + turn[0],
            r.m * ud[1] + turn[1],
            r.m * ud[2] + turn[2],
            s_cross_u[1] + j[0][0] * y[8] + j[0][1] * y[9],
            s_cross_u[2] + j[1][0] * y[8] + j[1][1] * y[9],
        ]
    };
    let mut sim = Simulation::new(&p, SpeedProfile::Constant { speed_rad_s: 0.0 }).unwrap();
    let mut rng = SplitMix(5);
    let (y0, _, _, _) = random_shaft_state(&mut rng, 0.5, &p.bearing);
    let mut y0 = y0;
    y0[10] = alpha;
    sim.set_state(0.0, y0);
    let start = momenta(sim.state());
    let h = 2e-6;
    let mut impulse = [0.0; 5];
    let mut last = sim.outputs();
    let mut peak = [0.0f64; 5];
    for k in 1..=10_000 {
        sim.advance_to(k as f64 * h).unwrap();
        let o = sim.outputs();
        let loads =
            |o: &shutter_model::rotor::outputs::Outputs| [o.force_n[0], o.force_n[1], o.force_n[2], o.moment_n_m[1], o.moment_n_m[2]];
        let (a, b) = (loads(&last), loads(&o));
        for i in 0..5 {
            impulse[i] -= 0.5 * h * (a[i] + b[i]);
            peak[i] = peak[i].max(b[i].abs());
        }
        last = o;
    }
    let end = momenta(sim.state());
    for i in 0..5 {
        // The trapezoid rule on a 2 µs grid: error ~ (ωh)²/12 ≈ 1e-4 of the impulse of one cycle.
        let scale = peak[i] * 1e-3;
        assert!(
            (end[i] - start[i] - impulse[i]).abs() <= 1e-3 * scale,
            "momentum [{i}]: changed by {} against the support impulse {} (scale {scale})",
            end[i] - start[i],
            impulse[i]
        );
    }
}
