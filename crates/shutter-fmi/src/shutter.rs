//! The shutter model as an FMI slave (`ShutterMicrovibration`): its variable table, built from the
//! parameter and output tables, and a [`Slave`] that drives a [`Simulation`] in Co-Simulation and
//! serves an [`ExchangeModel`] to the importer's solver in Model Exchange.
//!
//! This adapter is the only place that knows both the model and FMI: the physics modules know
//! nothing of FMI, and the `fmi-slave` layer nothing of bearings.

use crate::table::{check_choice, model_entry_points, Definition, Interface, Row};
use crate::{bound, real};
use fmi_slave::{EventUpdate, Exchange, InstantiateContext, Slave, Snapshot, StepFailure, VariableType};
use serde::{Deserialize, Serialize};
use shutter_model::analysis::modes;
use shutter_model::numerics::solver::OdeSystem;
use shutter_model::rotor::bearing::{BallSet, BearingProperties};
use shutter_model::rotor::drive::{Segment, SpeedProfile};
use shutter_model::rotor::dynamics::{State, ANGLE, STATE_LEN};
use shutter_model::rotor::exchange::{ExchangeDrive, ExchangeModel, ExchangeSnapshot};
use shutter_model::rotor::outputs::{CHANNELS, CHANNEL_COUNT, PLATE_CHANNELS};
use shutter_model::rotor::parameters::{ParameterSpec, Parameters, RotorComposition, ValueKind, PARAMETER_TABLE};
use shutter_model::rotor::reads::{unread_parameters, NominalSource, Unread};
use shutter_model::rotor::simulation::{Simulation, SimulationSnapshot};
use std::any::Any;
use std::sync::OnceLock;

pub const MODEL_IDENTIFIER: &str = "ShutterMicrovibration";

/// Speed sources of the FMU (`drive.source`).
pub const SOURCE_INPUT: i32 = 0;
pub const SOURCE_TRAPEZOID: i32 = 1;
/// The default: the built-in stroke, so the FMU shows the paper's case with nothing connected.
pub const DEFAULT_SOURCE: i32 = SOURCE_TRAPEZOID;

/// Largest |ω| accepted on the input, as for `drive.speed`.
const MAX_SPEED_RAD_S: f64 = 50.0;
/// At most this many solver steps of `solver.max_step` in one fmi2DoStep (about half a minute of
/// computing at the default settings): a longer communication step is refused, not run for hours.
const MAX_SOLVER_STEPS_PER_CALL: f64 = 1e7;

/// A bound on the work of one fmi2DoStep, so that no communication step makes it run for hours:
/// `h` is allowed up to [`MAX_SOLVER_STEPS_PER_CALL`] steps of `solver.max_step`, that bound included.
fn check_step_budget(h: f64, max_step_s: f64) -> Result<(), String> {
    let longest = MAX_SOLVER_STEPS_PER_CALL * max_step_s;
    if h > longest {
        return Err(format!(
            "communicationStepSize = {h:e} s would take more than {MAX_SOLVER_STEPS_PER_CALL:e} solver steps of \
             solver.max_step = {max_step_s} s: allowed ≤ {longest:e} s"
        ));
    }
    Ok(())
}

/// Whether the model's time and a communication point are the same instant: to 1e-9 s, or 1e-9 of
/// the time beyond 1 s, which covers the round-off of summed step sizes over any experiment.
fn times_agree(model_s: f64, communication_point_s: f64) -> bool {
    (model_s - communication_point_s).abs() <= 1e-9 * communication_point_s.abs().max(1.0)
}

/// Quantities derived from the parameters, published as calculated parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Calculated {
    HertzConstant,
    PreloadBallLoad,
    PreloadDeflection,
    BallStiffness,
    CageRatio,
    RotorMass,
    FirstMomentX,
    FirstMomentRadial,
    InertiaRadial,
    InertiaNormal,
    InertiaPolar,
    NaturalFrequency(usize),
}

/// The calculated parameters of one parameter set, computed together at the first read of any of
/// them and kept while the parameters stay the same (the modal analysis behind the natural
/// frequencies costs a linearisation and an eigenproblem; a read should cost a lookup).
#[derive(Debug, Clone)]
struct DerivedValues {
    parameters: Parameters,
    bearing: BearingProperties,
    rotor: RotorComposition,
    /// Ascending, or why the modal analysis failed.
    natural_frequencies_hz: Result<Vec<f64>, String>,
}

/// What a value reference stands for.
#[derive(Debug, Clone, Copy)]
enum Role {
    Input,
    Output(usize),
    Parameter(&'static ParameterSpec),
    DriveSource,
    Calculated(Calculated),
    /// The mean of plate load i over the last communication step.
    StepMean(usize),
    /// ω̇_nom: Model Exchange's drive acceleration, Co-Simulation's slope of the input line.
    InputRate,
    /// Velocity i of the shaft's 5 degrees of freedom (state i + 5).
    Velocity(usize),
    /// Acceleration i of the shaft's 5 degrees of freedom (the derivative of state i + 5).
    Acceleration(usize),
}

/// The shaft's degrees of freedom as the state's first five components, with their units.
const DEGREES_OF_FREEDOM: [(&str, &str, &str); 5] = [
    ("shaft.x", "m", "axial displacement"),
    ("shaft.y", "m", "radial displacement along y"),
    ("shaft.z", "m", "radial displacement along z"),
    ("shaft.theta_y", "rad", "tilt about y"),
    ("shaft.theta_z", "rad", "tilt about z"),
];

/// Model Exchange's continuous states in their FMI order (the order of their derivatives in the
/// variable table: shaft.speed (the angle's) comes first, then the velocities, then the
/// accelerations) as indices into the model's state [q, q̇, α].
const FMI_STATE_ORDER: [usize; STATE_LEN] = [ANGLE, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9];

/// Labels of `drive.source`, by value.
const SOURCE_LABELS: [&str; 2] = ["input", "trapezoid"];

/// The shutter's interface: the input, the outputs, the parameter table, the speed source and the
/// calculated parameters, in that value-reference order.
static INTERFACE: Interface<Role> = Interface::new(definition);

fn definition() -> Definition<Role> {
    let defaults = Parameters::default();
    let input_vr = 0;
    let mut rows = vec![Row::input(
        Role::Input,
        "omega",
        "nominal shaft speed ω_nom (used when drive.source = 0): from the instant it is set, linear with the slope omega_dot (or the one fmi2SetRealInputDerivatives sets), until set again",
        real("rad/s", None, Some(-MAX_SPEED_RAD_S), Some(MAX_SPEED_RAD_S), Some(0.0)),
    )];
    for (i, c) in CHANNELS.iter().enumerate() {
        // ω = ω_nom (1 + ripple): the speed output follows the input at once; the plate loads follow
        // the state (Mx follows the input's derivative, not its value).
        let depends_on = if c.name == "shaft.speed" { vec![input_vr] } else { vec![] };
        let row = Row::output(Role::Output(i), c.name, c.description, real(c.unit, None, None, None, None), depends_on);
        rows.push(if c.name == "shaft.speed" { row.derivative_of("shaft.angle") } else { row });
    }
    for spec in PARAMETER_TABLE {
        let start = (spec.get)(&defaults);
        rows.push(match spec.kind {
            ValueKind::Real => Row::parameter(
                Role::Parameter(spec),
                spec.name,
                spec.description,
                real(
                    spec.unit,
                    (spec.unit == "rad" && spec.name.ends_with("angle")).then_some("deg"),
                    bound(spec.min),
                    bound(spec.max),
                    Some(start),
                ),
            ),
            ValueKind::Integer => Row::parameter(
                Role::Parameter(spec),
                spec.name,
                spec.description,
                VariableType::Integer {
                    min: bound(spec.min).map(|v| v as i32),
                    max: bound(spec.max).map(|v| v as i32),
                    start: Some(start as i32),
                    labels: vec![],
                },
            ),
            ValueKind::Choice(labels) => {
                let options: Vec<String> = labels.iter().enumerate().map(|(i, l)| format!("{i} = {l}")).collect();
                Row::choice(
                    Role::Parameter(spec),
                    spec.name,
                    format!("{} ({})", spec.description, options.join(", ")),
                    labels,
                    start as i32,
                )
            }
        });
    }
    rows.push(Row::choice(
        Role::DriveSource,
        "drive.source",
        "source of ω_nom: 0 = the input omega, 1 = the built-in trapezoid stroke (drive.* parameters)",
        &SOURCE_LABELS,
        DEFAULT_SOURCE,
    ));
    let derived = [
        (Calculated::HertzConstant, "derived.hertz_constant", "N/m1.5", "ball Hertz constant K_b in use"),
        (Calculated::PreloadBallLoad, "derived.preload_ball_load", "N", "ball load Q₀ at the preload"),
        (Calculated::PreloadDeflection, "derived.preload_deflection", "m", "ball deflection δ₀ at the preload"),
        (Calculated::BallStiffness, "derived.ball_stiffness", "N/m", "linearised ball stiffness k_b at the preload"),
        (Calculated::CageRatio, "derived.cage_ratio", "1", "cage speed over shaft speed κ_c"),
        (Calculated::RotorMass, "derived.rotor_mass", "kg", "rotor mass m = m_s + m_p, composed from shaft.* and blade.*"),
        (Calculated::FirstMomentX, "derived.first_moment_x", "kg.m", "axial first moment S_x = m_s x_s + m_p d about O"),
        (Calculated::FirstMomentRadial, "derived.first_moment_radial", "kg.m", "radial first moment m_p r about the axis, along the blade"),
        (
            Calculated::InertiaRadial,
            "derived.inertia_radial",
            "kg.m2",
            "tilt inertia I₁ about the blade's radial direction, about O, composed",
        ),
        (
            Calculated::InertiaNormal,
            "derived.inertia_normal",
            "kg.m2",
            "tilt inertia I₂ about the blade's normal direction, about O, composed",
        ),
        (Calculated::InertiaPolar, "derived.inertia_polar", "kg.m2", "polar inertia I_p about the shaft axis, composed"),
    ];
    for (d, name, unit, description) in derived {
        rows.push(Row::calculated(Role::Calculated(d), name, description, real(unit, None, None, None, None)));
    }
    for k in 0..5 {
        rows.push(Row::calculated(
            Role::Calculated(Calculated::NaturalFrequency(k)),
            format!("derived.natural_frequency[{}]", k + 1),
            format!("undamped natural frequency of linearised mode {} (ascending)", k + 1),
            real("Hz", None, None, None, None),
        ));
    }
    // Last, so that adding them kept every other value reference.
    for (i, c) in CHANNELS.iter().take(PLATE_CHANNELS).enumerate() {
        rows.push(Row::output(
            Role::StepMean(i),
            format!("{}_mean", c.name),
            format!(
                "{} averaged over the last communication step: its integral over the step (by the solver, along its own \
                 steps) divided by the step; {} itself before the first step. A master that steps this FMU first \
                 (Gauss–Seidel) and holds it over the same step passes on the step's impulse exactly",
                c.name, c.name
            ),
            real(c.unit, None, None, None, None),
            vec![],
        ));
    }
    // Model Exchange's drive input and the states beside the outputs, after the rest for the same
    // reason.
    let omega_dot_vr = rows.len() as u32;
    rows.push(Row::input(
        Role::InputRate,
        "omega_dot",
        "nominal shaft acceleration ω̇_nom (used when drive.source = 0): the slope of omega's line from the instant \
         they are set, until set again; 0 holds omega. Connect the derivative of the speed connected to omega: Mx and \
         the imbalance's tangential load follow it, and in Model Exchange it is the only source of ω̇. A slope set by \
         fmi2SetRealInputDerivatives after omega takes its place",
        real("rad/s2", None, None, None, Some(0.0)),
    ));
    // Mx is the drive's reaction −I_p ω̇, and with ripple ω̇ has a part proportional to ω_nom.
    let mx = rows.iter().position(|r| r.variable.name == "Mx").expect("the plate's Mx is an output");
    rows[mx].variable.output_dependencies = vec![input_vr, omega_dot_vr];
    // The velocities are states with names of their own (shaft.velocity.x …), so that no name
    // needs FMI's der(name,2), whose comma breaks the CSV headers importers write (OMSimulator's).
    let velocity = |state: &str| state.replacen("shaft.", "shaft.velocity.", 1);
    for (i, (state, unit, direction)) in DEGREES_OF_FREEDOM.iter().enumerate() {
        rows.push(
            Row::state(
                Role::Velocity(i),
                velocity(state),
                format!("rate of change of the shaft's {direction} at O (a continuous state)"),
                real(&format!("{unit}/s"), None, None, None, None),
            )
            .derivative_of(*state),
        );
    }
    for (i, (state, unit, direction)) in DEGREES_OF_FREEDOM.iter().enumerate() {
        rows.push(
            Row::state(
                Role::Acceleration(i),
                format!("der({})", velocity(state)),
                format!("second time derivative of the shaft's {direction} at O"),
                real(&format!("{unit}/s2"), None, None, None, None),
            )
            .derivative_of(velocity(state)),
        );
    }
    let d = defaults.drive;
    Definition {
        identifier: MODEL_IDENTIFIER,
        description: "Micro-vibration of the CSST survey-camera shutter: a rigid 5-DOF shaft on a preloaded pair of \
             angular-contact ball bearings with Hertzian contacts, blade and cage imbalance; outputs the \
             loads a force plate under the housing reads"
            .into(),
        rows,
        // The stroke and 0.3 s of ring-down.
        stop_time_s: d.start_time + d.accel_time + d.hold_time + d.decel_time + 0.3,
        directional_derivatives: true,
    }
}

model_entry_points!(INTERFACE, |context: &InstantiateContext| ShutterSlave::new(context.model_exchange));

/// The instance's state: what fmi2GetFMUstate keeps in memory, and as JSON what a serialized FMU
/// state carries for the model.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct SavedState {
    parameters: Parameters,
    source: i32,
    omega: f64,
    omega_slope: f64,
    start_time: f64,
    /// Start of the input's speed line in use (drive.source = 0), so outputs read right after a
    /// restore are the same. The line itself is (omega, omega_slope); only its start is needed, and
    /// the profile is not stored as such because its open end (t = ∞) has no JSON form.
    line_start: Option<f64>,
    simulation: Option<SimulationSnapshot>,
    /// The mean plate loads over the last communication step (`None` before the first).
    #[serde(default)]
    step_means: Option<[f64; PLATE_CHANNELS]>,
    #[serde(default)]
    omega_dot: f64,
    /// Model Exchange: the host's time and state once initialisation ended.
    #[serde(default)]
    exchange: Option<ExchangeSnapshot>,
}

/// One instance of the shutter FMU.
pub struct ShutterSlave {
    parameters: Parameters,
    source: i32,
    omega: f64,
    omega_slope: f64,
    /// The input omega_dot as set (see [`Role::InputRate`]).
    omega_dot: f64,
    /// Instantiated for Model Exchange: the importer's solver integrates [`Self::exchange`].
    model_exchange: bool,
    /// Model Exchange: the model the host integrates. Before initialisation ends it is the start
    /// state's, rebuilt when the setup changes; from then on it is the run's ([`Self::exchange_running`]).
    exchange: Option<ExchangeModel>,
    exchange_running: bool,
    /// The analytic Jacobian at the host model's time, state and inputs, in the model's order:
    /// computed at the first directional derivative asked there, since importers ask for it one
    /// column a call.
    jacobian: Option<Box<[[f64; STATE_LEN]; STATE_LEN]>>,
    start_time: f64,
    /// Built at fmi2ExitInitializationMode.
    simulation: Option<Simulation>,
    /// The input changed since its line last went into the simulation. A master sets the value and
    /// its derivative in two calls before each step: the line (from now on) is built once, when the
    /// step or a read of the outputs needs it.
    line_pending: bool,
    /// The start state, built on demand for outputs read during initialisation.
    preview: Option<Simulation>,
    /// Right-hand-side evaluations of the simulations this instance has dropped ([`Slave::work`]
    /// adds the running one's): counted where a simulation goes, not at every step.
    evaluations_of_earlier_runs: u64,
    /// The outputs at the current communication point, computed at their first read after a step,
    /// an input, a parameter or a restored state changed them; reading them again is a copy.
    outputs: Option<[f64; CHANNEL_COUNT]>,
    /// The mean plate loads over the last communication step; before the first (or after an empty
    /// one) there is none, and the mean outputs read the loads themselves, the limit of a mean over a
    /// step that shrinks to nothing.
    step_means: Option<[f64; PLATE_CHANNELS]>,
    /// The tolerance of fmi2SetupExperiment (fmi3EnterInitializationMode), when one was given.
    experiment_tolerance: Option<f64>,
    /// Whether the importer set omega or its derivative since instantiation or reset.
    input_set: bool,
    /// The calculated parameters of the last parameter set they were read for.
    derived: Option<Box<DerivedValues>>,
    /// What was already warned of, and the warnings not yet handed to the layer.
    warnings: Warnings,
}

/// The warnings of an instance (docs/warnings.md): each rule warns once per instance, and a reset
/// re-arms it, since a reset starts a new run from the start values, where the same mistake
/// deserves the same warning. Restoring an FMU state does not: a master that rolls back has already
/// been told. None of this is part of the FMU state.
#[derive(Debug, Default)]
struct Warnings {
    ignored_input: bool,
    input_never_set: bool,
    pending: std::collections::VecDeque<String>,
}

impl ShutterSlave {
    fn new(model_exchange: bool) -> Self {
        Self {
            parameters: Parameters::default(),
            source: DEFAULT_SOURCE,
            omega: 0.0,
            omega_slope: 0.0,
            omega_dot: 0.0,
            model_exchange,
            exchange: None,
            exchange_running: false,
            jacobian: None,
            start_time: 0.0,
            simulation: None,
            line_pending: false,
            preview: None,
            evaluations_of_earlier_runs: 0,
            outputs: None,
            step_means: None,
            experiment_tolerance: None,
            input_set: false,
            derived: None,
            warnings: Warnings::default(),
        }
    }

    /// At fmi2ExitInitializationMode, where the parameters and the speed source are final: the
    /// parameters set to a value the run does not read, and a tolerance of the experiment that the
    /// solver does not take.
    fn check_setup(&mut self) {
        let source = if self.source == SOURCE_INPUT { NominalSource::External } else { NominalSource::Trapezoid };
        for (name, value, why) in unread_parameters(&self.parameters, source) {
            let because = match why {
                Unread::NotTheStroke => {
                    "drive.source = 0 (the input omega drives the shaft) and only the built-in stroke (drive.source = 1) reads it"
                        .to_string()
                }
                Unread::NoRipple => "drive.ripple_amplitude = 0: there is no ripple to shape".to_string(),
                Unread::FixedStep => format!(
                    "solver.method = rk4 steps by solver.max_step = {} s and reads no tolerance (adaptive or rosenbrock do)",
                    self.parameters.solver.max_step
                ),
            };
            self.warnings.pending.push_back(format!("{name} = {value} is not used: {because}"));
        }
        if let Some(tolerance) = self.experiment_tolerance.filter(|t| *t != self.parameters.solver.tolerance) {
            self.warnings.pending.push_back(format!(
                "the experiment's tolerance {tolerance:e} is not used: the solver's relative tolerance is the parameter \
                 solver.tolerance = {:e}; set that instead",
                self.parameters.solver.tolerance
            ));
        }
    }

    /// Where the input is used, at fmi2ExitInitializationMode and before each step: judged on the
    /// values in place then, so that the order in which an importer applies its start values does
    /// not matter (fmpy sets them in no fixed order). The input counts as set when it differs from
    /// its start (0 rad/s, slope 0): a master that writes an unconnected input's start value has not
    /// wired anything.
    #[inline]
    fn check_input(&mut self, stepping: bool) {
        let away_from_start = self.omega != 0.0 || self.omega_slope != 0.0;
        let ignored = self.source != SOURCE_INPUT && away_from_start && !self.warnings.ignored_input;
        // Only once stepping: a master sets its inputs after initialisation, before the first step.
        let never_set = stepping && self.source == SOURCE_INPUT && !(self.input_set || away_from_start) && !self.warnings.input_never_set;
        if ignored || never_set {
            self.warn_of_input(ignored, never_set);
        }
    }

    /// Out of line: the check runs before every step, a warning at most twice per instance.
    #[cold]
    #[inline(never)]
    fn warn_of_input(&mut self, ignored: bool, never_set: bool) {
        if ignored {
            self.warnings.ignored_input = true;
            let what = if self.omega != 0.0 {
                format!("the input omega = {} rad/s", self.omega)
            } else {
                format!("the derivative of the input omega ({} rad/s²)", self.omega_slope)
            };
            self.warnings.pending.push_back(format!(
                "{what} is ignored: drive.source = 1, the built-in trapezoid stroke of the drive.* parameters drives the \
                 shaft and does not read the input; to drive the shaft from omega, set drive.source = 0"
            ));
        }
        if never_set {
            self.warnings.input_never_set = true;
            self.warnings.pending.push_back(
                "drive.source = 0 (the input omega drives the shaft), but omega has never been set: the shaft stays at \
                 omega's start value, 0 rad/s; connect omega, or set drive.source = 1 for the built-in stroke"
                    .to_string(),
            );
        }
    }

    fn role(vr: u32) -> Result<Role, String> {
        INTERFACE.table().role(vr).copied().ok_or_else(|| format!("unknown value reference {vr}"))
    }

    fn profile(&self, from: f64) -> SpeedProfile {
        if self.source == SOURCE_TRAPEZOID {
            SpeedProfile::trapezoid(&self.parameters.drive)
        } else {
            SpeedProfile::External {
                segment: Segment { start_s: from, end_s: f64::INFINITY, speed_rad_s: self.omega, slope_rad_s2: self.omega_slope },
            }
        }
    }

    fn build(&self) -> Result<Simulation, String> {
        let mut sim = Simulation::new(&self.parameters, self.profile(self.start_time)).map_err(|e| e.to_string())?;
        let start_state = *sim.state();
        sim.set_state(self.start_time, start_state);
        Ok(sim)
    }

    /// The outputs now: of the running simulation, or of the start state during initialisation.
    #[inline]
    fn outputs(&mut self) -> Result<&[f64; CHANNEL_COUNT], String> {
        match self.outputs {
            Some(ref outputs) => Ok(outputs),
            None => self.compute_outputs(),
        }
    }

    /// Out of line: the first read after every step comes here, a cached read should not.
    #[inline(never)]
    fn compute_outputs(&mut self) -> Result<&[f64; CHANNEL_COUNT], String> {
        if self.model_exchange {
            let outputs = self.host_model()?.outputs().to_array();
            return Ok(self.outputs.insert(outputs));
        }
        self.apply_line();
        if self.simulation.is_none() && self.preview.is_none() {
            self.build_preview()?;
        }
        let sim = self.simulation.as_ref().or(self.preview.as_ref()).expect("one of them was just built");
        Ok(self.outputs.insert(sim.outputs().to_array()))
    }

    /// Out of line and cold: building the start state needs kilobytes of stack, which the read after
    /// a step should not set up.
    #[inline(never)]
    #[cold]
    fn build_preview(&mut self) -> Result<(), String> {
        self.preview = Some(self.build()?);
        Ok(())
    }

    /// The parameters, speed source or start time changed: the start state is no longer the one
    /// built, and the outputs follow.
    fn setup_changed(&mut self) {
        self.preview = None;
        self.outputs = None;
        self.jacobian = None;
        if !self.exchange_running {
            self.exchange = None;
        }
    }

    /// Model Exchange's model: the run's, or before initialisation ends the start state's.
    fn host_model(&mut self) -> Result<&mut ExchangeModel, String> {
        if self.exchange.is_none() {
            self.exchange = Some(self.build_exchange()?);
        }
        Ok(self.exchange.as_mut().expect("just built"))
    }

    /// An exchange model at the start time and state, on the drive's line there.
    #[cold]
    fn build_exchange(&self) -> Result<ExchangeModel, String> {
        let mut model = new_exchange_model(&self.parameters, self.source, self.omega, self.omega_dot)?;
        model.set_time(self.start_time);
        model.update_discrete_states();
        Ok(model)
    }

    /// The model's state [q, q̇, α] now: the host's, the simulation's or the start state.
    fn current_state(&mut self) -> Result<State, String> {
        if self.model_exchange {
            return Ok(*self.host_model()?.state());
        }
        self.apply_line();
        if self.simulation.is_none() && self.preview.is_none() {
            self.build_preview()?;
        }
        let sim = self.simulation.as_ref().or(self.preview.as_ref()).expect("one of them is there");
        Ok(*sim.state())
    }

    /// The state's derivative now.
    fn current_derivatives(&mut self) -> Result<State, String> {
        if self.model_exchange {
            return Ok(self.host_model()?.derivatives());
        }
        self.current_state()?;
        let sim = self.simulation.as_ref().or(self.preview.as_ref()).expect("current_state built one");
        let mut dydt = [0.0; STATE_LEN];
        sim.model().derivative(sim.time_s(), sim.state(), &mut dydt);
        Ok(dydt)
    }

    fn step_mean(&mut self, i: usize) -> Result<f64, String> {
        match self.step_means {
            Some(means) => Ok(means[i]),
            None => Ok(self.outputs()?[i]),
        }
    }

    fn derived(&mut self, d: Calculated) -> Result<f64, String> {
        let values = match self.derived.take() {
            // Kept values were computed from these parameters once they validated.
            Some(values) if values.parameters == self.parameters => values,
            _ => {
                self.parameters.validate().map_err(|e| e.to_string())?;
                Box::new(DerivedValues {
                    parameters: self.parameters.clone(),
                    bearing: BallSet::new(&self.parameters.bearing).properties().clone(),
                    rotor: self.parameters.rotor(),
                    natural_frequencies_hz: modes::analyse(&self.parameters, self.parameters.initial.angle, 0.0)
                        .map(|a| a.modes.iter().map(|m| m.frequency_hz).collect())
                        .map_err(|e| e.to_string()),
                })
            }
        };
        let (b, r) = (&values.bearing, &values.rotor);
        let value = match d {
            Calculated::HertzConstant => Ok(b.hertz.ball),
            Calculated::PreloadBallLoad => Ok(b.ball_preload_n),
            Calculated::PreloadDeflection => Ok(b.preload_deflection_m),
            Calculated::BallStiffness => Ok(b.ball_stiffness_n_per_m),
            Calculated::CageRatio => Ok(b.cage_ratio),
            Calculated::RotorMass => Ok(r.mass_kg),
            Calculated::FirstMomentX => Ok(r.first_moment_x_kg_m),
            Calculated::FirstMomentRadial => Ok(r.first_moment_radial_kg_m),
            Calculated::InertiaRadial => Ok(r.inertia_radial),
            Calculated::InertiaNormal => Ok(r.inertia_normal),
            Calculated::InertiaPolar => Ok(r.inertia_polar),
            Calculated::NaturalFrequency(k) => values.natural_frequencies_hz.as_ref().map(|f| f[k]).map_err(Clone::clone),
        };
        self.derived = Some(values);
        value
    }

    #[inline]
    fn set_input(&mut self, value: f64) -> Result<(), String> {
        if value.abs() > MAX_SPEED_RAD_S {
            return Err(format!("omega = {value} rad/s is out of range: allowed -{MAX_SPEED_RAD_S} ≤ value ≤ {MAX_SPEED_RAD_S}"));
        }
        // A new value without a new derivative goes on at the slope omega_dot (0 unless connected:
        // held over the step).
        self.omega = value;
        self.omega_slope = self.omega_dot;
        self.input_set = true;
        self.input_changed();
        Ok(())
    }

    fn set_input_rate(&mut self, value: f64) -> Result<(), String> {
        self.omega_dot = value;
        self.omega_slope = value;
        self.input_set = true;
        self.input_changed();
        Ok(())
    }

    /// A new input line applies from now on: outputs read before the next step (shaft.speed depends
    /// on omega in the ModelStructure, Mx on its derivative) follow it at once ([`Self::apply_line`]).
    fn input_changed(&mut self) {
        self.setup_changed();
        self.line_pending = self.source == SOURCE_INPUT && self.simulation.is_some();
        if self.source == SOURCE_INPUT {
            if let Some(exchange) = self.exchange.as_mut() {
                exchange.set_drive_input(self.omega, self.omega_dot).expect("an input drive takes inputs");
            }
        }
    }

    /// Puts a pending input line into the simulation, starting now.
    #[inline]
    fn apply_line(&mut self) {
        if !std::mem::take(&mut self.line_pending) {
            return;
        }
        let Some(now) = self.simulation.as_ref().map(Simulation::time_s) else { return };
        let line = self.profile(now);
        if let Some(sim) = self.simulation.as_mut() {
            sim.set_profile(line);
        }
    }

    fn set_parameter(&mut self, spec: &ParameterSpec, value: f64) -> Result<(), String> {
        self.parameters.set(spec.name, value).map_err(|e| e.to_string())?;
        self.setup_changed();
        Ok(())
    }
}

impl Slave for ShutterSlave {
    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        match Self::role(vr)? {
            Role::Input => Ok(self.omega),
            Role::Output(i) => Ok(self.outputs()?[i]),
            Role::Parameter(spec) => Ok((spec.get)(&self.parameters)),
            Role::Calculated(d) => self.derived(d),
            Role::StepMean(i) => self.step_mean(i),
            Role::InputRate => Ok(self.omega_dot),
            Role::Velocity(i) => Ok(self.current_state()?[5 + i]),
            Role::Acceleration(i) => Ok(self.current_derivatives()?[5 + i]),
            Role::DriveSource => Err("drive.source is an Integer".into()),
        }
    }

    /// Outputs are computed at the first read after a step and copied from the cache after it: the
    /// read a master makes after every step goes through no per-value dispatch.
    fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), (usize, String)> {
        let table = INTERFACE.table();
        for (k, (vr, out)) in vrs.iter().zip(values.iter_mut()).enumerate() {
            *out = match (table.role(*vr), &self.step_means) {
                (Some(Role::Output(i)), _) => match &self.outputs {
                    Some(outputs) => outputs[*i],
                    None => self.compute_outputs().map_err(|m| (k, m))?[*i],
                },
                (Some(Role::StepMean(i)), Some(means)) => means[*i],
                _ => self.get_real(*vr).map_err(|m| (k, m))?,
            };
        }
        Ok(())
    }

    /// The input, set at every communication point, takes the short way; the rest the per-value one.
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), (usize, String)> {
        let table = INTERFACE.table();
        for (k, (vr, value)) in vrs.iter().zip(values).enumerate() {
            match table.role(*vr) {
                Some(Role::Input) => self.set_input(*value),
                _ => self.set_real(*vr, *value),
            }
            .map_err(|m| (k, m))?;
        }
        Ok(())
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        match Self::role(vr)? {
            Role::Input => self.set_input(value),
            Role::InputRate => self.set_input_rate(value),
            Role::Parameter(spec) => self.set_parameter(spec, value),
            _ => Err(format!("value reference {vr} cannot be set")),
        }
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        match Self::role(vr)? {
            Role::Parameter(spec) => Ok((spec.get)(&self.parameters) as i32),
            Role::DriveSource => Ok(self.source),
            _ => Err(format!("value reference {vr} is not an Integer")),
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), String> {
        match Self::role(vr)? {
            Role::Parameter(spec) => self.set_parameter(spec, value as f64),
            Role::DriveSource => {
                check_choice("drive.source", value, &SOURCE_LABELS)?;
                self.source = value;
                self.setup_changed();
                Ok(())
            }
            _ => Err(format!("value reference {vr} is not an Integer")),
        }
    }

    fn set_real_input_derivative(&mut self, vr: u32, order: i32, value: f64) -> Result<(), String> {
        match (Self::role(vr)?, order) {
            (Role::Input, 1) => {
                self.omega_slope = value;
                self.input_set = true;
                self.input_changed();
                Ok(())
            }
            (Role::Input, _) => Err(format!("derivative order {order} of omega: only order 1 is used (ω_nom linear over a step)")),
            _ => Err(format!("value reference {vr} is not an input")),
        }
    }

    fn setup_experiment(&mut self, start_time: f64, _stop: Option<f64>, tolerance: Option<f64>) -> Result<(), String> {
        self.start_time = start_time;
        self.experiment_tolerance = tolerance;
        self.setup_changed();
        Ok(())
    }

    fn exit_initialization_mode(&mut self) -> Result<(), String> {
        self.parameters.validate().map_err(|e| e.to_string())?;
        if self.model_exchange {
            self.exchange = Some(self.build_exchange()?);
            self.exchange_running = true;
        } else {
            let built = self.build()?;
            self.retire_simulation();
            self.simulation = Some(built);
        }
        self.line_pending = false;
        self.step_means = None;
        self.setup_changed();
        self.check_setup();
        self.check_input(false);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure> {
        check_step_budget(h, self.parameters.solver.max_step).map_err(StepFailure::Error)?;
        self.check_input(true);
        self.apply_line();
        let sim = self.simulation.as_mut().ok_or_else(|| StepFailure::Error("not initialised".into()))?;
        // The layer's time and the model's agree unless an FMU state from outside said otherwise;
        // integrating the gap would be unbounded work for a step of any size.
        if !times_agree(sim.time_s(), t) {
            return Err(StepFailure::Error(format!(
                "the model is at t = {} s but the communication point is {t} s: the FMU state restored last was inconsistent",
                sim.time_s()
            )));
        }
        // The speed source is already in the simulation: the stroke since the start, or the input
        // line since the instant it was last set (`input_changed`), which goes on over as many steps
        // as the importer makes without setting it again.
        let before = sim.snapshot();
        let outcome = sim.advance_to_with_impulse(t + h);
        self.outputs = None;
        match outcome {
            Ok(impulse) => {
                // A step of no length has no mean but the loads themselves.
                self.step_means = (h > 0.0).then(|| impulse.map(|j| j / h));
                Ok(())
            }
            Err(e) => {
                sim.restore(&before);
                Err(StepFailure::Discard(e.to_string()))
            }
        }
    }

    fn reset(&mut self) {
        *self = Self::new(self.model_exchange);
    }

    fn exchange(&mut self) -> Option<&mut dyn Exchange> {
        if self.model_exchange {
            Some(self)
        } else {
            None
        }
    }

    fn take_warning(&mut self) -> Option<String> {
        self.warnings.pending.pop_front()
    }

    fn work(&self) -> u64 {
        self.evaluations_of_earlier_runs + self.simulation.as_ref().map_or(0, |s| s.stats().evaluations)
    }

    fn save_state(&self) -> Vec<u8> {
        // serde_json writes the shortest round-trip form of every float and, with its
        // `float_roundtrip` feature, reads it back to the same bits: states restore bit-identically.
        serde_json::to_vec(&self.saved_state()).expect("the state serialises (every float in it is finite)")
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        let saved: SavedState = serde_json::from_slice(bytes).map_err(|e| format!("malformed model state: {e}"))?;
        check_saved_state(&saved)?;
        self.install(&saved)
    }

    fn snapshot(&self) -> Snapshot {
        Box::new(self.saved_state())
    }

    fn snapshot_into(&self, slot: &mut Snapshot) {
        match slot.downcast_mut::<SavedState>() {
            Some(saved) => *saved = self.saved_state(),
            None => *slot = self.snapshot(),
        }
    }

    fn restore_snapshot(&mut self, snapshot: &(dyn Any + Send)) -> Result<(), String> {
        // Taken from this instance: nothing to check.
        self.install(snapshot.downcast_ref::<SavedState>().ok_or("not a snapshot of the shutter model")?)
    }

    fn snapshot_bytes(&self, snapshot: &(dyn Any + Send)) -> Result<Vec<u8>, String> {
        let saved = snapshot.downcast_ref::<SavedState>().ok_or("not a snapshot of the shutter model")?;
        Ok(serde_json::to_vec(saved).expect("the state serialises (every float in it is finite)"))
    }
}

/// Model Exchange: the importer's solver holds the state in [`FMI_STATE_ORDER`].
impl Exchange for ShutterSlave {
    fn continuous_state_count(&self) -> usize {
        STATE_LEN
    }

    fn set_time(&mut self, time_s: f64) -> Result<(), String> {
        self.host_model()?.set_time(time_s);
        self.outputs = None;
        self.jacobian = None;
        Ok(())
    }

    fn set_continuous_states(&mut self, states: &[f64]) -> Result<(), String> {
        let mut state = [0.0; STATE_LEN];
        for (value, &i) in states.iter().zip(&FMI_STATE_ORDER) {
            state[i] = *value;
        }
        self.host_model()?.set_state(&state)?;
        self.outputs = None;
        self.jacobian = None;
        Ok(())
    }

    fn get_continuous_states(&mut self, states: &mut [f64]) -> Result<(), String> {
        in_fmi_order(self.host_model()?.state(), states);
        Ok(())
    }

    fn get_derivatives(&mut self, derivatives: &mut [f64]) -> Result<(), String> {
        in_fmi_order(&self.host_model()?.derivatives(), derivatives);
        Ok(())
    }

    fn get_nominals(&mut self, nominals: &mut [f64]) -> Result<(), String> {
        in_fmi_order(&self.host_model()?.nominals(), nominals);
        Ok(())
    }

    /// State derivatives with respect to states come from the model's analytic Jacobian (what an
    /// implicit solver asks for); outputs and inputs by central differences.
    fn directional_derivative(&mut self, unknowns: &[u32], knowns: &[u32], seed: &[f64], sensitivity: &mut [f64]) -> Result<(), String> {
        if !self.model_exchange {
            return Err("not provided in Co-Simulation".into());
        }
        // Checked without allocating: the common call is a solver's Jacobian column.
        let mut analytic = true;
        for vr in unknowns {
            analytic &= matches!(Self::unknown(*vr)?, Unknown::Derivative(_));
        }
        for vr in knowns {
            analytic &= matches!(Self::known(*vr)?, Known::State(_));
        }
        if analytic {
            if self.jacobian.is_none() {
                self.jacobian = Some(Box::new(self.host_model()?.jacobian()));
            }
            let jacobian = self.jacobian.as_deref().expect("just computed");
            let table = sensitivities();
            for (out, u) in sensitivity.iter_mut().zip(unknowns) {
                let Some(Unknown::Derivative(row)) = table.unknown[*u as usize] else { unreachable!("checked above") };
                *out = knowns
                    .iter()
                    .zip(seed)
                    .map(|(k, s)| {
                        let Some(Known::State(col)) = table.known[*k as usize] else { unreachable!("checked above") };
                        jacobian[FMI_STATE_ORDER[row]][FMI_STATE_ORDER[col]] * s
                    })
                    .sum();
            }
        } else {
            let unknowns = unknowns.iter().map(|vr| Self::unknown(*vr)).collect::<Result<Vec<_>, _>>()?;
            let knowns = knowns.iter().map(|vr| Self::known(*vr)).collect::<Result<Vec<_>, _>>()?;
            sensitivity.copy_from_slice(&self.differenced_directional_derivative(&unknowns, &knowns, seed)?);
        }
        self.outputs = None;
        Ok(())
    }

    fn update_discrete_states(&mut self) -> Result<EventUpdate, String> {
        let model = self.host_model()?;
        model.update_discrete_states();
        let next_time_event_s = model.next_time_event_s();
        self.outputs = None;
        self.jacobian = None;
        Ok(EventUpdate { next_time_event_s, ..EventUpdate::default() })
    }
}

/// What a directional derivative differentiates, by value reference.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Unknown {
    /// The derivative of FMI state i.
    Derivative(usize),
    /// Output channel i (a plate load's step mean reads the load itself in Model Exchange).
    Output(usize),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Known {
    /// FMI state i.
    State(usize),
    Omega,
    OmegaDot,
}

/// What each value reference is to a directional derivative, found once: an importer asks for a
/// Jacobian one column a call, and each call names every unknown.
struct Sensitivities {
    unknown: Vec<Option<Unknown>>,
    known: Vec<Option<Known>>,
}

fn sensitivities() -> &'static Sensitivities {
    static TABLE: OnceLock<Sensitivities> = OnceLock::new();
    TABLE.get_or_init(|| {
        let info = model_info();
        let states = info.continuous_states();
        let unknown = info
            .variables
            .iter()
            .map(|v| match (v.derivative_of.and_then(|s| states.iter().position(|x| *x == s)), INTERFACE.table().role(v.value_reference)) {
                (Some(i), _) => Some(Unknown::Derivative(i)),
                (None, Some(Role::Output(i) | Role::StepMean(i))) => Some(Unknown::Output(*i)),
                _ => None,
            })
            .collect();
        let known = info
            .variables
            .iter()
            .map(|v| match (states.iter().position(|x| *x == v.value_reference), INTERFACE.table().role(v.value_reference)) {
                (Some(i), _) => Some(Known::State(i)),
                (None, Some(Role::Input)) => Some(Known::Omega),
                (None, Some(Role::InputRate)) => Some(Known::OmegaDot),
                _ => None,
            })
            .collect();
        Sensitivities { unknown, known }
    })
}

impl ShutterSlave {
    fn unknown(vr: u32) -> Result<Unknown, String> {
        sensitivities().unknown.get(vr as usize).copied().flatten().ok_or_else(|| {
            let name = model_info().variables.get(vr as usize).map_or("?", |v| v.name.as_str());
            format!("'{name}' (value reference {vr}) has no directional derivative")
        })
    }

    fn known(vr: u32) -> Result<Known, String> {
        sensitivities()
            .known
            .get(vr as usize)
            .copied()
            .flatten()
            .ok_or_else(|| format!("value reference {vr} is neither a state nor an input"))
    }

    /// The unknowns' values at the host model's time, state and inputs.
    fn unknown_values(&mut self, unknowns: &[Unknown]) -> Result<Vec<f64>, String> {
        let model = self.host_model()?;
        let (derivatives, outputs) = (model.derivatives(), model.outputs().to_array());
        Ok(unknowns
            .iter()
            .map(|u| match *u {
                Unknown::Derivative(i) => derivatives[FMI_STATE_ORDER[i]],
                Unknown::Output(i) => outputs[i],
            })
            .collect())
    }

    /// Puts the host model at `step` along `seed` from the state `from` and the inputs as set.
    fn displace(&mut self, knowns: &[Known], seed: &[f64], from: &State, step: f64) -> Result<(), String> {
        let model = self.exchange.as_mut().expect("the host model is built");
        let mut state = *from;
        let (mut omega, mut omega_dot) = (self.omega, self.omega_dot);
        for (k, s) in knowns.iter().zip(seed) {
            match *k {
                Known::State(i) => state[FMI_STATE_ORDER[i]] += step * s,
                Known::Omega => omega += step * s,
                Known::OmegaDot => omega_dot += step * s,
            }
        }
        model.set_state(&state)?;
        if self.source == SOURCE_INPUT {
            model.set_drive_input(omega, omega_dot)?;
        }
        Ok(())
    }

    /// The directional derivative by central differences along the seed, for what the analytic
    /// Jacobian does not cover (outputs, inputs): a step of 1e-6 of each known's nominal size.
    fn differenced_directional_derivative(&mut self, unknowns: &[Unknown], knowns: &[Known], seed: &[f64]) -> Result<Vec<f64>, String> {
        let nominals = self.host_model()?.nominals();
        let size = |k: &Known| match *k {
            Known::State(i) => nominals[FMI_STATE_ORDER[i]],
            Known::Omega => MAX_SPEED_RAD_S,
            Known::OmegaDot => MAX_SPEED_RAD_S / 0.01,
        };
        let reach = knowns.iter().zip(seed).map(|(k, s)| (s / size(k)).abs()).fold(0.0, f64::max);
        if reach == 0.0 {
            return Ok(vec![0.0; unknowns.len()]);
        }
        let step = 1e-6 / reach;
        let snapshot = self.host_model()?.snapshot();
        self.displace(knowns, seed, &snapshot.state, step)?;
        let ahead = self.unknown_values(unknowns)?;
        self.displace(knowns, seed, &snapshot.state, -step)?;
        let behind = self.unknown_values(unknowns)?;
        // Back where the host left it, inputs and line included.
        let model = self.exchange.as_mut().expect("built");
        if self.source == SOURCE_INPUT {
            model.set_drive_input(self.omega, self.omega_dot)?;
        }
        model.restore(&snapshot)?;
        Ok(ahead.iter().zip(&behind).map(|(a, b)| (a - b) / (2.0 * step)).collect())
    }
}

/// An exchange model of these parameters on the drive `source` names: the built-in stroke, or the
/// inputs (ω, ω̇).
fn new_exchange_model(parameters: &Parameters, source: i32, omega: f64, omega_dot: f64) -> Result<ExchangeModel, String> {
    let drive = if source == SOURCE_TRAPEZOID {
        ExchangeDrive::Profile(SpeedProfile::trapezoid(&parameters.drive))
    } else {
        ExchangeDrive::Input { speed_rad_s: omega, accel_rad_s2: omega_dot }
    };
    ExchangeModel::new(parameters, drive).map_err(|e| e.to_string())
}

fn in_fmi_order(state: &State, out: &mut [f64]) {
    for (value, &i) in out.iter_mut().zip(&FMI_STATE_ORDER) {
        *value = state[i];
    }
}

/// What a state from outside must satisfy before it is installed: what fmi2Set* would accept.
fn check_saved_state(saved: &SavedState) -> Result<(), String> {
    // Before initialisation ends the importer may hold a set whose relations do not hold yet
    // (the ball diameter set before the pitch diameter): its state must restore all the same.
    match saved.simulation {
        Some(_) => saved.parameters.validate(),
        None => saved.parameters.check_ranges(),
    }
    .map_err(|e| e.to_string())?;
    if saved.source != SOURCE_INPUT && saved.source != SOURCE_TRAPEZOID {
        return Err(format!("drive.source = {} in the state: allowed 0 or 1", saved.source));
    }
    if !(saved.omega.is_finite() && saved.omega.abs() <= MAX_SPEED_RAD_S) {
        return Err(format!("omega = {} rad/s in the state: allowed |value| ≤ {MAX_SPEED_RAD_S}", saved.omega));
    }
    let times = [saved.omega_slope, saved.omega_dot, saved.start_time, saved.line_start.unwrap_or(0.0)];
    if times.iter().any(|v| !v.is_finite()) {
        return Err(format!("the input slopes and times in the state must be finite: {times:?}"));
    }
    if let Some(snapshot) = &saved.simulation {
        snapshot.validate()?;
    }
    if let Some(means) = saved.step_means.filter(|m| m.iter().any(|v| !v.is_finite())) {
        return Err(format!("the step means in the state must be finite: {means:?}"));
    }
    Ok(())
}

impl ShutterSlave {
    fn saved_state(&self) -> SavedState {
        SavedState {
            parameters: self.parameters.clone(),
            source: self.source,
            omega: self.omega,
            omega_slope: self.omega_slope,
            start_time: self.start_time,
            // A line not yet applied starts now, where it will be applied.
            line_start: self.simulation.as_ref().and_then(|s| match s.profile() {
                _ if self.line_pending => Some(s.time_s()),
                SpeedProfile::External { segment } => Some(segment.start_s),
                _ => None,
            }),
            simulation: self.simulation.as_ref().map(|s| s.snapshot()),
            step_means: self.step_means,
            omega_dot: self.omega_dot,
            exchange: self.exchange.as_ref().filter(|_| self.exchange_running).map(ExchangeModel::snapshot),
        }
    }

    /// The running simulation is about to be replaced: its work still counts.
    fn retire_simulation(&mut self) {
        if let Some(sim) = self.simulation.take() {
            self.evaluations_of_earlier_runs += sim.stats().evaluations;
        }
    }

    /// Puts a state in place. A running simulation built from the same parameters (a state of this
    /// run, the common case of a master that rolls back) is reused and only its speed line, time,
    /// state and step controller are set; otherwise one is built anew from the state's parameters.
    /// Nothing else of the setup enters the simulation: the speed source and start time come in
    /// through the line and the time set here.
    fn install(&mut self, saved: &SavedState) -> Result<(), String> {
        let reuse = self.simulation.is_some() && self.parameters == saved.parameters;
        let rebuilt = match &saved.simulation {
            Some(_) if !reuse => {
                Some(Simulation::new(&saved.parameters, SpeedProfile::trapezoid(&saved.parameters.drive)).map_err(|e| e.to_string())?)
            }
            _ => None,
        };
        if saved.simulation.is_some() && self.model_exchange {
            return Err("the state is of a Co-Simulation run; this instance was instantiated for Model Exchange".into());
        }
        let exchange = match &saved.exchange {
            Some(_) if !self.model_exchange => {
                return Err("the state is of a Model Exchange run; this instance was instantiated for Co-Simulation".into())
            }
            Some(snapshot) => {
                let mut model = new_exchange_model(&saved.parameters, saved.source, saved.omega, saved.omega_dot)?;
                model.restore(snapshot)?;
                Some(model)
            }
            None => None,
        };
        // Nothing fails from here on: a refused state has changed nothing.
        self.exchange_running = exchange.is_some();
        self.exchange = exchange;
        self.omega_dot = saved.omega_dot;
        self.parameters.clone_from(&saved.parameters);
        self.source = saved.source;
        self.omega = saved.omega;
        self.omega_slope = saved.omega_slope;
        self.start_time = saved.start_time;
        self.step_means = saved.step_means;
        // A simulation not reused below is dropped.
        if rebuilt.is_some() || saved.simulation.is_none() {
            self.retire_simulation();
        }
        let previous = self.simulation.take();
        self.simulation = saved.simulation.as_ref().map(|snapshot| {
            let mut sim = rebuilt.or(previous).expect("reused when not rebuilt");
            sim.set_profile(self.profile(saved.line_start.unwrap_or(snapshot.time_s)));
            sim.restore(snapshot);
            sim
        });
        self.line_pending = false;
        self.setup_changed();
        Ok(())
    }
}

/// The model's section of the FMU's documentation/index.html.
pub const ABOUT_HTML: &str = r#"<h2>Model</h2>
<p>A rigid shaft (5 degrees of freedom: axial x, radial y and z, tilts θy and θz about O, the point
midway between the bearings) on a preloaded duplex pair of angular-contact ball bearings. Each ball is a
Hertzian contact K<sub>b</sub>δ<sup>3/2</sup> plus damping along its contact normal, at an azimuth that
turns with the cage; balls lose contact when δ ≤ 0. The blade's static and dynamic imbalance (with the
tangential term during ramps), the bearing cages' imbalance and gravity load the shaft. The outputs are
the forces and moments a force plate under the housing reads at its reference point; SI units
throughout. The shaft speed comes from the input <code>omega</code> (<code>drive.source</code> = 0) or
the built-in trapezoid stroke (<code>drive.source</code> = 1, the default).</p>
<p>Reference: the 5-DOF nonlinear shutter model of "Micro-vibration Modeling and Verification of Shutter
Mechanism of Survey Space Telescope" (CSST), as fixed by the project's specification (docs/model.md in the source repository).</p>
"#;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_step_budget_allows_its_bound_and_refuses_beyond_it() {
        let max_step_s = 1e-4;
        let longest = MAX_SOLVER_STEPS_PER_CALL * max_step_s;
        assert_eq!(check_step_budget(longest, max_step_s), Ok(()));
        let message = check_step_budget(longest.next_up(), max_step_s).expect_err("a step past the budget ran");
        assert!(message.contains("solver.max_step = 0.0001 s") && message.contains("allowed ≤ 1e3 s"), "{message}");
    }

    #[test]
    fn times_agree_to_a_nanosecond_or_relatively_beyond_a_second() {
        // At the bound itself (exact in binary at t = 0) they agree, a hair beyond they do not.
        assert!(times_agree(1e-9, 0.0) && times_agree(-1e-9, 0.0));
        assert!(!times_agree(1e-9f64.next_up(), 0.0));
        // Beyond 1 s the tolerance grows with t: 1.5e-9 s apart at t = 2 s is the same instant,
        // 2.5e-9 s is not.
        assert!(times_agree(2.0 + 1.5e-9, 2.0) && !times_agree(2.0 + 2.5e-9, 2.0));
        assert!(times_agree(0.5 + 0.9e-9, 0.5) && !times_agree(0.5 + 1.1e-9, 0.5));
    }
}
