//! The pointing model itself: modes advanced exactly step by step, the LOS and its jitter
//! statistics over the exposure window, and the PSF figures they give.

use super::parameters::{PointingError, PointingParameters, LOAD_NAMES, MAX_QUADRATURE_PANELS};
use super::psf::{ellipticity, encircled_energy_radius, optical_covariance, EE80};
use super::quadrature::quadrature_nodes;
use super::response::{eta_coefficients, Propagators};
use serde::{Deserialize, Serialize};
use wide::f64x4;

#[derive(Debug, Clone, Copy)]
struct Mode {
    omega: f64,
    zeta: f64,
    b: [f64; 6],
    c: [f64; 2],
}

/// Quadrature of a step: its weights and, node by node, the LOS as a linear function of the step's
/// start. The state enters through each mode's (c₀, c₁) of ηₖ(τ) = c₀ηₖ + c₁η̇ₖ + c₂f₀ₖ + c₃f₁ₖ; the
/// loads enter summed over the modes once per step size, as the LOS per unit load (the modal forces
/// fₖ = bₖ·u are linear in the six loads, so Σₖ Cₖ(c₂bₖ·u₀ + c₃bₖ·u₁) is 12 numbers per node and axis,
/// not 2N). A step then reads 2N coefficients per node, not 4N: at N = 1,000 the whole step's
/// coefficients fit a core's L2 cache.
#[derive(Debug, Clone)]
struct StepQuadrature {
    /// Padded with zero weights (and zero coefficients) to a multiple of [`NODE_BLOCK`].
    weights: Vec<f64>,
    /// [node][c₀ | c₁][mode (padded to [`LANES`])].
    homogeneous: Vec<f64>,
    /// [node][axis]: the LOS per unit of (u₀, u₁), the load and its rate over the step.
    forced: Vec<[[f64; 12]; 2]>,
}

/// Lanes of the sums over modes.
const LANES: usize = 4;
/// The [`LANES`] values of `s` from `k` on, as one SIMD value.
#[inline(always)]
fn lane(s: &[f64], k: usize) -> f64x4 {
    f64x4::from(<[f64; LANES]>::try_from(&s[k..k + LANES]).expect("padded to LANES"))
}

/// Nodes summed in one pass over the modes (each mode's state and gains loaded once for all of them).
const NODE_BLOCK: usize = 4;

#[derive(Debug, Clone)]
struct StepCache {
    h_bits: u64,
    propagators: Propagators,
    quadrature: Option<StepQuadrature>,
}

/// Entries of the step cache (co-simulation uses one or a few step sizes).
const CACHE_ENTRIES: usize = 8;
/// Whole-step quadratures with more nodes than this are not cached (recomputed when used).
const CACHE_MAX_NODES: usize = 4096;
/// Whole-step quadratures larger than this (doubles) are not cached either (a few MB at most).
const CACHE_MAX_COEFFICIENTS: usize = 1 << 22;

/// Running time-integral statistics of the LOS over the exposure window.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
struct Moments {
    duration_s: f64,
    mean: [f64; 2],
    /// ∫ (LOS − mean)(LOS − mean)ᵀ dt.
    m2: [[f64; 2]; 2],
}

/// Jitter statistics over the part of the exposure window simulated so far (time averages).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JitterStatistics {
    /// (1/T) ∫ LOS dt [arcsec].
    pub mean_arcsec: [f64; 2],
    /// (1/T) ∫ (LOS − mean)(LOS − mean)ᵀ dt [arcsec²].
    pub covariance_arcsec2: [[f64; 2]; 2],
    /// Standard deviation of LOS x about its mean [arcsec].
    pub rms_x_arcsec: f64,
    /// Standard deviation of LOS y about its mean [arcsec].
    pub rms_y_arcsec: f64,
    /// T: the length of the exposure window covered so far [s] (0 before the window).
    pub duration_s: f64,
}

impl JitterStatistics {
    /// Before the window: nothing seen, every figure zero.
    pub(super) const NONE: Self = JitterStatistics {
        mean_arcsec: [0.0; 2],
        covariance_arcsec2: [[0.0; 2]; 2],
        rms_x_arcsec: 0.0,
        rms_y_arcsec: 0.0,
        duration_s: 0.0,
    };

    /// From the mean and covariance over a window's part of length `duration_s`.
    pub(super) fn of(mean_arcsec: [f64; 2], covariance_arcsec2: [[f64; 2]; 2], duration_s: f64) -> Self {
        JitterStatistics {
            mean_arcsec,
            covariance_arcsec2,
            rms_x_arcsec: covariance_arcsec2[0][0].max(0.0).sqrt(),
            rms_y_arcsec: covariance_arcsec2[1][1].max(0.0).sqrt(),
            duration_s,
        }
    }
}

/// PSF figures of the exposed image: the optical Gaussian blurred by the jitter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PsfFigures {
    pub ree80_arcsec: f64,
    pub ellipticity: f64,
    pub ree80_within_budget: bool,
    pub ellipticity_within_budget: bool,
}

impl PsfFigures {
    /// From the optics and a jitter covariance: the Gaussian optical PSF blurred by the jitter
    /// treated as Gaussian with that covariance, Σ = Σ_optics + Σ_jitter, against the budgets.
    pub(super) fn of(params: &PointingParameters, jitter_arcsec2: [[f64; 2]; 2]) -> Self {
        let (o, j) = (optical_covariance(params.optics_ree80_arcsec), jitter_arcsec2);
        let cov = [[o[0][0] + j[0][0], o[0][1] + j[0][1]], [o[1][0] + j[1][0], o[1][1] + j[1][1]]];
        let ree80 = encircled_energy_radius(cov, EE80);
        let e = ellipticity(cov);
        PsfFigures {
            ree80_arcsec: ree80,
            ellipticity: e,
            ree80_within_budget: ree80 <= params.budget_ree80_arcsec,
            ellipticity_within_budget: e <= params.budget_ellipticity,
        }
    }
}

/// Everything that evolves: enough to continue bit-identically (FMU get/set state).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointingSnapshot {
    pub time_s: f64,
    /// (ηₖ, η̇ₖ) per mode.
    pub modal_state: Vec<[f64; 2]>,
    pub window_duration_s: f64,
    pub window_mean_arcsec: [f64; 2],
    /// ∫ (LOS − mean)(LOS − mean)ᵀ dt over the window so far [arcsec²·s].
    pub window_m2: [[f64; 2]; 2],
}

/// The modal LOS model, advanced exactly over steps with inputs linear in time.
#[derive(Debug, Clone)]
pub struct PointingModel {
    params: PointingParameters,
    modes: Vec<Mode>,
    omega_max: f64,
    window: (f64, f64),
    time_s: f64,
    /// (η | η̇) of every mode, each padded to a multiple of [`LANES`] (padding stays zero).
    state: Vec<f64>,
    moments: Moments,
    cache: Vec<StepCache>,
    /// The modes padded with zero ones to a multiple of [`LANES`].
    padded: usize,
    /// Input gains bₖ, padded, by load.
    input_gains: [Vec<f64>; 6],
    /// LOS gains, padded: x, then y.
    los_x: Vec<f64>,
    los_y: Vec<f64>,
    /// Scratch of a step, reused: the loads (u₀, u₁); the LOS at the nodes; the state at its end.
    loads: [f64; 12],
    node_los: Vec<[f64; 2]>,
    next_state: Vec<f64>,
}

impl PointingModel {
    /// A model at t = 0, at rest (η = η̇ = 0), nothing of the window seen yet.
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
        let omega_max = modes.iter().map(|m| m.omega).fold(0.0, f64::max);
        let n = modes.len();
        let padded = n.div_ceil(LANES) * LANES;
        let pad = |gains: Vec<f64>| gains.into_iter().chain(std::iter::repeat(0.0)).take(padded).collect::<Vec<f64>>();
        Ok(Self {
            params: p.clone(),
            state: vec![0.0; 2 * padded],
            input_gains: std::array::from_fn(|j| pad(modes.iter().map(|m| m.b[j]).collect())),
            los_x: pad(modes.iter().map(|m| m.c[0]).collect()),
            los_y: pad(modes.iter().map(|m| m.c[1]).collect()),
            modes,
            omega_max,
            window: (p.exposure_start_s, p.exposure_start_s + p.exposure_duration_s),
            time_s: 0.0,
            moments: Moments::default(),
            cache: Vec::new(),
            padded,
            loads: [0.0; 12],
            node_los: Vec::new(),
            next_state: vec![0.0; 2 * padded],
        })
    }

    pub fn parameters(&self) -> &PointingParameters {
        &self.params
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// (ηₖ, η̇ₖ) of every mode.
    pub fn modal_state(&self) -> Vec<[f64; 2]> {
        self.modal_pairs().collect()
    }

    fn modal_pairs(&self) -> impl Iterator<Item = [f64; 2]> + '_ {
        let (eta, rate) = self.state.split_at(self.padded);
        eta.iter().zip(rate).take(self.modes.len()).map(|(&e, &r)| [e, r])
    }

    /// LOS = Σₖ Cₖ ηₖ [arcsec], x and y.
    pub fn los_arcsec(&self) -> [f64; 2] {
        let eta = &self.state[..self.padded];
        let dot =
            |gains: &[f64]| (0..self.padded).step_by(LANES).fold(f64x4::ZERO, |sum, k| sum + lane(gains, k) * lane(eta, k)).reduce_add();
        [dot(&self.los_x), dot(&self.los_y)]
    }

    fn cache_index(&mut self, h: f64) -> usize {
        let bits = h.to_bits();
        if let Some(i) = self.cache.iter().position(|c| c.h_bits == bits) {
            return i;
        }
        if self.cache.len() == CACHE_ENTRIES {
            self.cache.remove(0);
        }
        let propagators = Propagators::new(self.modes.iter().map(|m| (m.omega, m.zeta)), h, self.padded);
        self.cache.push(StepCache { h_bits: bits, propagators, quadrature: None });
        self.cache.len() - 1
    }

    fn quadrature(&self, a: f64, b: f64) -> StepQuadrature {
        let (taus, mut weights) = quadrature_nodes(a, b, self.omega_max);
        let nodes = taus.len().div_ceil(NODE_BLOCK) * NODE_BLOCK;
        weights.resize(nodes, 0.0);
        let np = self.padded;
        let mut homogeneous = vec![0.0; nodes * 2 * np];
        let mut forced = vec![[[0.0; 12]; 2]; nodes];
        for (node, &tau) in taus.iter().enumerate() {
            let block = &mut homogeneous[node * 2 * np..(node + 1) * 2 * np];
            let per_load = &mut forced[node];
            for (k, m) in self.modes.iter().enumerate() {
                let [c0, c1, c2, c3] = eta_coefficients(m.omega, m.zeta, tau);
                block[k] = c0;
                block[np + k] = c1;
                for (axis, gains) in per_load.iter_mut().enumerate() {
                    let (g2, g3) = (m.c[axis] * c2, m.c[axis] * c3);
                    for (j, &b) in m.b.iter().enumerate() {
                        gains[j] += g2 * b;
                        gains[6 + j] += g3 * b;
                    }
                }
            }
        }
        StepQuadrature { weights, homogeneous, forced }
    }

    /// Advance from the current time by h with loads u(t) = u0 + (t − t_now)·u1 over the step
    /// (u1: the loads' time derivative, 0 for loads held over the step). On error nothing changes.
    pub fn step(&mut self, h: f64, u0: &[f64; 6], u1: &[f64; 6]) -> Result<(), PointingError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(PointingError::BadStep { h_s: h });
        }
        for (j, &v) in u0.iter().enumerate() {
            if !v.is_finite() {
                return Err(PointingError::NonFiniteInput { name: LOAD_NAMES[j].into(), value: v });
            }
        }
        for (j, &v) in u1.iter().enumerate() {
            if !v.is_finite() {
                return Err(PointingError::NonFiniteInput { name: format!("der({})", LOAD_NAMES[j]), value: v });
            }
        }
        let t0 = self.time_s;
        let t1 = t0 + h;
        // Jitter over [t0, t1] ∩ window.
        let lo = t0.max(self.window.0);
        let hi = t1.min(self.window.1);
        let mut moments = self.moments;
        if hi > lo {
            let panels = ((hi - lo) * self.omega_max).ceil();
            if panels > MAX_QUADRATURE_PANELS {
                let max_step_s = MAX_QUADRATURE_PANELS / self.omega_max;
                return Err(PointingError::StepTooLong { window_s: hi - lo, panels, max_step_s });
            }
            let np = self.padded;
            self.loads[..6].copy_from_slice(u0);
            self.loads[6..].copy_from_slice(u1);
            let whole = lo == t0 && hi == t1;
            let idx = self.cache_index(h);
            let local;
            let quad: &StepQuadrature = if whole {
                if self.cache[idx].quadrature.is_none() {
                    let q = self.quadrature(0.0, h);
                    if q.weights.len() <= CACHE_MAX_NODES && q.homogeneous.len() <= CACHE_MAX_COEFFICIENTS {
                        self.cache[idx].quadrature = Some(q);
                        self.cache[idx].quadrature.as_ref().unwrap()
                    } else {
                        local = q;
                        &local
                    }
                } else {
                    self.cache[idx].quadrature.as_ref().unwrap()
                }
            } else {
                local = self.quadrature(lo - t0, hi - t0);
                &local
            };
            let sums = StepSums { padded: np, start: &self.state, los_x: &self.los_x, los_y: &self.los_y, loads: &self.loads };
            self.node_los.resize(quad.weights.len(), [0.0; 2]);
            sums.node_los(quad, &mut self.node_los);
            // The LOS at the start (a sum over the modes) only for the window's first piece.
            let shift = if self.moments.duration_s > 0.0 { self.moments.mean } else { self.los_arcsec() };
            moments = accumulate(&self.moments, &quad.weights, &self.node_los, shift, hi - lo);
        }

        // State at t1.
        let idx = self.cache_index(h);
        let advanced = advance(&self.cache[idx].propagators, &self.input_gains, u0, u1, &self.state, &mut self.next_state);
        let finite = advanced && moments.mean.iter().all(|v| v.is_finite()) && moments.m2.iter().flatten().all(|v| v.is_finite());
        if !finite {
            return Err(PointingError::NonFiniteState { time_s: t0, h_s: h });
        }
        std::mem::swap(&mut self.state, &mut self.next_state);
        self.moments = moments;
        self.time_s = t1;
        Ok(())
    }

    /// Jitter statistics over the part of the exposure window seen so far (time averages; all zero
    /// before the window).
    pub fn jitter(&self) -> JitterStatistics {
        let m = &self.moments;
        if m.duration_s <= 0.0 {
            return JitterStatistics::NONE;
        }
        let t = m.duration_s;
        let off = 0.5 * (m.m2[0][1] + m.m2[1][0]) / t;
        JitterStatistics::of(m.mean, [[m.m2[0][0] / t, off], [off, m.m2[1][1] / t]], t)
    }

    /// PSF figures from the optics and the jitter covariance so far (see [`PsfFigures::of`]).
    pub fn psf(&self) -> PsfFigures {
        PsfFigures::of(&self.params, self.jitter().covariance_arcsec2)
    }

    /// The evolving state (serde; for FMU get/set state).
    pub fn snapshot(&self) -> PointingSnapshot {
        PointingSnapshot {
            time_s: self.time_s,
            modal_state: self.modal_state(),
            window_duration_s: self.moments.duration_s,
            window_mean_arcsec: self.moments.mean,
            window_m2: self.moments.m2,
        }
    }

    /// [`Self::snapshot`] written into one taken before, reusing its allocation.
    pub fn snapshot_into(&self, out: &mut PointingSnapshot) {
        out.time_s = self.time_s;
        out.modal_state.clear();
        out.modal_state.extend(self.modal_pairs());
        out.window_duration_s = self.moments.duration_s;
        out.window_mean_arcsec = self.moments.mean;
        out.window_m2 = self.moments.m2;
    }

    /// Continues from a snapshot of a model with the same parameters (same number of modes).
    pub fn restore(&mut self, s: &PointingSnapshot) -> Result<(), PointingError> {
        if s.modal_state.len() != self.modes.len() {
            return Err(PointingError::Snapshot(format!("it has {} modes, the model has {}", s.modal_state.len(), self.modes.len())));
        }
        let finite = s.time_s.is_finite()
            && s.modal_state.iter().flatten().all(|v| v.is_finite())
            && s.window_duration_s.is_finite()
            && s.window_mean_arcsec.iter().all(|v| v.is_finite())
            && s.window_m2.iter().flatten().all(|v| v.is_finite());
        if !finite {
            return Err(PointingError::Snapshot("it holds a non-finite value".into()));
        }
        if s.time_s < 0.0 || s.window_duration_s < 0.0 {
            return Err(PointingError::Snapshot(format!(
                "time {} s and window duration {} s must not be negative",
                s.time_s, s.window_duration_s
            )));
        }
        self.time_s = s.time_s;
        let (eta, rate) = self.state.split_at_mut(self.padded);
        for ((e, r), x) in eta.iter_mut().zip(rate).zip(&s.modal_state) {
            (*e, *r) = (x[0], x[1]);
        }
        self.moments = Moments { duration_s: s.window_duration_s, mean: s.window_mean_arcsec, m2: s.window_m2 };
        Ok(())
    }
}

/// The state after a step into `next`, lanes of modes at a time: the modal forces fₖ = bₖ·u formed
/// on the way, then x' = Φx + Γ₀f₀ + Γ₁f₁. False if a value is not finite. On this processor's
/// widest path ([`has_avx2_fma`]).
fn advance(p: &Propagators, input_gains: &[Vec<f64>; 6], u0: &[f64; 6], u1: &[f64; 6], state: &[f64], next: &mut [f64]) -> bool {
    #[cfg(target_arch = "x86_64")]
    if has_avx2_fma() {
        // SAFETY: the processor has the features the function is compiled for.
        return unsafe { advance_avx2(p, input_gains, u0, u1, state, next) };
    }
    advance_baseline(p, input_gains, u0, u1, state, next)
}

fn advance_baseline(p: &Propagators, input_gains: &[Vec<f64>; 6], u0: &[f64; 6], u1: &[f64; 6], state: &[f64], next: &mut [f64]) -> bool {
    let np = state.len() / 2;
    let (eta, rate) = state.split_at(np);
    let (next_eta, next_rate) = next.split_at_mut(np);
    // x·0 is 0 for a finite x and NaN for ±∞ or NaN: one sum tells whether all are finite.
    let mut poison = f64x4::ZERO;
    for k in (0..np).step_by(LANES) {
        let (mut f0, mut f1) = (f64x4::ZERO, f64x4::ZERO);
        for (gains, (&a, &b)) in input_gains.iter().zip(u0.iter().zip(u1)) {
            let g = lane(gains, k);
            f0 += g * f64x4::splat(a);
            f1 += g * f64x4::splat(b);
        }
        let (e, r) = (lane(eta, k), lane(rate, k));
        let row = |m: &[Vec<f64>; 4]| lane(&m[0], k) * e + lane(&m[1], k) * r + lane(&m[2], k) * f0 + lane(&m[3], k) * f1;
        let (ne, nr) = (row(&p.eta), row(&p.rate));
        poison += ne * f64x4::ZERO + nr * f64x4::ZERO;
        next_eta[k..k + LANES].copy_from_slice(&ne.to_array());
        next_rate[k..k + LANES].copy_from_slice(&nr.to_array());
    }
    poison.reduce_add() == 0.0
}

/// [`advance_baseline`] in AVX2 registers with fused multiply-adds.
///
/// # Safety
/// The processor has AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn advance_avx2(
    p: &Propagators,
    input_gains: &[Vec<f64>; 6],
    u0: &[f64; 6],
    u1: &[f64; 6],
    state: &[f64],
    next: &mut [f64],
) -> bool {
    use std::arch::x86_64::*;
    let np = state.len() / 2;
    // Every load and store below is within these lengths (np is a multiple of LANES).
    assert!(next.len() == 2 * np && np % LANES == 0);
    assert!(input_gains.iter().chain(&p.eta).chain(&p.rate).all(|v| v.len() == np));
    let (z, out) = (state.as_ptr(), next.as_mut_ptr());
    let gains: [*const f64; 6] = std::array::from_fn(|j| input_gains[j].as_ptr());
    let (pe, pr): ([*const f64; 4], [*const f64; 4]) =
        (std::array::from_fn(|i| p.eta[i].as_ptr()), std::array::from_fn(|i| p.rate[i].as_ptr()));
    let (a, b): ([__m256d; 6], [__m256d; 6]) =
        (std::array::from_fn(|j| _mm256_set1_pd(u0[j])), std::array::from_fn(|j| _mm256_set1_pd(u1[j])));
    let zero = _mm256_setzero_pd();
    let mut poison = zero;
    let mut k = 0;
    while k < np {
        // SAFETY: k + 3 < np, so every offset stays within the lengths checked above.
        unsafe {
            let (mut f0, mut f1) = (zero, zero);
            for j in 0..6 {
                let g = _mm256_loadu_pd(gains[j].add(k));
                f0 = _mm256_fmadd_pd(g, a[j], f0);
                f1 = _mm256_fmadd_pd(g, b[j], f1);
            }
            let (e, r) = (_mm256_loadu_pd(z.add(k)), _mm256_loadu_pd(z.add(np + k)));
            let row = |m: &[*const f64; 4]| {
                let x = _mm256_mul_pd(_mm256_loadu_pd(m[0].add(k)), e);
                let x = _mm256_fmadd_pd(_mm256_loadu_pd(m[1].add(k)), r, x);
                let x = _mm256_fmadd_pd(_mm256_loadu_pd(m[2].add(k)), f0, x);
                _mm256_fmadd_pd(_mm256_loadu_pd(m[3].add(k)), f1, x)
            };
            let (ne, nr) = (row(&pe), row(&pr));
            poison = _mm256_add_pd(poison, _mm256_add_pd(_mm256_mul_pd(ne, zero), _mm256_mul_pd(nr, zero)));
            _mm256_storeu_pd(out.add(k), ne);
            _mm256_storeu_pd(out.add(np + k), nr);
        }
        k += LANES;
    }
    let mut lanes = [0.0; LANES];
    // SAFETY: four doubles into a four-double array.
    unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), poison) };
    lanes.iter().sum::<f64>() == 0.0
}

/// What a step's quadrature sums over: the modes' start state by component and their LOS gains,
/// each padded to a multiple of [`LANES`], and the loads.
struct StepSums<'a> {
    padded: usize,
    start: &'a [f64],
    los_x: &'a [f64],
    los_y: &'a [f64],
    loads: &'a [f64; 12],
}

impl StepSums<'_> {
    /// The LOS at [`NODE_BLOCK`] nodes from the state alone: Σₖ Cₖ(c₀ₖηₖ + c₁ₖη̇ₖ), each mode's state
    /// and gains read once for all the nodes, summed in [`LANES`] lanes. `coefficients` holds the
    /// nodes' (c₀ | c₁) blocks one after another.
    fn block_los(&self, coefficients: &[f64]) -> [[f64; 2]; NODE_BLOCK] {
        let np = self.padded;
        let (eta, rate) = self.start.split_at(np);
        let mut x = [f64x4::ZERO; NODE_BLOCK];
        let mut y = [f64x4::ZERO; NODE_BLOCK];
        for k in (0..np).step_by(LANES) {
            let (e, r, gx, gy) = (lane(eta, k), lane(rate, k), lane(self.los_x, k), lane(self.los_y, k));
            for n in 0..NODE_BLOCK {
                let node = &coefficients[n * 2 * np..(n + 1) * 2 * np];
                let modal = lane(node, k) * e + lane(node, np + k) * r;
                x[n] += gx * modal;
                y[n] += gy * modal;
            }
        }
        std::array::from_fn(|n| [x[n].reduce_add(), y[n].reduce_add()])
    }

    /// [`Self::block_los`] in AVX2 registers with fused multiply-adds.
    ///
    /// # Safety
    /// The processor has AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn block_los_avx2(&self, coefficients: &[f64]) -> [[f64; 2]; NODE_BLOCK] {
        use std::arch::x86_64::*;
        let np = self.padded;
        // Every load below reads within these lengths (np is a multiple of LANES).
        assert!(
            coefficients.len() == NODE_BLOCK * 2 * np && self.start.len() == 2 * np && self.los_x.len() == np && self.los_y.len() == np
        );
        let (c, z, gx, gy) = (coefficients.as_ptr(), self.start.as_ptr(), self.los_x.as_ptr(), self.los_y.as_ptr());
        let mut x = [_mm256_setzero_pd(); NODE_BLOCK];
        let mut y = [_mm256_setzero_pd(); NODE_BLOCK];
        let mut k = 0;
        while k < np {
            // SAFETY: k + 3 < np, so every offset stays within the lengths checked above.
            unsafe {
                let e = _mm256_loadu_pd(z.add(k));
                let r = _mm256_loadu_pd(z.add(np + k));
                let cx = _mm256_loadu_pd(gx.add(k));
                let cy = _mm256_loadu_pd(gy.add(k));
                for n in 0..NODE_BLOCK {
                    let node = c.add(n * 2 * np + k);
                    let modal = _mm256_fmadd_pd(_mm256_loadu_pd(node.add(np)), r, _mm256_mul_pd(_mm256_loadu_pd(node), e));
                    x[n] = _mm256_fmadd_pd(cx, modal, x[n]);
                    y[n] = _mm256_fmadd_pd(cy, modal, y[n]);
                }
            }
            k += LANES;
        }
        let reduce = |v: __m256d| {
            let mut lanes = [0.0; LANES];
            // SAFETY: four doubles into a four-double array.
            unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), v) };
            (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
        };
        std::array::from_fn(|n| [reduce(x[n]), reduce(y[n])])
    }

    /// The LOS at every node of `quad` into `out`: the state's part on this processor's widest path
    /// ([`has_avx2_fma`]), plus the loads' part.
    fn node_los(&self, quad: &StepQuadrature, out: &mut [[f64; 2]]) {
        let wide = has_avx2_fma();
        let block = NODE_BLOCK * 2 * self.padded;
        for ((coefficients, forced), los) in
            quad.homogeneous.chunks_exact(block).zip(quad.forced.chunks_exact(NODE_BLOCK)).zip(out.chunks_exact_mut(NODE_BLOCK))
        {
            let state = match wide {
                // SAFETY: the processor has the features the function is compiled for.
                #[cfg(target_arch = "x86_64")]
                true => unsafe { self.block_los_avx2(coefficients) },
                _ => self.block_los(coefficients),
            };
            for ((los, state), per_load) in los.iter_mut().zip(state).zip(forced) {
                for axis in 0..2 {
                    // Three lanes of the twelve loads: a sum in sequence would wait on each add.
                    let (g, u) = (&per_load[axis][..], &self.loads[..]);
                    los[axis] = state[axis] + (lane(g, 0) * lane(u, 0) + lane(g, 4) * lane(u, 4) + lane(g, 8) * lane(u, 8)).reduce_add();
                }
            }
        }
    }
}

/// Whether this processor has AVX2 and FMA (the FMU binary is built for the baseline x86-64, which
/// has neither, so the wide paths are chosen at run time; the detection is cached by std).
fn has_avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// Adds the quadrature of one step's covered part to the running moments, from the LOS at its nodes.
/// `shift` is what the node values are taken relative to, for round-off: the running mean, or the LOS
/// at the start of the first piece.
fn accumulate(old: &Moments, weights: &[f64], node_los: &[[f64; 2]], shift: [f64; 2], duration: f64) -> Moments {
    let mut s1 = [0.0; 2];
    let mut s2 = [[0.0; 2]; 2];
    for (w, los) in weights.iter().zip(node_los) {
        let d = [los[0] - shift[0], los[1] - shift[1]];
        s1[0] += w * d[0];
        s1[1] += w * d[1];
        s2[0][0] += w * d[0] * d[0];
        s2[0][1] += w * d[0] * d[1];
        s2[1][1] += w * d[1] * d[1];
    }
    s2[1][0] = s2[0][1];
    // Step mean relative to the shift, centred step moment, then Chan's merge.
    let m = [s1[0] / duration, s1[1] / duration];
    let mut m2s = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            m2s[i][j] = s2[i][j] - duration * m[i] * m[j];
        }
    }
    let delta = [shift[0] + m[0] - old.mean[0], shift[1] + m[1] - old.mean[1]];
    let total = old.duration_s + duration;
    let mut out = Moments { duration_s: total, mean: old.mean, m2: old.m2 };
    let f = duration / total;
    let g = old.duration_s * duration / total;
    for i in 0..2 {
        out.mean[i] += f * delta[i];
        for j in 0..2 {
            out.m2[i][j] += m2s[i][j] + g * delta[i] * delta[j];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX2 path (taken wherever the processor has it, so the whole test suite runs on it) and
    /// the baseline path give the LOS of a block of nodes summed by hand, to round-off.
    #[test]
    fn both_simd_paths_sum_the_same_line_of_sight() {
        let np = 12;
        let value = |i: usize, salt: f64| ((i as f64 + salt) * 0.7548776662466927).fract() * 2.0 - 1.0;
        let coefficients: Vec<f64> = (0..NODE_BLOCK * 2 * np).map(|i| value(i, 0.1)).collect();
        let start: Vec<f64> = (0..2 * np).map(|i| value(i, 0.3) * 10.0).collect();
        let los_x: Vec<f64> = (0..np).map(|i| value(i, 0.5)).collect();
        let los_y: Vec<f64> = (0..np).map(|i| value(i, 0.9)).collect();
        let loads = [0.0; 12];
        let sums = StepSums { padded: np, start: &start, los_x: &los_x, los_y: &los_y, loads: &loads };
        let by_hand: Vec<[f64; 2]> = (0..NODE_BLOCK)
            .map(|n| {
                let c = &coefficients[n * 2 * np..];
                let mut los = [0.0; 2];
                for k in 0..np {
                    let eta = c[k] * start[k] + c[np + k] * start[np + k];
                    los[0] += los_x[k] * eta;
                    los[1] += los_y[k] * eta;
                }
                los
            })
            .collect();
        let check = |got: [[f64; 2]; NODE_BLOCK], path: &str| {
            for (n, (g, h)) in got.iter().zip(&by_hand).enumerate() {
                for a in 0..2 {
                    assert!((g[a] - h[a]).abs() < 1e-13, "{path}, node {n}: {g:?} vs {h:?}");
                }
            }
        };
        check(sums.block_los(&coefficients), "baseline");
        #[cfg(target_arch = "x86_64")]
        if has_avx2_fma() {
            // SAFETY: the features were just detected.
            check(unsafe { sums.block_los_avx2(&coefficients) }, "AVX2");
        }
    }

    /// Both paths of a step's advance give x' = Φx + Γ₀f₀ + Γ₁f₁ with f = b·u, mode by mode by hand,
    /// and both report a state that is not finite (here an infinite rate: any lane may carry it).
    #[test]
    fn both_simd_paths_advance_the_modes_alike() {
        let (n, np) = (7, 8);
        let value = |i: usize, salt: f64| ((i as f64 + salt) * 0.7548776662466927).fract() * 2.0 - 1.0;
        let modes: Vec<(f64, f64)> = (0..n).map(|k| (30.0 + 400.0 * k as f64, 0.01 + 0.1 * value(k, 0.2).abs())).collect();
        let p = Propagators::new(modes.iter().copied(), 1e-3, np);
        let gains: [Vec<f64>; 6] = std::array::from_fn(|j| (0..np).map(|k| if k < n { value(6 * k + j, 0.4) } else { 0.0 }).collect());
        let mut state: Vec<f64> = (0..2 * np).map(|i| if i % np < n { value(i, 0.6) } else { 0.0 }).collect();
        let (u0, u1): ([f64; 6], [f64; 6]) = (std::array::from_fn(|j| value(j, 0.8)), std::array::from_fn(|j| 100.0 * value(j, 0.9)));
        let by_hand: Vec<f64> = (0..2 * np)
            .map(|i| {
                let (k, rows) = (i % np, if i < np { &p.eta } else { &p.rate });
                let f0: f64 = (0..6).map(|j| gains[j][k] * u0[j]).sum();
                let f1: f64 = (0..6).map(|j| gains[j][k] * u1[j]).sum();
                rows[0][k] * state[k] + rows[1][k] * state[np + k] + rows[2][k] * f0 + rows[3][k] * f1
            })
            .collect();
        let check = |got: &[f64], path: &str| {
            for (i, (g, h)) in got.iter().zip(&by_hand).enumerate() {
                assert!((g - h).abs() < 1e-15 * (1.0 + h.abs()), "{path}, entry {i}: {g} vs {h}");
            }
        };
        let mut next = vec![0.0; 2 * np];
        assert!(advance_baseline(&p, &gains, &u0, &u1, &state, &mut next));
        check(&next, "baseline");
        let wide = has_avx2_fma();
        #[cfg(target_arch = "x86_64")]
        if wide {
            // SAFETY: the features were just detected.
            assert!(unsafe { advance_avx2(&p, &gains, &u0, &u1, &state, &mut next) });
            check(&next, "AVX2");
        }
        state[np + 6] = f64::INFINITY;
        assert!(!advance_baseline(&p, &gains, &u0, &u1, &state, &mut next), "baseline: an infinity goes unseen");
        #[cfg(target_arch = "x86_64")]
        if wide {
            // SAFETY: the features were just detected.
            assert!(!unsafe { advance_avx2(&p, &gains, &u0, &u1, &state, &mut next) }, "AVX2: an infinity goes unseen");
        }
    }
}
