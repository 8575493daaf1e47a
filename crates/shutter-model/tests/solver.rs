//! The integrators (`shutter_model::numerics::solver`) on problems whose solutions are known exactly, apart from
//! the shutter: quadratures a Runge–Kutta method must integrate exactly, the orders of its local
//! errors, the error control's scaling with the tolerance, sampling, landing on requested times,
//! the controller state, and the failures it must report.

use shutter_model::numerics::solver::{ControllerState, DormandPrince, OdeSystem, Rk4, SampleClock, SolverError, SolverStats};

/// y' = p'(t) for a polynomial p: the solution is p itself, so a step is a quadrature rule.
struct Quadrature {
    /// Coefficients of p (constant first).
    coefficients: Vec<f64>,
}

impl Quadrature {
    fn of_degree(degree: usize) -> Self {
        // Distinct, non-trivial coefficients so no term can cancel another.
        Self { coefficients: (0..=degree).map(|k| 1.0 + 0.37 * k as f64).collect() }
    }

    fn value(&self, t: f64) -> f64 {
        self.coefficients.iter().rev().fold(0.0, |acc, c| acc * t + c)
    }
}

impl OdeSystem<1> for Quadrature {
    fn derivative(&self, t: f64, _y: &[f64; 1], dydt: &mut [f64; 1]) {
        dydt[0] = self.coefficients.iter().enumerate().skip(1).map(|(k, c)| k as f64 * c * t.powi(k as i32 - 1)).sum();
    }
}

/// x'' = −x³ + cos t (a forced Duffing oscillator): nonlinear and non-autonomous, so every
/// elementary differential up to the method's order enters its local error.
struct Duffing;

impl OdeSystem<2> for Duffing {
    fn derivative(&self, t: f64, y: &[f64; 2], dydt: &mut [f64; 2]) {
        dydt[0] = y[1];
        dydt[1] = -y[0].powi(3) + t.cos();
    }
}

/// x'' = −x: x = cos t from (1, 0).
struct Oscillator;

impl OdeSystem<2> for Oscillator {
    fn derivative(&self, _t: f64, y: &[f64; 2], dydt: &mut [f64; 2]) {
        dydt[0] = y[1];
        dydt[1] = -y[0];
    }
}

fn no_samples(_: f64, _: &[f64; 2]) {}

/// A Dormand–Prince solver that takes steps of `h`: the error control out of the way (any error is
/// within a tolerance of 1e30) and `h` proposed as the first step.
fn fixed_steps<const N: usize>(h: f64) -> DormandPrince<N> {
    let mut solver = DormandPrince::<N>::new(0.0, [1e30; N], h);
    solver.set_controller_state(ControllerState { proposed_step_s: h, previous_error: 1e-4 });
    solver
}

/// One Dormand–Prince step of exactly `h` from (t0, y0).
fn one_step<const N: usize, S: OdeSystem<N>>(sys: &S, t0: f64, y0: [f64; N], h: f64) -> [f64; N] {
    let mut solver = fixed_steps::<N>(h);
    let (mut t, mut y) = (t0, y0);
    solver.advance(sys, &mut t, &mut y, t0 + h, None, &mut |_, _| {}).unwrap();
    assert_eq!((solver.stats.steps, solver.stats.rejected), (1, 0), "one step");
    y
}

/// RK4 with steps of at most `max_step` from (t0, y0) to `t_end`, where it must land exactly.
fn rk4<const N: usize, S: OdeSystem<N>>(sys: &S, t0: f64, y0: [f64; N], t_end: f64, max_step: f64) -> ([f64; N], SolverStats) {
    let mut solver = Rk4::<N>::new(max_step);
    let (mut t, mut y) = (t0, y0);
    solver.advance(sys, &mut t, &mut y, t_end, None, &mut |_, _| {}).unwrap();
    assert_eq!(t, t_end, "RK4 lands on the end");
    (y, solver.stats)
}

/// The Duffing solution from (t0, y0) over h, by RK4 with 20 000 substeps: its error, h⁵·(h/20000)⁴,
/// is far below what the tests compare.
fn duffing_reference(t0: f64, y0: [f64; 2], h: f64) -> [f64; 2] {
    rk4(&Duffing, t0, y0, t0 + h, h / 20_000.0).0
}

fn distance(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// For y' = p'(t) a step is a quadrature of p': Dormand–Prince's weights and nodes are exact for
/// integrands of degree ≤ 4, RK4's (Simpson's rule) for degree ≤ 3, and neither beyond.
#[test]
fn dormand_prince_integrates_quartics_exactly_and_rk4_cubics() {
    for (degree, exact_for_dp, exact_for_rk4) in [(4, true, true), (5, true, false), (6, false, false)] {
        let p = Quadrature::of_degree(degree);
        let (t0, h) = (0.3, 0.7);
        let exact = p.value(t0 + h);
        let dp = one_step(&p, t0, [p.value(t0)], h)[0];
        assert_eq!((dp - exact).abs() <= 1e-14 * exact.abs(), exact_for_dp, "p of degree {degree}: DP gives {dp}, exact {exact}");
        let (y, _) = rk4(&p, t0, [p.value(t0)], t0 + h, h);
        assert_eq!((y[0] - exact).abs() <= 1e-14 * exact.abs(), exact_for_rk4, "p of degree {degree}: RK4 gives {}, exact {exact}", y[0]);
    }
}

#[test]
fn the_local_errors_have_the_orders_of_the_methods() {
    let (t0, y0) = (0.4, [0.8, -0.3]);
    let local = |h: f64| distance(&one_step(&Duffing, t0, y0, h), &duffing_reference(t0, y0, h));
    // Fifth-order solution: local error O(h⁶), halving h divides it by 64.
    let (coarse, fine) = (local(0.2), local(0.1));
    let ratio = coarse / fine;
    assert!((48.0..84.0).contains(&ratio), "DP local errors {coarse:e}, {fine:e}: ratio {ratio} (64 for order 5)");

    let rk4_local = |h: f64| distance(&rk4(&Duffing, t0, y0, t0 + h, h).0, &duffing_reference(t0, y0, h));
    let ratio = rk4_local(0.2) / rk4_local(0.1);
    assert!((24.0..42.0).contains(&ratio), "RK4 local error ratio {ratio} (32 for order 4)");
}

#[test]
fn rk4_converges_at_fourth_order_and_lands_exactly_on_the_end() {
    let error = |h: f64| {
        let (y, stats) = rk4(&Oscillator, 0.0, [1.0, 0.0], 10.0, h);
        // 10/h steps, rounded up so that none is longer than h, four evaluations each.
        let steps = (10.0 / h - 1e-9).ceil() as u64;
        assert_eq!((stats.steps, stats.evaluations), (steps, 4 * steps), "h = {h}");
        distance(&y, &[10f64.cos(), -10f64.sin()])
    };
    let ratio = error(0.03) / error(0.015);
    assert!((14.0..18.0).contains(&ratio), "RK4 global error ratio {ratio} (16 for order 4)");
    assert!(error(0.003) < 1e-9);
    // A span that is a whole number of steps takes exactly that many, not one more for round-off.
    error(0.5);
    error(0.25);

    // Many steps of a time-dependent problem: each starts at its own time (Simpson's rule on each
    // step integrates a cubic p' exactly, from any start).
    let p = Quadrature::of_degree(4);
    let (y, stats) = rk4(&p, 0.3, [p.value(0.3)], 1.3, 0.1);
    assert_eq!(stats.steps, 10);
    assert!((y[0] - p.value(1.3)).abs() <= 1e-13 * p.value(1.3), "RK4 over ten steps: {} against {}", y[0], p.value(1.3));
}

/// Error per step held to the tolerance by an estimate of order 4 (error ∝ h⁵): the number of
/// steps grows as tol^(−1/5), ten times for 1e5 in tolerance, and the global error follows the
/// tolerance.
#[test]
fn the_adaptive_step_count_and_error_follow_the_tolerance() {
    let run = |tol: f64| {
        let mut s = DormandPrince::<2>::new(tol, [tol; 2], 10.0);
        let (mut t, mut y) = (0.0, [1.0, 0.0]);
        s.advance(&Oscillator, &mut t, &mut y, 20.0, None, &mut no_samples).unwrap();
        assert_eq!(t, 20.0);
        (s.stats, distance(&y, &[20f64.cos(), -20f64.sin()]))
    };
    let (loose, loose_error) = run(1e-5);
    let (tight, tight_error) = run(1e-10);
    let ratio = tight.steps as f64 / loose.steps as f64;
    assert!((7.0..14.0).contains(&ratio), "{} steps at 1e-5, {} at 1e-10: ratio {ratio} (10 for tol^(-1/5))", loose.steps, tight.steps);
    assert!(loose_error < 1e-3 && tight_error < 1e-8, "global errors {loose_error:e} at 1e-5, {tight_error:e} at 1e-10");
    assert!(tight_error < 1e-3 * loose_error, "the error falls with the tolerance: {loose_error:e} → {tight_error:e}");
    // A smooth problem started well: almost every step is accepted, six evaluations each (FSAL)
    // plus the start's two.
    for s in [loose, tight] {
        assert!(s.rejected <= 2, "{} rejected steps", s.rejected);
        assert_eq!(s.evaluations, 6 * (s.steps + s.rejected) + 2, "{s:?}");
    }
}

/// Samples land on origin + k·interval exactly, carry the dense output (of fourth order, within the
/// tolerance), and do not shorten the steps: the end state is the one of an unsampled run, bit for bit.
#[test]
fn samples_come_from_the_dense_output_and_leave_the_steps_alone() {
    let tol = 1e-9;
    let run = |clock: Option<&mut SampleClock>, samples: &mut Vec<(f64, [f64; 2])>| {
        let mut s = DormandPrince::<2>::new(tol, [tol; 2], 10.0);
        let (mut t, mut y) = (0.0, [1.0, 0.0]);
        s.advance(&Oscillator, &mut t, &mut y, 7.0, clock, &mut |t, y| samples.push((t, *y))).unwrap();
        (y, s.stats)
    };
    let mut samples = Vec::new();
    let mut clock = SampleClock::new(0.0, 0.01);
    let (sampled_end, sampled_stats) = run(Some(&mut clock), &mut samples);
    let (plain_end, plain_stats) = run(None, &mut Vec::new());
    assert_eq!(sampled_end, plain_end);
    assert_eq!(sampled_stats, plain_stats);
    assert_eq!(samples.len(), 701, "0, 0.01, …, 7.0");
    assert!(plain_stats.steps < 200, "steps several sample intervals long: {} steps", plain_stats.steps);
    for (k, (t, y)) in samples.iter().enumerate() {
        assert_eq!(*t, k as f64 * 0.01, "sample {k}");
        assert!(distance(y, &[t.cos(), -t.sin()]) < 1e-7, "sample at {t}: {y:?}");
    }
    assert_eq!(clock.index, 701);

    // The same with fixed steps: RK4 stops on each sample instead.
    let mut rk4_samples = Vec::new();
    let mut clock = SampleClock::new(0.0, 0.05);
    let mut s = Rk4::<2>::new(0.02);
    let (mut t, mut y) = (0.0, [1.0, 0.0]);
    s.advance(&Oscillator, &mut t, &mut y, 1.0, Some(&mut clock), &mut |t, y| rk4_samples.push((t, *y))).unwrap();
    assert_eq!(rk4_samples.len(), 21);
    // Twenty sample intervals of 0.05 s, each in three steps of at most 0.02 s, and no empty step
    // for the sample at the start.
    assert_eq!(s.stats.steps, 60);
    for (k, (t, y)) in rk4_samples.iter().enumerate() {
        assert_eq!(*t, k as f64 * 0.05);
        assert!(distance(y, &[t.cos(), -t.sin()]) < 1e-7, "RK4 sample at {t}");
    }
}

/// The dense output between the step's ends is a fourth-order interpolant: on one long step of a
/// quadrature its error falls by 2⁵ when the step halves, and it is exact for a cubic solution.
#[test]
fn the_dense_output_is_of_fourth_order_between_the_steps_ends() {
    let dense_error = |p: &Quadrature, h: f64| {
        let mut s = fixed_steps::<1>(h);
        let mut clock = SampleClock::new(0.0, h / 8.0);
        let (mut t, mut y) = (0.0, [p.value(0.0)]);
        let mut worst: f64 = 0.0;
        s.advance(p, &mut t, &mut y, h, Some(&mut clock), &mut |t, y| worst = worst.max((y[0] - p.value(t)).abs())).unwrap();
        assert_eq!((clock.index, s.stats.steps), (9, 1));
        worst
    };
    assert!(dense_error(&Quadrature::of_degree(3), 0.8) < 1e-14, "a cubic");
    // Fourth order: a quartic solution too is interpolated exactly, by the correction term d₄ of the
    // continuous extension (the Hermite cubic alone would miss it).
    assert!(dense_error(&Quadrature::of_degree(4), 0.8) < 1e-14, "a quartic: {:e}", dense_error(&Quadrature::of_degree(4), 0.8));
    let quintic = Quadrature::of_degree(5);
    let ratio = dense_error(&quintic, 0.8) / dense_error(&quintic, 0.4);
    assert!((24.0..40.0).contains(&ratio), "dense output error ratio {ratio} (32 for order 4)");
}

#[test]
fn a_sample_clock_counts_from_its_origin_and_stops_at_its_limit() {
    let mut clock = SampleClock::new(2.0, 0.1);
    assert_eq!(clock.next(), 2.0);
    clock.index = 30;
    assert_eq!(clock.next(), 2.0 + 30.0 * 0.1, "computed from the index, not summed");
    clock.limit_s = 5.0;
    assert_eq!(clock.next(), f64::INFINITY, "a sample on the limit is left to the next interval");
    clock.index = 29;
    assert_eq!(clock.next(), 2.0 + 29.0 * 0.1);
}

/// Many short calls, as a co-simulation master makes them, cost about what one long call does: the
/// proposed step survives each call, and a call that ends a sliver past the last one does not
/// collapse it.
#[test]
fn the_step_proposal_survives_short_calls_and_slivers() {
    let tol = 1e-8;
    let mut one = DormandPrince::<2>::new(tol, [tol; 2], 10.0);
    let (mut t, mut y) = (0.0, [1.0, 0.0]);
    one.advance(&Oscillator, &mut t, &mut y, 10.0, None, &mut no_samples).unwrap();

    let mut many = DormandPrince::<2>::new(tol, [tol; 2], 10.0);
    let (mut t, mut y) = (0.0, [1.0, 0.0]);
    for k in 1..=10 {
        many.advance(&Oscillator, &mut t, &mut y, k as f64, None, &mut no_samples).unwrap();
        // A sliver of a few ulps, as rounding in a master's time arithmetic makes them.
        many.advance(&Oscillator, &mut t, &mut y, k as f64 * (1.0 + 4.0 * f64::EPSILON), None, &mut no_samples).unwrap();
    }
    assert!(distance(&y, &[t.cos(), -t.sin()]) < 1e-6);
    // Each call ends on its own time with a shortened step and each sliver is a step of its own: at
    // most two more per call than the single run (a proposal collapsed to a sliver would take some
    // twenty steps to grow back, each time).
    assert!(many.stats.steps <= one.stats.steps + 40, "{} steps in 20 calls, {} in one", many.stats.steps, one.stats.steps);
}

/// Restoring the controller's state continues a run bit-identically: what an FMU state restore needs.
#[test]
fn the_controller_state_restores_a_run_bit_identically() {
    let tol = 1e-9;
    let mut first = DormandPrince::<2>::new(tol, [tol; 2], 10.0);
    let (mut t, mut y) = (0.0, [0.8, -0.3]);
    first.advance(&Duffing, &mut t, &mut y, 3.0, None, &mut no_samples).unwrap();
    let (t_saved, y_saved, controller) = (t, y, first.controller_state());
    first.advance(&Duffing, &mut t, &mut y, 6.0, None, &mut no_samples).unwrap();

    let mut second = DormandPrince::<2>::new(tol, [tol; 2], 10.0);
    second.set_controller_state(controller);
    let (mut t2, mut y2) = (t_saved, y_saved);
    second.advance(&Duffing, &mut t2, &mut y2, 6.0, None, &mut no_samples).unwrap();
    assert_eq!((t2, y2), (t, y));

    // Without it the steps differ (the proposal starts afresh), which is why it is saved.
    let mut fresh = DormandPrince::<2>::new(tol, [tol; 2], 10.0);
    let (mut t3, mut y3) = (t_saved, y_saved);
    fresh.advance(&Duffing, &mut t3, &mut y3, 6.0, None, &mut no_samples).unwrap();
    assert_ne!(y3, y, "a fresh controller takes other steps");
}

/// x' = x², x(0) = 1: x = 1/(1 − t) leaves every bound before t = 1.
struct BlowUp;

impl OdeSystem<1> for BlowUp {
    fn derivative(&self, _t: f64, y: &[f64; 1], dydt: &mut [f64; 1]) {
        dydt[0] = y[0] * y[0];
    }
}

/// The same, declared inadmissible beyond x = 100 (as the shutter declares a shaft out of its races).
struct Bounded;

impl OdeSystem<1> for Bounded {
    fn derivative(&self, t: f64, y: &[f64; 1], dydt: &mut [f64; 1]) {
        BlowUp.derivative(t, y, dydt)
    }

    fn admissible(&self, y: &[f64; 1]) -> Result<(), String> {
        if y[0] > 100.0 {
            Err(format!("x = {} beyond 100", y[0]))
        } else {
            Ok(())
        }
    }
}

#[test]
fn failures_are_reported_and_the_state_stays_at_the_last_good_step() {
    // Adaptive: the step shrinks towards the singularity until it falls below the floor.
    let mut s = DormandPrince::<1>::new(1e-9, [1e-9], 0.1);
    let (mut t, mut y) = (0.0, [1.0]);
    let e = s.advance(&BlowUp, &mut t, &mut y, 2.0, None, &mut |_, _| {}).unwrap_err();
    assert!(matches!(e, SolverError::StepTooSmall { .. } | SolverError::NonFinite { .. }), "{e}");
    assert!(t < 1.0 && y[0].is_finite() && y[0] > 1e6, "stopped at t = {t}, x = {}", y[0]);

    // Fixed steps: the state turns non-finite, and the last finite one is kept.
    let mut s = Rk4::<1>::new(0.3);
    let (mut t, mut y) = (0.0, [1.0]);
    let e = s.advance(&BlowUp, &mut t, &mut y, 2.0, None, &mut |_, _| {}).unwrap_err();
    let SolverError::NonFinite { t_s, step_s } = e else { panic!("{e}") };
    assert!(y[0].is_finite() && step_s <= 0.3, "kept x = {}", y[0]);
    assert!((t + step_s - t_s).abs() <= 1e-12, "kept t = {t}: the failed step of {step_s} s from there ended at {t_s}");
    assert_eq!(s.stats.steps, (t / step_s).round() as u64 + 1, "the steps before it, and the one that failed");

    // The system's own bound stops both, with its reason, at the last admissible state.
    for adaptive in [true, false] {
        let (mut t, mut y) = (0.0, [1.0]);
        let e = if adaptive {
            DormandPrince::<1>::new(1e-9, [1e-9], 0.1).advance(&Bounded, &mut t, &mut y, 2.0, None, &mut |_, _| {})
        } else {
            Rk4::<1>::new(1e-3).advance(&Bounded, &mut t, &mut y, 2.0, None, &mut |_, _| {})
        }
        .unwrap_err();
        // Only a fixed step is blamed on the step: an error-controlled one follows the solution.
        assert_eq!(e.to_string().contains("solver.method = rk4"), !adaptive, "{e}");
        let SolverError::Diverged { t_s, reason, .. } = e else { panic!("{e}") };
        assert!(
            reason.contains("beyond 100") && y[0] <= 100.0 && t < t_s && t_s < 1.0,
            "adaptive {adaptive}: kept x = {} at {t}, failed at {t_s}",
            y[0]
        );
    }

    // An end before the start, or not finite, is refused and changes nothing.
    for end in [-1.0, f64::NAN, f64::INFINITY] {
        let (mut t, mut y) = (0.5, [2.0]);
        let e = DormandPrince::<1>::new(1e-9, [1e-9], 0.1).advance(&BlowUp, &mut t, &mut y, end, None, &mut |_, _| {}).unwrap_err();
        assert!(matches!(e, SolverError::BadInterval { .. }), "{e}");
        let e = Rk4::<1>::new(0.1).advance(&BlowUp, &mut t, &mut y, end, None, &mut |_, _| {}).unwrap_err();
        assert!(matches!(e, SolverError::BadInterval { .. }), "{e}");
        assert_eq!((t, y), (0.5, [2.0]));
    }
}

/// An interval of length zero takes no step, but a sample due at that time is emitted.
#[test]
fn an_empty_interval_takes_no_step_and_emits_a_due_sample() {
    let mut s = DormandPrince::<2>::new(1e-9, [1e-9; 2], 0.1);
    let mut clock = SampleClock::new(0.0, 0.1);
    let mut emitted = Vec::new();
    let (mut t, mut y) = (0.0, [1.0, 0.0]);
    s.advance(&Oscillator, &mut t, &mut y, 0.0, Some(&mut clock), &mut |t, y| emitted.push((t, *y))).unwrap();
    assert_eq!(emitted, vec![(0.0, [1.0, 0.0])]);
    assert_eq!(clock.index, 1, "the emitted sample is counted: the next is 0.1 s");
    assert_eq!((s.stats.steps, s.stats.evaluations), (0, 0));
}

/// x' = −x in every one of N components.
struct Decay;

impl<const N: usize> OdeSystem<N> for Decay {
    fn derivative(&self, _t: f64, y: &[f64; N], dydt: &mut [f64; N]) {
        for i in 0..N {
            dydt[i] = -y[i];
        }
    }
}

/// The error norm is the root mean square over the components: the same equation written once or
/// four times over takes the same steps to the same result.
#[test]
fn the_error_norm_is_a_mean_over_the_components() {
    let tol = 1e-7;
    let mut one = DormandPrince::<1>::new(tol, [tol], 10.0);
    let (mut t, mut y1) = (0.0, [1.0]);
    one.advance(&Decay, &mut t, &mut y1, 5.0, None, &mut |_, _| {}).unwrap();
    let mut four = DormandPrince::<4>::new(tol, [tol; 4], 10.0);
    let (mut t, mut y4) = (0.0, [1.0; 4]);
    four.advance(&Decay, &mut t, &mut y4, 5.0, None, &mut |_, _| {}).unwrap();
    assert_eq!(one.stats, four.stats);
    assert_eq!(y4, [y1[0]; 4]);
    assert!((y1[0] - (-5f64).exp()).abs() < 1e-6 * (-5f64).exp().max(tol));
}

/// The first step is guessed from the derivative's scale (Hairer's starting-step rule): a fresh
/// solver costs no rejected step and at most six more steps than one started with the step a
/// settled run proposes, on a state of order one, on one that starts at zero, and with a purely
/// relative tolerance.
#[test]
fn the_first_step_is_guessed_close_to_the_settled_one() {
    fn compare<const N: usize, S: OdeSystem<N>>(what: &str, sys: &S, y0: [f64; N], atol: f64, rtol: f64, end: f64) {
        let run = |solver: &mut DormandPrince<N>| {
            let (mut t, mut y) = (0.0, y0);
            solver.advance(sys, &mut t, &mut y, end, None, &mut |_, _| {}).unwrap();
            solver.stats
        };
        let mut fresh = DormandPrince::<N>::new(rtol, [atol; N], 10.0);
        let cold = run(&mut fresh);
        let mut warm = DormandPrince::<N>::new(rtol, [atol; N], 10.0);
        warm.set_controller_state(fresh.controller_state());
        let settled = run(&mut warm);

        assert_eq!(cold.rejected, 0, "{what}: a fresh start rejected steps: {cold:?}");
        // The guess errs on the small side by design; growing from it (at most 5× a step) costs
        // five steps on all three (measured); a guess 100× smaller would cost three more.
        assert!(cold.steps <= settled.steps + 6, "{what}: {} steps from a fresh start, {} from a settled one", cold.steps, settled.steps);
    }
    compare("oscillator", &Oscillator, [1.0, 0.0], 1e-8, 1e-8, 2.0 * std::f64::consts::PI);
    compare("from zero", &Oscillator, [0.0, 1.0], 1e-8, 1e-8, 2.0 * std::f64::consts::PI);
    compare("relative tolerance", &Decay, [1.0; 3], 1e-30, 1e-8, 1.0);
}

/// One step is the Dormand–Prince 5(4) tableau as published (Dormand & Prince 1980; Hairer, Nørsett
/// & Wanner, Table II.5.2), evaluated here by a plain loop over the Butcher matrix. The order test
/// cannot see every coefficient: the tableau's simplifying conditions (Σᵢ bᵢ aᵢ₂ = 0, …) cancel an
/// error in the second stage, its time included, to beyond fifth order.
#[test]
fn one_dormand_prince_step_is_the_published_tableau() {
    let c = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0];
    let a: [&[f64]; 6] = [
        &[],
        &[1.0 / 5.0],
        &[3.0 / 40.0, 9.0 / 40.0],
        &[44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
        &[19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0],
        &[9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0],
    ];
    let b = [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0];
    let (t0, y0, h) = (0.4, [0.8, -0.3], 0.35);
    let mut k = [[0.0; 2]; 6];
    for i in 0..6 {
        let mut stage = y0;
        for (j, aij) in a[i].iter().enumerate() {
            for (s, kj) in stage.iter_mut().zip(k[j]) {
                *s += h * aij * kj;
            }
        }
        Duffing.derivative(t0 + c[i] * h, &stage, &mut k[i]);
    }
    let mut expected = y0;
    for (bi, ki) in b.iter().zip(k) {
        for (e, kv) in expected.iter_mut().zip(ki) {
            *e += h * bi * kv;
        }
    }
    let got = one_step(&Duffing, t0, y0, h);
    assert!(distance(&got, &expected) <= 1e-15 * expected[0].abs().max(expected[1].abs()), "step {got:?}, tableau {expected:?}");
}

/// x' = −20x, refusing to be evaluated below 0 (a NaN there, as a model outside its domain). With the
/// error control out of the way the step grows until a stage overshoots below 0: that step is retried
/// ten times shorter, counted as rejected, and the run goes on to the end, where x is the exact decay.
struct PositiveDecay;

impl OdeSystem<1> for PositiveDecay {
    fn derivative(&self, _t: f64, y: &[f64; 1], dydt: &mut [f64; 1]) {
        dydt[0] = if y[0] >= 0.0 { -20.0 * y[0] } else { f64::NAN };
    }
}

#[test]
fn a_step_that_turns_non_finite_is_retried_ten_times_shorter() {
    let mut solver = DormandPrince::<1>::new(1e-3, [1e30], 1.0);
    let (mut t, mut y) = (0.0, [1.0]);
    solver.advance(&PositiveDecay, &mut t, &mut y, 1.0, None, &mut |_, _| {}).unwrap();
    assert_eq!(t, 1.0);
    assert!(y[0] >= 0.0 && y[0] < 1e-3, "x(1) = {}, exactly e^−20 = 2e-9 (a loose tolerance)", y[0]);
    assert!(solver.stats.rejected >= 1, "no step was retried: {:?}", solver.stats);

    // A right-hand side that is never finite: the step is divided by 10 until it is below the floor
    // (1e-13 s here), each try counted, and the run stops there with the state untouched.
    struct Nowhere;
    impl OdeSystem<1> for Nowhere {
        fn derivative(&self, _t: f64, _y: &[f64; 1], dydt: &mut [f64; 1]) {
            dydt[0] = f64::NAN;
        }
    }
    let mut solver = DormandPrince::<1>::new(1e-6, [1e-6], 0.1);
    let (mut t, mut y) = (0.0, [1.0]);
    let e = solver.advance(&Nowhere, &mut t, &mut y, 1.0, None, &mut |_, _| {}).unwrap_err();
    let SolverError::NonFinite { step_s, .. } = e else { panic!("{e}") };
    assert!(step_s >= 1e-13 && step_s * 0.1 < 1e-13, "the last try was {step_s} s");
    let tries = (0.1 / step_s).log10().round() as u64 + 1;
    assert_eq!(solver.stats.rejected, tries, "every try from 0.1 s down to {step_s} s is a rejection");
    assert_eq!((t, y), (0.0, [1.0]));
}

/// A right-hand side with a jump the solver is not told about (x' = 0 before t = 0.5, 1 after): the
/// steps across it fail the error test and are counted as rejected; the result is still x(1) = 0.5,
/// to the few ppm a step that straddles the jump leaves in the error control's blind spot.
struct Jump;

impl OdeSystem<1> for Jump {
    fn derivative(&self, t: f64, _y: &[f64; 1], dydt: &mut [f64; 1]) {
        dydt[0] = if t < 0.5 { 0.0 } else { 1.0 };
    }
}

#[test]
fn steps_across_a_jump_are_rejected_and_counted() {
    let mut solver = DormandPrince::<1>::new(1e-8, [1e-8], 0.1);
    let (mut t, mut y) = (0.0, [0.0]);
    solver.advance(&Jump, &mut t, &mut y, 1.0, None, &mut |_, _| {}).unwrap();
    assert!((y[0] - 0.5).abs() <= 1e-5, "x(1) = {}", y[0]);
    let stats = solver.stats;
    assert!(stats.rejected >= 3, "the jump cost only {} rejections", stats.rejected);
    // Six evaluations per try, accepted or not, besides the first stage and the starting-step guess.
    assert_eq!(stats.evaluations, 2 + 6 * (stats.steps + stats.rejected), "{stats:?}");
}

/// A system that records the times it is evaluated at: the first is the start, the second the
/// starting-step guess's probe at t₀ + h₀, the third the second stage of the first step, at t₀ + h/5.
struct Recorded<S> {
    inner: S,
    times: std::cell::RefCell<Vec<f64>>,
}

impl<const N: usize, S: OdeSystem<N>> OdeSystem<N> for Recorded<S> {
    fn derivative(&self, t: f64, y: &[f64; N], dydt: &mut [f64; N]) {
        self.times.borrow_mut().push(t);
        self.inner.derivative(t, y, dydt);
    }
}

/// The starting step, by the rule of Hairer, Nørsett & Wanner (Solving ODEs I, §II.4, "starting
/// step size"), worked here from its definition: with sc = atol + rtol·|y₀| and RMS norms,
/// d₀ = ‖y₀/sc‖, d₁ = ‖f₀/sc‖, h₀ = 0.01·d₀/d₁ (1e-6 when either is below 1e-5, at most max_step), an
/// Euler probe f₁ = f(t₀ + h₀, y₀ + h₀f₀), d₂ = ‖(f₁ − f₀)/sc‖/h₀, h₁ = (0.01/max(d₁, d₂))^(1/5)
/// (max(1e-6, 1e-3·h₀) when both are ≤ 1e-15), and h = min(100·h₀, h₁, max_step).
fn starting_step<const N: usize, S: OdeSystem<N>>(sys: &S, t0: f64, y0: [f64; N], rtol: f64, atol: f64, max_step: f64) -> (f64, f64) {
    let rms = |v: [f64; N]| (v.iter().map(|x| x * x).sum::<f64>() / N as f64).sqrt();
    let sc: [f64; N] = std::array::from_fn(|i| atol + rtol * y0[i].abs());
    let mut f0 = [0.0; N];
    sys.derivative(t0, &y0, &mut f0);
    let (d0, d1) = (rms(std::array::from_fn(|i| y0[i] / sc[i])), rms(std::array::from_fn(|i| f0[i] / sc[i])));
    let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 }.min(max_step);
    let mut f1 = [0.0; N];
    sys.derivative(t0 + h0, &std::array::from_fn(|i| y0[i] + h0 * f0[i]), &mut f1);
    let d2 = rms(std::array::from_fn(|i| (f1[i] - f0[i]) / sc[i])) / h0;
    let d = d1.max(d2);
    let h1 = if d <= 1e-15 { (1e-3 * h0).max(1e-6) } else { (0.01 / d).powf(0.2) };
    (h0, (100.0 * h0).min(h1).min(max_step))
}

/// x' = 0: nothing moves, so the guess has nothing to go by and takes its floors.
struct Still;

impl OdeSystem<1> for Still {
    fn derivative(&self, _t: f64, _y: &[f64; 1], dydt: &mut [f64; 1]) {
        dydt[0] = 0.0;
    }
}

/// x' = −λx with λ = 50: the Euler probe sees the derivative change λ times faster than it is large
/// (d₂ = λ·d₁), so the second estimate, not the first, sets the step.
struct FastDecay;

impl OdeSystem<2> for FastDecay {
    fn derivative(&self, _t: f64, y: &[f64; 2], dydt: &mut [f64; 2]) {
        dydt[0] = -50.0 * y[0];
        dydt[1] = -50.0 * y[1];
    }
}

#[test]
fn the_starting_step_follows_the_published_rule() {
    fn check<const N: usize, S: OdeSystem<N>>(what: &str, sys: S, y0: [f64; N], rtol: f64, atol: f64, max_step: f64) {
        let t0 = 0.3;
        let (h0, h) = starting_step(&sys, t0, y0, rtol, atol, max_step);
        let recorded = Recorded { inner: sys, times: Default::default() };
        let mut solver = DormandPrince::<N>::new(rtol, [atol; N], max_step);
        let (mut t, mut y) = (t0, y0);
        solver.advance(&recorded, &mut t, &mut y, t0 + 1e3 * max_step, None, &mut |_, _| {}).unwrap();
        let times = recorded.times.borrow();
        let (probe, first) = (times[1] - t0, (times[2] - t0) / 0.2);
        assert!((probe - h0).abs() <= 1e-9 * h0, "{what}: probe at h₀ = {probe}, by the rule {h0}");
        assert!((first - h).abs() <= 1e-9 * h, "{what}: first step {first}, by the rule {h}");
    }
    check("forced Duffing", Duffing, [0.8, -0.3], 1e-6, 1e-6, 1.0);
    check("Duffing, tight", Duffing, [0.8, -0.3], 1e-10, 1e-12, 1.0);
    check("Duffing, capped by max_step", Duffing, [0.8, -0.3], 1e-2, 1e-2, 1e-3);
    check("oscillator from its rest point's neighbourhood", Oscillator, [1e-9, 0.0], 1e-8, 1e-3, 1.0);
    check("still", Still, [1.0], 1e-6, 1e-6, 1.0);
    check("fast decay: the probe's estimate decides", FastDecay, [1.0, -2.0], 1e-6, 1e-6, 1.0);
}

/// A run that ends on its sample grid keeps its last sample, though n·Δt rounds past the end
/// (23000 × 1e-4 = 2.3000000000000003 > 2.3), and it lands on the end exactly; a run that ends
/// between samples ends where it was asked to, not on the next sample.
#[test]
fn the_last_sample_on_the_grid_is_kept_and_the_run_ends_where_asked() {
    let (samples, interval_s) = (std::hint::black_box(23000.0), std::hint::black_box(1e-4));
    assert!(samples * interval_s > 2.3, "the premise: the grid's last point rounds past the end");
    let count = |adaptive: bool, t_end: f64| {
        let mut clock = SampleClock::new(0.0, 1e-4);
        let mut times = Vec::new();
        let (mut t, mut y) = (0.0, [1.0, 0.0]);
        let mut emit = |t: f64, _: &[f64; 2]| times.push(t);
        if adaptive {
            DormandPrince::<2>::new(1e-8, [1e-10; 2], 0.01).advance(&Oscillator, &mut t, &mut y, t_end, Some(&mut clock), &mut emit)
        } else {
            Rk4::<2>::new(1e-3).advance(&Oscillator, &mut t, &mut y, t_end, Some(&mut clock), &mut emit)
        }
        .unwrap();
        (times, t)
    };
    for adaptive in [false, true] {
        let (times, t) = count(adaptive, 2.3);
        assert_eq!(times.len(), 23001, "adaptive {adaptive}");
        assert_eq!(*times.last().unwrap(), 2.3, "adaptive {adaptive}: the last sample is at the end");
        assert_eq!(t, 2.3);
        // Between samples: no sample past the end, and the state is at the end.
        let (times, t) = count(adaptive, 0.00025);
        assert_eq!(times, [0.0, 1e-4, 2e-4], "adaptive {adaptive}");
        assert_eq!(t, 0.00025, "adaptive {adaptive}");
    }
}
