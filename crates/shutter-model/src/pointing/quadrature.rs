//! Composite Gauss–Legendre quadrature for the exposure window's time integrals, its order chosen
//! per interval so that the fewest nodes reach round-off.
//!
//! The integrands are products of two modal responses: they vary no faster than e^{i·2ω_max·τ}. The
//! n-point rule's error on a panel of length L is L^{2n+1}(n!)⁴/((2n+1)((2n)!)³)·max|f⁽²ⁿ⁾|, so
//! relative to L·max|f| it is x^{2n}(n!)⁴/((2n+1)((2n)!)³) with x = 2ω_max·L. [`order_limit`] gives
//! for each order the largest x that keeps this below [`ROUND_OFF`]: 8 points reach it only for
//! x ≤ 2.2, 32 points for x ≤ 52, 64 for x ≤ 140. An interval takes the order and panel count with
//! the fewest nodes: a short step one panel of the lowest order that suffices, a long one 64-point
//! panels (0.46 nodes per unit of x, an eighth of what 8-point panels need).

use std::sync::OnceLock;

/// The relative error each panel is held to.
const ROUND_OFF: f64 = 1e-17;
/// The orders on offer.
const MIN_ORDER: usize = 8;
const MAX_ORDER: usize = 64;

/// ln n!.
fn ln_factorial(n: usize) -> f64 {
    (2..=n).map(|i| (i as f64).ln()).sum()
}

/// The largest x = 2ω_max·L whose bound x^{2n}(n!)⁴/((2n+1)((2n)!)³) stays below [`ROUND_OFF`], less
/// 1 % (the bound is asymptotic in its constant; the test checks each limit on an integrand).
fn order_limit(n: usize) -> f64 {
    let ln_constant = 4.0 * ln_factorial(n) - ((2 * n + 1) as f64).ln() - 3.0 * ln_factorial(2 * n);
    0.99 * ((ROUND_OFF.ln() - ln_constant) / (2 * n) as f64).exp()
}

/// Gauss–Legendre nodes and weights on [−1, 1], ascending: Newton's method on Pₙ from the
/// Chebyshev-like first guesses, to round-off.
fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = vec![0.0; n];
    let mut weights = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut derivative = 0.0;
        for _ in 0..100 {
            // P_n(x) and P_n'(x) by the three-term recurrence.
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            derivative = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / derivative;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * derivative * derivative);
        nodes[i] = -x;
        nodes[n - 1 - i] = x;
        weights[i] = w;
        weights[n - 1 - i] = w;
    }
    (nodes, weights)
}

/// The n-point rule, computed once per process.
fn rule(n: usize) -> &'static (Vec<f64>, Vec<f64>) {
    static RULES: [OnceLock<(Vec<f64>, Vec<f64>)>; MAX_ORDER + 1] = [const { OnceLock::new() }; MAX_ORDER + 1];
    RULES[n].get_or_init(|| gauss_legendre(n))
}

/// The limits of [`order_limit`], computed once.
fn limits() -> &'static [f64; MAX_ORDER + 1] {
    static LIMITS: OnceLock<[f64; MAX_ORDER + 1]> = OnceLock::new();
    LIMITS.get_or_init(|| std::array::from_fn(|n| if n >= MIN_ORDER { order_limit(n) } else { 0.0 }))
}

/// The composite rule on [a, b] for integrands of two modal responses of up to ω_max: the order and
/// panel count with the fewest nodes whose panels keep 2ω_max·L within the order's limit.
pub(super) fn quadrature_nodes(a: f64, b: f64, omega_max: f64) -> (Vec<f64>, Vec<f64>) {
    let len = b - a;
    let x = 2.0 * omega_max * len;
    let limits = limits();
    let (order, panels) = (MIN_ORDER..=MAX_ORDER)
        .map(|n| (n, ((x / limits[n]).ceil() as usize).max(1)))
        .min_by_key(|&(n, panels)| (panels * n, n))
        .expect("there are orders");
    let (unit_nodes, unit_weights) = rule(order);
    let mut taus = Vec::with_capacity(unit_nodes.len() * panels);
    let mut weights = Vec::with_capacity(unit_nodes.len() * panels);
    let pl = len / panels as f64;
    for p in 0..panels {
        let lo = a + pl * p as f64;
        let hi = if p + 1 == panels { b } else { a + pl * (p + 1) as f64 };
        let mid = 0.5 * (lo + hi);
        let half = 0.5 * (hi - lo);
        for (t, w) in unit_nodes.iter().zip(unit_weights) {
            taus.push(mid + half * t);
            weights.push(half * w);
        }
    }
    (taus, weights)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_rule_is_exact_to_degree_2n_minus_1_and_not_beyond() {
        for n in MIN_ORDER..=MAX_ORDER {
            let (x, w) = gauss_legendre(n);
            assert!(x.windows(2).all(|p| p[0] < p[1]) && x[0] > -1.0 && x[n - 1] < 1.0);
            for k in 0..2 * n {
                let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(k as i32)).sum();
                let exact = if k % 2 == 1 { 0.0 } else { 2.0 / (k as f64 + 1.0) };
                assert!((q - exact).abs() < 1e-14, "{n} points, degree {k}: {q} vs {exact}");
            }
            // Degree 2n is where a Gauss rule of n points stops being exact: its error on x²ⁿ is
            // 2²ⁿ⁺¹(n!)⁴/((2n + 1)((2n)!)²) (4.65e-5 at n = 8, 7.2e-10 at 16; below round-off beyond).
            if n <= 16 {
                let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(2 * n as i32)).sum();
                let factorial = |m: usize| (1..=m).map(|i| i as f64).product::<f64>();
                let error = 2f64.powi(2 * n as i32 + 1) * factorial(n).powi(4) / ((2 * n + 1) as f64 * factorial(2 * n).powi(2));
                let got = 2.0 / (2 * n + 1) as f64 - q;
                assert!((got / error - 1.0).abs() < 1e-4, "{n} points on x^{}: error {got:e}, theory {error:e}", 2 * n);
            }
        }
    }

    #[test]
    fn the_limits_keep_an_oscillating_product_to_round_off() {
        // ∫₀ᴸ cos(2ωτ + φ) dτ at each order's largest x = 2ωL, on one panel: the bound's 1e-17 of
        // L·max|f| plus the round-off of the sum and of the cosines.
        for n in MIN_ORDER..=MAX_ORDER {
            let limit = order_limit(n);
            let omega = 1.0;
            let len = limit / (2.0 * omega);
            let (unit, weights) = rule(n);
            for phase in [0.0, 0.7, 1.9] {
                let q: f64 =
                    unit.iter().zip(weights).map(|(t, w)| 0.5 * len * w * (2.0 * omega * 0.5 * len * (t + 1.0) + phase).cos()).sum();
                let exact = ((2.0 * omega * len + phase).sin() - phase.sin()) / (2.0 * omega);
                // cos of an argument up to x carries x·ε of its rounding.
                let tolerance = (1e-15 + 4.0 * f64::EPSILON * limit) * len;
                assert!((q - exact).abs() < tolerance, "{n} points at x = {limit}, phase {phase}: {q} vs {exact}");
            }
        }
        // The limits grow with the order, and the figures the module documentation quotes hold.
        assert!((MIN_ORDER..MAX_ORDER).all(|n| order_limit(n + 1) > order_limit(n)));
        for (n, quoted) in [(8, 2.2), (32, 52.0), (64, 140.0)] {
            assert!(order_limit(n) >= quoted && order_limit(n) < quoted + 1.0, "{n}: {}", order_limit(n));
        }
    }

    #[test]
    fn composite_panels_cover_the_interval_with_the_fewest_nodes() {
        let (a, b) = (0.3, 1.6);
        // x = 2·10·1.3 = 26: one 22-point panel (order_limit(21) = 25.5 < 26 ≤ order_limit(22) = 27.8).
        let (taus, w) = quadrature_nodes(a, b, 10.0);
        assert_eq!(taus.len(), 22);
        // x = 2·100·1.3 = 260: two 61-point panels (each x = 130: order_limit(60) = 129.2 <
        // 130 ≤ order_limit(61) = 132.0; 122 nodes), where no single panel reaches (order_limit(64) =
        // 140.5) and three panels of x = 86.7 need 45 points each (135 nodes).
        let (long, long_w) = quadrature_nodes(a, b, 100.0);
        assert_eq!(long.len(), 122);
        for (taus, w) in [(taus, w), (long, long_w)] {
            assert!(taus.windows(2).all(|p| p[0] < p[1]) && taus[0] > a && taus[taus.len() - 1] < b);
            for k in 0..16 {
                let q: f64 = taus.iter().zip(&w).map(|(t, w)| w * t.powi(k)).sum();
                let exact = (b.powi(k + 1) - a.powi(k + 1)) / (k as f64 + 1.0);
                assert!((q - exact).abs() < 1e-14 * exact.abs().max(1.0), "degree {k}: {q} vs {exact}");
            }
        }
        // A short interval: one 8-point panel.
        assert_eq!(quadrature_nodes(0.0, 1e-3, 10.0).0.len(), 8);
    }
}
