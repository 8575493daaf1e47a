//! The PSF of a 2-D Gaussian: encircled energy, R_EE80 and ellipticity of a covariance.

/// The fraction of energy that defines R_EE80.
pub const EE80: f64 = 0.8;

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
    fn the_compensated_sum_keeps_what_plain_addition_drops() {
        // 1e16 + 1 rounds to 1e16 (the spacing there is 2): plain addition of these gives 0, the
        // compensated sum 1, whichever operand is the larger when the 1 is carried.
        for terms in [[1e16, 1.0, -1e16], [1.0, 1e16, -1e16]] {
            let mut sum = Sum::default();
            terms.iter().for_each(|&x| sum.add(x));
            assert_eq!(sum.value(), 1.0, "{terms:?}");
            assert_eq!(terms.iter().sum::<f64>(), 0.0, "plain addition loses the 1");
        }
    }

    #[test]
    fn the_outside_fractions_derivative_is_its_slope() {
        // d(1 − EE)/dR against a central difference of the value itself (step 1e-5 R: truncation
        // ~1e-10, round-off ~1e-11 relative), on an ellipse and on a circle.
        for (l1, l2, r) in [(4.58, 0.42, 2.9), (1.0, 1.0, 1.3), (2.0, 1e-4, 0.5)] {
            let (_, slope) = outside_fraction(l1, l2, r);
            let h = 1e-5 * r;
            let difference = (outside_fraction(l1, l2, r + h).0 - outside_fraction(l1, l2, r - h).0) / (2.0 * h);
            assert!(slope < 0.0 && (slope - difference).abs() <= 1e-8 * difference.abs(), "λ {l1}, {l2}, R {r}: {slope} vs {difference}");
        }
    }

    #[test]
    fn a_small_eigenvalue_is_taken_from_the_determinant() {
        // diag(1, 1e-12): mean − r cancels to 1e-4 of λ₂; det/λ₁ is exact.
        let (l1, l2) = eigenvalues([[1.0, 0.0], [0.0, 1e-12]]).unwrap();
        assert_eq!(l1, 1.0);
        assert!((l2 - 1e-12).abs() <= 1e-27, "λ₂ = {l2:e}");
        // A clearly negative eigenvalue (−1e-9 against 1e-6: far beyond round-off) is refused;
        // round-off below 1e-12 of λ₁ is not.
        assert_eq!(eigenvalues([[1e-6, 0.0], [0.0, -1e-9]]), None);
        assert_eq!(eigenvalues([[1e-6, 0.0], [0.0, -1e-19]]), Some((1e-6, 0.0)));
        // Not finite in any one entry: refused.
        for (i, j) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            let mut cov = [[2.0, 0.5], [0.5, 1.0]];
            cov[i][j] = f64::INFINITY;
            assert_eq!(eigenvalues(cov), None, "inf at ({i}, {j})");
        }
    }
}
