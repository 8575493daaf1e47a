//! Which parameters a run reads, and which it would leave unread: the rules behind the warnings of
//! the FMU and of the command line for a parameter set to a value the run never looks at
//! (docs/warnings.md). The rules are the code's own:
//!
//! - the trapezoid stroke ([`SpeedProfile::trapezoid`](crate::rotor::drive::SpeedProfile::trapezoid))
//!   is the only reader of `drive.start_time`, `drive.accel_time`, `drive.hold_time` and
//!   `drive.decel_time`; `drive.speed` is read by it and by a constant speed, by no other source
//!   (a table, the FMU's input);
//! - the ripple ([`Ripple::apply`](crate::rotor::drive::Ripple::apply)) returns ω_nom untouched when
//!   `drive.ripple_amplitude` = 0, and never reads `drive.ripple_order` or `drive.ripple_phase` then;
//! - RK4 takes `solver.max_step` as its fixed step and no tolerance
//!   ([`Simulation::new`](crate::Simulation::new)): `solver.tolerance` is read by the adaptive and
//!   Rosenbrock methods only.
//!
//! Everything else is read by every run. A parameter at its default is never reported: it is what
//! nobody set.

use crate::rotor::parameters::{Parameters, SolverMethod};

/// Where the nominal speed ω_nom of a run comes from, as far as the parameters are concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NominalSource {
    /// The built-in trapezoid stroke: every `drive.*` parameter.
    Trapezoid,
    /// One speed throughout, `drive.speed`.
    Constant,
    /// A speed from outside the parameters (a table, the FMU's input): no stroke parameter.
    External,
}

/// Why a parameter is not read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unread {
    /// A stroke parameter, with a speed source that is not the stroke (or, for the timing
    /// parameters, not the stroke nor a constant speed).
    NotTheStroke,
    /// `drive.ripple_order` or `drive.ripple_phase` with `drive.ripple_amplitude` = 0.
    NoRipple,
    /// `solver.tolerance` with `solver.method` = rk4.
    FixedStep,
}

/// The stroke's timing parameters, read by the trapezoid only.
const STROKE_TIMES: [&str; 4] = ["drive.start_time", "drive.accel_time", "drive.hold_time", "drive.decel_time"];

/// The parameters of `p` that differ from their defaults but that a run from `source` does not read,
/// in the parameter table's order, with the value set and the reason.
pub fn unread_parameters(p: &Parameters, source: NominalSource) -> Vec<(&'static str, f64, Unread)> {
    let defaults = Parameters::default();
    let mut unread = Vec::new();
    let mut check = |name: &'static str, reason: Unread| {
        let (value, default) = (p.get(name).expect("a parameter of the table"), defaults.get(name).expect("a parameter of the table"));
        if value != default {
            unread.push((name, value, reason));
        }
    };
    if source == NominalSource::External {
        check("drive.speed", Unread::NotTheStroke);
    }
    if source != NominalSource::Trapezoid {
        for name in STROKE_TIMES {
            check(name, Unread::NotTheStroke);
        }
    }
    if p.drive.ripple_amplitude == 0.0 {
        check("drive.ripple_order", Unread::NoRipple);
        check("drive.ripple_phase", Unread::NoRipple);
    }
    if p.solver.method == SolverMethod::Rk4 {
        check("solver.tolerance", Unread::FixedStep);
    }
    unread
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(p: &Parameters, source: NominalSource) -> Vec<&'static str> {
        unread_parameters(p, source).into_iter().map(|(n, _, _)| n).collect()
    }

    #[test]
    fn the_defaults_leave_nothing_unread_whatever_the_source() {
        for source in [NominalSource::Trapezoid, NominalSource::Constant, NominalSource::External] {
            assert!(names(&Parameters::default(), source).is_empty(), "{source:?}");
        }
    }

    #[test]
    fn each_source_reads_the_stroke_parameters_it_uses() {
        let mut p = Parameters::default();
        p.drive.speed = 1.0;
        p.drive.accel_time = 0.02;
        p.drive.hold_time = 1.0;
        assert!(names(&p, NominalSource::Trapezoid).is_empty());
        assert_eq!(names(&p, NominalSource::Constant), ["drive.accel_time", "drive.hold_time"]);
        assert_eq!(names(&p, NominalSource::External), ["drive.speed", "drive.accel_time", "drive.hold_time"]);
        assert_eq!(unread_parameters(&p, NominalSource::External)[1], ("drive.accel_time", 0.02, Unread::NotTheStroke));
    }

    #[test]
    fn the_ripple_shape_is_read_only_with_a_ripple_and_the_tolerance_only_by_adaptive_methods() {
        let mut p = Parameters::default();
        p.drive.ripple_order = 3.0;
        p.drive.ripple_phase = 0.5;
        p.solver.tolerance = 1e-7;
        assert_eq!(names(&p, NominalSource::Trapezoid), ["drive.ripple_order", "drive.ripple_phase"]);
        p.drive.ripple_amplitude = 0.01;
        assert!(names(&p, NominalSource::Trapezoid).is_empty());
        for (method, unread) in [(SolverMethod::Rk4, true), (SolverMethod::Rosenbrock, false), (SolverMethod::Adaptive, false)] {
            p.solver.method = method;
            assert_eq!(
                unread_parameters(&p, NominalSource::Trapezoid) == [("solver.tolerance", 1e-7, Unread::FixedStep)],
                unread,
                "{method:?}"
            );
        }
    }
}
