//! Composite 8-point Gauss–Legendre quadrature, for the exposure window's time integrals.

/// 8-point Gauss–Legendre nodes (positive half) and weights on [−1, 1].
const GL8_NODES: [f64; 4] = [0.183_434_642_495_649_8, 0.525_532_409_916_329, 0.796_666_477_413_626_7, 0.960_289_856_497_536_3];
const GL8_WEIGHTS: [f64; 4] = [0.362_683_783_378_362, 0.313_706_645_877_887_27, 0.222_381_034_453_374_48, 0.101_228_536_290_376_26];

/// Composite 8-point Gauss–Legendre nodes and weights on [a, b] with ⌈(b − a)·ω_max⌉ panels
/// (2ω_max·L ≤ 2 per panel).
pub(super) fn quadrature_nodes(a: f64, b: f64, omega_max: f64) -> (Vec<f64>, Vec<f64>) {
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
    fn composite_panels_cover_the_interval_and_stay_exact() {
        // ⌈(b − a)·ω_max⌉ = 13 panels of 8 nodes on [0.3, 1.6]: every node inside, in order, the
        // weights summing to the length, and polynomials to degree 15 still integrated exactly.
        let (a, b) = (0.3, 1.6);
        let (taus, w) = quadrature_nodes(a, b, 10.0);
        assert_eq!((taus.len(), w.len()), (8 * 13, 8 * 13));
        assert!(taus.windows(2).all(|p| p[0] < p[1]) && taus[0] > a && taus[taus.len() - 1] < b, "{taus:?}");
        for k in 0..16 {
            let q: f64 = taus.iter().zip(&w).map(|(t, w)| w * t.powi(k)).sum();
            let exact = (b.powi(k + 1) - a.powi(k + 1)) / (k as f64 + 1.0);
            assert!((q - exact).abs() < 1e-14 * exact.abs().max(1.0), "degree {k}: {q} vs {exact}");
        }
    }
}
