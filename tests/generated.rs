//! Files generated from the variable tables are committed so that reviews see every interface change;
//! these tests keep them current. `SHUTTER_FMU_BLESS=1 cargo test --test generated` rewrites them.

use shutter_fmi::pointing;
use shutter_fmi::shutter as fmu;
use shutter_fmu::cli;
use shutter_fmu::export;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn bless() -> bool {
    std::env::var_os("SHUTTER_FMU_BLESS").is_some()
}

/// Checks (or, when blessing, rewrites) the text between `<!-- BEGIN name -->` and `<!-- END name -->`.
fn check_section(file: &str, name: &str, generated: &str) {
    let path = root().join(file);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let begin = format!("<!-- BEGIN {name} -->\n");
    let end = format!("<!-- END {name} -->");
    let start = text.find(&begin).unwrap_or_else(|| panic!("{file} has no {begin:?} marker")) + begin.len();
    let stop = text[start..].find(&end).unwrap_or_else(|| panic!("{file} has no {end:?} marker")) + start;
    if &text[start..stop] == generated {
        return;
    }
    if bless() {
        let updated = format!("{}{generated}{}", &text[..start], &text[stop..]);
        std::fs::write(&path, updated).unwrap();
    } else {
        panic!("{file}: section {name} is out of date; run `SHUTTER_FMU_BLESS=1 cargo test --test generated`");
    }
}

#[test]
fn model_description_files_are_current() {
    for info in [fmu::model_info(), pointing::model_info()] {
        check_file(&format!("modelDescription/{}.xml", info.model_identifier), &info.model_description_xml());
    }
}

fn check_file(file: &str, generated: &str) {
    let path = root().join(file);
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    if committed != generated {
        if bless() {
            std::fs::write(&path, generated).unwrap();
        } else {
            panic!("{} is out of date; run `SHUTTER_FMU_BLESS=1 cargo test --test generated`", path.display());
        }
    }
}

#[test]
fn readme_tables_are_current() {
    check_section("README.md", "fmu-variables", &export::fmu::variable_table_markdown(fmu::model_info()));
    check_section("README.md", "pointing-variables", &export::fmu::variable_table_markdown(pointing::model_info()));
    check_section("README.md", "parameters", &cli::parameter_listing(true));
}

#[test]
fn the_guid_follows_the_interface() {
    // Stable for one table and version (it is derived, not random) and different for another interface.
    let info = fmu::model_info();
    assert_eq!(info.guid(), info.clone().guid());
    let mut changed = info.clone();
    changed.variables[0].description.push_str(" (changed)");
    assert_ne!(changed.guid(), info.guid());
    assert!(info.model_description_xml().contains(&format!("guid=\"{}\"", fmu::guid())));
}
