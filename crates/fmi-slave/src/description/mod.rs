//! The model's interface as data (variables, units, capabilities) and its `modelDescription.xml`.
//!
//! A model declares one [`ModelInfo`]; value references, the XML, the GUID and any documentation are
//! all derived from it, so they cannot disagree.

use serde::Serialize;

mod fmi2;
mod fmi3;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// The FMI base type of a variable and its type-specific attributes.
#[derive(Debug, Clone, PartialEq)]
pub enum VariableType {
    Real {
        unit: Option<String>,
        display_unit: Option<String>,
        min: Option<f64>,
        max: Option<f64>,
        start: Option<f64>,
    },
    /// With `labels`, a choice among them by index 0 … n − 1: an Integer in FMI 2.0, an Enumeration
    /// of its own type (items 0 … n − 1) in FMI 3.0.
    Integer {
        min: Option<i32>,
        max: Option<i32>,
        start: Option<i32>,
        labels: Vec<String>,
    },
    Boolean {
        start: Option<bool>,
    },
}

impl VariableType {
    pub fn kind(&self) -> BaseType {
        match self {
            VariableType::Real { .. } => BaseType::Real,
            VariableType::Integer { .. } => BaseType::Integer,
            VariableType::Boolean { .. } => BaseType::Boolean,
        }
    }
}

/// Which fmi2Get/Set family a variable belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
    String,
}

/// One scalar variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub description: String,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub var_type: VariableType,
    /// For outputs: value references of the inputs the output depends on directly (empty: none).
    pub output_dependencies: Vec<u32>,
    /// For a state derivative: the value reference of the continuous state it is the derivative of
    /// (the state is then one of the model's continuous states, in the order of its derivatives).
    pub derivative_of: Option<u32>,
}

impl Variable {
    /// Whether fmi2Set* may change this variable in the given phase (FMI 2.0 §4.2.4).
    pub fn settable_in(&self, phase: Phase) -> bool {
        let exact_or_approx = matches!(self.initial, Some(Initial::Exact) | Some(Initial::Approx))
            || (self.initial.is_none() && matches!(self.causality, Causality::Parameter | Causality::Input));
        match phase {
            Phase::Instantiated => self.variability != Variability::Constant && exact_or_approx,
            Phase::Initialization => {
                self.variability != Variability::Constant
                    && (self.causality == Causality::Input
                        || matches!(self.initial, Some(Initial::Exact))
                        || (self.initial.is_none() && self.causality == Causality::Parameter))
            }
            Phase::Stepping => {
                self.causality == Causality::Input || (self.causality == Causality::Parameter && self.variability == Variability::Tunable)
            }
            // Model Exchange between events: only what varies continuously may change.
            Phase::ContinuousTime => self.causality == Causality::Input && self.variability == Variability::Continuous,
        }
    }
}

/// The phases in which values may be set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialization,
    /// Co-Simulation between steps, Model Exchange's Event Mode.
    Stepping,
    /// Model Exchange's Continuous-Time Mode.
    ContinuousTime,
}

/// A unit in SI base units (FMI 2.0 BaseUnit): the exponents of kg, m, s, A, K, mol, cd, rad and
/// the factor, value in SI = factor × value in this unit (arcsec: rad with factor π/648000).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseUnit {
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub a: i32,
    pub k: i32,
    pub mol: i32,
    pub cd: i32,
    pub rad: i32,
    pub factor: f64,
}

impl Default for BaseUnit {
    /// The dimensionless unit "1".
    fn default() -> Self {
        Self { kg: 0, m: 0, s: 0, a: 0, k: 0, mol: 0, cd: 0, rad: 0, factor: 1.0 }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct DisplayUnit {
    pub name: String,
    pub factor: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct UnitDefinition {
    pub name: String,
    /// None where the unit has no integer SI exponents (e.g. N/m^1.5).
    pub base_unit: Option<BaseUnit>,
    pub display_units: Vec<DisplayUnit>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct LogCategory {
    pub name: String,
    pub description: String,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// Co-simulation capability flags declared in the XML (and honoured by the layer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capabilities {
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub can_not_use_memory_management_functions: bool,
    /// The model also offers Model Exchange: the description declares the interface beside
    /// Co-Simulation, from the same variables.
    pub model_exchange: bool,
    /// In Model Exchange, fmi2GetDirectionalDerivative (fmi3GetDirectionalDerivative) gives the
    /// derivatives' and outputs' sensitivities to the states and inputs.
    pub provides_directional_derivative: bool,
}

impl Default for Capabilities {
    fn default() -> Self {
        Self {
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: true,
            max_output_derivative_order: 0,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            can_not_use_memory_management_functions: true,
            model_exchange: false,
            provides_directional_derivative: false,
        }
    }
}

/// Everything an importer learns about a model before loading its binary.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelInfo {
    pub model_name: String,
    pub model_identifier: String,
    pub description: String,
    pub author: String,
    pub version: String,
    pub generation_tool: String,
    pub license: String,
    pub variables: Vec<Variable>,
    pub units: Vec<UnitDefinition>,
    pub log_categories: Vec<LogCategory>,
    pub default_experiment: Option<DefaultExperiment>,
    pub capabilities: Capabilities,
}

impl ModelInfo {
    /// A GUID that changes exactly when the interface does: a name-based UUID (v5) of the XML.
    pub fn guid(&self) -> String {
        let body = self.xml_with_guid("");
        let namespace = uuid::Uuid::NAMESPACE_OID;
        format!("{{{}}}", uuid::Uuid::new_v5(&namespace, body.as_bytes()))
    }

    /// `modelDescription.xml` of the model.
    pub fn model_description_xml(&self) -> String {
        self.xml_with_guid(&self.guid())
    }

    /// The value reference of FMI 3.0's independent variable `time`: the first after the table's, so
    /// that it never collides with a variable and the table needs no row for it.
    pub fn time_value_reference(&self) -> u32 {
        self.variables.iter().map(|v| v.value_reference + 1).max().unwrap_or(0)
    }

    /// The continuous states' value references, in the order of their derivatives (the order of
    /// fmi2GetContinuousStates and of ModelStructure's derivatives).
    pub fn continuous_states(&self) -> Vec<u32> {
        self.variables.iter().filter_map(|v| v.derivative_of).collect()
    }

    pub fn variable_by_name(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    fn xml_with_guid(&self, guid: &str) -> String {
        to_xml(&fmi2::Document::new(self, guid))
    }

    /// The FMI 3.0 `modelDescription.xml` of the same model: the same variables, units and
    /// experiment, choices as Enumerations, the independent variable `time` added, and the FMI 2.0
    /// GUID as its instantiationToken (the binary picks the model by it in either version).
    pub fn model_description_xml_fmi3(&self) -> String {
        to_xml(&fmi3::Document::new(self, &self.guid()))
    }
}

fn to_xml(document: &impl Serialize) -> String {
    let mut text = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let mut serializer =
        quick_xml::se::Serializer::with_root(&mut text, Some("fmiModelDescription")).expect("fmiModelDescription is a valid element name");
    serializer.indent(' ', 2);
    document.serialize(serializer).expect("the model description serialises to XML");
    text.push('\n');
    text
}
