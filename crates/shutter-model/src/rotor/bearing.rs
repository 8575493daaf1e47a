//! The preloaded duplex pair of angular-contact ball bearings (docs/model.md §2): Hertz constants from the
//! race geometry, preload state, the rotating ball set with loss of contact, and its linearisation.

use crate::rotor::parameters::{Arrangement, BearingParameters, CageFormula};
use nalgebra::Matrix5;
use serde::Serialize;
use std::f64::consts::PI;

/// Number of generalised coordinates q = [x, y, z, θy, θz].
pub const DOF: usize = 5;

/// One elliptical contact between a ball and a race, in the Brewe–Hamrock approximations of its
/// ellipticity κ and elliptic integrals ℰ, ℱ (docs/model.md §2, eq. 11–12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EllipticalContact {
    /// Effective radius R = (1/Rx + 1/Ry)⁻¹ [m].
    pub radius_m: f64,
    /// Ellipticity κ = a/b.
    pub kappa: f64,
    /// Elliptic integral of the second kind ℰ.
    pub e_integral: f64,
    /// Elliptic integral of the first kind ℱ.
    pub f_integral: f64,
    /// E′ = E / (1 − ν²) [Pa].
    pub reduced_modulus_pa: f64,
}

impl EllipticalContact {
    pub fn new(rx_m: f64, ry_m: f64, reduced_modulus_pa: f64) -> Self {
        let ratio = ry_m / rx_m;
        Self {
            radius_m: 1.0 / (1.0 / rx_m + 1.0 / ry_m),
            kappa: 1.0339 * ratio.powf(0.636),
            e_integral: 1.0003 + 0.5968 / ratio,
            f_integral: 1.5277 + 0.6023 * ratio.ln(),
            reduced_modulus_pa,
        }
    }

    /// Hertz load–deflection constant, Q = K δ^1.5 [N/m^1.5].
    pub fn hertz_constant(&self) -> f64 {
        PI * self.kappa * self.reduced_modulus_pa * (2.0 * self.e_integral * self.radius_m / (9.0 * self.f_integral.powi(3))).sqrt()
    }

    /// Largest Hertz pressure p₀ = 3Q / (2π a b) under the load `load_n`, with the semi-axes
    /// a = (6κ²ℰQR/πE′)^⅓ and b = (6ℰQR/πκE′)^⅓ [Pa].
    pub fn peak_pressure_pa(&self, load_n: f64) -> f64 {
        let common = 6.0 * self.e_integral * load_n * self.radius_m / (PI * self.reduced_modulus_pa);
        let a = (self.kappa * self.kappa * common).cbrt();
        let b = (common / self.kappa).cbrt();
        3.0 * load_n / (2.0 * PI * a * b)
    }
}

/// Hertz load–deflection constant of one elliptical contact, Q = K δ^1.5 [N/m^1.5].
pub fn contact_hertz_constant(rx_m: f64, ry_m: f64, reduced_modulus_pa: f64) -> f64 {
    EllipticalContact::new(rx_m, ry_m, reduced_modulus_pa).hertz_constant()
}

/// Largest Hertz pressure of one elliptical contact under the load `load_n` [Pa].
pub fn contact_peak_pressure_pa(rx_m: f64, ry_m: f64, reduced_modulus_pa: f64, load_n: f64) -> f64 {
    EllipticalContact::new(rx_m, ry_m, reduced_modulus_pa).peak_pressure_pa(load_n)
}

/// A ball's contacts with its inner and outer race: rolling radii D_b(1 ∓ γ)/2, groove radii
/// f D_b / (2f − 1).
pub fn ball_contacts(b: &BearingParameters) -> [EllipticalContact; 2] {
    let gamma = b.gamma();
    let reduced_modulus = b.youngs_modulus / (1.0 - b.poisson_ratio.powi(2));
    let groove = |f: f64| f * b.ball_diameter / (2.0 * f - 1.0);
    [
        EllipticalContact::new(b.ball_diameter * (1.0 - gamma) / 2.0, groove(b.inner_conformity), reduced_modulus),
        EllipticalContact::new(b.ball_diameter * (1.0 + gamma) / 2.0, groove(b.outer_conformity), reduced_modulus),
    ]
}

/// The contact stress at which a ball bearing's static load rating is defined (ISO 76: 4200 MPa
/// for ball bearings other than self-aligning): above it the races take a permanent dent of about
/// 1e-4 of the ball diameter.
pub const STATIC_RATING_CONTACT_STRESS_PA: f64 = 4.2e9;

/// The ball load at which the more loaded of a ball's two contacts reaches the static rating's
/// stress [N]. p₀ grows as Q^⅓, so Q = (p_rated / p₀(1 N))³ N.
pub fn static_ball_load_limit_n(b: &BearingParameters) -> f64 {
    let [inner, outer] = ball_contacts(b);
    (STATIC_RATING_CONTACT_STRESS_PA / inner.peak_pressure_pa(1.0).max(outer.peak_pressure_pa(1.0))).powi(3)
}

/// Hertz constants of a ball between its two races.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HertzConstants {
    /// Ball–inner race, k_ii [N/m^1.5].
    pub inner: f64,
    /// Ball–outer race, k_io [N/m^1.5].
    pub outer: f64,
    /// Both contacts in series, K_b [N/m^1.5].
    pub ball: f64,
}

impl HertzConstants {
    pub fn from_geometry(b: &BearingParameters) -> Self {
        let [inner, outer] = ball_contacts(b).map(|c| c.hertz_constant());
        Self { inner, outer, ball: series_hertz_constant(inner, outer) }
    }

    /// The constants in force: derived from geometry, or the user's K_b when `hertz_constant` > 0.
    pub fn for_bearing(b: &BearingParameters) -> Self {
        let derived = Self::from_geometry(b);
        if b.hertz_constant > 0.0 {
            Self { ball: b.hertz_constant, ..derived }
        } else {
            derived
        }
    }
}

/// Two Hertz contacts in series carry the same load, deflections add: K = [K₁^(−2/3) + K₂^(−2/3)]^(−3/2).
pub fn series_hertz_constant(k1: f64, k2: f64) -> f64 {
    ((1.0 / k1).powf(2.0 / 3.0) + (1.0 / k2).powf(2.0 / 3.0)).powf(-1.5)
}

/// Cage speed over shaft speed κ_c.
pub fn cage_ratio(b: &BearingParameters) -> f64 {
    let gamma = b.gamma();
    match b.cage_formula {
        CageFormula::Standard => 0.5 * (1.0 - gamma),
        CageFormula::Paper => 0.5 * (1.0 + gamma),
    }
}

/// One bearing of the pair: its axial station a_n, arrangement sign s_n and tilt lever λ_n.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BearingStation {
    pub axial_position_m: f64,
    pub arrangement_sign: f64,
    pub tilt_lever_m: f64,
}

/// Values derived from the bearing parameters, reported by `shutter-fmu modes` and the FMU.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BearingProperties {
    pub hertz: HertzConstants,
    /// Preload ball load Q₀ [N].
    pub ball_preload_n: f64,
    /// Preload deflection δ₀ [m].
    pub preload_deflection_m: f64,
    /// Linearised ball stiffness k_b at the preload [N/m].
    pub ball_stiffness_n_per_m: f64,
    /// Pair stiffnesses of docs/model.md §8 (closed forms).
    pub pair_axial_stiffness_n_per_m: f64,
    pub pair_radial_stiffness_n_per_m: f64,
    pub pair_tilt_stiffness_n_m_per_rad: f64,
    pub cage_ratio: f64,
    pub stations: [BearingStation; 2],
}

/// The evaluated ball set: generalised force on the shaft and contact figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallSetLoad {
    /// Q_b = −Σ f N ᵀ [N, N, N, N·m, N·m].
    pub force: [f64; DOF],
    /// Smallest ball deflection δ of all balls [m]; ≤ 0 means a ball has lost contact.
    pub min_deflection_m: f64,
    /// Largest ball contact load [N].
    pub max_ball_load_n: f64,
}

/// The ball set of both bearings, prepared for fast repeated evaluation.
#[derive(Debug, Clone)]
pub struct BallSet {
    sin_contact: f64,
    cos_contact: f64,
    hertz_ball: f64,
    damping_per_ball: f64,
    preload_deflection: f64,
    stations: [BearingStation; 2],
    /// cos and sin of 2πj/Z: ball azimuths follow from the cage angle by one rotation each, so the hot
    /// loop needs no trigonometry per ball.
    ball_offset_cos: Vec<f64>,
    ball_offset_sin: Vec<f64>,
    properties: BearingProperties,
}

impl BallSet {
    pub fn new(b: &BearingParameters) -> Self {
        let hertz = HertzConstants::for_bearing(b);
        let z = b.balls as usize;
        let (sin_contact, cos_contact) = b.contact_angle.sin_cos();
        let pitch_radius = b.pitch_diameter / 2.0;
        let station = |axial: f64| {
            let sign = match b.arrangement {
                Arrangement::DB => -axial.signum(),
                Arrangement::DF => axial.signum(),
            };
            BearingStation {
                axial_position_m: axial,
                arrangement_sign: sign,
                tilt_lever_m: sign * pitch_radius * sin_contact - axial * cos_contact,
            }
        };
        let stations = [station(-b.span / 2.0), station(b.span / 2.0)];
        let ball_preload = b.preload / (z as f64 * sin_contact);
        let preload_deflection = (ball_preload / hertz.ball).powf(2.0 / 3.0);
        let ball_stiffness = 1.5 * hertz.ball.powf(2.0 / 3.0) * ball_preload.cbrt();
        let lever = stations[0].tilt_lever_m;
        let properties = BearingProperties {
            hertz,
            ball_preload_n: ball_preload,
            preload_deflection_m: preload_deflection,
            ball_stiffness_n_per_m: ball_stiffness,
            pair_axial_stiffness_n_per_m: 2.0 * z as f64 * ball_stiffness * sin_contact.powi(2),
            pair_radial_stiffness_n_per_m: z as f64 * ball_stiffness * cos_contact.powi(2),
            pair_tilt_stiffness_n_m_per_rad: z as f64 * ball_stiffness * lever * lever,
            cage_ratio: cage_ratio(b),
            stations,
        };
        let (ball_offset_cos, ball_offset_sin) = (0..z)
            .map(|j| {
                let (sin, cos) = (2.0 * PI * j as f64 / z as f64).sin_cos();
                (cos, sin)
            })
            .unzip();
        Self {
            sin_contact,
            cos_contact,
            hertz_ball: hertz.ball,
            damping_per_ball: b.contact_damping,
            preload_deflection,
            stations,
            ball_offset_cos,
            ball_offset_sin,
            properties,
        }
    }

    pub fn properties(&self) -> &BearingProperties {
        &self.properties
    }

    pub fn balls(&self) -> usize {
        self.ball_offset_cos.len()
    }

    /// Contact normal row N_nj of ball j of bearing n at azimuth φ (docs/model.md §2); the loop
    /// builds its normals from the rotated azimuths, the unit tests from this.
    #[cfg(test)]
    fn contact_normal(&self, station: &BearingStation, azimuth: f64) -> [f64; DOF] {
        let (s, c) = azimuth.sin_cos();
        self.normal_from(station, c, s)
    }

    fn normal_from(&self, station: &BearingStation, cos_phi: f64, sin_phi: f64) -> [f64; DOF] {
        let lever = station.tilt_lever_m;
        [
            station.arrangement_sign * self.sin_contact,
            self.cos_contact * cos_phi,
            self.cos_contact * sin_phi,
            lever * sin_phi,
            -lever * cos_phi,
        ]
    }

    /// Ball azimuths (cos, sin) for the cage angle given by its cos and sin.
    #[inline]
    fn azimuths(&self, cage_cos: f64, cage_sin: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.ball_offset_cos
            .iter()
            .zip(&self.ball_offset_sin)
            .map(move |(&c, &s)| (cage_cos * c - cage_sin * s, cage_sin * c + cage_cos * s))
    }

    /// Calls `balls(cos φ, sin φ, mask)` for the balls two at a time, their azimuths from the cage
    /// angle's (cos, sin) splats by one packed rotation; the odd ball out comes last with mask
    /// (1, 0), whose second lane the caller must zero.
    #[inline(always)]
    fn for_each_ball_pair(&self, cc: BallLanes, cs: BallLanes, balls: &mut impl FnMut(BallLanes, BallLanes, Option<BallLanes>)) {
        let (oc, os) = (&self.ball_offset_cos[..], &self.ball_offset_sin[..]);
        let pairs = oc.len().min(os.len()) / 2;
        for (oc2, os2) in oc.chunks_exact(2).zip(os.chunks_exact(2)) {
            let (oc2, os2) = (BallLanes::new(oc2[0], oc2[1]), BallLanes::new(os2[0], os2[1]));
            balls(cc.mul(oc2).sub(cs.mul(os2)), cs.mul(oc2).add(cc.mul(os2)), None);
        }
        if let (Some(&o_c), Some(&o_s)) = (oc.get(2 * pairs), os.get(2 * pairs)) {
            let (o_c, o_s) = (BallLanes::new(o_c, 0.0), BallLanes::new(o_s, 0.0));
            balls(cc.mul(o_c).sub(cs.mul(o_s)), cs.mul(o_c).add(cc.mul(o_s)), Some(BallLanes::new(1.0, 0.0)));
        }
    }

    /// Generalised bearing force and contact figures at displacement q, velocity q̇ and cage angle φ_c
    /// given by its cos and sin.
    pub fn load(&self, q: &[f64; DOF], qd: &[f64; DOF], cage_cos: f64, cage_sin: f64) -> BallSetLoad {
        self.evaluate::<true>(q, qd, cage_cos, cage_sin)
    }

    /// Generalised bearing force only: the inner loop of every simulation, which needs no figures.
    #[inline]
    pub fn force(&self, q: &[f64; DOF], qd: &[f64; DOF], cage_cos: f64, cage_sin: f64) -> [f64; DOF] {
        self.evaluate::<false>(q, qd, cage_cos, cage_sin).force
    }

    #[inline(always)]
    fn evaluate<const WITH_CONTACT_FIGURES: bool>(&self, q: &[f64; DOF], qd: &[f64; DOF], cage_cos: f64, cage_sin: f64) -> BallSetLoad {
        // Balls are taken two at a time as the two lanes of a `BallLanes` (one SSE2 register on x86-64):
        // their azimuths come from the offset table by one packed rotation, which both bearings
        // share. The loop is branch-free: the force is computed for every ball and masked to zero
        // where δ ≤ 0 (loss of contact) or where the damping term pulls it below zero.
        let (sin_c, cos_c) = (self.sin_contact, self.cos_contact);
        let [st0, st1] = &self.stations;
        let axial_n = [st0.arrangement_sign * sin_c, st1.arrangement_sign * sin_c];
        let lever = [st0.tilt_lever_m, st1.tilt_lever_m];
        // δ = δ₀ + N·q splits into a constant part and the parts along cos φ and sin φ; so does the
        // contact velocity N·q̇.
        let station = |n: usize| StationTerms {
            d_const: BallLanes::splat(self.preload_deflection + axial_n[n] * q[0]),
            d_cos: BallLanes::splat(cos_c * q[1] - lever[n] * q[4]),
            d_sin: BallLanes::splat(cos_c * q[2] + lever[n] * q[3]),
            v_const: BallLanes::splat(axial_n[n] * qd[0]),
            v_cos: BallLanes::splat(cos_c * qd[1] - lever[n] * qd[4]),
            v_sin: BallLanes::splat(cos_c * qd[2] + lever[n] * qd[3]),
        };
        let terms = [station(0), station(1)];
        let hertz = BallLanes::splat(self.hertz_ball);
        let damping = BallLanes::splat(self.damping_per_ball);
        let (cc, cs) = (BallLanes::splat(cage_cos), BallLanes::splat(cage_sin));
        let mut sums = [BallSums::new(), BallSums::new()];
        // Force of the balls at azimuths (c, s) on one station, accumulated; `lanes` masks unused
        // lanes (the odd ball out) to zero force and +∞ deflection.
        let mut balls = |c: BallLanes, s: BallLanes, lanes: Option<BallLanes>| {
            for (t, acc) in terms.iter().zip(sums.iter_mut()) {
                let delta = t.d_const.add(c.mul(t.d_cos)).add(s.mul(t.d_sin));
                let rate = t.v_const.add(c.mul(t.v_cos)).add(s.mul(t.v_sin));
                // δ^(3/2) as δ·√δ: one square root instead of a power; δ clamped to 0 where out of
                // contact so the root stays finite, then the force is masked.
                let d = delta.where_positive(delta);
                let f = hertz.mul(d).mul(d.sqrt()).add(damping.mul(rate));
                let mut f = f.where_positive(f).where_positive(delta);
                if let Some(mask) = lanes {
                    f = f.where_positive(mask);
                }
                if WITH_CONTACT_FIGURES {
                    let delta = match lanes {
                        Some(mask) => delta.where_positive_else(mask, f64::INFINITY),
                        None => delta,
                    };
                    acc.min_deflection = delta.min_into(acc.min_deflection);
                    acc.max_load = f.max_into(acc.max_load);
                }
                acc.f = acc.f.add(f);
                acc.f_cos = acc.f_cos.add(f.mul(c));
                acc.f_sin = acc.f_sin.add(f.mul(s));
            }
        };
        self.for_each_ball_pair(cc, cs, &mut balls);
        let mut force = [0.0; DOF];
        let mut min_deflection = f64::INFINITY;
        let mut max_load: f64 = 0.0;
        for n in 0..2 {
            let acc = &sums[n];
            let (sum_f, sum_f_cos, sum_f_sin) = (acc.f.sum(), acc.f_cos.sum(), acc.f_sin.sum());
            force[0] -= axial_n[n] * sum_f;
            force[1] -= cos_c * sum_f_cos;
            force[2] -= cos_c * sum_f_sin;
            force[3] -= lever[n] * sum_f_sin;
            force[4] += lever[n] * sum_f_cos;
            if WITH_CONTACT_FIGURES {
                for v in acc.min_deflection.lanes() {
                    if v < min_deflection {
                        min_deflection = v;
                    }
                }
                for v in acc.max_load.lanes() {
                    if v > max_load {
                        max_load = v;
                    }
                }
            }
        }
        BallSetLoad { force, min_deflection_m: min_deflection, max_ball_load_n: max_load }
    }

    /// The generalised bearing force and its derivatives at (q, q̇, φ_c): what an implicit solver's
    /// Jacobian needs. Per ball, f = K_b δ^(3/2) + c_b N·q̇ while δ > 0 and f > 0, else 0, so over
    /// the balls that carry load
    ///   ∂Q_b/∂q = −Σ k N Nᵀ with k = 1.5 K_b √δ,   ∂Q_b/∂q̇ = −Σ c_b N Nᵀ,
    ///   ∂Q_b/∂φ_c = −Σ [(k N'·q + c_b N'·q̇) N + f N'],   N' = ∂N/∂φ.
    /// Every N of a station is B·u with u = (1, cos φ, sin φ) and B fixed by the station, so each sum
    /// is B times a 3×3 moment of the ball weights (Σ w u uᵀ) times Bᵀ: the loop only accumulates
    /// moments, in the same lanes as [`BallSet::force`].
    pub fn linearize(&self, q: &[f64; DOF], qd: &[f64; DOF], cage_cos: f64, cage_sin: f64) -> BallSetLinearization {
        let (sin_c, cos_c) = (self.sin_contact, self.cos_contact);
        let [st0, st1] = &self.stations;
        let axial_n = [st0.arrangement_sign * sin_c, st1.arrangement_sign * sin_c];
        let lever = [st0.tilt_lever_m, st1.tilt_lever_m];
        // Bᵀq and Bᵀq̇ of each station: δ = δ₀ + p₀ + p_c cos φ + p_s sin φ, N·q̇ likewise.
        let projected = |n: usize, v: &[f64; DOF]| [axial_n[n] * v[0], cos_c * v[1] - lever[n] * v[4], cos_c * v[2] + lever[n] * v[3]];
        let p = [projected(0, q), projected(1, q)];
        let pv = [projected(0, qd), projected(1, qd)];
        let hertz = BallLanes::splat(self.hertz_ball);
        let damping = BallLanes::splat(self.damping_per_ball);
        let (cc, cs) = (BallLanes::splat(cage_cos), BallLanes::splat(cage_sin));
        // One station at a time: its fifteen running sums then fit in the registers.
        let station_sums = |n: usize| {
            let mut acc = MomentSums::new();
            let d_const = BallLanes::splat(self.preload_deflection + p[n][0]);
            let (d_cos, d_sin) = (BallLanes::splat(p[n][1]), BallLanes::splat(p[n][2]));
            let (v_const, v_cos, v_sin) = (BallLanes::splat(pv[n][0]), BallLanes::splat(pv[n][1]), BallLanes::splat(pv[n][2]));
            let mut balls = |c: BallLanes, s: BallLanes, lanes: Option<BallLanes>| {
                let delta = d_const.add(c.mul(d_cos)).add(s.mul(d_sin));
                let rate = v_const.add(c.mul(v_cos)).add(s.mul(v_sin));
                let d = delta.where_positive(delta);
                let root = d.sqrt();
                let f = hertz.mul(d).mul(root).add(damping.mul(rate));
                let mut active = BallLanes::splat(1.0).where_positive(f).where_positive(delta);
                if let Some(mask) = lanes {
                    active = active.where_positive(mask);
                }
                let f = f.mul(active);
                let k = BallLanes::splat(1.5).mul(hertz).mul(root).mul(active);
                acc.force = acc.force.add(f);
                acc.force_cos = acc.force_cos.add(f.mul(c));
                acc.force_sin = acc.force_sin.add(f.mul(s));
                acc.stiffness.add_weighted(k, c, s);
                acc.contact.add_weighted(active, c, s);
            };
            self.for_each_ball_pair(cc, cs, &mut balls);
            acc
        };
        let sums = [station_sums(0), station_sums(1)];
        let mut out = BallSetLinearization {
            force: [0.0; DOF],
            d_force_d_q: Matrix5::zeros(),
            d_force_d_qd: Matrix5::zeros(),
            d_force_d_cage_angle: [0.0; DOF],
        };
        for n in 0..2 {
            // N = B u: row i of B has the single entry β_i in column a_i.
            let beta = [axial_n[n], cos_c, cos_c, lever[n], -lever[n]];
            const COLUMN: [usize; DOF] = [0, 1, 2, 2, 1];
            let force = [sums[n].force.sum(), sums[n].force_cos.sum(), sums[n].force_sin.sum()];
            let stiffness = sums[n].stiffness.second_moment();
            let contact = sums[n].contact.second_moment();
            let to_generalized = |v: [f64; 3]| -> [f64; DOF] { std::array::from_fn(|i| beta[i] * v[COLUMN[i]]) };
            for i in 0..DOF {
                for k in 0..DOF {
                    let outer = beta[i] * beta[k];
                    out.d_force_d_q[(i, k)] -= outer * stiffness[COLUMN[i]][COLUMN[k]];
                    out.d_force_d_qd[(i, k)] -= self.damping_per_ball * outer * contact[COLUMN[i]][COLUMN[k]];
                }
            }
            // N'·q = uᵀ (0, p_s, −p_c) and N' = B (0, −sin φ, cos φ): the φ-derivative in moments.
            let turned = |v: [f64; 3]| [0.0, v[2], -v[1]];
            let (tq, tv) = (turned(p[n]), turned(pv[n]));
            let along = |m: &[[f64; 3]; 3], v: [f64; 3]| -> [f64; 3] { std::array::from_fn(|a| m[a][1] * v[1] + m[a][2] * v[2]) };
            let by_stiffness = along(&stiffness, tq);
            let by_damping = along(&contact, tv);
            let v: [f64; 3] = std::array::from_fn(|a| by_stiffness[a] + self.damping_per_ball * by_damping[a]);
            let v = [v[0], v[1] - force[2], v[2] + force[1]];
            let (q_force, q_cage) = (to_generalized(force), to_generalized(v));
            for i in 0..DOF {
                out.force[i] -= q_force[i];
                out.d_force_d_cage_angle[i] -= q_cage[i];
            }
        }
        out
    }

    /// Hertz potential Σ (2/5) K_b δ^(5/2) over the balls in contact [J].
    pub fn potential_energy(&self, q: &[f64; DOF], cage_angle: f64) -> f64 {
        let (cage_sin, cage_cos) = cage_angle.sin_cos();
        let mut energy = 0.0;
        for st in &self.stations {
            for (c, s) in self.azimuths(cage_cos, cage_sin) {
                let n = self.normal_from(st, c, s);
                let delta = self.preload_deflection + dot(&n, q);
                if delta > 0.0 {
                    energy += 0.4 * self.hertz_ball * delta.powf(2.5);
                }
            }
        }
        energy
    }

    /// Tangent stiffness ∂(−Q_b)/∂q = Σ 1.5 K_b √δ N ᵀN over the balls in contact at q.
    pub fn tangent_stiffness(&self, q: &[f64; DOF], cage_angle: f64) -> Matrix5<f64> {
        self.sum_outer(cage_angle, |n| {
            let delta = self.preload_deflection + dot(n, q);
            if delta > 0.0 {
                1.5 * self.hertz_ball * delta.sqrt()
            } else {
                0.0
            }
        })
    }

    /// Linearised stiffness K_lin = Σ k_b NᵀN at the preload state (docs/model.md §8).
    pub fn linear_stiffness(&self, cage_angle: f64) -> Matrix5<f64> {
        self.sum_outer(cage_angle, |_| self.properties.ball_stiffness_n_per_m)
    }

    /// Linearised damping C_lin = Σ c_b NᵀN (docs/model.md §8).
    pub fn linear_damping(&self, cage_angle: f64) -> Matrix5<f64> {
        self.sum_outer(cage_angle, |_| self.damping_per_ball)
    }

    fn sum_outer(&self, cage_angle: f64, weight: impl Fn(&[f64; DOF]) -> f64) -> Matrix5<f64> {
        let (cage_sin, cage_cos) = cage_angle.sin_cos();
        let mut m = Matrix5::zeros();
        for st in &self.stations {
            for (c, s) in self.azimuths(cage_cos, cage_sin) {
                let n = self.normal_from(st, c, s);
                let w = weight(&n);
                for i in 0..DOF {
                    for k in 0..DOF {
                        m[(i, k)] += w * n[i] * n[k];
                    }
                }
            }
        }
        m
    }
}

pub(crate) fn dot(a: &[f64; DOF], b: &[f64; DOF]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The bearing force of a [`BallSet`] and its derivatives, from [`BallSet::linearize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallSetLinearization {
    /// Q_b [N, N, N, N·m, N·m], as [`BallSet::force`] gives it.
    pub force: [f64; DOF],
    /// ∂Q_b/∂q.
    pub d_force_d_q: Matrix5<f64>,
    /// ∂Q_b/∂q̇.
    pub d_force_d_qd: Matrix5<f64>,
    /// ∂Q_b/∂φ_c, at fixed q and q̇.
    pub d_force_d_cage_angle: [f64; DOF],
}

/// Σ w, Σ w cos φ, Σ w sin φ, Σ w cos² φ, Σ w cos φ sin φ, Σ w sin² φ of one station's balls, per lane.
#[derive(Clone, Copy)]
struct Moments([BallLanes; 6]);

impl Moments {
    #[inline(always)]
    fn new() -> Self {
        Moments([BallLanes::zero(); 6])
    }

    #[inline(always)]
    fn add_weighted(&mut self, w: BallLanes, c: BallLanes, s: BallLanes) {
        let (wc, ws) = (w.mul(c), w.mul(s));
        let m = &mut self.0;
        m[0] = m[0].add(w);
        m[1] = m[1].add(wc);
        m[2] = m[2].add(ws);
        m[3] = m[3].add(wc.mul(c));
        m[4] = m[4].add(wc.mul(s));
        m[5] = m[5].add(ws.mul(s));
    }

    /// Σ w u uᵀ over the balls.
    fn second_moment(&self) -> [[f64; 3]; 3] {
        let m: [f64; 6] = std::array::from_fn(|i| self.0[i].sum());
        [[m[0], m[1], m[2]], [m[1], m[3], m[4]], [m[2], m[4], m[5]]]
    }
}

/// What [`BallSet::linearize`] accumulates per station: Σ f u of the ball forces (u = (1, cos φ,
/// sin φ)), and the second moments of their stiffnesses 1.5 K_b √δ and of the contact indicator
/// (1 for a ball that carries load).
#[derive(Clone, Copy)]
struct MomentSums {
    force: BallLanes,
    force_cos: BallLanes,
    force_sin: BallLanes,
    stiffness: Moments,
    contact: Moments,
}

impl MomentSums {
    #[inline(always)]
    fn new() -> Self {
        let zero = BallLanes::zero();
        Self { force: zero, force_cos: zero, force_sin: zero, stiffness: Moments::new(), contact: Moments::new() }
    }
}

/// Per-station parts of the ball deflection and contact velocity, as splats.
#[derive(Clone, Copy)]
struct StationTerms {
    d_const: BallLanes,
    d_cos: BallLanes,
    d_sin: BallLanes,
    v_const: BallLanes,
    v_cos: BallLanes,
    v_sin: BallLanes,
}

/// Running sums of one station over its balls, one partial sum per lane.
#[derive(Clone, Copy)]
struct BallSums {
    f: BallLanes,
    f_cos: BallLanes,
    f_sin: BallLanes,
    min_deflection: BallLanes,
    max_load: BallLanes,
}

impl BallSums {
    #[inline(always)]
    fn new() -> Self {
        let zero = BallLanes::zero();
        Self { f: zero, f_cos: zero, f_sin: zero, min_deflection: BallLanes::splat(f64::INFINITY), max_load: zero }
    }
}

/// Two f64 lanes for the ball loop (one ball in each: two balls at a time): `wide`'s portable SIMD pair (one SSE2
/// register on x86-64), with the few operations the loop needs. Every operation is the IEEE-754
/// operation of each lane.
#[derive(Clone, Copy)]
pub(crate) struct BallLanes(wide::f64x2);

use wide::{CmpGt, CmpLt};

impl BallLanes {
    #[inline(always)]
    pub(crate) fn new(a: f64, b: f64) -> Self {
        BallLanes(wide::f64x2::new([a, b]))
    }
    #[inline(always)]
    pub(crate) fn splat(a: f64) -> Self {
        BallLanes(wide::f64x2::splat(a))
    }
    #[inline(always)]
    pub(crate) fn zero() -> Self {
        BallLanes(wide::f64x2::ZERO)
    }
    #[inline(always)]
    pub(crate) fn add(self, o: Self) -> Self {
        BallLanes(self.0 + o.0)
    }
    #[inline(always)]
    pub(crate) fn sub(self, o: Self) -> Self {
        BallLanes(self.0 - o.0)
    }
    #[inline(always)]
    pub(crate) fn mul(self, o: Self) -> Self {
        BallLanes(self.0 * o.0)
    }
    #[inline(always)]
    pub(crate) fn sqrt(self) -> Self {
        BallLanes(self.0.sqrt())
    }
    /// Each lane of `self` where that lane of `test` is > 0 (false for NaN), else 0.
    #[inline(always)]
    pub(crate) fn where_positive(self, test: Self) -> Self {
        BallLanes(test.0.cmp_gt(wide::f64x2::ZERO).blend(self.0, wide::f64x2::ZERO))
    }
    /// Each lane of `self` where that lane of `test` is > 0, else `other`.
    #[inline(always)]
    pub(crate) fn where_positive_else(self, test: Self, other: f64) -> Self {
        BallLanes(test.0.cmp_gt(wide::f64x2::ZERO).blend(self.0, wide::f64x2::splat(other)))
    }
    /// Lane 0 + lane 1.
    #[inline(always)]
    pub(crate) fn sum(self) -> f64 {
        let [a, b] = self.lanes();
        a + b
    }
    /// `if self < acc { self } else { acc }` per lane.
    #[inline(always)]
    pub(crate) fn min_into(self, acc: Self) -> Self {
        BallLanes(self.0.cmp_lt(acc.0).blend(self.0, acc.0))
    }
    /// `if self > acc { self } else { acc }` per lane.
    #[inline(always)]
    pub(crate) fn max_into(self, acc: Self) -> Self {
        BallLanes(self.0.cmp_gt(acc.0).blend(self.0, acc.0))
    }
    #[inline(always)]
    pub(crate) fn lanes(self) -> [f64; 2] {
        self.0.to_array()
    }
}

// Operator forms, for code written once for f64 and BallLanes (the right-hand side's sin/cos).
impl std::ops::Add for BallLanes {
    type Output = BallLanes;
    #[inline(always)]
    fn add(self, o: BallLanes) -> BallLanes {
        BallLanes::add(self, o)
    }
}

impl std::ops::Sub for BallLanes {
    type Output = BallLanes;
    #[inline(always)]
    fn sub(self, o: BallLanes) -> BallLanes {
        BallLanes::sub(self, o)
    }
}

impl std::ops::Mul for BallLanes {
    type Output = BallLanes;
    #[inline(always)]
    fn mul(self, o: BallLanes) -> BallLanes {
        BallLanes::mul(self, o)
    }
}

#[cfg(test)]
mod ball_loop_tests {
    use super::*;
    use crate::rotor::parameters::BearingParameters;

    /// The ball set evaluated the plain way: every ball of every station on its own, in order.
    fn reference(set: &BallSet, q: &[f64; DOF], qd: &[f64; DOF], cage_angle: f64) -> BallSetLoad {
        let z = set.balls();
        let mut force = [0.0; DOF];
        let mut min_deflection = f64::INFINITY;
        let mut max_load: f64 = 0.0;
        for st in &set.stations {
            for j in 0..z {
                let n = set.contact_normal(st, cage_angle + 2.0 * PI * j as f64 / z as f64);
                let delta = set.preload_deflection + dot(&n, q);
                min_deflection = min_deflection.min(delta);
                if delta > 0.0 {
                    let f = set.hertz_ball * delta.powf(1.5) + set.damping_per_ball * dot(&n, qd);
                    if f > 0.0 {
                        max_load = max_load.max(f);
                        for i in 0..DOF {
                            force[i] -= f * n[i];
                        }
                    }
                }
            }
        }
        BallSetLoad { force, min_deflection_m: min_deflection, max_ball_load_n: max_load }
    }

    #[test]
    fn vectorised_ball_loop_matches_the_plain_sum() {
        // Odd and even ball counts (the odd ball out takes the masked tail), light and heavy loads
        // (balls losing contact), velocities large enough for the damping term to cut forces to 0.
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for balls in [3u32, 4, 7, 9, 10, 13] {
            let set = BallSet::new(&BearingParameters { balls, ..BearingParameters::default() });
            let delta0 = set.preload_deflection;
            let lever = set.stations[0].tilt_lever_m.abs();
            for case in 0..200 {
                let amplitude = [0.1, 1.0, 3.0][case % 3] * delta0;
                let q: [f64; DOF] = std::array::from_fn(|i| uniform() * if i < 3 { amplitude } else { amplitude / lever });
                let qd: [f64; DOF] = std::array::from_fn(|i| uniform() * if i < 3 { 1e-2 } else { 1e-2 / lever });
                let cage_angle = uniform() * 10.0;
                let (s, c) = cage_angle.sin_cos();
                let fast = set.load(&q, &qd, c, s);
                let plain = reference(&set, &q, &qd, cage_angle);
                let scale = set.hertz_ball * (4.0 * delta0).powf(1.5) * balls as f64;
                for i in 0..DOF {
                    let lever_i = if i < 3 { 1.0 } else { lever };
                    assert!(
                        (fast.force[i] - plain.force[i]).abs() <= 1e-12 * scale * lever_i,
                        "Z = {balls}, case {case}, component {i}: {} vs {}",
                        fast.force[i],
                        plain.force[i]
                    );
                }
                assert!((fast.min_deflection_m - plain.min_deflection_m).abs() <= 1e-12 * delta0);
                assert!((fast.max_ball_load_n - plain.max_ball_load_n).abs() <= 1e-12 * scale);
                assert_eq!(set.force(&q, &qd, c, s), fast.force, "force() and load() agree");
            }
        }
    }

    #[test]
    fn a_circular_contact_has_the_classical_hertz_pressure() {
        // Ball of radius R on a flat: a = (3QR/4E*)^⅓, p₀ = 3Q/(2πa²), with 1/E* = 2(1 − ν²)/E.
        let (radius, e, nu, load): (f64, f64, f64, f64) = (5e-3, 2.08e11, 0.3, 100.0);
        let reduced = e / (1.0 - nu * nu);
        let e_star = reduced / 2.0;
        let a = (3.0 * load * radius / (4.0 * e_star)).cbrt();
        let classical = 3.0 * load / (2.0 * PI * a * a);
        // Rx = Ry = R: the approximations are within 3 % of the exact circle there.
        let approximated = contact_peak_pressure_pa(radius, radius, reduced, load);
        assert!((approximated / classical - 1.0).abs() < 0.03, "{approximated} against {classical}");
    }

    #[test]
    fn an_elliptical_contact_has_the_pressure_of_its_semi_axes() {
        // Rx = 2 mm, Ry = 20 mm (a ball in a groove): Brewe–Hamrock's κ = 1.0339 (Ry/Rx)^0.636 and
        // ε = 1.0003 + 0.5968 Rx/Ry, written out here from the published approximations.
        let (rx, ry, reduced, load): (f64, f64, f64, f64) = (2e-3, 20e-3, 2.2857e11, 500.0);
        let r = rx * ry / (rx + ry);
        let kappa = 1.0339 * 10f64.powf(0.636);
        let epsilon = 1.0003 + 0.5968 / 10.0;
        let a = (6.0 * kappa * kappa * epsilon * load * r / (PI * reduced)).powf(1.0 / 3.0);
        let b = (6.0 * epsilon * load * r / (PI * kappa * reduced)).powf(1.0 / 3.0);
        // The ellipse is long across the rolling direction: a/b = κ.
        assert!((a / b / kappa - 1.0).abs() < 1e-12);
        let expected = 1.5 * load / (PI * a * b);
        let p = contact_peak_pressure_pa(rx, ry, reduced, load);
        assert!((p / expected - 1.0).abs() < 1e-12, "{p} against {expected}");
    }

    #[test]
    fn the_static_limit_load_reaches_the_rated_stress_at_the_inner_contact() {
        let b = crate::rotor::parameters::BearingParameters::default();
        let limit = static_ball_load_limit_n(&b);
        let reduced = b.youngs_modulus / (1.0 - b.poisson_ratio.powi(2));
        let groove = |f: f64| f * b.ball_diameter / (2.0 * f - 1.0);
        let inner = contact_peak_pressure_pa(b.ball_diameter * (1.0 - b.gamma()) / 2.0, groove(b.inner_conformity), reduced, limit);
        let outer = contact_peak_pressure_pa(b.ball_diameter * (1.0 + b.gamma()) / 2.0, groove(b.outer_conformity), reduced, limit);
        assert!((inner.max(outer) / STATIC_RATING_CONTACT_STRESS_PA - 1.0).abs() < 1e-12);
        // The inner race's convex curvature makes its contact the smaller, more stressed one.
        assert!(inner > outer);
        // A close inner groove (its transverse radius 50 D_b) and an open outer one (1.1 D_b) turn
        // it round: the outer contact decides.
        let b = crate::rotor::parameters::BearingParameters { inner_conformity: 0.505, outer_conformity: 0.9, ..b };
        let limit = static_ball_load_limit_n(&b);
        let groove = |f: f64| f * b.ball_diameter / (2.0 * f - 1.0);
        let inner = contact_peak_pressure_pa(b.ball_diameter * (1.0 - b.gamma()) / 2.0, groove(b.inner_conformity), reduced, limit);
        let outer = contact_peak_pressure_pa(b.ball_diameter * (1.0 + b.gamma()) / 2.0, groove(b.outer_conformity), reduced, limit);
        assert!(outer > inner, "outer {outer}, inner {inner}");
        assert!((outer / STATIC_RATING_CONTACT_STRESS_PA - 1.0).abs() < 1e-12);
        // p₀ ∝ Q^⅓: eight times the load doubles the pressure.
        let at = |q: f64| contact_peak_pressure_pa(1e-3, 2e-2, reduced, q);
        assert!((at(8.0) / at(1.0) - 2.0).abs() < 1e-12);
    }
}
