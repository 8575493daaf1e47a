//! A Model Exchange host of the simplest kind a tool ships: classic RK4 at a fixed step that stops
//! at every time event the FMU announces, handles it (event mode, the event iteration), and goes
//! on. It knows nothing of the model: the state count, the time events and the values come from
//! the FMU through its fmi2* functions.

use crate::{status_name, Instance, OK};

/// The host's time and continuous state, and the next time event the FMU announced.
#[derive(Debug, Clone, PartialEq)]
pub struct Integrator {
    pub time_s: f64,
    pub states: Vec<f64>,
    pub next_event_s: Option<f64>,
    /// The longest RK4 step.
    pub step_s: f64,
}

impl Integrator {
    /// After fmi2ExitInitializationMode (the instance in event mode at `start_s`): the event
    /// iteration at the start, continuous-time mode, and the start state read.
    pub fn start(fmu: &Instance, start_s: f64, state_count: usize, step_s: f64) -> Result<Self, String> {
        if !(step_s.is_finite() && step_s > 0.0) {
            return Err(format!("the integrator step {step_s} s must be finite and > 0"));
        }
        let mut integrator = Integrator { time_s: start_s, states: vec![0.0; state_count], next_event_s: None, step_s };
        integrator.handle_event(fmu)?;
        fmu.expect_ok(fmu.enter_continuous_time_mode(), "fmi2EnterContinuousTimeMode")?;
        fmu.expect_ok(fmu.get_continuous_states(&mut integrator.states), "fmi2GetContinuousStates")?;
        Ok(integrator)
    }

    /// fmi2NewDiscreteStates until the FMU needs no more; the next time event it names.
    fn handle_event(&mut self, fmu: &Instance) -> Result<(), String> {
        for _ in 0..100 {
            let (status, info) = fmu.new_discrete_states();
            if status != OK {
                return Err(format!("fmi2NewDiscreteStates returned {}: {}", status_name(status), fmu.last_message()));
            }
            if info.terminateSimulation != 0 {
                return Err(format!("the FMU asked to terminate at {} s", self.time_s));
            }
            self.next_event_s = (info.nextEventTimeDefined != 0).then_some(info.nextEventTime);
            if info.newDiscreteStatesNeeded == 0 {
                return Ok(());
            }
        }
        Err(format!("the event iteration at {} s did not end in 100 rounds", self.time_s))
    }

    fn derivatives(&self, fmu: &Instance, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), String> {
        fmu.expect_ok(fmu.set_time(t), "fmi2SetTime")?;
        fmu.expect_ok(fmu.set_continuous_states(x), "fmi2SetContinuousStates")?;
        fmu.expect_ok(fmu.get_derivatives(dx), "fmi2GetDerivatives")
    }

    /// Integrates to `end_s`, handling the time events on the way; the FMU is left at `end_s` with
    /// the host's state set, so its outputs are those of that instant.
    pub fn advance_to(&mut self, fmu: &Instance, end_s: f64) -> Result<(), String> {
        let n = self.states.len();
        let (mut k1, mut k2, mut k3, mut k4, mut y) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        while self.time_s < end_s {
            let event = self.next_event_s.filter(|e| *e <= end_s);
            let stop = event.unwrap_or(end_s);
            let steps = ((stop - self.time_s) / self.step_s).ceil().max(1.0);
            let h = (stop - self.time_s) / steps;
            for k in 0..steps as usize {
                let t = self.time_s + k as f64 * h;
                let x = &self.states;
                self.derivatives(fmu, t, x, &mut k1)?;
                y.iter_mut().zip(x).zip(&k1).for_each(|((y, x), d)| *y = x + h / 2.0 * d);
                self.derivatives(fmu, t + h / 2.0, &y, &mut k2)?;
                y.iter_mut().zip(x).zip(&k2).for_each(|((y, x), d)| *y = x + h / 2.0 * d);
                self.derivatives(fmu, t + h / 2.0, &y, &mut k3)?;
                y.iter_mut().zip(x).zip(&k3).for_each(|((y, x), d)| *y = x + h * d);
                self.derivatives(fmu, t + h, &y, &mut k4)?;
                for i in 0..n {
                    self.states[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
                let (status, enter_event_mode, terminate) = fmu.completed_integrator_step();
                fmu.expect_ok(status, "fmi2CompletedIntegratorStep")?;
                if enter_event_mode || terminate {
                    return Err(format!("the FMU asked for a step event or to terminate at {} s, which this host does not handle", t + h));
                }
            }
            self.time_s = stop;
            fmu.expect_ok(fmu.set_time(stop), "fmi2SetTime")?;
            fmu.expect_ok(fmu.set_continuous_states(&self.states), "fmi2SetContinuousStates")?;
            if event.is_some() {
                fmu.expect_ok(fmu.enter_event_mode(), "fmi2EnterEventMode")?;
                self.handle_event(fmu)?;
                fmu.expect_ok(fmu.enter_continuous_time_mode(), "fmi2EnterContinuousTimeMode")?;
                fmu.expect_ok(fmu.get_continuous_states(&mut self.states), "fmi2GetContinuousStates")?;
            }
        }
        Ok(())
    }
}
