//! The FMU adapters (`shutter_fmi`) driven in-process through the `Slave` trait, the way the
//! `fmi-slave` layer drives them behind the C API: instantiated from `MODELS` by GUID, parameters
//! set by value reference, experiment set up, initialised, stepped. Each test holds an adapter to
//! something outside it: the variable rows to the parameter table (the value written lands in that
//! parameter and no other, read back from the adapter's own saved state), the outputs to the
//! library's simulation and pointing model run alone, the input line and calculated parameters to
//! closed forms. The root crate's `tests/fmu_importer.rs` checks the same FMU through the built binary; these run in
//! a second and are what the mutation campaign's mutants of this crate meet.

#[path = "../../shutter-model/tests/common/mod.rs"]
mod common;

use common::{ball_constant_by_hand, ball_stiffness_by_hand, cage_ratio_by_hand, preload_deflection_by_hand};
use fmi_slave::{Causality, InstantiateContext, ModelFactory, ModelInfo, Slave, StepFailure, Variable, VariableType};
use shutter_fmi::{pointing, shutter, MODELS};
use shutter_model::analysis::modes;
use shutter_model::pointing::{PointingModel, PointingParameters, LOAD_NAMES};
use shutter_model::rotor::drive::SpeedProfile;
use shutter_model::rotor::outputs::{CHANNELS, PLATE_CHANNELS};
use shutter_model::rotor::parameters::{ParameterSpec, Parameters, ValueKind, PARAMETER_TABLE};
use shutter_model::Simulation;
use std::f64::consts::PI;

const STEP_S: f64 = 1e-3;

fn factory(guid: &str) -> &'static ModelFactory {
    MODELS.iter().find(|m| (m.guid)() == guid).unwrap_or_else(|| panic!("no model has GUID {guid}"))
}

fn instantiate(guid: &str) -> Box<dyn Slave> {
    let context = InstantiateContext { instance_name: "adapter test".into(), resource_dir: None, model_exchange: false };
    (factory(guid).create)(&context).unwrap_or_else(|e| panic!("instantiate: {e}"))
}

fn variable<'a>(info: &'a ModelInfo, name: &str) -> &'a Variable {
    info.variables.iter().find(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}"))
}

fn vr(info: &ModelInfo, name: &str) -> u32 {
    variable(info, name).value_reference
}

/// Setup, initialisation and its end, as every importer calls them.
fn initialise(slave: &mut dyn Slave) {
    slave.setup_experiment(0.0, None, None).expect("fmi2SetupExperiment");
    slave.enter_initialization_mode().expect("fmi2EnterInitializationMode");
    slave.exit_initialization_mode().expect("fmi2ExitInitializationMode");
}

fn step(slave: &mut dyn Slave, t: f64, h: f64) {
    if let Err(e) = slave.do_step(t, h) {
        panic!("fmi2DoStep at t = {t} s: {e:?}");
    }
}

/// One communication step `k` of a test's own: inputs, fmi2DoStep, the outputs read after it.
type CommunicationStep<'a> = dyn Fn(&mut dyn Slave, usize) -> Vec<f64> + 'a;

fn drive(slave: &mut dyn Slave, steps: std::ops::Range<usize>, one: &CommunicationStep) -> Vec<Vec<f64>> {
    steps.map(|k| one(slave, k)).collect()
}

/// Drives `warm_up`, saves the state, drives `continuation`, restores and drives it again: the
/// outputs must be the same bit for bit. Returns the state and the continuation's outputs.
fn save_run_restore_run(
    slave: &mut dyn Slave,
    warm_up: std::ops::Range<usize>,
    continuation: std::ops::Range<usize>,
    one: &CommunicationStep,
) -> (Vec<u8>, Vec<Vec<f64>>) {
    drive(slave, warm_up, one);
    let saved = slave.save_state();
    // fmi2GetFMUstate's form: kept in memory, put back without parsing (fmi2SetFMUstate).
    let snapshot = slave.snapshot();
    assert_eq!(slave.snapshot_bytes(&*snapshot).unwrap(), saved, "a snapshot serializes to the saved state");
    let first = drive(slave, continuation.clone(), one);
    slave.restore_state(&saved).unwrap();
    assert_eq!(drive(slave, continuation.clone(), one), first, "after a restore in the same instance");
    slave.restore_snapshot(&*snapshot).unwrap();
    assert_eq!(drive(slave, continuation.clone(), one), first, "after putting back the in-memory snapshot");
    // A snapshot overwritten in place (fmi2GetFMUstate on a state handed out) is the new state.
    let mut reused = slave.snapshot();
    slave.restore_snapshot(&*snapshot).unwrap();
    slave.snapshot_into(&mut reused);
    drive(slave, continuation.clone(), one);
    slave.restore_snapshot(&*reused).unwrap();
    assert_eq!(drive(slave, continuation, one), first, "after a snapshot taken into a used one");
    (saved, first)
}

/// The parameters inside a saved shutter state: what the adapter will simulate with.
fn saved_shutter_parameters(slave: &dyn Slave) -> Parameters {
    let state: serde_json::Value = serde_json::from_slice(&slave.save_state()).expect("the state is JSON");
    serde_json::from_value(state["parameters"].clone()).expect("the state holds the parameters")
}

// ---- ShutterMicrovibration ------------------------------------------------------------------------

fn shutter_info() -> &'static ModelInfo {
    shutter::model_info()
}

/// Every output, read as the layer reads them for one fmi2GetReal (all at once), checked against
/// reading them one by one, and read at once again now that they are cached.
fn shutter_outputs(slave: &mut dyn Slave) -> Vec<f64> {
    let vrs: Vec<u32> = CHANNELS.iter().map(|c| vr(shutter_info(), c.name)).collect();
    read_reals(slave, &vrs)
}

fn read_reals(slave: &mut dyn Slave, vrs: &[u32]) -> Vec<f64> {
    let mut at_once = vec![f64::NAN; vrs.len()];
    slave.get_reals(vrs, &mut at_once).unwrap_or_else(|(k, e)| panic!("value reference {}: {e}", vrs[k]));
    let one_by_one: Vec<f64> = vrs.iter().map(|vr| slave.get_real(*vr).unwrap_or_else(|e| panic!("{vr}: {e}"))).collect();
    let mut cached = vec![f64::NAN; vrs.len()];
    slave.get_reals(vrs, &mut cached).unwrap();
    assert_eq!(at_once, one_by_one, "all at once and one by one");
    assert_eq!(cached, one_by_one, "all at once from the cache and one by one");
    at_once
}

/// A value for `spec` that is allowed and differs from `current`.
fn another_allowed_value(spec: &ParameterSpec, current: f64) -> f64 {
    let candidates: Vec<f64> = match spec.kind {
        ValueKind::Choice(labels) => vec![(current + 1.0) % labels.len() as f64],
        ValueKind::Integer => vec![current + 1.0, current - 1.0],
        ValueKind::Real => vec![current * 1.25, current * 0.8, current + 0.01, current - 0.01, 0.5],
    };
    candidates
        .into_iter()
        .find(|v| *v != current && Parameters::default().set(spec.name, *v).is_ok())
        .unwrap_or_else(|| panic!("no second allowed value for {}", spec.name))
}

/// Every parameter row writes the parameter it names and only that one, reads it back in its FMI
/// type, and starts at the library's default.
#[test]
fn every_parameter_row_writes_and_reads_its_own_parameter() {
    let info = shutter_info();
    let defaults = Parameters::default();
    for spec in PARAMETER_TABLE {
        let v = variable(info, spec.name);
        assert_eq!(v.causality, Causality::Parameter, "{}", spec.name);
        assert_eq!(shutter::value_reference(spec.name), Some(v.value_reference));
        let default = (spec.get)(&defaults);
        let value = another_allowed_value(spec, default);
        let mut slave = instantiate(shutter::guid());
        match v.var_type {
            VariableType::Real { start, .. } => {
                assert_eq!(start, Some(default), "{}", spec.name);
                assert_eq!(slave.get_real(v.value_reference).unwrap(), default, "{}", spec.name);
                slave.set_real(v.value_reference, value).unwrap_or_else(|e| panic!("{}: {e}", spec.name));
                assert_eq!(slave.get_real(v.value_reference).unwrap(), value, "{}", spec.name);
            }
            VariableType::Integer { start, min, max, .. } => {
                assert_eq!(start, Some(default as i32), "{}", spec.name);
                if let ValueKind::Choice(labels) = spec.kind {
                    assert_eq!((min, max), (Some(0), Some(labels.len() as i32 - 1)), "{}: one integer per choice", spec.name);
                }
                assert_eq!(slave.get_integer(v.value_reference).unwrap(), default as i32, "{}", spec.name);
                slave.set_integer(v.value_reference, value as i32).unwrap_or_else(|e| panic!("{}: {e}", spec.name));
                assert_eq!(slave.get_integer(v.value_reference).unwrap(), value as i32, "{}", spec.name);
            }
            VariableType::Boolean { .. } => panic!("{} is a Boolean; the table has none", spec.name),
        }
        let mut expected = defaults.clone();
        expected.set(spec.name, value).unwrap();
        assert_eq!(saved_shutter_parameters(&*slave), expected, "setting {} changed what the adapter simulates with", spec.name);
    }
}

/// The rows an importer sees: value reference = position, one row per name, the input first, every
/// output channel in the library's order, the speed output depending on the input and Mx on both
/// inputs (the drive's reaction −I_p ω̇), then the plate loads' step means, which depend on no input
/// (they are means over the step just taken), and last omega_dot and Model Exchange's states.
#[test]
fn the_shutter_table_is_the_input_the_channels_and_the_parameters() {
    let info = shutter_info();
    for (i, v) in info.variables.iter().enumerate() {
        assert_eq!(v.value_reference, i as u32, "{}", v.name);
        assert_eq!(shutter::value_reference(&v.name), Some(i as u32), "{} is not the first row of its name", v.name);
    }
    let omega = variable(info, "omega");
    assert_eq!(omega.causality, Causality::Input);
    let outputs: Vec<&str> = info.variables.iter().filter(|v| v.causality == Causality::Output).map(|v| v.name.as_str()).collect();
    let means: Vec<String> = CHANNELS[..PLATE_CHANNELS].iter().map(|c| format!("{}_mean", c.name)).collect();
    let expected: Vec<&str> = CHANNELS.iter().map(|c| c.name).chain(means.iter().map(String::as_str)).collect();
    assert_eq!(outputs, expected);
    let omega_dot = variable(info, "omega_dot");
    assert_eq!(omega_dot.causality, Causality::Input);
    for c in CHANNELS {
        let expected = match c.name {
            "shaft.speed" => vec![omega.value_reference],
            "Mx" => vec![omega.value_reference, omega_dot.value_reference],
            _ => vec![],
        };
        assert_eq!(variable(info, c.name).output_dependencies, expected, "{}", c.name);
    }
    let first_mean = variable(info, &means[0]).value_reference as usize;
    for (v, (name, load)) in info.variables[first_mean..first_mean + PLATE_CHANNELS].iter().zip(means.iter().zip(&CHANNELS)) {
        assert_eq!((&v.name, &v.output_dependencies), (name, &vec![]));
        assert!(matches!(&v.var_type, VariableType::Real { unit: Some(u), .. } if u == load.unit), "{}: {:?}", v.name, v.var_type);
    }
    let calculated = info.variables.iter().filter(|v| v.causality == Causality::CalculatedParameter).count();
    assert_eq!(calculated, 16, "five bearing figures, six composed rotor figures and five natural frequencies");
    assert_eq!(omega_dot.value_reference as usize, first_mean + PLATE_CHANNELS, "added after the step means");
}

/// Model Exchange's states are the shaft's angle, its five coordinates at O and their velocities, in
/// the order of their derivatives: shaft.speed (the angle's), the velocities (the coordinates'), the
/// accelerations (the velocities'), each a continuous Real in the units of its state per second.
#[test]
fn the_shutter_declares_its_eleven_states_and_their_derivatives() {
    let info = shutter_info();
    assert!(info.capabilities.model_exchange);
    let coordinates = ["shaft.x", "shaft.y", "shaft.z", "shaft.theta_y", "shaft.theta_z"];
    let velocities: Vec<String> = coordinates.iter().map(|c| c.replacen("shaft.", "shaft.velocity.", 1)).collect();
    let names: Vec<&str> = std::iter::once("shaft.angle").chain(coordinates).chain(velocities.iter().map(String::as_str)).collect();
    let states: Vec<&str> = info.continuous_states().iter().map(|vr| info.variables[*vr as usize].name.as_str()).collect();
    assert_eq!(states, names);
    let unit = |v: &fmi_slave::Variable| match &v.var_type {
        VariableType::Real { unit, .. } => unit.clone().unwrap_or_default(),
        other => panic!("{}: {other:?}", v.name),
    };
    for derivative in info.variables.iter().filter(|v| v.derivative_of.is_some()) {
        let state = &info.variables[derivative.derivative_of.unwrap() as usize];
        assert_eq!(derivative.variability, fmi_slave::Variability::Continuous, "{}", derivative.name);
        let per_second = if unit(state).ends_with("/s") { format!("{}2", unit(state)) } else { format!("{}/s", unit(state)) };
        assert_eq!(unit(derivative), per_second, "{} of {}", derivative.name, state.name);
        let expected = match state.name.as_str() {
            "shaft.angle" => "shaft.speed".to_string(),
            velocity if velocity.starts_with("shaft.velocity.") => format!("der({velocity})"),
            position => position.replacen("shaft.", "shaft.velocity.", 1),
        };
        assert_eq!(derivative.name, expected);
    }
}

/// With the built-in stroke (the default source) the adapter's outputs at every communication point
/// are the library simulation's, bit for bit, with the parameters set through the table.
#[test]
fn the_stroke_through_the_adapter_is_the_library_simulation() {
    let info = shutter_info();
    let mut p = Parameters::default();
    p.bearing.preload = 80.0;
    p.blade.mass = 1.2;
    let mut slave = instantiate(shutter::guid());
    slave.set_real(vr(info, "bearing.preload"), p.bearing.preload).unwrap();
    slave.set_real(vr(info, "blade.mass"), p.blade.mass).unwrap();
    initialise(&mut *slave);
    let mut library = Simulation::new(&p, SpeedProfile::trapezoid(&p.drive)).unwrap();
    assert_eq!(shutter_outputs(&mut *slave), library.outputs().to_array().to_vec(), "at t = 0");
    for k in 0..150 {
        let t = k as f64 * STEP_S;
        step(&mut *slave, t, STEP_S);
        // The adapter integrates the loads' step means as it goes, the library does so when asked:
        // only the work differs (the stiff method's quadrature points), never the solution.
        library.advance_to_with_impulse(t + STEP_S).unwrap();
        assert_eq!(shutter_outputs(&mut *slave), library.outputs().to_array().to_vec(), "at t = {} s", t + STEP_S);
    }
    assert!(slave.work() >= 6 * 150, "at least one six-stage step per communication step: {}", slave.work());
    assert_eq!(slave.work(), library.stats().evaluations, "work is the right-hand-side evaluations of the steps");
}

/// Outputs are computed once per communication point and cached; every change that moves them
/// shows at the next read: a parameter and the speed source during initialisation (the start
/// state), the start time, and the end of initialisation. Each read is held to the library's start
/// state for the setup at that moment.
#[test]
fn cached_outputs_follow_every_change_before_the_first_step() {
    let info = shutter_info();
    let mut p = Parameters::default();
    let start_outputs = |p: &Parameters, t0: f64| {
        let mut sim = Simulation::new(p, SpeedProfile::trapezoid(&p.drive)).unwrap();
        let state = *sim.state();
        sim.set_state(t0, state);
        sim.outputs().to_array().to_vec()
    };
    let mut slave = instantiate(shutter::guid());
    slave.setup_experiment(0.0, None, None).unwrap();
    slave.enter_initialization_mode().unwrap();
    assert_eq!(shutter_outputs(&mut *slave), start_outputs(&p, 0.0), "the default start state");
    p.blade.mass *= 1.5;
    slave.set_real(vr(info, "blade.mass"), p.blade.mass).unwrap();
    assert_eq!(shutter_outputs(&mut *slave), start_outputs(&p, 0.0), "after blade.mass changed");
    p.bearing.balls -= 2;
    slave.set_integer(vr(info, "bearing.balls"), p.bearing.balls as i32).unwrap();
    assert_eq!(shutter_outputs(&mut *slave), start_outputs(&p, 0.0), "after bearing.balls changed");
    slave.exit_initialization_mode().unwrap();
    assert_eq!(shutter_outputs(&mut *slave), start_outputs(&p, 0.0), "after initialisation");

    // The start time moves the stroke under the start state: at t₀ inside the ramp the speed is not 0.
    let mut late = instantiate(shutter::guid());
    let t0 = p.drive.start_time + 0.5 * p.drive.accel_time;
    let d = Parameters::default();
    assert_eq!(shutter_outputs(&mut *late), start_outputs(&d, 0.0));
    late.setup_experiment(t0, None, None).unwrap();
    assert_eq!(shutter_outputs(&mut *late), start_outputs(&d, t0), "after the start time moved");
    let speed = vr(info, "shaft.speed");
    assert!(late.get_real(speed).unwrap() > 0.0, "on the ramp at t₀");
    late.set_integer(vr(info, "drive.source"), shutter::SOURCE_INPUT).unwrap();
    assert_eq!(late.get_real(speed).unwrap(), 0.0, "after the source became the input, at its start value 0");
}

/// An experiment that starts later starts the simulation there: the library's stroke, from its
/// equilibrium set at t₀, stepped the same way.
#[test]
fn the_experiment_start_time_is_where_the_simulation_starts() {
    let t0 = 0.3;
    let mut slave = instantiate(shutter::guid());
    slave.setup_experiment(t0, None, None).unwrap();
    slave.enter_initialization_mode().unwrap();
    slave.exit_initialization_mode().unwrap();
    let p = Parameters::default();
    let mut library = Simulation::new(&p, SpeedProfile::trapezoid(&p.drive)).unwrap();
    let start = *library.state();
    library.set_state(t0, start);
    for k in 0..20 {
        let t = t0 + k as f64 * STEP_S;
        step(&mut *slave, t, STEP_S);
        // The adapter integrates the loads' step means as it goes, the library does so when asked:
        // only the work differs (the stiff method's quadrature points), never the solution.
        library.advance_to_with_impulse(t + STEP_S).unwrap();
        assert_eq!(shutter_outputs(&mut *slave), library.outputs().to_array().to_vec(), "at t = {} s", t + STEP_S);
    }
}

/// The input line (drive.source = 0): a value and its derivative make ω_nom linear over the step, so
/// the speed reads the value at once and value + slope·h after the step, and the drive reaction is
/// Mx = −I_p ω̇. A new value without a new derivative is held: the slope goes back to 0.
#[test]
fn the_input_line_sets_the_speed_and_a_new_value_drops_the_old_slope() {
    let info = shutter_info();
    let p = Parameters::default();
    let (speed, mx, angle, omega) = (vr(info, "shaft.speed"), vr(info, "Mx"), vr(info, "shaft.angle"), vr(info, "omega"));
    let mut slave = instantiate(shutter::guid());
    slave.set_integer(vr(info, "drive.source"), shutter::SOURCE_INPUT).unwrap();
    initialise(&mut *slave);
    let (w0, slope, h) = (2.0, 40.0, 2e-3);
    slave.set_real(omega, w0).unwrap();
    slave.set_real_input_derivative(omega, 1, slope).unwrap();
    assert_eq!(slave.get_real(speed).unwrap(), w0, "the speed follows the input before the step");
    assert_eq!(slave.get_real(mx).unwrap(), -p.rotor().inertia_polar * slope, "Mx follows the input's derivative before the step");
    step(&mut *slave, 0.0, h);
    let w1 = w0 + slope * h;
    assert!(
        (slave.get_real(speed).unwrap() - w1).abs() <= 1e-12 * w1,
        "speed {} after the ramp, {w1} by hand",
        slave.get_real(speed).unwrap()
    );
    let angle_after_ramp = w0 * h + 0.5 * slope * h * h;
    assert!((slave.get_real(angle).unwrap() - angle_after_ramp).abs() <= 1e-12, "angle {} after the ramp", slave.get_real(angle).unwrap());

    slave.set_real(omega, w1).unwrap();
    assert_eq!(slave.get_real(mx).unwrap(), 0.0, "a new value alone holds the speed: Mx = 0");
    step(&mut *slave, h, h);
    assert!((slave.get_real(speed).unwrap() - w1).abs() <= 1e-12 * w1, "the speed was held: {}", slave.get_real(speed).unwrap());
    let angle_after_hold = angle_after_ramp + w1 * h;
    assert!((slave.get_real(angle).unwrap() - angle_after_hold).abs() <= 1e-12, "angle {} after the hold", slave.get_real(angle).unwrap());
}

/// A line set once goes on over every step the importer makes without setting it again: three steps
/// after one fmi2SetRealInputDerivatives the speed is w₀ + ω̇·3h and the angle w₀·3h + ω̇(3h)²/2, as
/// for a ramp; restarting the line at each step would read w₀ + ω̇·h, a sawtooth.
#[test]
fn an_input_line_set_once_lasts_over_the_steps_that_follow() {
    let info = shutter_info();
    let (speed, angle, omega) = (vr(info, "shaft.speed"), vr(info, "shaft.angle"), vr(info, "omega"));
    let mut slave = instantiate(shutter::guid());
    slave.set_integer(vr(info, "drive.source"), shutter::SOURCE_INPUT).unwrap();
    initialise(&mut *slave);
    let (w0, slope, h) = (1.5, 25.0, 2e-3);
    // As the layer passes one fmi2SetReal: all values at once.
    slave.set_reals(&[omega], &[w0]).unwrap();
    slave.set_real_input_derivative(omega, 1, slope).unwrap();
    for k in 0..3 {
        step(&mut *slave, k as f64 * h, h);
        let t = (k + 1) as f64 * h;
        let (w, a) = (w0 + slope * t, w0 * t + 0.5 * slope * t * t);
        let (w_read, a_read) = (slave.get_real(speed).unwrap(), slave.get_real(angle).unwrap());
        assert!((w_read - w).abs() <= 1e-12 * w, "after step {}: speed {w_read}, the ramp {w}", k + 1);
        assert!((a_read - a).abs() <= 1e-12, "after step {}: angle {a_read}, the ramp {a}", k + 1);
    }
}

/// A state taken right after a master set a new line, before it stepped or read anything, holds
/// that line from that instant: restored (from bytes or from memory), the speed reads the new value
/// at once and value + slope·h after the next step, as without the round trip.
#[test]
fn a_state_taken_after_a_new_line_restores_the_line_from_that_instant() {
    let info = shutter_info();
    let (speed, omega) = (vr(info, "shaft.speed"), vr(info, "omega"));
    let mut slave = instantiate(shutter::guid());
    slave.set_integer(vr(info, "drive.source"), shutter::SOURCE_INPUT).unwrap();
    initialise(&mut *slave);
    let h = 2e-3;
    slave.set_real(omega, 1.0).unwrap();
    slave.set_real_input_derivative(omega, 1, 10.0).unwrap();
    step(&mut *slave, 0.0, h);
    let (w1, slope) = (3.0, -50.0);
    slave.set_real(omega, w1).unwrap();
    slave.set_real_input_derivative(omega, 1, slope).unwrap();
    let (saved, snapshot) = (slave.save_state(), slave.snapshot());
    let w2 = w1 + slope * h;
    for from_bytes in [true, false] {
        let restore = |s: &mut dyn Slave| if from_bytes { s.restore_state(&saved) } else { s.restore_snapshot(&*snapshot) };
        // Moved on first, so that the restore has something to undo.
        step(&mut *slave, h, h);
        restore(&mut *slave).unwrap();
        assert_eq!(slave.get_real(speed).unwrap(), w1, "the new value at once after the restore");
        step(&mut *slave, h, h);
        let w = slave.get_real(speed).unwrap();
        assert!((w - w2).abs() <= 1e-12 * w2.abs(), "after the step: speed {w}, the line {w2}");
        restore(&mut *slave).unwrap();
    }
}

/// The calculated parameters are the bearing figures of docs/model.md §2 and the rotor's composition
/// of §3 by hand for the parameters set, and the natural frequencies are the modal analysis' in
/// ascending order, whichever parameter set they were read for before. With the blade's centre on the axis (r = 0) the axial translation couples to no
/// tilt (C's first row is [m_p r sin α, −m_p r cos α]), so one mode is at √(2 Z k_b sin²α_c / m)/2π.
#[test]
fn calculated_parameters_are_the_bearing_figures_by_hand() {
    let info = shutter_info();
    let mut p = Parameters::default();
    p.bearing.preload = 120.0;
    p.bearing.balls = 11;
    p.bearing.contact_angle = 20f64.to_radians();
    p.blade.radius = 0.0;
    p.blade.axial_offset = 0.12;
    let mut slave = instantiate(shutter::guid());
    // Read at the defaults first: the values are computed once per parameter set, and the set below
    // must replace them.
    let defaults = Parameters::default();
    let default_modes = modes::analyse(&defaults, defaults.initial.angle, 0.0).unwrap();
    assert_eq!(read(&mut *slave, info, "derived.natural_frequency[1]"), default_modes.modes[0].frequency_hz);
    let (got, by_hand) = (read(&mut *slave, info, "derived.hertz_constant"), ball_constant_by_hand(&defaults.bearing));
    assert!((got - by_hand).abs() <= 1e-12 * by_hand, "derived.hertz_constant at the defaults = {got}, by hand {by_hand}");
    slave.set_real(vr(info, "blade.radius"), p.blade.radius).unwrap();
    slave.set_real(vr(info, "blade.axial_offset"), p.blade.axial_offset).unwrap();
    slave.set_real(vr(info, "bearing.preload"), p.bearing.preload).unwrap();
    slave.set_integer(vr(info, "bearing.balls"), p.bearing.balls as i32).unwrap();
    slave.set_real(vr(info, "bearing.contact_angle"), p.bearing.contact_angle).unwrap();
    let b = &p.bearing;
    let mut close = |name: &str, expected: f64| {
        let got = read(&mut *slave, info, name);
        assert!((got - expected).abs() <= 1e-12 * expected.abs(), "{name} = {got}, by hand {expected}");
    };
    close("derived.hertz_constant", ball_constant_by_hand(b));
    close("derived.preload_ball_load", b.preload / (b.balls as f64 * b.contact_angle.sin()));
    close("derived.preload_deflection", preload_deflection_by_hand(b));
    close("derived.ball_stiffness", ball_stiffness_by_hand(b));
    close("derived.cage_ratio", cage_ratio_by_hand(b));
    // §3: the parts composed about O (the defaults' shaft part, this blade).
    let (s, bl) = (&p.shaft, &p.blade);
    close("derived.rotor_mass", s.mass + bl.mass);
    close("derived.first_moment_x", s.mass * s.center_x + bl.mass * bl.axial_offset);
    let offset_inertia = s.inertia_transverse + s.mass * s.center_x.powi(2);
    close("derived.inertia_radial", offset_inertia + bl.inertia_radial + bl.mass * bl.axial_offset.powi(2));
    close("derived.inertia_normal", offset_inertia + bl.inertia_normal + bl.mass * (bl.axial_offset.powi(2) + bl.radius.powi(2)));
    close("derived.inertia_polar", s.inertia_polar + bl.inertia_axial + bl.mass * bl.radius.powi(2));

    let analysis = modes::analyse(&p, p.initial.angle, 0.0).unwrap();
    let frequencies: Vec<f64> = (1..=5).map(|k| read(&mut *slave, info, &format!("derived.natural_frequency[{k}]"))).collect();
    assert!(frequencies.windows(2).all(|w| w[0] <= w[1]), "ascending: {frequencies:?}");
    let mut expected: Vec<f64> = analysis.modes.iter().map(|m| m.frequency_hz).collect();
    expected.sort_by(f64::total_cmp);
    assert_eq!(frequencies, expected);
    let axial = (2.0 * b.balls as f64 * ball_stiffness_by_hand(b) * b.contact_angle.sin().powi(2) / p.rotor().mass_kg).sqrt() / (2.0 * PI);
    assert!(frequencies.iter().any(|f| (f - axial).abs() <= 1e-9 * axial), "no mode at the axial {axial} Hz: {frequencies:?}");
}

fn read(slave: &mut dyn Slave, info: &ModelInfo, name: &str) -> f64 {
    slave.get_real(vr(info, name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Everything an importer may get wrong is refused with a message that names the value and what is
/// allowed, and the instance is unchanged by it.
#[test]
fn the_shutter_adapter_refuses_bad_calls_by_name() {
    let info = shutter_info();
    let mut slave = instantiate(shutter::guid());
    let refused = |result: Result<(), String>, words: &[&str]| {
        let message = result.expect_err("accepted");
        assert!(words.iter().all(|w| message.contains(w)), "{message:?} lacks one of {words:?}");
    };
    refused(slave.set_real(vr(info, "omega"), 60.0), &["omega = 60", "50"]);
    // All at once, as one fmi2SetReal: the refusal names the position and the value.
    let (at, message) = slave.set_reals(&[vr(info, "bearing.preload"), vr(info, "omega")], &[60.0, 60.0]).unwrap_err();
    assert!(at == 1 && message.contains("omega = 60"), "{at}: {message}");
    assert_eq!(slave.get_real(vr(info, "bearing.preload")).unwrap(), 60.0, "the value before the refused one was set");
    slave.set_real(vr(info, "bearing.preload"), Parameters::default().bearing.preload).unwrap();
    assert_eq!(slave.get_real(vr(info, "omega")).unwrap(), 0.0, "a refused input is not kept");
    // The range is closed: ±50 rad/s are allowed, a hair beyond is not.
    for limit in [50.0, -50.0] {
        slave.set_real(vr(info, "omega"), limit).unwrap();
        refused(slave.set_real(vr(info, "omega"), limit * (1.0 + 1e-12)), &["omega", "50"]);
    }
    slave.set_real(vr(info, "omega"), 0.0).unwrap();
    refused(slave.set_integer(vr(info, "drive.source"), 2), &["drive.source = 2", "0", "1"]);
    assert_eq!(slave.get_integer(vr(info, "drive.source")).unwrap(), shutter::DEFAULT_SOURCE);
    refused(slave.set_real(vr(info, "bearing.preload"), -1.0), &["bearing.preload", "-1"]);
    refused(slave.set_real(vr(info, "Fx"), 1.0), &["cannot be set"]);
    refused(slave.set_real(vr(info, "derived.cage_ratio"), 1.0), &["cannot be set"]);
    refused(slave.set_real(10_000, 1.0), &["unknown value reference 10000"]);
    refused(slave.get_real(vr(info, "drive.source")).map(|_| ()), &["Integer"]);
    refused(slave.get_integer(vr(info, "Fx")).map(|_| ()), &["not an Integer"]);
    refused(slave.set_integer(vr(info, "Fx"), 1), &["not an Integer"]);
    refused(slave.set_real_input_derivative(vr(info, "omega"), 2, 1.0), &["order 2"]);
    refused(slave.set_real_input_derivative(vr(info, "Fx"), 1, 1.0), &["not an input"]);
    assert!(matches!(slave.do_step(0.0, STEP_S), Err(StepFailure::Error(_))), "a step before initialisation");

    initialise(&mut *slave);
    let max_step = slave.get_real(vr(info, "solver.max_step")).unwrap();
    match slave.do_step(0.0, 2e7 * max_step) {
        Err(StepFailure::Error(m)) => assert!(m.contains("communicationStepSize") && m.contains("solver.max_step"), "{m}"),
        other => panic!("a step of 2e7 solver steps: {other:?}"),
    }
    match slave.do_step(0.5, STEP_S) {
        Err(StepFailure::Error(m)) => assert!(m.contains("t = 0 s") && m.contains("0.5 s"), "{m}"),
        other => panic!("a step from the wrong time: {other:?}"),
    }
    // None of it moved the instance: it steps as a fresh one does.
    let mut fresh = instantiate(shutter::guid());
    initialise(&mut *fresh);
    step(&mut *slave, 0.0, STEP_S);
    step(&mut *fresh, 0.0, STEP_S);
    assert_eq!(shutter_outputs(&mut *slave), shutter_outputs(&mut *fresh));
}

/// A step the solver cannot take is discarded and leaves the instance where it was: RK4 at 5 ms is
/// far beyond the radial modes' stability limit.
#[test]
fn a_diverging_step_is_discarded_and_the_instance_stays_at_its_start() {
    let info = shutter_info();
    let mut slave = instantiate(shutter::guid());
    slave.set_integer(vr(info, "solver.method"), 1).unwrap();
    slave.set_real(vr(info, "solver.max_step"), 5e-3).unwrap();
    initialise(&mut *slave);
    let mut t = 0.0;
    loop {
        let before = (shutter_outputs(&mut *slave), slave.save_state());
        match slave.do_step(t, 0.01) {
            Ok(()) => t += 0.01,
            Err(StepFailure::Discard(message)) => {
                assert!(message.contains("diverged"), "{message}");
                assert_eq!(shutter_outputs(&mut *slave), before.0, "outputs after the discarded step at t = {t} s");
                assert_eq!(slave.save_state(), before.1, "the state after the discarded step at t = {t} s");
                return;
            }
            Err(e) => panic!("{e:?}"),
        }
        assert!(t < 1.0, "RK4 at 5 ms did not diverge in a second");
    }
}

/// A saved state continues bit-identically, in the same instance or another; a state that says
/// what fmi2Set* would refuse is refused, and the instance keeps what it had.
#[test]
fn a_shutter_state_restores_bit_identically_and_bad_states_are_refused() {
    let info = shutter_info();
    let omega = vr(info, "omega");
    let mut slave = instantiate(shutter::guid());
    slave.set_integer(vr(info, "drive.source"), shutter::SOURCE_INPUT).unwrap();
    initialise(&mut *slave);
    let one = |slave: &mut dyn Slave, k: usize| {
        let t = k as f64 * STEP_S;
        slave.set_real(omega, 3.0 * (t * 20.0).sin()).unwrap();
        slave.set_real_input_derivative(omega, 1, 60.0 * (t * 20.0).cos()).unwrap();
        step(slave, t, STEP_S);
        shutter_outputs(slave)
    };
    let (saved, first) = save_run_restore_run(&mut *slave, 0..40, 40..80, &one);
    let mut other = instantiate(shutter::guid());
    other.restore_state(&saved).unwrap();
    assert_eq!(drive(&mut *other, 40..80, &one), first, "after a restore in a fresh instance");
    // A state of another setup (here: before initialisation) puts the instance back there; after
    // initialising again it runs as a fresh instance does.
    let mut fresh_run = instantiate(shutter::guid());
    fresh_run.set_integer(vr(info, "drive.source"), shutter::SOURCE_INPUT).unwrap();
    let before_initialisation = fresh_run.snapshot();
    initialise(&mut *fresh_run);
    let expected = drive(&mut *fresh_run, 0..20, &one);
    other.restore_snapshot(&*before_initialisation).unwrap();
    initialise(&mut *other);
    assert_eq!(drive(&mut *other, 0..20, &one), expected, "after restoring a state from before initialisation");
    // Read at once, before any new input: the speed is on the restored input line (its value,
    // slope and start), so a fresh instance reads what the saving one read.
    let mut fresh = instantiate(shutter::guid());
    fresh.restore_state(&slave.save_state()).unwrap();
    assert_eq!(shutter_outputs(&mut *fresh), shutter_outputs(&mut *slave), "outputs right after a restore");

    let mut state: serde_json::Value = serde_json::from_slice(&saved).unwrap();
    let now = slave.save_state();
    for (field, value, words) in [
        ("omega", serde_json::json!(1e3), "omega = 1000"),
        ("source", serde_json::json!(7), "drive.source = 7"),
        ("omega_slope", serde_json::json!(null), "malformed"),
    ] {
        let original = state[field].clone();
        state[field] = value;
        let message = slave.restore_state(&serde_json::to_vec(&state).unwrap()).expect_err(field);
        assert!(message.contains(words), "{message}");
        state[field] = original;
        assert_eq!(slave.save_state(), now, "a refused state ({field}) changed the instance");
    }
    let mut wrong = state.clone();
    wrong["parameters"]["bearing"]["preload"] = serde_json::json!(-5.0);
    assert!(slave.restore_state(&serde_json::to_vec(&wrong).unwrap()).unwrap_err().contains("bearing.preload"));
    assert!(slave.restore_state(b"not a state").unwrap_err().contains("malformed"));
}

/// A state carries its setup: restored, as bytes or as the in-memory snapshot, into an instance that
/// was initialised with another preload, speed source and start time, it brings its parameters and
/// simulation along, and the instance runs on exactly as the one that saved it.
#[test]
fn a_shutter_state_of_another_setup_brings_its_parameters_and_simulation() {
    let info = shutter_info();
    let (omega, preload, source) = (vr(info, "omega"), vr(info, "bearing.preload"), vr(info, "drive.source"));
    let one = |slave: &mut dyn Slave, k: usize| {
        let t = 0.1 + k as f64 * STEP_S;
        slave.set_real(omega, 2.0 + t).unwrap();
        slave.set_real_input_derivative(omega, 1, 1.0).unwrap();
        step(slave, t, STEP_S);
        shutter_outputs(slave)
    };
    let mut saver = instantiate(shutter::guid());
    saver.set_real(preload, 80.0).unwrap();
    saver.set_integer(source, shutter::SOURCE_INPUT).unwrap();
    saver.setup_experiment(0.1, None, None).unwrap();
    saver.enter_initialization_mode().unwrap();
    saver.exit_initialization_mode().unwrap();
    drive(&mut *saver, 0..20, &one);
    let (saved, snapshot) = (saver.save_state(), saver.snapshot());
    let expected = drive(&mut *saver, 20..40, &one);
    for in_memory in [false, true] {
        let mut other = instantiate(shutter::guid());
        initialise(&mut *other);
        step(&mut *other, 0.0, STEP_S);
        if in_memory {
            other.restore_snapshot(&*snapshot).unwrap();
        } else {
            other.restore_state(&saved).unwrap();
        }
        assert_eq!(other.get_real(preload).unwrap(), 80.0, "in memory: {in_memory}");
        assert_eq!(other.get_integer(source).unwrap(), shutter::SOURCE_INPUT, "in memory: {in_memory}");
        assert_eq!(drive(&mut *other, 20..40, &one), expected, "in memory: {in_memory}");
    }
}

/// fmi2Reset returns the instance to its start values: a run after it is a fresh instance's run.
#[test]
fn reset_returns_the_shutter_to_its_start_values() {
    let info = shutter_info();
    let mut slave = instantiate(shutter::guid());
    slave.set_real(vr(info, "bearing.preload"), 90.0).unwrap();
    slave.set_integer(vr(info, "drive.source"), shutter::SOURCE_INPUT).unwrap();
    initialise(&mut *slave);
    slave.set_real(vr(info, "omega"), 4.0).unwrap();
    step(&mut *slave, 0.0, STEP_S);
    slave.reset();
    assert_eq!(saved_shutter_parameters(&*slave), Parameters::default());
    assert_eq!(slave.get_integer(vr(info, "drive.source")).unwrap(), shutter::DEFAULT_SOURCE);
    assert_eq!(slave.get_real(vr(info, "omega")).unwrap(), 0.0);
    let mut fresh = instantiate(shutter::guid());
    for s in [&mut slave, &mut fresh] {
        initialise(&mut **s);
        step(&mut **s, 0.0, STEP_S);
    }
    assert_eq!(shutter_outputs(&mut *slave), shutter_outputs(&mut *fresh));
}

// ---- TelescopePointing ----------------------------------------------------------------------------

fn pointing_info() -> &'static ModelInfo {
    pointing::model_info()
}

fn saved_pointing(slave: &dyn Slave) -> serde_json::Value {
    serde_json::from_slice(&slave.save_state()).expect("the state is JSON")
}

/// The pointing parameters in the interface's shape: the library's first modes in the slots, unused
/// slots with zero gains.
fn slotted(p: &PointingParameters) -> PointingParameters {
    let mut q = p.clone();
    q.modes.truncate(pointing::MODE_SLOTS);
    while q.modes.len() < pointing::MODE_SLOTS {
        let mut unused = q.modes[0].clone();
        unused.input_gain = [0.0; 6];
        unused.los_gain = [0.0; 2];
        q.modes.push(unused);
    }
    q
}

/// What one pointing parameter row names, in the library's parameters.
fn pointing_field<'a>(p: &'a mut PointingParameters, name: &str) -> &'a mut f64 {
    match name {
        "structure.damping_scale" => &mut p.damping_scale,
        "exposure.start" => &mut p.exposure_start_s,
        "exposure.duration" => &mut p.exposure_duration_s,
        "optics.ree80" => &mut p.optics_ree80_arcsec,
        "budget.ree80" => &mut p.budget_ree80_arcsec,
        "budget.ellipticity" => &mut p.budget_ellipticity,
        _ => {
            let (slot, field) = name.strip_prefix("mode[").and_then(|r| r.split_once("].")).unwrap_or_else(|| panic!("row {name}"));
            let m = &mut p.modes[slot.parse::<usize>().unwrap() - 1];
            match field {
                "frequency" => &mut m.frequency_hz,
                "damping_ratio" => &mut m.damping_ratio,
                "los_gain_x" => &mut m.los_gain[0],
                "los_gain_y" => &mut m.los_gain[1],
                _ => {
                    let load = field.strip_prefix("input_gain_").unwrap_or_else(|| panic!("row {name}"));
                    &mut m.input_gain[LOAD_NAMES.iter().position(|l| *l == load).unwrap_or_else(|| panic!("row {name}"))]
                }
            }
        }
    }
}

/// Every pointing parameter row writes the field it names and no other, and starts at the default.
#[test]
fn every_pointing_row_writes_and_reads_its_own_field() {
    let info = pointing_info();
    let defaults = slotted(&PointingParameters::default());
    let rows: Vec<&Variable> = info.variables.iter().filter(|v| v.causality == Causality::Parameter).collect();
    assert_eq!(rows.len(), pointing::MODE_SLOTS * 10 + 6, "ten fields per mode slot and six scalars");
    for v in rows {
        let mut expected = defaults.clone();
        let default = *pointing_field(&mut expected, &v.name);
        let VariableType::Real { start, .. } = v.var_type else { panic!("{} is not Real", v.name) };
        assert_eq!(start, Some(default), "{}", v.name);
        // Well inside every range (frequencies, damping ratios below 1, positive times and budgets).
        let value = if default == 0.0 { 0.25 } else { default * 0.75 };
        *pointing_field(&mut expected, &v.name) = value;
        let mut slave = instantiate(pointing::guid());
        assert_eq!(slave.get_real(v.value_reference).unwrap(), default, "{}", v.name);
        slave.set_real(v.value_reference, value).unwrap_or_else(|e| panic!("{}: {e}", v.name));
        assert_eq!(slave.get_real(v.value_reference).unwrap(), value, "{}", v.name);
        let kept: PointingParameters = serde_json::from_value(saved_pointing(&*slave)["parameters"].clone()).unwrap();
        assert_eq!(kept, expected, "setting {} changed what the adapter computes with", v.name);
    }
}

fn pointing_outputs(slave: &mut dyn Slave) -> Vec<f64> {
    let info = pointing_info();
    let reals = ["los.x", "los.y", "jitter.rms_x", "jitter.rms_y", "psf.ree80", "psf.ellipticity"];
    let vrs: Vec<u32> = reals.iter().map(|n| vr(info, n)).collect();
    let mut values = read_reals(slave, &vrs);
    for n in ["psf.ree80_ok", "psf.ellipticity_ok"] {
        values.push(slave.get_boolean(vr(info, n)).unwrap() as u8 as f64);
    }
    values
}

fn library_outputs(model: &PointingModel) -> Vec<f64> {
    let (los, jitter, psf) = (model.los_arcsec(), model.jitter(), model.psf());
    vec![
        los[0],
        los[1],
        jitter.rms_x_arcsec,
        jitter.rms_y_arcsec,
        psf.ree80_arcsec,
        psf.ellipticity,
        psf.ree80_within_budget as u8 as f64,
        psf.ellipticity_within_budget as u8 as f64,
    ]
}

/// Loads set on the six inputs, each with a derivative, give the library's pointing model's outputs
/// bit for bit; a new load value without a derivative holds that load over the step.
#[test]
fn the_loads_through_the_adapter_drive_the_library_pointing_model() {
    let info = pointing_info();
    let mut p = slotted(&PointingParameters::default());
    p.exposure_start_s = 0.01;
    p.exposure_duration_s = 0.05;
    p.budget_ree80_arcsec = 0.17;
    let mut slave = instantiate(pointing::guid());
    slave.set_real(vr(info, "exposure.start"), p.exposure_start_s).unwrap();
    slave.set_real(vr(info, "exposure.duration"), p.exposure_duration_s).unwrap();
    initialise(&mut *slave);
    let mut library = PointingModel::new(&p).unwrap();
    assert_eq!(pointing_outputs(&mut *slave), library_outputs(&library), "at t = 0");
    let h = 1e-3;
    for k in 0..80 {
        let t = k as f64 * h;
        let loads: [f64; 6] = std::array::from_fn(|j| (j as f64 + 1.0) * (2.0 * PI * (30.0 + 7.0 * j as f64) * t).sin());
        let mut slopes: [f64; 6] =
            std::array::from_fn(|j| (j as f64 + 1.0) * 2.0 * PI * (30.0 + 7.0 * j as f64) * (2.0 * PI * (30.0 + 7.0 * j as f64) * t).cos());
        for (j, name) in LOAD_NAMES.iter().enumerate() {
            slave.set_real_input_derivative(vr(info, name), 1, slopes[j]).unwrap();
            slave.set_real(vr(info, name), loads[j]).unwrap();
            // Every third step the value comes after its derivative: the derivative stands.
            if k % 3 == 0 {
                slave.set_real_input_derivative(vr(info, name), 1, slopes[j]).unwrap();
            } else {
                slopes[j] = 0.0;
            }
        }
        step(&mut *slave, t, h);
        library.step(h, &loads, &slopes).unwrap();
        assert_eq!(pointing_outputs(&mut *slave), library_outputs(&library), "at t = {} s", t + h);
    }
    assert_eq!(slave.work(), 80, "one unit of work per step");
}

/// A pointing parameter out of its range is refused by name and not kept; outputs cannot be set;
/// only first derivatives of the loads are taken; Booleans are only the two verdicts.
#[test]
fn the_pointing_adapter_refuses_bad_calls_by_name() {
    let info = pointing_info();
    let mut slave = instantiate(pointing::guid());
    let frequency = vr(info, "mode[1].frequency");
    let before = slave.get_real(frequency).unwrap();
    let message = slave.set_real(frequency, -3.0).expect_err("a negative frequency");
    assert!(message.contains("-3"), "{message}");
    assert_eq!(slave.get_real(frequency).unwrap(), before, "a refused value is not kept");
    assert!(slave.set_real(vr(info, "los.x"), 1.0).unwrap_err().contains("output"));
    assert!(slave.set_real_input_derivative(vr(info, "Fx"), 2, 1.0).unwrap_err().contains("order 2"));
    assert!(slave.set_real_input_derivative(vr(info, "los.x"), 1, 1.0).unwrap_err().contains("not an input"));
    assert!(slave.get_boolean(vr(info, "los.x")).unwrap_err().contains("not a Boolean"));
    assert!(slave.get_real(10_000).unwrap_err().contains("unknown value reference 10000"));
    assert!(matches!(slave.do_step(0.0, 1e-3), Err(StepFailure::Error(_))), "a step before initialisation");
}

/// The pointing verdicts are R_EE80 and ellipticity against their budgets, read on either side.
#[test]
fn the_pointing_verdicts_compare_the_figures_with_their_budgets() {
    let info = pointing_info();
    for (budget, within) in [(10.0, true), (1e-6, false)] {
        let mut slave = instantiate(pointing::guid());
        slave.set_real(vr(info, "budget.ree80"), budget).unwrap();
        slave.set_real(vr(info, "budget.ellipticity"), budget).unwrap();
        initialise(&mut *slave);
        let ree80 = slave.get_real(vr(info, "psf.ree80")).unwrap();
        assert_eq!(ree80 <= budget, within, "R_EE80 {ree80} against {budget}");
        assert_eq!(slave.get_boolean(vr(info, "psf.ree80_ok")).unwrap(), within);
        let e = slave.get_real(vr(info, "psf.ellipticity")).unwrap();
        assert_eq!(slave.get_boolean(vr(info, "psf.ellipticity_ok")).unwrap(), e <= budget, "ellipticity {e} against {budget}");
    }
}

/// A pointing state restores bit-identically; reset gives the start values back.
/// The pointing outputs are cached per communication point too: a parameter set during
/// initialisation shows at the next read, as the library's model with that parameter says.
#[test]
fn cached_pointing_outputs_follow_a_parameter_set_during_initialisation() {
    let info = pointing_info();
    let mut p = slotted(&PointingParameters::default());
    let ree80 = vr(info, "psf.ree80");
    let mut slave = instantiate(pointing::guid());
    slave.setup_experiment(0.0, None, None).unwrap();
    slave.enter_initialization_mode().unwrap();
    assert_eq!(slave.get_real(ree80).unwrap(), PointingModel::new(&p).unwrap().psf().ree80_arcsec);
    p.optics_ree80_arcsec *= 2.0;
    slave.set_real(vr(info, "optics.ree80"), p.optics_ree80_arcsec).unwrap();
    assert_eq!(slave.get_real(ree80).unwrap(), PointingModel::new(&p).unwrap().psf().ree80_arcsec, "after optics.ree80 doubled");
}

/// A state carries its parameters: restored into an instance of another setup (not initialised,
/// another budget and mode) it brings them and its model along, and the instance runs on as the one
/// that saved it. A snapshot taken again into the same slot after a parameter changed holds the new
/// parameter.
#[test]
fn a_pointing_state_of_another_setup_brings_its_parameters_and_model() {
    let info = pointing_info();
    let (budget, frequency) = (vr(info, "budget.ree80"), vr(info, "mode[1].frequency"));
    let loads: Vec<u32> = LOAD_NAMES.iter().map(|n| vr(info, n)).collect();
    let one = |slave: &mut dyn Slave, k: usize| {
        let values: Vec<f64> = (0..loads.len()).map(|j| (k as f64 * 0.3 + j as f64).cos()).collect();
        slave.set_reals(&loads, &values).unwrap();
        step(slave, k as f64 * 1e-3, 1e-3);
        pointing_outputs(slave)
    };
    let mut saver = instantiate(pointing::guid());
    initialise(&mut *saver);
    drive(&mut *saver, 0..20, &one);
    let saved = saver.save_state();
    let snapshot = saver.snapshot();
    let expected = drive(&mut *saver, 20..40, &one);
    for in_memory in [false, true] {
        let mut other = instantiate(pointing::guid());
        other.set_real(budget, 0.5).unwrap();
        // Every mode moved: a model kept from this setup would answer the loads differently.
        for k in 1..=pointing::MODE_SLOTS {
            other.set_real(vr(info, &format!("mode[{k}].frequency")), 30.0 + k as f64).unwrap();
        }
        if in_memory {
            // Initialised with its own parameters first: the model must be rebuilt, not reused.
            initialise(&mut *other);
            other.restore_snapshot(&*snapshot).unwrap();
        } else {
            other.restore_state(&saved).unwrap();
        }
        let defaults = slotted(&PointingParameters::default());
        assert_eq!(other.get_real(budget).unwrap(), defaults.budget_ree80_arcsec, "in memory: {in_memory}");
        assert_eq!(other.get_real(frequency).unwrap(), defaults.modes[0].frequency_hz, "in memory: {in_memory}");
        assert_eq!(drive(&mut *other, 20..40, &one), expected, "in memory: {in_memory}");
    }

    let mut slave = instantiate(pointing::guid());
    let mut slot = slave.snapshot();
    slave.set_real(budget, 0.25).unwrap();
    slave.snapshot_into(&mut slot);
    slave.set_real(budget, 0.75).unwrap();
    slave.restore_snapshot(&*slot).unwrap();
    assert_eq!(slave.get_real(budget).unwrap(), 0.25, "the snapshot taken again holds the parameter set in between");
}

#[test]
fn a_pointing_state_restores_and_reset_starts_over() {
    let info = pointing_info();
    let fx = vr(info, "Fx");
    let mut slave = instantiate(pointing::guid());
    initialise(&mut *slave);
    let one = |slave: &mut dyn Slave, k: usize| {
        slave.set_real(fx, (k as f64 * 0.3).cos()).unwrap();
        step(slave, k as f64 * 1e-3, 1e-3);
        pointing_outputs(slave)
    };
    let (saved, _) = save_run_restore_run(&mut *slave, 0..30, 30..60, &one);
    // Outputs read at once after a restore are the saving instance's, not those cached before it.
    let mut other = instantiate(pointing::guid());
    initialise(&mut *other);
    let at_start = pointing_outputs(&mut *other);
    other.restore_state(&slave.save_state()).unwrap();
    assert_ne!(pointing_outputs(&mut *slave), at_start, "the run has moved the outputs");
    assert_eq!(pointing_outputs(&mut *other), pointing_outputs(&mut *slave), "outputs right after a restore");
    let mut wrong: serde_json::Value = serde_json::from_slice(&saved).unwrap();
    wrong["parameters"]["modes"][0]["damping_ratio"] = serde_json::json!(2.0);
    assert!(slave.restore_state(&serde_json::to_vec(&wrong).unwrap()).is_err(), "an overdamped mode in a state");
    // A state with fewer modes than the interface's slots would read the missing ones as 0 (found by
    // the state_bytes fuzzer; its input is in the corpus).
    let mut short: serde_json::Value = serde_json::from_slice(&saved).unwrap();
    short["parameters"]["modes"].as_array_mut().unwrap().truncate(2);
    let message = slave.restore_state(&serde_json::to_vec(&short).unwrap()).unwrap_err();
    assert!(message.contains("2 modes") && message.contains("4 mode slots"), "{message}");

    slave.set_real(vr(info, "budget.ree80"), 0.5).unwrap();
    slave.reset();
    let state = saved_pointing(&*slave);
    let kept: PointingParameters = serde_json::from_value(state["parameters"].clone()).unwrap();
    assert_eq!(kept, slotted(&PointingParameters::default()));
    assert_eq!(state["loads"], serde_json::json!([0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    assert!(state["model"].is_null(), "reset leaves initialisation to be done again");
}

/// A packaged structure's interface (`pointing::configure`, what the binary calls on
/// resources/structure.json): its modes as calculated parameters with the file's values, the scalar
/// controls settable, the run equal to the library's pointing model with the structure's modes, a
/// changed file a different GUID, and a state of another structure refused.
#[test]
fn a_configured_structure_runs_as_the_library_model_of_its_modes() {
    use shutter_model::pointing::structure::StructuralModel;
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/examples/camera-mount.toml")).unwrap();
    let structure = StructuralModel::from_toml_str(&text).unwrap();
    let bytes = structure.to_json().into_bytes();
    let configured = pointing::configure(&bytes).unwrap();
    assert!(std::ptr::eq(configured, pointing::configure(&bytes).unwrap()), "one interface per file, kept");
    let info = &configured.info;
    assert_eq!(configured.guid, info.guid());
    assert_ne!(configured.guid, pointing::guid());
    assert!(info.variables.iter().all(|v| !v.name.starts_with("mode[")), "no illustrative slots");
    let count = variable(info, "structure.mode_count");
    assert_eq!(count.causality, Causality::CalculatedParameter);

    let context = InstantiateContext { instance_name: "structure".into(), resource_dir: None, model_exchange: false };
    let mut slave = (configured.create)(&context).unwrap();
    assert_eq!(slave.get_integer(count.value_reference).unwrap(), 3);
    let frequency = vr(info, "structure.mode[3].frequency");
    assert_eq!(slave.get_real(frequency).unwrap(), 215.0);
    assert!(slave.set_real(frequency, 100.0).unwrap_err().contains("calculated parameter"), "the file's modes are not parameters");
    slave.set_real(vr(info, "structure.damping_scale"), 2.0).unwrap();
    assert_eq!(slave.get_real(vr(info, "structure.mode[2].damping_ratio")).unwrap(), 2.0 * 0.015);

    // Steps against the library model of the same modes, the same scale and loads.
    let mut expected =
        PointingModel::new(&PointingParameters { modes: structure.pointing_modes(), damping_scale: 2.0, ..PointingParameters::default() })
            .unwrap();
    slave.setup_experiment(0.0, None, None).unwrap();
    slave.enter_initialization_mode().unwrap();
    slave.exit_initialization_mode().unwrap();
    let loads: Vec<u32> = LOAD_NAMES.iter().map(|n| vr(info, n)).collect();
    let los = [vr(info, "los.x"), vr(info, "los.y"), vr(info, "jitter.rms_x")];
    for k in 0..50 {
        let u = [0.3, -1.2 * (k as f64 * 0.2).sin(), 0.5, 0.01, 0.2, -0.1 * k as f64 / 50.0];
        slave.set_reals(&loads, &u).unwrap();
        slave.do_step(k as f64 * STEP_S, STEP_S).unwrap();
        expected.step(STEP_S, &u, &[0.0; 6]).unwrap();
        let got = read_reals(&mut *slave, &los);
        assert_eq!(got[..2], expected.los_arcsec(), "step {k}");
        assert_eq!(got[2], expected.jitter().rms_x_arcsec, "step {k}");
    }
    assert!(expected.los_arcsec()[0].abs() > 0.0);

    // A frequency changed in the file: another interface, which the binary would refuse for this
    // GUID, and whose states (as many modes, other values) this one refuses.
    let changed = String::from_utf8(bytes.clone()).unwrap().replacen("215.0", "215.5", 1);
    let other = pointing::configure(changed.as_bytes()).unwrap();
    assert_ne!(other.guid, configured.guid);
    let other = (other.create)(&context).unwrap();
    let message = slave.restore_state(&other.save_state()).unwrap_err();
    assert!(message.contains("not this FMU's structure"), "{message}");
}
