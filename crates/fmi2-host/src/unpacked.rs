//! An FMU archive opened the way an importer opens it: unzipped into a folder of its own, its
//! modelDescription.xml read for the GUID, the model identifier, the default experiment and the
//! variables, and the binary for this platform found under `binaries/<platform>/`.

use quick_xml::events::{BytesStart, Event};
use std::path::{Path, PathBuf};

/// The FMI 2.0 platform folder of the machine this importer was built for: one of FMI 2.0's six,
/// or for another machine FMI 3.0's tuple, as FMI 2.0.4 §2.3 says (darwin64 serves both of a Mac's
/// machines, as in fmpy).
pub fn host_platform() -> &'static str {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("windows", "x86_64") => "win64",
        ("windows", _) => "win32",
        ("linux", "x86_64") => "linux64",
        ("linux", "aarch64") => "aarch64-linux",
        ("linux", _) => "linux32",
        ("macos", _) => "darwin64",
        _ => "unknown",
    }
}

/// The shared-library extension FMI 2.0 uses in a platform folder.
pub fn library_extension(platform: &str) -> &'static str {
    if platform.starts_with("win") {
        "dll"
    } else if platform.starts_with("darwin") {
        "dylib"
    } else {
        "so"
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

/// One ScalarVariable of modelDescription.xml, as much of it as an importer's run needs.
#[derive(Debug, Clone)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    /// `causality` as written (FMI 2.0's default is `local`).
    pub causality: String,
    pub kind: Kind,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    pub start_s: Option<f64>,
    pub stop_s: Option<f64>,
    pub step_s: Option<f64>,
}

/// What an importer's run needs of modelDescription.xml.
#[derive(Debug, Clone)]
pub struct ModelDescription {
    pub guid: String,
    pub model_name: String,
    pub model_identifier: String,
    pub default_experiment: DefaultExperiment,
    pub variables: Vec<Variable>,
    /// Model Exchange's continuous states: one per Real that declares itself a derivative.
    pub state_count: usize,
}

impl ModelDescription {
    pub fn variable(&self, name: &str) -> Result<&Variable, String> {
        self.variables.iter().find(|v| v.name == name).ok_or_else(|| format!("the model has no variable '{name}'"))
    }
}

/// An unzipped FMU; the folder is removed when this is dropped.
#[derive(Debug)]
pub struct UnpackedFmu {
    folder: tempfile::TempDir,
    pub description: ModelDescription,
}

impl UnpackedFmu {
    /// Unzips `fmu` into a new temporary folder and reads its modelDescription.xml.
    pub fn open(fmu: &Path) -> Result<UnpackedFmu, String> {
        let file = std::fs::File::open(fmu).map_err(|e| format!("opening {}: {e}", fmu.display()))?;
        let mut archive = zip::ZipArchive::new(file).map_err(|e| format!("{} is not a zip archive: {e}", fmu.display()))?;
        let folder = tempfile::Builder::new().prefix("fmu-").tempdir().map_err(|e| format!("creating a folder to unzip into: {e}"))?;
        // `extract` refuses entries that would land outside the folder.
        archive.extract(folder.path()).map_err(|e| format!("unzipping {}: {e}", fmu.display()))?;
        let xml_path = folder.path().join("modelDescription.xml");
        let xml = std::fs::read_to_string(&xml_path).map_err(|e| format!("{} has no readable modelDescription.xml: {e}", fmu.display()))?;
        let description = parse_model_description(&xml)?;
        Ok(UnpackedFmu { folder, description })
    }

    pub fn folder(&self) -> &Path {
        self.folder.path()
    }

    /// `binaries/<platform>/<modelIdentifier>.<ext>`, if the FMU carries it.
    pub fn binary(&self, platform: &str) -> Result<PathBuf, String> {
        let identifier = &self.description.model_identifier;
        let path = self.folder().join("binaries").join(platform).join(format!("{identifier}.{}", library_extension(platform)));
        if path.is_file() {
            Ok(path)
        } else {
            let mut carried: Vec<String> = std::fs::read_dir(self.folder().join("binaries"))
                .into_iter()
                .flatten()
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect();
            carried.sort();
            Err(format!(
                "the FMU has no binaries/{platform}/{identifier}.{} (it carries: {})",
                library_extension(platform),
                carried.join(", ")
            ))
        }
    }

    /// The `fmuResourceLocation` an importer passes: a file URI of the `resources` folder.
    pub fn resource_uri(&self) -> String {
        file_uri(&self.folder().join("resources"))
    }
}

/// One file of an FMU (or any zip) without unpacking the rest, as its bytes; None when the archive
/// has no entry of that name.
pub fn archive_entry(archive: &Path, name: &str) -> Result<Option<Vec<u8>>, String> {
    let file = std::fs::File::open(archive).map_err(|e| format!("{}: {e}", archive.display()))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| format!("{} is not a zip archive: {e}", archive.display()))?;
    let mut entry = match zip.by_name(name) {
        Ok(entry) => entry,
        Err(zip::result::ZipError::FileNotFound) => return Ok(None),
        Err(e) => return Err(format!("{}: {name}: {e}", archive.display())),
    };
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut entry, &mut bytes).map_err(|e| format!("{}: {name}: {e}", archive.display()))?;
    Ok(Some(bytes))
}

/// `file:///C:/a/b` on Windows, `file:///a/b` elsewhere (RFC 8089), with spaces and the like escaped.
pub fn file_uri(path: &Path) -> String {
    let text = path.to_string_lossy().replace('\\', "/");
    let text = text.strip_prefix("//?/").unwrap_or(&text);
    let mut uri = String::from("file://");
    if !text.starts_with('/') {
        uri.push('/');
    }
    for byte in text.bytes() {
        match byte {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'/' | b'-' | b'_' | b'.' | b'~' | b':' => uri.push(byte as char),
            _ => uri.push_str(&format!("%{byte:02X}")),
        }
    }
    uri
}

fn attribute(element: &BytesStart, name: &str) -> Result<Option<String>, String> {
    for a in element.attributes() {
        let a = a.map_err(|e| format!("modelDescription.xml: {e}"))?;
        if a.key.as_ref() == name.as_bytes() {
            return Ok(Some(a.unescape_value().map_err(|e| format!("modelDescription.xml: {e}"))?.into_owned()));
        }
    }
    Ok(None)
}

fn number(element: &BytesStart, name: &str) -> Result<Option<f64>, String> {
    attribute(element, name)?
        .map(|text| text.trim().parse::<f64>().map_err(|e| format!("modelDescription.xml: {name}=\"{text}\": {e}")))
        .transpose()
}

/// Reads a modelDescription.xml (FMI 2.0 Co-Simulation) from its text.
pub fn parse_model_description(xml: &str) -> Result<ModelDescription, String> {
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut guid = None;
    let mut model_name = String::new();
    let mut model_identifier = None;
    let mut default_experiment = DefaultExperiment { start_s: None, stop_s: None, step_s: None };
    let mut variables = Vec::new();
    let mut open_variable: Option<(String, u32, String)> = None;
    let mut state_count = 0;
    loop {
        let event = reader.read_event().map_err(|e| format!("modelDescription.xml at byte {}: {e}", reader.buffer_position()))?;
        let (element, empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(e) if e.name().as_ref() == b"ScalarVariable" => {
                open_variable = None;
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        match element.name().as_ref() {
            b"fmiModelDescription" => {
                guid = attribute(element, "guid")?;
                model_name = attribute(element, "modelName")?.unwrap_or_default();
            }
            b"CoSimulation" => model_identifier = attribute(element, "modelIdentifier")?,
            b"DefaultExperiment" => {
                default_experiment = DefaultExperiment {
                    start_s: number(element, "startTime")?,
                    stop_s: number(element, "stopTime")?,
                    step_s: number(element, "stepSize")?,
                }
            }
            b"ScalarVariable" if !empty => {
                let name = attribute(element, "name")?.ok_or("modelDescription.xml: a ScalarVariable without a name")?;
                let vr =
                    attribute(element, "valueReference")?.ok_or_else(|| format!("modelDescription.xml: '{name}' has no valueReference"))?;
                let vr = vr.trim().parse().map_err(|e| format!("modelDescription.xml: valueReference of '{name}': {e}"))?;
                let causality = attribute(element, "causality")?.unwrap_or_else(|| "local".into());
                open_variable = Some((name, vr, causality));
            }
            tag @ (b"Real" | b"Integer" | b"Boolean" | b"String" | b"Enumeration") => {
                if let Some((name, value_reference, causality)) = open_variable.take() {
                    if tag == b"Real" && attribute(element, "derivative")?.is_some() {
                        state_count += 1;
                    }
                    let kind = match tag {
                        b"Real" => Kind::Real,
                        b"Boolean" => Kind::Boolean,
                        b"String" => Kind::String,
                        _ => Kind::Integer,
                    };
                    variables.push(Variable { name, value_reference, causality, kind });
                }
            }
            _ => {}
        }
    }
    Ok(ModelDescription {
        guid: guid.ok_or("modelDescription.xml has no guid")?,
        model_name,
        model_identifier: model_identifier.ok_or("modelDescription.xml declares no CoSimulation modelIdentifier")?,
        default_experiment,
        variables,
        state_count,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{g-1}">
  <CoSimulation modelIdentifier="Mid"/>
  <DefaultExperiment startTime="0" stopTime="2.5" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y &amp; z" valueReference="7" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="n" valueReference="3" causality="parameter" variability="fixed"><Integer start="2"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="9"><Real/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;

    #[test]
    fn reads_what_an_importer_needs() {
        let d = parse_model_description(XML).unwrap();
        assert_eq!((d.guid.as_str(), d.model_name.as_str(), d.model_identifier.as_str()), ("{g-1}", "M", "Mid"));
        assert_eq!(d.default_experiment, DefaultExperiment { start_s: Some(0.0), stop_s: Some(2.5), step_s: Some(0.001) });
        let summary: Vec<(&str, u32, &str, Kind)> =
            d.variables.iter().map(|v| (v.name.as_str(), v.value_reference, v.causality.as_str(), v.kind)).collect();
        assert_eq!(
            summary,
            [
                ("u", 0, "input", Kind::Real),
                ("y & z", 7, "output", Kind::Real),
                ("n", 3, "parameter", Kind::Integer),
                ("x", 9, "local", Kind::Real)
            ]
        );
    }

    #[test]
    fn a_description_without_guid_or_identifier_is_refused() {
        assert!(parse_model_description(&XML.replace(r#" guid="{g-1}""#, "")).unwrap_err().contains("no guid"));
        assert!(parse_model_description(&XML.replace("<CoSimulation modelIdentifier=\"Mid\"/>", ""))
            .unwrap_err()
            .contains("modelIdentifier"));
    }

    #[test]
    fn file_uris_follow_rfc_8089() {
        assert_eq!(file_uri(Path::new("/tmp/a b/resources")), "file:///tmp/a%20b/resources");
        assert_eq!(file_uri(Path::new(r"C:\Users\x\resources")), "file:///C:/Users/x/resources");
        assert_eq!(file_uri(Path::new(r"\\?\C:\x")), "file:///C:/x");
    }
}
