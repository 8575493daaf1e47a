//! The speed profile (docs/model.md §5): nominal speed sources and the drive's speed ripple.
//!
//! Every source is piecewise linear in time. The integrators advance one [`Segment`] at a time and
//! evaluate the segment's own line, even at its end point, so no step ever straddles a corner.

use crate::rotor::parameters::DriveParameters;
use serde::{Deserialize, Serialize};

/// A piece of the nominal speed on which ω_nom is linear: ω_nom(t) = speed + slope·(t − start).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    pub start_s: f64,
    /// End of the segment, `f64::INFINITY` for the last one.
    pub end_s: f64,
    pub speed_rad_s: f64,
    pub slope_rad_s2: f64,
}

impl Segment {
    pub fn constant(start_s: f64, speed_rad_s: f64) -> Self {
        Self { start_s, end_s: f64::INFINITY, speed_rad_s, slope_rad_s2: 0.0 }
    }

    /// ω_nom and ω̇_nom at time t, on this segment's line.
    #[inline]
    pub fn nominal(&self, t: f64) -> (f64, f64) {
        if self.slope_rad_s2 == 0.0 {
            // Level segments may start at −∞; 0·∞ must not turn them into NaN.
            return (self.speed_rad_s, 0.0);
        }
        (self.speed_rad_s + self.slope_rad_s2 * (t - self.start_s), self.slope_rad_s2)
    }
}

/// Error of a speed table.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProfileError {
    #[error("speed table: {0}")]
    Table(String),
}

/// Where ω_nom comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum SpeedProfile {
    /// ω_nom = speed from t = 0 on.
    Constant { speed_rad_s: f64 },
    /// Fig. 12 of the paper: at rest until `start`, ramp to `speed` in `accel`, hold, ramp to 0 in `decel`.
    Trapezoid { speed_rad_s: f64, start_s: f64, accel_s: f64, hold_s: f64, decel_s: f64 },
    /// Linear interpolation in (time, speed) points, held constant outside them.
    Table { points: Vec<(f64, f64)> },
    /// A line given from outside, e.g. a co-simulation input and its derivative over one step.
    External { segment: Segment },
}

impl SpeedProfile {
    pub fn trapezoid(d: &DriveParameters) -> Self {
        SpeedProfile::Trapezoid {
            speed_rad_s: d.speed,
            start_s: d.start_time,
            accel_s: d.accel_time,
            hold_s: d.hold_time,
            decel_s: d.decel_time,
        }
    }

    /// A table from (time, speed) points: times strictly increasing, everything finite.
    pub fn table(points: Vec<(f64, f64)>) -> Result<Self, ProfileError> {
        if points.is_empty() {
            return Err(ProfileError::Table("no (time, speed) rows".into()));
        }
        for (i, &(t, w)) in points.iter().enumerate() {
            if !t.is_finite() || !w.is_finite() {
                return Err(ProfileError::Table(format!("row {}: time {t}, speed {w} must be finite", i + 1)));
            }
            if w.abs() > 50.0 {
                return Err(ProfileError::Table(format!("row {}: speed {w} rad/s is out of range: allowed -50 ≤ speed ≤ 50", i + 1)));
            }
            if i > 0 && t <= points[i - 1].0 {
                return Err(ProfileError::Table(format!(
                    "row {}: time {t} s must be greater than the previous row's {} s",
                    i + 1,
                    points[i - 1].0
                )));
            }
        }
        Ok(SpeedProfile::Table { points })
    }

    /// The corners of the profile, in increasing order.
    pub fn corners(&self) -> Vec<f64> {
        match self {
            SpeedProfile::Constant { .. } => vec![],
            SpeedProfile::Trapezoid { start_s, accel_s, hold_s, decel_s, .. } => {
                let t1 = start_s + accel_s;
                let t2 = t1 + hold_s;
                vec![*start_s, t1, t2, t2 + decel_s]
            }
            SpeedProfile::Table { points } => points.iter().map(|p| p.0).collect(),
            SpeedProfile::External { segment } => vec![segment.start_s, segment.end_s],
        }
    }

    /// Time at which the motion ends (last corner), if the profile comes to an end.
    pub fn end_time(&self) -> Option<f64> {
        match self {
            SpeedProfile::Constant { .. } | SpeedProfile::External { .. } => None,
            _ => self.corners().last().copied(),
        }
    }

    /// The segment that governs the open interval just after `t`.
    pub fn segment_after(&self, t: f64) -> Segment {
        match self {
            SpeedProfile::Constant { speed_rad_s } => Segment::constant(f64::NEG_INFINITY, *speed_rad_s),
            SpeedProfile::Trapezoid { speed_rad_s, start_s, accel_s, hold_s, decel_s } => {
                let w = *speed_rad_s;
                let t1 = start_s + accel_s;
                let t2 = t1 + hold_s;
                let t3 = t2 + decel_s;
                let seg = |start, end, speed, slope| Segment { start_s: start, end_s: end, speed_rad_s: speed, slope_rad_s2: slope };
                if t < *start_s {
                    seg(f64::NEG_INFINITY, *start_s, 0.0, 0.0)
                } else if t < t1 {
                    seg(*start_s, t1, 0.0, w / accel_s)
                } else if t < t2 {
                    seg(t1, t2, w, 0.0)
                } else if t < t3 {
                    seg(t2, t3, w, -w / decel_s)
                } else {
                    seg(t3, f64::INFINITY, 0.0, 0.0)
                }
            }
            SpeedProfile::Table { points } => {
                let first = points[0];
                let last = points[points.len() - 1];
                if t < first.0 {
                    return Segment { start_s: f64::NEG_INFINITY, end_s: first.0, speed_rad_s: first.1, slope_rad_s2: 0.0 };
                }
                // The row that starts the interval containing t (binary search: tables can be long).
                let i = points.partition_point(|p| p.0 <= t).saturating_sub(1);
                if i + 1 >= points.len() {
                    return Segment { start_s: last.0, end_s: f64::INFINITY, speed_rad_s: last.1, slope_rad_s2: 0.0 };
                }
                let (t0, w0) = points[i];
                let (t1, w1) = points[i + 1];
                Segment { start_s: t0, end_s: t1, speed_rad_s: w0, slope_rad_s2: (w1 - w0) / (t1 - t0) }
            }
            SpeedProfile::External { segment } => *segment,
        }
    }

    /// ω_nom at t (right-continuous in ω̇).
    pub fn nominal(&self, t: f64) -> (f64, f64) {
        self.segment_after(t).nominal(t)
    }
}

/// Speed ripple of the drive: ω = ω_nom (1 + ε sin(n_r α + ψ_r)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ripple {
    pub amplitude: f64,
    pub order: f64,
    pub phase_rad: f64,
}

impl Ripple {
    pub fn from_parameters(d: &DriveParameters) -> Self {
        Self { amplitude: d.ripple_amplitude, order: d.ripple_order, phase_rad: d.ripple_phase }
    }

    /// Shaft speed ω and acceleration ω̇ from the nominal line and the shaft angle α (docs/model.md §5).
    #[inline]
    pub fn apply(&self, nominal: (f64, f64), angle_rad: f64) -> (f64, f64) {
        let (w_nom, w_nom_dot) = nominal;
        if self.amplitude == 0.0 {
            return (w_nom, w_nom_dot);
        }
        let (s, c) = (self.order * angle_rad + self.phase_rad).sin_cos();
        let factor = 1.0 + self.amplitude * s;
        let omega = w_nom * factor;
        let omega_dot = w_nom_dot * factor + w_nom * self.amplitude * self.order * omega * c;
        (omega, omega_dot)
    }

    /// ω and ω̇ as [`Ripple::apply`] gives them, with their derivatives by the shaft angle and by
    /// time (through the nominal line, whose slope is constant on a segment).
    pub fn linearize(&self, nominal: (f64, f64), angle_rad: f64) -> SpeedLinearization {
        let (w_nom, w_nom_dot) = nominal;
        if self.amplitude == 0.0 {
            return SpeedLinearization {
                omega_rad_s: w_nom,
                omega_dot_rad_s2: w_nom_dot,
                d_omega_d_angle: 0.0,
                d_omega_d_time: w_nom_dot,
                d_omega_dot_d_angle: 0.0,
                d_omega_dot_d_time: 0.0,
            };
        }
        let (eps, n) = (self.amplitude, self.order);
        let (s, c) = (n * angle_rad + self.phase_rad).sin_cos();
        let factor = 1.0 + eps * s;
        let omega = w_nom * factor;
        let d_omega_d_angle = w_nom * eps * n * c;
        let d_omega_d_time = w_nom_dot * factor;
        SpeedLinearization {
            omega_rad_s: omega,
            omega_dot_rad_s2: w_nom_dot * factor + w_nom * eps * n * omega * c,
            d_omega_d_angle,
            d_omega_d_time,
            d_omega_dot_d_angle: w_nom_dot * eps * n * c + w_nom * eps * n * (d_omega_d_angle * c - omega * n * s),
            d_omega_dot_d_time: w_nom_dot * eps * n * omega * c + w_nom * eps * n * d_omega_d_time * c,
        }
    }
}

/// Shaft speed and acceleration with their partial derivatives, from [`Ripple::linearize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedLinearization {
    pub omega_rad_s: f64,
    pub omega_dot_rad_s2: f64,
    pub d_omega_d_angle: f64,
    pub d_omega_d_time: f64,
    pub d_omega_dot_d_angle: f64,
    pub d_omega_dot_d_time: f64,
}
