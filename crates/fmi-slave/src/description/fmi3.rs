//! `modelDescription.xml` of FMI 3.0 (fmi3ModelDescription.xsd) from the same [`ModelInfo`] as FMI
//! 2.0's: Reals are Float64, Integers Int32, choices Enumerations of a type of their own whose items
//! are the choice's labels, and the independent variable `time` that FMI 3.0 requires follows the
//! table's value references. Units, log categories and the experiment are written as in FMI 2.0.

use super::fmi2::{Categories, Experiment, Units};
use super::*;

#[derive(Serialize)]
pub struct Document<'a> {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: &'a str,
    #[serde(rename = "@instantiationToken")]
    token: &'a str,
    #[serde(rename = "@description")]
    description: &'a str,
    #[serde(rename = "@author")]
    author: &'a str,
    #[serde(rename = "@version")]
    version: &'a str,
    #[serde(rename = "@license")]
    license: &'a str,
    #[serde(rename = "@generationTool")]
    generation_tool: &'a str,
    #[serde(rename = "@variableNamingConvention")]
    naming: &'static str,
    #[serde(rename = "ModelExchange", skip_serializing_if = "Option::is_none")]
    model_exchange: Option<ModelExchange<'a>>,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation<'a>,
    #[serde(rename = "UnitDefinitions", skip_serializing_if = "Units::is_empty")]
    units: Units,
    #[serde(rename = "TypeDefinitions", skip_serializing_if = "Types::is_empty")]
    types: Types,
    #[serde(rename = "LogCategories", skip_serializing_if = "Categories::is_empty")]
    log_categories: Categories<'a>,
    #[serde(rename = "DefaultExperiment", skip_serializing_if = "Option::is_none")]
    default_experiment: Option<Experiment>,
    #[serde(rename = "ModelVariables")]
    variables: Variables,
    #[serde(rename = "ModelStructure")]
    structure: Structure,
}

/// The capabilities, each stated: what is false here is not implemented (and its functions answer
/// fmi3Error), not merely left to a default.
#[derive(Serialize)]
struct CoSimulation<'a> {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'a str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    once_per_process: bool,
    #[serde(rename = "@canGetAndSetFMUState")]
    get_set_state: bool,
    #[serde(rename = "@canSerializeFMUState")]
    serialize_state: bool,
    #[serde(rename = "@providesDirectionalDerivatives")]
    directional_derivatives: bool,
    #[serde(rename = "@providesAdjointDerivatives")]
    adjoint_derivatives: bool,
    #[serde(rename = "@providesPerElementDependencies")]
    per_element_dependencies: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    variable_step: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@providesIntermediateUpdate")]
    intermediate_update: bool,
    #[serde(rename = "@mightReturnEarlyFromDoStep")]
    early_return: bool,
    #[serde(rename = "@hasEventMode")]
    event_mode: bool,
    #[serde(rename = "@providesEvaluateDiscreteStates")]
    evaluate_discrete_states: bool,
}

/// The Model Exchange interface, each capability stated as for Co-Simulation.
#[derive(Serialize)]
struct ModelExchange<'a> {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'a str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    once_per_process: bool,
    #[serde(rename = "@canGetAndSetFMUState")]
    get_set_state: bool,
    #[serde(rename = "@canSerializeFMUState")]
    serialize_state: bool,
    #[serde(rename = "@providesDirectionalDerivatives")]
    directional_derivatives: bool,
    #[serde(rename = "@providesAdjointDerivatives")]
    adjoint_derivatives: bool,
    #[serde(rename = "@providesPerElementDependencies")]
    per_element_dependencies: bool,
    /// No step events: the importer may skip fmi3CompletedIntegratorStep.
    #[serde(rename = "@needsCompletedIntegratorStep")]
    needs_completed_step: bool,
    #[serde(rename = "@providesEvaluateDiscreteStates")]
    evaluate_discrete_states: bool,
}

#[derive(Serialize)]
struct Types {
    #[serde(rename = "EnumerationType")]
    enumerations: Vec<EnumerationType>,
}

impl Types {
    fn is_empty(&self) -> bool {
        self.enumerations.is_empty()
    }
}

#[derive(Serialize)]
struct EnumerationType {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "Item")]
    items: Vec<Item>,
}

#[derive(Serialize)]
struct Item {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@value")]
    value: i64,
}

#[derive(Serialize)]
struct Variables {
    #[serde(rename = "$value")]
    variables: Vec<Element>,
}

/// One variable element's attributes; which of them a type has is the writer's business.
#[derive(Serialize)]
struct Attributes {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@description")]
    description: String,
    #[serde(rename = "@causality")]
    causality: &'static str,
    #[serde(rename = "@variability")]
    variability: Variability,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    initial: Option<Initial>,
    #[serde(rename = "@declaredType", skip_serializing_if = "Option::is_none")]
    declared_type: Option<String>,
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<String>,
    #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
    display_unit: Option<String>,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<Value>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<Value>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<Value>,
    /// For a state derivative: the value reference of its state.
    #[serde(rename = "@derivative", skip_serializing_if = "Option::is_none")]
    derivative: Option<u32>,
}

#[derive(Serialize)]
#[serde(untagged)]
enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// A variable: the element's name is its type.
#[derive(Serialize)]
enum Element {
    Float64(Attributes),
    Int32(Attributes),
    Enumeration(Attributes),
    Boolean(Attributes),
}

#[derive(Serialize)]
struct Structure {
    #[serde(rename = "Output")]
    outputs: Vec<Unknown>,
    #[serde(rename = "ContinuousStateDerivative")]
    derivatives: Vec<Unknown>,
    #[serde(rename = "InitialUnknown")]
    initial_unknowns: Vec<Unknown>,
}

#[derive(Serialize)]
struct Unknown {
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    /// Space-separated value references; absent means "depends on all knowns".
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    dependencies: Option<String>,
}

/// The name of a choice's Enumeration type.
pub(crate) fn enumeration_type_name(variable: &str) -> String {
    format!("{variable}.choices")
}

fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

fn element(v: &Variable) -> Element {
    let attributes = Attributes {
        name: v.name.clone(),
        value_reference: v.value_reference,
        description: v.description.clone(),
        causality: causality_name(v.causality),
        variability: v.variability,
        initial: v.initial,
        declared_type: None,
        unit: None,
        display_unit: None,
        min: None,
        max: None,
        start: None,
        derivative: None,
    };
    match &v.var_type {
        VariableType::Real { unit, display_unit, min, max, start } => Element::Float64(Attributes {
            unit: unit.clone(),
            display_unit: display_unit.clone(),
            min: min.map(Value::Real),
            max: max.map(Value::Real),
            start: start.map(Value::Real),
            derivative: v.derivative_of,
            ..attributes
        }),
        // The range is the type's items.
        VariableType::Integer { start, labels, .. } if !labels.is_empty() => Element::Enumeration(Attributes {
            declared_type: Some(enumeration_type_name(&v.name)),
            start: start.map(Value::Integer),
            ..attributes
        }),
        VariableType::Integer { min, max, start, .. } => Element::Int32(Attributes {
            min: min.map(Value::Integer),
            max: max.map(Value::Integer),
            start: start.map(Value::Integer),
            ..attributes
        }),
        VariableType::Boolean { start } => Element::Boolean(Attributes { start: start.map(Value::Boolean), ..attributes }),
    }
}

/// FMI 3.0's independent variable, in seconds when the model declares the unit.
fn time(info: &ModelInfo) -> Element {
    Element::Float64(Attributes {
        name: "time".into(),
        value_reference: info.time_value_reference(),
        description: "simulation time".into(),
        causality: "independent",
        variability: Variability::Continuous,
        initial: None,
        declared_type: None,
        unit: info.units.iter().any(|u| u.name == "s").then(|| "s".to_string()),
        display_unit: None,
        min: None,
        max: None,
        start: None,
        derivative: None,
    })
}

impl<'a> Document<'a> {
    pub fn new(info: &'a ModelInfo, token: &'a str) -> Self {
        let c = &info.capabilities;
        let outputs = info
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
            // `dependencies` is written only where it says something every importer reads alike: an
            // empty list (no direct feedthrough) in a Co-Simulation-only model. A list of value
            // references is read as FMI 2.0-style indices by some importers (OMSimulator), and in
            // Model Exchange every output depends on the states: absent means "on every known".
            .map(|v| Unknown {
                value_reference: v.value_reference,
                dependencies: (!c.model_exchange && v.output_dependencies.is_empty()).then(String::new),
            })
            .collect();
        let derivatives = info
            .variables
            .iter()
            .filter(|v| v.derivative_of.is_some())
            .map(|v| Unknown { value_reference: v.value_reference, dependencies: None })
            .collect();
        let states = info.continuous_states();
        // As in FMI 2.0: computed at initialisation from (potentially) every parameter and input,
        // the derivatives and the states not given exactly among them.
        let initial_unknowns = info
            .variables
            .iter()
            .filter(|v| {
                let computed_state = states.contains(&v.value_reference) && v.initial != Some(Initial::Exact);
                v.causality == Causality::CalculatedParameter
                    || (v.causality == Causality::Output && v.initial != Some(Initial::Exact))
                    || v.derivative_of.is_some()
                    || computed_state
            })
            .map(|v| Unknown { value_reference: v.value_reference, dependencies: None })
            .collect();
        let enumerations = info
            .variables
            .iter()
            .filter_map(|v| match &v.var_type {
                VariableType::Integer { labels, .. } if !labels.is_empty() => Some(EnumerationType {
                    name: enumeration_type_name(&v.name),
                    items: labels.iter().zip(0..).map(|(name, value)| Item { name: name.clone(), value }).collect(),
                }),
                _ => None,
            })
            .collect();
        Document {
            fmi_version: "3.0",
            model_name: &info.model_name,
            token,
            description: &info.description,
            author: &info.author,
            version: &info.version,
            license: &info.license,
            generation_tool: &info.generation_tool,
            naming: "structured",
            model_exchange: c.model_exchange.then(|| ModelExchange {
                model_identifier: &info.model_identifier,
                needs_execution_tool: false,
                once_per_process: false,
                get_set_state: c.can_get_and_set_fmu_state,
                serialize_state: c.can_serialize_fmu_state,
                directional_derivatives: c.provides_directional_derivative,
                adjoint_derivatives: false,
                per_element_dependencies: false,
                needs_completed_step: false,
                evaluate_discrete_states: false,
            }),
            co_simulation: CoSimulation {
                model_identifier: &info.model_identifier,
                needs_execution_tool: false,
                once_per_process: false,
                get_set_state: c.can_get_and_set_fmu_state,
                serialize_state: c.can_serialize_fmu_state,
                directional_derivatives: false,
                adjoint_derivatives: false,
                per_element_dependencies: false,
                variable_step: c.can_handle_variable_communication_step_size,
                max_output_derivative_order: c.max_output_derivative_order,
                intermediate_update: false,
                early_return: false,
                event_mode: false,
                evaluate_discrete_states: false,
            },
            units: Units::of(info),
            types: Types { enumerations },
            log_categories: Categories::of(info),
            default_experiment: Experiment::of(info),
            variables: Variables { variables: std::iter::once(time(info)).chain(info.variables.iter().map(element)).collect() },
            structure: Structure { outputs, derivatives, initial_unknowns },
        }
    }
}
