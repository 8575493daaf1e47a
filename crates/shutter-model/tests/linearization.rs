//! The shutter's linearisation (`StiffSystem for ShutterModel`): the analytic Jacobian ∂f/∂y and
//! ∂f/∂t against central finite differences of the right-hand side, at states that exercise every
//! term: preloaded balls, balls that have lost contact or whose damping force would pull, the speed
//! ripple, a ramp, a fast shaft (gyroscopic coupling), unequal tilt inertias (J turning with α), and an
//! odd ball count (the last ball alone in its lane pair).

use shutter_model::numerics::linear::Jacobian;
use shutter_model::numerics::rosenbrock::StiffSystem;
use shutter_model::numerics::solver::OdeSystem;
use shutter_model::rotor::drive::Segment;
use shutter_model::rotor::dynamics::{ShutterModel, State, ANGLE, STATE_LEN};
use shutter_model::Parameters;

struct Case {
    name: &'static str,
    parameters: Parameters,
    segment: Segment,
    t: f64,
    state: State,
}

/// xorshift in [−1, 1).
fn uniform(seed: &mut u64) -> f64 {
    *seed ^= *seed << 13;
    *seed ^= *seed >> 7;
    *seed ^= *seed << 17;
    (*seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

/// A state of displacements `amplitude` × the natural scales, velocities likewise, at angle α.
fn state(model: &ShutterModel, amplitude: f64, angle: f64, seed: &mut u64) -> State {
    let scales = model.state_scales();
    let mut y: State = std::array::from_fn(|i| amplitude * scales[i] * uniform(seed));
    y[ANGLE] = angle;
    y
}

fn cases() -> Vec<Case> {
    let mut seed = 0x5851_f42d_4c95_7f2du64;
    let mut out = Vec::new();
    let defaults = Parameters::default();
    let hold = Segment { start_s: 0.2, end_s: 2.3, speed_rad_s: 0.75, slope_rad_s2: 0.0 };
    let ramp = Segment { start_s: 0.1, end_s: 0.2, speed_rad_s: 0.0, slope_rad_s2: 7.5 };
    let model = ShutterModel::new(&defaults).unwrap();
    out.push(Case {
        name: "preloaded, holding speed",
        parameters: defaults.clone(),
        segment: hold,
        t: 1.0,
        state: state(&model, 0.2, 0.7, &mut seed),
    });
    out.push(Case {
        name: "balls unloaded, ramp",
        parameters: defaults.clone(),
        segment: ramp,
        t: 0.15,
        state: state(&model, 2.5, -2.1, &mut seed),
    });

    // Ripple, a fast ramp (gyroscopic terms large), inertias far apart, cage imbalance, gravity, mounts.
    let mut p = defaults.clone();
    p.drive.ripple_amplitude = 0.05;
    p.drive.ripple_order = 3.0;
    p.drive.ripple_phase = 0.4;
    p.blade.inertia_normal = 0.06;
    p.bearing.cage_imbalance = 1e-5;
    p.environment.gravity_z = -9.81;
    // Gravity with an axial part: the moment S(α) × g turns with the blade's first moment.
    p.environment.gravity_x = 3.0;
    p.environment.gravity_y = 2.0;
    // Mounts in every direction (none by default): their springs and dampers enter f and J.
    p.mount.axial_stiffness = 2e6;
    p.mount.radial_stiffness = 3e6;
    p.mount.tilt_stiffness = 4e3;
    p.mount.axial_damping = 50.0;
    p.mount.radial_damping = 70.0;
    p.mount.tilt_damping = 0.2;
    let model = ShutterModel::new(&p).unwrap();
    let fast_ramp = Segment { start_s: 0.0, end_s: 1.0, speed_rad_s: 5.0, slope_rad_s2: 40.0 };
    out.push(Case {
        name: "ripple, fast ramp, unequal inertias",
        parameters: p.clone(),
        segment: fast_ramp,
        t: 0.5,
        state: state(&model, 0.5, 1.3, &mut seed),
    });
    out.push(Case {
        name: "ripple, balls unloaded, fast ramp",
        parameters: p,
        segment: fast_ramp,
        t: 0.8,
        state: state(&model, 3.0, 4.0, &mut seed),
    });

    // The translation–tilt coupling C(α) strong and all of its entries live: the shaft part's centre
    // off O, a heavy blade far out, so that d(M⁻¹)/dα has every term (docs/model.md §3).
    let mut p = defaults.clone();
    p.shaft.center_x = -0.03;
    p.blade.mass = 2.0;
    p.blade.radius = 0.2;
    p.blade.inertia_axial = 1e-3;
    p.blade.inertia_radial = 2e-3;
    p.environment.gravity_x = -4.0;
    p.environment.gravity_y = 9.0;
    let model = ShutterModel::new(&p).unwrap();
    out.push(Case {
        name: "strong translation–tilt coupling, fast ramp",
        parameters: p.clone(),
        segment: fast_ramp,
        t: 0.3,
        state: state(&model, 0.4, 0.9, &mut seed),
    });

    // An odd ball count: the ninth ball runs in the masked lane of the two-ball loop.
    let mut p = defaults.clone();
    p.bearing.balls = 9;
    let model = ShutterModel::new(&p).unwrap();
    out.push(Case {
        name: "nine balls, preloaded",
        parameters: p.clone(),
        segment: hold,
        t: 1.0,
        state: state(&model, 0.3, 2.2, &mut seed),
    });
    out.push(Case { name: "nine balls unloaded", parameters: p, segment: hold, t: 1.0, state: state(&model, 2.5, -0.4, &mut seed) });
    out
}

fn derivative(model: &ShutterModel, t: f64, y: &State) -> State {
    let mut dydt = [0.0; STATE_LEN];
    model.derivative(t, y, &mut dydt);
    dydt
}

#[test]
fn the_jacobian_is_the_derivative_of_the_right_hand_side() {
    for case in cases() {
        let mut model = ShutterModel::new(&case.parameters).unwrap();
        model.set_segment(case.segment);
        let (t, y) = (case.t, case.state);
        let load = model.evaluate(t, &y);
        let lost_contact = load.bearing.min_deflection_m < 0.0;
        assert_eq!(lost_contact, case.name.contains("unloaded"), "{}: min deflection {:e}", case.name, load.bearing.min_deflection_m);

        let mut f = [0.0; STATE_LEN];
        let mut dfdt = [0.0; STATE_LEN];
        let mut jacobian = <<ShutterModel as StiffSystem<STATE_LEN>>::Jacobian as Jacobian<STATE_LEN>>::zero();
        model.linearize(t, &y, &mut f, &mut dfdt, &mut jacobian);
        assert_eq!(f, derivative(&model, t, &y), "{}: linearize gives the same f", case.name);

        // Central differences with steps of 1e-5 of each component's natural scale (1e-5 rad for α).
        let scales = model.state_scales();
        let columns: Vec<State> = (0..STATE_LEN)
            .map(|j| {
                let h = 1e-5 * scales[j];
                let (mut up, mut down) = (y, y);
                up[j] += h;
                down[j] -= h;
                let (fu, fd) = (derivative(&model, t, &up), derivative(&model, t, &down));
                std::array::from_fn(|i| (fu[i] - fd[i]) / (2.0 * h))
            })
            .collect();
        for i in 0..STATE_LEN {
            // What a perturbation of one natural scale in any component does to f_i: the yardstick.
            let row_scale = (0..STATE_LEN).map(|j| columns[j][i].abs() * scales[j]).fold(0.0, f64::max);
            for (j, column) in columns.iter().enumerate() {
                let analytic = Jacobian::<STATE_LEN>::entry(&jacobian, i, j);
                let numeric = column[i];
                assert!(
                    (analytic - numeric).abs() * scales[j] <= 1e-6 * row_scale + 1e-300,
                    "{}: ∂f{i}/∂y{j} = {analytic:e}, finite differences {numeric:e} (row scale {row_scale:e})",
                    case.name
                );
            }
        }

        let h = 1e-6;
        let (fu, fd) = (derivative(&model, t + h, &y), derivative(&model, t - h, &y));
        for i in 0..STATE_LEN {
            let numeric = (fu[i] - fd[i]) / (2.0 * h);
            let yardstick = numeric.abs().max(f[i].abs()).max(1e-300);
            assert!(
                (dfdt[i] - numeric).abs() <= 1e-6 * yardstick,
                "{}: ∂f{i}/∂t = {:e}, finite differences {numeric:e}",
                case.name,
                dfdt[i]
            );
        }
    }
}
