//! The Rosenbrock method RODAS4 (`shutter_model::numerics::rosenbrock`) and the linear algebra of its
//! stages (`numerics::linear`) on problems whose solutions are known: the quadratures and local
//! errors of a fourth-order method, a dense output of order 3, stiff problems an explicit method
//! cannot step over, the structured solve against the dense one, landing and sampling, the
//! controller state, and the failures it must report.

use nalgebra::{SMatrix, SVector};
use shutter_model::numerics::linear::{DenseJacobian, Jacobian, SecondOrderJacobian};
use shutter_model::numerics::rosenbrock::{Rosenbrock, StiffSystem};
use shutter_model::numerics::solver::{ControllerState, OdeSystem, Rk4, SampleClock, SolverError};

/// y' = p'(t) for a polynomial p: J = 0, so a step is a quadrature rule that uses ∂f/∂t.
struct Quadrature {
    coefficients: Vec<f64>,
}

impl Quadrature {
    fn of_degree(degree: usize) -> Self {
        Self { coefficients: (0..=degree).map(|k| 1.0 + 0.37 * k as f64).collect() }
    }

    fn value(&self, t: f64) -> f64 {
        self.coefficients.iter().rev().fold(0.0, |acc, c| acc * t + c)
    }

    /// The k-th derivative of p at t.
    fn derivative_of_order(&self, k: usize, t: f64) -> f64 {
        let falling = |n: usize| (0..k).map(|i| (n - i) as f64).product::<f64>();
        self.coefficients.iter().enumerate().skip(k).map(|(n, c)| c * falling(n) * t.powi((n - k) as i32)).sum()
    }
}

impl OdeSystem<1> for Quadrature {
    fn derivative(&self, t: f64, _y: &[f64; 1], dydt: &mut [f64; 1]) {
        dydt[0] = self.derivative_of_order(1, t);
    }
}

impl StiffSystem<1> for Quadrature {
    type Jacobian = DenseJacobian<1>;
    fn linearize(&self, t: f64, y: &[f64; 1], dydt: &mut [f64; 1], dfdt: &mut [f64; 1], jacobian: &mut DenseJacobian<1>) {
        self.derivative(t, y, dydt);
        dfdt[0] = self.derivative_of_order(2, t);
        jacobian.matrix[(0, 0)] = 0.0;
    }
}

/// x'' = −x³ + cos t: nonlinear and non-autonomous.
struct Duffing;

impl OdeSystem<2> for Duffing {
    fn derivative(&self, t: f64, y: &[f64; 2], dydt: &mut [f64; 2]) {
        dydt[0] = y[1];
        dydt[1] = -y[0].powi(3) + t.cos();
    }
}

impl StiffSystem<2> for Duffing {
    type Jacobian = DenseJacobian<2>;
    fn linearize(&self, t: f64, y: &[f64; 2], dydt: &mut [f64; 2], dfdt: &mut [f64; 2], jacobian: &mut DenseJacobian<2>) {
        self.derivative(t, y, dydt);
        *dfdt = [0.0, -t.sin()];
        jacobian.matrix = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -3.0 * y[0] * y[0], 0.0);
    }
}

/// Prothero and Robinson's problem y' = λ (y − sin t) + cos t: y = sin t for every λ, and with
/// λ ≪ 0 any other start decays at rate λ. A method that is not stiffly accurate loses its order on it.
struct ProtheroRobinson {
    lambda: f64,
}

impl OdeSystem<1> for ProtheroRobinson {
    fn derivative(&self, t: f64, y: &[f64; 1], dydt: &mut [f64; 1]) {
        dydt[0] = self.lambda * (y[0] - t.sin()) + t.cos();
    }
}

impl StiffSystem<1> for ProtheroRobinson {
    type Jacobian = DenseJacobian<1>;
    fn linearize(&self, t: f64, y: &[f64; 1], dydt: &mut [f64; 1], dfdt: &mut [f64; 1], jacobian: &mut DenseJacobian<1>) {
        self.derivative(t, y, dydt);
        dfdt[0] = -self.lambda * t.cos() - t.sin();
        jacobian.matrix[(0, 0)] = self.lambda;
    }
}

/// A Rosenbrock solver that takes steps of `h`: the error control out of the way.
fn fixed_steps<const N: usize, J: Jacobian<N>>(h: f64) -> Rosenbrock<N, J> {
    let mut solver = Rosenbrock::<N, J>::new(0.0, [1e30; N], h);
    solver.set_controller_state(ControllerState { proposed_step_s: h, previous_error: 1e-4 });
    solver
}

fn one_step<const N: usize, S: StiffSystem<N>>(sys: &S, t0: f64, y0: [f64; N], h: f64) -> [f64; N] {
    let mut solver = fixed_steps::<N, S::Jacobian>(h);
    let (mut t, mut y) = (t0, y0);
    solver.advance(sys, &mut t, &mut y, t0 + h, None, &mut |_, _| {}).unwrap();
    assert_eq!((solver.stats.steps, solver.stats.rejected), (1, 0), "one step");
    y
}

fn duffing_reference(t0: f64, y0: [f64; 2], h: f64) -> [f64; 2] {
    let mut solver = Rk4::<2>::new(h / 20_000.0);
    let (mut t, mut y) = (t0, y0);
    solver.advance(&Duffing, &mut t, &mut y, t0 + h, None, &mut |_, _| {}).unwrap();
    y
}

fn distance(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// With J = 0 a RODAS4 step is a quadrature that also uses p'' (through ∂f/∂t). It is exact for p of
/// degree ≤ 5 (one more than its order, as its nodes and weights happen to allow) and not beyond. A
/// wrong γᵢ (the weights of ∂f/∂t) breaks it from the quadratic on.
#[test]
fn rodas4_integrates_quartics_exactly() {
    for (degree, exact_expected) in [(3, true), (4, true), (5, true), (6, false)] {
        let p = Quadrature::of_degree(degree);
        let (t0, h) = (0.3, 0.7);
        let exact = p.value(t0 + h);
        let y = one_step(&p, t0, [p.value(t0)], h)[0];
        assert_eq!((y - exact).abs() <= 1e-13 * exact.abs(), exact_expected, "p of degree {degree}: RODAS4 gives {y}, exact {exact}");
    }
}

#[test]
fn the_local_error_is_of_fifth_order_in_the_step() {
    let (t0, y0) = (0.4, [0.8, -0.3]);
    let local = |h: f64| distance(&one_step(&Duffing, t0, y0, h), &duffing_reference(t0, y0, h));
    // Fourth-order method: local error O(h⁵), halving h divides it by 32.
    let (coarse, fine) = (local(0.2), local(0.1));
    let ratio = coarse / fine;
    assert!((24.0..42.0).contains(&ratio), "RODAS4 local errors {coarse:e}, {fine:e}: ratio {ratio} (32 for order 4)");
}

/// The interpolant between the ends of one step is of order 3: its error in mid-step falls as h⁴.
#[test]
fn the_dense_output_is_of_third_order() {
    let (t0, y0) = (0.4, [0.8, -0.3]);
    let mid_error = |h: f64| {
        let mut solver = fixed_steps::<2, DenseJacobian<2>>(h);
        let mut clock = SampleClock::new(t0 + 0.5 * h, h);
        let (mut t, mut y) = (t0, y0);
        let mut sample = None;
        solver.advance(&Duffing, &mut t, &mut y, t0 + h, Some(&mut clock), &mut |ts, ys| sample = Some((ts, *ys))).unwrap();
        let (ts, ys) = sample.expect("the mid-step sample is emitted");
        assert_eq!(ts, t0 + 0.5 * h);
        distance(&ys, &duffing_reference(t0, y0, 0.5 * h))
    };
    let ratio = mid_error(0.2) / mid_error(0.1);
    assert!((11.0..23.0).contains(&ratio), "dense-output error ratio {ratio} (16 for order 3)");
}

/// On y' = λy with hλ → −∞ one step gives R(hλ) y₀ → 0 (L-stability); an explicit step would grow.
#[test]
fn stiff_components_are_damped_out_in_one_long_step() {
    for lambda in [-1e6, -1e9, -1e12] {
        let sys = ProtheroRobinson { lambda };
        // Start off the smooth solution sin t by 1: the deviation must be gone after one step.
        let y = one_step(&sys, 0.0, [1.0], 0.1)[0];
        let deviation = (y - 0.1f64.sin()).abs();
        assert!(deviation < 1e-4, "λ = {lambda:e}: deviation {deviation:e} left after one step of 0.1");
    }
}

/// The stiff problem at λ = −10⁶ with error control: the step follows sin t, not the decay rate.
/// An explicit method is stable only for h < ~3/|λ|: more than 6·10⁵ steps over the interval.
#[test]
fn a_stiff_problem_is_integrated_in_steps_set_by_its_solution() {
    let sys = ProtheroRobinson { lambda: -1e6 };
    let mut solver = Rosenbrock::<1, DenseJacobian<1>>::new(1e-6, [1e-9], 1.0);
    let (mut t, mut y) = (0.0, [0.0]);
    solver.advance(&sys, &mut t, &mut y, 2.0, None, &mut |_, _| {}).unwrap();
    assert_eq!(t, 2.0, "lands on the end");
    let error = (y[0] - 2f64.sin()).abs();
    assert!(error < 1e-5, "error {error:e} at t = 2");
    assert!(solver.stats.steps < 200, "{} steps", solver.stats.steps);
}

/// The Schur-complement solve of a second-order Jacobian equals the dense solve of the same matrix.
#[test]
fn the_second_order_solve_equals_the_dense_one() {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut uniform = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for _ in 0..20 {
        let structured = SecondOrderJacobian::<3, 2> {
            a_x: SMatrix::from_fn(|_, _| 10.0 * uniform()),
            a_v: SMatrix::from_fn(|_, _| uniform()),
            a_z: SMatrix::from_fn(|_, _| uniform()),
            g_z: SMatrix::from_fn(|_, _| uniform()),
        };
        let dense = DenseJacobian::<8> { matrix: SMatrix::from_fn(|i, j| Jacobian::<8>::entry(&structured, i, j)) };
        for (i, j) in [(0, 3), (3, 0), (4, 5), (7, 6)] {
            assert_eq!(Jacobian::<8>::entry(&dense, i, j), dense.matrix[(i, j)], "a dense entry is its matrix's");
        }
        // The blocks sit where the structure says.
        assert_eq!(dense.matrix[(0, 3)], 1.0);
        assert_eq!(dense.matrix[(0, 4)], 0.0);
        assert_eq!(dense.matrix[(3, 0)], structured.a_x[(0, 0)]);
        assert_eq!(dense.matrix[(4, 5)], structured.a_v[(1, 2)]);
        assert_eq!(dense.matrix[(5, 7)], structured.a_z[(2, 1)]);
        assert_eq!(dense.matrix[(7, 6)], structured.g_z[(1, 0)]);
        assert_eq!(dense.matrix[(6, 2)], 0.0);
        let c = 3.0 + 10.0 * uniform().abs();
        let b: [f64; 8] = std::array::from_fn(|_| uniform());
        let (mut x_structured, mut x_dense) = (b, b);
        <SecondOrderJacobian<3, 2> as Jacobian<8>>::solve(&Jacobian::<8>::factor(&structured, c).unwrap(), &mut x_structured);
        DenseJacobian::<8>::solve(&dense.factor(c).unwrap(), &mut x_dense);
        let residual = (SMatrix::<f64, 8, 8>::from_diagonal_element(c) - dense.matrix) * SVector::from(x_structured) - SVector::from(b);
        assert!(residual.norm() < 1e-12, "residual {residual}");
        for i in 0..8 {
            assert!((x_structured[i] - x_dense[i]).abs() < 1e-12 * (1.0 + x_dense[i].abs()), "{x_structured:?} vs {x_dense:?}");
        }
    }
}

/// y' = 40 y: with h = 0.1, c = 1/(γh) = 40 is J's eigenvalue and c·I − J is singular. The step is
/// retried at half the length instead of solving with a singular matrix.
struct Resonant;

impl OdeSystem<1> for Resonant {
    fn derivative(&self, _t: f64, y: &[f64; 1], dydt: &mut [f64; 1]) {
        dydt[0] = 40.0 * y[0];
    }
}

impl StiffSystem<1> for Resonant {
    type Jacobian = DenseJacobian<1>;
    fn linearize(&self, t: f64, y: &[f64; 1], dydt: &mut [f64; 1], dfdt: &mut [f64; 1], jacobian: &mut DenseJacobian<1>) {
        self.derivative(t, y, dydt);
        dfdt[0] = 0.0;
        jacobian.matrix[(0, 0)] = 40.0;
    }
}

#[test]
fn a_singular_stage_matrix_shortens_the_step() {
    let mut solver = fixed_steps::<1, DenseJacobian<1>>(0.1);
    let (mut t, mut y) = (0.0, [1.0]);
    solver.advance(&Resonant, &mut t, &mut y, 0.1, None, &mut |_, _| {}).unwrap();
    assert_eq!(t, 0.1);
    assert_eq!(solver.stats.rejected, 1, "the singular try is counted as rejected");
    assert_eq!(solver.stats.factorizations, 2, "two half steps, the singular try not factored");
    assert_eq!(solver.stats.steps, 2);
    assert_eq!(solver.stats.jacobians, 2, "one linearisation per step start, none for the retry");
    assert!((y[0] - 4f64.exp()).abs() < 0.1 * 4f64.exp(), "y(0.1) = {} vs e⁴ = {}", y[0], 4f64.exp());
}

/// Every attempt costs five evaluations; each new step start one Jacobian (with its evaluation).
#[test]
fn the_work_is_counted() {
    let mut solver = Rosenbrock::<2, DenseJacobian<2>>::new(1e-8, [1e-10; 2], 1.0);
    // A first proposal far too long, so that steps are rejected too.
    solver.set_controller_state(ControllerState { proposed_step_s: 1.0, previous_error: 1e-4 });
    let (mut t, mut y) = (0.0, [0.8, -0.3]);
    solver.advance(&Duffing, &mut t, &mut y, 3.0, None, &mut |_, _| {}).unwrap();
    let s = solver.stats;
    assert!(s.steps > 10 && s.rejected > 0, "{s:?}");
    assert_eq!(s.jacobians, s.steps, "a rejected step reuses the Jacobian: {s:?}");
    assert_eq!(s.factorizations, s.steps + s.rejected, "{s:?}");
    // A Jacobian's evaluation per step, five per attempt (no starting-step probe: a step was proposed).
    assert_eq!(s.evaluations, s.jacobians + 5 * (s.steps + s.rejected), "{s:?}");
}

/// Samples land on their grid from the dense output, steps are not shortened for them, and the end is
/// reached exactly.
#[test]
fn samples_come_from_the_dense_output_and_the_end_is_reached_exactly() {
    let run = |sampled: bool| {
        let mut solver = Rosenbrock::<2, DenseJacobian<2>>::new(1e-9, [1e-12; 2], 1.0);
        let mut clock = SampleClock::new(0.0, 0.01);
        let (mut t, mut y) = (0.0, [0.8, -0.3]);
        let mut samples = Vec::new();
        solver.advance(&Duffing, &mut t, &mut y, 2.0, sampled.then_some(&mut clock), &mut |ts, ys| samples.push((ts, *ys))).unwrap();
        (t, y, samples, solver.stats)
    };
    let (t, y, samples, stats) = run(true);
    let (t_plain, y_plain, _, stats_plain) = run(false);
    assert_eq!((t, t_plain), (2.0, 2.0));
    assert_eq!(y, y_plain, "sampling leaves the steps alone");
    assert_eq!(stats, stats_plain);
    assert_eq!(samples.len(), 201);
    for (k, (ts, ys)) in samples.iter().enumerate() {
        assert_eq!(*ts, k as f64 * 0.01, "sample {k} on its grid time");
        let reference = duffing_reference(0.0, [0.8, -0.3], *ts);
        assert!(distance(ys, &reference) < 1e-6, "sample at {ts}: {ys:?} vs {reference:?}");
    }
    assert_eq!(samples.last().unwrap().1, y, "the end sample is the end state");
}

/// A run cut into calls and continued from a saved controller state is bit-identical to one run.
#[test]
fn the_controller_state_restores_a_run_bit_identically() {
    let mut whole = Rosenbrock::<2, DenseJacobian<2>>::new(1e-8, [1e-10; 2], 1.0);
    let (mut t, mut y) = (0.0, [0.8, -0.3]);
    whole.advance(&Duffing, &mut t, &mut y, 1.0, None, &mut |_, _| {}).unwrap();
    let saved = (t, y, whole.controller_state());
    whole.advance(&Duffing, &mut t, &mut y, 2.5, None, &mut |_, _| {}).unwrap();

    let mut resumed = Rosenbrock::<2, DenseJacobian<2>>::new(1e-8, [1e-10; 2], 1.0);
    resumed.set_controller_state(saved.2);
    let (mut t2, mut y2) = (saved.0, saved.1);
    resumed.advance(&Duffing, &mut t2, &mut y2, 2.5, None, &mut |_, _| {}).unwrap();
    assert_eq!((t2, y2), (t, y));
}

/// y' = y², declared inadmissible beyond y = 100 (as the shutter declares a shaft out of its races).
struct Bounded;

impl OdeSystem<1> for Bounded {
    fn derivative(&self, _t: f64, y: &[f64; 1], dydt: &mut [f64; 1]) {
        dydt[0] = y[0] * y[0];
    }

    fn admissible(&self, y: &[f64; 1]) -> Result<(), String> {
        if y[0] > 100.0 {
            Err(format!("y = {} beyond 100", y[0]))
        } else {
            Ok(())
        }
    }
}

impl StiffSystem<1> for Bounded {
    type Jacobian = DenseJacobian<1>;
    fn linearize(&self, t: f64, y: &[f64; 1], dydt: &mut [f64; 1], dfdt: &mut [f64; 1], jacobian: &mut DenseJacobian<1>) {
        self.derivative(t, y, dydt);
        dfdt[0] = 0.0;
        jacobian.matrix[(0, 0)] = 2.0 * y[0];
    }
}

/// y' = −y until t = 0.5, then NaN: every step that reaches past 0.5 turns non-finite.
struct Poisoned;

impl OdeSystem<1> for Poisoned {
    fn derivative(&self, t: f64, y: &[f64; 1], dydt: &mut [f64; 1]) {
        dydt[0] = if t > 0.5 { f64::NAN } else { -y[0] };
    }
}

impl StiffSystem<1> for Poisoned {
    type Jacobian = DenseJacobian<1>;
    fn linearize(&self, t: f64, y: &[f64; 1], dydt: &mut [f64; 1], dfdt: &mut [f64; 1], jacobian: &mut DenseJacobian<1>) {
        self.derivative(t, y, dydt);
        dfdt[0] = 0.0;
        jacobian.matrix[(0, 0)] = -1.0;
    }
}

#[test]
fn failures_are_reported_and_the_state_stays_at_the_last_good_step() {
    // The system's bound stops the run with its reason, at the last admissible state.
    let mut solver = Rosenbrock::<1, DenseJacobian<1>>::new(1e-8, [1e-10], 1.0);
    let (mut t, mut y) = (0.0, [1.0]);
    let err = solver.advance(&Bounded, &mut t, &mut y, 2.0, None, &mut |_, _| {}).unwrap_err();
    let SolverError::Diverged { t_s, reason, .. } = err else { panic!("{err}") };
    assert!(reason.contains("beyond 100") && y[0] <= 100.0 && t < t_s && t_s < 1.0, "kept y = {} at {t}, failed at {t_s}", y[0]);
    assert!((y[0] - 1.0 / (1.0 - t)).abs() < 1e-5 * y[0], "the last good state y({t}) = {}", y[0]);

    // Non-finite tries are retried ten times shorter down to the floor; the state stays finite.
    let mut solver = Rosenbrock::<1, DenseJacobian<1>>::new(1e-8, [1e-10], 0.1);
    let (mut t, mut y) = (0.0, [1.0]);
    let err = solver.advance(&Poisoned, &mut t, &mut y, 2.0, None, &mut |_, _| {}).unwrap_err();
    assert!(matches!(err, SolverError::NonFinite { .. }), "{err}");
    assert!(t <= 0.5 && t > 0.49 && (y[0] - (-t).exp()).abs() < 1e-7, "kept y({t}) = {}", y[0]);

    // An end before the start, or not finite, is refused and changes nothing.
    for end in [-1.0, f64::NAN, f64::INFINITY] {
        let (mut t, mut y) = (0.5, [2.0]);
        let err = solver.advance(&Bounded, &mut t, &mut y, end, None, &mut |_, _| {}).unwrap_err();
        assert!(matches!(err, SolverError::BadInterval { .. }), "{err}");
        assert_eq!((t, y), (0.5, [2.0]));
    }
}

/// y' = −sign(y): at y = 0 the right-hand side jumps, no step across it meets the tolerance, and the
/// step shrinks to the floor 1e-13·max(t_end, 1). That is reported promptly, never looped on.
struct Chattering;

impl OdeSystem<1> for Chattering {
    fn derivative(&self, _t: f64, y: &[f64; 1], dydt: &mut [f64; 1]) {
        dydt[0] = -y[0].signum();
    }
}

impl StiffSystem<1> for Chattering {
    type Jacobian = DenseJacobian<1>;
    fn linearize(&self, t: f64, y: &[f64; 1], dydt: &mut [f64; 1], dfdt: &mut [f64; 1], jacobian: &mut DenseJacobian<1>) {
        self.derivative(t, y, dydt);
        dfdt[0] = 0.0;
        jacobian.matrix[(0, 0)] = 0.0;
    }
}

#[test]
fn the_step_floor_is_reported_not_looped_on() {
    let mut solver = Rosenbrock::<1, DenseJacobian<1>>::new(1e-9, [1e-30], 1e-3);
    let (mut t, mut y) = (0.0, [1e-3]);
    let err = solver.advance(&Chattering, &mut t, &mut y, 1.0, None, &mut |_, _| {}).unwrap_err();
    let SolverError::StepTooSmall { t_s, step_s, floor_s, tolerance } = err else { panic!("{err}") };
    assert!((t_s - 1e-3).abs() < 1e-6, "gave up at t = {t_s}, where y reaches 0");
    assert!(step_s < floor_s && floor_s == 1e-13 && tolerance == 1e-9, "step {step_s}, floor {floor_s}");
    assert!(solver.stats.evaluations < 10_000, "{} evaluations", solver.stats.evaluations);
    assert!(y[0].is_finite() && t == t_s, "the state stays at the last accepted step");
}

/// The floor is relative to the end time beyond 1 s: 1e-13 of 100 s.
#[test]
fn the_step_floor_scales_with_the_end_time() {
    let mut solver = Rosenbrock::<1, DenseJacobian<1>>::new(1e-9, [1e-30], 1e-3);
    let (mut t, mut y) = (99.0, [1e-3]);
    let err = solver.advance(&Chattering, &mut t, &mut y, 100.0, None, &mut |_, _| {}).unwrap_err();
    let SolverError::StepTooSmall { floor_s, .. } = err else { panic!("{err}") };
    assert_eq!(floor_s, 1e-13 * 100.0);
}

/// A proposed step already below the floor (a restored controller state) is refused before any
/// step is tried.
#[test]
fn a_proposed_step_below_the_floor_is_refused_at_once() {
    let mut solver = Rosenbrock::<2, DenseJacobian<2>>::new(1e-8, [1e-10; 2], 1.0);
    solver.set_controller_state(ControllerState { proposed_step_s: 1e-20, previous_error: 1e-4 });
    let (mut t, mut y) = (0.0, [0.8, -0.3]);
    let err = solver.advance(&Duffing, &mut t, &mut y, 1.0, None, &mut |_, _| {}).unwrap_err();
    assert_eq!(err, SolverError::StepTooSmall { t_s: 0.0, step_s: 1e-20, floor_s: 1e-13, tolerance: 1e-8 });
    assert_eq!((solver.stats.steps, solver.stats.factorizations), (0, 0));
    assert_eq!((t, y), (0.0, [0.8, -0.3]));
}

/// x'' = −x with a Jacobian that is NaN: every factorisation of c·I − J is refused as singular, the
/// step is halved down to the floor, and the run ends in NonFinite there, at its start.
struct PoisonedJacobian;

impl OdeSystem<3> for PoisonedJacobian {
    fn derivative(&self, _t: f64, y: &[f64; 3], dydt: &mut [f64; 3]) {
        *dydt = [y[1], -y[0], 0.0];
    }
}

impl StiffSystem<3> for PoisonedJacobian {
    type Jacobian = SecondOrderJacobian<1, 1>;
    fn linearize(&self, t: f64, y: &[f64; 3], dydt: &mut [f64; 3], dfdt: &mut [f64; 3], jacobian: &mut SecondOrderJacobian<1, 1>) {
        self.derivative(t, y, dydt);
        *dfdt = [0.0; 3];
        jacobian.a_x[(0, 0)] = f64::NAN;
    }
}

#[test]
fn a_stage_matrix_that_never_factors_ends_at_the_floor() {
    let mut solver = Rosenbrock::<3, SecondOrderJacobian<1, 1>>::new(1e-8, [1e-10; 3], 0.1);
    solver.set_controller_state(ControllerState { proposed_step_s: 0.1, previous_error: 1e-4 });
    let (mut t, mut y) = (0.0, [1.0, 0.0, 0.0]);
    let err = solver.advance(&PoisonedJacobian, &mut t, &mut y, 1.0, None, &mut |_, _| {}).unwrap_err();
    let SolverError::NonFinite { t_s, step_s } = err else { panic!("{err}") };
    assert_eq!(t_s, 0.0);
    assert!((1e-13..2e-13).contains(&step_s), "the last try, {step_s} s, halved below the floor");
    // 0.1 s halved to below 1e-13 s: 40 tries, none factored, one linearisation.
    let s = solver.stats;
    assert_eq!((s.steps, s.factorizations, s.jacobians, s.rejected), (0, 0, 1, 40), "{s:?}");
    assert_eq!((t, y), (0.0, [1.0, 0.0, 0.0]));
}

/// An interval of length zero takes no step, but a sample due at that time is emitted, once.
#[test]
fn an_empty_interval_takes_no_step_and_emits_a_due_sample() {
    let mut solver = Rosenbrock::<2, DenseJacobian<2>>::new(1e-8, [1e-10; 2], 1.0);
    let (mut t, mut y) = (0.5, [0.8, -0.3]);
    let mut clock = SampleClock::new(0.5, 0.1);
    let mut samples = Vec::new();
    for _ in 0..2 {
        solver.advance(&Duffing, &mut t, &mut y, 0.5, Some(&mut clock), &mut |ts, ys| samples.push((ts, *ys))).unwrap();
    }
    assert_eq!(samples, vec![(0.5, [0.8, -0.3])], "the due sample, once");
    assert_eq!(clock.index, 1);
    assert_eq!(solver.stats.evaluations, 0, "no step, no evaluation");
    // A sample not yet due is not emitted.
    let mut later = SampleClock::new(0.6, 0.1);
    solver.advance(&Duffing, &mut t, &mut y, 0.5, Some(&mut later), &mut |ts, ys| samples.push((ts, *ys))).unwrap();
    assert_eq!((samples.len(), later.index), (1, 0));
}

/// x'' = −x: x = cos t from (1, 0).
struct Oscillator;

impl OdeSystem<2> for Oscillator {
    fn derivative(&self, _t: f64, y: &[f64; 2], dydt: &mut [f64; 2]) {
        *dydt = [y[1], -y[0]];
    }
}

impl StiffSystem<2> for Oscillator {
    type Jacobian = DenseJacobian<2>;
    fn linearize(&self, t: f64, y: &[f64; 2], dydt: &mut [f64; 2], dfdt: &mut [f64; 2], jacobian: &mut DenseJacobian<2>) {
        self.derivative(t, y, dydt);
        *dfdt = [0.0; 2];
        jacobian.matrix = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -1.0, 0.0);
    }
}

/// The error control of an order-4 method with an order-3 estimate: the step count grows as
/// tol^(−1/4) (tenfold over four decades), the global error follows the tolerance, and on a
/// smooth problem the PI controller rejects almost nothing.
#[test]
fn the_step_count_and_error_follow_the_tolerance() {
    let run = |tol: f64| {
        let mut s = Rosenbrock::<2, DenseJacobian<2>>::new(tol, [tol; 2], 10.0);
        let (mut t, mut y) = (0.0, [1.0, 0.0]);
        s.advance(&Oscillator, &mut t, &mut y, 20.0, None, &mut |_, _| {}).unwrap();
        assert_eq!(t, 20.0);
        (s.stats, distance(&y, &[20f64.cos(), -20f64.sin()]))
    };
    let (loose, loose_error) = run(1e-6);
    let (tight, tight_error) = run(1e-10);
    let ratio = tight.steps as f64 / loose.steps as f64;
    assert!((7.0..14.0).contains(&ratio), "{} steps at 1e-6, {} at 1e-10: ratio {ratio} (10 for tol^(-1/4))", loose.steps, tight.steps);
    // The PI controller settles where 0.9·e^0.1·e^(−0.175) = 1, a step error of 0.9^(1/0.075) ≈ 0.25
    // of the tolerance; over these three periods the global error then stays within 3 tolerances.
    assert!(loose_error < 3e-6 && tight_error < 3e-10, "global errors {loose_error:e} at 1e-6, {tight_error:e} at 1e-10");
    assert!(tight_error < 1e-3 * loose_error, "the error falls with the tolerance: {loose_error:e} → {tight_error:e}");
    for s in [loose, tight] {
        assert!(s.rejected <= 2, "{} rejected steps: {s:?}", s.rejected);
    }
}

/// y' = −20 y while y ≥ 0, NaN below: a step that overshoots below zero turns non-finite and is
/// retried ten times shorter, each try counted; a right-hand side never finite runs down to the floor.
struct PositiveDecay;

impl OdeSystem<1> for PositiveDecay {
    fn derivative(&self, _t: f64, y: &[f64; 1], dydt: &mut [f64; 1]) {
        dydt[0] = if y[0] >= 0.0 { -20.0 * y[0] } else { f64::NAN };
    }
}

impl StiffSystem<1> for PositiveDecay {
    type Jacobian = DenseJacobian<1>;
    fn linearize(&self, t: f64, y: &[f64; 1], dydt: &mut [f64; 1], dfdt: &mut [f64; 1], jacobian: &mut DenseJacobian<1>) {
        self.derivative(t, y, dydt);
        dfdt[0] = 0.0;
        jacobian.matrix[(0, 0)] = -20.0;
    }
}

#[test]
fn a_step_that_turns_non_finite_is_retried_ten_times_shorter() {
    // A right-hand side that is never finite: from 0.1 s down to the floor, each try counted.
    struct Nowhere;
    impl OdeSystem<1> for Nowhere {
        fn derivative(&self, _t: f64, _y: &[f64; 1], dydt: &mut [f64; 1]) {
            dydt[0] = f64::NAN;
        }
    }
    impl StiffSystem<1> for Nowhere {
        type Jacobian = DenseJacobian<1>;
        fn linearize(&self, t: f64, y: &[f64; 1], dydt: &mut [f64; 1], dfdt: &mut [f64; 1], jacobian: &mut DenseJacobian<1>) {
            self.derivative(t, y, dydt);
            dfdt[0] = 0.0;
            jacobian.matrix[(0, 0)] = -1.0;
        }
    }
    let mut solver = fixed_steps::<1, DenseJacobian<1>>(0.1);
    let (mut t, mut y) = (0.0, [1.0]);
    let err = solver.advance(&Nowhere, &mut t, &mut y, 1.0, None, &mut |_, _| {}).unwrap_err();
    let SolverError::NonFinite { step_s, .. } = err else { panic!("{err}") };
    assert!(step_s >= 1e-13 && step_s * 0.1 < 1e-13, "the last try was {step_s} s");
    let tries = (0.1 / step_s).log10().round() as u64 + 1;
    assert_eq!(solver.stats.rejected, tries, "every try from 0.1 s down to {step_s} s is a rejection");
    assert_eq!((t, y), (0.0, [1.0]));

    // A finite problem: a first try far too long is retried shorter and the run recovers.
    let mut solver = Rosenbrock::<1, DenseJacobian<1>>::new(1e-3, [1e30], 1.0);
    solver.set_controller_state(ControllerState { proposed_step_s: 1.0, previous_error: 1e-4 });
    let (mut t, mut y) = (0.0, [1.0]);
    solver.advance(&PositiveDecay, &mut t, &mut y, 1.0, None, &mut |_, _| {}).unwrap();
    assert_eq!(t, 1.0);
    assert!(y[0] >= 0.0 && y[0] < 1e-3, "y(1) = {}, exactly e^−20", y[0]);
    assert!(solver.stats.rejected >= 1, "no try was retried: {:?}", solver.stats);
}
