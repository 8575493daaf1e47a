//! The simulation driver as a co-simulation uses it: many short advances, exact landings, failures
//! reported as errors and never as NaN outputs.

use shutter_model::numerics::solver::SolverError;
use shutter_model::rotor::drive::SpeedProfile;
use shutter_model::rotor::parameters::{Parameters, SolverMethod};
use shutter_model::rotor::simulation::SimulationSnapshot;
use shutter_model::Simulation;

/// The stiff solver's recommended setting (docs/solvers.md).
fn rosenbrock(tolerance: f64) -> Parameters {
    let mut p = Parameters::default();
    p.solver.method = SolverMethod::Rosenbrock;
    p.solver.tolerance = tolerance;
    p.solver.max_step = 0.1;
    p
}

#[test]
fn short_steps_across_the_stroke_corners_agree_with_one_run() {
    for p in [Parameters::default(), rosenbrock(1e-7)] {
        short_steps_agree_with_one_run(&p);
    }
}

fn short_steps_agree_with_one_run(p: &Parameters) {
    // fmpy-like stepping: t accumulates 4 ms steps, so the step ends miss the drive corners (0.1,
    // 0.11, 2.11, 2.12 s) by a few ulps and the solver must cope with sliver intervals.
    let p = p.clone();
    let mut stepped = Simulation::new(&p, SpeedProfile::trapezoid(&p.drive)).unwrap();
    let mut reference = Simulation::new(&p, SpeedProfile::trapezoid(&p.drive)).unwrap();
    let mut t = 0.0;
    let mut worst: f64 = 0.0;
    let mut peak: f64 = 0.0;
    for _ in 0..605 {
        t += 0.004;
        stepped.advance_to(t).expect("every step completes");
        assert_eq!(stepped.time_s(), t, "lands exactly on the communication point");
        reference.advance_to(t).unwrap();
        let (a, b) = (stepped.outputs(), reference.outputs());
        for i in 0..3 {
            worst = worst.max((a.force_n[i] - b.force_n[i]).abs());
            peak = peak.max(b.force_n[i].abs());
        }
    }
    // Same solver and tolerance on the same intervals: identical to round-off.
    assert!(worst <= 1e-12 * peak, "{worst} N of {peak} N");
    let single = {
        let mut s = Simulation::new(&p, SpeedProfile::trapezoid(&p.drive)).unwrap();
        s.advance_to(t).unwrap();
        s.outputs()
    };
    // One long advance takes other steps: agreement within the solver tolerance's effect (1e-5 of peak).
    let end = stepped.outputs();
    for i in 0..3 {
        assert!((end.force_n[i] - single.force_n[i]).abs() < 1e-5 * peak, "{:?}", p.solver.method);
    }
}

/// A run saved halfway and continued from the snapshot in a new simulation is bit-identical to the
/// run that went on, with either adaptive solver: the snapshot carries its step controller.
#[test]
fn an_adaptive_run_continues_bit_identically_from_a_snapshot() {
    for p in [Parameters::default(), rosenbrock(1e-7)] {
        continues_bit_identically(&p);
    }
}

fn continues_bit_identically(p: &Parameters) {
    let p = p.clone();
    let mut whole = Simulation::new(&p, SpeedProfile::trapezoid(&p.drive)).unwrap();
    whole.advance_to(0.13).unwrap();
    let snapshot = whole.snapshot();
    assert!(snapshot.controller.is_some_and(|c| c.proposed_step_s > 0.0), "{snapshot:?}");
    whole.advance_to(0.5).unwrap();
    let mut resumed = Simulation::new(&p, SpeedProfile::trapezoid(&p.drive)).unwrap();
    resumed.restore(&snapshot);
    resumed.advance_to(0.5).unwrap();
    assert_eq!(resumed.state(), whole.state());
    assert_eq!(resumed.outputs(), whole.outputs());
}

/// The stiff solver fails the way the others do: a blade that pulls the shaft out of its bearings
/// stops it with the bearings named, at its last finite state.
#[test]
fn a_rosenbrock_run_that_leaves_the_races_is_an_error_not_nan() {
    let mut p = rosenbrock(1e-7);
    p.blade.mass = 1e4;
    p.blade.radius = 10.0;
    let mut sim = Simulation::new(&p, SpeedProfile::Constant { speed_rad_s: 50.0 }).unwrap();
    let error = sim.advance_to(1.0).expect_err("a 10 t blade 10 m out at 50 rad/s tears the shaft out").to_string();
    assert!(error.contains("left its races") || error.contains("below the floor"), "{error}");
    assert!(sim.time_s() < 1.0);
    assert!(sim.outputs().to_array().iter().all(|v| v.is_finite()), "the simulation keeps its last finite state");
}

#[test]
fn a_diverging_integration_is_an_error_not_nan() {
    // RK4 with a 5 ms step is far beyond its stability limit for the 1.5 kHz radial modes.
    let mut p = Parameters::default();
    p.solver.method = SolverMethod::Rk4;
    p.solver.max_step = 5e-3;
    let mut sim = Simulation::new(&p, SpeedProfile::trapezoid(&p.drive)).unwrap();
    let error = sim.run_sampled(1.0, 1e-3).unwrap_err();
    assert!(matches!(error, SolverError::Diverged { .. } | SolverError::NonFinite { .. }), "{error}");
    assert!(error.to_string().contains("diverged"), "{error}");
    // The simulation stays at its last good step: finite, readable outputs, no NaN.
    assert!(sim.state().iter().all(|v| v.is_finite()));
    assert!(sim.time_s() > 0.0 && sim.time_s() < 1.0);
    assert!(sim.outputs().to_array().iter().all(|v| v.is_finite()));
}

/// An end time before the current one, NaN or infinite is refused before any step: on the stroke,
/// whose next corner is at 0.1 s, an end accepted by mistake would integrate up to that corner first.
#[test]
fn a_bad_interval_is_refused() {
    let p = Parameters::default();
    let mut sim = Simulation::new(&p, SpeedProfile::trapezoid(&p.drive)).unwrap();
    sim.advance_to(0.01).unwrap();
    let state = *sim.state();
    for end in [0.005, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let e = sim.advance_to(end).unwrap_err();
        assert!(matches!(e, SolverError::BadInterval { .. }), "{e}");
        assert_eq!((sim.time_s(), *sim.state()), (0.01, state), "a refused end {end} moved the simulation");
        let e = sim.run_sampled(end, 1e-3).unwrap_err();
        assert!(matches!(e, SolverError::BadInterval { .. }), "{e}");
        assert_eq!((sim.time_s(), *sim.state()), (0.01, state), "a refused sampled end {end} moved the simulation");
    }
}

/// ẏ = −sign(y): once y reaches 0 it chatters about it. A step that straddles zero has a local
/// error of order h, and so does the state it would accept (|y| ≲ h), so the error over the
/// tolerance, ≈ 2h/(rtol·h), never falls below 1 however small h becomes.
struct Chattering;

impl shutter_model::numerics::solver::OdeSystem<1> for Chattering {
    fn derivative(&self, _t: f64, y: &[f64; 1], dydt: &mut [f64; 1]) {
        dydt[0] = -y[0].signum();
    }
}

#[test]
fn the_adaptive_step_floor_is_reported_not_looped_on() {
    let mut solver = shutter_model::numerics::solver::DormandPrince::<1>::new(1e-9, [1e-30], 1e-3);
    let (mut t, mut y) = (0.0, [1e-3]);
    let error = solver.advance(&Chattering, &mut t, &mut y, 1.0, None, &mut |_, _| {}).unwrap_err();
    let SolverError::StepTooSmall { t_s, step_s, floor_s, .. } = error else { panic!("{error}") };
    // It gives up where y reaches 0 (t = 1 ms), with the step below the floor 1e-13·max(t_end, 1).
    assert!((t_s - 1e-3).abs() < 1e-6, "t = {t_s}");
    assert!(step_s < floor_s && floor_s == 1e-13, "step {step_s}, floor {floor_s}");
    assert!(error.to_string().contains("below the floor"), "{error}");
    // At an error ratio of ~1e9 each rejection shrinks the step by the controller's clamp, 5×, so
    // from 1 ms to the 1e-13 s floor takes about 15 rejections: a prompt report, not an endless loop.
    assert!(solver.stats.evaluations < 10_000, "{} evaluations", solver.stats.evaluations);
    assert!(y[0].is_finite() && t == t_s, "the state stays at the last accepted step");

    // The floor is relative to the end time beyond 1 s: 1e-13 of 100 s.
    let mut solver = shutter_model::numerics::solver::DormandPrince::<1>::new(1e-9, [1e-30], 1e-3);
    let (mut t, mut y) = (99.0, [1e-3]);
    let error = solver.advance(&Chattering, &mut t, &mut y, 100.0, None, &mut |_, _| {}).unwrap_err();
    let SolverError::StepTooSmall { floor_s, .. } = error else { panic!("{error}") };
    assert_eq!(floor_s, 1e-13 * 100.0);
}

/// A diverging integration stops with an error naming the bearings, never with NaN outputs: fixed-step
/// RK4 at 50 ms is 250 times past the radial modes' stability limit (about 0.2 ms).
#[test]
fn a_diverging_integration_is_stopped_when_the_shaft_leaves_its_races() {
    let mut p = shutter_model::Parameters::default();
    p.solver.method = shutter_model::rotor::parameters::SolverMethod::Rk4;
    p.solver.max_step = 0.05;
    let mut sim = shutter_model::Simulation::new(&p, shutter_model::rotor::drive::SpeedProfile::Constant { speed_rad_s: 2.0 }).unwrap();
    let error = sim.advance_to(1.0).expect_err("RK4 at 50 ms diverges").to_string();
    assert!(error.contains("left its races"), "{error}");
    assert!(sim.outputs().to_array().iter().all(|v| v.is_finite()), "the simulation keeps its last finite state");
}

/// A snapshot that comes from outside (an FMU state) is checked field by field before it is used:
/// time and state finite, the controller's proposed step finite and ≥ 0, its error finite and > 0.
#[test]
fn a_snapshot_from_outside_is_checked_field_by_field() {
    let p = Parameters::default();
    let mut sim = Simulation::new(&p, SpeedProfile::Constant { speed_rad_s: 0.75 }).unwrap();
    sim.advance_to(0.01).unwrap();
    let stats = sim.stats();
    assert!(stats.steps > 0 && stats.evaluations >= 6 * stats.steps, "{stats:?}");
    let good = sim.snapshot();
    assert_eq!(good.validate(), Ok(()));
    let controller = good.controller.expect("the adaptive solver has a controller state");
    let mut at_rest = good.clone();
    at_rest.controller = Some(shutter_model::numerics::solver::ControllerState { proposed_step_s: 0.0, ..controller });
    assert_eq!(at_rest.validate(), Ok(()), "a proposed step of 0 means none yet");
    let broken = |change: &dyn Fn(&mut SimulationSnapshot)| {
        let mut s = good.clone();
        change(&mut s);
        s.validate().expect_err("accepted")
    };
    let with_controller = |proposed: f64, error: f64| {
        move |s: &mut SimulationSnapshot| {
            s.controller = Some(shutter_model::numerics::solver::ControllerState { proposed_step_s: proposed, previous_error: error })
        }
    };
    for (message, words) in [
        (broken(&|s| s.time_s = f64::NAN), "snapshot time NaN"),
        (broken(&|s| s.time_s = f64::INFINITY), "snapshot time inf"),
        (broken(&|s| s.state[3] = f64::NAN), "component 3 = NaN"),
        (broken(&with_controller(-1e-4, 1e-3)), "proposed step -0.0001"),
        (broken(&with_controller(f64::INFINITY, 1e-3)), "proposed step inf"),
        (broken(&with_controller(1e-4, 0.0)), "step error 0"),
        (broken(&with_controller(1e-4, f64::NAN)), "step error NaN"),
    ] {
        assert!(message.contains(words), "{message:?} should name {words:?}");
    }
}

/// The default method on a stroke with a 3 s hold: Dormand–Prince while the start impact rings,
/// RODAS4 through the rest of the hold, Dormand–Prince again from the stop ramp's corner on; within
/// 1e-6 of each channel's peak of Dormand–Prince at tolerance 1e-12, in under half the steps
/// Dormand–Prince alone takes at the same tolerance.
#[test]
fn the_automatic_method_runs_rodas4_in_the_hold_and_dormand_prince_after_a_corner() {
    let mut p = Parameters::default();
    p.drive.hold_time = 3.0;
    assert_eq!(p.solver.method, SolverMethod::Automatic, "the default");
    let stop_ramp = p.drive.start_time + p.drive.accel_time + p.drive.hold_time;
    let mut sim = Simulation::new(&p, SpeedProfile::trapezoid(&p.drive)).unwrap();
    let mut reference_parameters = p.clone();
    reference_parameters.solver.method = SolverMethod::Adaptive;
    reference_parameters.solver.tolerance = 1e-12;
    reference_parameters.solver.max_step = 1e-4;
    let mut reference = Simulation::new(&reference_parameters, SpeedProfile::trapezoid(&p.drive)).unwrap();
    let mut previous_parameters = p.clone();
    previous_parameters.solver.method = SolverMethod::Adaptive;
    previous_parameters.solver.max_step = 1e-3;
    let mut previous = Simulation::new(&previous_parameters, SpeedProfile::trapezoid(&p.drive)).unwrap();
    // Every 10 ms, and 0.1 ms after the stop ramp's corner: RODAS4 would still be taking its first
    // few steps on the ramp there had the corner not handed over at once.
    let just_after_corner = stop_ramp + 1e-4;
    let mut grid: Vec<f64> = (1..=((stop_ramp + 0.3) / 0.01).round() as usize).map(|k| k as f64 * 0.01).collect();
    grid.push(just_after_corner);
    grid.sort_by(f64::total_cmp);
    let (mut worst, mut peak) = ([0.0f64; 6], [0.0f64; 6]);
    let mut phases = Vec::new();
    for &t in &grid {
        sim.advance_to(t).unwrap();
        reference.advance_to(t).unwrap();
        previous.advance_to(t).unwrap();
        let (a, b) = (sim.outputs().to_array(), reference.outputs().to_array());
        for c in 0..6 {
            worst[c] = worst[c].max((a[c] - b[c]).abs());
            peak[c] = peak[c].max(b[c].abs());
        }
        phases.push((t, sim.snapshot().switch.expect("the automatic method's switch").stiff, sim.stats().jacobians));
    }
    let at = |t: f64| *phases.iter().find(|(s, ..)| (s - t).abs() < 1e-9).unwrap();
    let stiff_at = |t: f64| at(t).1;
    assert!(!stiff_at(0.12), "explicit while the start impact rings");
    assert!(stiff_at(2.0) && stiff_at(stop_ramp - 0.01), "RODAS4 through the hold");
    assert!(!stiff_at(just_after_corner), "explicit again from the stop ramp's corner on");
    // At once: not one RODAS4 step on the ramp.
    let before_corner = phases.iter().rev().find(|(t, ..)| *t < just_after_corner).unwrap();
    assert_eq!(at(just_after_corner).2, before_corner.2, "RODAS4 steps between {} s and the corner's first 0.1 ms", before_corner.0);
    for c in 0..6 {
        assert!(worst[c] <= 1e-6 * peak[c].max(1e-300), "channel {c}: {:e} of its peak {:e}", worst[c] / peak[c], peak[c]);
    }
    let (steps, explicit_steps) = (sim.stats().steps, previous.stats().steps);
    let jacobians = sim.stats().jacobians;
    assert!(
        jacobians > 0 && 2 * steps < explicit_steps,
        "{steps} steps ({jacobians} stiff) against Dormand–Prince's {explicit_steps} at the same tolerance"
    );
}
