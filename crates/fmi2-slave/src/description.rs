//! The model's interface as data (variables, units, capabilities) and its `modelDescription.xml`.
//!
//! A model declares one [`ModelInfo`]; value references, the XML, the GUID and any documentation are
//! all derived from it, so they cannot disagree.

use serde::Serialize;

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
    Real { unit: Option<String>, display_unit: Option<String>, min: Option<f64>, max: Option<f64>, start: Option<f64> },
    Integer { min: Option<i32>, max: Option<i32>, start: Option<i32> },
    Boolean { start: Option<bool> },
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
        }
    }
}

/// The phases in which values may be set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialization,
    Stepping,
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

    pub fn variable_by_name(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    fn xml_with_guid(&self, guid: &str) -> String {
        let document = xml::Document::new(self, guid);
        let mut text = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let mut serializer = quick_xml::se::Serializer::with_root(&mut text, Some("fmiModelDescription"))
            .expect("fmiModelDescription is a valid element name");
        serializer.indent(' ', 2);
        document.serialize(serializer).expect("the model description serialises to XML");
        text.push('\n');
        text
    }
}

/// The XML schema's shape, for serde: attributes are `@`-prefixed.
mod xml {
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

    #[derive(Serialize)]
    struct Units {
        #[serde(rename = "Unit")]
        units: Vec<Unit>,
    }

    impl Units {
        fn is_empty(&self) -> bool {
            self.units.is_empty()
        }
    }

    #[derive(Serialize)]
    struct Unit {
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
    struct Base {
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
    struct Display {
        #[serde(rename = "@name")]
        name: String,
        #[serde(rename = "@factor")]
        factor: f64,
    }

    #[derive(Serialize)]
    struct Categories<'a> {
        #[serde(rename = "Category")]
        categories: Vec<Category<'a>>,
    }

    impl Categories<'_> {
        fn is_empty(&self) -> bool {
            self.categories.is_empty()
        }
    }

    #[derive(Serialize)]
    struct Category<'a> {
        #[serde(rename = "@name")]
        name: &'a str,
        #[serde(rename = "@description")]
        description: &'a str,
    }

    #[derive(Serialize)]
    struct Experiment {
        #[serde(rename = "@startTime")]
        start: f64,
        #[serde(rename = "@stopTime")]
        stop: f64,
        #[serde(rename = "@stepSize")]
        step: f64,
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
                    .expect("dependencies name declared inputs")
            };
            let outputs = info
                .variables
                .iter()
                .enumerate()
                .filter(|(_, v)| v.causality == Causality::Output)
                .map(|(i, v)| Unknown {
                    index: i + 1,
                    dependencies: Some(v.output_dependencies.iter().map(|vr| index_of(*vr).to_string()).collect::<Vec<_>>().join(" ")),
                })
                .collect();
            // Outputs and calculated parameters are computed at initialisation from (potentially) every
            // parameter and input: the conservative, always-correct declaration omits `dependencies`.
            let initial_unknowns = info
                .variables
                .iter()
                .enumerate()
                .filter(|(_, v)| {
                    v.causality == Causality::CalculatedParameter || (v.causality == Causality::Output && v.initial != Some(Initial::Exact))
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
                units: Units {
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
                },
                log_categories: Categories {
                    categories: info.log_categories.iter().map(|c| Category { name: &c.name, description: &c.description }).collect(),
                },
                default_experiment: info.default_experiment.map(|d| Experiment {
                    start: d.start_time,
                    stop: d.stop_time,
                    step: d.step_size,
                }),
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
                                },
                                VariableType::Integer { min, max, start } => TypeElement::Integer { min: *min, max: *max, start: *start },
                                VariableType::Boolean { start } => TypeElement::Boolean { start: *start },
                            },
                        })
                        .collect(),
                },
                structure: Structure { outputs: Unknowns { unknowns: outputs }, initial_unknowns: Unknowns { unknowns: initial_unknowns } },
            }
        }
    }
}
