//! Linearised modes about the preload state (docs/model.md §8): undamped natural frequencies and shapes from
//! K v = ω² M v, damping ratios, damped frequencies and whirl from the eigenpairs of the damped (and
//! gyroscopic) first-order system, each damped mode matched to an undamped one by its shape.

use crate::rotor::bearing::{BearingProperties, DOF};
use crate::rotor::dynamics::{ModelError, ShutterModel};
use crate::rotor::parameters::Parameters;
use nalgebra::{Complex, SMatrix, SVector, Schur, SymmetricEigen};
use serde::Serialize;
use std::f64::consts::PI;

/// Largest |shaft speed| the gyroscopic analysis accepts [rad/s]. The drive runs at ≤ 50 rad/s; a
/// Campbell diagram may look far beyond it, but at 1e4 rad/s (95,000 rpm, a DN of 1.7e6 mm·rpm on the
/// default 18 mm pitch circle) a ball bearing is at its speed limit, and the ball centrifugal force
/// the linearisation leaves out (55 N per ball on the defaults) already exceeds the preload's Q₀.
/// Larger values are typing errors, not questions this model answers.
pub const MAX_SPEED_RAD_S: f64 = 1e4;

/// Which way the shaft axis of a rocking mode whirls: with the spin (forward) or against it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Whirl {
    Forward,
    Backward,
}

/// One mode of vibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    /// Undamped natural frequency of the shaft at rest [Hz].
    pub frequency_hz: f64,
    /// Damping ratio ζ of the damped mode of this shape (−Re λ / |λ|).
    pub damping_ratio: f64,
    /// Damped natural frequency Im λ / 2π of the damped mode of this shape [Hz], at the analysis' speed.
    pub damped_frequency_hz: f64,
    /// Shape over [x, y, z, θy, θz], scaled so the largest component is +1.
    pub shape: [f64; DOF],
    /// The coordinate that dominates the shape by kinetic energy (M_ii φ_i²), e.g. "θz (rocking)".
    pub kind: String,
    /// The whirl of a rocking mode on a spinning shaft; None at rest, for translation and for an orbit
    /// that is a line to within rounding.
    pub whirl: Option<Whirl>,
}

/// Result of `shutter-fmu modes`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalAnalysis {
    pub modes: Vec<Mode>,
    pub derived: BearingProperties,
    /// Shaft angle α at which M(α) was taken [rad].
    pub shaft_angle_rad: f64,
    /// Shaft speed for the gyroscopic term [rad/s].
    pub shaft_speed_rad_s: f64,
}

/// Iterations allowed to the eigenvalue solvers (nalgebra's default, 0, means no limit: a matrix on
/// which they stall would hang the caller). Ten-by-ten matrices converge in a few dozen.
const MAX_EIGEN_ITERATIONS: usize = 10_000;

/// An eigenvalue of the first-order system below this fraction of the system's norm has no digits
/// left: the Schur form's absolute error is about ε times the norm (2e-8 of such an eigenvalue).
const RESOLVED_FRACTION: f64 = 1e-8;

/// Roots closer than this fraction of the system's norm have eigenvectors that mix (their error is
/// about ε times the norm over their distance, here 2e-6): their shapes cannot say which mode is which.
const CLUSTER_FRACTION: f64 = 1e-10;

/// A tilt orbit flatter than this (minor over major axis, about) is a line to within rounding: no whirl.
const LEAST_ELLIPTICITY: f64 = 1e-6;

const COORDINATE_NAMES: [&str; DOF] = ["x (axial)", "y (radial)", "z (radial)", "θy (rocking)", "θz (rocking)"];

const STATE: usize = 2 * DOF;
type Square = SMatrix<f64, DOF, DOF>;
type ComplexShape = SVector<Complex<f64>, DOF>;
type ComplexState = SVector<Complex<f64>, STATE>;

/// A mode of the damped, gyroscopic system: a complex pair, or two real roots of one shape (overdamped).
#[derive(Debug, Clone)]
struct DampedMode {
    omega_n: f64,
    zeta: f64,
    omega_d: f64,
    /// Displacement part of the eigenvector of the root with Im λ > 0 (of the slower real root).
    shape: ComplexShape,
}

/// Modes of the linearised model at shaft angle `angle` and speed `omega` (gyroscopic term).
pub fn analyse(params: &Parameters, angle_rad: f64, omega_rad_s: f64) -> Result<ModalAnalysis, ModelError> {
    if !angle_rad.is_finite() {
        return Err(ModelError::Modal { why: format!("shaft angle = {angle_rad} rad is out of range: allowed any finite value") });
    }
    if !(omega_rad_s.abs() <= MAX_SPEED_RAD_S) {
        return Err(ModelError::Modal {
            why: format!("shaft speed = {omega_rad_s} rad/s is out of range: allowed -{MAX_SPEED_RAD_S} ≤ speed ≤ {MAX_SPEED_RAD_S}"),
        });
    }
    let model = ShutterModel::new(params)?;
    let cage_angle = model.cage_ratio() * angle_rad;
    let mass = model.mass_matrix(angle_rad);
    let (stiffness, damping) = model.linear_stiffness_damping(cage_angle);

    // Symmetric form: with M = L Lᵀ, A = L⁻¹ K L⁻ᵀ has eigenvalues ω² and eigenvectors Lᵀ v.
    // Masses and inertias that are valid but extreme (5e-324 kg·m² is > 0) can still make these
    // matrices singular or non-finite in floating point: that is an error, never a panic or a hang.
    let modal = |why: &str| {
        ModelError::Modal {
        why: format!("{why} (the rotor's mass and inertias, composed from shaft.* and blade.*, and the bearing stiffness differ by too many orders of magnitude)"),
    }
    };
    let chol = mass.cholesky().ok_or_else(|| modal("the mass matrix is not positive definite in floating point"))?;
    let l_inv = chol.l().try_inverse().ok_or_else(|| modal("the mass matrix's Cholesky factor is singular"))?;
    let a = l_inv * stiffness * l_inv.transpose();
    let a = (a + a.transpose()) * 0.5;
    if !a.iter().all(|v| v.is_finite()) {
        return Err(modal("the mass-normalised stiffness is not finite"));
    }
    let eigen = SymmetricEigen::try_new(a, f64::EPSILON, MAX_EIGEN_ITERATIONS)
        .ok_or_else(|| modal("the symmetric eigenvalue iteration did not converge"))?;
    let mut undamped: Vec<(f64, [f64; DOF])> = (0..DOF)
        .map(|i| {
            let v = l_inv.transpose() * eigen.eigenvectors.column(i);
            let largest = v.iter().copied().fold(0.0f64, |m, x| if x.abs() > m.abs() { x } else { m });
            let shape = std::array::from_fn(|k| v[k] / largest);
            (eigen.eigenvalues[i].max(0.0).sqrt(), shape)
        })
        .collect();
    undamped.sort_by(|p, q| p.0.total_cmp(&q.0));
    let scale = undamped.last().map_or(0.0, |u| u.0);

    let at_fault = |why: String| ModelError::Modal {
        why: format!(
            "{why} (the damping, bearing.contact_damping and mount.*_damping, outweighs the stiffness, bearing.preload \
             and mount.*_stiffness, by too many orders of magnitude, or the rotor's mass and inertias (shaft.*, blade.*) are too far apart)"
        ),
    };
    let (roots, norm) = damped_roots(&mass, &stiffness, &(damping + model.gyroscopic_matrix(omega_rad_s)), scale).map_err(at_fault)?;
    let damped = damped_modes_by_shape(&undamped, &roots, &mass, norm).map_err(at_fault)?;
    let modes: Vec<Mode> = undamped
        .iter()
        .zip(&damped)
        .map(|(&(omega_n, shape), d)| {
            // By kinetic energy, M_ii φ_i²: the shape's components are in m and rad, and with the
            // translation–tilt coupling C(α) the translation modes carry tilt of a larger number.
            let energy = |i: usize| mass[(i, i)] * shape[i] * shape[i];
            let dominant = (0..DOF).max_by(|&p, &q| energy(p).total_cmp(&energy(q))).unwrap_or(0);
            Mode {
                frequency_hz: omega_n / (2.0 * PI),
                damping_ratio: d.zeta,
                damped_frequency_hz: d.omega_d / (2.0 * PI),
                shape,
                kind: COORDINATE_NAMES[dominant].to_string(),
                whirl: whirl(d, &mass, omega_rad_s),
            }
        })
        .collect();
    // A passive system (C ≥ 0, G skew) has ζ ≥ 0; a negative or non-finite figure is rounding, not physics.
    for m in &modes {
        let finite = [m.frequency_hz, m.damping_ratio, m.damped_frequency_hz].iter().chain(&m.shape).all(|v| v.is_finite());
        if !finite || m.damping_ratio < -1e-6 || !(m.frequency_hz > 0.0) {
            return Err(at_fault(format!(
                "the {} mode came out at {:e} Hz with ζ = {:e}, lost in rounding",
                m.kind, m.frequency_hz, m.damping_ratio
            )));
        }
    }
    Ok(ModalAnalysis { modes, derived: model.balls().properties().clone(), shaft_angle_rad: angle_rad, shaft_speed_rad_s: omega_rad_s })
}

/// A root λ (Im λ ≥ 0) of the damped first-order system and the displacement part of its eigenvector.
#[derive(Debug, Clone)]
struct Root {
    lambda: Complex<f64>,
    shape: ComplexShape,
}

/// The roots of ẋ = [[0, I], [−M⁻¹K, −M⁻¹C]] x with Im λ ≥ 0 (the others are their conjugates), each
/// with its shape, and the norm of the system matrix (the scale of its rounding). `scale` > 0 [rad/s]
/// scales the velocities (state [q, q̇/scale]), so that the matrix's two blocks are of one size.
fn damped_roots(mass: &Square, stiffness: &Square, damping: &Square, scale: f64) -> Result<(Vec<Root>, f64), String> {
    let not_finite = || "the damped first-order system is not finite".to_string();
    if !(scale.is_finite() && scale > 0.0) {
        return Err(not_finite());
    }
    let m_inv = mass.try_inverse().ok_or_else(not_finite)?;
    let mut a = SMatrix::<f64, STATE, STATE>::zeros();
    let mk = -(m_inv * stiffness) / scale;
    let mc = -(m_inv * damping);
    for i in 0..DOF {
        a[(i, DOF + i)] = scale;
        for k in 0..DOF {
            a[(DOF + i, k)] = mk[(i, k)];
            a[(DOF + i, DOF + k)] = mc[(i, k)];
        }
    }
    if !a.iter().all(|v| v.is_finite()) {
        return Err(not_finite());
    }
    let eigenvalues = Schur::try_new(a, f64::EPSILON, MAX_EIGEN_ITERATIONS)
        .ok_or_else(|| "the Schur iteration on the damped first-order system did not converge".to_string())?
        .complex_eigenvalues();
    let norm = a.norm();
    let smallest = eigenvalues.iter().map(|l| l.norm()).fold(f64::INFINITY, f64::min);
    if !(smallest >= RESOLVED_FRACTION * norm) {
        return Err(format!(
            "the slowest root of the damped system, |λ| = {smallest:.3e} 1/s, is below {RESOLVED_FRACTION:e} of the system's \
             scale {norm:.3e} 1/s and lost in rounding"
        ));
    }
    let system = a.map(|v| Complex::new(v, 0.0));
    let mut roots = Vec::new();
    for (seed, &lambda) in eigenvalues.iter().filter(|l| l.im >= 0.0).enumerate() {
        let v = eigenvector(&system, lambda, norm, seed)
            .ok_or_else(|| format!("no eigenvector of the damped system at λ = {lambda:.3e} 1/s"))?;
        let shape = ComplexShape::from_fn(|k, _| v[k]);
        if lambda.im > CLUSTER_FRACTION * norm || lambda.im == 0.0 {
            roots.push(Root { lambda, shape });
        } else {
            // A pair closer to the real axis than rounding resolves is a repeated real root split by
            // rounding (two overdamped modes of one frequency, the radial pair): two real roots.
            roots.extend([Root { lambda: Complex::new(lambda.re, 0.0), shape }, Root { lambda: Complex::new(lambda.re, 0.0), shape }]);
        }
    }
    Ok((roots, norm))
}

/// The damped mode of each undamped shape (`undamped` in increasing ωₙ), from the roots by shape.
///
/// Undamped modes of one frequency (the radial pair; the rocking pair at I₁ = I₂) form a group: any
/// basis of their plane is as good as another, and so is any basis the eigensolver gives for a
/// repeated damped root, so a root is matched to a group by the share of its shape in the group's
/// plane (the sum of its MACs with the group's M-orthogonal shapes), not to a member. A group of g
/// modes takes g complex roots or 2g real ones (an overdamped mode is two real roots), greedily by the
/// largest share. Greedy suffices for five modes: the gyroscopic term only couples θy with θz, and
/// within that pair the matching whirl has a share above ½ (the lower, backward whirl leans to the
/// larger inertia; docs/model.md §8), while the translations it leaves alone keep a share near 1.
/// Within a group, real roots pair slowest with fastest (a repeated overdamped mode repeats its two
/// values), and the group's damped modes go to its shapes by the largest MAC. Two roots of different
/// groups closer than rounding can tell apart have mixed shapes: that is refused.
///
/// Matching at the requested speed directly, instead of following the modes up from rest in steps
/// (a Campbell tracking), needs no step size, costs one eigensolution, and cannot lose a branch where
/// two veer: the shape at rest decides, and the share of the right whirl stays above ½ at any speed.
fn damped_modes_by_shape(undamped: &[(f64, [f64; DOF])], roots: &[Root], mass: &Square, norm: f64) -> Result<Vec<DampedMode>, String> {
    let phi: Vec<ComplexShape> = undamped.iter().map(|(_, s)| ComplexShape::from_fn(|k, _| Complex::new(s[k], 0.0))).collect();
    // Frequencies of a repeated mode agree to rounding (1e-15); distinct ones here differ by far more.
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, &(w, _)) in undamped.iter().enumerate() {
        match groups.last_mut() {
            Some(g) if (w - undamped[g[0]].0).abs() <= 1e-9 * w => g.push(i),
            _ => groups.push(vec![i]),
        }
    }
    let weight = |r: &Root| if r.lambda.im > 0.0 { 2 } else { 1 };
    let mut candidates: Vec<(f64, usize, usize)> = Vec::new();
    for (g, members) in groups.iter().enumerate() {
        for (r, root) in roots.iter().enumerate() {
            candidates.push((members.iter().map(|&i| mac(&phi[i], &root.shape, mass)).sum(), g, r));
        }
    }
    candidates.sort_by(|p, q| q.0.total_cmp(&p.0).then(p.1.cmp(&q.1)).then(p.2.cmp(&q.2)));
    let mut room: Vec<usize> = groups.iter().map(|m| 2 * m.len()).collect();
    let mut group_of = vec![usize::MAX; roots.len()];
    for (_, g, r) in candidates {
        if group_of[r] == usize::MAX && room[g] >= weight(&roots[r]) {
            group_of[r] = g;
            room[g] -= weight(&roots[r]);
        }
    }
    if group_of.contains(&usize::MAX) || room.iter().any(|&n| n > 0) {
        return Err("the damped roots do not make one mode for each undamped shape".to_string());
    }
    for (a, ra) in roots.iter().enumerate() {
        for (b, rb) in roots.iter().enumerate().skip(a + 1) {
            if group_of[a] != group_of[b] && (ra.lambda - rb.lambda).norm() < CLUSTER_FRACTION * norm {
                return Err(format!(
                    "two roots of different shapes, λ = {:.6e} and {:.6e} 1/s, are closer than rounding tells apart",
                    ra.lambda, rb.lambda
                ));
            }
        }
    }

    let mut damped: Vec<Option<DampedMode>> = vec![None; undamped.len()];
    for (g, members) in groups.iter().enumerate() {
        let mine: Vec<&Root> = (0..roots.len()).filter(|&r| group_of[r] == g).map(|r| &roots[r]).collect();
        let mut modes: Vec<DampedMode> = mine
            .iter()
            .filter(|r| r.lambda.im > 0.0)
            .map(|r| {
                let w = r.lambda.norm();
                DampedMode { omega_n: w, zeta: -r.lambda.re / w, omega_d: r.lambda.im, shape: r.shape }
            })
            .collect();
        let mut real: Vec<&Root> = mine.iter().copied().filter(|r| r.lambda.im == 0.0).collect();
        real.sort_by(|p, q| p.lambda.re.abs().total_cmp(&q.lambda.re.abs()));
        for k in 0..real.len() / 2 {
            let (slow, fast) = (real[k].lambda.re, real[real.len() - 1 - k].lambda.re);
            let w = (slow * fast).sqrt();
            modes.push(DampedMode { omega_n: w, zeta: -(slow + fast) / (2.0 * w), omega_d: 0.0, shape: real[k].shape });
        }
        modes.sort_by(|p, q| p.omega_n.total_cmp(&q.omega_n));
        let shapes: Vec<[f64; DOF]> = members.iter().map(|&i| undamped[i].1).collect();
        for (k, j) in match_by_shape(&shapes, &modes, mass).into_iter().enumerate() {
            damped[members[k]] = modes.get(j).cloned();
        }
    }
    damped.into_iter().collect::<Option<Vec<_>>>().ok_or_else(|| "a damped mode is missing".to_string())
}

/// The eigenvector of `a` at its eigenvalue `lambda` by inverse iteration: three solves with
/// A − μI, μ a hair (1e-14 of the norm, a few times the eigenvalue's own rounding) off λ so that the
/// factorisation is not exactly singular, each multiplying the wanted component by |λ_other − μ| / |λ − μ|
/// against every other root's.
fn eigenvector(a: &SMatrix<Complex<f64>, STATE, STATE>, lambda: Complex<f64>, norm: f64, seed: usize) -> Option<ComplexState> {
    let shift = lambda + Complex::new(1e-14 * norm, 1e-14 * norm);
    let lu = (a - SMatrix::<Complex<f64>, STATE, STATE>::identity() * shift).lu();
    // A fixed start with no zero component and no structure, different for each root.
    let mut x = ComplexState::from_fn(|k, _| Complex::new((1.0 + (k * 7 + seed * 3) as f64).sin(), (2.0 + (k * 5 + seed) as f64).cos()));
    for _ in 0..3 {
        x = lu.solve(&x)?;
        let n = x.norm();
        if !(n.is_finite() && n > 0.0) {
            return None;
        }
        x.unscale_mut(n);
    }
    Some(x)
}

/// Modal assurance criterion of two displacement shapes, weighted by the mass matrix:
/// |φᴴ M ψ|² / ((φᴴ M φ)(ψᴴ M ψ)), 1 for one shape, 0 for shapes of two distinct undamped modes
/// (which are M-orthogonal). Unweighted, it would depend on the units of translation against tilt.
fn mac(phi: &ComplexShape, psi: &ComplexShape, mass: &Square) -> f64 {
    let m = mass.map(|v| Complex::new(v, 0.0));
    let cross = phi.dotc(&(m * psi)).norm_sqr();
    let (pp, ss) = (phi.dotc(&(m * phi)).re, psi.dotc(&(m * psi)).re);
    let value = cross / (pp * ss);
    if value.is_finite() {
        value
    } else {
        0.0
    }
}

/// For each undamped shape, the index of its damped mode: one-to-one, greedily by the largest MAC,
/// ties going to the lower undamped and the lower damped mode (both lists in increasing ωₙ).
fn match_by_shape(shapes: &[[f64; DOF]], damped: &[DampedMode], mass: &Square) -> Vec<usize> {
    let mut candidates: Vec<(f64, usize, usize)> = Vec::new();
    for (i, s) in shapes.iter().enumerate() {
        let phi = ComplexShape::from_fn(|k, _| Complex::new(s[k], 0.0));
        for (j, d) in damped.iter().enumerate() {
            candidates.push((mac(&phi, &d.shape, mass), i, j));
        }
    }
    candidates.sort_by(|p, q| q.0.total_cmp(&p.0).then(p.1.cmp(&q.1)).then(p.2.cmp(&q.2)));
    let mut matched = vec![usize::MAX; shapes.len()];
    let mut taken = vec![false; damped.len()];
    for (_, i, j) in candidates {
        if matched[i] == usize::MAX && !taken[j] {
            matched[i] = j;
            taken[j] = true;
        }
    }
    matched
}

/// Forward or backward whirl of a damped mode on a shaft spinning at `omega`. The axis' tip is at
/// (y, z) = (θz, −θy) (docs/model.md §1 at a = 1), so it turns about +x at θy θ̇z − θz θ̇y; for the motion
/// Re(ψ e^{iω_d t}) that averages −ω_d Im(ψ̄_θy ψ_θz). Only for a mode mostly in tilt (by kinetic energy)
/// whose orbit is not flat.
fn whirl(d: &DampedMode, mass: &Square, omega: f64) -> Option<Whirl> {
    if omega == 0.0 || d.omega_d <= 0.0 {
        return None;
    }
    let (ty, tz) = (d.shape[3], d.shape[4]);
    let mut tilt = ComplexShape::zeros();
    tilt[3] = ty;
    tilt[4] = tz;
    let m = mass.map(|v| Complex::new(v, 0.0));
    let share = tilt.dotc(&(m * tilt)).re / d.shape.dotc(&(m * d.shape)).re;
    let turning = -2.0 * (ty.conj() * tz).im / (ty.norm_sqr() + tz.norm_sqr());
    if !(share >= 0.5 && turning.abs() >= LEAST_ELLIPTICITY) {
        return None;
    }
    // By the signs, not by turning·ω > 0: that product underflows to 0 below |ω| ≈ 1e-318 rad/s.
    Some(if turning.signum() == omega.signum() { Whirl::Forward } else { Whirl::Backward })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn why(result: Result<ModalAnalysis, ModelError>) -> String {
        match result {
            Err(ModelError::Modal { why }) => why,
            other => panic!("expected a modal error, got {other:?}"),
        }
    }

    #[test]
    fn a_non_finite_angle_is_refused_by_name_not_blamed_on_the_mass_matrix() {
        let p = Parameters::default();
        for angle in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let why = why(analyse(&p, angle, 0.0));
            assert!(why.starts_with(&format!("shaft angle = {angle} rad is out of range")), "{why}");
        }
        assert!(analyse(&p, 1e6, 0.0).is_ok(), "a large but finite angle is an angle");
    }

    #[test]
    fn the_speed_is_refused_beyond_its_stated_limit_and_accepted_on_it() {
        let p = Parameters::default();
        for speed in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1.000_001e4, -2e4, 1e300] {
            let why = why(analyse(&p, 0.0, speed));
            assert!(why.contains(&format!("shaft speed = {speed} rad/s is out of range: allowed -10000 ≤ speed ≤ 10000")), "{why}");
        }
        for speed in [MAX_SPEED_RAD_S, -MAX_SPEED_RAD_S] {
            assert!(analyse(&p, 0.0, speed).is_ok(), "{speed} rad/s is allowed");
        }
    }

    /// bearing.preload = 1e-300 N is > 0, but its k_b ≈ 4e-94 N/m against c_b = 1380 N·s/m puts the slow
    /// roots (k/c ≈ 1e-97 1/s) 1e-101 below the fast ones: lost in rounding, once printed as ζ = −inf.
    /// Every preload either gives this error or figures that are right: with C = (c_b/k_b) K (no mounts),
    /// ζ = (c_b/k_b) ωₙ / 2 for every mode at rest, however overdamped (ζ ≈ 90 at 1e-12 N).
    #[test]
    fn a_preload_too_small_to_resolve_is_refused_naming_it_and_every_figure_given_is_right() {
        let mut p = Parameters::default();
        p.bearing.preload = 1e-300;
        let why = why(analyse(&p, 0.0, 0.0));
        assert!(why.contains("lost in rounding") && why.contains("bearing.preload") && why.contains("bearing.contact_damping"), "{why}");
        let (mut refused, mut overdamped) = (0, 0);
        for exponent in (-300..=6).rev() {
            p.bearing.preload = 10f64.powi(exponent);
            for speed in [0.0, 1e3] {
                match analyse(&p, 0.3, speed) {
                    Ok(a) => {
                        let beta = p.bearing.contact_damping / a.derived.ball_stiffness_n_per_m;
                        for m in &a.modes {
                            let figures = [m.frequency_hz, m.damping_ratio, m.damped_frequency_hz];
                            assert!(figures.iter().chain(&m.shape).all(|v| v.is_finite()), "preload 1e{exponent} N: {m:?}");
                            assert!(m.damping_ratio >= 0.0 && m.frequency_hz > 0.0, "preload 1e{exponent} N: {m:?}");
                            let zeta = beta * 2.0 * PI * m.frequency_hz / 2.0;
                            if speed == 0.0 {
                                assert!(
                                    (m.damping_ratio - zeta).abs() <= 1e-6 * zeta,
                                    "preload 1e{exponent} N: ζ = {} against {zeta}",
                                    m.damping_ratio
                                );
                                overdamped += usize::from(zeta > 1.0);
                            }
                        }
                    }
                    Err(e) => {
                        assert!(e.to_string().contains("bearing.preload"), "preload 1e{exponent} N: {e}");
                        refused += 1;
                    }
                }
            }
        }
        // Refused from 1e-15 N down (572 of 614 today); 1e-12 N is still answered, overdamped in every mode.
        assert!((540..600).contains(&refused) && overdamped > 0, "{refused} of 614 refused, {overdamped} overdamped modes");
    }

    /// The greedy assignment is one-to-one and takes the largest MAC first, even where the sort orders differ.
    #[test]
    fn shapes_are_matched_one_to_one_by_the_largest_mac() {
        let mass = Square::identity();
        let unit = |k: usize| ComplexShape::from_fn(|i, _| Complex::new(if i == k { 1.0 } else { 0.0 }, 0.0));
        let damped: Vec<DampedMode> = [4usize, 0, 2, 1, 3]
            .iter()
            .enumerate()
            .map(|(n, &k)| DampedMode {
                omega_n: n as f64,
                zeta: 0.0,
                omega_d: 0.0,
                shape: unit(k) + unit((k + 1) % DOF) * Complex::new(0.3, 0.0),
            })
            .collect();
        let shapes: Vec<[f64; DOF]> = (0..DOF).map(|k| std::array::from_fn(|i| if i == k { 1.0 } else { 0.0 })).collect();
        assert_eq!(match_by_shape(&shapes, &damped, &mass), vec![1, 3, 2, 4, 0]);
    }

    fn c(re: f64, im: f64) -> Complex<f64> {
        Complex::new(re, im)
    }

    /// A symmetric positive definite matrix with couplings everywhere: diagonally dominant.
    fn coupled(diagonal: [f64; DOF], coupling: f64) -> Square {
        Square::from_fn(|i, k| if i == k { diagonal[i] } else { coupling / (1.0 + (i + k) as f64) })
    }

    /// |φᴴMψ|² / ((φᴴMφ)(ψᴴMψ)) is the squared cosine between φ and ψ in the M inner product: 1 for
    /// a shape against itself and against any complex multiple of it, 0 against an M-orthogonal shape,
    /// symmetric, and at most 1 (Cauchy–Schwarz).
    #[test]
    fn mac_is_the_squared_cosine_of_two_shapes_in_the_mass_inner_product() {
        let mass = coupled([2.0, 2.0, 2.0, 3e-3, 5e-3], 1e-4);
        let phi = ComplexShape::from_fn(|k, _| c(1.0 + k as f64, 0.5 - 0.3 * k as f64));
        let psi = ComplexShape::from_fn(|k, _| c((k as f64).cos(), 2.0 * (k as f64).sin()));
        for factor in [c(1.0, 0.0), c(-3e-4, 2e-4), c(0.0, 7e3)] {
            assert!((mac(&phi, &(phi * factor), &mass) - 1.0).abs() <= 1e-14, "φ against {factor} φ");
        }
        let m = mass.map(|v| c(v, 0.0));
        let orthogonal = psi - phi * (phi.dotc(&(m * psi)) / phi.dotc(&(m * phi)));
        assert!(mac(&phi, &orthogonal, &mass) <= 1e-26, "φ against a shape M-orthogonal to it");
        let (forth, back) = (mac(&phi, &psi, &mass), mac(&psi, &phi, &mass));
        assert!((forth - back).abs() <= 1e-15 && forth > 0.0 && forth < 1.0, "{forth} and {back}");
        // The same cosine with the shapes scaled apart: the MAC does not see their sizes.
        assert!((mac(&(phi * c(1e3, 0.0)), &(psi * c(0.0, 1e-3)), &mass) - forth).abs() <= 1e-14);
    }

    /// ‖(λ²M + λC + K) q‖ against the size of its terms: 0 up to rounding for an eigenpair.
    fn residual(mass: &Square, damping: &Square, stiffness: &Square, root: &Root) -> f64 {
        let cm = |a: &Square| a.map(|v| c(v, 0.0));
        let l = root.lambda;
        let q = &root.shape;
        let r = cm(mass) * q * (l * l) + cm(damping) * q * l + cm(stiffness) * q;
        r.norm() / ((l.norm_sqr() * mass.norm() + l.norm() * damping.norm() + stiffness.norm()) * q.norm())
    }

    /// Every root solves the quadratic eigenproblem with its shape, the roots count ten with their
    /// conjugates, and a change of the unit of time (K t², C t: every root times t) changes no shape:
    /// the inverse iteration's shift must follow the system's scale, or at t = 1e-9 it lands nearer
    /// another root than its own.
    #[test]
    fn each_damped_root_solves_the_quadratic_eigenproblem_in_any_unit_of_time() {
        let mass = coupled([1.0, 2.0, 3.0, 0.5, 0.7], 0.05);
        let stiffness = coupled([1.0, 4.0, 9.0, 2.0, 5.0], 0.3);
        // Damping with a skew (gyroscopic) part, not proportional to M or K.
        let damping = coupled([0.05, 0.02, 0.1, 0.03, 0.01], 0.004) + Square::from_fn(|i, k| 0.2 * (i as f64 - k as f64));
        let (reference, _) = damped_roots(&mass, &stiffness, &damping, 3.0).unwrap();
        for t in [1.0, 1e-9, 1e6] {
            let (roots, _) = damped_roots(&mass, &(stiffness * (t * t)), &(damping * t), 3.0 * t).unwrap();
            let count: usize = roots.iter().map(|r| if r.lambda.im > 0.0 { 2 } else { 1 }).sum();
            assert_eq!(count, STATE, "t = {t}");
            for root in &roots {
                let e = residual(&mass, &(damping * t), &(stiffness * (t * t)), root);
                assert!(e <= 1e-10, "t = {t}: λ = {} leaves a residual of {e:e}", root.lambda);
                let near = reference.iter().map(|r| (r.lambda * t - root.lambda).norm()).fold(f64::INFINITY, f64::min);
                assert!(near <= 1e-10 * root.lambda.norm(), "t = {t}: λ = {} is no root at t = 1 times t", root.lambda);
            }
        }
    }

    /// The slowest root is kept at twice the resolved fraction of the system's norm and refused at half
    /// of it. M = I, C = I, K = diag(k, 1, 2, 3, 4) at scale 1: the slow root of λ² + λ + k = 0 is −r for
    /// k = r(1 − r), the others have |λ| = √kᵢ ≥ 1, and ‖A‖ = √(5 + k² + 30 + 5) (Frobenius).
    #[test]
    fn the_slowest_root_is_refused_below_the_resolved_fraction_of_the_norm_and_kept_above_it() {
        for (fraction, kept) in [(2.0, true), (0.5, false)] {
            let r = fraction * RESOLVED_FRACTION * 40f64.sqrt();
            let k = r * (1.0 - r);
            let stiffness = Square::from_diagonal(&SVector::from([k, 1.0, 2.0, 3.0, 4.0]));
            let result = damped_roots(&Square::identity(), &stiffness, &Square::identity(), 1.0);
            match result {
                Ok((roots, norm)) => {
                    assert!(kept, "|λ| = {r:e} is {fraction} of the resolved fraction: refused");
                    assert!((norm - (40.0 + k * k).sqrt()).abs() <= 1e-14 * norm);
                    let slowest = roots.iter().map(|x| x.lambda.norm()).fold(f64::INFINITY, f64::min);
                    assert!((slowest - r).abs() <= 1e-6 * r, "slowest |λ| = {slowest:e} against {r:e}");
                }
                Err(why) => assert!(!kept && why.contains("lost in rounding"), "{fraction}: {why}"),
            }
        }
    }

    /// The velocity scale must be a positive number of rad/s; any other is the caller's error.
    #[test]
    fn a_velocity_scale_that_is_not_positive_and_finite_is_refused() {
        let k = Square::from_diagonal(&SVector::from([1.0, 2.0, 3.0, 4.0, 5.0]));
        assert!(damped_roots(&Square::identity(), &k, &(k * 0.01), 2.0).is_ok());
        for scale in [-2.0, 0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(damped_roots(&Square::identity(), &k, &(k * 0.01), scale).is_err(), "scale {scale}");
        }
    }

    /// Five undamped modes ωₖ = k + 1 of shapes eₖ (M = I), and a damped root of each shape at
    /// λ = ωₖ(−ζ + i√(1 − ζ²)).
    fn unit_modes(zeta: f64) -> (Vec<(f64, [f64; DOF])>, Vec<Root>) {
        let unit = |k: usize| -> [f64; DOF] { std::array::from_fn(|i| if i == k { 1.0 } else { 0.0 }) };
        let undamped: Vec<(f64, [f64; DOF])> = (0..DOF).map(|k| ((k + 1) as f64, unit(k))).collect();
        let roots = undamped
            .iter()
            .map(|&(w, s)| Root { lambda: c(-zeta * w, w * (1.0 - zeta * zeta).sqrt()), shape: ComplexShape::from_fn(|i, _| c(s[i], 0.0)) })
            .collect();
        (undamped, roots)
    }

    #[test]
    fn each_shape_gets_the_damped_root_of_its_shape_with_its_closed_form_figures() {
        let zeta = 0.05;
        let (undamped, mut roots) = unit_modes(zeta);
        roots.reverse(); // the order of the roots is not the order of the modes
        let damped = damped_modes_by_shape(&undamped, &roots, &Square::identity(), 10.0).unwrap();
        for (&(w, _), d) in undamped.iter().zip(&damped) {
            assert!((d.omega_n - w).abs() <= 1e-14 * w && (d.zeta - zeta).abs() <= 1e-14, "{w}: {d:?}");
            assert!((d.omega_d - w * (1.0 - zeta * zeta).sqrt()).abs() <= 1e-14 * w, "{w}: {d:?}");
        }
    }

    /// Four complex roots for five shapes, or six, do not make one mode for each shape.
    #[test]
    fn roots_that_do_not_make_one_mode_for_each_shape_are_refused() {
        let (undamped, roots) = unit_modes(0.05);
        let few = &roots[..DOF - 1];
        let many: Vec<Root> = roots.iter().chain(&roots[..1]).cloned().collect();
        for wrong in [few, &many[..]] {
            let why = damped_modes_by_shape(&undamped, wrong, &Square::identity(), 10.0).unwrap_err();
            assert!(why.contains("do not make one mode for each undamped shape"), "{} roots: {why}", wrong.len());
        }
    }

    /// Two roots of different shapes 1e-12 of the norm apart are closer than rounding resolves (their
    /// computed shapes would mix): refused, though here their shapes are exact.
    #[test]
    fn roots_of_two_shapes_closer_than_rounding_resolves_are_refused() {
        let (undamped, mut roots) = unit_modes(0.05);
        let norm = 10.0;
        roots[1].lambda = roots[0].lambda + c(1e-12 * norm, 0.0);
        let why = damped_modes_by_shape(&undamped, &roots, &Square::identity(), norm).unwrap_err();
        assert!(why.contains("closer than rounding tells apart"), "{why}");
    }

    /// A damped mode of pure tilt ψ = a (1, i e) at ω_d = 1 (M = I).
    fn tilting(a: Complex<f64>, e: f64) -> DampedMode {
        let mut shape = ComplexShape::zeros();
        shape[3] = a;
        shape[4] = a * c(0.0, e);
        DampedMode { omega_n: 1.0, zeta: 0.0, omega_d: 1.0, shape }
    }

    /// The tip of the axis, (y, z) = (θz, −θy), turns about +x at y ż − z ẏ = θy θ̇z − θz θ̇y, of one sign
    /// all around an ellipse; at t = 0 of Re(ψ e^{iω_d t}), θ = Re ψ and θ̇ = −ω_d Im ψ.
    fn tip_turns_positively(d: &DampedMode) -> bool {
        let (ty, tz) = (d.shape[3], d.shape[4]);
        let (dty, dtz) = (-d.omega_d * ty.im, -d.omega_d * tz.im);
        ty.re * dtz - tz.re * dty > 0.0
    }

    /// Forward when the tip turns with the spin, backward against it, at any speed (down to the least
    /// subnormal) and for the shape at any complex scale; none for an orbit flatter than the least
    /// ellipticity (minor over major axis e), however the shape is scaled.
    #[test]
    fn whirl_follows_the_turning_of_the_axis_tip_at_any_scale_of_the_shape() {
        let mass = Square::identity();
        for a in [c(1.0, 0.0), c(-3e-4, 4e-4), c(0.0, 2e3)] {
            for e in [1.0, -1.0, 0.2, -0.2, 1e-5, -1e-5] {
                let d = tilting(a, e);
                for omega in [50.0, -50.0, 1e4, 5e-324, -5e-324] {
                    let forward = tip_turns_positively(&d) == (omega > 0.0);
                    let want = Some(if forward { Whirl::Forward } else { Whirl::Backward });
                    assert_eq!(whirl(&d, &mass, omega), want, "ψ = {a} (1, {e} i), Ω = {omega:e}");
                }
            }
            for e in [0.0, 1e-7, -1e-7] {
                for omega in [50.0, -1e4] {
                    assert_eq!(whirl(&tilting(a, e), &mass, omega), None, "ψ = {a} (1, {e} i) is a line, Ω = {omega}");
                }
            }
        }
    }

    /// At rest there is no spin to whirl with or against, even for a circular orbit (the repeated
    /// rocking pair of an isotropic rotor has such shapes); a real root does not go round at all.
    #[test]
    fn no_whirl_at_rest_or_for_a_root_that_does_not_oscillate() {
        let mass = Square::identity();
        let circle = tilting(c(1.0, 0.0), 1.0);
        assert_eq!(whirl(&circle, &mass, 0.0), None);
        assert_eq!(whirl(&circle, &mass, -0.0), None);
        assert_eq!(whirl(&DampedMode { omega_d: 0.0, ..circle.clone() }, &mass, 50.0), None);
    }
}
