//! Independent references written in the tests from the formulas of docs/model.md, with no function of the
//! crate inside: a model that differs from the specification cannot agree with them.

#![allow(dead_code)] // each test file uses a part

use shutter_model::rotor::parameters::{Arrangement, BearingParameters, Parameters};
use std::f64::consts::PI;

/// Brewe–Hamrock constants of docs/model.md §2: (k_ii, k_io, K_b) [N/m^1.5].
pub fn hertz_by_hand(b: &BearingParameters) -> (f64, f64, f64) {
    let gamma = b.ball_diameter * b.contact_angle.cos() / b.pitch_diameter;
    let e_red = b.youngs_modulus / (1.0 - b.poisson_ratio * b.poisson_ratio);
    let race = |rx: f64, ry: f64| {
        let r = 1.0 / (1.0 / rx + 1.0 / ry);
        let kappa = 1.0339 * (ry / rx).powf(0.636);
        let e = 1.0003 + 0.5968 * rx / ry;
        let f = 1.5277 + 0.6023 * (ry / rx).ln();
        PI * kappa * e_red * (2.0 * e * r / (9.0 * f * f * f)).sqrt()
    };
    let fi = b.inner_conformity;
    let fo = b.outer_conformity;
    let kii = race(b.ball_diameter * (1.0 - gamma) / 2.0, fi * b.ball_diameter / (2.0 * fi - 1.0));
    let kio = race(b.ball_diameter * (1.0 + gamma) / 2.0, fo * b.ball_diameter / (2.0 * fo - 1.0));
    let kb = (kii.powf(-2.0 / 3.0) + kio.powf(-2.0 / 3.0)).powf(-1.5);
    (kii, kio, kb)
}

/// The two stations of docs/model.md §2 as (a_n, s_n, λ_n).
pub fn stations_by_hand(b: &BearingParameters) -> [(f64, f64, f64); 2] {
    let rho = b.pitch_diameter / 2.0;
    [-b.span / 2.0, b.span / 2.0].map(|a: f64| {
        let s = match b.arrangement {
            Arrangement::DB => -a.signum(),
            Arrangement::DF => a.signum(),
        };
        (a, s, s * rho * b.contact_angle.sin() - a * b.contact_angle.cos())
    })
}

/// K_b in force: the user's, or the geometry's.
pub fn ball_constant_by_hand(b: &BearingParameters) -> f64 {
    if b.hertz_constant > 0.0 {
        b.hertz_constant
    } else {
        hertz_by_hand(b).2
    }
}

/// δ₀ = (Q₀/K_b)^(2/3) with Q₀ = F_pre/(Z sin α_c).
pub fn preload_deflection_by_hand(b: &BearingParameters) -> f64 {
    let q0 = b.preload / (b.balls as f64 * b.contact_angle.sin());
    (q0 / ball_constant_by_hand(b)).powf(2.0 / 3.0)
}

/// k_b = 1.5 K_b^(2/3) Q₀^(1/3), the linearised ball stiffness at the preload (docs/model.md §2).
pub fn ball_stiffness_by_hand(b: &BearingParameters) -> f64 {
    let q0 = b.preload / (b.balls as f64 * b.contact_angle.sin());
    1.5 * ball_constant_by_hand(b).powf(2.0 / 3.0) * q0.cbrt()
}

/// The pair's tilt stiffness Z k_b λ² (docs/model.md §8).
pub fn tilt_stiffness_by_hand(b: &BearingParameters) -> f64 {
    let lambda = stations_by_hand(b)[0].2;
    b.balls as f64 * ball_stiffness_by_hand(b) * lambda * lambda
}

/// κ_c = ½(1 − (D_b/D_m) cos α_c), inner ring turning (docs/model.md §2).
pub fn cage_ratio_by_hand(b: &BearingParameters) -> f64 {
    0.5 * (1.0 - b.ball_diameter * b.contact_angle.cos() / b.pitch_diameter)
}

/// The rotor composed from its parts about O, by hand (docs/model.md §3).
#[derive(Debug, Clone, Copy)]
pub struct RotorByHand {
    /// m = m_s + m_p.
    pub m: f64,
    /// S_x = m_s x_s + m_p d.
    pub sx: f64,
    /// m_p r: the radial first moment, along e(α).
    pub u: f64,
    /// I₁ = I_st + m_s x_s² + J_be + m_p d².
    pub i1: f64,
    /// I₂ = I_st + m_s x_s² + J_bt + m_p (d² + r²).
    pub i2: f64,
    /// I_p = I_sp + J_bx + m_p r².
    pub ip: f64,
}

pub fn rotor_by_hand(p: &Parameters) -> RotorByHand {
    let (s, b) = (&p.shaft, &p.blade);
    RotorByHand {
        m: s.mass + b.mass,
        sx: s.mass * s.center_x + b.mass * b.axial_offset,
        u: b.mass * b.radius,
        i1: s.inertia_transverse + s.mass * s.center_x.powi(2) + b.inertia_radial + b.mass * b.axial_offset.powi(2),
        i2: s.inertia_transverse + s.mass * s.center_x.powi(2) + b.inertia_normal + b.mass * (b.axial_offset.powi(2) + b.radius.powi(2)),
        ip: s.inertia_polar + b.inertia_axial + b.mass * b.radius.powi(2),
    }
}

/// M(α) = [[m I₃, C], [Cᵀ, J]] with C = [[S_z, −S_y], [0, S_x], [−S_x, 0]] (docs/model.md §3).
pub fn mass_matrix_by_hand(p: &Parameters, alpha: f64) -> [[f64; 5]; 5] {
    let r = rotor_by_hand(p);
    let (sx, sy, sz) = (r.sx, r.u * alpha.cos(), r.u * alpha.sin());
    let j = tilt_inertia_by_hand(r.i1, r.i2, alpha);
    [
        [r.m, 0.0, 0.0, sz, -sy],
        [0.0, r.m, 0.0, 0.0, sx],
        [0.0, 0.0, r.m, -sx, 0.0],
        [sz, 0.0, -sx, j[0][0], j[0][1]],
        [-sy, sx, 0.0, j[1][0], j[1][1]],
    ]
}

/// Sets the parts so the rotor has the totals m, I₁, I₂, I_p with its centre of mass at O (S = 0,
/// C = 0: no blade mass, the shaft part at O carrying it all, the blade's own inertias the
/// asymmetry): the rigid body the closed forms of the uncoupled model hold for.
pub fn rotor_at_o(p: &mut Parameters, m: f64, i1: f64, i2: f64, ip: f64) {
    let transverse = i1.min(i2);
    p.shaft.mass = m;
    p.shaft.center_x = 0.0;
    p.shaft.inertia_transverse = transverse;
    p.shaft.inertia_polar = ip;
    p.blade.mass = 0.0;
    p.blade.inertia_axial = 0.0;
    p.blade.inertia_radial = i1 - transverse;
    p.blade.inertia_normal = i2 - transverse;
}

/// J(α) = R(α) diag(I₁, I₂) R(α)ᵀ (docs/model.md §3).
pub fn tilt_inertia_by_hand(i1: f64, i2: f64, alpha: f64) -> [[f64; 2]; 2] {
    let (c, s) = (alpha.cos(), alpha.sin());
    [[i1 * c * c + i2 * s * s, (i1 - i2) * c * s], [(i1 - i2) * c * s, i1 * s * s + i2 * c * c]]
}

/// An imbalance U at `angle` turning at `speed` with `accel`: U (ω² e − ω̇ t), as (y, z) (docs/model.md §4).
pub fn imbalance_force_by_hand(u: f64, angle: f64, speed: f64, accel: f64) -> [f64; 2] {
    let (e, t) = ([angle.cos(), angle.sin()], [-angle.sin(), angle.cos()]);
    [u * (speed * speed * e[0] - accel * t[0]), u * (speed * speed * e[1] - accel * t[1])]
}

/// What [`bearing_force_by_hand`] finds.
pub struct HandLoad {
    /// Q_b = −Σ f N ᵀ.
    pub force: [f64; 5],
    pub min_deflection: f64,
    pub max_load: f64,
    /// Balls with δ ≤ 0 (contact lost).
    pub unloaded: usize,
    /// Balls in contact whose damping term pulled the force below zero (clamped to 0).
    pub clamped: usize,
}

/// The ball set of docs/model.md §2, ball by ball, at displacement q, velocity q̇ and cage angle φ_c.
pub fn bearing_force_by_hand(b: &BearingParameters, q: &[f64; 5], qd: &[f64; 5], cage_angle: f64) -> HandLoad {
    let kb = ball_constant_by_hand(b);
    let delta0 = preload_deflection_by_hand(b);
    let (sa, ca) = (b.contact_angle.sin(), b.contact_angle.cos());
    let z = b.balls as usize;
    let mut load = HandLoad { force: [0.0; 5], min_deflection: f64::INFINITY, max_load: 0.0, unloaded: 0, clamped: 0 };
    for (_a, s, lambda) in stations_by_hand(b) {
        for j in 0..z {
            let phi = cage_angle + 2.0 * PI * j as f64 / z as f64;
            let normal = [s * sa, ca * phi.cos(), ca * phi.sin(), lambda * phi.sin(), -lambda * phi.cos()];
            let delta = delta0 + (0..5).map(|i| normal[i] * q[i]).sum::<f64>();
            let rate: f64 = (0..5).map(|i| normal[i] * qd[i]).sum();
            let f = if delta > 0.0 {
                let f = kb * delta.powf(1.5) + b.contact_damping * rate;
                load.clamped += (f < 0.0) as usize;
                f.max(0.0)
            } else {
                load.unloaded += 1;
                0.0
            };
            for (force, n) in load.force.iter_mut().zip(normal) {
                *force -= f * n;
            }
            load.min_deflection = load.min_deflection.min(delta);
            load.max_load = load.max_load.max(f);
        }
    }
    load
}

/// The Hertz potential Σ (2/5) K_b δ^(5/2) of docs/model.md §11.5 over the balls in contact [J].
pub fn bearing_potential_by_hand(b: &BearingParameters, q: &[f64; 5], cage_angle: f64) -> f64 {
    let kb = ball_constant_by_hand(b);
    let delta0 = preload_deflection_by_hand(b);
    let (sa, ca) = (b.contact_angle.sin(), b.contact_angle.cos());
    let mut energy = 0.0;
    for (_a, s, lambda) in stations_by_hand(b) {
        for j in 0..b.balls as usize {
            let phi = cage_angle + 2.0 * PI * j as f64 / b.balls as f64;
            let normal = [s * sa, ca * phi.cos(), ca * phi.sin(), lambda * phi.sin(), -lambda * phi.cos()];
            let delta = delta0 + (0..5).map(|i| normal[i] * q[i]).sum::<f64>();
            if delta > 0.0 {
                energy += 0.4 * kb * delta.powf(2.5);
            }
        }
    }
    energy
}

/// A small deterministic generator (SplitMix64), so random cases are the same on every run.
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [−1, 1).
    pub fn symmetric(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// The undamped natural frequencies [Hz, ascending] of the rigid rotor of docs/model.md §3 at α = 0
/// on a pair of diagonal stiffness (k_axial, k_radial, k_radial, k_tilt, k_tilt), in closed form. At
/// α = 0, S = (S_x, m_p r, 0): C couples z with θy (−S_x) and x, y with θz (−m_p r, S_x), so
/// det(K − λM) = 0 splits into the quadratic of {z, θy},
///   (k_r − λm)(k_t − λI₁) − λ² S_x² = 0,
/// and the cubic of {x, y, θz},
///   (k_a − λm)(k_r − λm)(k_t − λI₂) − λ² S_x² (k_a − λm) − λ² (m_p r)² (k_r − λm) = 0,
/// whose roots are found here by bisection between its sign changes.
pub fn modes_by_hand(p: &Parameters, k_axial: f64, k_radial: f64, k_tilt: f64) -> [f64; 5] {
    let r = rotor_by_hand(p);
    let (a, b, c) = (r.m * r.i1 - r.sx * r.sx, -(k_radial * r.i1 + k_tilt * r.m), k_radial * k_tilt);
    let root = (b * b - 4.0 * a * c).sqrt();
    let mut lambdas = vec![(-b - root) / (2.0 * a), (-b + root) / (2.0 * a)];
    let cubic = |l: f64| {
        (k_axial - l * r.m) * (k_radial - l * r.m) * (k_tilt - l * r.i2)
            - l * l * r.sx * r.sx * (k_axial - l * r.m)
            - l * l * r.u * r.u * (k_radial - l * r.m)
    };
    // Scan λ on a geometric grid up to beyond the largest root (the Gershgorin bound of M⁻¹K is far
    // above), bisecting each sign change.
    let top =
        1e3 * (k_axial.max(k_radial) / r.m).max(k_tilt / r.i1.min(r.i2)).max(k_tilt * r.m / (r.m * r.i2 - r.sx.powi(2) - r.u.powi(2)));
    let steps = 20_000;
    let at = |k: usize| top * 1e-12f64.powf(1.0 - k as f64 / steps as f64);
    for k in 0..steps {
        let (mut lo, mut hi) = (at(k), at(k + 1));
        if cubic(lo).signum() == cubic(hi).signum() {
            continue;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if cubic(mid).signum() == cubic(lo).signum() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lambdas.push(0.5 * (lo + hi));
    }
    assert_eq!(lambdas.len(), 5, "the cubic has three positive roots: {lambdas:?}");
    let mut f: Vec<f64> = lambdas.iter().map(|l| l.sqrt() / (2.0 * PI)).collect();
    f.sort_by(f64::total_cmp);
    [f[0], f[1], f[2], f[3], f[4]]
}
