//! Time integrators for y' = f(t, y) on fixed-size states: classical RK4 (the paper's method) and
//! Dormand–Prince 5(4) with error control and dense output (Hairer, Nørsett & Wanner, Solving ODEs I,
//! II.5). Both advance exactly onto a requested end time, which co-simulation steps and drive corners
//! need, and neither allocates while stepping.

/// A right-hand side on a state of N values.
pub trait OdeSystem<const N: usize> {
    fn derivative(&self, t: f64, y: &[f64; N], dydt: &mut [f64; N]);

    /// Whether the state is still physically meaningful; a `false` stops the integration with
    /// [`SolverError::Diverged`] before anything non-finite can reach an output.
    fn admissible(&self, _y: &[f64; N]) -> Result<(), String> {
        Ok(())
    }
}

/// A system with quadratures: Q quantities g(t, y) integrated along its solution that do not feed
/// back into it (CVODES's quadrature variables, without error control of their own). The integrand
/// comes with the derivative, from the same evaluation, so that integrating it costs no evaluation.
///
/// An explicit Runge–Kutta method integrates it with its own weights, ∫g ≈ h Σᵢ bᵢ g(tᵢ, Yᵢ): what the
/// method would give for z' = g(t, y) appended to the state, at the method's order.
pub trait Quadrature<const N: usize, const Q: usize>: OdeSystem<N> {
    fn derivative_and_integrand(&self, t: f64, y: &[f64; N], dydt: &mut [f64; N], integrand: &mut [f64; Q]);
}

/// A system integrated without quadratures: what the plain `advance` of each method runs on, so
/// that one stepping loop serves both and the plain one does no quadrature work at all (Q = 0).
#[derive(Debug, Clone, Copy)]
pub struct NoQuadrature<'a, S>(pub &'a S);

impl<const N: usize, S: OdeSystem<N>> OdeSystem<N> for NoQuadrature<'_, S> {
    #[inline(always)]
    fn derivative(&self, t: f64, y: &[f64; N], dydt: &mut [f64; N]) {
        self.0.derivative(t, y, dydt);
    }

    fn admissible(&self, y: &[f64; N]) -> Result<(), String> {
        self.0.admissible(y)
    }
}

impl<const N: usize, S: OdeSystem<N>> Quadrature<N, 0> for NoQuadrature<'_, S> {
    #[inline(always)]
    fn derivative_and_integrand(&self, t: f64, y: &[f64; N], dydt: &mut [f64; N], _: &mut [f64; 0]) {
        self.0.derivative(t, y, dydt);
    }
}

/// Adds h Σᵢ wᵢ gᵢ to `integral`: a step's quadrature from the integrands at its stages.
#[inline(always)]
pub(crate) fn add_weighted<const Q: usize>(integral: &mut [f64; Q], h: f64, weighted: &[(f64, &[f64; Q])]) {
    for (j, sum) in integral.iter_mut().enumerate() {
        let mut step = 0.0;
        for (w, g) in weighted {
            step += w * g[j];
        }
        *sum += h * step;
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolverError {
    #[error("the state became non-finite at t = {t_s} s (step {step_s:.3e} s): the integration diverged; reduce solver.max_step or check the parameters")]
    NonFinite { t_s: f64, step_s: f64 },
    #[error("the integration diverged at t = {t_s} s: {reason}{advice}")]
    Diverged { t_s: f64, reason: String, advice: &'static str },
    #[error("the adaptive step fell to {step_s:.3e} s at t = {t_s} s, below the floor {floor_s:e} s: the problem is too stiff or discontinuous for solver.tolerance = {tolerance:e}")]
    StepTooSmall { t_s: f64, step_s: f64, floor_s: f64, tolerance: f64 },
    #[error("cannot integrate from t = {from_s} s to t = {to_s} s: the end must be finite and not before the start")]
    BadInterval { from_s: f64, to_s: f64 },
}

/// Sample times t₀ + k·Δt, computed from the index so they do not drift.
#[derive(Debug, Clone, Copy)]
pub struct SampleClock {
    pub origin_s: f64,
    pub interval_s: f64,
    pub index: u64,
    /// Samples at or after this time are left to a later call: a sample on a drive corner belongs
    /// to the interval that starts there, like the outputs read between calls.
    pub limit_s: f64,
}

impl SampleClock {
    pub fn new(origin_s: f64, interval_s: f64) -> Self {
        Self { origin_s, interval_s, index: 0, limit_s: f64::INFINITY }
    }

    /// The next due sample time, +∞ when it lies at or beyond the limit.
    pub fn next(&self) -> f64 {
        let t = self.origin_s + self.index as f64 * self.interval_s;
        if t >= self.limit_s {
            f64::INFINITY
        } else {
            t
        }
    }

    /// How far past `t` a sample may lie and still be taken at `t`: n·interval is rounded, so the
    /// last sample of a run that ends on the grid (23000 × 1e-4 s against 2.3 s) lands a few ulps
    /// beyond the end, and would be lost or kept by the luck of the rounding.
    pub fn slack_s(&self) -> f64 {
        ON_GRID_FRACTION * self.interval_s
    }

    /// Whether the next sample is due by `t` (within the slack).
    pub fn due_by(&self, t: f64) -> bool {
        self.next() <= t + self.slack_s()
    }
}

/// The fraction of a sample interval within which a time counts as on the sample grid.
const ON_GRID_FRACTION: f64 = 1e-6;

/// Statistics of the work done.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolverStats {
    pub steps: u64,
    pub rejected: u64,
    /// Right-hand-side evaluations, including those made together with a Jacobian.
    pub evaluations: u64,
    /// Jacobians evaluated (implicit methods).
    pub jacobians: u64,
    /// Factorisations of c·I − J (implicit methods).
    pub factorizations: u64,
}

impl SolverStats {
    /// The counts of two integrators together.
    pub fn plus(&self, other: &Self) -> Self {
        Self {
            steps: self.steps + other.steps,
            rejected: self.rejected + other.rejected,
            evaluations: self.evaluations + other.evaluations,
            jacobians: self.jacobians + other.jacobians,
            factorizations: self.factorizations + other.factorizations,
        }
    }
}

/// What to do when a fixed-step RK4 run diverges: its step, not the model, is the likely cause.
pub(crate) const RK4_ADVICE: &str =
    "; with solver.method = rk4 keep solver.max_step ≤ 1.5e-4 s (the radial modes' stability limit, about 1.9e-4 s)";
/// What to do when an error-controlled run diverges: the step follows the solution, so the model's
/// inputs (loads, speeds, preload) are the likely cause.
pub(crate) const MODEL_ADVICE: &str = "; the loads or speed steps are more than the preload holds: check the parameters and the profile";

pub(crate) fn check_state<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    t: f64,
    h: f64,
    y: &[f64; N],
    advice: &'static str,
) -> Result<(), SolverError> {
    if !y.iter().all(|v| v.is_finite()) {
        return Err(SolverError::NonFinite { t_s: t, step_s: h });
    }
    sys.admissible(y).map_err(|reason| SolverError::Diverged { t_s: t, reason, advice })
}

/// Fixed-step classical Runge–Kutta 4. Each interval is cut into equal steps no longer than `max_step`
/// so that it ends exactly on the requested time.
#[derive(Debug, Clone)]
pub struct Rk4<const N: usize> {
    pub max_step_s: f64,
    pub stats: SolverStats,
}

impl<const N: usize> Rk4<N> {
    pub fn new(max_step_s: f64) -> Self {
        Self { max_step_s, stats: SolverStats::default() }
    }

    /// One step; the quadrature's integral over it is added to `integral` only once the caller
    /// keeps the step, so it is returned apart.
    fn step<S: Quadrature<N, Q>, const Q: usize>(&mut self, sys: &S, t: f64, h: f64, y: &mut [f64; N]) -> [f64; Q] {
        let mut k1 = [0.0; N];
        let mut k2 = [0.0; N];
        let mut k3 = [0.0; N];
        let mut k4 = [0.0; N];
        let mut g = [[0.0; Q]; 4];
        let mut tmp = [0.0; N];
        sys.derivative_and_integrand(t, y, &mut k1, &mut g[0]);
        for i in 0..N {
            tmp[i] = y[i] + 0.5 * h * k1[i];
        }
        sys.derivative_and_integrand(t + 0.5 * h, &tmp, &mut k2, &mut g[1]);
        for i in 0..N {
            tmp[i] = y[i] + 0.5 * h * k2[i];
        }
        sys.derivative_and_integrand(t + 0.5 * h, &tmp, &mut k3, &mut g[2]);
        for i in 0..N {
            tmp[i] = y[i] + h * k3[i];
        }
        sys.derivative_and_integrand(t + h, &tmp, &mut k4, &mut g[3]);
        for i in 0..N {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        self.stats.steps += 1;
        self.stats.evaluations += 4;
        let mut step_integral = [0.0; Q];
        add_weighted(&mut step_integral, h, &[(1.0 / 6.0, &g[0]), (1.0 / 3.0, &g[1]), (1.0 / 3.0, &g[2]), (1.0 / 6.0, &g[3])]);
        step_integral
    }

    /// Advances (t, y) to `t_end`, calling `emit` at each due sample time (landing on it exactly).
    pub fn advance<S: OdeSystem<N>>(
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

    /// [`Self::advance`], adding the integral of the system's quadratures over the steps taken to
    /// `integral`.
    pub fn advance_integrating<S: Quadrature<N, Q>, const Q: usize>(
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
        while *t < t_end {
            let target = match clock.as_deref() {
                Some(c) if c.next() + c.slack_s() < t_end => c.next().max(*t),
                _ => t_end,
            };
            let span = target - *t;
            if span > 0.0 {
                let steps = (span / self.max_step_s * (1.0 - 1e-12)).ceil().max(1.0);
                let h = span / steps;
                let t0 = *t;
                for k in 0..steps as u64 {
                    let t_step = t0 + k as f64 * h;
                    // Only a checked state is kept: on failure (t, y) stay at the last good step.
                    let mut next = *y;
                    let step_integral = self.step(sys, t_step, h, &mut next);
                    check_state(sys, t_step + h, h, &next, RK4_ADVICE)?;
                    *y = next;
                    for (sum, part) in integral.iter_mut().zip(step_integral) {
                        *sum += part;
                    }
                    *t = t_step + h;
                }
            }
            *t = target;
            if let Some(c) = clock.as_deref_mut() {
                if c.due_by(*t) {
                    emit(*t, y);
                    c.index += 1;
                }
            }
        }
        Ok(())
    }
}

/// Emits every sample of `clock` due in the accepted step from `t0` to `t_new` (length h): the end
/// point exactly, the others from the step's dense output at θ = (t − t0)/h.
pub(crate) fn emit_due_samples<const N: usize>(
    clock: &mut SampleClock,
    (t0, h, t_new): (f64, f64, f64),
    y_new: &[f64; N],
    dense_at: impl Fn(f64) -> [f64; N],
    emit: &mut dyn FnMut(f64, &[f64; N]),
) {
    while clock.due_by(t_new) {
        let ts = clock.next();
        if ts >= t_new {
            emit(t_new, y_new);
        } else {
            let theta = ((ts - t0) / h).max(0.0);
            emit(ts, &dense_at(theta));
        }
        clock.index += 1;
    }
}

/// The error of a step, as the root mean square of each component's error over its scale
/// atol_i + rtol·max(|y0_i|, |y1_i|) (Hairer's norm): a step is accepted when it is ≤ 1.
pub(crate) fn error_norm<const N: usize>(atol: &[f64; N], rtol: f64, y0: &[f64; N], y1: &[f64; N], err: &[f64; N]) -> f64 {
    let mut sum = 0.0;
    for i in 0..N {
        // max(|y0|, |y1|) without f64::max's NaN handling (a NaN in y1 makes the norm NaN
        // either way, and a non-finite norm rejects the step).
        let (a, b) = (y0[i].abs(), y1[i].abs());
        let scale = atol[i] + rtol * if a > b { a } else { b };
        let r = err[i] / scale;
        sum += r * r;
    }
    (sum / N as f64).sqrt()
}

/// Starting step from the derivative's scale (Hairer's hinit, simplified) for a method of the given
/// order; costs one evaluation, counted in `stats`.
pub(crate) fn starting_step<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    (t, y, f0): (f64, &[f64; N], &[f64; N]),
    (atol, rtol, max_step_s): (&[f64; N], f64, f64),
    order: i32,
    stats: &mut SolverStats,
) -> f64 {
    let mut d0 = 0.0;
    let mut d1 = 0.0;
    for i in 0..N {
        let scale = atol[i] + rtol * y[i].abs();
        d0 += (y[i] / scale).powi(2);
        d1 += (f0[i] / scale).powi(2);
    }
    let (d0, d1) = ((d0 / N as f64).sqrt(), (d1 / N as f64).sqrt());
    let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
    let h0 = h0.min(max_step_s);
    let mut y1 = [0.0; N];
    for i in 0..N {
        y1[i] = y[i] + h0 * f0[i];
    }
    let mut f1 = [0.0; N];
    sys.derivative(t + h0, &y1, &mut f1);
    stats.evaluations += 1;
    let mut d2 = 0.0;
    for i in 0..N {
        let scale = atol[i] + rtol * y[i].abs();
        d2 += ((f1[i] - f0[i]) / scale).powi(2);
    }
    let d2 = (d2 / N as f64).sqrt() / h0;
    let h1 = if d1.max(d2) <= 1e-15 { (h0 * 1e-3).max(1e-6) } else { (0.01 / d1.max(d2)).powf(1.0 / f64::from(order)) };
    (100.0 * h0).min(h1).min(max_step_s)
}

// Dormand–Prince 5(4) tableau.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (Hairer's contd5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Dormand–Prince 5(4) with a PI step-size controller and 4th-order dense output.
///
/// The error of each component is measured against `atol[i] + rtol·|y_i|`; `atol` comes from the
/// system's natural scales so that one relative tolerance means the same for metres and radians.
#[derive(Debug, Clone)]
pub struct DormandPrince<const N: usize> {
    pub rtol: f64,
    pub atol: [f64; N],
    pub max_step_s: f64,
    /// Accepted steps after which `advance` returns early, short of its end (0: none): lets a caller
    /// look at the steps every few of them.
    pub step_budget: u64,
    pub stats: SolverStats,
    /// Step size proposed for the next step (kept across `advance` calls).
    h_next: f64,
    previous_error: f64,
    k: [[f64; N]; 7],
    dense: [[f64; N]; 5],
}

impl<const N: usize> DormandPrince<N> {
    pub fn new(rtol: f64, atol: [f64; N], max_step_s: f64) -> Self {
        Self {
            rtol,
            atol,
            max_step_s,
            step_budget: 0,
            stats: SolverStats::default(),
            h_next: 0.0,
            previous_error: FRESH_ERROR,
            k: [[0.0; N]; 7],
            dense: [[0.0; N]; 5],
        }
    }

    /// Advances (t, y) to exactly `t_end`. Each due sample time of `clock` is emitted from the dense
    /// output of the step that covers it, so sampling never shortens the steps.
    pub fn advance<S: OdeSystem<N>>(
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
    /// `integral`, with the 5th-order weights of the solution itself.
    pub fn advance_integrating<S: Quadrature<N, Q>, const Q: usize>(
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
        // The right-hand side may have changed since the last call (a drive corner, a new input), so
        // the first stage is evaluated afresh instead of reusing the last step's FSAL stage.
        let mut f0 = [0.0; N];
        // The integrand at each stage, the last one carried over with the derivative.
        let mut g = [[0.0; Q]; 7];
        sys.derivative_and_integrand(*t, y, &mut f0, &mut g[0]);
        self.stats.evaluations += 1;
        self.k[0] = f0;
        if self.h_next <= 0.0 {
            self.h_next = starting_step(sys, (*t, y, &f0), (&self.atol, self.rtol, self.max_step_s), 5, &mut self.stats);
        }
        let floor = 1e-13 * t_end.abs().max(1.0);
        let mut stage = [0.0; N];
        let mut y_new = [0.0; N];
        let mut err = [0.0; N];
        let mut taken = 0;
        loop {
            let proposal = self.h_next.min(self.max_step_s);
            let mut h = proposal;
            let last = *t + h * 1.0001 >= t_end;
            if last {
                h = t_end - *t;
            }
            if h < floor && !last {
                return Err(SolverError::StepTooSmall { t_s: *t, step_s: h, floor_s: floor, tolerance: self.rtol });
            }
            let k = &mut self.k;
            for i in 0..N {
                stage[i] = y[i] + h * A21 * k[0][i];
            }
            sys.derivative_and_integrand(*t + C2 * h, &stage, &mut k[1], &mut g[1]);
            for i in 0..N {
                stage[i] = y[i] + h * (A31 * k[0][i] + A32 * k[1][i]);
            }
            sys.derivative_and_integrand(*t + C3 * h, &stage, &mut k[2], &mut g[2]);
            for i in 0..N {
                stage[i] = y[i] + h * (A41 * k[0][i] + A42 * k[1][i] + A43 * k[2][i]);
            }
            sys.derivative_and_integrand(*t + C4 * h, &stage, &mut k[3], &mut g[3]);
            for i in 0..N {
                stage[i] = y[i] + h * (A51 * k[0][i] + A52 * k[1][i] + A53 * k[2][i] + A54 * k[3][i]);
            }
            sys.derivative_and_integrand(*t + C5 * h, &stage, &mut k[4], &mut g[4]);
            for i in 0..N {
                stage[i] = y[i] + h * (A61 * k[0][i] + A62 * k[1][i] + A63 * k[2][i] + A64 * k[3][i] + A65 * k[4][i]);
            }
            let t_new = if last { t_end } else { *t + h };
            sys.derivative_and_integrand(t_new, &stage, &mut k[5], &mut g[5]);
            for i in 0..N {
                y_new[i] = y[i] + h * (A71 * k[0][i] + A73 * k[2][i] + A74 * k[3][i] + A75 * k[4][i] + A76 * k[5][i]);
            }
            sys.derivative_and_integrand(t_new, &y_new, &mut k[6], &mut g[6]);
            self.stats.evaluations += 6;
            for i in 0..N {
                err[i] = h * (E1 * k[0][i] + E3 * k[2][i] + E4 * k[3][i] + E5 * k[4][i] + E6 * k[5][i] + E7 * k[6][i]);
            }
            let error = error_norm(&self.atol, self.rtol, y, &y_new, &err);
            if !error.is_finite() {
                // A step that blew up is retried smaller; only a finite accepted state counts.
                self.h_next = h * 0.1;
                self.stats.rejected += 1;
                if self.h_next < floor {
                    return Err(SolverError::NonFinite { t_s: *t, step_s: h });
                }
                continue;
            }
            if error > 1.0 {
                self.h_next = h * (0.9 * error.powf(-0.2)).max(0.2);
                self.stats.rejected += 1;
                if self.h_next < floor {
                    return Err(SolverError::StepTooSmall { t_s: *t, step_s: self.h_next, floor_s: floor, tolerance: self.rtol });
                }
                continue;
            }
            // Accepted: PI controller (Gustafsson), α = 0.7/5, β = 0.4/5.
            // e^(−0.14)·e_prev^(0.08) as one exponential of logarithms: cheaper than two powers.
            let factor = 0.9 * (0.08 * self.previous_error.ln() - 0.14 * error.max(1e-10).ln()).exp();
            self.previous_error = error.max(1e-4);
            self.h_next = h * factor.clamp(0.2, 5.0);
            if last {
                // A step cut short to land on t_end (a corner, a communication point, possibly a
                // sliver of a few ulps) says nothing about the step the solution allows.
                self.h_next = self.h_next.max(proposal);
            }
            check_state(sys, t_new, h, &y_new, MODEL_ADVICE)?;
            self.stats.steps += 1;
            add_weighted(integral, h, &[(A71, &g[0]), (A73, &g[2]), (A74, &g[3]), (A75, &g[4]), (A76, &g[5])]);
            if let Some(c) = clock.as_deref_mut() {
                if c.due_by(t_new) {
                    self.prepare_dense(y, &y_new, h);
                    emit_due_samples(c, (*t, h, t_new), &y_new, |theta| self.dense_at(theta), emit);
                }
            }
            *y = y_new;
            *t = t_new;
            taken += 1;
            if last || taken == self.step_budget {
                return Ok(());
            }
            self.k[0] = self.k[6];
            g[0] = g[6];
        }
    }

    fn prepare_dense(&mut self, y0: &[f64; N], y1: &[f64; N], h: f64) {
        let k = &self.k;
        for i in 0..N {
            let dy = y1[i] - y0[i];
            let bspl = h * k[0][i] - dy;
            self.dense[0][i] = y0[i];
            self.dense[1][i] = dy;
            self.dense[2][i] = bspl;
            self.dense[3][i] = dy - h * k[6][i] - bspl;
            self.dense[4][i] = h * (D1 * k[0][i] + D3 * k[2][i] + D4 * k[3][i] + D5 * k[4][i] + D6 * k[5][i] + D7 * k[6][i]);
        }
    }

    fn dense_at(&self, theta: f64) -> [f64; N] {
        let d = &self.dense;
        let theta1 = 1.0 - theta;
        let mut out = [0.0; N];
        for i in 0..N {
            out[i] = d[0][i] + theta * (d[1][i] + theta1 * (d[2][i] + theta * (d[3][i] + theta1 * d[4][i])));
        }
        out
    }
}

/// The error a step controller starts from: a fresh integrator's, which lets the first steps grow
/// only with their own errors.
pub const FRESH_ERROR: f64 = 1e-4;

/// What the step-size controller remembers between steps: saving and restoring it lets a run that is
/// rolled back (an FMU state) continue bit-identically.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControllerState {
    pub proposed_step_s: f64,
    pub previous_error: f64,
}

impl<const N: usize> DormandPrince<N> {
    pub fn controller_state(&self) -> ControllerState {
        ControllerState { proposed_step_s: self.h_next, previous_error: self.previous_error }
    }

    pub fn set_controller_state(&mut self, c: ControllerState) {
        self.h_next = c.proposed_step_s;
        self.previous_error = c.previous_error;
    }
}
