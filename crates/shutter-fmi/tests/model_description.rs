//! The models' interfaces are committed as `modelDescription/*.xml` (FMI 2.0) and
//! `modelDescription/fmi3/*.xml` (FMI 3.0) at the repository's root, so that reviews see every
//! change of a variable, unit, range, start value or default experiment; these tests
//! keep the files current and the GUID tied to them. `SHUTTER_FMU_BLESS=1 cargo test -p shutter-fmi
//! --test model_description` rewrites the files.

use shutter_fmi::{pointing, shutter};
use std::path::Path;

#[test]
fn model_description_files_are_current() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for (info, fmi3) in [shutter::model_info(), pointing::model_info()].into_iter().flat_map(|i| [(i, false), (i, true)]) {
        let folder = if fmi3 { "modelDescription/fmi3" } else { "modelDescription" };
        let path = root.join(format!("{folder}/{}.xml", info.model_identifier));
        let generated = if fmi3 { info.model_description_xml_fmi3() } else { info.model_description_xml() };
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        if committed == generated {
            continue;
        }
        if std::env::var_os("SHUTTER_FMU_BLESS").is_some() {
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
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

#[test]
fn both_versions_describe_the_same_model_under_the_same_token() {
    // The binary picks the model by this string in either version; FMI 3.0 adds `time` after the
    // table's value references and keeps every variable's.
    for info in [shutter::model_info(), pointing::model_info()] {
        let v3 = info.model_description_xml_fmi3();
        assert!(v3.contains(&format!("instantiationToken=\"{}\"", info.guid())), "{}", info.model_identifier);
        assert!(!v3.contains(" guid="));
        let time = info.time_value_reference();
        assert!(info.variables.iter().all(|v| v.value_reference < time));
        assert!(v3.contains(&format!("<Float64 name=\"time\" valueReference=\"{time}\" description=\"simulation time\" causality=\"independent\" variability=\"continuous\" unit=\"s\"/>")));
        for v in &info.variables {
            let element = match &v.var_type {
                fmi_slave::VariableType::Real { .. } => "Float64",
                fmi_slave::VariableType::Integer { labels, .. } if !labels.is_empty() => "Enumeration",
                fmi_slave::VariableType::Integer { .. } => "Int32",
                fmi_slave::VariableType::Boolean { .. } => "Boolean",
            };
            assert!(v3.contains(&format!("<{element} name=\"{}\" valueReference=\"{}\"", v.name, v.value_reference)), "{}", v.name);
        }
    }
}

#[test]
fn choices_are_enumerations_whose_items_are_their_labels() {
    let info = shutter::model_info();
    let v3 = info.model_description_xml_fmi3();
    let method = info.variable_by_name("solver.method").unwrap();
    let fmi_slave::VariableType::Integer { labels, start, .. } = &method.var_type else { panic!("solver.method is a choice") };
    let items: String = labels.iter().enumerate().map(|(k, l)| format!("\n      <Item name=\"{l}\" value=\"{k}\"/>")).collect();
    assert!(v3.contains(&format!("<EnumerationType name=\"solver.method.choices\">{items}\n    </EnumerationType>")), "{v3}");
    assert!(v3.contains(&format!("declaredType=\"solver.method.choices\" start=\"{}\"/>", start.unwrap())));
}

/// In Model Exchange the continuous states are knowns: FMI 2.0's Outputs list each output's
/// dependencies as the inputs it follows at once and every state (by index); FMI 3.0 leaves the
/// attribute out (every known), since importers read a list of value references differently
/// (OMSimulator as FMI 2.0-style indices).
#[test]
fn outputs_depend_on_the_states_in_model_exchange() {
    for info in [shutter::model_info(), pointing::model_info()] {
        assert!(info.capabilities.model_exchange);
        let index = |vr: u32| info.variables.iter().position(|v| v.value_reference == vr).unwrap() + 1;
        let states: Vec<usize> = info.continuous_states().iter().map(|vr| index(*vr)).collect();
        let v2 = info.model_description_xml();
        let outputs = &v2[v2.find("<Outputs>").unwrap()..v2.find("</Outputs>").unwrap()];
        for v in info.variables.iter().filter(|v| v.causality == fmi_slave::Causality::Output) {
            let mut knowns: Vec<usize> = v.output_dependencies.iter().map(|vr| index(*vr)).chain(states.iter().copied()).collect();
            knowns.sort_unstable();
            let listed = knowns.iter().map(usize::to_string).collect::<Vec<_>>().join(" ");
            let entry = format!("<Unknown index=\"{}\" dependencies=\"{listed}\"/>", index(v.value_reference));
            assert!(outputs.contains(&entry), "{}: {entry} not in {outputs}", v.name);
        }
        let v3 = info.model_description_xml_fmi3();
        assert!(v3.contains("<Output valueReference=") && !v3.contains("<Output valueReference=\"0\" dependencies"));
        assert!(!v3.lines().any(|l| l.trim_start().starts_with("<Output ") && l.contains("dependencies")), "{}", info.model_identifier);
    }
}
