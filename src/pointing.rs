//! The `TelescopePointing` model: what the shutter's mount loads do to the telescope's line of sight
//! (LOS), and what that jitter does to the point-spread function (PSF). Pure physics; nothing here
//! knows about FMI (the FMU adapter wraps it from outside).
//!
//! # The modal LOS model
//!
//! n structural modes, each a damped oscillator in its modal coordinate ηₖ, driven by the six loads
//! u = (Fx, Fy, Fz, Mx, My, Mz) the shutter's force plate reads ([`LOAD_NAMES`]):
//!
//! ```text
//! η̈ₖ + 2ζₖωₖη̇ₖ + ωₖ²ηₖ = Σⱼ bₖⱼ uⱼ          LOS = Σₖ Cₖ ηₖ   (arcsec, x and y)
//! ```
//!
//! Only underdamped modes are supported (0 ≤ ζ < 1): structural modes and a pointing loop tuned at
//! ζ ≈ 0.7 are; the closed forms below use ω_d = ω√(1 − ζ²) > 0.
//!
//! ## Exact discretisation
//!
//! Over a step of length h the input is taken linear in time, u(t₀ + τ) = u₀ + τ·u₁, so mode k sees the
//! modal force f₀ + τ f₁ (f₀ = bₖ·u₀, f₁ = bₖ·u₁). With σ = ζω and the impulse response
//! g(τ) = e^{−στ} sin(ω_d τ)/ω_d and its integrals G₁(τ) = ∫₀^τ g, G₂(τ) = ∫₀^τ G₁, the state
//! x = (η, η̇) advances exactly as
//!
//! ```text
//! x(τ) = Φ(τ) x(0) + Γ₀(τ) f₀ + Γ₁(τ) f₁
//! Φ = [[g' + 2σg, g], [−ω²g, g']],   Γ₀ = [G₁, g],   Γ₁ = [G₂, G₁]
//! ```
//!
//! (Φ = e^{Aτ} of A = [[0, 1], [−ω², −2σ]]; Γ₀ = ∫₀^τ Φ(r)B dr is the response to a unit step and
//! Γ₁ = ∫₀^τ Φ(r)B (τ − r) dr the response to a unit ramp, B = [0, 1]ᵀ.) Since G₁ is the step
//! response and G₂ the ramp response of the oscillator, the ODE itself gives them without integrals:
//!
//! ```text
//! ω²G₁ = 1 − g' − 2σg,        ω²G₂ = τ − g − 2σG₁
//! ```
//!
//! For ωτ > 1 these closed forms are evaluated as written (no cancellation worse than a factor of
//! a few). For ωτ ≤ 1 they would cancel catastrophically (G₂ ≈ τ³/6 out of terms of size τ/ω²), so
//! there the same functions are summed from their Taylor series: g⁽ⁿ⁾(0) = ωⁿ⁻¹αₙ with α₀ = 0,
//! α₁ = 1, αₙ₊₂ = −2ζαₙ₊₁ − αₙ (|αₙ| ≤ n), 30 terms, truncation below 1e-30. Either way each
//! coefficient is correct to a few ulps, and a step is exact for a linear input whatever its size:
//! one step of 1 s and a thousand steps of 1 ms give the same state to round-off. The coefficients
//! depend only on h, and co-simulation steps repeat, so they are cached by h (a few entries).
//!
//! ## Jitter statistics
//!
//! Over the exposure window [start, start + duration] the model keeps the time integrals of LOS and
//! LOS·LOSᵀ (not sample averages). Within a step the LOS is the known smooth function
//! Σₖ Cₖ ηₖ(τ) above; the part of the step inside the window is integrated by composite 8-point
//! Gauss–Legendre quadrature of that exact intra-step solution, with panels short enough that
//! 2ω_max·L ≤ 2 (L the panel length; the products of two modal responses vary no faster than
//! e^{(λᵢ+λⱼ)τ}, |λᵢ + λⱼ| ≤ 2ω_max). The Gauss–Legendre error bound
//! L^{17}(8!)⁴/(17·(16!)³)·max|f⁽¹⁶⁾| is then ≤ 1.7e-23·2¹⁶ ≈ 1e-18 relative: the integrals are
//! exact to round-off. A window edge inside a step is handled exactly (the quadrature covers only
//! the sub-interval inside the window). The running mean and the centred second moment are merged
//! step by step (Chan et al.'s pairwise update, shifted by the running mean), so a large mean does not
//! cancel the covariance.
//!
//! ## PSF figures
//!
//! The optical PSF is a circular Gaussian with the given R_EE80; the jitter is treated as Gaussian
//! with the time-averaged covariance over the window, so the exposed PSF is the optical Gaussian
//! blurred by it: a Gaussian with covariance Σ = Σ_optics + Σ_jitter. Its R_EE80 is computed exactly
//! for the elliptical Gaussian ([`encircled_energy_radius`]), its ellipticity is
//! (λ₁ − λ₂)/(λ₁ + λ₂) of Σ ([`ellipticity`]).

use serde::{Deserialize, Serialize};

/// Index order of the six mount loads: Fx, Fy, Fz [N], Mx, My, Mz [N·m] (the shutter FMU's plate outputs).
pub const LOAD_NAMES: [&str; 6] = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];

/// Most modes a model may have.
pub const MAX_MODES: usize = 64;

/// Highest allowed natural frequency.
pub const MAX_FREQUENCY_HZ: f64 = 1e5;
/// Lowest natural frequency accepted (modes must oscillate; 1 µHz is far below any structure's).
pub const MIN_FREQUENCY_HZ: f64 = 1e-6;

/// The fraction of energy that defines R_EE80.
pub const EE80: f64 = 0.8;

/// One structural mode of the LOS model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointingMode {
    /// Undamped natural frequency f = ω/2π [Hz].
    pub frequency_hz: f64,
    /// Modal damping ratio ζ (0 ≤ ζ < 1: underdamped only).
    pub damping_ratio: f64,
    /// bₖⱼ, modal force per unit load j (order [`LOAD_NAMES`]).
    pub input_gain: [f64; 6],
    /// Cₖ: LOS (arcsec) per unit modal coordinate, x and y.
    pub los_gain: [f64; 2],
}

/// Parameters of the pointing model. Structured names (as in error messages, 1-based mode index):
/// `mode[k].frequency`, `mode[k].damping_ratio`, `mode[k].input_gain_Fx` … `mode[k].input_gain_Mz`,
/// `mode[k].los_gain_x`, `mode[k].los_gain_y`, `exposure.start`, `exposure.duration`,
/// `optics.ree80`, `budget.ree80`, `budget.ellipticity`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointingParameters {
    pub modes: Vec<PointingMode>,
    /// Start of the exposure window [s].
    pub exposure_start_s: f64,
    /// Length of the exposure window [s].
    pub exposure_duration_s: f64,
    /// R_EE80 of the optical PSF alone [arcsec] (a circular Gaussian).
    pub optics_ree80_arcsec: f64,
    /// Budget for the exposed PSF's R_EE80 [arcsec] (CSST survey camera: 0.17″).
    pub budget_ree80_arcsec: f64,
    /// Budget for the exposed PSF's ellipticity (CSST survey camera: 0.15).
    pub budget_ellipticity: f64,
}

/// Arcseconds per radian.
const ARCSEC_PER_RAD: f64 = 206_264.806_247_096_36;

impl Default for PointingParameters {
    /// **Illustrative defaults, not CSST data**: four modes sized so that the shutter's default stroke
    /// gives milliarcsecond-level LOS jitter. Replace them with the modal data of your own
    /// finite-element model. The shutter frame is taken with its shaft (x) along the boresight, so the
    /// focal-plane LOS responds to rotations about y and z.
    ///
    /// | mode | f [Hz] | ζ | stands for | LOS direction (x, y) | static LOS per unit load |
    /// |---|---|---|---|---|---|
    /// | 1 | 2 | 0.7 | the attitude loop | (0.8, 0.6) | 0.013″ per N·m (My, Mz) and per N (Fy, −Fz) |
    /// | 2 | 45 | 0.01 | bending of the telescope tube / camera support | (0.6, 0.8) | 4e-5″/N (Fy), 6e-5″/N (Fz) |
    /// | 3 | 120 | 0.02 | the camera structure, beside the shutter's 120 Hz rocking line | (0.8, −0.6) | 2.5e-4″/N·m (My), 2e-4″/N·m (Mz) |
    /// | 4 | 300 | 0.02 | a local optics-support mode | (0.71, 0.71) | 2e-5″/N (Fx, Fy, Fz) |
    ///
    /// *Mode 1* is a physical sketch: η = rigid-body rotation [rad] of a spacecraft with inertia
    /// I = 1e5 kg·m² about an axis tilted in the focal plane, held by a 2 Hz, ζ = 0.7 pointing loop;
    /// the shutter's moments act directly and its forces on a 1 m lever arm, so bⱼ = (1 m)/I = 1e-5
    /// per N and 1/I per N·m, and C = 206265″/rad × (0.8, 0.6). A 10 ms start or stop impulse
    /// (≈ 0.1 N·s radial, the blade's momentum m_p r ω) then tilts the LOS by ~8–9 mas, which the loop
    /// takes out within ~0.3 s; the quasi-static imbalance (0.066 N, 0.011 N·m at 0.12 Hz, far below
    /// 2 Hz) moves it by under 1 mas.
    ///
    /// *Modes 2–4* use modal coordinates normalised so that |Cₖ| = 1″ per unit coordinate (Cₖ is the
    /// LOS direction); then bₖⱼ = ωₖ² sₖⱼ with sₖⱼ the static LOS per unit load in the table. The sₖⱼ
    /// are chosen so that each mode adds of the order of a milliarcsecond at the impacts: mode 2 is
    /// rung by the ~11 N, 10 ms radial pulses (a pulse about half its period long, dynamic factor
    /// ~1.5) to ~1 mas; mode 3 is driven near resonance by the 1–3 N·m moments ringing at 120 Hz
    /// (build-up factor ~10) to a few mas; mode 4 sees the pulses quasi-statically, ~0.3 mas.
    ///
    /// Exposure: the default stroke, 0 – 2.42 s. Optics R_EE80 0.15″ (say); budgets 0.17″ and 0.15.
    fn default() -> Self {
        let attitude = 1e-5; // lever arm / inertia = 1 m / 1e5 kg·m², and 1/I per N·m
        let structural = |frequency_hz: f64, damping_ratio: f64, direction: [f64; 2], sensitivity: [f64; 6]| {
            let w = 2.0 * std::f64::consts::PI * frequency_hz;
            let norm = direction[0].hypot(direction[1]);
            PointingMode {
                frequency_hz,
                damping_ratio,
                input_gain: sensitivity.map(|s| w * w * s),
                los_gain: direction.map(|c| c / norm),
            }
        };
        let modes = vec![
            PointingMode {
                frequency_hz: 2.0,
                damping_ratio: 0.7,
                input_gain: [0.0, attitude, -attitude, 0.0, attitude, attitude],
                los_gain: [0.8 * ARCSEC_PER_RAD, 0.6 * ARCSEC_PER_RAD],
            },
            structural(45.0, 0.01, [0.6, 0.8], [0.0, 4e-5, 6e-5, 0.0, 0.0, 0.0]),
            structural(120.0, 0.02, [0.8, -0.6], [0.0, 0.0, 0.0, 0.0, 2.5e-4, 2e-4]),
            structural(300.0, 0.02, [1.0, 1.0], [2e-5, 2e-5, 2e-5, 0.0, 0.0, 0.0]),
        ];
        Self {
            modes,
            exposure_start_s: 0.0,
            exposure_duration_s: 2.42,
            optics_ree80_arcsec: 0.15,
            budget_ree80_arcsec: 0.17,
            budget_ellipticity: 0.15,
        }
    }
}

/// A problem with the pointing model's parameters, inputs, steps or states, naming the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PointingError {
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    OutOfRange { name: String, value: String, allowed: String },
    #[error("input {name} = {value} is not finite")]
    NonFiniteInput { name: String, value: f64 },
    #[error("step size h = {h_s} s is out of range: allowed 0 < h, finite")]
    BadStep { h_s: f64 },
    #[error("the step from t = {time_s} s by h = {h_s} s gives a non-finite line of sight; the state is unchanged")]
    NonFiniteState { time_s: f64, h_s: f64 },
    #[error("state snapshot: {0}")]
    Snapshot(String),
    #[error(
        "a step covering {window_s} s of the exposure window needs {panels} quadrature panels at the highest mode \
         frequency, more than {MAX_QUADRATURE_PANELS}: allowed steps ≤ {max_step_s:e} s inside the window"
    )]
    StepTooLong { window_s: f64, panels: f64, max_step_s: f64 },
}

/// Most quadrature panels (of 8 nodes each, about one per radian of the fastest mode) one step may
/// need inside the exposure window: it bounds a step's memory and time (a few MB, milliseconds).
pub const MAX_QUADRATURE_PANELS: f64 = 2e4;

fn out_of_range(name: impl Into<String>, value: f64, allowed: &str) -> PointingError {
    PointingError::OutOfRange { name: name.into(), value: format!("{value}"), allowed: allowed.into() }
}

impl PointingParameters {
    /// Checks every parameter; the error names the first bad one (mode indices 1-based).
    pub fn validate(&self) -> Result<(), PointingError> {
        let n = self.modes.len();
        if n == 0 || n > MAX_MODES {
            return Err(PointingError::OutOfRange {
                name: "modes".into(),
                value: format!("{n} modes"),
                allowed: format!("1 ≤ number of modes ≤ {MAX_MODES}"),
            });
        }
        for (i, m) in self.modes.iter().enumerate() {
            let k = i + 1;
            let f = m.frequency_hz;
            if !(f.is_finite() && (MIN_FREQUENCY_HZ..=MAX_FREQUENCY_HZ).contains(&f)) {
                let allowed = format!("{MIN_FREQUENCY_HZ:e} ≤ value ≤ {MAX_FREQUENCY_HZ} (Hz)");
                return Err(out_of_range(format!("mode[{k}].frequency"), f, &allowed));
            }
            let z = m.damping_ratio;
            if !(z.is_finite() && (0.0..1.0).contains(&z)) {
                return Err(out_of_range(
                    format!("mode[{k}].damping_ratio"),
                    z,
                    "0 ≤ value < 1 (underdamped modes only)",
                ));
            }
            for (j, &b) in m.input_gain.iter().enumerate() {
                if !b.is_finite() {
                    return Err(out_of_range(format!("mode[{k}].input_gain_{}", LOAD_NAMES[j]), b, "finite values"));
                }
            }
            for (j, &c) in m.los_gain.iter().enumerate() {
                if !c.is_finite() {
                    let axis = ["x", "y"][j];
                    return Err(out_of_range(format!("mode[{k}].los_gain_{axis}"), c, "finite values"));
                }
            }
        }
        let s = self.exposure_start_s;
        if !(s.is_finite() && s >= 0.0) {
            return Err(out_of_range("exposure.start", s, "0 ≤ value, finite (s)"));
        }
        let d = self.exposure_duration_s;
        if !(d.is_finite() && d > 0.0) {
            return Err(out_of_range("exposure.duration", d, "0 < value, finite (s)"));
        }
        if !(s + d).is_finite() {
            return Err(out_of_range("exposure.duration", d, "exposure.start + value finite"));
        }
        for (name, v) in [
            ("optics.ree80", self.optics_ree80_arcsec),
            ("budget.ree80", self.budget_ree80_arcsec),
            ("budget.ellipticity", self.budget_ellipticity),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(out_of_range(name, v, "0 < value, finite"));
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// One mode's exact response functions
// ---------------------------------------------------------------------------------------------

/// g, g', G₁, G₂ of one mode at τ ≥ 0 (see the module documentation): the Taylor series for ωτ ≤ 1,
/// the closed forms above.
fn response_functions(omega: f64, zeta: f64, tau: f64) -> [f64; 4] {
    if omega * tau <= 1.0 {
        response_series(omega, zeta, tau)
    } else {
        response_closed_form(omega, zeta, tau)
    }
}

/// Taylor series in x = ωτ with dimensionless αₙ = g⁽ⁿ⁾(0)/ωⁿ⁻¹:
/// g = τ Σₙ≥₁ αₙ xⁿ⁻¹/n!, g' = Σₙ≥₀ αₙ₊₁ xⁿ/n!, G₁ = τ² Σ αₙ xⁿ⁻¹/(n+1)!, G₂ = τ³ Σ αₙ xⁿ⁻¹/(n+2)!.
/// With |αₙ| ≤ n the truncation after 30 terms is below 30·x²⁹/30! < 1e-30 for x ≤ 1.
fn response_series(omega: f64, zeta: f64, tau: f64) -> [f64; 4] {
    const TERMS: usize = 30;
    let x = omega * tau;
    let (mut a_prev, mut a) = (0.0_f64, 1.0_f64); // α₀, α₁
    let mut pow = 1.0_f64; // xⁿ⁻¹
    let mut fact = 1.0_f64; // n!
    let (mut sg, mut sgp, mut s1, mut s2) = (0.0, 1.0, 0.0, 0.0); // g' starts with α₁ x⁰/0! = 1
    for n in 1..TERMS {
        let nf = n as f64;
        // Index n of g, G₁, G₂: αₙ xⁿ⁻¹ / n!, / (n+1)!, / (n+2)!
        let t = a * pow / fact;
        sg += t;
        s1 += t / (nf + 1.0);
        s2 += t / ((nf + 1.0) * (nf + 2.0));
        // Index n of g': αₙ₊₁ xⁿ / n!
        let a_next = -2.0 * zeta * a - a_prev;
        sgp += a_next * pow * x / fact;
        a_prev = a;
        a = a_next;
        pow *= x;
        fact *= nf + 1.0;
    }
    [tau * sg, sgp, tau * tau * s1, tau * tau * tau * s2]
}

/// The closed forms: g = e^{−στ} sin(ω_d τ)/ω_d, g' = e^{−στ}(cos ω_d τ − (σ/ω_d) sin ω_d τ),
/// ω²G₁ = 1 − g' − 2σg, ω²G₂ = τ − g − 2σG₁.
fn response_closed_form(omega: f64, zeta: f64, tau: f64) -> [f64; 4] {
    let sigma = zeta * omega;
    let omega_d = omega * (1.0 - zeta * zeta).sqrt();
    let e = (-sigma * tau).exp();
    let (s, c) = (omega_d * tau).sin_cos();
    let g = e * s / omega_d;
    let gp = e * (c - sigma * s / omega_d);
    let w2 = omega * omega;
    let g1 = (1.0 - gp - 2.0 * sigma * g) / w2;
    let g2 = (tau - g - 2.0 * sigma * g1) / w2;
    [g, gp, g1, g2]
}

/// The exact one-step map of one mode: x(τ) = Φ x(0) + Γ₀ f₀ + Γ₁ f₁.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Propagator {
    phi: [[f64; 2]; 2],
    gamma0: [f64; 2],
    gamma1: [f64; 2],
}

impl Propagator {
    fn new(omega: f64, zeta: f64, tau: f64) -> Self {
        let [g, gp, g1, g2] = response_functions(omega, zeta, tau);
        let sigma = zeta * omega;
        Self {
            phi: [[gp + 2.0 * sigma * g, g], [-omega * omega * g, gp]],
            gamma0: [g1, g],
            gamma1: [g2, g1],
        }
    }

    fn advance(&self, x: [f64; 2], f0: f64, f1: f64) -> [f64; 2] {
        [
            self.phi[0][0] * x[0] + self.phi[0][1] * x[1] + self.gamma0[0] * f0 + self.gamma1[0] * f1,
            self.phi[1][0] * x[0] + self.phi[1][1] * x[1] + self.gamma0[1] * f0 + self.gamma1[1] * f1,
        ]
    }
}

/// η(τ) = c·(η₀, η̇₀, f₀, f₁): the first row of the propagator.
fn eta_coefficients(omega: f64, zeta: f64, tau: f64) -> [f64; 4] {
    let [g, gp, g1, g2] = response_functions(omega, zeta, tau);
    [gp + 2.0 * zeta * omega * g, g, g1, g2]
}

// ---------------------------------------------------------------------------------------------
// Quadrature
// ---------------------------------------------------------------------------------------------

/// 8-point Gauss–Legendre nodes (positive half) and weights on [−1, 1].
const GL8_NODES: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
const GL8_WEIGHTS: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_27,
    0.222_381_034_453_374_48,
    0.101_228_536_290_376_26,
];

/// Composite 8-point Gauss–Legendre nodes and weights on [a, b] with ⌈(b − a)·ω_max⌉ panels
/// (2ω_max·L ≤ 2 per panel).
fn quadrature_nodes(a: f64, b: f64, omega_max: f64) -> (Vec<f64>, Vec<f64>) {
    let len = b - a;
    let panels = ((len * omega_max).ceil() as usize).max(1);
    let mut taus = Vec::with_capacity(8 * panels);
    let mut weights = Vec::with_capacity(8 * panels);
    let pl = len / panels as f64;
    for p in 0..panels {
        let lo = a + pl * p as f64;
        let hi = if p + 1 == panels { b } else { a + pl * (p + 1) as f64 };
        let mid = 0.5 * (lo + hi);
        let half = 0.5 * (hi - lo);
        for i in (0..4).rev() {
            taus.push(mid - half * GL8_NODES[i]);
            weights.push(half * GL8_WEIGHTS[i]);
        }
        for i in 0..4 {
            taus.push(mid + half * GL8_NODES[i]);
            weights.push(half * GL8_WEIGHTS[i]);
        }
    }
    (taus, weights)
}

// ---------------------------------------------------------------------------------------------
// The model
// ---------------------------------------------------------------------------------------------

#[derive(Debug, Clone, Copy)]
struct Mode {
    omega: f64,
    zeta: f64,
    b: [f64; 6],
    c: [f64; 2],
}

/// Quadrature of a whole step of one size: weights and, node-major, each mode's η coefficients.
#[derive(Debug, Clone)]
struct StepQuadrature {
    weights: Vec<f64>,
    coefficients: Vec<[f64; 4]>,
}

#[derive(Debug, Clone)]
struct StepCache {
    h_bits: u64,
    propagators: Vec<Propagator>,
    quadrature: Option<StepQuadrature>,
}

/// Entries of the step cache (co-simulation uses one or a few step sizes).
const CACHE_ENTRIES: usize = 8;
/// Whole-step quadratures with more nodes than this are not cached (recomputed when used).
const CACHE_MAX_NODES: usize = 4096;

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

/// PSF figures of the exposed image: the optical Gaussian blurred by the jitter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PsfFigures {
    pub ree80_arcsec: f64,
    pub ellipticity: f64,
    pub ree80_within_budget: bool,
    pub ellipticity_within_budget: bool,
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
    state: Vec<[f64; 2]>,
    moments: Moments,
    cache: Vec<StepCache>,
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
                zeta: m.damping_ratio,
                b: m.input_gain,
                c: m.los_gain,
            })
            .collect();
        let omega_max = modes.iter().map(|m| m.omega).fold(0.0, f64::max);
        Ok(Self {
            params: p.clone(),
            state: vec![[0.0; 2]; modes.len()],
            modes,
            omega_max,
            window: (p.exposure_start_s, p.exposure_start_s + p.exposure_duration_s),
            time_s: 0.0,
            moments: Moments::default(),
            cache: Vec::new(),
        })
    }

    pub fn parameters(&self) -> &PointingParameters {
        &self.params
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// (ηₖ, η̇ₖ) of every mode.
    pub fn modal_state(&self) -> &[[f64; 2]] {
        &self.state
    }

    /// LOS = Σₖ Cₖ ηₖ [arcsec], x and y.
    pub fn los_arcsec(&self) -> [f64; 2] {
        let mut los = [0.0; 2];
        for (m, x) in self.modes.iter().zip(&self.state) {
            los[0] += m.c[0] * x[0];
            los[1] += m.c[1] * x[0];
        }
        los
    }

    fn cache_index(&mut self, h: f64) -> usize {
        let bits = h.to_bits();
        if let Some(i) = self.cache.iter().position(|c| c.h_bits == bits) {
            return i;
        }
        if self.cache.len() == CACHE_ENTRIES {
            self.cache.remove(0);
        }
        let propagators = self.modes.iter().map(|m| Propagator::new(m.omega, m.zeta, h)).collect();
        self.cache.push(StepCache { h_bits: bits, propagators, quadrature: None });
        self.cache.len() - 1
    }

    fn quadrature(&self, a: f64, b: f64) -> StepQuadrature {
        let (taus, weights) = quadrature_nodes(a, b, self.omega_max);
        let mut coefficients = Vec::with_capacity(taus.len() * self.modes.len());
        for &tau in &taus {
            for m in &self.modes {
                coefficients.push(eta_coefficients(m.omega, m.zeta, tau));
            }
        }
        StepQuadrature { weights, coefficients }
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
        let forces: Vec<(f64, f64)> = self.modes.iter().map(|m| (dot6(&m.b, u0), dot6(&m.b, u1))).collect();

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
            let whole = lo == t0 && hi == t1;
            let idx = self.cache_index(h);
            let local;
            let quad: &StepQuadrature = if whole {
                if self.cache[idx].quadrature.is_none() {
                    let q = self.quadrature(0.0, h);
                    if q.weights.len() <= CACHE_MAX_NODES {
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
            moments = accumulate(&self.moments, quad, &self.modes, &self.state, &forces, self.los_arcsec(), hi - lo);
        }

        // State at t1.
        let idx = self.cache_index(h);
        let props = &self.cache[idx].propagators;
        let new_state: Vec<[f64; 2]> = self
            .state
            .iter()
            .zip(props)
            .zip(&forces)
            .map(|((x, p), &(f0, f1))| p.advance(*x, f0, f1))
            .collect();
        let finite = new_state.iter().all(|x| x[0].is_finite() && x[1].is_finite())
            && moments.mean.iter().all(|v| v.is_finite())
            && moments.m2.iter().flatten().all(|v| v.is_finite());
        if !finite {
            return Err(PointingError::NonFiniteState { time_s: t0, h_s: h });
        }
        self.state = new_state;
        self.moments = moments;
        self.time_s = t1;
        Ok(())
    }

    /// Jitter statistics over the part of the exposure window seen so far (time averages; all zero
    /// before the window).
    pub fn jitter(&self) -> JitterStatistics {
        let m = &self.moments;
        if m.duration_s <= 0.0 {
            return JitterStatistics {
                mean_arcsec: [0.0; 2],
                covariance_arcsec2: [[0.0; 2]; 2],
                rms_x_arcsec: 0.0,
                rms_y_arcsec: 0.0,
                duration_s: 0.0,
            };
        }
        let t = m.duration_s;
        let off = 0.5 * (m.m2[0][1] + m.m2[1][0]) / t;
        let cov = [[m.m2[0][0] / t, off], [off, m.m2[1][1] / t]];
        JitterStatistics {
            mean_arcsec: m.mean,
            covariance_arcsec2: cov,
            rms_x_arcsec: cov[0][0].max(0.0).sqrt(),
            rms_y_arcsec: cov[1][1].max(0.0).sqrt(),
            duration_s: t,
        }
    }

    /// PSF figures from the optics and the jitter covariance so far: the Gaussian optical PSF blurred
    /// by the jitter treated as Gaussian with that covariance, Σ = Σ_optics + Σ_jitter.
    pub fn psf(&self) -> PsfFigures {
        let o = optical_covariance(self.params.optics_ree80_arcsec);
        let j = self.jitter().covariance_arcsec2;
        let cov = [[o[0][0] + j[0][0], o[0][1] + j[0][1]], [o[1][0] + j[1][0], o[1][1] + j[1][1]]];
        let ree80 = encircled_energy_radius(cov, EE80);
        let e = ellipticity(cov);
        PsfFigures {
            ree80_arcsec: ree80,
            ellipticity: e,
            ree80_within_budget: ree80 <= self.params.budget_ree80_arcsec,
            ellipticity_within_budget: e <= self.params.budget_ellipticity,
        }
    }

    /// The evolving state (serde; for FMU get/set state).
    pub fn snapshot(&self) -> PointingSnapshot {
        PointingSnapshot {
            time_s: self.time_s,
            modal_state: self.state.clone(),
            window_duration_s: self.moments.duration_s,
            window_mean_arcsec: self.moments.mean,
            window_m2: self.moments.m2,
        }
    }

    /// Continues from a snapshot of a model with the same parameters (same number of modes).
    pub fn restore(&mut self, s: &PointingSnapshot) -> Result<(), PointingError> {
        if s.modal_state.len() != self.modes.len() {
            return Err(PointingError::Snapshot(format!(
                "it has {} modes, the model has {}",
                s.modal_state.len(),
                self.modes.len()
            )));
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
        self.state = s.modal_state.clone();
        self.moments = Moments { duration_s: s.window_duration_s, mean: s.window_mean_arcsec, m2: s.window_m2 };
        Ok(())
    }
}

fn dot6(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Adds the quadrature of one step's covered part to the running moments.
fn accumulate(
    old: &Moments,
    quad: &StepQuadrature,
    modes: &[Mode],
    state: &[[f64; 2]],
    forces: &[(f64, f64)],
    los_start: [f64; 2],
    duration: f64,
) -> Moments {
    let n = modes.len();
    // Shift: the running mean, or the LOS at the step start for the first piece.
    let k = if old.duration_s > 0.0 { old.mean } else { los_start };
    let mut s1 = [0.0; 2];
    let mut s2 = [[0.0; 2]; 2];
    for (node, &w) in quad.weights.iter().enumerate() {
        let coeffs = &quad.coefficients[node * n..(node + 1) * n];
        let mut los = [0.0; 2];
        for ((m, x), (c, &(f0, f1))) in modes.iter().zip(state).zip(coeffs.iter().zip(forces)) {
            let eta = c[0] * x[0] + c[1] * x[1] + c[2] * f0 + c[3] * f1;
            los[0] += m.c[0] * eta;
            los[1] += m.c[1] * eta;
        }
        let d = [los[0] - k[0], los[1] - k[1]];
        s1[0] += w * d[0];
        s1[1] += w * d[1];
        s2[0][0] += w * d[0] * d[0];
        s2[0][1] += w * d[0] * d[1];
        s2[1][1] += w * d[1] * d[1];
    }
    s2[1][0] = s2[0][1];
    // Step mean relative to k, centred step moment, then Chan's merge.
    let m = [s1[0] / duration, s1[1] / duration];
    let mut m2s = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            m2s[i][j] = s2[i][j] - duration * m[i] * m[j];
        }
    }
    let delta = [k[0] + m[0] - old.mean[0], k[1] + m[1] - old.mean[1]];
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

// ---------------------------------------------------------------------------------------------
// PSF of a 2-D Gaussian
// ---------------------------------------------------------------------------------------------

/// Eigenvalues λ₁ ≥ λ₂ ≥ 0 of a symmetric positive semi-definite 2×2 matrix (off-diagonal
/// symmetrised); None if it is not finite or has a clearly negative eigenvalue.
fn eigenvalues(cov: [[f64; 2]; 2]) -> Option<(f64, f64)> {
    let a = cov[0][0];
    let d = cov[1][1];
    let b = 0.5 * (cov[0][1] + cov[1][0]);
    if !(a.is_finite() && b.is_finite() && d.is_finite()) {
        return None;
    }
    let mean = 0.5 * (a + d);
    let r = (0.5 * (a - d)).hypot(b);
    let l1 = mean + r;
    let l2_direct = mean - r;
    if l1 < 0.0 || l2_direct < -1e-12 * l1 {
        return None;
    }
    // det/λ₁ is the accurate form of the small eigenvalue (mean − r cancels when λ₂ ≪ λ₁).
    let det = a * d - b * b;
    let l2 = if det > 0.0 && l1 > 0.0 { (det / l1).min(l1) } else { l2_direct.max(0.0) };
    Some((l1, l2))
}

/// Compensated (Neumaier) running sum: the trapezoid sums below may have millions of terms.
#[derive(Clone, Copy, Default)]
struct Sum {
    sum: f64,
    carry: f64,
}

impl Sum {
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.carry += (self.sum - t) + x;
        } else {
            self.carry += (x - t) + self.sum;
        }
        self.sum = t;
    }

    fn value(&self) -> f64 {
        self.sum + self.carry
    }
}

/// 1 − EE(R) = (1/2π) ∫₀^{2π} exp(−R²/(2ρ(t)²)) dt with ρ² = σ₁² cos²t + σ₂² sin²t, by the periodic
/// trapezoid rule on the π-periodic integrand, the number of points doubled (reusing the old ones)
/// until two successive values agree to 4 ulps (or 1e-17 absolute); also d(1 − EE)/dR.
fn outside_fraction(l1: f64, l2: f64, r: f64) -> (f64, f64) {
    let r2 = r * r;
    let f = |t: f64| -> (f64, f64) {
        let (s, c) = t.sin_cos();
        let rho2 = l1 * c * c + l2 * s * s;
        if rho2 <= 0.0 {
            return (0.0, 0.0);
        }
        let e = (-0.5 * r2 / rho2).exp();
        (e, -r / rho2 * e)
    };
    const MAX_N: usize = 1 << 22;
    let pi = std::f64::consts::PI;
    let mut n = 16usize;
    let (mut sum, mut dsum) = (Sum::default(), Sum::default());
    for j in 0..n {
        let (v, dv) = f(pi * j as f64 / n as f64);
        sum.add(v);
        dsum.add(dv);
    }
    let mut value = sum.value() / n as f64;
    let mut deriv = dsum.value() / n as f64;
    while n < MAX_N {
        // The midpoints of the current grid: with the old points, the trapezoid rule on 2n points.
        for j in 0..n {
            let (v, dv) = f(pi * (j as f64 + 0.5) / n as f64);
            sum.add(v);
            dsum.add(dv);
        }
        n *= 2;
        let new_value = sum.value() / n as f64;
        let new_deriv = dsum.value() / n as f64;
        let diff = (new_value - value).abs();
        let converged = n >= 32 && (diff <= 4.0 * f64::EPSILON * new_value.abs() || diff <= 1e-17);
        value = new_value;
        deriv = new_deriv;
        if converged {
            break;
        }
    }
    (value, deriv)
}

/// Fraction of the energy of a centred 2-D Gaussian with covariance `cov` [arcsec²] inside a circle of
/// radius `radius` [arcsec].
///
/// Exact form: with σ₁², σ₂² the eigenvalues and q(θ) = cos²θ/σ₁² + sin²θ/σ₂²,
/// EE(R) = (1/(2π σ₁σ₂)) ∫₀^{2π} (1 − exp(−R² q(θ)/2)) / q(θ) dθ. The substitution
/// tan θ = (σ₂/σ₁) tan t (so dθ/q = σ₁σ₂ dt) turns it into the equivalent, better-behaved
/// EE(R) = 1 − (1/2π) ∫₀^{2π} exp(−R²/(2(σ₁² cos²t + σ₂² sin²t))) dt, evaluated by the periodic
/// trapezoid rule (exponentially convergent; points doubled until converged to round-off).
/// Returns NaN if `cov` is not a finite symmetric positive semi-definite matrix or `radius` is NaN.
pub fn encircled_energy(cov: [[f64; 2]; 2], radius: f64) -> f64 {
    let Some((l1, l2)) = eigenvalues(cov) else { return f64::NAN };
    if radius.is_nan() {
        return f64::NAN;
    }
    if radius <= 0.0 {
        return 0.0;
    }
    if l1 == 0.0 {
        return 1.0;
    }
    1.0 - outside_fraction(l1, l2, radius).0
}

/// Radius [arcsec] containing `fraction` (0 < fraction < 1) of the energy of a centred 2-D Gaussian
/// with covariance `cov` [arcsec²], computed exactly for the elliptical Gaussian (not a circular
/// shortcut): EE(R) of [`encircled_energy`] solved for EE(R) = fraction by a safeguarded Newton
/// iteration inside the exact bracket [σ₂k, σ₁k], k = √(−2 ln(1 − fraction)) (the circular Gaussians of
/// the two eigenvalues), with bisection whenever Newton would leave the bracket, until the Newton step
/// is below 1e-13 relative (quadratic convergence: the root is then at round-off, far inside 1e-12).
/// Returns NaN for an invalid covariance or fraction; 0 for a zero covariance.
pub fn encircled_energy_radius(cov: [[f64; 2]; 2], fraction: f64) -> f64 {
    let Some((l1, l2)) = eigenvalues(cov) else { return f64::NAN };
    if !(fraction > 0.0 && fraction < 1.0) {
        return f64::NAN;
    }
    if l1 == 0.0 {
        return 0.0;
    }
    let k = (-2.0 * (1.0 - fraction).ln()).sqrt();
    let mut lo = l2.sqrt() * k;
    let mut hi = l1.sqrt() * k;
    if hi - lo <= 1e-15 * hi {
        return 0.5 * (lo + hi);
    }
    let target = 1.0 - fraction; // outside fraction at the root; decreasing in R
    let mut r = 0.5 * (lo + hi);
    for _ in 0..200 {
        let (out, dout) = outside_fraction(l1, l2, r);
        let resid = out - target;
        if resid == 0.0 {
            return r;
        }
        if resid > 0.0 {
            lo = r;
        } else {
            hi = r;
        }
        let newton = if dout < 0.0 { r - resid / dout } else { f64::NAN };
        if (newton - r).abs() <= 1e-13 * r {
            // Quadratic convergence: the error left after this step is far below the step.
            return newton;
        }
        r = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if hi - lo <= 1e-15 * hi {
            break;
        }
    }
    r
}

/// Ellipticity (a² − b²)/(a² + b²) of the second moments of `cov`: (λ₁ − λ₂)/(λ₁ + λ₂)
/// = √((c₁₁ − c₂₂)² + 4c₁₂²)/(c₁₁ + c₂₂); 0 for a zero covariance.
pub fn ellipticity(cov: [[f64; 2]; 2]) -> f64 {
    let a = cov[0][0];
    let d = cov[1][1];
    let b = 0.5 * (cov[0][1] + cov[1][0]);
    let trace = a + d;
    if trace == 0.0 {
        return 0.0;
    }
    (a - d).hypot(2.0 * b) / trace
}

/// The optical PSF as a circular Gaussian with the given R_EE80 [arcsec]: σ² I with
/// σ² = R² / (−2 ln 0.2) (since EE(R) = 1 − exp(−R²/2σ²) for a circular Gaussian).
pub fn optical_covariance(ree80_arcsec: f64) -> [[f64; 2]; 2] {
    let s2 = ree80_arcsec * ree80_arcsec / (-2.0 * (1.0 - EE80).ln());
    [[s2, 0.0], [0.0, s2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_is_exact_to_degree_15() {
        for k in 0..16 {
            let (taus, w) = quadrature_nodes(0.0, 1.0, 0.0);
            let q: f64 = taus.iter().zip(&w).map(|(t, w)| w * t.powi(k)).sum();
            let exact = 1.0 / (k as f64 + 1.0);
            assert!((q - exact).abs() < 2e-16 * 8.0, "degree {k}: {q} vs {exact}");
        }
    }

    #[test]
    fn series_and_closed_form_agree_near_the_switch() {
        // Around ωτ = 1 both forms are accurate: the series converges fast, the closed form cancels
        // by at most a factor 6/x² (G₂) ≈ 12 at x = 0.7. Compare each function relative to its scale
        // τ, 1, τ²/2, τ³/6.
        for &zeta in &[0.0, 0.02, 0.7, 0.999_999] {
            for &x in &[0.7, 1.0, 1.5] {
                let omega = 10.0;
                let tau = x / omega;
                let s = response_series(omega, zeta, tau);
                let c = response_closed_form(omega, zeta, tau);
                let scales = [tau, 1.0, tau * tau / 2.0, tau * tau * tau / 6.0];
                for i in 0..4 {
                    assert!(
                        (s[i] - c[i]).abs() <= 1e-13 * scales[i],
                        "ζ {zeta}, x {x}, function {i}: series {} vs closed form {}",
                        s[i],
                        c[i]
                    );
                }
            }
        }
    }
}
