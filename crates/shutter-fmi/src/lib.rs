//! The project's models as FMI Co-Simulation slaves, the same for FMI 2.0 and 3.0: each module
//! adapts one model of `shutter-model` to the `fmi-slave` layer, with a variable table (built from
//! the rows of `table.rs`, so both models follow one convention) and a `Slave`. These adapters are
//! the only code that knows both a model and FMI.

use fmi_slave::{
    BaseUnit, Capabilities, DefaultExperiment, DisplayUnit, LogCategory, ModelFactory, ModelInfo, UnitDefinition, Variable, VariableType,
};
use shutter_model::rotor::parameters::Bound;

pub mod pointing;
pub mod shutter;
mod table;

/// Every model the FMU binary hosts, selected by the GUID passed to fmi2Instantiate.
pub const MODELS: &[ModelFactory] = &[shutter::FACTORY, pointing::FACTORY];

pub(crate) fn real(unit: &str, display: Option<&str>, min: Option<f64>, max: Option<f64>, start: Option<f64>) -> VariableType {
    VariableType::Real { unit: (!unit.is_empty()).then(|| unit.to_string()), display_unit: display.map(str::to_string), min, max, start }
}

pub(crate) fn bound(b: Bound) -> Option<f64> {
    match b {
        Bound::Unbounded => None,
        Bound::Inclusive(v) | Bound::Exclusive(v) => Some(v),
    }
}

/// SI decomposition of the unit strings used in the tables.
pub(crate) fn unit_definition(name: &str) -> UnitDefinition {
    let b = |kg, m, s, rad| Some(BaseUnit { kg, m, s, rad, ..Default::default() });
    let base = match name {
        "1" => Some(BaseUnit::default()),
        "s" => b(0, 0, 1, 0),
        "m" => b(0, 1, 0, 0),
        "kg" => b(1, 0, 0, 0),
        "rad" => b(0, 0, 0, 1),
        "rad/s" => b(0, 0, -1, 1),
        "rad/s2" => b(0, 0, -2, 1),
        "arcsec.s" => Some(BaseUnit { rad: 1, s: 1, factor: std::f64::consts::PI / 648_000.0, ..Default::default() }),
        "arcsec2" => Some(BaseUnit { rad: 2, factor: (std::f64::consts::PI / 648_000.0).powi(2), ..Default::default() }),
        "arcsec2.s" => Some(BaseUnit { rad: 2, s: 1, factor: (std::f64::consts::PI / 648_000.0).powi(2), ..Default::default() }),
        "m/s" => b(0, 1, -1, 0),
        "Hz" => b(0, 0, -1, 0),
        "N" => b(1, 1, -2, 0),
        "N.m" => b(1, 2, -2, 0),
        "Pa" => b(1, -1, -2, 0),
        "N/m" => b(1, 0, -2, 0),
        "N.s/m" => b(1, 0, -1, 0),
        "N.m/rad" => b(1, 2, -2, -1),
        "N.m.s/rad" => b(1, 2, -1, -1),
        "kg.m" => b(1, 1, 0, 0),
        "kg.m2" => b(1, 2, 0, 0),
        "m/s2" => b(0, 1, -2, 0),
        "arcsec" => Some(BaseUnit { rad: 1, factor: std::f64::consts::PI / 648_000.0, ..Default::default() }),
        // N/m^1.5 has a fractional exponent of m, which FMI 2.0's integer BaseUnit cannot express.
        _ => None,
    };
    let display_units = match name {
        "rad" => vec![DisplayUnit { name: "deg".into(), factor: 180.0 / std::f64::consts::PI }],
        "rad/s" => vec![DisplayUnit { name: "rpm".into(), factor: 30.0 / std::f64::consts::PI }],
        _ => vec![],
    };
    UnitDefinition { name: name.to_string(), base_unit: base, display_units }
}

/// Unit definitions of every unit the variables use, sorted by name.
pub(crate) fn units_of(variables: &[Variable]) -> Vec<UnitDefinition> {
    let mut names: Vec<String> = variables
        .iter()
        .filter_map(|v| match &v.var_type {
            VariableType::Real { unit, .. } => unit.clone(),
            _ => None,
        })
        .collect();
    names.sort();
    names.dedup();
    names.iter().map(|u| unit_definition(u)).collect()
}

/// The log categories every model declares.
pub(crate) fn log_categories() -> Vec<LogCategory> {
    vec![
        LogCategory { name: "logStatusWarning".into(), description: "warnings".into() },
        LogCategory { name: "logStatusDiscard".into(), description: "steps that could not be computed".into() },
        LogCategory { name: "logStatusError".into(), description: "errors: illegal calls, bad arguments and values".into() },
        LogCategory { name: "logStatusFatal".into(), description: "internal faults".into() },
        LogCategory { name: fmi_slave::instance::LOG_CALLS.into(), description: "a line for every FMI call (debug)".into() },
    ]
}

/// The interface of one of the project's models: what every model shares (authorship, version, units
/// of its variables, log categories, capabilities, a 1 ms default step from t = 0) around its own
/// identifier, description, variables and stop time; Model Exchange where the variables declare states.
pub(crate) fn project_model_info(
    identifier: &str,
    description: &str,
    variables: Vec<Variable>,
    stop_time_s: f64,
    directional_derivatives: bool,
) -> ModelInfo {
    // A model that declares its continuous states (and its adapter serves them) offers Model
    // Exchange beside Co-Simulation.
    let model_exchange = variables.iter().any(|v| v.derivative_of.is_some());
    ModelInfo {
        model_name: identifier.into(),
        model_identifier: identifier.into(),
        description: description.into(),
        author: "shutter-fmu developers".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        generation_tool: format!("shutter-fmu {}", env!("CARGO_PKG_VERSION")),
        license: "MIT OR Apache-2.0".into(),
        units: units_of(&variables),
        variables,
        log_categories: log_categories(),
        // Rounded so the XML reads 2.42 and not 2.4199999999999995.
        default_experiment: Some(DefaultExperiment { start_time: 0.0, stop_time: (stop_time_s * 1e9).round() / 1e9, step_size: 1e-3 }),
        capabilities: Capabilities {
            model_exchange,
            provides_directional_derivative: model_exchange && directional_derivatives,
            ..Capabilities::default()
        },
    }
}
