//! Co-simulation system descriptions of FMUs and their connections: an SSP 1.0 `SystemStructure.ssd`
//! (zipped with the FMUs into a `.ssp`) and the equivalent OSP `OspSystemStructure.xml` for libcosim.
//! Both are generated from the FMUs' own interfaces, so a connection to a missing or wrongly directed
//! variable cannot be written.

use crate::error::{Error, Result};
use crate::io::write_atomically;
use fmi2_slave::{Causality, ModelInfo, VariableType};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One FMU in the system, under an instance name.
pub struct Component<'a> {
    pub name: &'a str,
    pub info: &'a ModelInfo,
}

impl Component<'_> {
    /// File name of the FMU inside the SSP's `resources/` and beside the OSP file.
    pub fn fmu_file(&self) -> String {
        format!("{}.fmu", self.info.model_identifier)
    }
}

/// output `from.0`.`from.1` drives input `to.0`.`to.1`.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    pub from: (String, String),
    pub to: (String, String),
}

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

mod ssd {
    use serde::Serialize;

    #[derive(Serialize)]
    pub struct Description {
        #[serde(rename = "@xmlns:ssd")]
        pub ns_ssd: &'static str,
        #[serde(rename = "@xmlns:ssc")]
        pub ns_ssc: &'static str,
        #[serde(rename = "@version")]
        pub version: &'static str,
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "ssd:System")]
        pub system: System,
        #[serde(rename = "ssd:DefaultExperiment")]
        pub experiment: Experiment,
    }

    #[derive(Serialize)]
    pub struct System {
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "ssd:Elements")]
        pub elements: Elements,
        #[serde(rename = "ssd:Connections")]
        pub connections: Connections,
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
        Real,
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
    pub struct Connection {
        #[serde(rename = "@startElement")]
        pub start_element: String,
        #[serde(rename = "@startConnector")]
        pub start_connector: String,
        #[serde(rename = "@endElement")]
        pub end_element: String,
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

/// `SystemStructure.ssd` (SSP 1.0): the components with their inputs and outputs, the connections.
pub fn ssd_xml(name: &str, components: &[Component], connections: &[Connection], experiment: Experiment) -> Result<String> {
    check(components, connections)?;
    let description = ssd::Description {
        ns_ssd: "http://ssp-standard.org/SSP1/SystemStructureDescription",
        ns_ssc: "http://ssp-standard.org/SSP1/SystemStructureCommon",
        version: "1.0",
        name: name.to_string(),
        system: ssd::System {
            name: name.to_string(),
            elements: ssd::Elements {
                components: components
                    .iter()
                    .map(|c| ssd::Component {
                        name: c.name.to_string(),
                        kind: "application/x-fmu-sharedlibrary",
                        source: format!("resources/{}", c.fmu_file()),
                        connectors: ssd::Connectors {
                            connectors: c
                                .info
                                .variables
                                .iter()
                                .filter(|v| matches!(v.causality, Causality::Input | Causality::Output))
                                .map(|v| ssd::Connector {
                                    name: v.name.clone(),
                                    kind: if v.causality == Causality::Input { "input" } else { "output" },
                                    type_: match v.var_type {
                                        VariableType::Real { .. } => ssd::Type::Real,
                                        VariableType::Integer { .. } => ssd::Type::Integer,
                                        VariableType::Boolean { .. } => ssd::Type::Boolean,
                                    },
                                })
                                .collect(),
                        },
                    })
                    .collect(),
            },
            connections: ssd::Connections {
                connections: connections
                    .iter()
                    .map(|k| ssd::Connection {
                        start_element: k.from.0.clone(),
                        start_connector: k.from.1.clone(),
                        end_element: k.to.0.clone(),
                        end_connector: k.to.1.clone(),
                    })
                    .collect(),
            },
        },
        experiment: ssd::Experiment { start: experiment.start_s, stop: experiment.stop_s },
    };
    Ok(to_xml("ssd:SystemStructureDescription", &description))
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
                .map(|c| osp::Simulator { name: c.name.to_string(), source: c.fmu_file(), step: experiment.step_s })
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

/// The system's two files in `out_dir`, one for each kind of importer: `<name>.ssp` (SSP 1.0, the
/// FMUs inside; `fmus` are their file names and bytes) and `OspSystemStructure.xml` (libcosim,
/// referencing the FMUs beside it). Returns their paths.
pub fn write_system(
    out_dir: &Path,
    name: &str,
    components: &[Component],
    connections: &[Connection],
    experiment: Experiment,
    fmus: &[(String, Vec<u8>)],
) -> Result<(PathBuf, PathBuf)> {
    let ssd = ssd_xml(name, components, connections, experiment)?;
    let ssp = out_dir.join(format!("{name}.ssp"));
    write_atomically(&ssp, &ssp_archive(&ssd, fmus)?)?;
    let osp = out_dir.join("OspSystemStructure.xml");
    write_atomically(&osp, osp_xml(components, connections, experiment)?.as_bytes())?;
    Ok((ssp, osp))
}

/// The `.ssp` archive: `SystemStructure.ssd` and the FMUs under `resources/`, deterministic like the FMUs.
pub fn ssp_archive(ssd: &str, fmus: &[(String, Vec<u8>)]) -> Result<Vec<u8>> {
    let mut entries: Vec<(String, &[u8])> = vec![("SystemStructure.ssd".into(), ssd.as_bytes())];
    entries.extend(fmus.iter().map(|(name, bytes)| (format!("resources/{name}"), bytes.as_slice())));
    crate::export::fmu::deterministic_zip(entries)
}
