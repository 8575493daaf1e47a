//! The pointing model as a system of ordinary differential equations for a host's solver (FMI's
//! Model Exchange): the host owns the time and the state, sets them and the six loads, and asks for
//! the derivatives. The state is every mode's (ηₖ, η̇ₖ) and the five time integrals of the LOS over
//! the exposure window the jitter statistics come from:
//!
//! ```text
//! η̇ₖ' = −2ζₖωₖη̇ₖ − ωₖ²ηₖ + bₖ·u        S₁' = χ(t) LOS        S₂' = χ(t) LOS·LOSᵀ (xx, xy, yy)
//! ```
//!
//! with χ = 1 inside the window and 0 outside. The window's edges are time events: χ is the
//! model's discrete state and changes only when the host handles the event, so the derivatives at
//! an edge, before it is handled, are the left limit. The mean and the covariance are
//! S₁/T and S₂/T − mean·meanᵀ over the window's part T so far. (Co-Simulation's stepping merges
//! centred moments instead; here the raw ones are what the host can integrate, and in double
//! precision they keep the covariance to about 1e-16 of mean² relative.)

use super::model::{JitterStatistics, PsfFigures};
use super::parameters::{PointingError, PointingParameters, LOAD_NAMES};
use serde::{Deserialize, Serialize};

/// The integrals of the window: S₁ (x, y), S₂ (xx, xy, yy).
pub const WINDOW_STATES: usize = 5;

#[derive(Debug, Clone, Copy)]
struct Mode {
    omega: f64,
    zeta: f64,
    b: [f64; 6],
    c: [f64; 2],
}

/// The pointing model's equations at the host's time, state and loads.
#[derive(Debug, Clone)]
pub struct PointingExchange {
    params: PointingParameters,
    modes: Vec<Mode>,
    window: (f64, f64),
    time_s: f64,
    /// [η (n) | η̇ (n) | S₁x, S₁y, S₂xx, S₂xy, S₂yy].
    state: Vec<f64>,
    loads: [f64; 6],
    /// χ: the window is open (the discrete state, as of the last event handled).
    in_window: bool,
}

/// What puts a [`PointingExchange`] of the same parameters back where it was.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointingExchangeSnapshot {
    pub time_s: f64,
    pub state: Vec<f64>,
    pub loads: [f64; 6],
    pub in_window: bool,
}

impl PointingExchange {
    /// At t = 0, at rest, nothing of the window seen, as the stepping model starts.
    pub fn new(p: &PointingParameters) -> Result<Self, PointingError> {
        p.validate()?;
        let modes: Vec<Mode> = p
            .modes
            .iter()
            .map(|m| Mode {
                omega: 2.0 * std::f64::consts::PI * m.frequency_hz,
                zeta: m.damping_ratio * p.damping_scale,
                b: m.input_gain,
                c: m.los_gain,
            })
            .collect();
        let n = modes.len();
        let mut model = Self {
            params: p.clone(),
            modes,
            window: (p.exposure_start_s, p.exposure_start_s + p.exposure_duration_s),
            time_s: 0.0,
            state: vec![0.0; 2 * n + WINDOW_STATES],
            loads: [0.0; 6],
            in_window: false,
        };
        model.update_discrete_states();
        Ok(model)
    }

    /// The same run as a stepping model's at its time: its modes' state, and the window's integrals
    /// from its mean and covariance (S₁ = T·mean, S₂ = T·(cov + mean·meanᵀ)); the window as it is there.
    pub fn of_stepping(model: &super::PointingModel, loads: &[f64; 6]) -> Result<Self, PointingError> {
        let mut m = Self::new(model.parameters())?;
        let n = m.modes.len();
        for (k, [eta, rate]) in model.modal_state().into_iter().enumerate() {
            m.state[k] = eta;
            m.state[n + k] = rate;
        }
        let j = model.jitter();
        let (t, mean, cov) = (j.duration_s, j.mean_arcsec, j.covariance_arcsec2);
        m.state[2 * n..].copy_from_slice(&[
            t * mean[0],
            t * mean[1],
            t * (cov[0][0] + mean[0] * mean[0]),
            t * (cov[0][1] + mean[0] * mean[1]),
            t * (cov[1][1] + mean[1] * mean[1]),
        ]);
        m.time_s = model.time_s();
        m.set_loads(loads)?;
        m.update_discrete_states();
        Ok(m)
    }

    pub fn state_count(&self) -> usize {
        self.state.len()
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    pub fn state(&self) -> &[f64] {
        &self.state
    }

    pub fn set_time(&mut self, time_s: f64) {
        self.time_s = time_s;
    }

    /// The host's state; every component finite, and as many as [`Self::state_count`].
    pub fn set_state(&mut self, state: &[f64]) -> Result<(), String> {
        if state.len() != self.state.len() {
            return Err(format!("{} continuous states given, the model has {}", state.len(), self.state.len()));
        }
        if let Some(i) = state.iter().position(|v| !v.is_finite()) {
            return Err(format!("continuous state {i} = {}: allowed finite values", state[i]));
        }
        self.state.copy_from_slice(state);
        Ok(())
    }

    /// The six loads u (N, N·m) from now on.
    pub fn set_loads(&mut self, loads: &[f64; 6]) -> Result<(), PointingError> {
        if let Some(j) = loads.iter().position(|v| !v.is_finite()) {
            return Err(PointingError::NonFiniteInput { name: LOAD_NAMES[j].into(), value: loads[j] });
        }
        self.loads = *loads;
        Ok(())
    }

    /// LOS = Σₖ Cₖ ηₖ [arcsec], x and y.
    pub fn los_arcsec(&self) -> [f64; 2] {
        let eta = &self.state[..self.modes.len()];
        let dot = |axis: usize| self.modes.iter().zip(eta).map(|(m, e)| m.c[axis] * e).sum();
        [dot(0), dot(1)]
    }

    /// dx/dt at the current time, state and loads.
    pub fn derivatives(&self, out: &mut [f64]) {
        let n = self.modes.len();
        let (eta, rest) = self.state.split_at(n);
        let rate = &rest[..n];
        let (d_eta, d_rest) = out.split_at_mut(n);
        let (d_rate, d_window) = d_rest.split_at_mut(n);
        for (k, m) in self.modes.iter().enumerate() {
            let force: f64 = m.b.iter().zip(&self.loads).map(|(b, u)| b * u).sum();
            d_eta[k] = rate[k];
            d_rate[k] = force - 2.0 * m.zeta * m.omega * rate[k] - m.omega * m.omega * eta[k];
        }
        let [x, y] = self.los_arcsec();
        let chi = if self.in_window { 1.0 } else { 0.0 };
        d_window.copy_from_slice(&[chi * x, chi * y, chi * x * x, chi * x * y, chi * y * y]);
    }

    /// Each state's size in ordinary operation: a mode's static response to a unit load on its
    /// strongest input, and its rate at the mode's frequency; the integrals as the LOS those give,
    /// held over the window. Always positive and finite: gains at the edge of the doubles saturate
    /// at the largest one.
    pub fn nominals(&self) -> Vec<f64> {
        let mut nominals = self.raw_nominals();
        for v in &mut nominals {
            *v = if v.is_finite() { v.max(f64::MIN_POSITIVE) } else { f64::MAX };
        }
        nominals
    }

    fn raw_nominals(&self) -> Vec<f64> {
        let n = self.modes.len();
        let static_eta: Vec<f64> =
            self.modes.iter().map(|m| m.b.iter().fold(0.0_f64, |a, b| a.max(b.abs())).max(1e-300) / (m.omega * m.omega)).collect();
        let los = self.modes.iter().zip(&static_eta).map(|(m, e)| (m.c[0].abs() + m.c[1].abs()) * e).sum::<f64>().max(1e-300);
        let duration = (self.window.1 - self.window.0).max(1e-300);
        let mut nominals = Vec::with_capacity(self.state.len());
        nominals.extend(&static_eta);
        nominals.extend(self.modes.iter().zip(&static_eta).map(|(m, e)| m.omega * e));
        nominals.extend([los * duration, los * duration, los * los * duration, los * los * duration, los * los * duration]);
        debug_assert_eq!(nominals.len(), 2 * n + WINDOW_STATES);
        nominals
    }

    /// The window's next edge after the last event handled: where χ jumps.
    pub fn next_time_event_s(&self) -> Option<f64> {
        let (start, end) = self.window;
        if self.time_s < start {
            Some(start)
        } else if self.time_s < end {
            Some(end)
        } else {
            None
        }
    }

    /// Handles an event at the current time: χ is that of the window from now on.
    pub fn update_discrete_states(&mut self) {
        self.in_window = self.time_s >= self.window.0 && self.time_s < self.window.1;
    }

    /// The jitter statistics over the window's part up to now.
    pub fn jitter(&self) -> JitterStatistics {
        let t = (self.time_s.min(self.window.1) - self.window.0).max(0.0);
        if t <= 0.0 {
            return JitterStatistics::NONE;
        }
        let s = &self.state[2 * self.modes.len()..];
        let mean = [s[0] / t, s[1] / t];
        let xy = s[3] / t - mean[0] * mean[1];
        JitterStatistics::of(mean, [[s[2] / t - mean[0] * mean[0], xy], [xy, s[4] / t - mean[1] * mean[1]]], t)
    }

    /// The PSF figures of the jitter so far, as [`super::PointingModel::psf`] gives them.
    pub fn psf(&self) -> PsfFigures {
        PsfFigures::of(&self.params, self.jitter().covariance_arcsec2)
    }

    pub fn snapshot(&self) -> PointingExchangeSnapshot {
        PointingExchangeSnapshot { time_s: self.time_s, state: self.state.clone(), loads: self.loads, in_window: self.in_window }
    }

    /// Back to a snapshot of a model with the same parameters; a refused one changes nothing.
    pub fn restore(&mut self, s: &PointingExchangeSnapshot) -> Result<(), String> {
        if !s.time_s.is_finite() || s.loads.iter().any(|v| !v.is_finite()) {
            return Err(format!("time {} s and loads {:?}: allowed finite values", s.time_s, s.loads));
        }
        self.set_state(&s.state)?;
        self.time_s = s.time_s;
        self.loads = s.loads;
        self.in_window = s.in_window;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pointing::PointingModel;

    /// Classic RK4 from the host's side to `t_end` in steps of at most `h`, stopping at the window's
    /// edges and handling them.
    fn integrate(m: &mut PointingExchange, t_end: f64, h: f64) {
        let n = m.state_count();
        while m.time_s() < t_end {
            let event = m.next_time_event_s().filter(|e| *e <= t_end);
            let stop = event.unwrap_or(t_end);
            let steps = ((stop - m.time_s()) / h).ceil().max(1.0) as usize;
            let step = (stop - m.time_s()) / steps as f64;
            for _ in 0..steps {
                let (t, y) = (m.time_s(), m.state().to_vec());
                let mut k = vec![vec![0.0; n]; 4];
                let at = |m: &mut PointingExchange, t: f64, y: &[f64], out: &mut [f64]| {
                    m.set_time(t);
                    m.set_state(y).unwrap();
                    m.derivatives(out);
                };
                let shifted = |a: f64, d: &[f64]| -> Vec<f64> { y.iter().zip(d).map(|(y, d)| y + a * d).collect() };
                at(m, t, &y, &mut k[0]);
                let y1 = shifted(step / 2.0, &k[0]);
                at(m, t + step / 2.0, &y1, &mut k[1]);
                let y2 = shifted(step / 2.0, &k[1]);
                at(m, t + step / 2.0, &y2, &mut k[2]);
                let y3 = shifted(step, &k[2]);
                at(m, t + step, &y3, &mut k[3]);
                let next: Vec<f64> = (0..n).map(|i| y[i] + step / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i])).collect();
                m.set_time(t + step);
                m.set_state(&next).unwrap();
            }
            m.set_time(stop);
            if event.is_some() {
                m.update_discrete_states();
            }
        }
    }

    /// A window that opens at 0.05 s and closes at 0.25 s under loads held from t = 0 (a step of My
    /// and Fy, ringing every mode): the host's RK4 at 20 µs, stopping at both edges, gives the exact
    /// stepping model's LOS, jitter and PSF figures, each to 1e-7 of its own size; a host that never
    /// handles the events sees no window at all.
    #[test]
    fn a_host_integrating_the_equations_gives_the_exact_stepping_models_statistics() {
        let p = PointingParameters { exposure_start_s: 0.05, exposure_duration_s: 0.2, ..PointingParameters::default() };
        let loads = [0.0, 0.5, 0.0, 0.0, 0.2, -0.1];
        let mut exact = PointingModel::new(&p).unwrap();
        for _ in 0..300 {
            exact.step(1e-3, &loads, &[0.0; 6]).unwrap();
        }
        let mut host = PointingExchange::new(&p).unwrap();
        host.set_loads(&loads).unwrap();
        assert_eq!(host.next_time_event_s(), Some(0.05));
        integrate(&mut host, 0.3, 2e-5);
        assert_eq!(host.next_time_event_s(), None, "both edges handled");
        let close = |a: f64, b: f64, what: &str| assert!((a - b).abs() <= 1e-7 * b.abs().max(1e-12), "{what}: host {a}, exact {b}");
        let (los, exact_los) = (host.los_arcsec(), exact.los_arcsec());
        close(los[0], exact_los[0], "LOS x");
        close(los[1], exact_los[1], "LOS y");
        let (j, e) = (host.jitter(), exact.jitter());
        close(j.duration_s, e.duration_s, "window covered");
        close(j.mean_arcsec[0], e.mean_arcsec[0], "mean x");
        close(j.rms_x_arcsec, e.rms_x_arcsec, "rms x");
        close(j.rms_y_arcsec, e.rms_y_arcsec, "rms y");
        close(host.psf().ree80_arcsec, exact.psf().ree80_arcsec, "R_EE80");
        assert!(e.rms_x_arcsec > 1e-6, "the loads move the LOS: rms {}", e.rms_x_arcsec);

        // The stepping model's run seen as the host's state: the same figures.
        let seen = PointingExchange::of_stepping(&exact, &loads).unwrap();
        close(seen.jitter().rms_x_arcsec, e.rms_x_arcsec, "rms x of the stepping model's state");
        close(seen.psf().ree80_arcsec, exact.psf().ree80_arcsec, "R_EE80 of the stepping model's state");
        // Each block (the coordinates, the rates, the integrals) to 1e-5 of its largest member (the
        // host's RK4 is that far off on the 300 Hz mode's phase after 15,000 steps).
        let n = p.modes.len();
        for block in [0..n, n..2 * n, 2 * n..2 * n + WINDOW_STATES] {
            let largest = host.state()[block.clone()].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            for i in block {
                let (a, b) = (seen.state()[i], host.state()[i]);
                assert!((a - b).abs() <= 1e-5 * largest, "state {i}: stepping {a}, host {b}");
            }
        }

        let mut blind = PointingExchange::new(&p).unwrap();
        blind.set_loads(&loads).unwrap();
        let n = blind.state_count();
        let mut d = vec![0.0; n];
        blind.set_time(0.1);
        blind.derivatives(&mut d);
        assert_eq!(&d[n - WINDOW_STATES..], &[0.0; WINDOW_STATES], "before the event is handled, the window stays shut");
    }

    #[test]
    fn nominals_are_positive_and_a_snapshot_restores_the_run() {
        // Gains at the edge of the doubles saturate instead of overflowing.
        let mut extreme = PointingParameters::default();
        extreme.modes[2].input_gain[1] = f64::MAX;
        let nominals = PointingExchange::new(&extreme).unwrap().nominals();
        assert!(nominals.iter().all(|v| v.is_finite() && *v > 0.0), "{nominals:?}");
        let p = PointingParameters::default();
        let mut m = PointingExchange::new(&p).unwrap();
        assert!(m.nominals().iter().all(|v| *v > 0.0 && v.is_finite()), "{:?}", m.nominals());
        m.set_loads(&[0.1, 0.2, 0.3, 0.01, 0.02, 0.03]).unwrap();
        integrate(&mut m, 0.01, 1e-5);
        let snapshot = m.snapshot();
        let mut d = vec![0.0; m.state_count()];
        m.derivatives(&mut d);
        let mut fresh = PointingExchange::new(&p).unwrap();
        fresh.restore(&snapshot).unwrap();
        let mut e = vec![0.0; m.state_count()];
        fresh.derivatives(&mut e);
        assert_eq!(d, e);
        assert!(fresh.set_state(&[0.0]).is_err());
        let bad = PointingExchangeSnapshot { time_s: f64::NAN, ..snapshot };
        assert!(fresh.restore(&bad).is_err());
    }
}
