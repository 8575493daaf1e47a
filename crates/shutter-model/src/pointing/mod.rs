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

pub mod chain;
pub mod exchange;
mod model;
mod parameters;
mod psf;
mod quadrature;
mod response;
pub mod structure;

pub use model::{JitterStatistics, PointingModel, PointingSnapshot, PsfFigures};
pub use parameters::*;
pub use psf::{ellipticity, encircled_energy, encircled_energy_radius, optical_covariance, EE80};
