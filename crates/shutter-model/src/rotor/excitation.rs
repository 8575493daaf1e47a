//! External loads on the shaft (docs/model.md §4): blade static and dynamic imbalance with the tangential
//! term, bearing cage imbalance, and gravity.

use crate::rotor::bearing::DOF;
use crate::rotor::parameters::Parameters;

/// Forces and moments about O acting on the shaft from everything but the bearings and mounts.
#[derive(Debug, Clone)]
pub struct Excitation {
    /// Blade imbalance m_p r [kg·m].
    blade_imbalance_kg_m: f64,
    /// Blade axial offset d [m].
    blade_axial_offset_m: f64,
    /// Cage imbalance U_b per bearing [kg·m].
    cage_imbalance_kg_m: f64,
    /// Sum of the bearing stations Σ a_n: the net lever of the two equal cage forces [m].
    cage_lever_sum_m: f64,
    cage_ratio: f64,
    /// m g [N].
    gravity_force_n: [f64; 3],
    /// g [m/s²].
    gravity_m_s2: [f64; 3],
    /// S_x = m_s x_s + m_p d, the rotor's axial first moment about O [kg m].
    first_moment_x_kg_m: f64,
}

/// Shaft angle, cage angle and speeds at one instant, as the excitation needs them.
#[derive(Debug, Clone, Copy)]
pub struct Kinematics {
    pub shaft_cos: f64,
    pub shaft_sin: f64,
    pub cage_cos: f64,
    pub cage_sin: f64,
    pub omega_rad_s: f64,
    pub omega_dot_rad_s2: f64,
}

/// Force of a rotating imbalance u = m·r at angle φ turning at Ω with Ω̇: u(Ω² e(φ) − Ω̇ t(φ)), (y, z).
#[inline]
fn imbalance_force(u: f64, cos: f64, sin: f64, speed: f64, accel: f64) -> (f64, f64) {
    let radial = u * speed * speed;
    let tangential = -u * accel;
    (radial * cos - tangential * sin, radial * sin + tangential * cos)
}

impl Excitation {
    pub fn new(p: &Parameters, cage_ratio: f64, station_positions_m: [f64; 2]) -> Self {
        let g = &p.environment;
        let rotor = p.rotor();
        let m = rotor.mass_kg;
        Self {
            blade_imbalance_kg_m: p.blade.mass * p.blade.radius,
            blade_axial_offset_m: p.blade.axial_offset,
            cage_imbalance_kg_m: p.bearing.cage_imbalance,
            cage_lever_sum_m: station_positions_m[0] + station_positions_m[1],
            cage_ratio,
            gravity_force_n: [m * g.gravity_x, m * g.gravity_y, m * g.gravity_z],
            gravity_m_s2: [g.gravity_x, g.gravity_y, g.gravity_z],
            first_moment_x_kg_m: rotor.first_moment_x_kg_m,
        }
    }

    pub fn gravity_force_n(&self) -> [f64; 3] {
        self.gravity_force_n
    }

    /// Gravity's generalised force at the shaft angle α (docs/model.md §4): m g on the
    /// translations, the tilt components of S(α) × g about O on the tilts, with the first moment
    /// S(α) = (S_x, m_p r cos α, m_p r sin α).
    #[inline]
    pub fn gravity(&self, shaft_cos: f64, shaft_sin: f64) -> [f64; DOF] {
        let [gx, gy, gz] = self.gravity_m_s2;
        let (sx, sy, sz) = (self.first_moment_x_kg_m, self.blade_imbalance_kg_m * shaft_cos, self.blade_imbalance_kg_m * shaft_sin);
        let f = self.gravity_force_n;
        [f[0], f[1], f[2], sz * gx - sx * gz, sx * gy - sy * gx]
    }

    /// Q_ext = [F_b + ΣF_c + F_g ; M_b + ΣM_c + M_g] in generalised coordinates.
    #[inline]
    pub fn generalized_force(&self, k: &Kinematics) -> [f64; DOF] {
        let (blade, cage) = self.imbalance_forces(k);
        self.assemble(blade, cage, self.gravity(k.shaft_cos, k.shaft_sin))
    }

    /// Q_ext and its derivatives by the shaft angle (at fixed speeds; the cage angle κ_c α with
    /// it), by ω and by ω̇.
    pub fn linearize(&self, k: &Kinematics) -> ExcitationLinearization {
        let (blade, cage) = self.imbalance_forces(k);
        let (ub, uc, kc) = (self.blade_imbalance_kg_m, self.cage_imbalance_kg_m, self.cage_ratio);
        // A force u(Ω² e(φ) − Ω̇ t(φ)) turns with φ: its φ-derivative is itself turned by 90°.
        let turned = |(y, z): (f64, f64), rate: f64| (-z * rate, y * rate);
        let no_gravity = [0.0; DOF];
        // S(α) × g turns with S's radial part: ∂/∂α of (S_z g_x, −S_y g_x) is (m_p r cos α, m_p r sin α) g_x.
        let gx = self.gravity_m_s2[0];
        let gravity_by_angle = [0.0, 0.0, 0.0, ub * k.shaft_cos * gx, ub * k.shaft_sin * gx];
        ExcitationLinearization {
            force: self.assemble(blade, cage, self.gravity(k.shaft_cos, k.shaft_sin)),
            d_angle: self.assemble(turned(blade, 1.0), turned(cage, kc), gravity_by_angle),
            d_omega: self.assemble(
                (2.0 * ub * k.omega_rad_s * k.shaft_cos, 2.0 * ub * k.omega_rad_s * k.shaft_sin),
                (2.0 * uc * kc * kc * k.omega_rad_s * k.cage_cos, 2.0 * uc * kc * kc * k.omega_rad_s * k.cage_sin),
                no_gravity,
            ),
            d_omega_dot: self.assemble((ub * k.shaft_sin, -ub * k.shaft_cos), (uc * kc * k.cage_sin, -uc * kc * k.cage_cos), no_gravity),
        }
    }

    /// The blade's and one cage's imbalance force (y, z).
    #[inline]
    fn imbalance_forces(&self, k: &Kinematics) -> ((f64, f64), (f64, f64)) {
        let blade = imbalance_force(self.blade_imbalance_kg_m, k.shaft_cos, k.shaft_sin, k.omega_rad_s, k.omega_dot_rad_s2);
        let cage = imbalance_force(
            self.cage_imbalance_kg_m,
            k.cage_cos,
            k.cage_sin,
            self.cage_ratio * k.omega_rad_s,
            self.cage_ratio * k.omega_dot_rad_s2,
        );
        (blade, cage)
    }

    /// Generalised force of the blade force at its axial offset, the two equal cage forces at the
    /// bearing stations, and gravity's generalised force.
    #[inline]
    fn assemble(&self, (fby, fbz): (f64, f64), (fcy, fcz): (f64, f64), gravity: [f64; DOF]) -> [f64; DOF] {
        let d = self.blade_axial_offset_m;
        let a = self.cage_lever_sum_m;
        [
            gravity[0],
            fby + 2.0 * fcy + gravity[1],
            fbz + 2.0 * fcz + gravity[2],
            -d * fbz - a * fcz + gravity[3],
            d * fby + a * fcy + gravity[4],
        ]
    }
}

/// Q_ext and its partial derivatives, from [`Excitation::linearize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExcitationLinearization {
    pub force: [f64; DOF],
    /// ∂Q_ext/∂α at fixed ω and ω̇.
    pub d_angle: [f64; DOF],
    /// ∂Q_ext/∂ω.
    pub d_omega: [f64; DOF],
    /// ∂Q_ext/∂ω̇.
    pub d_omega_dot: [f64; DOF],
}
