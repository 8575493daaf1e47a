//! The telescope pointing model as an FMI slave (`TelescopePointing`): the six mount loads in, line of
//! sight, exposure jitter and PSF figures out; stepped exactly in Co-Simulation, its equations served
//! to the importer's solver in Model Exchange ([`PointingExchange`]). Its variable table is built from
//! [`PointingParameters`]: four mode slots of structured parameters (`mode[1].frequency` …), or,
//! when the FMU was packaged with a user's structure ([`STRUCTURE_RESOURCE`] in `resources/`), that
//! structure's modes as calculated parameters (`structure.mode[k].frequency` …).

use crate::real;
use crate::table::{Definition, Interface, Row, VariableTable};
use fmi_slave::{Configured, ConfiguredBy, EventUpdate, Exchange, InstantiateContext, Slave, Snapshot, StepFailure, VariableType};
use quick_xml::escape::escape;
use serde::{Deserialize, Serialize};
use shutter_model::pointing::exchange::{PointingExchange, PointingExchangeSnapshot, WINDOW_STATES};
use shutter_model::pointing::structure::StructuralModel;
use shutter_model::pointing::{
    PointingModel, PointingParameters, PointingSnapshot, LOAD_NAMES, MAX_FREQUENCY_HZ, MIN_FREQUENCY_HZ, POINTING_CONTROLS,
};
use std::any::Any;
use std::sync::Mutex;

pub const MODEL_IDENTIFIER: &str = "TelescopePointing";

/// Mode slots in the interface (FMI 2.0 variable tables are fixed; unused modes get zero gains).
pub const MODE_SLOTS: usize = 4;

/// The file in `resources/` of a TelescopePointing FMU packaged with a user's structure: the
/// structural modal model file (docs/structure.md) in SI, as `package --chain --structure` writes it.
pub const STRUCTURE_RESOURCE: &str = "structure.json";

#[derive(Debug, Clone, Copy, PartialEq)]
enum ModeField {
    Frequency,
    DampingRatio,
    InputGain(usize),
    LosGain(usize),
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
    /// A scalar control, by its index in [`POINTING_CONTROLS`].
    Scalar(usize),
    /// A packaged structure's: the number of modes, and each mode's frequency and damping ratio.
    ModeCount,
    StructureFrequency(usize),
    StructureDamping(usize),
    /// Model Exchange's states by their index in [`PointingExchange`]'s state (ηₖ, η̇ₖ, the window's
    /// integrals), and the derivatives of the last two groups (η̈ₖ, the integrands).
    State(usize),
    StateDerivative(usize),
}

/// The window's integrals: name, unit of the integral, unit of its integrand, what it integrates.
const WINDOW_ROWS: [(&str, &str, &str, &str); WINDOW_STATES] = [
    ("exposure.los_integral_x", "arcsec.s", "arcsec", "los.x"),
    ("exposure.los_integral_y", "arcsec.s", "arcsec", "los.y"),
    ("exposure.los_square_integral_xx", "arcsec2.s", "arcsec2", "los.x²"),
    ("exposure.los_square_integral_xy", "arcsec2.s", "arcsec2", "los.x·los.y"),
    ("exposure.los_square_integral_yy", "arcsec2.s", "arcsec2", "los.y²"),
];

/// Model Exchange's states and derivatives of `n` modes named `prefix`mode[k]: ηₖ, then η̇ₖ
/// (`eta_rate`, a state and ηₖ's derivative), the window's integrals, then der(η̇ₖ) and the
/// integrands. The order of the derivatives is the FMI state order, [`PointingExchange`]'s: every
/// η, every η̇, the integrals. (The rate has a name of its own so that no name needs FMI's
/// der(name,2), whose comma breaks the CSV headers importers write.)
fn exchange_rows(prefix: &str, n: usize) -> Vec<Row<Role>> {
    let eta = |k: usize| format!("{prefix}mode[{}].eta", k + 1);
    let rate = |k: usize| format!("{prefix}mode[{}].eta_rate", k + 1);
    let mut rows = Vec::new();
    for k in 0..n {
        rows.push(Row::state(
            Role::State(k),
            eta(k),
            format!("mode {}: modal coordinate η (a continuous state)", k + 1),
            real("", None, None, None, None),
        ));
    }
    for k in 0..n {
        rows.push(
            Row::state(
                Role::State(n + k),
                rate(k),
                format!("mode {}: modal rate η̇ (a continuous state)", k + 1),
                real("", None, None, None, None),
            )
            .derivative_of(eta(k)),
        );
    }
    for (i, (name, unit, _, what)) in WINDOW_ROWS.iter().enumerate() {
        rows.push(Row::state(
            Role::State(2 * n + i),
            *name,
            format!("time integral of {what} over the exposure window so far (a continuous state; Model Exchange)"),
            real(unit, None, None, None, None),
        ));
    }
    for k in 0..n {
        rows.push(
            Row::state(
                Role::StateDerivative(n + k),
                format!("der({})", rate(k)),
                format!("mode {}: modal acceleration η̈", k + 1),
                real("", None, None, None, None),
            )
            .derivative_of(rate(k)),
        );
    }
    for (i, (name, _, unit, what)) in WINDOW_ROWS.iter().enumerate() {
        rows.push(
            Row::state(
                Role::StateDerivative(2 * n + i),
                format!("der({name})"),
                format!("{what} inside the exposure window, 0 outside"),
                real(unit, None, None, None, None),
            )
            .derivative_of(*name),
        );
    }
    rows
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

fn scalar_value(p: &PointingParameters, index: usize) -> f64 {
    (POINTING_CONTROLS[index].value)(p)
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

/// The pointing model's interface with the illustrative modes: the six loads in, the LOS, jitter and
/// PSF outputs, the mode slots and the damping, exposure, optics and budget parameters, in that
/// value-reference order.
static INTERFACE: Interface<Role> = Interface::new(definition);

/// Loads in, figures out: the rows every interface begins with.
fn load_and_output_rows() -> Vec<Row<Role>> {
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
    rows
}

/// The scalar controls both interfaces have ([`POINTING_CONTROLS`], in its order), with the start
/// values of `d`.
fn scalar_rows(d: &PointingParameters) -> Vec<Row<Role>> {
    POINTING_CONTROLS
        .iter()
        .enumerate()
        .map(|(i, c)| Row::parameter(Role::Scalar(i), c.name, c.description, real(c.unit, None, Some(0.0), None, Some(scalar_value(d, i)))))
        .collect()
}

fn definition() -> Definition<Role> {
    let d = slotted_defaults();
    let mut rows = load_and_output_rows();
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
    rows.extend(scalar_rows(&d));
    // Model Exchange's states last, so that adding them kept every other value reference.
    rows.extend(exchange_rows("", MODE_SLOTS));
    Definition {
        identifier: MODEL_IDENTIFIER,
        description: "Modal line-of-sight model of a telescope driven by the shutter's mount loads: LOS jitter over an \
             exposure and the resulting PSF R_EE80 and ellipticity against their budgets. Default modes are \
             illustrative; package it with your finite-element modes (package --chain --structure FILE)"
            .into(),
        rows,
        stop_time_s: d.exposure_start_s + d.exposure_duration_s,
        directional_derivatives: false,
    }
}

/// The parameters of an instance of a packaged structure: its modes, the default scalars.
fn structured_defaults(structure: &StructuralModel) -> PointingParameters {
    PointingParameters { modes: structure.pointing_modes(), ..PointingParameters::default() }
}

/// The interface of a packaged structure: its modes fixed (they came with the file) and shown as
/// calculated parameters, the scalar controls as in the illustrative interface. The description
/// carries the file's fingerprint, a name-based UUID of its bytes: calculated parameters have no
/// start values in modelDescription.xml, so without it a frequency or a shape changed in the file
/// would leave the interface, and the GUID, as they were.
fn structured_definition(structure: &StructuralModel, bytes: &[u8]) -> Definition<Role> {
    let d = structured_defaults(structure);
    let mut rows = load_and_output_rows();
    rows.extend(scalar_rows(&d));
    let n = structure.modes.len();
    rows.push(Row::calculated(
        Role::ModeCount,
        "structure.mode_count",
        format!("modes of the packaged structure (resources/{STRUCTURE_RESOURCE})"),
        VariableType::Integer { min: None, max: None, start: None, labels: vec![] },
    ));
    for k in 0..n {
        rows.push(Row::calculated(
            Role::StructureFrequency(k),
            format!("structure.mode[{}].frequency", k + 1),
            format!("mode {}: natural frequency", k + 1),
            real("Hz", None, None, None, None),
        ));
        rows.push(Row::calculated(
            Role::StructureDamping(k),
            format!("structure.mode[{}].damping_ratio", k + 1),
            format!("mode {}: damping ratio (the file's times structure.damping_scale)", k + 1),
            real("1", None, None, None, None),
        ));
    }
    rows.extend(exchange_rows("structure.", n));
    let what = if structure.title.is_empty() { String::new() } else { format!(" ({})", structure.title) };
    Definition {
        identifier: MODEL_IDENTIFIER,
        description: format!(
            "Modal line-of-sight model of a telescope driven by the shutter's mount loads: LOS jitter over an exposure \
             and the resulting PSF R_EE80 and ellipticity against their budgets, through the {n} modes of the packaged \
             structure{what}, resources/{STRUCTURE_RESOURCE} (fingerprint {})",
            uuid::Uuid::new_v5(&uuid::Uuid::NAMESPACE_OID, bytes)
        ),
        rows,
        stop_time_s: d.exposure_start_s + d.exposure_duration_s,
        directional_derivatives: false,
    }
}

/// What an instance is built from: its variable table and its parameters when fresh.
struct Layout {
    table: &'static VariableTable<Role>,
    fresh: PointingParameters,
    /// A packaged structure's: the modes are not parameters and a state must carry these.
    structured: bool,
}

static SLOTTED: std::sync::OnceLock<Layout> = std::sync::OnceLock::new();

fn slotted_layout() -> &'static Layout {
    SLOTTED.get_or_init(|| Layout { table: INTERFACE.table(), fresh: slotted_defaults(), structured: false })
}

/// The interfaces built from structure files so far, by the file's bytes: an FMU's instances share
/// one, and each lives as long as the binary (a handful per process at most).
static CONFIGURED: Mutex<Vec<(Vec<u8>, &'static Configured)>> = Mutex::new(Vec::new());

/// The interface a structure resource makes (the FMU binary at instantiation, and the packager, call
/// this same function: the modelDescription.xml written is the one the binary checks against).
pub fn configure(bytes: &[u8]) -> Result<&'static Configured, String> {
    let mut known = CONFIGURED.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some((_, c)) = known.iter().find(|(b, _)| b.as_slice() == bytes) {
        return Ok(c);
    }
    let text = std::str::from_utf8(bytes).map_err(|_| "not a structure file (not UTF-8 text)".to_string())?;
    let structure = StructuralModel::from_json_str(text).map_err(|e| e.to_string())?;
    let fresh = structured_defaults(&structure);
    fresh.validate().map_err(|e| e.to_string())?;
    let d = structured_definition(&structure, bytes);
    let table = VariableTable::new(d.rows);
    let info = crate::project_model_info(d.identifier, &d.description, table.variables(), d.stop_time_s, d.directional_derivatives);
    let guid = info.guid();
    let layout: &'static Layout = Box::leak(Box::new(Layout { table: Box::leak(Box::new(table)), fresh, structured: true }));
    let configured: &'static Configured = Box::leak(Box::new(Configured {
        info,
        guid,
        create: Box::new(move |context: &InstantiateContext| Ok(Box::new(PointingSlave::new(layout, context.model_exchange)))),
    }));
    known.push((bytes.to_vec(), configured));
    Ok(configured)
}

/// The model's interface with the illustrative modes, from which modelDescription.xml, the GUID and
/// the documentation come.
pub fn model_info() -> &'static fmi_slave::ModelInfo {
    INTERFACE.info()
}

pub fn guid() -> &'static str {
    INTERFACE.guid()
}

/// Value reference of a variable of the illustrative interface by name.
pub fn value_reference(name: &str) -> Option<u32> {
    INTERFACE.table().value_reference(name)
}

/// The binary's entry for this model: the illustrative interface, or a packaged structure's.
pub const FACTORY: fmi_slave::ModelFactory = fmi_slave::ModelFactory {
    info: model_info,
    guid,
    create: |context| Ok(Box::new(PointingSlave::new(slotted_layout(), context.model_exchange))),
    configured_by: Some(ConfiguredBy { resource: STRUCTURE_RESOURCE, configure }),
};
/// The instance's state: what fmi2GetFMUstate keeps in memory, and as JSON what a serialized FMU
/// state carries for the model.
#[derive(Clone, Serialize, Deserialize)]
struct SavedState {
    parameters: PointingParameters,
    loads: [f64; 6],
    slopes: [f64; 6],
    model: Option<PointingSnapshot>,
    /// Model Exchange: the host's time and state once initialisation ended.
    #[serde(default)]
    exchange: Option<PointingExchangeSnapshot>,
}

pub struct PointingSlave {
    layout: &'static Layout,
    parameters: PointingParameters,
    loads: [f64; 6],
    slopes: [f64; 6],
    model: Option<PointingModel>,
    /// Steps taken so far ([`Slave::work`]): the work of one is bounded by its quadrature panels.
    steps: u64,
    /// The outputs at the current communication point (the PSF figures cost a root search), made at
    /// their first read after a step, a parameter or a restored state changed them.
    figures: Option<[f64; OUTPUT_COUNT]>,
    /// Instantiated for Model Exchange: the importer's solver integrates [`Self::exchange`].
    model_exchange: bool,
    /// Model Exchange's model: the start state's until initialisation ends, then the run's.
    exchange: Option<PointingExchange>,
    exchange_running: bool,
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
        Role::Scalar(i) => (POINTING_CONTROLS[i].field)(p),
        Role::Load(_)
        | Role::Output(_)
        | Role::ModeCount
        | Role::StructureFrequency(_)
        | Role::StructureDamping(_)
        | Role::State(_)
        | Role::StateDerivative(_) => return None,
    })
}

impl PointingSlave {
    fn new(layout: &'static Layout, model_exchange: bool) -> Self {
        Self {
            layout,
            parameters: layout.fresh.clone(),
            loads: [0.0; 6],
            slopes: [0.0; 6],
            model: None,
            steps: 0,
            figures: None,
            model_exchange,
            exchange: None,
            exchange_running: false,
        }
    }

    /// Model Exchange's model: the run's, or before initialisation ends the start state's.
    fn host_model(&mut self) -> Result<&mut PointingExchange, String> {
        if self.exchange.is_none() {
            let mut model = PointingExchange::new(&self.parameters).map_err(|e| e.to_string())?;
            model.set_loads(&self.loads).map_err(|e| e.to_string())?;
            self.exchange = Some(model);
        }
        Ok(self.exchange.as_mut().expect("just built"))
    }

    /// The parameters changed: the start state's exchange model is no longer theirs.
    fn setup_changed(&mut self) {
        self.figures = None;
        if !self.exchange_running {
            self.exchange = None;
        }
    }

    /// Model Exchange's state and its derivative now: the host's, or in Co-Simulation the stepping
    /// model's run seen as that state.
    fn exchange_view(&mut self) -> Result<(Vec<f64>, Vec<f64>), String> {
        let view;
        let model = if self.model_exchange {
            &*self.host_model()?
        } else {
            let fresh;
            let stepping = match &self.model {
                Some(m) => m,
                None => {
                    fresh = PointingModel::new(&self.parameters).map_err(|e| e.to_string())?;
                    &fresh
                }
            };
            view = PointingExchange::of_stepping(stepping, &self.loads).map_err(|e| e.to_string())?;
            &view
        };
        let mut derivatives = vec![0.0; model.state_count()];
        model.derivatives(&mut derivatives);
        Ok((model.state().to_vec(), derivatives))
    }

    fn role(&self, vr: u32) -> Result<Role, String> {
        self.layout.table.role(vr).copied().ok_or_else(|| format!("unknown value reference {vr}"))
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
        if self.model_exchange {
            let model = self.host_model()?;
            let (los, jitter, psf) = (model.los_arcsec(), model.jitter(), model.psf());
            return Ok(self.figures.insert(figures_of(los, &jitter, &psf)));
        }
        let fresh;
        let model = match &self.model {
            Some(m) => m,
            None => {
                fresh = PointingModel::new(&self.parameters).map_err(|e| e.to_string())?;
                &fresh
            }
        };
        let (los, jitter, psf) = (model.los_arcsec(), model.jitter(), model.psf());
        Ok(self.figures.insert(figures_of(los, &jitter, &psf)))
    }

    /// A new load value without a new derivative is held over the step (in Model Exchange, from
    /// now on).
    #[inline]
    fn set_load(&mut self, j: usize, value: f64) {
        self.loads[j] = value;
        self.slopes[j] = 0.0;
        if let Some(exchange) = self.exchange.as_mut() {
            exchange.set_loads(&self.loads).expect("the layer let only finite values through");
            self.figures = None;
        }
    }

    fn saved_state(&self) -> SavedState {
        SavedState {
            parameters: self.parameters.clone(),
            loads: self.loads,
            slopes: self.slopes,
            model: self.model.as_ref().map(|m| m.snapshot()),
            exchange: self.exchange.as_ref().filter(|_| self.exchange_running).map(PointingExchange::snapshot),
        }
    }

    /// Puts a state in place, reusing the running model when it has the same parameters (a state of
    /// this run); a refused state changes nothing.
    fn install(&mut self, saved: &SavedState) -> Result<(), String> {
        if saved.model.is_some() && self.model_exchange {
            return Err("the state is of a Co-Simulation run; this instance was instantiated for Model Exchange".into());
        }
        if saved.exchange.is_some() && !self.model_exchange {
            return Err("the state is of a Model Exchange run; this instance was instantiated for Co-Simulation".into());
        }
        let exchange = match &saved.exchange {
            Some(s) => {
                let mut m = PointingExchange::new(&saved.parameters).map_err(|e| e.to_string())?;
                m.restore(s)?;
                Some(m)
            }
            None => None,
        };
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
        self.exchange_running = exchange.is_some();
        self.exchange = exchange;
        self.setup_changed();
        Ok(())
    }
}

/// The outputs in [`Output`]'s order.
fn figures_of(
    los: [f64; 2],
    jitter: &shutter_model::pointing::JitterStatistics,
    psf: &shutter_model::pointing::PsfFigures,
) -> [f64; OUTPUT_COUNT] {
    [
        los[0],
        los[1],
        jitter.rms_x_arcsec,
        jitter.rms_y_arcsec,
        psf.ree80_arcsec,
        psf.ellipticity,
        psf.ree80_within_budget as u8 as f64,
        psf.ellipticity_within_budget as u8 as f64,
    ]
}

/// Model Exchange: the importer's solver holds [`PointingExchange`]'s state, in its order.
impl Exchange for PointingSlave {
    fn continuous_state_count(&self) -> usize {
        2 * self.parameters.modes.len() + WINDOW_STATES
    }

    fn set_time(&mut self, time_s: f64) -> Result<(), String> {
        self.host_model()?.set_time(time_s);
        self.figures = None;
        Ok(())
    }

    fn set_continuous_states(&mut self, states: &[f64]) -> Result<(), String> {
        self.host_model()?.set_state(states)?;
        self.figures = None;
        Ok(())
    }

    fn get_continuous_states(&mut self, states: &mut [f64]) -> Result<(), String> {
        states.copy_from_slice(self.host_model()?.state());
        Ok(())
    }

    fn get_derivatives(&mut self, derivatives: &mut [f64]) -> Result<(), String> {
        self.host_model()?.derivatives(derivatives);
        Ok(())
    }

    fn get_nominals(&mut self, nominals: &mut [f64]) -> Result<(), String> {
        nominals.copy_from_slice(&self.host_model()?.nominals());
        Ok(())
    }

    fn update_discrete_states(&mut self) -> Result<EventUpdate, String> {
        let model = self.host_model()?;
        model.update_discrete_states();
        let next_time_event_s = model.next_time_event_s();
        self.figures = None;
        Ok(EventUpdate { next_time_event_s, ..EventUpdate::default() })
    }
}

impl Slave for PointingSlave {
    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        match self.role(vr)? {
            Role::Load(j) => Ok(self.loads[j]),
            Role::Output(o) => self.output(o),
            Role::Mode(k, f) => Ok(mode_value(&self.parameters, k, f)),
            Role::Scalar(s) => Ok(scalar_value(&self.parameters, s)),
            Role::StructureFrequency(k) => Ok(self.parameters.modes[k].frequency_hz),
            Role::StructureDamping(k) => Ok(self.parameters.modes[k].damping_ratio * self.parameters.damping_scale),
            Role::State(i) => Ok(self.exchange_view()?.0[i]),
            Role::StateDerivative(i) => Ok(self.exchange_view()?.1[i]),
            Role::ModeCount => Err(format!("value reference {vr} is an Integer")),
        }
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        match self.role(vr)? {
            Role::ModeCount => Ok(self.parameters.modes.len() as i32),
            _ => Err(format!("value reference {vr} is not an Integer")),
        }
    }

    /// Outputs already computed at this communication point are copied straight from the cache.
    fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), (usize, String)> {
        let table = self.layout.table;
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
        let table = self.layout.table;
        for (k, (vr, value)) in vrs.iter().zip(values).enumerate() {
            match table.role(*vr) {
                Some(Role::Load(j)) => self.set_load(*j, *value),
                _ => self.set_real(*vr, *value).map_err(|m| (k, m))?,
            }
        }
        Ok(())
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        let role = self.role(vr)?;
        if let Role::Load(j) = role {
            self.set_load(j, value);
            return Ok(());
        }
        let field = parameter_field(&mut self.parameters, role)
            .ok_or_else(|| format!("value reference {vr} is an output or a calculated parameter"))?;
        let before = std::mem::replace(field, value);
        // Ranges are the model's: a violation is reported at once, naming the parameter, and the
        // value is not kept.
        if let Err(e) = self.parameters.validate() {
            *parameter_field(&mut self.parameters, role).expect("a parameter row") = before;
            return Err(e.to_string());
        }
        self.setup_changed();
        Ok(())
    }

    fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        match self.role(vr)? {
            Role::Output(o @ (Output::Ree80Ok | Output::EllipticityOk)) => Ok(self.output(o)? != 0.0),
            _ => Err(format!("value reference {vr} is not a Boolean")),
        }
    }

    fn set_real_input_derivative(&mut self, vr: u32, order: i32, value: f64) -> Result<(), String> {
        match (self.role(vr)?, order) {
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
        if self.model_exchange {
            self.exchange = None;
            self.host_model()?;
            self.exchange_running = true;
        } else {
            self.model = Some(PointingModel::new(&self.parameters).map_err(|e| e.to_string())?);
        }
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
        *self = Self::new(self.layout, self.model_exchange);
    }

    fn exchange(&mut self) -> Option<&mut dyn Exchange> {
        if self.model_exchange {
            Some(self)
        } else {
            None
        }
    }

    fn save_state(&self) -> Vec<u8> {
        serde_json::to_vec(&self.saved_state()).expect("the state serialises (every float in it is finite)")
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        let saved: SavedState = serde_json::from_slice(bytes).map_err(|e| format!("malformed model state: {e}"))?;
        saved.parameters.validate().map_err(|e| e.to_string())?;
        // The illustrative interface has exactly MODE_SLOTS modes: a state with another count would
        // read its missing slots as 0, outside their declared ranges. A packaged structure's modes are
        // not parameters: a state of another structure is not one of this FMU.
        let count = saved.parameters.modes.len();
        if self.layout.structured {
            if saved.parameters.modes != self.layout.fresh.modes {
                return Err(format!("the state's {count} modes are not this FMU's structure (resources/{STRUCTURE_RESOURCE})"));
            }
        } else if count != MODE_SLOTS {
            return Err(format!("the state has {count} modes: the interface has {MODE_SLOTS} mode slots"));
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
        saved.exchange = self.exchange.as_ref().filter(|_| self.exchange_running).map(PointingExchange::snapshot);
    }

    fn restore_snapshot(&mut self, snapshot: &(dyn Any + Send)) -> Result<(), String> {
        self.install(snapshot.downcast_ref::<SavedState>().ok_or("not a snapshot of the pointing model")?)
    }

    fn snapshot_bytes(&self, snapshot: &(dyn Any + Send)) -> Result<Vec<u8>, String> {
        let saved = snapshot.downcast_ref::<SavedState>().ok_or("not a snapshot of the pointing model")?;
        Ok(serde_json::to_vec(saved).expect("the state serialises (every float in it is finite)"))
    }
}

/// The model's section of the FMU's documentation/index.html: the modal line-of-sight model, and
/// with a packaged structure its modes (frequency, damping ratio, static LOS per unit load).
pub fn about_html(structure: Option<&StructuralModel>) -> String {
    let mut html = String::from(
        "<h2>Model</h2>\n<p>A modal line-of-sight model: n structural modes, each a damped oscillator \
         η̈ₖ + 2ζₖωₖη̇ₖ + ωₖ²ηₖ = bₖ·u driven by the six loads u = (Fx, Fy, Fz, Mx, My, Mz) the shutter puts \
         on its mount; LOS = Σ Cₖηₖ [arcsec]. Each step is advanced exactly for loads linear over it. Over the \
         exposure window the LOS mean and covariance are time integrals, and the PSF figures are those of the \
         optical Gaussian blurred by that covariance.</p>\n",
    );
    match structure {
        None => {
            html += "<p>The four modes are illustrative parameters (<code>mode[k].…</code>), not CSST data: package the \
                         FMU with your structure (<code>shutter-fmu package --chain --structure FILE</code>).</p>\n"
        }
        Some(s) => {
            let title = if s.title.is_empty() { "the packaged structure".to_string() } else { escape(&s.title).into_owned() };
            html += &format!(
                "<p>The modes are {title}'s ({} modes, interface grid {}; source: {}), in <code>resources/{STRUCTURE_RESOURCE}</code>.</p>\n\
                 <table>\n<thead><tr><th>mode</th><th>frequency [Hz]</th><th>damping ratio</th><th>|C| [arcsec per modal unit]</th></tr></thead>\n<tbody>\n",
                s.modes.len(),
                s.interface_grid,
                if s.source.is_empty() { "not stated".to_string() } else { escape(&s.source).into_owned() }
            );
            for (k, m) in s.modes.iter().enumerate() {
                html += &format!(
                    "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.4e}</td></tr>\n",
                    k + 1,
                    m.frequency_hz,
                    m.damping_ratio,
                    m.los_gain[0].hypot(m.los_gain[1])
                );
            }
            html += "</tbody>\n</table>\n";
        }
    }
    html
}
