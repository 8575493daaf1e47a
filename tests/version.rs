//! One version everywhere: the workspace's (`[workspace.package] version` in Cargo.toml, which every
//! crate inherits) is the one `shutter-fmu --version` prints, the one each packaged FMU declares in
//! its modelDescription.xml (`version`, and `generationTool` "shutter-fmu <version>", FMI 2.0 and
//! 3.0 alike), the latest release of CHANGELOG.md and the `version:` of CITATION.cff.

use assert_cmd::Command;
use std::io::Read;
use std::path::{Path, PathBuf};

const VERSION: &str = env!("CARGO_PKG_VERSION");

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn read(file: &str) -> String {
    let path = root().join(file);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The attributes of the root element `fmiModelDescription` of a modelDescription.xml.
fn root_attributes(xml: &str, what: &str) -> Vec<(String, String)> {
    let mut reader = quick_xml::Reader::from_str(xml);
    loop {
        match reader.read_event().unwrap_or_else(|e| panic!("{what}: {e}")) {
            quick_xml::events::Event::Start(element) | quick_xml::events::Event::Empty(element) => {
                assert_eq!(element.name().as_ref(), b"fmiModelDescription", "{what}: the root element");
                return element
                    .attributes()
                    .map(|a| {
                        let a = a.unwrap_or_else(|e| panic!("{what}: {e}"));
                        (String::from_utf8_lossy(a.key.as_ref()).into_owned(), a.unescape_value().unwrap().into_owned())
                    })
                    .collect();
            }
            quick_xml::events::Event::Eof => panic!("{what}: no root element"),
            _ => {}
        }
    }
}

fn attribute<'a>(attributes: &'a [(String, String)], name: &str, what: &str) -> &'a str {
    attributes.iter().find(|(key, _)| key == name).map(|(_, value)| value.as_str()).unwrap_or_else(|| panic!("{what} has no {name}"))
}

/// The version and generation tool of a modelDescription.xml are this build's.
fn check_description(xml: &str, fmi_version: &str, what: &str) {
    let attributes = root_attributes(xml, what);
    assert_eq!(attribute(&attributes, "fmiVersion", what), fmi_version, "{what}");
    assert_eq!(attribute(&attributes, "version", what), VERSION, "{what}: the model's version");
    assert_eq!(attribute(&attributes, "generationTool", what), format!("shutter-fmu {VERSION}"), "{what}: generationTool");
}

fn archive_entry(fmu: &Path, name: &str) -> String {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap_or_else(|e| panic!("{}: {e}", fmu.display()))).unwrap();
    let mut entry = zip.by_name(name).unwrap_or_else(|_| panic!("{name} is not in {}", fmu.display()));
    let mut text = String::new();
    entry.read_to_string(&mut text).unwrap();
    text
}

#[test]
fn every_crate_takes_the_workspace_version() {
    let manifest: toml::Table = read("Cargo.toml").parse().unwrap();
    assert_eq!(manifest["workspace"]["package"]["version"].as_str(), Some(VERSION), "[workspace.package] version");
    let members = manifest["workspace"]["members"].as_array().unwrap();
    assert!(members.len() > 1, "{members:?}");
    for member in members {
        let file = format!("{}/Cargo.toml", member.as_str().unwrap());
        let crate_manifest: toml::Table = read(&file).parse().unwrap();
        let version = &crate_manifest["package"]["version"];
        assert_eq!(
            version.get("workspace").and_then(toml::Value::as_bool),
            Some(true),
            "{file}: `version.workspace = true`, not a number of its own ({version})"
        );
    }
}

#[test]
fn the_command_prints_the_version() {
    let output = Command::cargo_bin("shutter-fmu").unwrap().arg("--version").output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    assert_eq!(String::from_utf8_lossy(&output.stdout), format!("shutter-fmu {VERSION}\n"));
}

/// The models' interfaces and the committed descriptions (which tests elsewhere keep equal to them).
#[test]
fn the_model_descriptions_carry_the_version() {
    for info in [shutter_fmi::shutter::model_info(), shutter_fmi::pointing::model_info()] {
        let id = &info.model_identifier;
        assert_eq!(info.version, VERSION, "{id}");
        check_description(&info.model_description_xml(), "2.0", &format!("{id} (FMI 2.0)"));
        check_description(&info.model_description_xml_fmi3(), "3.0", &format!("{id} (FMI 3.0)"));
        check_description(&read(&format!("modelDescription/{id}.xml")), "2.0", &format!("modelDescription/{id}.xml"));
        check_description(&read(&format!("modelDescription/fmi3/{id}.xml")), "3.0", &format!("modelDescription/fmi3/{id}.xml"));
    }
}

/// What `package` writes: both models, both FMI versions.
#[test]
fn the_packaged_fmus_carry_the_version() {
    let Some(platform) = shutter_fmu::export::fmu::host_platform() else {
        eprintln!("skipped: no FMI platform folder for this host");
        return;
    };
    // The whole workspace, as scripts/build.sh builds it: one package alone would unify other
    // features and recompile what it shares.
    let built = fmi2_host::build_release(root(), &[]).unwrap_or_else(|e| panic!("{e}"));
    let library: PathBuf = fmi2_host::find_artifact(&built, "fmu_models", "cdylib").unwrap_or_else(|e| panic!("{e}")).path.clone();
    let dir = tempfile::tempdir().unwrap();
    let output = Command::cargo_bin("shutter-fmu")
        .unwrap()
        .args(["package", "--host-only", "--chain", "--fmi", "2,3", "--binary"])
        .arg(&library)
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(output.status.success(), "package on {platform}: {}", String::from_utf8_lossy(&output.stderr));
    for id in ["ShutterMicrovibration", "TelescopePointing"] {
        for (file, fmi_version) in [(format!("{id}.fmu"), "2.0"), (format!("{id}-fmi3.fmu"), "3.0")] {
            let xml = archive_entry(&dir.path().join(&file), "modelDescription.xml");
            check_description(&xml, fmi_version, &file);
        }
    }
}

/// Keep a Changelog: `## [Unreleased]` first, then the releases, newest first, as `## [x.y.z] - date`.
#[test]
fn the_changelog_s_latest_release_is_the_version_and_the_cited_one() {
    let changelog = read("CHANGELOG.md");
    let headings: Vec<&str> = changelog.lines().filter_map(|l| l.strip_prefix("## ")).collect();
    assert_eq!(headings.first().copied(), Some("[Unreleased]"), "CHANGELOG.md's first section: {headings:?}");
    let latest = headings.get(1).unwrap_or_else(|| panic!("CHANGELOG.md has no release: {headings:?}"));
    let (version, date) = latest.split_once(" - ").unwrap_or_else(|| panic!("`## [version] - date`, not `## {latest}`"));
    assert_eq!(version, format!("[{VERSION}]"), "CHANGELOG.md's latest release");
    let citation = read("CITATION.cff");
    let released: Vec<&str> =
        citation.lines().filter_map(|l| l.strip_prefix("date-released:")).map(|d| d.trim().trim_matches('"')).collect();
    assert_eq!(released, [date], "CITATION.cff's date-released is the release's date in CHANGELOG.md");
    let digits: Vec<&str> = date.split('-').collect();
    assert!(
        digits.len() == 3 && [4, 2, 2].iter().zip(&digits).all(|(n, d)| d.len() == *n && d.chars().all(|c| c.is_ascii_digit())),
        "the release date is YYYY-MM-DD: {date}"
    );
}

#[test]
fn the_citation_file_cites_the_version() {
    let citation = read("CITATION.cff");
    let versions: Vec<&str> = citation.lines().filter_map(|l| l.strip_prefix("version:")).map(|v| v.trim().trim_matches('"')).collect();
    assert_eq!(versions, [VERSION], "CITATION.cff's top-level version");
    assert!(citation.lines().any(|l| l == "cff-version: 1.2.0"), "CITATION.cff is CFF 1.2.0");
}
