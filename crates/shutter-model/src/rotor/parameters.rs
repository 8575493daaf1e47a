//! The model's parameter set: typed sections whose defaults are docs/model.md §10, read from TOML or JSON
//! (serde) and validated against one table of structured names (`bearing.preload`). That table is the
//! single source of truth for `--set` names, units, ranges and (later) the FMU's variables.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt;
use std::path::Path;

/// Duplex arrangement of the angular-contact pair (docs/model.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Arrangement {
    /// Back-to-back: contact lines diverge outward, large tilt stiffness.
    #[default]
    DB,
    /// Face-to-face: contact lines converge, small tilt stiffness.
    DF,
}

/// Which cage speed ratio to use (docs/model.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum CageFormula {
    /// Inner ring turning, outer ring fixed: κ_c = ½(1 − (D_b/D_m) cos α_c).
    #[default]
    Standard,
    /// The paper's eq. 20/28 as printed: κ_c = ½(1 + (D_b/D_m) cos α_c) (outer ring turning).
    Paper,
}

/// Time integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SolverMethod {
    /// Dormand–Prince 5(4) with error control and dense output.
    Adaptive,
    /// Classical fixed-step Runge–Kutta 4 (the paper's method), step `solver.max_step`.
    Rk4,
    /// RODAS4, an L-stable Rosenbrock method with the model's analytic Jacobian: steps set by the
    /// solution, not by the stiff, heavily damped bearing modes.
    Rosenbrock,
    /// Dormand–Prince while the bearing modes ring, RODAS4 where the solution lets it take the
    /// longer steps (numerics::switching): the fastest of the two as the run goes on.
    #[default]
    Automatic,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DriveParameters {
    pub speed: f64,
    pub start_time: f64,
    pub accel_time: f64,
    pub hold_time: f64,
    pub decel_time: f64,
    pub ripple_amplitude: f64,
    pub ripple_order: f64,
    pub ripple_phase: f64,
}

impl Default for DriveParameters {
    fn default() -> Self {
        Self {
            speed: 0.75,
            start_time: 0.1,
            accel_time: 0.01,
            hold_time: 2.0,
            decel_time: 0.01,
            ripple_amplitude: 0.0,
            ripple_order: 1.0,
            ripple_phase: 0.0,
        }
    }
}

/// The shaft part of the rotor (docs/model.md §3): shaft, hub and motor rotor, everything that turns
/// but the blade. Axisymmetric, its centre on the axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShaftParameters {
    /// m_s [kg].
    pub mass: f64,
    /// x_s: axial position of the part's centre of mass from O [m].
    pub center_x: f64,
    /// I_st: transverse inertia about the part's own centre [kg m²].
    pub inertia_transverse: f64,
    /// I_sp: polar inertia about the axis [kg m²].
    pub inertia_polar: f64,
}

impl Default for ShaftParameters {
    fn default() -> Self {
        Self { mass: 0.5, center_x: 0.0, inertia_transverse: 0.0076, inertia_polar: 0.004611 }
    }
}

/// The blade part (docs/model.md §3, §4): mass m_p with its centre at (d, r e(α)), and its own
/// inertia about that centre in the body axes (x, e, t).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BladeParameters {
    pub mass: f64,
    pub radius: f64,
    pub axial_offset: f64,
    /// J_bx: about the axis direction through the blade's centre [kg m²].
    pub inertia_axial: f64,
    /// J_be: about the blade's radial direction e(α) through its centre [kg m²].
    pub inertia_radial: f64,
    /// J_bt: about the blade's normal t(α) through its centre [kg m²].
    pub inertia_normal: f64,
}

impl Default for BladeParameters {
    fn default() -> Self {
        Self { mass: 1.0, radius: 0.117, axial_offset: 0.170, inertia_axial: 0.0, inertia_radial: 0.0, inertia_normal: 0.004511 }
    }
}

/// The rotor composed from its parts, about O (docs/model.md §3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorComposition {
    /// m = m_s + m_p [kg].
    pub mass_kg: f64,
    /// S_x = m_s x_s + m_p d: the axial first moment [kg m].
    pub first_moment_x_kg_m: f64,
    /// m_p r: the magnitude of the radial first moment, along e(α) [kg m].
    pub first_moment_radial_kg_m: f64,
    /// I₁ = I_st + m_s x_s² + J_be + m_p d², about e(α) through O [kg m²].
    pub inertia_radial: f64,
    /// I₂ = I_st + m_s x_s² + J_bt + m_p (d² + r²), about t(α) through O [kg m²].
    pub inertia_normal: f64,
    /// I_p = I_sp + J_bx + m_p r² [kg m²].
    pub inertia_polar: f64,
}

impl RotorComposition {
    /// The first moment S(α) = (S_x, m_p r cos α, m_p r sin α) [kg m].
    pub fn first_moment(&self, angle: f64) -> [f64; 3] {
        let (s, c) = angle.sin_cos();
        [self.first_moment_x_kg_m, self.first_moment_radial_kg_m * c, self.first_moment_radial_kg_m * s]
    }

    /// The tilt inertias about the centre of mass along e(α) and t(α), the principal values of
    /// J − CᵀC/m (docs/model.md §3): I₁ − S_x²/m and I₂ − (S_x² + (m_p r)²)/m. They do not turn
    /// with α, since S's radial part turns with the blade [kg m²].
    pub fn tilt_inertia_about_center(&self) -> [f64; 2] {
        let (sx, sr, m) = (self.first_moment_x_kg_m, self.first_moment_radial_kg_m, self.mass_kg);
        [self.inertia_radial - sx * sx / m, self.inertia_normal - (sx * sx + sr * sr) / m]
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BearingParameters {
    pub balls: u32,
    pub ball_diameter: f64,
    pub pitch_diameter: f64,
    pub contact_angle: f64,
    pub inner_conformity: f64,
    pub outer_conformity: f64,
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
    pub hertz_constant: f64,
    pub preload: f64,
    pub span: f64,
    pub arrangement: Arrangement,
    pub contact_damping: f64,
    pub cage_imbalance: f64,
    pub cage_formula: CageFormula,
}

impl BearingParameters {
    /// γ = (D_b/D_m)·cos α_c: the ball diameter over the pitch diameter, seen along the contact line
    /// (docs/model.md §2). The race radii, the cage ratio and the ball-pass frequencies all use it.
    pub fn gamma(&self) -> f64 {
        self.ball_diameter * self.contact_angle.cos() / self.pitch_diameter
    }
}

impl Default for BearingParameters {
    fn default() -> Self {
        Self {
            balls: 10,
            ball_diameter: 4.7625e-3,
            pitch_diameter: 18e-3,
            contact_angle: 15f64.to_radians(),
            inner_conformity: 0.52,
            outer_conformity: 0.53,
            youngs_modulus: 208e9,
            poisson_ratio: 0.3,
            hertz_constant: 0.0,
            preload: 50.0,
            span: 0.020,
            arrangement: Arrangement::DB,
            contact_damping: 1.38e3,
            cage_imbalance: 1e-7,
            cage_formula: CageFormula::Standard,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct MountParameters {
    pub axial_stiffness: f64,
    pub radial_stiffness: f64,
    pub tilt_stiffness: f64,
    pub axial_damping: f64,
    pub radial_damping: f64,
    pub tilt_damping: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct PlateParameters {
    pub offset_x: f64,
    pub offset_y: f64,
    pub offset_z: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct EnvironmentParameters {
    pub gravity_x: f64,
    pub gravity_y: f64,
    pub gravity_z: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct InitialParameters {
    pub angle: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverParameters {
    pub method: SolverMethod,
    pub tolerance: f64,
    pub max_step: f64,
}

impl Default for SolverParameters {
    fn default() -> Self {
        // Dormand–Prince is stability-limited near 0.24 ms by the radial modes while they ring; where
        // they have decayed the automatic method hands over to RODAS4, whose steps follow the
        // solution: 0.1 s leaves them free. 1e-9 keeps plate forces within 3e-6 of their peak
        // against a 1e-12 reference on the long stroke and at constant speed (docs/solvers.md).
        Self { method: SolverMethod::Automatic, tolerance: 1e-9, max_step: 0.1 }
    }
}

/// Every parameter of the model; `Default` is the embedded reference set of docs/model.md §10.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Parameters {
    pub drive: DriveParameters,
    pub shaft: ShaftParameters,
    pub blade: BladeParameters,
    pub bearing: BearingParameters,
    pub mount: MountParameters,
    pub plate: PlateParameters,
    pub environment: EnvironmentParameters,
    pub initial: InitialParameters,
    pub solver: SolverParameters,
}

/// A parameter problem, always naming the parameter (or file) and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParameterError {
    #[error("unknown parameter '{name}'{} (run `shutter-fmu params` for the list)", did_you_mean(.suggestion))]
    Unknown { name: String, suggestion: Option<&'static str> },
    #[error("parameter '{name}' is no more: the rotor is composed from its parts (docs/model.md §3); set {replacement} instead")]
    Replaced { name: String, replacement: &'static str },
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    OutOfRange { name: &'static str, value: String, allowed: String },
    #[error("{name}: cannot read '{text}' as {expected}")]
    Malformed { name: String, text: String, expected: String },
    #[error("{0}")]
    Inconsistent(String),
    #[error("{path}: {message}")]
    File { path: String, message: String },
}

fn did_you_mean(suggestion: &Option<&'static str>) -> String {
    suggestion.map(|s| format!(": did you mean {s}?")).unwrap_or_default()
}

/// The name among `candidates` a mistyped `name` most likely meant: the same but for case, or
/// within a few edits (a third of the name's length, at most 3), or, for a name without a section,
/// the one parameter of that name in some section.
pub fn closest_name(name: &str, candidates: impl Iterator<Item = &'static str> + Clone) -> Option<&'static str> {
    let lower = name.to_lowercase();
    if let Some(same) = candidates.clone().find(|c| c.to_lowercase() == lower) {
        return Some(same);
    }
    if !name.contains('.') {
        let mut by_key = candidates.clone().filter(|c| c.rsplit('.').next().is_some_and(|key| key.eq_ignore_ascii_case(name)));
        if let (Some(only), None) = (by_key.next(), by_key.next()) {
            return Some(only);
        }
    }
    let allowed = (name.chars().count() / 3).clamp(1, 3);
    candidates
        .map(|c| (strsim::damerau_levenshtein(&lower, &c.to_lowercase()), c))
        .filter(|(distance, _)| *distance <= allowed)
        .min_by_key(|(distance, _)| *distance)
        .map(|(_, c)| c)
}

/// What kind of value a parameter holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ValueKind {
    Real,
    Integer,
    /// One of a few labels, stored as its index (0, 1, …) where a number is needed.
    Choice(&'static [&'static str]),
}

/// One end of an allowed range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    Unbounded,
    Inclusive(f64),
    Exclusive(f64),
}

/// One row of the parameter table.
#[derive(Clone, Copy)]
pub struct ParameterSpec {
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
    pub kind: ValueKind,
    pub min: Bound,
    pub max: Bound,
    pub get: fn(&Parameters) -> f64,
    pub set: fn(&mut Parameters, f64),
}

impl fmt::Debug for ParameterSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ParameterSpec").field("name", &self.name).field("unit", &self.unit).finish()
    }
}

impl ParameterSpec {
    /// Human-readable allowed range, e.g. "0 < value < 1.5708".
    pub fn allowed(&self) -> String {
        if let ValueKind::Choice(labels) = self.kind {
            let options: Vec<String> = labels.iter().enumerate().map(|(i, l)| format!("{l} ({i})")).collect();
            return format!("one of {}", options.join(", "));
        }
        let lower = match self.min {
            Bound::Unbounded => String::new(),
            Bound::Inclusive(v) => format!("{v} ≤ "),
            Bound::Exclusive(v) => format!("{v} < "),
        };
        let upper = match self.max {
            Bound::Unbounded => String::new(),
            Bound::Inclusive(v) => format!(" ≤ {v}"),
            Bound::Exclusive(v) => format!(" < {v}"),
        };
        let integer = if self.kind == ValueKind::Integer { "integer " } else { "" };
        if lower.is_empty() && upper.is_empty() {
            format!("any finite {integer}value")
        } else {
            format!("{lower}{integer}value{upper}")
        }
    }

    /// Whether `value` is admissible for this parameter on its own (no cross-checks).
    pub fn admits(&self, value: f64) -> bool {
        if !value.is_finite() {
            return false;
        }
        match self.kind {
            ValueKind::Choice(labels) => return value >= 0.0 && value.fract() == 0.0 && (value as usize) < labels.len(),
            ValueKind::Integer if value.fract() != 0.0 => return false,
            _ => {}
        }
        let above = match self.min {
            Bound::Unbounded => true,
            Bound::Inclusive(m) => value >= m,
            Bound::Exclusive(m) => value > m,
        };
        let below = match self.max {
            Bound::Unbounded => true,
            Bound::Inclusive(m) => value <= m,
            Bound::Exclusive(m) => value < m,
        };
        above && below
    }

    /// Reads a value as written on a command line or in a start value: a number, or a choice's label.
    pub fn parse(&self, text: &str) -> Result<f64, ParameterError> {
        let text = text.trim();
        if let ValueKind::Choice(labels) = self.kind {
            if let Some(i) = labels.iter().position(|l| l.eq_ignore_ascii_case(text)) {
                return Ok(i as f64);
            }
        }
        text.parse::<f64>().map_err(|_| self.malformed(text))
    }

    /// The error for a value that is not of this parameter's kind: what it takes, in which unit.
    pub fn malformed(&self, text: &str) -> ParameterError {
        let unit = match self.unit {
            "" | "1" => String::new(),
            unit => format!(" [{unit}]"),
        };
        ParameterError::Malformed {
            name: self.name.to_string(),
            text: text.to_string(),
            expected: match self.kind {
                ValueKind::Real => format!("a number{unit}, allowed {}", self.allowed()),
                ValueKind::Integer => format!("an integer{unit}, allowed {}", self.allowed()),
                ValueKind::Choice(labels) => format!("one of {}", labels.join(", ")),
            },
        }
    }

    /// Displays a stored value the way a user would write it (labels for choices).
    pub fn format(&self, value: f64) -> String {
        match self.kind {
            ValueKind::Choice(labels) => labels.get(value as usize).copied().unwrap_or("?").to_string(),
            ValueKind::Integer => format!("{}", value as i64),
            ValueKind::Real => format!("{value}"),
        }
    }

    fn check(&self, value: f64) -> Result<(), ParameterError> {
        if self.admits(value) {
            Ok(())
        } else {
            Err(ParameterError::OutOfRange { name: self.name, value: format!("{value}"), allowed: self.allowed() })
        }
    }
}

const ARRANGEMENTS: &[&str] = &["DB", "DF"];
const CAGE_FORMULAS: &[&str] = &["standard", "paper"];
const SOLVER_METHODS: &[&str] = &["adaptive", "rk4", "rosenbrock", "automatic"];

use Bound::{Exclusive as Ex, Inclusive as In, Unbounded as Any};

macro_rules! real {
    ($sec:ident . $field:ident, $unit:expr, $min:expr, $max:expr, $desc:expr) => {
        ParameterSpec {
            name: concat!(stringify!($sec), ".", stringify!($field)),
            unit: $unit,
            description: $desc,
            kind: ValueKind::Real,
            min: $min,
            max: $max,
            get: |p| p.$sec.$field,
            set: |p, v| p.$sec.$field = v,
        }
    };
}

/// The parameter table, in the order of docs/model.md. Every structured name a user can set.
pub static PARAMETER_TABLE: &[ParameterSpec] = &[
    real!(drive.speed, "rad/s", In(-50.0), In(50.0), "set speed ω_set of the built-in trapezoid stroke (and of `--profile constant`)"),
    real!(drive.start_time, "s", In(0.0), In(1e6), "time t₀ at which the trapezoid stroke starts"),
    real!(drive.accel_time, "s", Ex(0.0), In(1e3), "ramp-up time t_acc of the trapezoid"),
    real!(drive.hold_time, "s", In(0.0), In(1e6), "constant-speed time t_hold of the trapezoid"),
    real!(drive.decel_time, "s", Ex(0.0), In(1e3), "ramp-down time t_dec of the trapezoid"),
    real!(drive.ripple_amplitude, "1", In(0.0), Ex(1.0), "relative speed ripple ε of the drive"),
    real!(drive.ripple_order, "1", Ex(0.0), In(1e3), "ripple order n_r (cycles per shaft revolution)"),
    real!(drive.ripple_phase, "rad", In(-1e3), In(1e3), "ripple phase ψ_r"),
    real!(shaft.mass, "kg", Ex(0.0), In(1e4), "mass m_s of the shaft part (shaft, hub, motor rotor: all that turns but the blade)"),
    real!(shaft.center_x, "m", In(-10.0), In(10.0), "axial position x_s of the shaft part's centre of mass from O"),
    real!(shaft.inertia_transverse, "kg.m2", Ex(0.0), In(1e4), "transverse inertia I_st of the shaft part about its own centre"),
    real!(shaft.inertia_polar, "kg.m2", In(0.0), In(1e4), "polar inertia I_sp of the shaft part about the shaft axis"),
    real!(blade.mass, "kg", In(0.0), In(1e4), "blade mass m_p (its centre at axial offset d, radius r)"),
    real!(blade.radius, "m", In(0.0), In(10.0), "radial eccentricity r of the blade's mass centre"),
    real!(blade.axial_offset, "m", In(-10.0), In(10.0), "axial offset d of the blade's mass centre from O"),
    real!(blade.inertia_axial, "kg.m2", In(0.0), In(1e4), "blade's own inertia J_bx about the axis direction through its centre"),
    real!(blade.inertia_radial, "kg.m2", In(0.0), In(1e4), "blade's own inertia J_be about its radial direction e(α) through its centre"),
    real!(blade.inertia_normal, "kg.m2", In(0.0), In(1e4), "blade's own inertia J_bt about its normal t(α) through its centre"),
    ParameterSpec {
        name: "bearing.balls",
        unit: "1",
        description: "number of balls Z per bearing",
        kind: ValueKind::Integer,
        min: In(3.0),
        max: In(200.0),
        get: |p| p.bearing.balls as f64,
        set: |p, v| p.bearing.balls = v as u32,
    },
    real!(bearing.ball_diameter, "m", Ex(0.0), In(1.0), "ball diameter D_b"),
    real!(bearing.pitch_diameter, "m", Ex(0.0), In(10.0), "pitch diameter D_m"),
    real!(bearing.contact_angle, "rad", Ex(0.0), Ex(PI / 2.0), "nominal contact angle α_c"),
    real!(bearing.inner_conformity, "1", Ex(0.5), In(1.0), "inner groove conformity f_i = groove radius / D_b"),
    real!(bearing.outer_conformity, "1", Ex(0.5), In(1.0), "outer groove conformity f_o = groove radius / D_b"),
    real!(bearing.youngs_modulus, "Pa", Ex(0.0), In(1e13), "Young's modulus E of balls and races"),
    real!(bearing.poisson_ratio, "1", In(0.0), Ex(0.5), "Poisson's ratio ν of balls and races"),
    real!(bearing.hertz_constant, "N/m1.5", In(0.0), In(1e15), "ball Hertz constant K_b; 0 derives it from the geometry (Brewe–Hamrock)"),
    real!(bearing.preload, "N", Ex(0.0), In(1e6), "axial preload F_pre carried by each bearing of the pair"),
    real!(bearing.span, "m", In(0.0), In(10.0), "distance L between the two bearing stations"),
    ParameterSpec {
        name: "bearing.arrangement",
        unit: "",
        description: "duplex arrangement: DB back-to-back, DF face-to-face",
        kind: ValueKind::Choice(ARRANGEMENTS),
        min: Any,
        max: Any,
        get: |p| p.bearing.arrangement as u8 as f64,
        set: |p, v| p.bearing.arrangement = if v == 1.0 { Arrangement::DF } else { Arrangement::DB },
    },
    real!(bearing.contact_damping, "N.s/m", In(0.0), In(1e9), "contact damping c_b per ball along its contact normal"),
    real!(bearing.cage_imbalance, "kg.m", In(0.0), In(1.0), "cage imbalance U_b per bearing"),
    ParameterSpec {
        name: "bearing.cage_formula",
        unit: "",
        description: "cage speed ratio: standard ½(1 − γ) (inner ring turning) or the paper's ½(1 + γ)",
        kind: ValueKind::Choice(CAGE_FORMULAS),
        min: Any,
        max: Any,
        get: |p| p.bearing.cage_formula as u8 as f64,
        set: |p, v| p.bearing.cage_formula = if v == 1.0 { CageFormula::Paper } else { CageFormula::Standard },
    },
    real!(mount.axial_stiffness, "N/m", In(0.0), In(1e13), "optional linear axial mount stiffness, parallel to the bearings"),
    real!(mount.radial_stiffness, "N/m", In(0.0), In(1e13), "optional linear radial mount stiffness (each of y, z)"),
    real!(mount.tilt_stiffness, "N.m/rad", In(0.0), In(1e13), "optional linear tilt mount stiffness (each of θy, θz)"),
    real!(mount.axial_damping, "N.s/m", In(0.0), In(1e9), "optional linear axial mount damping"),
    real!(mount.radial_damping, "N.s/m", In(0.0), In(1e9), "optional linear radial mount damping"),
    real!(mount.tilt_damping, "N.m.s/rad", In(0.0), In(1e9), "optional linear tilt mount damping"),
    real!(plate.offset_x, "m", In(-100.0), In(100.0), "x of the force plate's reference point P relative to O"),
    real!(plate.offset_y, "m", In(-100.0), In(100.0), "y of the force plate's reference point P relative to O"),
    real!(plate.offset_z, "m", In(-100.0), In(100.0), "z of the force plate's reference point P relative to O"),
    real!(environment.gravity_x, "m/s2", In(-100.0), In(100.0), "gravity along x (0 in orbit; ground tests)"),
    real!(environment.gravity_y, "m/s2", In(-100.0), In(100.0), "gravity along y"),
    real!(environment.gravity_z, "m/s2", In(-100.0), In(100.0), "gravity along z"),
    real!(initial.angle, "rad", In(-1e3), In(1e3), "initial shaft angle α₀ (blade along e(α₀))"),
    ParameterSpec {
        name: "solver.method",
        unit: "",
        description: "time integration: adaptive Dormand–Prince 5(4), fixed-step classical RK4, the stiff Rosenbrock method RODAS4, or automatic (Dormand–Prince while the bearing modes ring, RODAS4 where it takes longer steps)",
        kind: ValueKind::Choice(SOLVER_METHODS),
        min: Any,
        max: Any,
        get: |p| p.solver.method as u8 as f64,
        set: |p, v| {
            p.solver.method = match v as u8 {
                1 => SolverMethod::Rk4,
                2 => SolverMethod::Rosenbrock,
                3 => SolverMethod::Automatic,
                _ => SolverMethod::Adaptive,
            }
        },
    },
    real!(
        solver.tolerance,
        "1",
        In(1e-13),
        In(1e-2),
        "relative error tolerance of the adaptive solvers (on states scaled by the preload deflection)"
    ),
    real!(solver.max_step, "s", In(1e-8), In(1.0), "largest step of the adaptive solvers; the fixed step of RK4"),
];

/// Parameters that are no more, and what replaced them: the rotor's totals gave way to its parts
/// (docs/model.md §3), of which the totals are composed (the FMU publishes them as `derived.*`).
pub static RENAMED_PARAMETERS: &[(&str, &str)] = &[
    ("rotor.mass", "shaft.mass and blade.mass (their sum is derived.rotor_mass)"),
    (
        "rotor.inertia_radial",
        "shaft.inertia_transverse, shaft.mass, shaft.center_x, blade.inertia_radial, blade.mass and blade.axial_offset \
         (the composed I₁ is derived.inertia_radial)",
    ),
    (
        "rotor.inertia_normal",
        "shaft.inertia_transverse, shaft.mass, shaft.center_x, blade.inertia_normal, blade.mass, blade.axial_offset and \
         blade.radius (the composed I₂ is derived.inertia_normal)",
    ),
    (
        "rotor.inertia_polar",
        "shaft.inertia_polar, blade.inertia_axial, blade.mass and blade.radius (the composed I_p is derived.inertia_polar)",
    ),
];

/// What replaced a parameter that is no more, if `name` is one.
pub fn renamed_parameter(name: &str) -> Option<&'static str> {
    RENAMED_PARAMETERS.iter().find(|(old, _)| old.eq_ignore_ascii_case(name)).map(|(_, new)| *new)
}

/// Looks a parameter up by its structured name.
pub fn find_parameter(name: &str) -> Result<&'static ParameterSpec, ParameterError> {
    PARAMETER_TABLE.iter().find(|s| s.name == name).ok_or_else(|| match renamed_parameter(name) {
        Some(replacement) => ParameterError::Replaced { name: name.to_string(), replacement },
        None => ParameterError::Unknown { name: name.to_string(), suggestion: closest_name(name, PARAMETER_TABLE.iter().map(|s| s.name)) },
    })
}

impl Parameters {
    /// The rotor composed from its parts about O (docs/model.md §3).
    pub fn rotor(&self) -> RotorComposition {
        let (s, b) = (&self.shaft, &self.blade);
        let shaft_tilt = s.inertia_transverse + s.mass * s.center_x * s.center_x;
        let blade_axial = b.mass * b.axial_offset * b.axial_offset;
        let blade_radial = b.mass * b.radius * b.radius;
        RotorComposition {
            mass_kg: s.mass + b.mass,
            first_moment_x_kg_m: s.mass * s.center_x + b.mass * b.axial_offset,
            first_moment_radial_kg_m: b.mass * b.radius,
            inertia_radial: shaft_tilt + b.inertia_radial + blade_axial,
            inertia_normal: shaft_tilt + b.inertia_normal + blade_axial + blade_radial,
            inertia_polar: s.inertia_polar + b.inertia_axial + blade_radial,
        }
    }

    /// Value of a parameter by structured name (choices as their index).
    pub fn get(&self, name: &str) -> Result<f64, ParameterError> {
        Ok((find_parameter(name)?.get)(self))
    }

    /// Sets a parameter by structured name, checking its own range (cross-checks are in `validate`).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ParameterError> {
        let spec = find_parameter(name)?;
        spec.check(value)?;
        (spec.set)(self, value);
        Ok(())
    }

    /// Applies `name=value` as written on a command line.
    pub fn apply_assignment(&mut self, assignment: &str) -> Result<(), ParameterError> {
        let (name, text) = assignment.split_once('=').ok_or_else(|| ParameterError::Malformed {
            name: assignment.to_string(),
            text: assignment.to_string(),
            expected: "name=value".to_string(),
        })?;
        let spec = find_parameter(name.trim())?;
        let value = spec.parse(text)?;
        self.set(spec.name, value)
    }

    /// Checks every parameter's range and the relations between them.
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.check_ranges()?;
        let b = &self.bearing;
        if b.ball_diameter >= b.pitch_diameter {
            return Err(ParameterError::Inconsistent(format!(
                "bearing.ball_diameter = {} must be smaller than bearing.pitch_diameter = {}",
                b.ball_diameter, b.pitch_diameter
            )));
        }
        // The tilt inertias about the centre of mass (the Schur complement the equations of motion
        // solve) must be resolvable in floating point.
        let r = self.rotor();
        let about_center = r.tilt_inertia_about_center();
        if about_center.iter().any(|i| !(*i > 1e-9 * r.inertia_radial.max(r.inertia_normal))) {
            return Err(ParameterError::Inconsistent(format!(
                "the rotor's tilt inertias about its centre of mass ({:.3e}, {:.3e} kg m², composed from shaft.* and \
                 blade.*) are not resolvable against its inertias about O ({:.3e}, {:.3e} kg m²): raise \
                 shaft.inertia_transverse or shaft.mass",
                about_center[0], about_center[1], r.inertia_radial, r.inertia_normal
            )));
        }
        // Two balls may not overlap on the pitch circle: Z·D_b < π·D_m.
        if b.balls as f64 * b.ball_diameter >= PI * b.pitch_diameter {
            return Err(ParameterError::Inconsistent(format!(
                "bearing.balls = {} balls of bearing.ball_diameter = {} m do not fit on a pitch circle of \
                 bearing.pitch_diameter = {} m (need Z·D_b < π·D_m)",
                b.balls, b.ball_diameter, b.pitch_diameter
            )));
        }
        Ok(())
    }

    /// Checks every parameter's own range only: a set being edited one value at a time may break
    /// the relations between parameters on the way (they are checked when it is used).
    pub fn check_ranges(&self) -> Result<(), ParameterError> {
        for spec in PARAMETER_TABLE {
            spec.check((spec.get)(self))?;
        }
        Ok(())
    }

    /// Reads a TOML (`.toml`) or JSON (`.json`) parameter file; absent entries keep their defaults.
    /// Each entry is read through the parameter table, as a `--set` is: a name is checked (with a
    /// suggestion for a near miss), and a value gets the parameter's own kind, unit and range.
    pub fn from_file(path: &Path) -> Result<Self, ParameterError> {
        let file_error = |message: String| ParameterError::File { path: path.display().to_string(), message };
        let text = std::fs::read_to_string(path).map_err(|e| file_error(e.to_string()))?;
        let extension = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        let sections: Vec<(String, FileValue)> = match extension {
            "toml" => {
                let table: toml::Table = toml::from_str(&text).map_err(|e| file_error(one_line(&e.to_string())))?;
                table.into_iter().map(|(k, v)| (k, FileValue::from(v))).collect()
            }
            "json" => match serde_json::from_str(&text).map_err(|e| file_error(e.to_string()))? {
                serde_json::Value::Object(map) => map.into_iter().map(|(k, v)| (k, FileValue::from(v))).collect(),
                _ => return Err(file_error("expected an object of sections, like {\"bearing\": {\"preload\": 50}}".into())),
            },
            other => return Err(file_error(format!("unsupported extension '{other}': allowed .toml or .json"))),
        };
        let mut params = Parameters::default();
        for (section, entries) in sections {
            let FileValue::Section(entries) = entries else {
                return Err(file_error(format!("'{section}' is not a section: write [{section}] and then name = value lines")));
            };
            // A section of names that are no more ([rotor]) names what replaced its first entry.
            if let Some(gone) = entries.iter().map(|(key, _)| format!("{section}.{key}")).find(|name| renamed_parameter(name).is_some()) {
                return Err(file_error(find_parameter(&gone).expect_err("a replaced name is in no table").to_string()));
            }
            if !PARAMETER_TABLE.iter().any(|s| s.name.split('.').next() == Some(section.as_str())) {
                let sections = PARAMETER_TABLE.iter().map(|s| s.name.split('.').next().unwrap_or(s.name));
                let hint = closest_name(&section, sections).map(|s| format!(": did you mean [{s}]?")).unwrap_or_default();
                return Err(file_error(format!("unknown section [{section}]{hint}")));
            }
            for (key, value) in entries {
                let spec = find_parameter(&format!("{section}.{key}")).map_err(|e| file_error(e.to_string()))?;
                let number = match value {
                    FileValue::Number(x) => Ok(x),
                    FileValue::Text(text) => spec.parse(&text),
                    FileValue::Other(text) => Err(spec.malformed(&text)),
                    FileValue::Section(_) => Err(spec.malformed("a section")),
                }
                .map_err(|e| file_error(e.to_string()))?;
                params.set(spec.name, number).map_err(|e| file_error(e.to_string()))?;
            }
        }
        params.validate().map_err(|e| file_error(e.to_string()))?;
        Ok(params)
    }

    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("parameters always serialise to TOML")
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("parameters always serialise to JSON")
    }
}

/// A value of a parameter file, TOML's or JSON's, as far as parameters care.
enum FileValue {
    Number(f64),
    /// A label (`arrangement = "DF"`), or a number written as text.
    Text(String),
    Section(Vec<(String, FileValue)>),
    /// Anything else (a boolean, a list, a date), as written.
    Other(String),
}

impl From<toml::Value> for FileValue {
    fn from(value: toml::Value) -> Self {
        match value {
            toml::Value::Float(x) => Self::Number(x),
            toml::Value::Integer(i) => Self::Number(i as f64),
            toml::Value::String(text) => Self::Text(text),
            toml::Value::Table(table) => Self::Section(table.into_iter().map(|(k, v)| (k, v.into())).collect()),
            other => Self::Other(other.to_string()),
        }
    }
}

impl From<serde_json::Value> for FileValue {
    fn from(value: serde_json::Value) -> Self {
        match value {
            serde_json::Value::Number(n) => n.as_f64().map_or_else(|| Self::Other(n.to_string()), Self::Number),
            serde_json::Value::String(text) => Self::Text(text),
            serde_json::Value::Object(map) => Self::Section(map.into_iter().map(|(k, v)| (k, v.into())).collect()),
            other => Self::Other(other.to_string()),
        }
    }
}

fn one_line(message: &str) -> String {
    message.split_whitespace().collect::<Vec<_>>().join(" ")
}
