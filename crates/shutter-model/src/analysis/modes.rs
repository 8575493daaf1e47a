//! Linearised modes about the preload state (docs/model.md §8): undamped natural frequencies and shapes from
//! K v = ω² M v, damping ratios from the eigenvalues of the damped (and gyroscopic) first-order system.

use crate::rotor::bearing::{BearingProperties, DOF};
use crate::rotor::dynamics::{ModelError, ShutterModel};
use crate::rotor::parameters::Parameters;
use nalgebra::{SMatrix, Schur, SymmetricEigen};
use serde::Serialize;
use std::f64::consts::PI;

/// One mode of vibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    /// Undamped natural frequency [Hz].
    pub frequency_hz: f64,
    /// Damping ratio ζ of the matching damped mode (−Re λ / |λ|).
    pub damping_ratio: f64,
    /// Damped natural frequency Im λ / 2π [Hz].
    pub damped_frequency_hz: f64,
    /// Shape over [x, y, z, θy, θz], scaled so the largest component is +1.
    pub shape: [f64; DOF],
    /// The coordinate that dominates the shape, e.g. "θz (rocking)".
    pub kind: String,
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

const COORDINATE_NAMES: [&str; DOF] = ["x (axial)", "y (radial)", "z (radial)", "θy (rocking)", "θz (rocking)"];

/// Modes of the linearised model at shaft angle `angle` and speed `omega` (gyroscopic term).
pub fn analyse(params: &Parameters, angle_rad: f64, omega_rad_s: f64) -> Result<ModalAnalysis, ModelError> {
    let model = ShutterModel::new(params)?;
    let cage_angle = model.cage_ratio() * angle_rad;
    let mass = model.mass_matrix(angle_rad);
    let (stiffness, damping) = model.linear_stiffness_damping(cage_angle);

    // Symmetric form: with M = L Lᵀ, A = L⁻¹ K L⁻ᵀ has eigenvalues ω² and eigenvectors Lᵀ v.
    // Masses and inertias that are valid but extreme (5e-324 kg·m² is > 0) can still make these
    // matrices singular or non-finite in floating point: that is an error, never a panic or a hang.
    let modal = |why: &str| ModelError::Modal {
        why: format!("{why} (rotor.mass, rotor.inertia_* and the bearing stiffness differ by too many orders of magnitude)"),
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

    let damped = damped_modes(&mass, &stiffness, &(damping + model.gyroscopic_matrix(omega_rad_s)))
        .ok_or_else(|| modal("the damped first-order system's eigenvalues are not finite or did not converge"))?;
    let modes = undamped
        .into_iter()
        .enumerate()
        .map(|(i, (omega_n, shape))| {
            // With the contact damping proportional to the contact stiffness, the damped modes keep the
            // undamped ωₙ, so sorting both lists pairs them.
            let (zeta, omega_d) = damped.get(i).map(|d| (d.1, d.2)).unwrap_or((0.0, omega_n));
            let dominant = (0..DOF).max_by(|&p, &q| shape[p].abs().total_cmp(&shape[q].abs())).unwrap_or(0);
            Mode {
                frequency_hz: omega_n / (2.0 * PI),
                damping_ratio: zeta,
                damped_frequency_hz: omega_d / (2.0 * PI),
                shape,
                kind: COORDINATE_NAMES[dominant].to_string(),
            }
        })
        .collect();
    Ok(ModalAnalysis { modes, derived: model.balls().properties().clone(), shaft_angle_rad: angle_rad, shaft_speed_rad_s: omega_rad_s })
}

/// (ωₙ, ζ, ω_d) of each mode of ẋ = [[0, I], [−M⁻¹K, −M⁻¹C]] x, in increasing ωₙ. An underdamped
/// mode is a complex pair λ (ωₙ = |λ|, ζ = −Re λ/|λ|, ω_d = Im λ); an overdamped one two real roots
/// with λ₁λ₂ = ωₙ² and λ₁ + λ₂ = −2ζωₙ (ω_d = 0). None if the system matrix is not finite or the
/// Schur iteration does not converge.
fn damped_modes(
    mass: &SMatrix<f64, DOF, DOF>,
    stiffness: &SMatrix<f64, DOF, DOF>,
    damping: &SMatrix<f64, DOF, DOF>,
) -> Option<Vec<(f64, f64, f64)>> {
    let m_inv = mass.try_inverse()?;
    let mut a = SMatrix::<f64, { 2 * DOF }, { 2 * DOF }>::zeros();
    let mk = -(m_inv * stiffness);
    let mc = -(m_inv * damping);
    for i in 0..DOF {
        a[(i, DOF + i)] = 1.0;
        for k in 0..DOF {
            a[(DOF + i, k)] = mk[(i, k)];
            a[(DOF + i, DOF + k)] = mc[(i, k)];
        }
    }
    if !a.iter().all(|v| v.is_finite()) {
        return None;
    }
    let eigenvalues = Schur::try_new(a, f64::EPSILON, MAX_EIGEN_ITERATIONS)?.complex_eigenvalues();
    let mut modes: Vec<(f64, f64, f64)> = eigenvalues.iter().filter(|l| l.im > 0.0).map(|l| (l.norm(), -l.re / l.norm(), l.im)).collect();
    let mut real: Vec<f64> = eigenvalues.iter().filter(|l| l.im == 0.0).map(|l| l.re).collect();
    real.sort_by(|p, q| q.total_cmp(p));
    for pair in real.chunks(2) {
        if let [l1, l2] = *pair {
            let omega_n = (l1 * l2).sqrt();
            modes.push((omega_n, -(l1 + l2) / (2.0 * omega_n), 0.0));
        }
    }
    modes.sort_by(|p, q| p.0.total_cmp(&q.0));
    Some(modes)
}
