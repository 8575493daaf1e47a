//! The models' interfaces are committed as `modelDescription/*.xml` at the repository's root, so that
//! reviews see every change of a variable, unit, range, start value or default experiment; these tests
//! keep the files current and the GUID tied to them. `SHUTTER_FMU_BLESS=1 cargo test -p shutter-fmi
//! --test model_description` rewrites the files.

use shutter_fmi::{pointing, shutter};
use std::path::Path;

#[test]
fn model_description_files_are_current() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for info in [shutter::model_info(), pointing::model_info()] {
        let path = root.join(format!("modelDescription/{}.xml", info.model_identifier));
        let generated = info.model_description_xml();
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        if committed == generated {
            continue;
        }
        if std::env::var_os("SHUTTER_FMU_BLESS").is_some() {
            std::fs::write(&path, generated).unwrap();
        } else {
            panic!("{} is out of date; run `SHUTTER_FMU_BLESS=1 cargo test -p shutter-fmi --test model_description`", path.display());
        }
    }
}

#[test]
fn the_guid_follows_the_interface() {
    // Stable for one table and version (it is derived, not random) and different for another interface.
    let info = shutter::model_info();
    assert_eq!(info.guid(), info.clone().guid());
    let mut changed = info.clone();
    changed.variables[0].description.push_str(" (changed)");
    assert_ne!(changed.guid(), info.guid());
    assert!(info.model_description_xml().contains(&format!("guid=\"{}\"", shutter::guid())));
}
