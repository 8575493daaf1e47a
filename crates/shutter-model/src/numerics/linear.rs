//! Jacobians and the linear systems (c·I − J) x = b that an implicit method solves at every stage.
//!
//! Two forms: a dense one for any system, and one for mechanical systems in first-order form,
//! y = [x, v, z] with x' = v and z' depending on z (and t) only, whose solve reduces to the M×M
//! system (c²·I − c·A_v − A_x) x_x = … (a Schur complement). For the shutter (M = 5, one angle) that
//! is a 5×5 LU instead of an 11×11 one: the implicit step's linear algebra is then cheaper than its
//! right-hand-side evaluations.

use nalgebra::{Const, DimMin, SMatrix, SVector, LU};

/// ∂f/∂y of a system of N first-order equations, in a form that can factor c·I − J and solve with it.
pub trait Jacobian<const N: usize>: Clone + std::fmt::Debug {
    /// The factors of c·I − J for one c.
    type Factors: Clone + std::fmt::Debug;

    /// An all-zero Jacobian.
    fn zero() -> Self;

    /// The factors of c·I − J, or `None` when that matrix is singular (to working precision).
    fn factor(&self, c: f64) -> Option<Self::Factors>;

    /// Overwrites `b` with x such that (c·I − J) x = b.
    fn solve(factors: &Self::Factors, b: &mut [f64; N]);

    /// Entry ∂f_i/∂y_j (tests and diagnostics; not used while stepping).
    fn entry(&self, i: usize, j: usize) -> f64;
}

/// A full N×N Jacobian; `matrix[(i, j)]` is ∂f_i/∂y_j.
#[derive(Debug, Clone)]
pub struct DenseJacobian<const N: usize> {
    pub matrix: SMatrix<f64, N, N>,
}

impl<const N: usize> Jacobian<N> for DenseJacobian<N>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    type Factors = LU<f64, Const<N>, Const<N>>;

    fn zero() -> Self {
        Self { matrix: SMatrix::zeros() }
    }

    fn factor(&self, c: f64) -> Option<Self::Factors> {
        let shifted = SMatrix::<f64, N, N>::from_diagonal_element(c) - self.matrix;
        let lu = shifted.lu();
        lu.is_invertible().then_some(lu)
    }

    fn solve(factors: &Self::Factors, b: &mut [f64; N]) {
        let mut x = SVector::<f64, N>::from(*b);
        // Cannot fail: only invertible factors are handed out by `factor`.
        factors.solve_mut(&mut x);
        *b = x.into();
    }

    fn entry(&self, i: usize, j: usize) -> f64 {
        self.matrix[(i, j)]
    }
}

/// The Jacobian of y = [x (M), v (M), z (Z)] with x' = v, v' = a(t, x, v, z), z' = g(t, z):
///
/// ```text
///     ┌ 0    I    0   ┐
/// J = │ A_x  A_v  A_z │
///     └ 0    0    G_z ┘
/// ```
/// N must be 2M + Z.
#[derive(Debug, Clone)]
pub struct SecondOrderJacobian<const M: usize, const Z: usize> {
    /// ∂a/∂x.
    pub a_x: SMatrix<f64, M, M>,
    /// ∂a/∂v.
    pub a_v: SMatrix<f64, M, M>,
    /// ∂a/∂z.
    pub a_z: SMatrix<f64, M, Z>,
    /// ∂g/∂z.
    pub g_z: SMatrix<f64, Z, Z>,
}

/// Factors of c·I − J for a [`SecondOrderJacobian`]: the inverses of the two small blocks. With six
/// solves per factorisation, a 5×5 matrix–vector product per solve (14 ns for the whole solve in
/// `benches/solvers.rs`) is much cheaper than LU's permuted triangular solves (the profile of a
/// stroke put 16 % of the run in them); the inverse costs 133 ns against LU's 88 ns, once per step.
#[derive(Debug, Clone)]
pub struct SecondOrderFactors<const M: usize, const Z: usize> {
    c: f64,
    /// (c²·I − c·A_v − A_x)⁻¹.
    reduced_inverse: SMatrix<f64, M, M>,
    /// (c·I − G_z)⁻¹.
    angle_inverse: SMatrix<f64, Z, Z>,
    /// c·I − A_v.
    shifted_a_v: SMatrix<f64, M, M>,
    a_z: SMatrix<f64, M, Z>,
}

impl<const M: usize, const Z: usize, const N: usize> Jacobian<N> for SecondOrderJacobian<M, Z> {
    type Factors = SecondOrderFactors<M, Z>;

    fn zero() -> Self {
        const { assert!(2 * M + Z == N, "a second-order Jacobian needs N = 2M + Z") };
        Self { a_x: SMatrix::zeros(), a_v: SMatrix::zeros(), a_z: SMatrix::zeros(), g_z: SMatrix::zeros() }
    }

    fn factor(&self, c: f64) -> Option<Self::Factors> {
        let shifted_a_v = SMatrix::<f64, M, M>::from_diagonal_element(c) - self.a_v;
        let reduced_inverse = (shifted_a_v * c - self.a_x).try_inverse()?;
        let angle_inverse = (SMatrix::<f64, Z, Z>::from_diagonal_element(c) - self.g_z).try_inverse()?;
        let finite = reduced_inverse.iter().chain(angle_inverse.iter()).all(|v| v.is_finite());
        finite.then_some(SecondOrderFactors { c, reduced_inverse, angle_inverse, shifted_a_v, a_z: self.a_z })
    }

    fn solve(f: &Self::Factors, b: &mut [f64; N]) {
        let b_x = SVector::<f64, M>::from_fn(|i, _| b[i]);
        let b_v = SVector::<f64, M>::from_fn(|i, _| b[M + i]);
        let x_z = f.angle_inverse * SVector::<f64, Z>::from_fn(|i, _| b[2 * M + i]);
        // (c²I − c A_v − A_x) x_x = b_v + (cI − A_v) b_x + A_z x_z, then x_v = c x_x − b_x.
        let x_x = f.reduced_inverse * (b_v + f.shifted_a_v * b_x + f.a_z * x_z);
        for i in 0..M {
            b[i] = x_x[i];
            b[M + i] = f.c * x_x[i] - b_x[i];
        }
        for i in 0..Z {
            b[2 * M + i] = x_z[i];
        }
    }

    fn entry(&self, i: usize, j: usize) -> f64 {
        if i < M {
            return if j == M + i { 1.0 } else { 0.0 };
        }
        if i < 2 * M {
            let row = i - M;
            return if j < M {
                self.a_x[(row, j)]
            } else if j < 2 * M {
                self.a_v[(row, j - M)]
            } else {
                self.a_z[(row, j - 2 * M)]
            };
        }
        if j >= 2 * M {
            self.g_z[(i - 2 * M, j - 2 * M)]
        } else {
            0.0
        }
    }
}
