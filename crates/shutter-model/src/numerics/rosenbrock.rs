//! RODAS4, a Rosenbrock method for stiff systems (Hairer & Wanner, Solving ODEs II, §IV.7; the
//! coefficients of their code RODAS, METH = 1): six stages of order 4 with an embedded solution of
//! order 3, L-stable and stiffly accurate, with a dense output of order 3.
//!
//! Each step evaluates the Jacobian once, factors c·I − J (c = 1/(γh)) once, and solves with that
//! factorisation six times; there is no Newton iteration to converge or fail. Because the method is
//! L-stable, heavily damped modes far above the step's frequency are damped out instead of
//! limiting the step as they do for an explicit method: the step follows what the solution does.
//! The order conditions assume the exact Jacobian and ∂f/∂t; an approximate one costs order.

use crate::numerics::linear::Jacobian;
use crate::numerics::solver::{
    add_weighted, check_state, emit_due_samples, error_norm, starting_step, ControllerState, NoQuadrature, OdeSystem, Quadrature,
    SampleClock, SolverError, SolverStats, FRESH_ERROR, MODEL_ADVICE,
};

/// A system that can also give its linearisation: the Jacobian ∂f/∂y and the explicit time
/// derivative ∂f/∂t.
pub trait StiffSystem<const N: usize>: OdeSystem<N> {
    type Jacobian: Jacobian<N>;

    /// f, ∂f/∂y and ∂f/∂t at (t, y), together because they share the work.
    fn linearize(&self, t: f64, y: &[f64; N], dydt: &mut [f64; N], dfdt: &mut [f64; N], jacobian: &mut Self::Jacobian);
}

impl<const N: usize, S: StiffSystem<N>> StiffSystem<N> for NoQuadrature<'_, S> {
    type Jacobian = S::Jacobian;

    #[inline(always)]
    fn linearize(&self, t: f64, y: &[f64; N], dydt: &mut [f64; N], dfdt: &mut [f64; N], jacobian: &mut Self::Jacobian) {
        self.0.linearize(t, y, dydt, dfdt, jacobian);
    }
}

/// Gauss–Legendre nodes (on [0, 1]) and weights of order 4, for quadratures over a step's dense
/// output: the stages of a Rosenbrock method are not a quadrature rule of the method's order (the
/// integrand's Jacobian would have to enter the stages), its dense output of order 3 is, and a rule
/// exact for cubics loses nothing of it.
const GAUSS_2: [(f64, f64); 2] = [(0.5 - 0.288_675_134_594_812_9, 0.5), (0.5 + 0.288_675_134_594_812_9, 0.5)];

// RODAS4 in the form of Hairer's code, with the stages solved as g_i:
//   (I/(γh) − J) g_i = f(t + αᵢh, y + Σⱼ aᵢⱼ gⱼ) + Σⱼ (cᵢⱼ/h) gⱼ + γᵢ h ∂f/∂t,
// and y₁ = y + Σⱼ a₆ⱼ gⱼ + g₆: the last stage's argument is the embedded solution, g₆ its error.
const GAMMA: f64 = 0.25;
const ALPHA2: f64 = 0.386;
const ALPHA3: f64 = 0.21;
const ALPHA4: f64 = 0.63;
const GAMMA1: f64 = 0.25;
const GAMMA2: f64 = -0.1043;
const GAMMA3: f64 = 0.1035;
const GAMMA4: f64 = -0.03620000000000023;
const A21: f64 = 1.544;
const A31: f64 = 0.9466785280815826;
const A32: f64 = 0.2557011698983284;
const A41: f64 = 3.314825187068521;
const A42: f64 = 2.896124015972201;
const A43: f64 = 0.9986419139977817;
const A51: f64 = 1.221224509226641;
const A52: f64 = 6.019134481288629;
const A53: f64 = 12.53708332932087;
const A54: f64 = -0.687886036105895;
const C21: f64 = -5.6688;
const C31: f64 = -2.430093356833875;
const C32: f64 = -0.2063599157091915;
const C41: f64 = -0.1073529058151375;
const C42: f64 = -9.594562251023355;
const C43: f64 = -20.47028614809616;
const C51: f64 = 7.496443313967647;
const C52: f64 = -10.24680431464352;
const C53: f64 = -33.99990352819905;
const C54: f64 = 11.7089089320616;
const C61: f64 = 8.083246795921522;
const C62: f64 = -7.981132988064893;
const C63: f64 = -31.52159432874371;
const C64: f64 = 16.31930543123136;
const C65: f64 = -6.058818238834054;
// Dense output: y(θ) = (1 − θ) y₀ + θ (y₁ + (1 − θ)(Σⱼ d2ⱼ gⱼ + θ Σⱼ d3ⱼ gⱼ)).
const D21: f64 = 10.12623508344586;
const D22: f64 = -7.487995877610167;
const D23: f64 = -34.80091861555747;
const D24: f64 = -7.992771707568823;
const D25: f64 = 1.025137723295662;
const D31: f64 = -0.6762803392801253;
const D32: f64 = 6.087714651680015;
const D33: f64 = 16.43084320892478;
const D34: f64 = 24.76722511418386;
const D35: f64 = -6.594389125716872;

/// RODAS4 with a PI step-size controller; the error is weighed as in [`crate::numerics::solver::DormandPrince`].
#[derive(Debug, Clone)]
pub struct Rosenbrock<const N: usize, J: Jacobian<N>> {
    pub rtol: f64,
    pub atol: [f64; N],
    pub max_step_s: f64,
    /// Accepted steps after which `advance` returns early, short of its end (0: none): lets a caller
    /// look at the steps every few of them.
    pub step_budget: u64,
    /// A step below this fails with [`SolverError::StepTooSmall`] (0: only round-off's floor): lets a
    /// caller with another method at hand give up early instead of rejecting down to round-off.
    pub step_floor_s: f64,
    pub stats: SolverStats,
    h_next: f64,
    previous_error: f64,
    jacobian: J,
    f0: [f64; N],
    dfdt: [f64; N],
    g: [[f64; N]; 6],
    dense: [[f64; N]; 2],
}

impl<const N: usize, J: Jacobian<N>> Rosenbrock<N, J> {
    pub fn new(rtol: f64, atol: [f64; N], max_step_s: f64) -> Self {
        Self {
            rtol,
            atol,
            max_step_s,
            step_budget: 0,
            step_floor_s: 0.0,
            stats: SolverStats::default(),
            h_next: 0.0,
            previous_error: FRESH_ERROR,
            jacobian: J::zero(),
            f0: [0.0; N],
            dfdt: [0.0; N],
            g: [[0.0; N]; 6],
            dense: [[0.0; N]; 2],
        }
    }

    pub fn controller_state(&self) -> ControllerState {
        ControllerState { proposed_step_s: self.h_next, previous_error: self.previous_error }
    }

    pub fn set_controller_state(&mut self, c: ControllerState) {
        self.h_next = c.proposed_step_s;
        self.previous_error = c.previous_error;
    }

    /// Advances (t, y) to exactly `t_end`, emitting each due sample of `clock` from the dense output
    /// of the step that covers it; the same contract as [`crate::numerics::solver::DormandPrince::advance`].
    pub fn advance<S: StiffSystem<N, Jacobian = J>>(
        &mut self,
        sys: &S,
        t: &mut f64,
        y: &mut [f64; N],
        t_end: f64,
        clock: Option<&mut SampleClock>,
        emit: &mut dyn FnMut(f64, &[f64; N]),
    ) -> Result<(), SolverError> {
        self.advance_integrating(&NoQuadrature(sys), (t, y), t_end, clock, emit, &mut [])
    }

    /// [`Self::advance`], adding the integral of the system's quadratures over the accepted steps to
    /// `integral`: two Gauss–Legendre points on each step's dense output, two evaluations a step.
    pub fn advance_integrating<S: StiffSystem<N, Jacobian = J> + Quadrature<N, Q>, const Q: usize>(
        &mut self,
        sys: &S,
        (t, y): (&mut f64, &mut [f64; N]),
        t_end: f64,
        mut clock: Option<&mut SampleClock>,
        emit: &mut dyn FnMut(f64, &[f64; N]),
        integral: &mut [f64; Q],
    ) -> Result<(), SolverError> {
        if !(t_end.is_finite() && t_end >= *t) {
            return Err(SolverError::BadInterval { from_s: *t, to_s: t_end });
        }
        if *t == t_end {
            if let Some(c) = clock.as_deref_mut() {
                if c.due_by(*t) {
                    emit(*t, y);
                    c.index += 1;
                }
            }
            return Ok(());
        }
        let floor = (1e-13 * t_end.abs().max(1.0)).max(self.step_floor_s);
        // The linearisation belongs to (t, y): a rejected step is retried shorter from the same
        // point with the same Jacobian, only refactored.
        let mut linearized = false;
        let mut taken = 0;
        let mut stage = [0.0; N];
        let mut f = [0.0; N];
        let mut y_new = [0.0; N];
        loop {
            if !linearized {
                sys.linearize(*t, y, &mut self.f0, &mut self.dfdt, &mut self.jacobian);
                self.stats.evaluations += 1;
                self.stats.jacobians += 1;
                linearized = true;
                if self.h_next <= 0.0 {
                    self.h_next = starting_step(sys, (*t, y, &self.f0), (&self.atol, self.rtol, self.max_step_s), 4, &mut self.stats);
                }
            }
            let proposal = self.h_next.min(self.max_step_s);
            let mut h = proposal;
            let last = *t + h * 1.0001 >= t_end;
            if last {
                h = t_end - *t;
            }
            if h < floor && !last {
                return Err(SolverError::StepTooSmall { t_s: *t, step_s: h, floor_s: floor, tolerance: self.rtol });
            }
            let t_new = if last { t_end } else { *t + h };
            let Some(factors) = self.jacobian.factor(1.0 / (GAMMA * h)) else {
                // c·I − J singular: c = 1/(γh) is an eigenvalue of J. A shorter step moves c away.
                self.h_next = h * 0.5;
                self.stats.rejected += 1;
                if self.h_next < floor {
                    return Err(SolverError::NonFinite { t_s: *t, step_s: h });
                }
                continue;
            };
            self.stats.factorizations += 1;
            let (g, f0, dfdt) = (&mut self.g, &self.f0, &self.dfdt);
            for i in 0..N {
                g[0][i] = f0[i] + h * GAMMA1 * dfdt[i];
            }
            J::solve(&factors, &mut g[0]);
            for i in 0..N {
                stage[i] = y[i] + A21 * g[0][i];
            }
            sys.derivative(*t + ALPHA2 * h, &stage, &mut f);
            for i in 0..N {
                g[1][i] = f[i] + h * GAMMA2 * dfdt[i] + C21 * g[0][i] / h;
            }
            J::solve(&factors, &mut g[1]);
            for i in 0..N {
                stage[i] = y[i] + A31 * g[0][i] + A32 * g[1][i];
            }
            sys.derivative(*t + ALPHA3 * h, &stage, &mut f);
            for i in 0..N {
                g[2][i] = f[i] + h * GAMMA3 * dfdt[i] + (C31 * g[0][i] + C32 * g[1][i]) / h;
            }
            J::solve(&factors, &mut g[2]);
            for i in 0..N {
                stage[i] = y[i] + A41 * g[0][i] + A42 * g[1][i] + A43 * g[2][i];
            }
            sys.derivative(*t + ALPHA4 * h, &stage, &mut f);
            for i in 0..N {
                g[3][i] = f[i] + h * GAMMA4 * dfdt[i] + (C41 * g[0][i] + C42 * g[1][i] + C43 * g[2][i]) / h;
            }
            J::solve(&factors, &mut g[3]);
            for i in 0..N {
                stage[i] = y[i] + A51 * g[0][i] + A52 * g[1][i] + A53 * g[2][i] + A54 * g[3][i];
            }
            sys.derivative(t_new, &stage, &mut f);
            for i in 0..N {
                g[4][i] = f[i] + (C51 * g[0][i] + C52 * g[1][i] + C53 * g[2][i] + C54 * g[3][i]) / h;
            }
            J::solve(&factors, &mut g[4]);
            for i in 0..N {
                stage[i] += g[4][i];
            }
            sys.derivative(t_new, &stage, &mut f);
            for i in 0..N {
                g[5][i] = f[i] + (C61 * g[0][i] + C62 * g[1][i] + C63 * g[2][i] + C64 * g[3][i] + C65 * g[4][i]) / h;
            }
            J::solve(&factors, &mut g[5]);
            for i in 0..N {
                y_new[i] = stage[i] + g[5][i];
            }
            self.stats.evaluations += 5;
            // The embedded solution is the last stage's argument: its error is g₆.
            let error = error_norm(&self.atol, self.rtol, y, &y_new, &self.g[5]);
            if !error.is_finite() {
                self.h_next = h * 0.1;
                self.stats.rejected += 1;
                if self.h_next < floor {
                    return Err(SolverError::NonFinite { t_s: *t, step_s: h });
                }
                continue;
            }
            if error > 1.0 {
                // A retry below the floor is refused at the top of the loop.
                self.h_next = h * (0.9 * error.powf(-0.25)).max(0.2);
                self.stats.rejected += 1;
                continue;
            }
            // Accepted: PI controller for an error estimate of order 3, α = 0.7/4, β = 0.4/4.
            let factor = 0.9 * (0.1 * self.previous_error.ln() - 0.175 * error.max(1e-10).ln()).exp();
            self.previous_error = error.max(1e-4);
            self.h_next = h * factor.clamp(0.2, 5.0);
            if last {
                // A step cut short to land on t_end says nothing about the step the solution allows.
                self.h_next = self.h_next.max(proposal);
            }
            check_state(sys, t_new, h, &y_new, MODEL_ADVICE)?;
            self.stats.steps += 1;
            let due = clock.as_deref().is_some_and(|c| c.due_by(t_new));
            if due || Q > 0 {
                self.prepare_dense();
            }
            if Q > 0 {
                let mut g = [[0.0; Q]; 2];
                for ((theta, _), g) in GAUSS_2.iter().zip(&mut g) {
                    sys.derivative_and_integrand(*t + theta * h, &self.dense_at(*theta, y, &y_new), &mut f, g);
                }
                self.stats.evaluations += 2;
                add_weighted(integral, h, &[(GAUSS_2[0].1, &g[0]), (GAUSS_2[1].1, &g[1])]);
            }
            if let Some(c) = clock.as_deref_mut().filter(|_| due) {
                let y0 = *y;
                emit_due_samples(c, (*t, h, t_new), &y_new, |theta| self.dense_at(theta, &y0, &y_new), emit);
            }
            *y = y_new;
            *t = t_new;
            taken += 1;
            if last || taken == self.step_budget {
                return Ok(());
            }
            linearized = false;
        }
    }

    fn prepare_dense(&mut self) {
        let g = &self.g;
        let [second_terms, third_terms] = &mut self.dense;
        for (i, (second, third)) in second_terms.iter_mut().zip(third_terms.iter_mut()).enumerate() {
            *second = D21 * g[0][i] + D22 * g[1][i] + D23 * g[2][i] + D24 * g[3][i] + D25 * g[4][i];
            *third = D31 * g[0][i] + D32 * g[1][i] + D33 * g[2][i] + D34 * g[3][i] + D35 * g[4][i];
        }
    }

    fn dense_at(&self, theta: f64, y0: &[f64; N], y1: &[f64; N]) -> [f64; N] {
        let theta1 = 1.0 - theta;
        let d = &self.dense;
        let mut out = [0.0; N];
        for i in 0..N {
            out[i] = theta1 * y0[i] + theta * (y1[i] + theta1 * (d[0][i] + theta * d[1][i]));
        }
        out
    }
}
