//! The telescope pointing model as an FMI 2.0 Co-Simulation slave (`TelescopePointing`): the six mount
//! loads in, line of sight, exposure jitter and PSF figures out. Its variable table is built from
//! [`PointingParameters`]: four mode slots of structured parameters (`mode[1].frequency` …).

use crate::real;
use crate::table::{model_entry_points, Definition, Interface, Row};
use fmi_slave::{Slave, Snapshot, StepFailure, VariableType};
use serde::{Deserialize, Serialize};
use shutter_model::pointing::{PointingModel, PointingParameters, PointingSnapshot, LOAD_NAMES, MAX_FREQUENCY_HZ, MIN_FREQUENCY_HZ};
use std::any::Any;

pub const MODEL_IDENTIFIER: &str = "TelescopePointing";

/// Mode slots in the interface (FMI 2.0 variable tables are fixed; unused modes get zero gains).
pub const MODE_SLOTS: usize = 4;

#[derive(Debug, Clone, Copy, PartialEq)]
enum ModeField {
    Frequency,
    DampingRatio,
    InputGain(usize),
    LosGain(usize),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Scalar {
    ExposureStart,
    ExposureDuration,
    OpticsRee80,
    BudgetRee80,
    BudgetEllipticity,
}

/// The outputs, in the order of [`PointingSlave::figures`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum Output {
    LosX,
    LosY,
    RmsX,
    RmsY,
    Ree80,
    Ellipticity,
    Ree80Ok,
    EllipticityOk,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    Load(usize),
    Output(Output),
    Mode(usize, ModeField),
    Scalar(Scalar),
}

fn mode_value(p: &PointingParameters, k: usize, f: ModeField) -> f64 {
    match p.modes.get(k) {
        None => 0.0,
        Some(m) => match f {
            ModeField::Frequency => m.frequency_hz,
            ModeField::DampingRatio => m.damping_ratio,
            ModeField::InputGain(j) => m.input_gain[j],
            ModeField::LosGain(j) => m.los_gain[j],
        },
    }
}

fn scalar_value(p: &PointingParameters, s: Scalar) -> f64 {
    match s {
        Scalar::ExposureStart => p.exposure_start_s,
        Scalar::ExposureDuration => p.exposure_duration_s,
        Scalar::OpticsRee80 => p.optics_ree80_arcsec,
        Scalar::BudgetRee80 => p.budget_ree80_arcsec,
        Scalar::BudgetEllipticity => p.budget_ellipticity,
    }
}

/// The default parameters in the interface's shape: exactly MODE_SLOTS modes.
fn slotted_defaults() -> PointingParameters {
    let mut p = PointingParameters::default();
    p.modes.truncate(MODE_SLOTS);
    while p.modes.len() < MODE_SLOTS {
        let mut unused = p.modes[0].clone();
        unused.input_gain = [0.0; 6];
        unused.los_gain = [0.0; 2];
        p.modes.push(unused);
    }
    p
}

/// The pointing model's interface: the six loads in, the LOS, jitter and PSF outputs, the mode slots
/// and the exposure, optics and budget parameters, in that value-reference order.
static INTERFACE: Interface<Role> = Interface::new(definition);

fn definition() -> Definition<Role> {
    let d = slotted_defaults();
    let mut rows = Vec::new();
    for (j, name) in LOAD_NAMES.iter().enumerate() {
        let unit = if j < 3 { "N" } else { "N.m" };
        rows.push(Row::input(
            Role::Load(j),
            *name,
            format!("shutter mount load {name} (connect the shutter FMU's output {name})"),
            real(unit, None, None, None, Some(0.0)),
        ));
    }
    let outputs = [
        (Output::LosX, "los.x", "arcsec", "line-of-sight error about x"),
        (Output::LosY, "los.y", "arcsec", "line-of-sight error about y"),
        (Output::RmsX, "jitter.rms_x", "arcsec", "RMS of los.x about its mean over the exposure so far"),
        (Output::RmsY, "jitter.rms_y", "arcsec", "RMS of los.y about its mean over the exposure so far"),
        (
            Output::Ree80,
            "psf.ree80",
            "arcsec",
            "80 % encircled-energy radius of the optical PSF blurred by the jitter (elliptical Gaussian, exact)",
        ),
        (Output::Ellipticity, "psf.ellipticity", "1", "(a² − b²)/(a² + b²) of the combined PSF second moments"),
    ];
    for (o, name, unit, description) in outputs {
        rows.push(Row::output(Role::Output(o), name, description, real(unit, None, None, None, None), vec![]));
    }
    for (o, name, description) in [
        (Output::Ree80Ok, "psf.ree80_ok", "psf.ree80 ≤ budget.ree80"),
        (Output::EllipticityOk, "psf.ellipticity_ok", "psf.ellipticity ≤ budget.ellipticity"),
    ] {
        rows.push(Row::output(Role::Output(o), name, description, VariableType::Boolean { start: None }, vec![]));
    }
    for k in 0..MODE_SLOTS {
        let mut fields = vec![
            (ModeField::Frequency, "frequency".to_string(), "Hz", "natural frequency", Some(MIN_FREQUENCY_HZ), Some(MAX_FREQUENCY_HZ)),
            (ModeField::DampingRatio, "damping_ratio".to_string(), "1", "modal damping ratio (underdamped)", Some(0.0), Some(1.0)),
        ];
        for (j, load) in LOAD_NAMES.iter().enumerate() {
            fields.push((ModeField::InputGain(j), format!("input_gain_{load}"), "", "modal force per unit load (b)", None, None));
        }
        fields.push((ModeField::LosGain(0), "los_gain_x".into(), "", "LOS x per unit modal coordinate (C) [arcsec]", None, None));
        fields.push((ModeField::LosGain(1), "los_gain_y".into(), "", "LOS y per unit modal coordinate (C) [arcsec]", None, None));
        for (field, suffix, unit, description, min, max) in fields {
            rows.push(Row::parameter(
                Role::Mode(k, field),
                format!("mode[{}].{suffix}", k + 1),
                format!("mode {}: {description}", k + 1),
                real(unit, None, min, max, Some(mode_value(&d, k, field))),
            ));
        }
    }
    let scalars = [
        (Scalar::ExposureStart, "exposure.start", "s", "start of the exposure window"),
        (Scalar::ExposureDuration, "exposure.duration", "s", "length of the exposure window"),
        (Scalar::OpticsRee80, "optics.ree80", "arcsec", "R_EE80 of the optical PSF alone (circular Gaussian)"),
        (Scalar::BudgetRee80, "budget.ree80", "arcsec", "R_EE80 budget (the survey camera's 0.17 arcsec)"),
        (Scalar::BudgetEllipticity, "budget.ellipticity", "1", "PSF ellipticity budget (0.15)"),
    ];
    for (s, name, unit, description) in scalars {
        rows.push(Row::parameter(Role::Scalar(s), name, description, real(unit, None, Some(0.0), None, Some(scalar_value(&d, s)))));
    }
    Definition {
        identifier: MODEL_IDENTIFIER,
        description: "Modal line-of-sight model of a telescope driven by the shutter's mount loads: LOS jitter over an \
             exposure and the resulting PSF R_EE80 and ellipticity against their budgets. Default modes are \
             illustrative; replace them with modal data from a finite-element model",
        rows,
        stop_time_s: d.exposure_start_s + d.exposure_duration_s,
    }
}

model_entry_points!(INTERFACE, PointingSlave::new());

/// The instance's state: what fmi2GetFMUstate keeps in memory, and as JSON what a serialized FMU
/// state carries for the model.
#[derive(Clone, Serialize, Deserialize)]
struct SavedState {
    parameters: PointingParameters,
    loads: [f64; 6],
    slopes: [f64; 6],
    model: Option<PointingSnapshot>,
}

pub struct PointingSlave {
    parameters: PointingParameters,
    loads: [f64; 6],
    slopes: [f64; 6],
    model: Option<PointingModel>,
    /// Steps taken so far ([`Slave::work`]): the work of one is bounded by its quadrature panels.
    steps: u64,
    /// The outputs at the current communication point (the PSF figures cost a root search), made at
    /// their first read after a step, a parameter or a restored state changed them.
    figures: Option<[f64; OUTPUT_COUNT]>,
}

const OUTPUT_COUNT: usize = 8;

/// The field of a parameter row.
fn parameter_field(p: &mut PointingParameters, role: Role) -> Option<&mut f64> {
    Some(match role {
        Role::Mode(k, f) => {
            let m = &mut p.modes[k];
            match f {
                ModeField::Frequency => &mut m.frequency_hz,
                ModeField::DampingRatio => &mut m.damping_ratio,
                ModeField::InputGain(j) => &mut m.input_gain[j],
                ModeField::LosGain(j) => &mut m.los_gain[j],
            }
        }
        Role::Scalar(s) => match s {
            Scalar::ExposureStart => &mut p.exposure_start_s,
            Scalar::ExposureDuration => &mut p.exposure_duration_s,
            Scalar::OpticsRee80 => &mut p.optics_ree80_arcsec,
            Scalar::BudgetRee80 => &mut p.budget_ree80_arcsec,
            Scalar::BudgetEllipticity => &mut p.budget_ellipticity,
        },
        Role::Load(_) | Role::Output(_) => return None,
    })
}

impl PointingSlave {
    fn new() -> Self {
        Self { parameters: slotted_defaults(), loads: [0.0; 6], slopes: [0.0; 6], model: None, steps: 0, figures: None }
    }

    fn role(vr: u32) -> Result<Role, String> {
        INTERFACE.table().role(vr).copied().ok_or_else(|| format!("unknown value reference {vr}"))
    }

    fn output(&mut self, o: Output) -> Result<f64, String> {
        Ok(self.figures()?[o as usize])
    }

    /// Every output, in [`Output`]'s order: of the running model, or of a fresh one before
    /// initialisation ends.
    #[inline]
    fn figures(&mut self) -> Result<&[f64; OUTPUT_COUNT], String> {
        match self.figures {
            Some(ref figures) => Ok(figures),
            None => self.compute_figures(),
        }
    }

    #[inline(never)]
    #[cold]
    fn compute_figures(&mut self) -> Result<&[f64; OUTPUT_COUNT], String> {
        let fresh;
        let model = match &self.model {
            Some(m) => m,
            None => {
                fresh = PointingModel::new(&self.parameters).map_err(|e| e.to_string())?;
                &fresh
            }
        };
        let (los, jitter, psf) = (model.los_arcsec(), model.jitter(), model.psf());
        Ok(self.figures.insert([
            los[0],
            los[1],
            jitter.rms_x_arcsec,
            jitter.rms_y_arcsec,
            psf.ree80_arcsec,
            psf.ellipticity,
            psf.ree80_within_budget as u8 as f64,
            psf.ellipticity_within_budget as u8 as f64,
        ]))
    }

    /// A new load value without a new derivative is held over the step.
    #[inline]
    fn set_load(&mut self, j: usize, value: f64) {
        self.loads[j] = value;
        self.slopes[j] = 0.0;
    }

    fn saved_state(&self) -> SavedState {
        SavedState {
            parameters: self.parameters.clone(),
            loads: self.loads,
            slopes: self.slopes,
            model: self.model.as_ref().map(|m| m.snapshot()),
        }
    }

    /// Puts a state in place, reusing the running model when it has the same parameters (a state of
    /// this run); a refused state changes nothing.
    fn install(&mut self, saved: &SavedState) -> Result<(), String> {
        let reuse = self.model.is_some() && self.parameters == saved.parameters;
        let rebuilt = match &saved.model {
            Some(s) if !reuse => {
                let mut m = PointingModel::new(&saved.parameters).map_err(|e| e.to_string())?;
                m.restore(s).map_err(|e| e.to_string())?;
                Some(m)
            }
            _ => None,
        };
        if let (Some(s), None, Some(m)) = (&saved.model, &rebuilt, self.model.as_mut()) {
            m.restore(s).map_err(|e| e.to_string())?;
        }
        if saved.model.is_none() {
            self.model = None;
        } else if rebuilt.is_some() {
            self.model = rebuilt;
        }
        if self.parameters != saved.parameters {
            self.parameters = saved.parameters.clone();
        }
        self.loads = saved.loads;
        self.slopes = saved.slopes;
        self.figures = None;
        Ok(())
    }
}

impl Slave for PointingSlave {
    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        match Self::role(vr)? {
            Role::Load(j) => Ok(self.loads[j]),
            Role::Output(o) => self.output(o),
            Role::Mode(k, f) => Ok(mode_value(&self.parameters, k, f)),
            Role::Scalar(s) => Ok(scalar_value(&self.parameters, s)),
        }
    }

    /// Outputs already computed at this communication point are copied straight from the cache.
    fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), (usize, String)> {
        let table = INTERFACE.table();
        for (k, (vr, out)) in vrs.iter().zip(values.iter_mut()).enumerate() {
            *out = match (table.role(*vr), &self.figures) {
                (Some(Role::Output(o)), Some(figures)) => figures[*o as usize],
                _ => self.get_real(*vr).map_err(|m| (k, m))?,
            };
        }
        Ok(())
    }

    /// The loads, set at every communication point, are stored directly; the rest the per-value way.
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), (usize, String)> {
        let table = INTERFACE.table();
        for (k, (vr, value)) in vrs.iter().zip(values).enumerate() {
            match table.role(*vr) {
                Some(Role::Load(j)) => self.set_load(*j, *value),
                _ => self.set_real(*vr, *value).map_err(|m| (k, m))?,
            }
        }
        Ok(())
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        let role = Self::role(vr)?;
        if let Role::Load(j) = role {
            self.set_load(j, value);
            return Ok(());
        }
        let field = parameter_field(&mut self.parameters, role).ok_or_else(|| format!("value reference {vr} is an output"))?;
        let before = std::mem::replace(field, value);
        // Ranges are the model's: a violation is reported at once, naming the parameter, and the
        // value is not kept.
        if let Err(e) = self.parameters.validate() {
            *parameter_field(&mut self.parameters, role).expect("a parameter row") = before;
            return Err(e.to_string());
        }
        self.figures = None;
        Ok(())
    }

    fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        match Self::role(vr)? {
            Role::Output(o @ (Output::Ree80Ok | Output::EllipticityOk)) => Ok(self.output(o)? != 0.0),
            _ => Err(format!("value reference {vr} is not a Boolean")),
        }
    }

    fn set_real_input_derivative(&mut self, vr: u32, order: i32, value: f64) -> Result<(), String> {
        match (Self::role(vr)?, order) {
            (Role::Load(j), 1) => {
                self.slopes[j] = value;
                Ok(())
            }
            (Role::Load(_), _) => Err(format!("derivative order {order}: only order 1 is used (loads linear over a step)")),
            _ => Err(format!("value reference {vr} is not an input")),
        }
    }

    fn exit_initialization_mode(&mut self) -> Result<(), String> {
        // Outputs cached during initialisation came from a fresh model of these parameters: the
        // state this one starts in, so they stay valid.
        self.model = Some(PointingModel::new(&self.parameters).map_err(|e| e.to_string())?);
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), StepFailure> {
        let model = self.model.as_mut().ok_or_else(|| StepFailure::Error("not initialised".into()))?;
        self.steps += 1;
        self.figures = None;
        model.step(h, &self.loads, &self.slopes).map_err(|e| StepFailure::Discard(e.to_string()))
    }

    fn work(&self) -> u64 {
        self.steps
    }

    fn reset(&mut self) {
        *self = Self::new();
    }

    fn save_state(&self) -> Vec<u8> {
        serde_json::to_vec(&self.saved_state()).expect("the state serialises (every float in it is finite)")
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        let saved: SavedState = serde_json::from_slice(bytes).map_err(|e| format!("malformed model state: {e}"))?;
        saved.parameters.validate().map_err(|e| e.to_string())?;
        // The interface has exactly MODE_SLOTS modes: a state with another count would read its
        // missing slots as 0, outside their declared ranges.
        if saved.parameters.modes.len() != MODE_SLOTS {
            return Err(format!("the state has {} modes: the interface has {MODE_SLOTS} mode slots", saved.parameters.modes.len()));
        }
        self.install(&saved)
    }

    fn snapshot(&self) -> Snapshot {
        Box::new(self.saved_state())
    }

    fn snapshot_into(&self, slot: &mut Snapshot) {
        let Some(saved) = slot.downcast_mut::<SavedState>() else {
            *slot = self.snapshot();
            return;
        };
        if saved.parameters != self.parameters {
            saved.parameters = self.parameters.clone();
        }
        saved.loads = self.loads;
        saved.slopes = self.slopes;
        match (&mut saved.model, &self.model) {
            (Some(s), Some(m)) => m.snapshot_into(s),
            (s, m) => *s = m.as_ref().map(|m| m.snapshot()),
        }
    }

    fn restore_snapshot(&mut self, snapshot: &(dyn Any + Send)) -> Result<(), String> {
        self.install(snapshot.downcast_ref::<SavedState>().ok_or("not a snapshot of the pointing model")?)
    }

    fn snapshot_bytes(&self, snapshot: &(dyn Any + Send)) -> Result<Vec<u8>, String> {
        let saved = snapshot.downcast_ref::<SavedState>().ok_or("not a snapshot of the pointing model")?;
        Ok(serde_json::to_vec(saved).expect("the state serialises (every float in it is finite)"))
    }
}
