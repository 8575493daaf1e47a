//! Equations of motion (docs/model.md §3, §6, §7): M(α) q̈ + G(ω) q̇ = Q_b + Q_m + Q_ext, with the state
//! [q, q̇, α] and the plate outputs.

use crate::numerics::linear::SecondOrderJacobian;
use crate::numerics::rosenbrock::StiffSystem;
use crate::numerics::solver::{OdeSystem, Quadrature};
use crate::rotor::bearing::{BallSet, BallSetLoad, DOF};
use crate::rotor::drive::{Ripple, Segment};
use crate::rotor::excitation::{Excitation, Kinematics};
use crate::rotor::outputs::{Outputs, PLATE_CHANNELS};
use crate::rotor::parameters::{ParameterError, Parameters, RotorComposition};
use nalgebra::{Matrix5, Vector5};

/// State length: q (5), q̇ (5), α.
pub const STATE_LEN: usize = 11;
/// [x, y, z, θy, θz, ẋ, ẏ, ż, θ̇y, θ̇z, α].
pub type State = [f64; STATE_LEN];
/// Index of the shaft angle in the state.
pub const ANGLE: usize = 10;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    #[error("the shaft has no support in {direction}: {why}")]
    Unsupported { direction: &'static str, why: String },
    #[error("no static equilibrium under gravity ({gravity_n:?} N): {why}")]
    NoEquilibrium { gravity_n: [f64; 3], why: String },
    #[error("no modal analysis: {why}")]
    Modal { why: String },
}

/// The shutter's rotor-bearing model, evaluated on one nominal-speed segment at a time.
#[derive(Debug, Clone)]
pub struct ShutterModel {
    balls: BallSet,
    excitation: Excitation,
    /// m, S, I₁, I₂, I_p composed from the shaft part and the blade (docs/model.md §3).
    rotor: RotorComposition,
    /// 1/m and the reciprocal tilt inertias about the centre of mass: the parts of M(α)⁻¹ that do
    /// not turn with α, taken once rather than at every evaluation.
    mass_inverse: MassInverse,
    mount_stiffness: [f64; DOF],
    mount_damping: [f64; DOF],
    cage_ratio: f64,
    ripple: Ripple,
    segment: Segment,
    plate_offset_m: [f64; 3],
    /// Displacement beyond which the shaft has left its bearings: the integration has diverged.
    divergence_limit_m: f64,
    /// Largest lever from O to a ball, converting tilt into displacement at the balls.
    ball_lever_m: f64,
}

/// Everything computed in one evaluation of the right-hand side.
#[derive(Debug, Clone, Copy)]
pub struct Evaluation {
    pub acceleration: [f64; DOF],
    pub bearing: BallSetLoad,
    /// Q_b + Q_m: what the supports exert on the shaft.
    pub support_force: [f64; DOF],
    pub omega_rad_s: f64,
    pub omega_dot_rad_s2: f64,
}

impl ShutterModel {
    pub fn new(p: &Parameters) -> Result<Self, ModelError> {
        p.validate()?;
        let balls = BallSet::new(&p.bearing);
        let derived = balls.properties().clone();
        let m = &p.mount;
        let mount_stiffness = [m.axial_stiffness, m.radial_stiffness, m.radial_stiffness, m.tilt_stiffness, m.tilt_stiffness];
        let tilt = derived.pair_tilt_stiffness_n_m_per_rad + m.tilt_stiffness;
        if tilt <= 1e-12 * derived.pair_radial_stiffness_n_per_m * p.bearing.pitch_diameter.powi(2) {
            return Err(ModelError::Unsupported {
                direction: "tilt",
                why: format!(
                    "with bearing.arrangement = {:?} the contact lines meet on the axis (λ = {:.3e} m) and \
                     mount.tilt_stiffness = 0; change bearing.span, bearing.contact_angle or the arrangement",
                    p.bearing.arrangement, derived.stations[0].tilt_lever_m
                ),
            });
        }
        let rotor = p.rotor();
        let stations = derived.stations;
        let excitation = Excitation::new(p, derived.cage_ratio, [stations[0].axial_position_m, stations[1].axial_position_m]);
        Ok(Self {
            balls,
            excitation,
            rotor,
            mass_inverse: MassInverse::new(&rotor),
            mount_stiffness,
            mount_damping: [m.axial_damping, m.radial_damping, m.radial_damping, m.tilt_damping, m.tilt_damping],
            cage_ratio: derived.cage_ratio,
            ripple: Ripple::from_parameters(&p.drive),
            segment: Segment::constant(0.0, 0.0),
            plate_offset_m: [p.plate.offset_x, p.plate.offset_y, p.plate.offset_z],
            divergence_limit_m: 0.1 * p.bearing.ball_diameter,
            ball_lever_m: p.bearing.span / 2.0 + p.bearing.pitch_diameter / 2.0,
        })
    }

    pub fn balls(&self) -> &BallSet {
        &self.balls
    }

    pub fn cage_ratio(&self) -> f64 {
        self.cage_ratio
    }

    /// Selects the nominal-speed line the next integration interval runs on.
    pub fn set_segment(&mut self, segment: Segment) {
        self.segment = segment;
    }

    pub fn segment(&self) -> Segment {
        self.segment
    }

    /// Shaft speed and acceleration at (t, α).
    #[inline]
    pub fn speed(&self, t: f64, angle: f64) -> (f64, f64) {
        self.ripple.apply(self.segment.nominal(t), angle)
    }

    /// The composed rotor: m, S, I₁, I₂, I_p about O.
    pub fn rotor(&self) -> &RotorComposition {
        &self.rotor
    }

    /// Mass matrix M(α) = [[m I₃, C(α)], [C(α)ᵀ, J(α)]] (docs/model.md §3), C(α) = [[S_z, −S_y],
    /// [0, S_x], [−S_x, 0]] the translation–tilt coupling by the first moment S(α), J(α) =
    /// R(α) diag(I₁, I₂) R(α)ᵀ.
    pub fn mass_matrix(&self, angle: f64) -> Matrix5<f64> {
        let (s, c) = angle.sin_cos();
        let [jyy, jyz, jzz] = tilt_inertia(&self.rotor, c, s);
        let [sx, sy, sz] = self.rotor.first_moment(angle);
        let mut m = Matrix5::zeros();
        for i in 0..3 {
            m[(i, i)] = self.rotor.mass_kg;
        }
        let coupling = [[sz, -sy], [0.0, sx], [-sx, 0.0]];
        for (i, row) in coupling.iter().enumerate() {
            for (j, value) in row.iter().enumerate() {
                m[(i, 3 + j)] = *value;
                m[(3 + j, i)] = *value;
            }
        }
        m[(3, 3)] = jyy;
        m[(3, 4)] = jyz;
        m[(4, 3)] = jyz;
        m[(4, 4)] = jzz;
        m
    }

    /// Gyroscopic matrix G(ω) on (θ̇y, θ̇z), embedded in 5×5.
    pub fn gyroscopic_matrix(&self, omega: f64) -> Matrix5<f64> {
        let mut g = Matrix5::zeros();
        g[(3, 4)] = self.rotor.inertia_polar * omega;
        g[(4, 3)] = -self.rotor.inertia_polar * omega;
        g
    }

    /// Linearised stiffness and damping at the preload state, bearings and mounts (docs/model.md §8).
    pub fn linear_stiffness_damping(&self, cage_angle: f64) -> (Matrix5<f64>, Matrix5<f64>) {
        let mut k = self.balls.linear_stiffness(cage_angle);
        let mut c = self.balls.linear_damping(cage_angle);
        for i in 0..DOF {
            k[(i, i)] += self.mount_stiffness[i];
            c[(i, i)] += self.mount_damping[i];
        }
        (k, c)
    }

    /// The right-hand side and the loads behind it; contact figures only when `WITH_CONTACT_FIGURES` (outputs).
    #[inline(always)]
    fn evaluate_with<const WITH_CONTACT_FIGURES: bool>(&self, t: f64, y: &State) -> Evaluation {
        let q: &[f64; DOF] = y[0..5].try_into().expect("state has 5 displacements");
        let qd: &[f64; DOF] = y[5..10].try_into().expect("state has 5 velocities");
        let angle = y[ANGLE];
        let (omega, omega_dot) = self.speed(t, angle);
        let (sin_a, cos_a) = angle.sin_cos();
        let (cage_sin, cage_cos) = (self.cage_ratio * angle).sin_cos();
        let bearing = if WITH_CONTACT_FIGURES {
            self.balls.load(q, qd, cage_cos, cage_sin)
        } else {
            BallSetLoad { force: self.balls.force(q, qd, cage_cos, cage_sin), min_deflection_m: f64::NAN, max_ball_load_n: f64::NAN }
        };
        let external = self.excitation.generalized_force(&Kinematics {
            shaft_cos: cos_a,
            shaft_sin: sin_a,
            cage_cos,
            cage_sin,
            omega_rad_s: omega,
            omega_dot_rad_s2: omega_dot,
        });
        let mut support = bearing.force;
        for i in 0..DOF {
            support[i] -= self.mount_stiffness[i] * q[i] + self.mount_damping[i] * qd[i];
        }
        // M(α) q̈ = Q − G θ̇, solved by block elimination (no matrix inverse in the hot loop).
        let gyro = self.rotor.inertia_polar * omega;
        let mut total: [f64; DOF] = std::array::from_fn(|i| support[i] + external[i]);
        total[3] -= gyro * qd[4];
        total[4] += gyro * qd[3];
        let acceleration = MassSolver::new(&self.rotor, &self.mass_inverse, cos_a, sin_a).solve(total);
        Evaluation { acceleration, bearing, support_force: support, omega_rad_s: omega, omega_dot_rad_s2: omega_dot }
    }

    /// Everything computed in one evaluation, with the contact figures.
    pub fn evaluate(&self, t: f64, y: &State) -> Evaluation {
        self.evaluate_with::<true>(t, y)
    }

    /// The plate loads of docs/model.md §7 behind an evaluation: (Fx, Fy, Fz) [N] and (Mx, My, Mz)
    /// [N·m] at the plate reference point.
    #[inline(always)]
    fn plate_loads(&self, e: &Evaluation) -> ([f64; 3], [f64; 3]) {
        let f = [-e.support_force[0], -e.support_force[1], -e.support_force[2]];
        let m_o = [-self.rotor.inertia_polar * e.omega_dot_rad_s2, -e.support_force[3], -e.support_force[4]];
        let p = self.plate_offset_m;
        // M_P = M_O − p × F.
        let moment = [m_o[0] - (p[1] * f[2] - p[2] * f[1]), m_o[1] - (p[2] * f[0] - p[0] * f[2]), m_o[2] - (p[0] * f[1] - p[1] * f[0])];
        (f, moment)
    }

    /// The plate outputs of docs/model.md §7 at (t, y).
    pub fn outputs(&self, t: f64, y: &State) -> Outputs {
        let e = self.evaluate(t, y);
        let (force_n, moment_n_m) = self.plate_loads(&e);
        Outputs {
            force_n,
            moment_n_m,
            displacement: [y[0], y[1], y[2], y[3], y[4]],
            angle_rad: y[ANGLE],
            speed_rad_s: e.omega_rad_s,
            min_deflection_m: e.bearing.min_deflection_m,
            max_ball_load_n: e.bearing.max_ball_load_n,
        }
    }

    /// Kinetic energy of the vibration plus Hertz and mount potentials [J] (docs/model.md §11.5).
    pub fn energy(&self, y: &State) -> f64 {
        let q: [f64; DOF] = y[0..5].try_into().expect("5 displacements");
        let qd = Vector5::from_column_slice(&y[5..10]);
        let kinetic = 0.5 * (qd.transpose() * self.mass_matrix(y[ANGLE]) * qd)[(0, 0)];
        let mount: f64 = (0..DOF).map(|i| 0.5 * self.mount_stiffness[i] * q[i] * q[i]).sum();
        kinetic + mount + self.balls.potential_energy(&q, self.cage_ratio * y[ANGLE])
    }

    /// Natural scale of each state component, for the adaptive solver's absolute tolerances: the
    /// preload deflection at the balls for displacements, that times the DOF's natural angular
    /// frequency for velocities, one radian for the angle.
    pub fn state_scales(&self) -> State {
        let delta0 = self.balls.properties().preload_deflection_m;
        let lever = self.balls.properties().stations[0].tilt_lever_m.abs().max(1e-6);
        let (k, _) = self.linear_stiffness_damping(0.0);
        let tilt = self.rotor.inertia_radial.min(self.rotor.inertia_normal);
        let m = self.rotor.mass_kg;
        let inertia = [m, m, m, tilt, tilt];
        let mut scales = [1.0; STATE_LEN];
        for i in 0..DOF {
            let position = if i < 3 { delta0 } else { delta0 / lever };
            scales[i] = position;
            scales[i + 5] = position * (k[(i, i)] / inertia[i]).sqrt();
        }
        scales
    }

    /// Start state: q = q̇ = 0 at α₀, or with gravity the static equilibrium at rest (docs/model.md §6).
    pub fn initial_state(&self, initial_angle: f64) -> Result<State, ModelError> {
        let mut y = [0.0; STATE_LEN];
        y[ANGLE] = initial_angle;
        let gravity = self.excitation.gravity_force_n();
        if gravity.iter().all(|g| *g == 0.0) {
            return Ok(y);
        }
        let cage_angle = self.cage_ratio * initial_angle;
        let (cage_sin, cage_cos) = cage_angle.sin_cos();
        // m g on the translations and S(α₀) × g about O on the tilts: the shaft settles tilted.
        let (sin_a, cos_a) = initial_angle.sin_cos();
        let load = Vector5::from(self.excitation.gravity(cos_a, sin_a));
        let zero = [0.0; DOF];
        let mut q = [0.0; DOF];
        let residual = |q: &[f64; DOF]| {
            let b = self.balls.load(q, &zero, cage_cos, cage_sin).force;
            Vector5::from_fn(|i, _| b[i] - self.mount_stiffness[i] * q[i]) + load
        };
        // Converged at 1e-11 of the load, or at the round-off of the ball loads that cancel in the
        // residual (every ball at Q₀), whichever is larger: in micro-gravity the load is far below
        // that round-off, and no iteration could get under 1e-11 of it.
        let round_off = 1e-13 * self.balls.balls() as f64 * self.balls.properties().ball_preload_n;
        let tolerance = (1e-11 * load.norm()).max(round_off);
        for _ in 0..200 {
            let r = residual(&q);
            if r.norm() <= tolerance {
                y[..DOF].copy_from_slice(&q);
                return Ok(y);
            }
            let mut k = self.balls.tangent_stiffness(&q, cage_angle);
            for i in 0..DOF {
                k[(i, i)] += self.mount_stiffness[i];
            }
            let step = k.lu().solve(&r).ok_or_else(|| ModelError::NoEquilibrium {
                gravity_n: gravity,
                why: "the supports carry no load in some direction".into(),
            })?;
            // Damped Newton: halve the step until the residual falls (contact loss makes K jump).
            let along = |t: f64| -> [f64; DOF] { std::array::from_fn(|i| q[i] + t * step[i]) };
            let t = damped_step_length(|t| residual(&along(t)).norm(), r.norm());
            q = along(t);
            if q.iter().take(3).any(|v| v.abs() > self.divergence_limit_m) {
                return Err(ModelError::NoEquilibrium {
                    gravity_n: gravity,
                    why: "the bearings cannot carry the load (the shaft would leave its races)".into(),
                });
            }
        }
        Err(ModelError::NoEquilibrium { gravity_n: gravity, why: "Newton iteration did not converge".into() })
    }
}

/// The length of a damped Newton step: halved from 1 until the residual norm falls below `current`,
/// or taken anyway once below 1e-6. At a contact-loss kink no length along the direction may lower
/// the residual; the iteration then goes on from there instead of halving forever.
fn damped_step_length(residual_norm_at: impl Fn(f64) -> f64, current: f64) -> f64 {
    let mut t = 1.0;
    while !(residual_norm_at(t) < current || t < 1e-6) {
        t *= 0.5;
    }
    t
}

impl OdeSystem<STATE_LEN> for ShutterModel {
    #[inline]
    fn derivative(&self, t: f64, y: &State, dydt: &mut State) {
        let e = self.evaluate_with::<false>(t, y);
        dydt[..5].copy_from_slice(&y[5..10]);
        dydt[5..10].copy_from_slice(&e.acceleration);
        dydt[ANGLE] = e.omega_rad_s;
    }

    fn admissible(&self, y: &State) -> Result<(), String> {
        let translation = y[0].abs().max(y[1].abs()).max(y[2].abs());
        let tilt = y[3].abs().max(y[4].abs()) * self.ball_lever_m;
        if translation.max(tilt) > self.divergence_limit_m {
            return Err(format!(
                "the shaft moved {:.3e} m at the bearings, more than {:.3e} m (a tenth of the ball \
                 diameter): it has left its races",
                translation.max(tilt),
                self.divergence_limit_m
            ));
        }
        Ok(())
    }
}

/// The plate loads as the solution's quadratures: their integral over a step is the impulse the
/// plate takes, (Fx, Fy, Fz, Mx, My, Mz) in the order of the output channels.
impl Quadrature<STATE_LEN, PLATE_CHANNELS> for ShutterModel {
    #[inline]
    fn derivative_and_integrand(&self, t: f64, y: &State, dydt: &mut State, loads: &mut [f64; PLATE_CHANNELS]) {
        let e = self.evaluate_with::<false>(t, y);
        dydt[..5].copy_from_slice(&y[5..10]);
        dydt[5..10].copy_from_slice(&e.acceleration);
        dydt[ANGLE] = e.omega_rad_s;
        let (f, m) = self.plate_loads(&e);
        loads[..3].copy_from_slice(&f);
        loads[3..].copy_from_slice(&m);
    }
}

/// The linearisation of docs/model.md §3 for the implicit solver. With Q = Q_b + Q_m + Q_ext the
/// generalised force on the shaft, the accelerations are Q/m for the translations and
/// J(α)⁻¹ (Q_tilt − G(ω) θ̇) for the tilts, so each column of ∂a/∂(q, q̇, α) is the same map applied
/// to a column of ∂Q, plus the gyroscopic term's own derivatives (by θ̇ and, through ω, by α and t)
/// and, in the α column, the turning inertia's dJ⁻¹/dα.
impl StiffSystem<STATE_LEN> for ShutterModel {
    type Jacobian = SecondOrderJacobian<DOF, 1>;

    fn linearize(&self, t: f64, y: &State, dydt: &mut State, dfdt: &mut State, jacobian: &mut Self::Jacobian) {
        let q: &[f64; DOF] = y[0..5].try_into().expect("state has 5 displacements");
        let qd: &[f64; DOF] = y[5..10].try_into().expect("state has 5 velocities");
        let angle = y[ANGLE];
        let speed = self.ripple.linearize(self.segment.nominal(t), angle);
        let (omega, omega_dot) = (speed.omega_rad_s, speed.omega_dot_rad_s2);
        let (sin_a, cos_a) = angle.sin_cos();
        let (cage_sin, cage_cos) = (self.cage_ratio * angle).sin_cos();
        let bearing = self.balls.linearize(q, qd, cage_cos, cage_sin);
        let excitation = self.excitation.linearize(&Kinematics {
            shaft_cos: cos_a,
            shaft_sin: sin_a,
            cage_cos,
            cage_sin,
            omega_rad_s: omega,
            omega_dot_rad_s2: omega_dot,
        });
        // Accelerations from a generalised force (its tilt part already net of the gyroscopic
        // term), M(α)⁻¹ factored once: this map is applied to twelve columns.
        let solver = MassSolver::new(&self.rotor, &self.mass_inverse, cos_a, sin_a);
        let gyro = self.rotor.inertia_polar * omega;
        let mut total = [0.0; DOF];
        for i in 0..DOF {
            // In the order `derivative` adds them, so that f is bit-identical.
            total[i] = (bearing.force[i] - (self.mount_stiffness[i] * q[i] + self.mount_damping[i] * qd[i])) + excitation.force[i];
        }
        total[3] -= gyro * qd[4];
        total[4] += gyro * qd[3];
        // f itself exactly as `derivative` computes it.
        let acceleration = solver.solve(total);
        dydt[..5].copy_from_slice(qd);
        dydt[5..10].copy_from_slice(&acceleration);
        dydt[ANGLE] = omega;

        for j in 0..DOF {
            let mut by_q: [f64; DOF] = std::array::from_fn(|i| bearing.d_force_d_q[(i, j)]);
            by_q[j] -= self.mount_stiffness[j];
            let mut by_qd: [f64; DOF] = std::array::from_fn(|i| bearing.d_force_d_qd[(i, j)]);
            by_qd[j] -= self.mount_damping[j];
            match j {
                3 => by_qd[4] += gyro,
                4 => by_qd[3] -= gyro,
                _ => {}
            }
            let (a_q, a_qd) = (solver.solve(by_q), solver.solve(by_qd));
            for i in 0..DOF {
                jacobian.a_x[(i, j)] = a_q[i];
                jacobian.a_v[(i, j)] = a_qd[i];
            }
        }
        // By α: the cage angle turns with κ_c α, the excitation with α and through ω and ω̇, the
        // gyroscopic moment through ω; and M itself turns: d(M⁻¹)/dα Q = −M⁻¹ (dM/dα) a.
        let polar_rate = self.rotor.inertia_polar * speed.d_omega_d_angle;
        let mut by_angle: [f64; DOF] = std::array::from_fn(|i| {
            self.cage_ratio * bearing.d_force_d_cage_angle[i]
                + excitation.d_angle[i]
                + excitation.d_omega[i] * speed.d_omega_d_angle
                + excitation.d_omega_dot[i] * speed.d_omega_dot_d_angle
        });
        by_angle[3] -= polar_rate * qd[4];
        by_angle[4] += polar_rate * qd[3];
        let (sin_2a, cos_2a) = (2.0 * angle).sin_cos();
        let turning = solver.turning_times(&self.rotor, sin_2a, cos_2a, &acceleration);
        for i in 0..DOF {
            by_angle[i] -= turning[i];
        }
        let a_angle = solver.solve(by_angle);
        for (i, a) in a_angle.iter().enumerate() {
            jacobian.a_z[(i, 0)] = *a;
        }
        jacobian.g_z[(0, 0)] = speed.d_omega_d_angle;

        // By t: only through the nominal speed line.
        let polar_rate = self.rotor.inertia_polar * speed.d_omega_d_time;
        let mut by_time: [f64; DOF] =
            std::array::from_fn(|i| excitation.d_omega[i] * speed.d_omega_d_time + excitation.d_omega_dot[i] * speed.d_omega_dot_d_time);
        by_time[3] -= polar_rate * qd[4];
        by_time[4] += polar_rate * qd[3];
        dfdt[..5].fill(0.0);
        dfdt[5..10].copy_from_slice(&solver.solve(by_time));
        dfdt[ANGLE] = speed.d_omega_d_time;
    }
}

#[cfg(test)]
mod tests {
    use super::damped_step_length;

    #[test]
    fn a_damped_step_halves_until_the_residual_falls_and_never_forever() {
        // The residual falls for steps shorter than 0.1: the first halving below it is taken.
        assert_eq!(damped_step_length(|t| 0.9 + t, 1.0), 0.0625);
        // A full step that lowers it is taken whole.
        assert_eq!(damped_step_length(|t| 1.0 - 0.5 * t, 1.0), 1.0);
        // No length lowers it: the first power of two below 1e-6 is taken, not halved to 0.
        assert_eq!(damped_step_length(|_| 2.0, 1.0), 0.5f64.powi(20));
    }
}

/// Tilt inertia J(α) = R(α) diag(I₁, I₂) R(α)ᵀ as [[j_yy, j_yz], [j_yz, j_zz]].
#[inline(always)]
fn tilt_inertia(rotor: &RotorComposition, cos_a: f64, sin_a: f64) -> [f64; 3] {
    let (i1, i2) = (rotor.inertia_radial, rotor.inertia_normal);
    [i1 * cos_a * cos_a + i2 * sin_a * sin_a, (i1 - i2) * cos_a * sin_a, i1 * sin_a * sin_a + i2 * cos_a * cos_a]
}

/// The parts of M(α)⁻¹ that do not depend on α: 1/m, and the reciprocals of the tilt inertias about
/// the centre of mass, the principal values of the Schur complement J − CᵀC/m along e(α), t(α).
#[derive(Debug, Clone, Copy)]
struct MassInverse {
    per_mass: f64,
    per_tilt_about_center: [f64; 2],
}

impl MassInverse {
    fn new(rotor: &RotorComposition) -> Self {
        let [a1, a2] = rotor.tilt_inertia_about_center();
        Self { per_mass: 1.0 / rotor.mass_kg, per_tilt_about_center: [1.0 / a1, 1.0 / a2] }
    }
}

/// M(α)⁻¹ by block elimination (docs/model.md §6): with M = [[m I₃, C], [Cᵀ, J]], the tilt
/// accelerations solve the 2×2 Schur complement (J − CᵀC/m) θ̈ = Q_tilt − Cᵀ Q_trans/m, then
/// q̈_trans = (Q_trans − C θ̈)/m. The Schur complement is the tilt inertia about the centre of
/// mass, R(α) diag(a₁, a₂) R(α)ᵀ, positive definite for any admissible parts: its inverse is
/// R(α) diag(1/a₁, 1/a₂) R(α)ᵀ. No allocation, no division, no general inverse.
#[derive(Debug, Clone, Copy)]
struct MassSolver {
    per_mass: f64,
    sx: f64,
    sy: f64,
    sz: f64,
    /// (J − CᵀC/m)⁻¹ as [yy, yz, zz].
    schur_inverse: [f64; 3],
}

impl MassSolver {
    #[inline(always)]
    fn new(rotor: &RotorComposition, inverse: &MassInverse, cos_a: f64, sin_a: f64) -> Self {
        let (sx, sy, sz) = (rotor.first_moment_x_kg_m, rotor.first_moment_radial_kg_m * cos_a, rotor.first_moment_radial_kg_m * sin_a);
        let [p1, p2] = inverse.per_tilt_about_center;
        let schur_inverse = [p1 * cos_a * cos_a + p2 * sin_a * sin_a, (p1 - p2) * cos_a * sin_a, p1 * sin_a * sin_a + p2 * cos_a * cos_a];
        Self { per_mass: inverse.per_mass, sx, sy, sz, schur_inverse }
    }

    /// q̈ = M(α)⁻¹ f.
    #[inline(always)]
    fn solve(&self, f: [f64; DOF]) -> [f64; DOF] {
        let Self { per_mass, sx, sy, sz, schur_inverse: [iyy, iyz, izz] } = *self;
        // Q_tilt − Cᵀ Q_trans / m, Cᵀ = [[S_z, 0, −S_x], [−S_y, S_x, 0]].
        let ty = f[3] - (sz * f[0] - sx * f[2]) * per_mass;
        let tz = f[4] - (sx * f[1] - sy * f[0]) * per_mass;
        let (ay, az) = (iyy * ty + iyz * tz, iyz * ty + izz * tz);
        // (Q_trans − C θ̈)/m, C θ̈ = (S_z θ̈y − S_y θ̈z, S_x θ̈z, −S_x θ̈y).
        [(f[0] - (sz * ay - sy * az)) * per_mass, (f[1] - sx * az) * per_mass, (f[2] + sx * ay) * per_mass, ay, az]
    }

    /// dM/dα times an acceleration a: the first moment's radial part and J turn with the shaft,
    /// dC/dα = [[S_y, S_z], [0, 0], [0, 0]] and dJ/dα = (I₂ − I₁) [[sin 2α, −cos 2α], [−cos 2α, −sin 2α]].
    #[inline(always)]
    fn turning_times(&self, rotor: &RotorComposition, sin_2a: f64, cos_2a: f64, a: &[f64; DOF]) -> [f64; DOF] {
        let (sy, sz) = (self.sy, self.sz);
        let k = rotor.inertia_normal - rotor.inertia_radial;
        [sy * a[3] + sz * a[4], 0.0, 0.0, sy * a[0] + k * (sin_2a * a[3] - cos_2a * a[4]), sz * a[0] + k * (-cos_2a * a[3] - sin_2a * a[4])]
    }
}
