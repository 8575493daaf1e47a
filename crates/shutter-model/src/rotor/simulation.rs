//! A running simulation: the model, its speed profile, an integrator, and the current (t, state).
//! It advances exactly to any requested time, one profile segment at a time, which is what both the
//! command line and a co-simulation step need.

use crate::numerics::rosenbrock::{Rosenbrock, StiffSystem};
use crate::numerics::solver::{
    ControllerState, DormandPrince, NoQuadrature, Quadrature, Rk4, SampleClock, SolverError, SolverStats, FRESH_ERROR,
};
use crate::numerics::switching::{MethodSwitch, STRETCH_STEPS};
use crate::rotor::drive::SpeedProfile;
use crate::rotor::dynamics::{ModelError, ShutterModel, State, STATE_LEN};
use crate::rotor::outputs::{Outputs, PLATE_CHANNELS};
use crate::rotor::parameters::{Parameters, SolverMethod};

// One per simulation, matched once per advance: a box would only add an indirection.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Integrator {
    Rk4(Rk4<STATE_LEN>),
    Adaptive(DormandPrince<STATE_LEN>),
    Rosenbrock(StiffIntegrator),
    Automatic(Automatic),
}

type StiffIntegrator = Rosenbrock<STATE_LEN, <ShutterModel as StiffSystem<STATE_LEN>>::Jacobian>;

/// What the integrators run on: the model with its plate loads as quadratures (Q = 6), or the
/// model without them (Q = 0).
trait Integrable<const Q: usize>:
    StiffSystem<STATE_LEN, Jacobian = <ShutterModel as StiffSystem<STATE_LEN>>::Jacobian> + Quadrature<STATE_LEN, Q>
{
}

impl<const Q: usize, S> Integrable<Q> for S where
    S: StiffSystem<STATE_LEN, Jacobian = <ShutterModel as StiffSystem<STATE_LEN>>::Jacobian> + Quadrature<STATE_LEN, Q>
{
}

impl Integrator {
    fn advance<S: Integrable<Q>, const Q: usize>(
        &mut self,
        (model, sys): (&ShutterModel, &S),
        (t, y): (&mut f64, &mut State),
        t_end: f64,
        clock: Option<&mut SampleClock>,
        emit: &mut dyn FnMut(f64, &State),
        integral: &mut [f64; Q],
    ) -> Result<(), SolverError> {
        match self {
            Integrator::Rk4(s) => s.advance_integrating(sys, (t, y), t_end, clock, emit, integral),
            Integrator::Adaptive(s) => s.advance_integrating(sys, (t, y), t_end, clock, emit, integral),
            Integrator::Rosenbrock(s) => s.advance_integrating(sys, (t, y), t_end, clock, emit, integral),
            Integrator::Automatic(a) => a.advance((model, sys), (t, y), t_end, clock, emit, integral),
        }
    }
}

/// Dormand–Prince and RODAS4 under a [`MethodSwitch`]: explicit while the bearing modes ring, stiff
/// once the solution is smooth enough for steps the explicit method's stability limit forbids.
#[derive(Debug, Clone)]
struct Automatic {
    explicit: DormandPrince<STATE_LEN>,
    stiff: StiffIntegrator,
    switch: MethodSwitch,
}

impl Automatic {
    /// Advances to exactly `t_end` in stretches of the active method, the switch deciding between
    /// them, integrating the quadratures of `sys` (the model, or the model without them).
    fn advance<S: Integrable<Q>, const Q: usize>(
        &mut self,
        (model, sys): (&ShutterModel, &S),
        (t, y): (&mut f64, &mut State),
        t_end: f64,
        mut clock: Option<&mut SampleClock>,
        emit: &mut dyn FnMut(f64, &State),
        integral: &mut [f64; Q],
    ) -> Result<(), SolverError> {
        let line = |t: f64| {
            let (speed, slope) = model.segment().nominal(t);
            [speed, slope]
        };
        if self.switch.go_on(line(*t)) {
            self.resume_explicit();
        }
        let span_s = t_end - *t;
        loop {
            let from = *t;
            let steps_before = self.stats().steps;
            if self.switch.stiff {
                // Steps the explicit method would take eight of for one are not worth refining to.
                self.stiff.step_floor_s = self.switch.explicit_mean_step_s / 8.0;
                match self.stiff.advance_integrating(sys, (t, y), t_end, clock.as_deref_mut(), emit, integral) {
                    // (t, y) are at its last accepted step: the explicit method goes on from there.
                    Err(SolverError::StepTooSmall { .. } | SolverError::NonFinite { .. }) => {
                        self.switch.stiff_failed();
                        self.resume_explicit();
                        continue;
                    }
                    result => result?,
                }
            } else {
                self.explicit.advance_integrating(sys, (t, y), t_end, clock.as_deref_mut(), emit, integral)?;
            }
            if let Some(step) = self.switch.record(self.stats().steps - steps_before, *t - from, span_s) {
                if self.switch.stiff {
                    let c = self.stiff.controller_state();
                    self.stiff.set_controller_state(ControllerState { proposed_step_s: step, ..c });
                } else {
                    self.resume_explicit();
                }
            }
            if *t >= t_end {
                self.switch.ended_at(line(*t));
                return Ok(());
            }
        }
    }

    /// The explicit method takes over: at no more than its measured mean step, and with its step
    /// controller's memory of the last error cleared. The error it remembers is from before it was
    /// left; with it, the first steps grow past the stability limit and the radial modes build up.
    fn resume_explicit(&mut self) {
        let c = self.explicit.controller_state();
        let mean = self.switch.explicit_mean_step_s;
        let proposed_step_s = if mean > 0.0 { c.proposed_step_s.min(mean) } else { c.proposed_step_s };
        self.explicit.set_controller_state(ControllerState { proposed_step_s, previous_error: FRESH_ERROR });
    }

    fn stats(&self) -> SolverStats {
        self.explicit.stats.plus(&self.stiff.stats)
    }
}

#[derive(Debug, Clone)]
pub struct Simulation {
    model: ShutterModel,
    profile: SpeedProfile,
    integrator: Integrator,
    time_s: f64,
    state: State,
}

/// Everything that evolves during a run besides the profile: enough to continue bit-identically.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimulationSnapshot {
    pub time_s: f64,
    pub state: State,
    pub controller: Option<ControllerState>,
    /// The automatic method's: the stiff method's controller and the switch (the explicit method's
    /// controller is `controller`).
    #[serde(default)]
    pub stiff_controller: Option<ControllerState>,
    #[serde(default)]
    pub switch: Option<MethodSwitch>,
}

impl SimulationSnapshot {
    /// Checks a snapshot that came from outside (a deserialized FMU state): finite time and state,
    /// and a step controller that can go on (a positive, finite proposed step and error).
    pub fn validate(&self) -> Result<(), String> {
        if !self.time_s.is_finite() {
            return Err(format!("snapshot time {} s is not finite", self.time_s));
        }
        if let Some(i) = self.state.iter().position(|v| !v.is_finite()) {
            return Err(format!("snapshot state component {i} = {} is not finite", self.state[i]));
        }
        for c in self.controller.iter().chain(&self.stiff_controller) {
            if !(c.proposed_step_s.is_finite() && c.proposed_step_s >= 0.0) {
                return Err(format!("snapshot proposed step {} s: allowed finite, ≥ 0", c.proposed_step_s));
            }
            if !(c.previous_error.is_finite() && c.previous_error > 0.0) {
                return Err(format!("snapshot step error {}: allowed finite, > 0", c.previous_error));
            }
        }
        match &self.switch {
            Some(switch) => switch.validate(),
            None => Ok(()),
        }
    }
}

/// A sampled run: time and every output channel at each sample, and for a run that lands on each
/// sample ([`Simulation::run_stepped`]) the plate loads' means over the interval ending there.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TimeSeries {
    pub time_s: Vec<f64>,
    pub samples: Vec<Outputs>,
    /// (Fx, Fy, Fz, Mx, My, Mz) averaged over the interval that ends at each sample (at the first
    /// sample, the loads there); empty for a run sampled from the dense output.
    pub step_means: Vec<[f64; PLATE_CHANNELS]>,
}

impl TimeSeries {
    /// One channel (index into [`crate::rotor::outputs::CHANNELS`]) as a vector.
    pub fn channel(&self, index: usize) -> Vec<f64> {
        self.samples.iter().map(|s| s.to_array()[index]).collect()
    }
}

impl Simulation {
    /// A simulation at t = 0 from the start state of docs/model.md §6.
    pub fn new(params: &Parameters, profile: SpeedProfile) -> Result<Self, ModelError> {
        let model = ShutterModel::new(params)?;
        let state = model.initial_state(params.initial.angle)?;
        let (tol, max_step) = (params.solver.tolerance, params.solver.max_step);
        let atol = model.state_scales().map(|s| s * tol);
        let integrator = match params.solver.method {
            SolverMethod::Rk4 => Integrator::Rk4(Rk4::new(max_step)),
            SolverMethod::Adaptive => Integrator::Adaptive(DormandPrince::new(tol, atol, max_step)),
            SolverMethod::Rosenbrock => Integrator::Rosenbrock(Rosenbrock::new(tol, atol, max_step)),
            SolverMethod::Automatic => {
                // Each advance returns after a stretch of steps, for the switch to look at.
                let mut explicit = DormandPrince::new(tol, atol, max_step);
                let mut stiff = Rosenbrock::new(tol, atol, max_step);
                explicit.step_budget = STRETCH_STEPS;
                stiff.step_budget = STRETCH_STEPS;
                Integrator::Automatic(Automatic { explicit, stiff, switch: MethodSwitch::new() })
            }
        };
        let mut sim = Self { model, profile, integrator, time_s: 0.0, state };
        sim.select_segment();
        Ok(sim)
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    pub fn model(&self) -> &ShutterModel {
        &self.model
    }

    pub fn profile(&self) -> &SpeedProfile {
        &self.profile
    }

    /// Replaces the speed profile from now on (e.g. a new co-simulation input line).
    pub fn set_profile(&mut self, profile: SpeedProfile) {
        self.profile = profile;
        self.select_segment();
    }

    /// Overrides the state (tests, initial displacements).
    pub fn set_state(&mut self, time_s: f64, state: State) {
        self.time_s = time_s;
        self.state = state;
        self.select_segment();
    }

    pub fn snapshot(&self) -> SimulationSnapshot {
        let (controller, stiff_controller, switch) = match &self.integrator {
            Integrator::Rk4(_) => (None, None, None),
            Integrator::Adaptive(s) => (Some(s.controller_state()), None, None),
            Integrator::Rosenbrock(s) => (Some(s.controller_state()), None, None),
            Integrator::Automatic(a) => (Some(a.explicit.controller_state()), Some(a.stiff.controller_state()), Some(a.switch)),
        };
        SimulationSnapshot { time_s: self.time_s, state: self.state, controller, stiff_controller, switch }
    }

    /// Continues from a snapshot of a simulation with the same parameters.
    pub fn restore(&mut self, snapshot: &SimulationSnapshot) {
        match (&mut self.integrator, snapshot.controller) {
            (Integrator::Adaptive(s), Some(c)) => s.set_controller_state(c),
            (Integrator::Rosenbrock(s), Some(c)) => s.set_controller_state(c),
            (Integrator::Automatic(a), Some(c)) => {
                a.explicit.set_controller_state(c);
                if let Some(c) = snapshot.stiff_controller {
                    a.stiff.set_controller_state(c);
                }
                if let Some(switch) = snapshot.switch {
                    a.switch = switch;
                }
            }
            _ => {}
        }
        self.set_state(snapshot.time_s, snapshot.state);
    }

    pub fn stats(&self) -> SolverStats {
        match &self.integrator {
            Integrator::Rk4(s) => s.stats,
            Integrator::Adaptive(s) => s.stats,
            Integrator::Rosenbrock(s) => s.stats,
            Integrator::Automatic(a) => a.stats(),
        }
    }

    /// Outputs at the current time.
    pub fn outputs(&self) -> Outputs {
        self.model.outputs(self.time_s, &self.state)
    }

    fn select_segment(&mut self) {
        self.model.set_segment(self.profile.segment_after(self.time_s));
    }

    /// Advances to exactly `t_end`, never stepping across a corner of the speed profile.
    pub fn advance_to(&mut self, t_end: f64) -> Result<(), SolverError> {
        self.run(t_end, None, &mut |_, _| {}, None)
    }

    /// [`Self::advance_to`], returning the impulse of the plate loads over the interval: the integral
    /// of (Fx, Fy, Fz) [N·s] and (Mx, My, Mz) [N·m·s], integrated by the solver along its own steps
    /// (docs/model.md §7), so that divided by the interval it is the loads' mean over it. On an
    /// empty interval it is zero.
    pub fn advance_to_with_impulse(&mut self, t_end: f64) -> Result<[f64; PLATE_CHANNELS], SolverError> {
        let mut impulse = [0.0; PLATE_CHANNELS];
        self.run(t_end, None, &mut |_, _| {}, Some(&mut impulse))?;
        Ok(impulse)
    }

    /// Advances to `t_end`, emitting the outputs every `interval_s` from the current time on
    /// (including the current time and, if it falls on the grid, `t_end`).
    pub fn run_sampled(&mut self, t_end: f64, interval_s: f64) -> Result<TimeSeries, SolverError> {
        let mut series = TimeSeries::default();
        let mut clock = SampleClock::new(self.time_s, interval_s);
        self.run(
            t_end,
            Some(&mut clock),
            &mut |t, outputs| {
                series.time_s.push(t);
                series.samples.push(outputs);
            },
            None,
        )?;
        Ok(series)
    }

    /// Advances to `t_end` landing on every `interval_s` from the current time on, as a co-simulation
    /// master steps the FMU (the grid as [`Self::run_sampled`]'s), and records the outputs at each
    /// point with the plate loads' mean over the interval that ends there, integrated by the solver
    /// ([`Self::advance_to_with_impulse`]); at the first point, the loads themselves.
    pub fn run_stepped(&mut self, t_end: f64, interval_s: f64) -> Result<TimeSeries, SolverError> {
        if !(t_end.is_finite() && t_end >= self.time_s) {
            return Err(SolverError::BadInterval { from_s: self.time_s, to_s: t_end });
        }
        let origin = self.time_s;
        let slack = SampleClock::new(origin, interval_s).slack_s();
        let mut series = TimeSeries::default();
        let first = self.outputs();
        series.time_s.push(origin);
        series.samples.push(first);
        series.step_means.push([first.force_n, first.moment_n_m].concat().try_into().expect("six loads"));
        for k in 1u64.. {
            // From the index, so the points do not drift; the last may lie a few ulps beyond t_end.
            let t = origin + k as f64 * interval_s;
            if t > t_end + slack {
                break;
            }
            let (from, to) = (self.time_s, t.min(t_end));
            let impulse = self.advance_to_with_impulse(to)?;
            series.time_s.push(to);
            series.samples.push(self.outputs());
            series.step_means.push(impulse.map(|j| j / (to - from)));
        }
        Ok(series)
    }

    /// Advances to `t_end` segment by segment, adding the plate loads' impulse to `impulse` if given.
    fn run(
        &mut self,
        t_end: f64,
        mut clock: Option<&mut SampleClock>,
        sink: &mut dyn FnMut(f64, Outputs),
        mut impulse: Option<&mut [f64; PLATE_CHANNELS]>,
    ) -> Result<(), SolverError> {
        if !(t_end.is_finite() && t_end >= self.time_s) {
            return Err(SolverError::BadInterval { from_s: self.time_s, to_s: t_end });
        }
        loop {
            self.select_segment();
            let segment_end = self.model.segment().end_s;
            let stop = if segment_end > self.time_s { segment_end.min(t_end) } else { t_end };
            if let Some(c) = clock.as_deref_mut() {
                c.limit_s = if stop < t_end { stop } else { f64::INFINITY };
            }
            let model = &self.model;
            let mut emit = |t: f64, y: &State| sink(t, model.outputs(t, y));
            let (t, y) = (&mut self.time_s, &mut self.state);
            let clock = clock.as_deref_mut();
            match impulse.as_deref_mut() {
                Some(impulse) => self.integrator.advance((model, model), (t, y), stop, clock, &mut emit, impulse)?,
                None => self.integrator.advance((model, &NoQuadrature(model)), (t, y), stop, clock, &mut emit, &mut [])?,
            }
            if self.time_s >= t_end {
                // Outputs read between calls belong to the interval that starts now.
                self.select_segment();
                return Ok(());
            }
        }
    }
}
