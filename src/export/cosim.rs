//! Co-simulation system descriptions of FMUs and their connections: an SSP 1.0 `SystemStructure.ssd`
//! (zipped with the FMUs into a `.ssp`) and the equivalent OSP `OspSystemStructure.xml` for libcosim.
//! Both are generated from the FMUs' own interfaces, so a connection to a missing or wrongly directed
//! variable cannot be written.

use crate::error::{Error, Result};
use crate::io::write_atomically;
use fmi_slave::{Causality, ModelInfo, VariableType};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One FMU in the system, under an instance name, with the values its parameters are to take.
pub struct Component<'a> {
    pub name: &'a str,
    pub info: &'a ModelInfo,
    /// Values other than the FMU's start values, by parameter name (checked by the caller).
    pub overrides: Vec<(String, ParameterValue)>,
}

/// The value of one parameter in a parameter set, in its FMU's type and declared unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParameterValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

impl Component<'_> {
    /// File name of the FMU inside the SSP's `resources/` and beside the OSP file.
    pub fn fmu_file(&self) -> String {
        format!("{}.fmu", self.info.model_identifier)
    }

    /// File name of the component's parameter set inside the SSP's `resources/`.
    pub fn ssv_file(&self) -> String {
        format!("{}.ssv", self.name)
    }

    /// Every parameter of the FMU with the value the system gives it: the override, or the start
    /// value. The set is complete, so that it reads as the system's parameterisation by itself.
    pub fn parameter_set(&self) -> Vec<(&str, ParameterValue, Option<&str>)> {
        self.info
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
            .filter_map(|v| {
                let given = self.overrides.iter().find(|(n, _)| *n == v.name).map(|(_, x)| *x);
                let (start, unit) = match &v.var_type {
                    VariableType::Real { start, unit, .. } => (start.map(ParameterValue::Real), unit.as_deref()),
                    VariableType::Integer { start, .. } => (start.map(ParameterValue::Integer), None),
                    VariableType::Boolean { start } => (start.map(ParameterValue::Boolean), None),
                };
                Some((v.name.as_str(), given.or(start)?, unit))
            })
            .collect()
    }
}

/// output `from.0`.`from.1` drives input `to.0`.`to.1`.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    pub from: (String, String),
    pub to: (String, String),
}

/// OMSimulator's namespace for its annotations (as its own SSPs declare it).
const OMS_NAMESPACE: &str = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd";
/// The tolerance OMSimulator's fixed-step master is given (its own default); the FMUs' solvers take
/// theirs from their parameters, not from the master.
const OMS_RELATIVE_TOLERANCE: f64 = 1e-4;

/// The experiment the system descriptions announce.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Experiment {
    pub start_s: f64,
    pub stop_s: f64,
    pub step_s: f64,
}

impl Connection {
    /// Every input of `to` that `from` has an output of the same name for, in `to`'s variable order:
    /// how two FMUs built to fit (the shutter's plate loads, the pointing model's load inputs) wire up.
    pub fn by_name(from: &Component, to: &Component) -> Vec<Connection> {
        to.info
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Input)
            .filter(|v| from.info.variable_by_name(&v.name).is_some_and(|o| o.causality == Causality::Output))
            .map(|v| Connection { from: (from.name.to_string(), v.name.clone()), to: (to.name.to_string(), v.name.clone()) })
            .collect()
    }
}

fn check(components: &[Component], connections: &[Connection]) -> Result<()> {
    let find = |(c, v): &(String, String), causality: Causality| {
        let component =
            components.iter().find(|k| k.name == c).ok_or_else(|| Error::Input(format!("connection names unknown component '{c}'")))?;
        let variable = component
            .info
            .variable_by_name(v)
            .ok_or_else(|| Error::Input(format!("{c} ({}) has no variable '{v}'", component.info.model_identifier)))?;
        if variable.causality != causality {
            return Err(Error::Input(format!("{c}.{v} is {:?}, a connection needs {causality:?}", variable.causality)));
        }
        Ok(())
    };
    for k in connections {
        find(&k.from, Causality::Output)?;
        find(&k.to, Causality::Input)?;
    }
    Ok(())
}

/// What the SSD and the SSV share (SystemStructureCommon): unit definitions.
mod ssc {
    use serde::Serialize;

    #[derive(Serialize)]
    pub struct Units {
        #[serde(rename = "ssc:Unit")]
        pub units: Vec<Unit>,
    }

    impl Units {
        pub fn is_empty(&self) -> bool {
            self.units.is_empty()
        }
    }

    #[derive(Serialize)]
    pub struct Unit {
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "ssc:BaseUnit")]
        pub base: BaseUnit,
    }

    fn zero(v: &i32) -> bool {
        *v == 0
    }

    #[derive(Serialize)]
    pub struct BaseUnit {
        #[serde(rename = "@kg", skip_serializing_if = "zero")]
        pub kg: i32,
        #[serde(rename = "@m", skip_serializing_if = "zero")]
        pub m: i32,
        #[serde(rename = "@s", skip_serializing_if = "zero")]
        pub s: i32,
        #[serde(rename = "@A", skip_serializing_if = "zero")]
        pub a: i32,
        #[serde(rename = "@K", skip_serializing_if = "zero")]
        pub k: i32,
        #[serde(rename = "@mol", skip_serializing_if = "zero")]
        pub mol: i32,
        #[serde(rename = "@cd", skip_serializing_if = "zero")]
        pub cd: i32,
        #[serde(rename = "@rad", skip_serializing_if = "zero")]
        pub rad: i32,
        #[serde(rename = "@factor", skip_serializing_if = "one")]
        pub factor: f64,
    }

    fn one(v: &f64) -> bool {
        *v == 1.0
    }
}

/// The SSP unit definitions of `names` from the models' own (FMI units with SI exponents; a unit
/// without them, N/m^1.5, cannot be written in SSP's unit model and is left out).
fn ssp_units<'a>(infos: impl IntoIterator<Item = &'a ModelInfo>, names: &[&str]) -> ssc::Units {
    let definitions: Vec<&fmi_slave::UnitDefinition> = infos.into_iter().flat_map(|i| i.units.iter()).collect();
    let mut names: Vec<&str> = names.to_vec();
    names.sort_unstable();
    names.dedup();
    ssc::Units {
        units: names
            .iter()
            .filter_map(|name| {
                let b = definitions.iter().find(|u| u.name == *name)?.base_unit?;
                Some(ssc::Unit {
                    name: name.to_string(),
                    base: ssc::BaseUnit { kg: b.kg, m: b.m, s: b.s, a: b.a, k: b.k, mol: b.mol, cd: b.cd, rad: b.rad, factor: b.factor },
                })
            })
            .collect(),
    }
}

/// Whether the models define `unit` with SI exponents, so that SSP files can name it.
fn ssp_unit_defined(info: &ModelInfo, unit: &str) -> bool {
    info.units.iter().any(|u| u.name == unit && u.base_unit.is_some())
}

mod ssd {
    use serde::Serialize;

    #[derive(Serialize)]
    pub struct Description {
        #[serde(rename = "@xmlns:ssd")]
        pub ns_ssd: &'static str,
        #[serde(rename = "@xmlns:ssc")]
        pub ns_ssc: &'static str,
        #[serde(rename = "@xmlns:oms")]
        pub ns_oms: &'static str,
        #[serde(rename = "@version")]
        pub version: &'static str,
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "ssd:System")]
        pub system: System,
        #[serde(rename = "ssd:Units", skip_serializing_if = "super::ssc::Units::is_empty")]
        pub units: super::ssc::Units,
        #[serde(rename = "ssd:DefaultExperiment")]
        pub experiment: Experiment,
    }

    #[derive(Serialize)]
    pub struct System {
        #[serde(rename = "@name")]
        pub name: String,
        /// The system's own inputs and outputs, when it is to be used as a part of a larger one.
        #[serde(rename = "ssd:Connectors", skip_serializing_if = "Option::is_none")]
        pub connectors: Option<Connectors>,
        #[serde(rename = "ssd:Elements")]
        pub elements: Elements,
        #[serde(rename = "ssd:Connections")]
        pub connections: Connections,
        #[serde(rename = "ssd:Annotations")]
        pub annotations: SystemAnnotations,
    }

    /// The root system's vendor annotation that OMSimulator needs to load an SSP at all: its
    /// fixed-step master and step (an `ssc:Annotation`, which other tools skip).
    #[derive(Serialize)]
    pub struct SystemAnnotations {
        #[serde(rename = "ssc:Annotation")]
        pub annotation: OpenModelicaAnnotation,
    }

    #[derive(Serialize)]
    pub struct OpenModelicaAnnotation {
        #[serde(rename = "@type")]
        pub kind: &'static str,
        #[serde(rename = "oms:Annotations")]
        pub annotations: OmsAnnotations,
    }

    #[derive(Serialize)]
    pub struct OmsAnnotations {
        #[serde(rename = "oms:SimulationInformation")]
        pub simulation: SimulationInformation,
    }

    #[derive(Serialize)]
    pub struct SimulationInformation {
        #[serde(rename = "oms:FixedStepMaster")]
        pub master: FixedStepMaster,
    }

    #[derive(Serialize)]
    pub struct FixedStepMaster {
        #[serde(rename = "@description")]
        pub description: &'static str,
        #[serde(rename = "@stepSize")]
        pub step_size: f64,
        #[serde(rename = "@relativeTolerance")]
        pub relative_tolerance: f64,
    }

    #[derive(Serialize)]
    pub struct Elements {
        #[serde(rename = "ssd:Component")]
        pub components: Vec<Component>,
    }

    #[derive(Serialize)]
    pub struct Component {
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "@type")]
        pub kind: &'static str,
        #[serde(rename = "@source")]
        pub source: String,
        #[serde(rename = "ssd:Connectors")]
        pub connectors: Connectors,
        #[serde(rename = "ssd:ParameterBindings")]
        pub bindings: ParameterBindings,
    }

    #[derive(Serialize)]
    pub struct ParameterBindings {
        #[serde(rename = "ssd:ParameterBinding")]
        pub binding: ParameterBinding,
    }

    /// The component's parameter set, from a `.ssv` file of the archive.
    #[derive(Serialize)]
    pub struct ParameterBinding {
        #[serde(rename = "@source")]
        pub source: String,
    }

    #[derive(Serialize)]
    pub struct Connectors {
        #[serde(rename = "ssd:Connector")]
        pub connectors: Vec<Connector>,
    }

    #[derive(Serialize)]
    pub struct Connector {
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "@kind")]
        pub kind: &'static str,
        #[serde(rename = "$value")]
        pub type_: Type,
    }

    #[derive(Serialize)]
    pub enum Type {
        #[serde(rename = "ssc:Real")]
        Real {
            #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
            unit: Option<String>,
        },
        #[serde(rename = "ssc:Integer")]
        Integer,
        #[serde(rename = "ssc:Boolean")]
        Boolean,
    }

    #[derive(Serialize)]
    pub struct Connections {
        #[serde(rename = "ssd:Connection")]
        pub connections: Vec<Connection>,
    }

    #[derive(Serialize)]
    /// An element of None is the system itself (one of its own connectors).
    pub struct Connection {
        #[serde(rename = "@startElement", skip_serializing_if = "Option::is_none")]
        pub start_element: Option<String>,
        #[serde(rename = "@startConnector")]
        pub start_connector: String,
        #[serde(rename = "@endElement", skip_serializing_if = "Option::is_none")]
        pub end_element: Option<String>,
        #[serde(rename = "@endConnector")]
        pub end_connector: String,
    }

    #[derive(Serialize)]
    pub struct Experiment {
        #[serde(rename = "@startTime")]
        pub start: f64,
        #[serde(rename = "@stopTime")]
        pub stop: f64,
    }
}

fn to_xml<T: Serialize>(root: &str, value: &T) -> String {
    let mut text = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let mut serializer = quick_xml::se::Serializer::with_root(&mut text, Some(root)).expect("valid root name");
    serializer.indent(' ', 2);
    value.serialize(serializer).expect("the system description serialises");
    text.push('\n');
    text
}

/// The connectors a system shows to a larger one: `inputs` are (system connector, component input it
/// drives), `outputs` (component output, system connector it drives).
#[derive(Debug, Clone, PartialEq)]
pub struct SystemInterface {
    pub inputs: Vec<(String, (String, String))>,
    pub outputs: Vec<((String, String), String)>,
}

impl SystemInterface {
    /// The interface a system of these components has as one unit: every input no connection
    /// drives, and every output of the components that drive nothing (the chain's end), each under
    /// its own name.
    pub fn around(components: &[Component], connections: &[Connection]) -> Result<SystemInterface> {
        let mut inputs = Vec::new();
        let mut outputs = Vec::new();
        for c in components {
            let drives_something = connections.iter().any(|k| k.from.0 == c.name);
            for v in &c.info.variables {
                let at = (c.name.to_string(), v.name.clone());
                match v.causality {
                    Causality::Input if !connections.iter().any(|k| k.to == at) => inputs.push((v.name.clone(), at)),
                    Causality::Output if !drives_something => outputs.push((at, v.name.clone())),
                    _ => {}
                }
            }
        }
        let mut names: Vec<&String> = inputs.iter().map(|(n, _)| n).chain(outputs.iter().map(|(_, n)| n)).collect();
        names.sort();
        if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
            return Err(Error::Input(format!("two of the system's connectors would be named '{}'", w[0])));
        }
        Ok(SystemInterface { inputs, outputs })
    }
}

/// The SSD connector of a variable: its direction and type, Reals with their unit where SSP can
/// name it.
fn connector(info: &ModelInfo, name: &str, kind: &'static str) -> ssd::Connector {
    let v = info.variable_by_name(name).expect("checked against the interface");
    ssd::Connector {
        name: name.to_string(),
        kind,
        type_: match &v.var_type {
            VariableType::Real { unit, .. } => ssd::Type::Real { unit: unit.clone().filter(|u| ssp_unit_defined(info, u)) },
            VariableType::Integer { .. } => ssd::Type::Integer,
            VariableType::Boolean { .. } => ssd::Type::Boolean,
        },
    }
}

/// An SSD (SSP 1.0): the components with their inputs and outputs, the connections, the units of the
/// connectors. With an `interface` the system has connectors of its own, each connected inside, so
/// that it nests in a larger system as one unit.
pub fn ssd_xml(
    name: &str,
    components: &[Component],
    connections: &[Connection],
    interface: Option<&SystemInterface>,
    experiment: Experiment,
) -> Result<String> {
    check(components, connections)?;
    let component = |c: &str| components.iter().find(|k| k.name == c).expect("checked");
    let mut units: Vec<String> = Vec::new();
    let mut note_unit = |connector: &ssd::Connector| {
        if let ssd::Type::Real { unit: Some(u) } = &connector.type_ {
            units.push(u.clone());
        }
    };
    let elements: Vec<ssd::Component> = components
        .iter()
        .map(|c| {
            let connectors: Vec<ssd::Connector> = c
                .info
                .variables
                .iter()
                .filter(|v| matches!(v.causality, Causality::Input | Causality::Output))
                .map(|v| connector(c.info, &v.name, if v.causality == Causality::Input { "input" } else { "output" }))
                .collect();
            connectors.iter().for_each(&mut note_unit);
            ssd::Component {
                name: c.name.to_string(),
                kind: "application/x-fmu-sharedlibrary",
                source: format!("resources/{}", c.fmu_file()),
                connectors: ssd::Connectors { connectors },
                bindings: ssd::ParameterBindings { binding: ssd::ParameterBinding { source: format!("resources/{}", c.ssv_file()) } },
            }
        })
        .collect();
    let mut wires: Vec<ssd::Connection> = connections
        .iter()
        .map(|k| ssd::Connection {
            start_element: Some(k.from.0.clone()),
            start_connector: k.from.1.clone(),
            end_element: Some(k.to.0.clone()),
            end_connector: k.to.1.clone(),
        })
        .collect();
    let system_connectors = interface.map(|i| {
        let mut connectors = Vec::new();
        for (outer, (c, v)) in &i.inputs {
            let mut k = connector(component(c).info, v, "input");
            k.name = outer.clone();
            connectors.push(k);
            wires.push(ssd::Connection {
                start_element: None,
                start_connector: outer.clone(),
                end_element: Some(c.clone()),
                end_connector: v.clone(),
            });
        }
        for ((c, v), outer) in &i.outputs {
            let mut k = connector(component(c).info, v, "output");
            k.name = outer.clone();
            connectors.push(k);
            wires.push(ssd::Connection {
                start_element: Some(c.clone()),
                start_connector: v.clone(),
                end_element: None,
                end_connector: outer.clone(),
            });
        }
        connectors.iter().for_each(&mut note_unit);
        ssd::Connectors { connectors }
    });
    let description = ssd::Description {
        ns_ssd: "http://ssp-standard.org/SSP1/SystemStructureDescription",
        ns_ssc: "http://ssp-standard.org/SSP1/SystemStructureCommon",
        ns_oms: OMS_NAMESPACE,
        version: "1.0",
        name: name.to_string(),
        system: ssd::System {
            name: name.to_string(),
            connectors: system_connectors,
            elements: ssd::Elements { components: elements },
            connections: ssd::Connections { connections: wires },
            annotations: ssd::SystemAnnotations {
                annotation: ssd::OpenModelicaAnnotation {
                    kind: "org.openmodelica",
                    annotations: ssd::OmsAnnotations {
                        simulation: ssd::SimulationInformation {
                            master: ssd::FixedStepMaster {
                                description: "oms-ma",
                                step_size: experiment.step_s,
                                relative_tolerance: OMS_RELATIVE_TOLERANCE,
                            },
                        },
                    },
                },
            },
        },
        units: ssp_units(components.iter().map(|c| c.info), &units.iter().map(String::as_str).collect::<Vec<_>>()),
        experiment: ssd::Experiment { start: experiment.start_s, stop: experiment.stop_s },
    };
    Ok(to_xml("ssd:SystemStructureDescription", &description))
}

mod ssv {
    use serde::Serialize;

    #[derive(Serialize)]
    pub struct ParameterSet {
        #[serde(rename = "@xmlns:ssv")]
        pub ns_ssv: &'static str,
        #[serde(rename = "@xmlns:ssc")]
        pub ns_ssc: &'static str,
        #[serde(rename = "@version")]
        pub version: &'static str,
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "ssv:Parameters")]
        pub parameters: Parameters,
        #[serde(rename = "ssv:Units", skip_serializing_if = "super::ssc::Units::is_empty")]
        pub units: super::ssc::Units,
    }

    #[derive(Serialize)]
    pub struct Parameters {
        #[serde(rename = "ssv:Parameter")]
        pub parameters: Vec<Parameter>,
    }

    #[derive(Serialize)]
    pub struct Parameter {
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "$value")]
        pub value: Value,
    }

    #[derive(Serialize)]
    pub enum Value {
        #[serde(rename = "ssv:Real")]
        Real {
            #[serde(rename = "@value")]
            value: f64,
            #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
            unit: Option<String>,
        },
        #[serde(rename = "ssv:Integer")]
        Integer {
            #[serde(rename = "@value")]
            value: i32,
        },
        #[serde(rename = "ssv:Boolean")]
        Boolean {
            #[serde(rename = "@value")]
            value: bool,
        },
    }
}

/// A component's parameter set as an SSP 1.0 parameter-values file (`.ssv`): every parameter with
/// the value the system gives it, Reals in their FMU's declared unit. Units without SI exponents
/// (N/m^1.5) cannot be written in SSP's unit model; their values carry no unit attribute, and mean
/// the FMU's declared unit all the same.
pub fn ssv_xml(component: &Component) -> String {
    let set = component.parameter_set();
    let unit_of = |unit: Option<&str>| unit.filter(|u| ssp_unit_defined(component.info, u)).map(str::to_string);
    let used: Vec<&str> = set.iter().filter_map(|(_, _, unit)| *unit).collect();
    let parameter_set = ssv::ParameterSet {
        ns_ssv: "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
        ns_ssc: "http://ssp-standard.org/SSP1/SystemStructureCommon",
        version: "1.0",
        name: component.name.to_string(),
        parameters: ssv::Parameters {
            parameters: set
                .iter()
                .map(|(name, value, unit)| ssv::Parameter {
                    name: name.to_string(),
                    value: match *value {
                        ParameterValue::Real(value) => ssv::Value::Real { value, unit: unit_of(*unit) },
                        ParameterValue::Integer(value) => ssv::Value::Integer { value },
                        ParameterValue::Boolean(value) => ssv::Value::Boolean { value },
                    },
                })
                .collect(),
        },
        units: ssp_units([component.info], &used),
    };
    to_xml("ssv:ParameterSet", &parameter_set)
}

mod osp {
    use serde::Serialize;

    #[derive(Serialize)]
    pub struct Structure {
        #[serde(rename = "@xmlns")]
        pub ns: &'static str,
        #[serde(rename = "@version")]
        pub version: &'static str,
        #[serde(rename = "StartTime")]
        pub start: f64,
        #[serde(rename = "BaseStepSize")]
        pub step: f64,
        #[serde(rename = "Algorithm")]
        pub algorithm: &'static str,
        #[serde(rename = "Simulators")]
        pub simulators: Simulators,
        #[serde(rename = "Connections")]
        pub connections: Connections,
    }

    #[derive(Serialize)]
    pub struct Simulators {
        #[serde(rename = "Simulator")]
        pub simulators: Vec<Simulator>,
    }

    #[derive(Serialize)]
    pub struct Simulator {
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "@source")]
        pub source: String,
        #[serde(rename = "@stepSize")]
        pub step: f64,
        #[serde(rename = "InitialValues", skip_serializing_if = "InitialValues::is_empty")]
        pub initial_values: InitialValues,
    }

    #[derive(Serialize)]
    pub struct InitialValues {
        #[serde(rename = "InitialValue")]
        pub values: Vec<InitialValue>,
    }

    impl InitialValues {
        fn is_empty(&self) -> bool {
            self.values.is_empty()
        }
    }

    #[derive(Serialize)]
    pub struct InitialValue {
        #[serde(rename = "@variable")]
        pub variable: String,
        #[serde(rename = "$value")]
        pub value: Value,
    }

    #[derive(Serialize)]
    pub enum Value {
        Real {
            #[serde(rename = "@value")]
            value: f64,
        },
        Integer {
            #[serde(rename = "@value")]
            value: i32,
        },
        Boolean {
            #[serde(rename = "@value")]
            value: bool,
        },
    }

    #[derive(Serialize)]
    pub struct Connections {
        #[serde(rename = "VariableConnection")]
        pub connections: Vec<VariableConnection>,
    }

    #[derive(Serialize)]
    pub struct VariableConnection {
        #[serde(rename = "Variable")]
        pub ends: [Variable; 2],
    }

    #[derive(Serialize)]
    pub struct Variable {
        #[serde(rename = "@simulator")]
        pub simulator: String,
        #[serde(rename = "@name")]
        pub name: String,
    }
}

/// `OspSystemStructure.xml` for libcosim: the same system, FMUs referenced beside the file.
pub fn osp_xml(components: &[Component], connections: &[Connection], experiment: Experiment) -> Result<String> {
    check(components, connections)?;
    let structure = osp::Structure {
        ns: "http://opensimulationplatform.com/MSMI/OSPSystemStructure",
        version: "0.1",
        start: experiment.start_s,
        step: experiment.step_s,
        algorithm: "fixedStep",
        simulators: osp::Simulators {
            simulators: components
                .iter()
                .map(|c| osp::Simulator {
                    name: c.name.to_string(),
                    source: c.fmu_file(),
                    step: experiment.step_s,
                    // Only the values the system changes: the FMUs' start values hold for the rest.
                    initial_values: osp::InitialValues {
                        values: c
                            .overrides
                            .iter()
                            .map(|(name, value)| osp::InitialValue {
                                variable: name.clone(),
                                value: match *value {
                                    ParameterValue::Real(value) => osp::Value::Real { value },
                                    ParameterValue::Integer(value) => osp::Value::Integer { value },
                                    ParameterValue::Boolean(value) => osp::Value::Boolean { value },
                                },
                            })
                            .collect(),
                    },
                })
                .collect(),
        },
        connections: osp::Connections {
            connections: connections
                .iter()
                .map(|k| osp::VariableConnection {
                    ends: [
                        osp::Variable { simulator: k.from.0.clone(), name: k.from.1.clone() },
                        osp::Variable { simulator: k.to.0.clone(), name: k.to.1.clone() },
                    ],
                })
                .collect(),
        },
    };
    Ok(to_xml("OspSystemStructure", &structure))
}

/// The SSD variant of the `.ssp` in which the system has connectors of its own, for a larger system
/// to include it as one component (`resources/<name>.ssp#Subsystem.ssd`). The default
/// `SystemStructure.ssd` has none: libcosim, which loads the default, refuses connections to a
/// system's own connectors.
pub const SUBSYSTEM_SSD: &str = "Subsystem.ssd";

/// The system's two files in `out_dir`, one for each kind of importer: `<name>.ssp` (SSP 1.0, the
/// FMUs inside; `fmus` are their file names and bytes) with the default SSD and the
/// [`SUBSYSTEM_SSD`] variant, and `OspSystemStructure.xml` (libcosim, referencing the FMUs beside
/// it). Returns their paths.
pub fn write_system(
    out_dir: &Path,
    name: &str,
    components: &[Component],
    connections: &[Connection],
    experiment: Experiment,
    fmus: &[(String, Vec<u8>)],
) -> Result<(PathBuf, PathBuf)> {
    let ssd = ssd_xml(name, components, connections, None, experiment)?;
    let interface = SystemInterface::around(components, connections)?;
    let subsystem = ssd_xml(name, components, connections, Some(&interface), experiment)?;
    let ssp = out_dir.join(format!("{name}.ssp"));
    let mut resources: Vec<(String, Vec<u8>)> = fmus.to_vec();
    resources.extend(components.iter().map(|c| (c.ssv_file(), ssv_xml(c).into_bytes())));
    write_atomically(&ssp, &ssp_archive(&[("SystemStructure.ssd", &ssd), (SUBSYSTEM_SSD, &subsystem)], &resources)?)?;
    let osp = out_dir.join("OspSystemStructure.xml");
    write_atomically(&osp, osp_xml(components, connections, experiment)?.as_bytes())?;
    Ok((ssp, osp))
}

/// The `.ssp` archive: its SSDs (`SystemStructure.ssd`, the default, among them) at the root, and the
/// FMUs and parameter sets under `resources/`, deterministic like the FMUs.
pub fn ssp_archive(ssds: &[(&str, &str)], fmus: &[(String, Vec<u8>)]) -> Result<Vec<u8>> {
    let mut entries: Vec<(String, &[u8])> = ssds.iter().map(|(name, text)| (name.to_string(), text.as_bytes())).collect();
    entries.extend(fmus.iter().map(|(name, bytes)| (format!("resources/{name}"), bytes.as_slice())));
    crate::export::fmu::deterministic_zip(entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain() -> (Vec<Component<'static>>, Vec<Connection>) {
        let components = vec![
            Component { name: "shutter", info: shutter_fmi::shutter::model_info(), overrides: Vec::new() },
            Component { name: "pointing", info: shutter_fmi::pointing::model_info(), overrides: Vec::new() },
        ];
        let connections = Connection::by_name(&components[0], &components[1]);
        (components, connections)
    }

    #[test]
    fn the_interface_is_what_nothing_inside_drives_and_what_the_chains_end_gives() {
        let (components, connections) = chain();
        let interface = SystemInterface::around(&components, &connections).unwrap();
        let shutter_input = |name: &str| (name.to_string(), ("shutter".to_string(), name.to_string()));
        assert_eq!(interface.inputs, vec![shutter_input("omega"), shutter_input("omega_dot")]);
        let pointing_outputs: Vec<String> =
            components[1].info.variables.iter().filter(|v| v.causality == Causality::Output).map(|v| v.name.clone()).collect();
        assert_eq!(interface.outputs.iter().map(|(_, n)| n.clone()).collect::<Vec<_>>(), pointing_outputs);
        assert!(interface.outputs.iter().all(|((c, v), n)| c == "pointing" && v == n));
        // The shutter's loads drive the pointing model: none of them is the system's.
        assert!(!interface.outputs.iter().any(|((c, _), _)| c == "shutter"));
        // Two shutters side by side would both show their omega.
        let twice = [
            Component { name: "a", info: components[0].info, overrides: Vec::new() },
            Component { name: "b", info: components[0].info, overrides: Vec::new() },
        ];
        let message = SystemInterface::around(&twice, &[]).unwrap_err().to_string();
        assert!(message.contains("two of the system's connectors would be named"), "{message}");
    }

    #[test]
    fn the_subsystem_variant_wires_each_system_connector_inside() {
        let (components, connections) = chain();
        let interface = SystemInterface::around(&components, &connections).unwrap();
        let experiment = Experiment { start_s: 0.0, stop_s: 2.42, step_s: 1e-4 };
        let flat = ssd_xml("S", &components, &connections, None, experiment).unwrap();
        let nested = ssd_xml("S", &components, &connections, Some(&interface), experiment).unwrap();
        assert!(!flat.contains("<ssd:Connection startConnector="), "the default has no system connectors");
        assert!(nested.contains(r#"<ssd:Connection startConnector="omega" endElement="shutter" endConnector="omega"/>"#));
        assert!(nested.contains(r#"<ssd:Connection startElement="pointing" startConnector="psf.ree80" endConnector="psf.ree80"/>"#));
        assert!(nested.contains(r#"<ssd:Connection startConnector="omega_dot" endElement="shutter" endConnector="omega_dot"/>"#));
        assert_eq!(nested.matches("<ssd:Connection ").count(), connections.len() + 2 + interface.outputs.len());
        // OMSimulator's annotation closes the root system, with the experiment's step.
        for ssd in [&flat, &nested] {
            let annotation = r#"<ssd:Annotations><ssc:Annotation type="org.openmodelica"><oms:Annotations><oms:SimulationInformation><oms:FixedStepMaster description="oms-ma" stepSize="0.0001" relativeTolerance="0.0001"/></oms:SimulationInformation></oms:Annotations></ssc:Annotation></ssd:Annotations></ssd:System>"#;
            let compact: String = ssd.lines().map(str::trim).collect();
            assert!(compact.contains(annotation), "{ssd}");
            assert!(ssd.contains(r#"xmlns:oms="https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd""#));
        }
        // Connector units are defined once at the end, with their exponents.
        assert!(nested.contains(r#"<ssc:Unit name="rad/s">"#) && nested.contains(r#"<ssc:Real unit="arcsec"/>"#));
        assert_eq!(flat.matches("<ssc:Unit ").count(), nested.matches("<ssc:Unit ").count());
    }
}
