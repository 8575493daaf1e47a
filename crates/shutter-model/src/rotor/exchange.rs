//! The shutter as a system of ordinary differential equations for a host's solver (what FMI's Model
//! Exchange asks of a model): the host owns the time and the state, sets them, and asks for the
//! derivatives; the model says where its right-hand side has corners (time events) and what size of
//! state component is ordinary (nominals, for the host's absolute tolerances).
//!
//! The drive comes either from a built-in profile, whose corners are time events, or from inputs.
//! The profile's line in use is the model's discrete state: it changes only when the host handles
//! an event ([`ExchangeModel::update_discrete_states`]), so that the derivatives a host asks for
//! at the event's instant, before it handles it, are the left limit (the line that led there).
//! A host's inputs carry no time derivatives (Model Exchange has no fmi2SetRealInputDerivatives), yet
//! the drive reaction Mx = −I_p ω̇ and the imbalance's tangential term need ω̇: so the input is the
//! pair (ω, ω̇) and the shaft angle is a state. The pair is the drive's speed and acceleration at the
//! instant it holds, and the speed goes on along that line until the host sets the pair again:
//! a host that sets the inputs at every evaluation gets them as set, whether it sets the time first
//! (as FMI's pseudo-code does) or the inputs; one that sets them only at its communication points
//! (fmpy) gets a piecewise-linear speed, exact on the ramps of a piecewise-linear profile, where
//! holding the speed would lag it.

use crate::numerics::linear::Jacobian;
use crate::numerics::rosenbrock::StiffSystem;
use crate::numerics::solver::OdeSystem;
use crate::rotor::drive::{Segment, SpeedProfile};
use crate::rotor::dynamics::{ModelError, ShutterModel, State, STATE_LEN};
use crate::rotor::outputs::Outputs;
use crate::rotor::parameters::Parameters;
use std::cell::Cell;

/// Where the nominal shaft speed comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum ExchangeDrive {
    /// A profile of the model's own; its corners are time events.
    Profile(SpeedProfile),
    /// ω_nom and ω̇_nom as the host set them for the instant it evaluates at.
    Input { speed_rad_s: f64, accel_rad_s2: f64 },
}

/// The shutter's equations at the host's time and state.
#[derive(Debug, Clone)]
pub struct ExchangeModel {
    model: ShutterModel,
    drive: ExchangeDrive,
    time_s: f64,
    state: State,
    /// When the host last handled an event, or when the input line holds from: the line in use
    /// starts there.
    event_time_s: f64,
    /// The inputs were set and nothing was evaluated since: a new time then is the instant they
    /// hold at (the host set them before the time).
    inputs_unread: Cell<bool>,
}

/// What puts an [`ExchangeModel`] of the same parameters and drive back where it was: the host's
/// time and state, and the instant of the last event (which fixes the profile's line in use).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ExchangeSnapshot {
    pub time_s: f64,
    pub state: State,
    pub event_time_s: f64,
}

impl ExchangeModel {
    /// At t = 0 in the start state of docs/model.md §6 (the static equilibrium under preload and
    /// gravity), as a co-simulation run starts.
    pub fn new(params: &Parameters, drive: ExchangeDrive) -> Result<Self, ModelError> {
        let model = ShutterModel::new(params)?;
        let state = model.initial_state(params.initial.angle)?;
        let mut m = Self { model, drive, time_s: 0.0, state, event_time_s: 0.0, inputs_unread: Cell::new(false) };
        m.update_discrete_states();
        Ok(m)
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    /// The host's time. The profile's line in use stays until the host handles the next event,
    /// also when the host's steps go past it (the line extends). Inputs set since the last
    /// evaluation hold at this new time; otherwise the input line goes on from where it holds.
    pub fn set_time(&mut self, time_s: f64) {
        self.time_s = time_s;
        if self.inputs_unread.get() {
            self.anchor_inputs();
        }
    }

    /// The host's state; every component must be finite (the host's solver diverged otherwise).
    pub fn set_state(&mut self, state: &State) -> Result<(), String> {
        if let Some(i) = state.iter().position(|v| !v.is_finite()) {
            return Err(format!("continuous state {i} = {}: allowed finite values", state[i]));
        }
        self.state = *state;
        Ok(())
    }

    /// The input drive's (ω, ω̇) from now on; an error for a model driven by its own profile.
    pub fn set_drive_input(&mut self, speed_rad_s: f64, accel_rad_s2: f64) -> Result<(), String> {
        match &mut self.drive {
            ExchangeDrive::Input { speed_rad_s: w, accel_rad_s2: a } => {
                (*w, *a) = (speed_rad_s, accel_rad_s2);
                self.anchor_inputs();
                self.inputs_unread.set(true);
                Ok(())
            }
            ExchangeDrive::Profile(_) => Err("the drive follows its own profile: it takes no input".into()),
        }
    }

    /// dy/dt at the current time and state.
    pub fn derivatives(&self) -> State {
        self.inputs_unread.set(false);
        let mut dydt = [0.0; STATE_LEN];
        self.model.derivative(self.time_s, &self.state, &mut dydt);
        dydt
    }

    /// ∂f/∂y at the current time and state (row i: ∂ẏᵢ/∂yⱼ over j), from the model's analytic
    /// linearisation (the one RODAS4 uses): what a host's implicit solver asks for as directional
    /// derivatives, without finite differences.
    pub fn jacobian(&self) -> [[f64; STATE_LEN]; STATE_LEN] {
        self.inputs_unread.set(false);
        let (mut dydt, mut dfdt) = ([0.0; STATE_LEN], [0.0; STATE_LEN]);
        let mut j: <ShutterModel as StiffSystem<STATE_LEN>>::Jacobian = Jacobian::<STATE_LEN>::zero();
        self.model.linearize(self.time_s, &self.state, &mut dydt, &mut dfdt, &mut j);
        std::array::from_fn(|row| std::array::from_fn(|col| Jacobian::<STATE_LEN>::entry(&j, row, col)))
    }

    /// The derivatives' change along `seed` over the states: J·seed (FMI's directional derivative
    /// of the state derivatives with respect to the states).
    pub fn directional_derivative(&self, seed: &State) -> State {
        let j = self.jacobian();
        std::array::from_fn(|row| (0..STATE_LEN).map(|col| j[row][col] * seed[col]).sum())
    }

    /// The size of each state component in ordinary operation (the preload deflection, its tilt,
    /// and the velocities they ring at): micrometres and millimetres per second, so a host's absolute
    /// tolerance relative to them means the same for every component.
    pub fn nominals(&self) -> State {
        self.model.state_scales()
    }

    /// Where the line in use ends, the profile's next corner (a ramp starts or ends): the
    /// right-hand side jumps there, and a host solver must not step across it. None for an input
    /// drive (its changes are the host's events) and after the profile's last corner.
    pub fn next_time_event_s(&self) -> Option<f64> {
        match &self.drive {
            ExchangeDrive::Profile(_) => Some(self.model.segment().end_s).filter(|t| t.is_finite()),
            ExchangeDrive::Input { .. } => None,
        }
    }

    /// The outputs (plate loads and the rest) at the current time and state.
    pub fn outputs(&self) -> Outputs {
        self.inputs_unread.set(false);
        self.model.outputs(self.time_s, &self.state)
    }

    pub fn snapshot(&self) -> ExchangeSnapshot {
        ExchangeSnapshot { time_s: self.time_s, state: self.state, event_time_s: self.event_time_s }
    }

    /// Back to a snapshot of a model with the same parameters and drive; an error (and no change)
    /// for one holding a non-finite value. (The time may be before the last event: a host may set
    /// it back, and its state must still come back.)
    pub fn restore(&mut self, snapshot: &ExchangeSnapshot) -> Result<(), String> {
        if !(snapshot.time_s.is_finite() && snapshot.event_time_s.is_finite()) {
            return Err(format!("time {} s and last event {} s: allowed finite values", snapshot.time_s, snapshot.event_time_s));
        }
        self.set_state(&snapshot.state)?;
        self.time_s = snapshot.event_time_s;
        self.update_discrete_states();
        self.set_time(snapshot.time_s);
        Ok(())
    }

    /// Handles an event at the current time: the profile's line that starts here (or the input's
    /// line from now on) takes over.
    pub fn update_discrete_states(&mut self) {
        self.inputs_unread.set(false);
        self.anchor_inputs();
    }

    /// The line in use from now: the profile's that starts here, or the input's through its values.
    fn anchor_inputs(&mut self) {
        self.event_time_s = self.time_s;
        let segment = match &self.drive {
            ExchangeDrive::Profile(p) => p.segment_after(self.time_s),
            &ExchangeDrive::Input { speed_rad_s, accel_rad_s2 } => {
                Segment { start_s: self.time_s, end_s: f64::INFINITY, speed_rad_s, slope_rad_s2: accel_rad_s2 }
            }
        };
        self.model.set_segment(segment);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotor::dynamics::ANGLE;
    use crate::Simulation;

    /// Classic RK4 over [t, t_end] in n steps on the exchange model, as a host would drive it:
    /// set the time and the state, read the derivatives.
    fn rk4(m: &mut ExchangeModel, t_end: f64, n: usize) {
        let (t0, h) = (m.time_s(), (t_end - m.time_s()) / n as f64);
        let mut y = *m.state();
        let at = |m: &mut ExchangeModel, t: f64, y: &State| {
            m.set_time(t);
            m.set_state(y).unwrap();
            m.derivatives()
        };
        for k in 0..n {
            let t = t0 + k as f64 * h;
            let axpy = |a: f64, x: &State| -> State { std::array::from_fn(|i| y[i] + a * x[i]) };
            let k1 = at(m, t, &y);
            let k2 = at(m, t + h / 2.0, &axpy(h / 2.0, &k1));
            let k3 = at(m, t + h / 2.0, &axpy(h / 2.0, &k2));
            let k4 = at(m, t + h, &axpy(h, &k3));
            y = std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        }
        m.set_time(t_end);
        m.set_state(&y).unwrap();
    }

    /// A snapshot taken on the ramp, past the event that started it, puts a fresh model on the same
    /// line: the derivatives there and the next event are the original's to the bit. One that names
    /// an event before the ramp's corner puts it on the line at rest: the event is the line.
    #[test]
    fn a_snapshot_restores_the_line_in_use_with_the_time_and_state() {
        let p = Parameters::default();
        let profile = SpeedProfile::trapezoid(&p.drive);
        let mut original = ExchangeModel::new(&p, ExchangeDrive::Profile(profile.clone())).unwrap();
        let corner = original.next_time_event_s().unwrap();
        original.set_time(corner);
        original.update_discrete_states();
        rk4(&mut original, corner + 2e-3, 200);
        let snapshot = original.snapshot();

        let mut restored = ExchangeModel::new(&p, ExchangeDrive::Profile(profile)).unwrap();
        restored.restore(&snapshot).unwrap();
        assert_eq!(restored.snapshot(), snapshot);
        assert_eq!(restored.derivatives(), original.derivatives());
        assert_eq!(restored.next_time_event_s(), original.next_time_event_s());

        let before_the_ramp = ExchangeSnapshot { event_time_s: 0.0, ..snapshot };
        restored.restore(&before_the_ramp).unwrap();
        assert_eq!(restored.next_time_event_s(), Some(corner), "the line at rest, until its corner");
        assert_ne!(restored.derivatives(), original.derivatives());

        let broken = ExchangeSnapshot { event_time_s: f64::NAN, ..snapshot };
        let message = restored.restore(&broken).unwrap_err();
        assert!(message.contains("allowed finite values"), "{message}");
        assert_eq!(restored.snapshot(), before_the_ramp, "a refused snapshot changes nothing");
        // A host that set the time back before the last event gets that state back too.
        let set_back = ExchangeSnapshot { time_s: snapshot.event_time_s - 1e-3, ..snapshot };
        restored.restore(&set_back).unwrap();
        assert_eq!(restored.snapshot(), set_back);
    }

    /// A host that stops at each time event, handles it, and steps in between integrates the default
    /// stroke's start (at rest, then the ramp from its corner on) to the library's own run at
    /// tolerance 1e-12: the plate loads agree to 1e-6 of their peak. A host that steps across the
    /// corner does not: the event is what keeps the host accurate.
    #[test]
    fn a_host_stopping_at_the_time_events_follows_the_library_run() {
        let mut p = Parameters::default();
        p.solver.tolerance = 1e-12;
        p.solver.max_step = 1e-5;
        let profile = SpeedProfile::trapezoid(&p.drive);
        let corner = p.drive.start_time;
        let end = corner + 4e-3;
        let mut reference = Simulation::new(&p, profile.clone()).unwrap();
        reference.advance_to(end).unwrap();
        let expected = reference.outputs().to_array();

        let mut host = ExchangeModel::new(&p, ExchangeDrive::Profile(profile.clone())).unwrap();
        let event = host.next_time_event_s().expect("the ramp's start is an event");
        assert_eq!(event, corner);
        rk4(&mut host, event, 2000);
        assert_eq!(host.next_time_event_s(), Some(corner), "before the event is handled, the line stays");
        host.update_discrete_states();
        assert_eq!(host.next_time_event_s(), Some(corner + p.drive.accel_time), "past the corner, the ramp's end is next");
        rk4(&mut host, end, 4000);
        let got = host.outputs().to_array();
        let peak = expected[..6].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        for c in 0..6 {
            assert!((got[c] - expected[c]).abs() <= 1e-6 * peak, "load {c}: host {}, library {}", got[c], expected[c]);
        }

        // A host that steps across the corner and handles the event at the first step past it starts
        // the ramp up to a step late.
        let mut careless = ExchangeModel::new(&p, ExchangeDrive::Profile(profile)).unwrap();
        let h = end / 997.0;
        for k in 0..997 {
            rk4(&mut careless, (k + 1) as f64 * h, 1);
            if careless.next_time_event_s().is_some_and(|t| t <= careless.time_s()) {
                careless.update_discrete_states();
            }
        }
        let worst = (0..6).map(|c| (careless.outputs().to_array()[c] - expected[c]).abs()).fold(0.0, f64::max);
        assert!(worst > 1e-6 * peak, "stepping across the corner kept the loads to {worst:e} of {peak:e}");
    }

    /// With the input drive, (ω, ω̇) set by the host at each evaluation reproduce the built-in ramp:
    /// the derivatives equal the profile-driven model's at the same time and state, and the drive's
    /// angular acceleration reaches the drive reaction (Mx = −I_p ω̇ at rest in equilibrium).
    #[test]
    fn an_input_drive_with_its_acceleration_is_the_profile_it_samples() {
        let p = Parameters::default();
        let profile = SpeedProfile::trapezoid(&p.drive);
        let mut by_profile = ExchangeModel::new(&p, ExchangeDrive::Profile(profile.clone())).unwrap();
        let mut by_input = ExchangeModel::new(&p, ExchangeDrive::Input { speed_rad_s: 0.0, accel_rad_s2: 0.0 }).unwrap();
        let t = p.drive.start_time + 0.3 * p.drive.accel_time;
        let (speed, accel) = profile.segment_after(t).nominal(t);
        assert!(speed > 0.0 && accel > 0.0);
        for m in [&mut by_profile, &mut by_input] {
            m.set_time(t);
        }
        // Put there by the host, the profile model takes the ramp's line as an event.
        by_profile.update_discrete_states();
        by_input.set_drive_input(speed, accel).unwrap();
        assert_eq!(by_input.derivatives(), by_profile.derivatives());
        // Inputs set before the time: the same values at the new instant, not extrapolated to it.
        let later = t + 1e-3;
        let (speed2, accel2) = profile.segment_after(later).nominal(later);
        by_input.set_drive_input(speed2, accel2).unwrap();
        by_input.set_time(later);
        by_profile.set_time(later);
        assert_eq!(by_input.derivatives(), by_profile.derivatives(), "inputs set first, then the time");
        // Read at one instant, then evaluated later without new inputs: the speed goes on along the
        // line (0.2 ms on, still on the ramp), to the round-off of the line's two sums.
        let on = later + 2e-4;
        by_input.set_time(on);
        by_profile.set_time(on);
        let (a, b) = (by_input.derivatives(), by_profile.derivatives());
        for i in 0..STATE_LEN {
            assert!((a[i] - b[i]).abs() <= 1e-12 * b[i].abs().max(1e-9), "component {i}: input line {}, profile {}", a[i], b[i]);
        }
        assert_eq!(a[ANGLE], profile.segment_after(on).nominal(on).0, "the shaft turns at the line's speed");
        let mx = by_input.outputs().to_array()[3];
        let expected = -p.rotor().inertia_polar * accel;
        assert!((mx - expected).abs() <= 1e-9 * expected.abs(), "Mx {mx}, −I_p ω̇ = {expected}");
        assert_eq!(by_input.next_time_event_s(), None);
        assert!(by_profile.set_drive_input(1.0, 0.0).is_err());
    }

    /// The analytic Jacobian against central differences of the derivatives, column by column with
    /// steps of 1e-5 of each state's nominal, on a state 5 ms into the stroke's ramp (balls loaded
    /// unevenly, the rotor ringing): each column agrees to 1e-5 of its largest entry. A directional
    /// derivative is the Jacobian times the seed.
    #[test]
    fn the_jacobian_is_the_derivatives_own_linearisation() {
        let p = Parameters::default();
        let profile = SpeedProfile::trapezoid(&p.drive);
        let t = p.drive.start_time + 5e-3;
        let mut sim = Simulation::new(&p, profile.clone()).unwrap();
        sim.advance_to(t).unwrap();
        let mut m = ExchangeModel::new(&p, ExchangeDrive::Profile(profile)).unwrap();
        m.set_time(t);
        m.update_discrete_states();
        m.set_state(sim.state()).unwrap();
        let (j, nominals, y) = (m.jacobian(), m.nominals(), *m.state());
        for col in 0..STATE_LEN {
            let h = 1e-5 * nominals[col];
            let at = |m: &mut ExchangeModel, dy: f64| {
                let mut shifted = y;
                shifted[col] += dy;
                m.set_state(&shifted).unwrap();
                m.derivatives()
            };
            let (up, down) = (at(&mut m, h), at(&mut m, -h));
            let column: Vec<f64> = (0..STATE_LEN).map(|row| (up[row] - down[row]) / (2.0 * h)).collect();
            let scale = column.iter().chain((0..STATE_LEN).map(|row| &j[row][col])).fold(0.0_f64, |a, v| a.max(v.abs()));
            for row in 0..STATE_LEN {
                assert!(
                    (j[row][col] - column[row]).abs() <= 1e-5 * scale.max(1e-300),
                    "∂ẏ{row}/∂y{col}: analytic {}, differences {}",
                    j[row][col],
                    column[row]
                );
            }
        }
        // Along a seed over all states at once, against the central difference along it.
        m.set_state(&y).unwrap();
        let seed: State = std::array::from_fn(|k| nominals[k] * (k as f64 - 4.5));
        let jv = m.directional_derivative(&seed);
        let along = |m: &mut ExchangeModel, e: f64| {
            m.set_state(&std::array::from_fn(|k| y[k] + e * seed[k])).unwrap();
            m.derivatives()
        };
        let e = 1e-5;
        let (up, down) = (along(&mut m, e), along(&mut m, -e));
        let scale = jv.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        for row in 0..STATE_LEN {
            let differences = (up[row] - down[row]) / (2.0 * e);
            assert!((jv[row] - differences).abs() <= 1e-5 * scale, "row {row}: J·seed {}, differences {differences}", jv[row]);
        }
    }

    #[test]
    fn nominals_are_the_models_state_scales_and_a_non_finite_state_is_refused() {
        let p = Parameters::default();
        let mut m = ExchangeModel::new(&p, ExchangeDrive::Input { speed_rad_s: 1.0, accel_rad_s2: 0.0 }).unwrap();
        let nominals = m.nominals();
        assert!(nominals.iter().all(|v| v.is_finite() && *v > 0.0));
        let mut y = *m.state();
        y[2] = f64::NAN;
        let e = m.set_state(&y).unwrap_err();
        assert!(e.contains("continuous state 2 = NaN"), "{e}");
        assert_eq!(m.state().len(), STATE_LEN);
        assert!(m.state().iter().all(|v| v.is_finite()), "a refused state changed nothing");
    }
}
