//! One mode's exact response to a load linear over a step (the module documentation of `pointing`
//! derives it): the functions g, g', G₁, G₂ and the one-step propagator built from them.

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

/// The exact one-step maps of many modes, x(τ) = Φ x(0) + Γ₀ f₀ + Γ₁ f₁, by entry: each a run over the
/// modes (padded with zero maps to a whole number of SIMD lanes), so a step advances lanes of modes.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Propagators {
    /// Φ₀₀, Φ₀₁, Γ₀[0], Γ₁[0]: the rows that give η.
    pub(super) eta: [Vec<f64>; 4],
    /// Φ₁₀, Φ₁₁, Γ₀[1], Γ₁[1]: the rows that give η̇.
    pub(super) rate: [Vec<f64>; 4],
}

impl Propagators {
    /// The maps over τ of modes (ω, ζ), padded to `padded` entries.
    pub(super) fn new(modes: impl ExactSizeIterator<Item = (f64, f64)>, tau: f64, padded: usize) -> Self {
        let mut eta: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; padded]);
        let mut rate: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; padded]);
        for (k, (omega, zeta)) in modes.enumerate() {
            let [g, gp, g1, g2] = response_functions(omega, zeta, tau);
            let sigma = zeta * omega;
            for (row, v) in eta.iter_mut().zip([gp + 2.0 * sigma * g, g, g1, g2]) {
                row[k] = v;
            }
            for (row, v) in rate.iter_mut().zip([-omega * omega * g, gp, g, g1]) {
                row[k] = v;
            }
        }
        Self { eta, rate }
    }
}

/// η(τ) = c·(η₀, η̇₀, f₀, f₁): the first row of the propagator.
pub(super) fn eta_coefficients(omega: f64, zeta: f64, tau: f64) -> [f64; 4] {
    let [g, gp, g1, g2] = response_functions(omega, zeta, tau);
    [gp + 2.0 * zeta * omega * g, g, g1, g2]
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn short_steps_of_a_fast_mode_take_the_series() {
        // ωτ = 1e-5 at ω = 1000: the closed form of G₂ would cancel to ~1e-5 (6/x² times the round-off
        // of τ/ω²); its Taylor series to x² is exact to x³ = 1e-15. Whether the series is taken
        // depends on ωτ, not on ω or τ alone.
        let (omega, zeta, tau) = (1000.0, 0.3, 1e-8);
        let x = omega * tau;
        let g2 = response_functions(omega, zeta, tau)[3];
        let taylor = tau.powi(3) * (1.0 / 6.0 - 2.0 * zeta * x / 24.0 + (4.0 * zeta * zeta - 1.0) * x * x / 120.0);
        assert!((g2 - taylor).abs() <= 1e-13 * taylor, "G₂ = {g2:e}, series by hand {taylor:e}");
    }
}
