//! `modelDescription.xml` of FMI 2.0 (fmi2ModelDescription.xsd), for serde: attributes are
//! `@`-prefixed.

use super::*;

#[derive(Serialize)]
pub struct Document<'a> {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: &'a str,
    #[serde(rename = "@guid")]
    guid: &'a str,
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
    #[serde(rename = "@numberOfEventIndicators")]
    event_indicators: u32,
    #[serde(rename = "ModelExchange", skip_serializing_if = "Option::is_none")]
    model_exchange: Option<ModelExchange<'a>>,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation<'a>,
    #[serde(rename = "UnitDefinitions", skip_serializing_if = "Units::is_empty")]
    units: Units,
    #[serde(rename = "LogCategories", skip_serializing_if = "Categories::is_empty")]
    log_categories: Categories<'a>,
    #[serde(rename = "DefaultExperiment", skip_serializing_if = "Option::is_none")]
    default_experiment: Option<Experiment>,
    #[serde(rename = "ModelVariables")]
    variables: Variables,
    #[serde(rename = "ModelStructure")]
    structure: Structure,
}

#[derive(Serialize)]
struct CoSimulation<'a> {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'a str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    variable_step: bool,
    #[serde(rename = "@canInterpolateInputs")]
    interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    asynchronous: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    no_memory_management: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    get_set_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    serialize_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    directional_derivative: bool,
}

/// The Model Exchange interface: the same binary and variables, integrated by the importer.
#[derive(Serialize)]
struct ModelExchange<'a> {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'a str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    /// No step events: the importer may skip fmi2CompletedIntegratorStep.
    #[serde(rename = "@completedIntegratorStepNotNeeded")]
    completed_step_not_needed: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    no_memory_management: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    get_set_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    serialize_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    directional_derivative: bool,
}

#[derive(Serialize)]
pub(super) struct Units {
    #[serde(rename = "Unit")]
    units: Vec<Unit>,
}

impl Units {
    pub(super) fn of(info: &ModelInfo) -> Self {
        Units {
            units: info
                .units
                .iter()
                .map(|u| Unit {
                    name: u.name.clone(),
                    base: u.base_unit.map(|b| Base {
                        kg: b.kg,
                        m: b.m,
                        s: b.s,
                        a: b.a,
                        k: b.k,
                        mol: b.mol,
                        cd: b.cd,
                        rad: b.rad,
                        factor: b.factor,
                    }),
                    display: u.display_units.iter().map(|d| Display { name: d.name.clone(), factor: d.factor }).collect(),
                })
                .collect(),
        }
    }

    pub(super) fn is_empty(&self) -> bool {
        self.units.is_empty()
    }
}

#[derive(Serialize)]
pub(super) struct Unit {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "BaseUnit", skip_serializing_if = "Option::is_none")]
    base: Option<Base>,
    #[serde(rename = "DisplayUnit")]
    display: Vec<Display>,
}

fn zero(v: &i32) -> bool {
    *v == 0
}

#[derive(Serialize)]
pub(super) struct Base {
    #[serde(rename = "@kg", skip_serializing_if = "zero")]
    kg: i32,
    #[serde(rename = "@m", skip_serializing_if = "zero")]
    m: i32,
    #[serde(rename = "@s", skip_serializing_if = "zero")]
    s: i32,
    #[serde(rename = "@A", skip_serializing_if = "zero")]
    a: i32,
    #[serde(rename = "@K", skip_serializing_if = "zero")]
    k: i32,
    #[serde(rename = "@mol", skip_serializing_if = "zero")]
    mol: i32,
    #[serde(rename = "@cd", skip_serializing_if = "zero")]
    cd: i32,
    #[serde(rename = "@rad", skip_serializing_if = "zero")]
    rad: i32,
    #[serde(rename = "@factor", skip_serializing_if = "one")]
    factor: f64,
}

fn one(v: &f64) -> bool {
    *v == 1.0
}

#[derive(Serialize)]
pub(super) struct Display {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@factor")]
    factor: f64,
}

#[derive(Serialize)]
pub(super) struct Categories<'a> {
    #[serde(rename = "Category")]
    categories: Vec<Category<'a>>,
}

impl<'a> Categories<'a> {
    pub(super) fn of(info: &'a ModelInfo) -> Self {
        Categories { categories: info.log_categories.iter().map(|c| Category { name: &c.name, description: &c.description }).collect() }
    }

    pub(super) fn is_empty(&self) -> bool {
        self.categories.is_empty()
    }
}

#[derive(Serialize)]
pub(super) struct Category<'a> {
    #[serde(rename = "@name")]
    name: &'a str,
    #[serde(rename = "@description")]
    description: &'a str,
}

#[derive(Serialize)]
pub(super) struct Experiment {
    #[serde(rename = "@startTime")]
    start: f64,
    #[serde(rename = "@stopTime")]
    stop: f64,
    #[serde(rename = "@stepSize")]
    step: f64,
}

impl Experiment {
    pub(super) fn of(info: &ModelInfo) -> Option<Self> {
        info.default_experiment.map(|d| Experiment { start: d.start_time, stop: d.stop_time, step: d.step_size })
    }
}

#[derive(Serialize)]
struct Variables {
    #[serde(rename = "ScalarVariable")]
    variables: Vec<Scalar>,
}

#[derive(Serialize)]
struct Scalar {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@description")]
    description: String,
    #[serde(rename = "@causality")]
    causality: Causality,
    #[serde(rename = "@variability")]
    variability: Variability,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    initial: Option<Initial>,
    #[serde(rename = "$value")]
    value: TypeElement,
}

#[derive(Serialize)]
enum TypeElement {
    Real {
        #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
        unit: Option<String>,
        #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
        display_unit: Option<String>,
        #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
        min: Option<f64>,
        #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
        max: Option<f64>,
        #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
        start: Option<f64>,
        /// For a state derivative: the 1-based index of its state in ModelVariables.
        #[serde(rename = "@derivative", skip_serializing_if = "Option::is_none")]
        derivative: Option<usize>,
    },
    Integer {
        #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
        min: Option<i32>,
        #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
        max: Option<i32>,
        #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
        start: Option<i32>,
    },
    Boolean {
        #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
        start: Option<bool>,
    },
}

#[derive(Serialize)]
struct Structure {
    #[serde(rename = "Outputs", skip_serializing_if = "Unknowns::is_empty")]
    outputs: Unknowns,
    #[serde(rename = "Derivatives", skip_serializing_if = "Unknowns::is_empty")]
    derivatives: Unknowns,
    #[serde(rename = "InitialUnknowns", skip_serializing_if = "Unknowns::is_empty")]
    initial_unknowns: Unknowns,
}

#[derive(Serialize)]
struct Unknowns {
    #[serde(rename = "Unknown")]
    unknowns: Vec<Unknown>,
}

impl Unknowns {
    fn is_empty(&self) -> bool {
        self.unknowns.is_empty()
    }
}

#[derive(Serialize)]
struct Unknown {
    #[serde(rename = "@index")]
    index: usize,
    /// Space-separated 1-based indices; absent means "depends on all knowns".
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    dependencies: Option<String>,
}

impl<'a> Document<'a> {
    pub fn new(info: &'a ModelInfo, guid: &'a str) -> Self {
        let c = &info.capabilities;
        let index_of = |vr: u32| {
            info.variables
                .iter()
                .position(|v| v.value_reference == vr && v.var_type.kind() == BaseType::Real)
                .map(|i| i + 1)
                .expect("dependencies name declared Reals (inputs, states)")
        };
        // An output depends on the inputs it follows at once and, in Model Exchange (where the
        // continuous states are knowns too), on the states: all of them, the safe superset.
        let states = info.continuous_states();
        let outputs = info
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Output)
            .map(|(i, v)| {
                let mut knowns: Vec<usize> = v.output_dependencies.iter().map(|vr| index_of(*vr)).collect();
                if c.model_exchange {
                    knowns.extend(states.iter().map(|vr| index_of(*vr)));
                }
                knowns.sort_unstable();
                knowns.dedup();
                Unknown { index: i + 1, dependencies: Some(knowns.iter().map(usize::to_string).collect::<Vec<_>>().join(" ")) }
            })
            .collect();
        let variable_index = |vr: u32| {
            info.variables.iter().position(|v| v.value_reference == vr).map(|i| i + 1).expect("a derivative names a declared state")
        };
        // Every derivative depends on (potentially) every state and input: `dependencies` omitted.
        let derivatives = info
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.derivative_of.is_some())
            .map(|(i, _)| Unknown { index: i + 1, dependencies: None })
            .collect();
        let states = info.continuous_states();
        // Outputs and calculated parameters are computed at initialisation from (potentially) every
        // parameter and input: the conservative, always-correct declaration omits `dependencies`.
        // So are the derivatives, and the states not given exactly (FMI 2.0 §2.2.8).
        let initial_unknowns = info
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| {
                let computed_state = states.contains(&v.value_reference) && v.initial != Some(Initial::Exact);
                v.causality == Causality::CalculatedParameter
                    || (v.causality == Causality::Output && v.initial != Some(Initial::Exact))
                    || v.derivative_of.is_some()
                    || computed_state
            })
            .map(|(i, _)| Unknown { index: i + 1, dependencies: None })
            .collect();
        Document {
            fmi_version: "2.0",
            model_name: &info.model_name,
            guid,
            description: &info.description,
            author: &info.author,
            version: &info.version,
            license: &info.license,
            generation_tool: &info.generation_tool,
            naming: "structured",
            event_indicators: 0,
            model_exchange: c.model_exchange.then(|| ModelExchange {
                model_identifier: &info.model_identifier,
                needs_execution_tool: false,
                completed_step_not_needed: true,
                once_per_process: false,
                no_memory_management: c.can_not_use_memory_management_functions,
                get_set_state: c.can_get_and_set_fmu_state,
                serialize_state: c.can_serialize_fmu_state,
                directional_derivative: c.provides_directional_derivative,
            }),
            co_simulation: CoSimulation {
                model_identifier: &info.model_identifier,
                needs_execution_tool: false,
                variable_step: c.can_handle_variable_communication_step_size,
                interpolate_inputs: c.can_interpolate_inputs,
                max_output_derivative_order: c.max_output_derivative_order,
                asynchronous: false,
                once_per_process: false,
                no_memory_management: c.can_not_use_memory_management_functions,
                get_set_state: c.can_get_and_set_fmu_state,
                serialize_state: c.can_serialize_fmu_state,
                directional_derivative: false,
            },
            units: Units::of(info),
            log_categories: Categories::of(info),
            default_experiment: Experiment::of(info),
            variables: Variables {
                variables: info
                    .variables
                    .iter()
                    .map(|v| Scalar {
                        name: v.name.clone(),
                        value_reference: v.value_reference,
                        description: v.description.clone(),
                        causality: v.causality,
                        variability: v.variability,
                        initial: v.initial,
                        value: match &v.var_type {
                            VariableType::Real { unit, display_unit, min, max, start } => TypeElement::Real {
                                unit: unit.clone(),
                                display_unit: display_unit.clone(),
                                min: *min,
                                max: *max,
                                start: *start,
                                derivative: v.derivative_of.map(variable_index),
                            },
                            VariableType::Integer { min, max, start, .. } => TypeElement::Integer { min: *min, max: *max, start: *start },
                            VariableType::Boolean { start } => TypeElement::Boolean { start: *start },
                        },
                    })
                    .collect(),
            },
            structure: Structure {
                outputs: Unknowns { unknowns: outputs },
                derivatives: Unknowns { unknowns: derivatives },
                initial_unknowns: Unknowns { unknowns: initial_unknowns },
            },
        }
    }
}
