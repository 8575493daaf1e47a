//! The plate loads' impulse over an interval, integrated by the solver along its own steps
//! (`Simulation::advance_to_with_impulse`): against the momentum it must equal, against a fine-step
//! quadrature of the sampled loads, and for a load that does not change.

use nalgebra::Vector5;
use shutter_model::rotor::drive::SpeedProfile;
use shutter_model::rotor::outputs::{Outputs, PLATE_CHANNELS};
use shutter_model::rotor::parameters::{Parameters, SolverMethod};
use shutter_model::Simulation;

fn with_method(method: SolverMethod) -> Parameters {
    let mut p = Parameters::default();
    p.solver.method = method;
    if method == SolverMethod::Rk4 {
        p.solver.max_step = 1e-5;
    }
    p
}

const METHODS: [SolverMethod; 4] = [SolverMethod::Rk4, SolverMethod::Adaptive, SolverMethod::Rosenbrock, SolverMethod::Automatic];

fn loads(o: &Outputs) -> [f64; PLATE_CHANNELS] {
    [o.force_n[0], o.force_n[1], o.force_n[2], o.moment_n_m[0], o.moment_n_m[1], o.moment_n_m[2]]
}

/// The plate loads that a generalised support force Q_s on the shaft puts on the plate (docs/model.md
/// §7), for a shaft that does not spin up (no drive reaction): F = −Q_s,trans, M_O = (0, −Q_s,θy,
/// −Q_s,θz), moved to the plate reference point by M_P = M_O − p × F. Linear, so it maps impulses too.
fn plate_loads_of_support(support: &Vector5<f64>, p: &Parameters) -> [f64; PLATE_CHANNELS] {
    let f = [-support[0], -support[1], -support[2]];
    let o = [p.plate.offset_x, p.plate.offset_y, p.plate.offset_z];
    [f[0], f[1], f[2], -(o[1] * f[2] - o[2] * f[1]), -support[3] - (o[2] * f[0] - o[0] * f[2]), -support[4] - (o[0] * f[1] - o[1] * f[0])]
}

/// At rest (ω = 0, no gravity) nothing but the supports acts on the shaft and M(α) does not turn:
/// M q̈ = Q_s, so the supports' impulse over any interval is M Δq̇, whatever the contacts do on the
/// way. A shaft released 2 µm off centre and tilted rings on its bearings; the impulse its solver
/// integrates over 1 ms communication steps must add up to that change of momentum.
#[test]
fn the_impulse_at_rest_is_the_change_of_momentum() {
    for method in METHODS {
        let p = with_method(method);
        let mut sim = Simulation::new(&p, SpeedProfile::Constant { speed_rad_s: 0.0 }).unwrap();
        let mut y = *sim.state();
        y[1] = 2e-6;
        y[2] = -1e-6;
        y[3] = 3e-5;
        y[0] = 5e-7;
        sim.set_state(0.0, y);
        let mass = sim.model().mass_matrix(y[10]);
        let momentum = |sim: &Simulation| mass * Vector5::from_column_slice(&sim.state()[5..10]);
        let start = momentum(&sim);
        let (mut total, mut scale) = ([0.0; PLATE_CHANNELS], 0.0f64);
        for k in 1..=20 {
            let impulse = sim.advance_to_with_impulse(k as f64 * 1e-3).unwrap();
            for (sum, part) in total.iter_mut().zip(impulse) {
                *sum += part;
            }
            scale = scale.max(loads(&sim.outputs()).iter().fold(0.0, |m, v| m.max(v.abs())));
        }
        let expected = plate_loads_of_support(&(momentum(&sim) - start), &p);
        // An explicit method weighs the loads at its stages as it weighs the accelerations M⁻¹Q_s in
        // its velocity update: the identity holds to round-off. The stiff method integrates on
        // its dense output, to its accuracy.
        let explicit = matches!(method, SolverMethod::Rk4 | SolverMethod::Adaptive);
        let bound = if explicit { 1e-13 } else { 1e-8 } * scale * 20e-3;
        for i in 0..PLATE_CHANNELS {
            assert!(
                (total[i] - expected[i]).abs() <= bound,
                "{method:?} channel {i}: impulse {:e} N·s, momentum says {:e} (bound {bound:e})",
                total[i],
                expected[i]
            );
        }
        // And the ringing is there: a vanishing impulse would pass any bound.
        assert!(expected.iter().take(3).any(|v| v.abs() > 1e3 * bound), "{method:?}: {expected:?}");
    }
}

/// Simpson's weight (before the factor h/3) of sample j of n + 1, n even.
fn simpson_weight(j: usize, n: usize) -> f64 {
    match j {
        0 => 1.0,
        _ if j == n => 1.0,
        _ if j % 2 == 1 => 4.0,
        _ => 2.0,
    }
}

/// Over the stroke's first corners the impulse of each 1 ms step matches a 1 µs Simpson quadrature
/// of the loads of a Dormand–Prince run at tolerance 1e-12, for every method.
#[test]
fn the_impulse_of_each_step_matches_a_fine_quadrature_of_the_loads() {
    let (from, steps, step_s) = (0.095, 30, 1e-3);
    let reference = {
        let mut p = with_method(SolverMethod::Adaptive);
        p.solver.tolerance = 1e-12;
        p.solver.max_step = 1e-4;
        let mut sim = Simulation::new(&p, SpeedProfile::trapezoid(&p.drive)).unwrap();
        sim.advance_to(from).unwrap();
        // Samples at every µs, each step sampled on its own: a step that ends on a corner of the
        // stroke (0.1 s, 0.11 s) ends on the load before the corner, the next starts on the one
        // after, as the loads are. Simpson's rule on each step's 1,000 intervals (an even count).
        let per_step = 1000;
        (0..steps)
            .map(|k| {
                let series = sim.run_sampled(from + (k + 1) as f64 * step_s, 1e-6).unwrap();
                assert_eq!(series.samples.len(), per_step + 1);
                let mut sum = [0.0; PLATE_CHANNELS];
                for (j, sample) in series.samples.iter().enumerate() {
                    let w = simpson_weight(j, per_step);
                    for (s, v) in sum.iter_mut().zip(loads(sample)) {
                        *s += w * v * 1e-6 / 3.0;
                    }
                }
                sum
            })
            .collect::<Vec<_>>()
    };
    let peak = reference.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs())) / step_s;
    for method in METHODS {
        let p = with_method(method);
        let mut sim = Simulation::new(&p, SpeedProfile::trapezoid(&p.drive)).unwrap();
        sim.advance_to(from).unwrap();
        let mut worst = 0.0f64;
        for (k, expected) in reference.iter().enumerate() {
            let impulse = sim.advance_to_with_impulse(from + (k + 1) as f64 * step_s).unwrap();
            for (a, b) in impulse.iter().zip(expected) {
                worst = worst.max((a - b).abs() / step_s);
            }
        }
        // As mean loads over the step: within 1e-7 of the peak load (found: 2e-9 at most).
        assert!(worst <= 1e-7 * peak, "{method:?}: mean loads off by {worst:e} of peak {peak:e}");
    }
}

/// A shaft at rest in its static equilibrium under 1 g carries a constant load: its mean over any
/// step is the load itself, and over an empty step there is no impulse.
#[test]
fn a_constant_load_has_itself_for_mean_and_an_empty_step_no_impulse() {
    for method in METHODS {
        let mut p = with_method(method);
        p.environment.gravity_y = -9.81;
        p.environment.gravity_x = 2.0;
        let mut sim = Simulation::new(&p, SpeedProfile::Constant { speed_rad_s: 0.0 }).unwrap();
        let point = loads(&sim.outputs());
        assert!(point[1] < -1.0 && point[0] > 0.1, "the plate carries the rotor's weight: {point:?}");
        assert_eq!(sim.advance_to_with_impulse(0.0).unwrap(), [0.0; PLATE_CHANNELS]);
        let step_s = 4e-3;
        for k in 1..=3 {
            let impulse = sim.advance_to_with_impulse(k as f64 * step_s).unwrap();
            for i in 0..PLATE_CHANNELS {
                let mean = impulse[i] / step_s;
                assert!((mean - point[i]).abs() <= 1e-9 * point[1].abs(), "{method:?} channel {i}: mean {mean} against {}", point[i]);
            }
        }
    }
}
