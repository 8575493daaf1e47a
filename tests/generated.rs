//! The book's tables are generated from the variable and parameter tables, and kept current here
//! (`SHUTTER_FMU_BLESS=1 cargo test --test generated` rewrites them). The committed modelDescription
//! files are checked where the interfaces are built, in `crates/shutter-fmi/tests/model_description.rs`.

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
fn book_tables_are_current() {
    check_section("docs/fmu.md", "fmu-variables", &export::fmu::variable_table_markdown(fmu::model_info()));
    check_section("docs/chain.md", "pointing-variables", &export::fmu::variable_table_markdown(pointing::model_info()));
    check_section("docs/cli.md", "parameters", &cli::parameter_listing(true));
}
