//! The choice between an explicit and a stiff method while a run goes on, by the steps each one
//! actually takes (LSODA's idea, with measured steps instead of estimated ones).
//!
//! An explicit method on a stiff system is held near its stability limit however smooth the
//! solution, while a stiff method's steps follow the solution; but a stiff step costs more, and
//! while fast content rings (after a corner of the drive) its error control keeps the stiff method's
//! steps far below the explicit one's limit. So: run explicitly, and now and then try the stiff
//! method for a stretch; keep it while its mean step beats the explicit mean step by more than the
//! ratio of their costs, and go back as soon as it does not. A trial that fails doubles the wait
//! before the next one, so a run that never profits from the stiff method pays next to nothing.

/// Cost of a stiff step (a Jacobian, a factorisation, six stages) over an explicit one (six stages):
/// measured for the shutter by `cargo bench -p shutter-model --bench solvers` (RODAS4 over
/// Dormand–Prince at the same step, ~1.8), rounded up to 2, plus a third for the two evaluations
/// of its Gauss points where the step means are integrated (the FMU), which the explicit method
/// takes from its own stages. One value for every run, so that the FMU and the library hand over at
/// the same instants. It also settles the tie that a short communication grid makes: at 0.1 ms the
/// explicit method takes two steps a point (its stability limit and the landing) and the stiff one
/// takes one, and the explicit method keeps it.
pub const STIFF_STEP_COST: f64 = 2.0 + 1.0 / 3.0;
/// Accepted steps of a stretch, after which the active method hands back for a look: few enough to
/// turn back early (a failed trial costs as many stiff steps), as many as a decision takes.
pub const STRETCH_STEPS: u64 = 8;
/// Accepted steps a mean is taken over before a decision.
const EVIDENCE_STEPS: u64 = STRETCH_STEPS;
/// Explicit steps before the first trial of the stiff method, and the longest wait after failed ones.
const FIRST_WAIT_STEPS: u64 = 64;
const LONGEST_WAIT_STEPS: u64 = 1 << 16;

/// What the switch has seen; saved with a run's state so that a rolled-back run decides alike.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MethodSwitch {
    /// Whether the stiff method runs now.
    pub stiff: bool,
    /// Accepted steps and time they covered since the active method's last decision.
    pub steps: u64,
    pub covered_s: f64,
    /// The explicit method's mean step when it last ran [s] (0 before it has been measured).
    pub explicit_mean_step_s: f64,
    /// Explicit steps still to take before the next trial of the stiff method.
    pub wait_steps: u64,
    /// The wait after the next failed trial.
    pub next_wait_steps: u64,
    /// The drive's (ω, ω̇) where the last stretch ended: a corner (a jump in either) starts the
    /// evidence afresh, since what the steps were before it says nothing of the steps after it.
    pub line_end: Option<[f64; 2]>,
}

impl Default for MethodSwitch {
    fn default() -> Self {
        Self::new()
    }
}

impl MethodSwitch {
    /// Explicit first: nothing is known of the solution yet.
    pub fn new() -> Self {
        Self {
            stiff: false,
            steps: 0,
            covered_s: 0.0,
            explicit_mean_step_s: 0.0,
            wait_steps: FIRST_WAIT_STEPS,
            next_wait_steps: 2 * FIRST_WAIT_STEPS,
            line_end: None,
        }
    }

    /// A run goes on from a point where the drive's line is `line` = (ω, ω̇). At a corner (another
    /// line than where the last stretch ended: a ramp begins or ends, the input jumps) the bearing
    /// modes are struck and ring, which is the explicit method's part, so it takes over at once and
    /// the trials of the stiff method start again from the first wait; what the steps were before
    /// the corner says nothing of the steps after it.
    /// Returns whether the stiff method was running and the explicit one takes over.
    pub fn go_on(&mut self, line: [f64; 2]) -> bool {
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0);
        let corner = self.line_end.is_some_and(|end| !(same(end[0], line[0]) && same(end[1], line[1])));
        if !corner {
            return false;
        }
        let was_stiff = self.stiff;
        self.restart();
        self.stiff = false;
        self.wait_steps = FIRST_WAIT_STEPS;
        self.next_wait_steps = 2 * FIRST_WAIT_STEPS;
        was_stiff
    }

    /// The last stretch ended where the drive's line is `line`.
    pub fn ended_at(&mut self, line: [f64; 2]) {
        self.line_end = Some(line);
    }

    /// Checks a switch that came from outside (a deserialized FMU state).
    pub fn validate(&self) -> Result<(), String> {
        if !(self.covered_s.is_finite() && self.covered_s >= 0.0) {
            return Err(format!("switch: covered time {} s: allowed finite, ≥ 0", self.covered_s));
        }
        if !(self.explicit_mean_step_s.is_finite() && self.explicit_mean_step_s >= 0.0) {
            return Err(format!("switch: explicit mean step {} s: allowed finite, ≥ 0", self.explicit_mean_step_s));
        }
        if let Some(line) = self.line_end.filter(|l| !l.iter().all(|v| v.is_finite())) {
            return Err(format!("switch: drive line {line:?}: allowed finite"));
        }
        Ok(())
    }

    /// Records a stretch the active method ran: `steps` accepted steps covering `covered_s`, in an
    /// advance over `span_s` (the interval to the next point the run must land on, which caps every
    /// step). Returns the proposed step to start the other method with when it is switched to now
    /// (the stiff one starts at the step that would make it worthwhile), or None to go on as before.
    pub fn record(&mut self, steps: u64, covered_s: f64, span_s: f64) -> Option<f64> {
        self.steps += steps;
        self.covered_s += covered_s;
        if self.steps < EVIDENCE_STEPS {
            return None;
        }
        let mean = self.covered_s / self.steps as f64;
        if self.stiff {
            if mean >= STIFF_STEP_COST * self.explicit_mean_step_s {
                // Worth it: the trial succeeded, so the next wait after a failure starts afresh.
                self.next_wait_steps = 2 * FIRST_WAIT_STEPS;
                self.restart();
                return None;
            }
            self.stiff_failed();
            return Some(self.explicit_mean_step_s);
        }
        // The explicit mean of the latest evidence: the one the stiff method must beat.
        self.explicit_mean_step_s = mean;
        self.wait_steps = self.wait_steps.saturating_sub(self.steps);
        self.restart();
        if self.wait_steps > 0 {
            return None;
        }
        // Points closer together than the step the stiff method must beat the explicit mean by (a
        // master's 0.1 ms grid) cap its steps below it: such a trial cannot pay, so it is not made,
        // and the next look waits as after a failed one.
        if span_s < STIFF_STEP_COST * mean {
            self.stiff_failed();
            return None;
        }
        self.stiff = true;
        Some(1.5 * STIFF_STEP_COST * mean)
    }

    /// The stiff method gave up (its step fell below the floor or its state diverged, as across a
    /// ball's loss of contact): the explicit method goes on from where the stiff one stopped, and the
    /// next trial waits as after any failed one.
    pub fn stiff_failed(&mut self) {
        self.stiff = false;
        self.wait_steps = self.next_wait_steps;
        self.next_wait_steps = (2 * self.next_wait_steps).min(LONGEST_WAIT_STEPS);
        self.restart();
    }

    fn restart(&mut self) {
        self.steps = 0;
        self.covered_s = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stiff_method_that_beats_the_cost_ratio_stays_and_one_that_does_not_goes_back() {
        let mut s = MethodSwitch::new();
        // Explicit at 0.35 ms: no trial before the wait is over.
        let e = EVIDENCE_STEPS;
        assert_eq!(s.record(FIRST_WAIT_STEPS - e, (FIRST_WAIT_STEPS - e) as f64 * 3.5e-4, f64::INFINITY), None);
        assert!(!s.stiff && s.wait_steps == e);
        let start = s.record(e, e as f64 * 3.5e-4, f64::INFINITY).expect("the wait is over: a trial");
        assert!(s.stiff && (start - 1.5 * STIFF_STEP_COST * 3.5e-4).abs() < 1e-15);
        // Stiff steps of 0.5 ms do not pay for their cost (2⅓ × 0.35 ms): back, and twice the wait.
        assert_eq!(s.record(e, e as f64 * 5e-4, f64::INFINITY), Some(3.5e-4));
        assert!(!s.stiff && s.wait_steps == 2 * FIRST_WAIT_STEPS);
        assert_eq!(s.record(2 * FIRST_WAIT_STEPS - e, (2 * FIRST_WAIT_STEPS - e) as f64 * 3.5e-4, f64::INFINITY), None);
        assert!(s.record(e, e as f64 * 3.5e-4, f64::INFINITY).is_some() && s.stiff);
        // 10 ms steps do: it stays stiff for as long as they last, and a failure later waits the first
        // wait's double again, not the grown one.
        for _ in 0..5 {
            assert_eq!(s.record(EVIDENCE_STEPS, EVIDENCE_STEPS as f64 * 1e-2, f64::INFINITY), None);
            assert!(s.stiff);
        }
        assert_eq!(s.record(EVIDENCE_STEPS, EVIDENCE_STEPS as f64 * 1e-4, f64::INFINITY), Some(3.5e-4));
        assert_eq!(s.wait_steps, 2 * FIRST_WAIT_STEPS);
    }

    /// On a grid of 0.1 ms communication points an explicit method at its 70 µs stability limit takes
    /// two steps a point (mean 50 µs), the stiff one a single step (100 µs): the explicit one keeps
    /// the run, and a stiff method with three times the explicit mean takes it.
    #[test]
    fn one_stiff_step_against_two_explicit_ones_stays_explicit() {
        let after_trial = |stiff_mean_s: f64| {
            let mut s = MethodSwitch { stiff: true, explicit_mean_step_s: 5e-5, wait_steps: 0, ..MethodSwitch::new() };
            s.record(EVIDENCE_STEPS, EVIDENCE_STEPS as f64 * stiff_mean_s, f64::INFINITY);
            s.stiff
        };
        assert!(!after_trial(1e-4), "a tie at twice the explicit mean");
        assert!(after_trial(1.5e-4), "three times the explicit mean pays");
    }

    /// Points 0.1 ms apart cap every step at 0.1 ms: against an explicit mean of 0.1 ms (one step a
    /// point) the stiff method could at best tie, so no trial is made and the wait doubles as after
    /// a failed one; 1 ms apart leaves it room, and the trial starts.
    #[test]
    fn no_trial_where_the_points_leave_the_stiff_method_no_room_to_pay() {
        let ready = || MethodSwitch { explicit_mean_step_s: 1e-4, wait_steps: 0, ..MethodSwitch::new() };
        let mut s = ready();
        assert_eq!(s.record(EVIDENCE_STEPS, EVIDENCE_STEPS as f64 * 1e-4, 1e-4), None);
        assert!(!s.stiff && s.wait_steps == 2 * FIRST_WAIT_STEPS && s.next_wait_steps == 4 * FIRST_WAIT_STEPS);
        // Just short of the cost ratio is still no room; at it, the trial is worth making.
        let mut s = ready();
        assert_eq!(s.record(EVIDENCE_STEPS, EVIDENCE_STEPS as f64 * 1e-4, (STIFF_STEP_COST * 1e-4).next_down()), None);
        let mut s = ready();
        assert!(s.record(EVIDENCE_STEPS, EVIDENCE_STEPS as f64 * 1e-4, STIFF_STEP_COST * 1e-4).is_some() && s.stiff);
        let mut s = ready();
        assert!(s.record(EVIDENCE_STEPS, EVIDENCE_STEPS as f64 * 1e-4, 1e-3).is_some() && s.stiff);
    }

    #[test]
    fn failed_trials_wait_twice_as_long_each_time_up_to_a_bound() {
        let mut s = MethodSwitch::new();
        let mut waits = Vec::new();
        for _ in 0..20 {
            let wait = s.wait_steps;
            waits.push(wait);
            assert!(s.record(wait, wait as f64 * 1e-4, f64::INFINITY).is_some() && s.stiff);
            assert!(s.record(EVIDENCE_STEPS, EVIDENCE_STEPS as f64 * 1e-4, f64::INFINITY).is_some() && !s.stiff);
        }
        assert!(waits.windows(2).all(|w| w[1] == (2 * w[0]).min(LONGEST_WAIT_STEPS)), "{waits:?}");
        assert_eq!(*waits.last().unwrap(), LONGEST_WAIT_STEPS);
    }

    #[test]
    fn a_corner_of_the_drive_hands_over_to_the_explicit_method_and_a_smooth_line_does_not() {
        let mut s = MethodSwitch { stiff: true, explicit_mean_step_s: 2.4e-4, wait_steps: 0, next_wait_steps: 1024, ..MethodSwitch::new() };
        // Seven long stiff steps at rest, not yet a decision.
        assert_eq!(s.record(EVIDENCE_STEPS - 1, 0.14, f64::INFINITY), None);
        s.ended_at([0.0, 0.0]);
        // The same line goes on (a held input, a new communication step): nothing changes.
        assert!(!s.go_on([0.0, 0.0]));
        assert!(s.stiff && s.steps == EVIDENCE_STEPS - 1);
        // A ramp begins: explicit at once, its evidence fresh, the trials from the first wait.
        assert!(s.go_on([0.0, 75.0]));
        assert!(!s.stiff && s.steps == 0 && s.wait_steps == FIRST_WAIT_STEPS && s.next_wait_steps == 2 * FIRST_WAIT_STEPS);
        // So does a jump in speed on a level line.
        let mut jump = MethodSwitch { stiff: true, line_end: Some([0.75, 0.0]), ..MethodSwitch::new() };
        assert!(jump.go_on([0.75 + 1e-6, 0.0]) && !jump.stiff);
        // An explicit run at a corner stays explicit and says so.
        assert!(!jump.go_on([0.0, 0.0]) && !jump.stiff);
    }
}
