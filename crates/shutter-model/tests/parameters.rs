//! Tests of the parameter set (crates/shutter-model/src/rotor/parameters.rs) against docs/model.md §10 and the parameter table's
//! contract: structured names, ranges, files, `--set` assignments.

use approx::assert_relative_eq;
use shutter_model::rotor::parameters::{
    find_parameter, Arrangement, Bound, CageFormula, ParameterError, ParameterSpec, Parameters, SolverMethod, ValueKind, PARAMETER_TABLE,
};
use std::collections::BTreeSet;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn spec(name: &str) -> &'static ParameterSpec {
    find_parameter(name).unwrap_or_else(|e| panic!("{name} must be in the parameter table: {e}"))
}

// ---------------------------------------------------------------------------------------------------
// Defaults: docs/model.md §10
// ---------------------------------------------------------------------------------------------------

#[test]
fn defaults_are_the_reference_set_of_model_md_section_10() {
    let p = Parameters::default();
    // (name, value typed from the table of docs/model.md §10)
    let expected: &[(&str, f64)] = &[
        ("shaft.mass", 0.5),
        ("shaft.center_x", 0.0),
        ("shaft.inertia_transverse", 0.0076),
        ("shaft.inertia_polar", 0.004611),
        ("blade.mass", 1.0),
        ("blade.radius", 0.117),
        ("blade.axial_offset", 0.170),
        ("blade.inertia_axial", 0.0),
        ("blade.inertia_radial", 0.0),
        ("blade.inertia_normal", 0.004511),
        ("bearing.balls", 10.0),
        ("bearing.ball_diameter", 4.7625e-3),
        ("bearing.pitch_diameter", 18e-3),
        ("bearing.contact_angle", 15.0 * PI / 180.0),
        ("bearing.inner_conformity", 0.52),
        ("bearing.outer_conformity", 0.53),
        ("bearing.youngs_modulus", 208e9),
        ("bearing.poisson_ratio", 0.3),
        ("bearing.preload", 50.0),
        ("bearing.span", 0.020),
        ("bearing.contact_damping", 1.38e3),
        ("bearing.cage_imbalance", 1e-7),
        ("drive.speed", 0.75),
        ("drive.start_time", 0.1),
        ("drive.accel_time", 0.01),
        ("drive.hold_time", 2.0),
        ("drive.decel_time", 0.01),
        ("drive.ripple_amplitude", 0.0),
        ("environment.gravity_x", 0.0),
        ("environment.gravity_y", 0.0),
        ("environment.gravity_z", 0.0),
        ("mount.axial_stiffness", 0.0),
        ("mount.radial_stiffness", 0.0),
        ("mount.tilt_stiffness", 0.0),
        ("mount.axial_damping", 0.0),
        ("mount.radial_damping", 0.0),
        ("mount.tilt_damping", 0.0),
        ("initial.angle", 0.0),
        ("plate.offset_x", 0.0),
        ("plate.offset_y", 0.0),
        ("plate.offset_z", 0.0),
        // §2: K_b is derived from the geometry unless given; 0 means "derive".
        ("bearing.hertz_constant", 0.0),
    ];
    for &(name, value) in expected {
        let got = p.get(name).unwrap();
        assert_relative_eq!(got, value, max_relative = 1e-12, epsilon = 1e-300);
    }
    // The same values through the typed fields (not only through the table's getters).
    assert_eq!(p.shaft.mass, 0.5);
    assert_eq!(p.shaft.inertia_transverse, 0.0076);
    assert_eq!(p.blade.inertia_normal, 0.004511);
    // The parts compose to the totals of §10: m = 1.5 kg, I₁ = 0.0365, I₂ = 0.0547, I_p = 0.0183 kg m².
    let r = p.rotor();
    assert_relative_eq!(r.mass_kg, 1.5, max_relative = 1e-15);
    assert_relative_eq!(r.inertia_radial, 0.0365, max_relative = 1e-12);
    assert_relative_eq!(r.inertia_normal, 0.0547, max_relative = 1e-12);
    assert_relative_eq!(r.inertia_polar, 0.0183, max_relative = 1e-12);
    assert_relative_eq!(r.first_moment_x_kg_m, 0.17, max_relative = 1e-15);
    assert_relative_eq!(r.first_moment_radial_kg_m, 0.117, max_relative = 1e-15);
    assert_eq!(p.blade.mass, 1.0);
    assert_eq!(p.blade.radius, 0.117);
    assert_eq!(p.blade.axial_offset, 0.170);
    assert_eq!(p.bearing.balls, 10);
    assert_eq!(p.bearing.ball_diameter, 4.7625e-3);
    assert_eq!(p.bearing.pitch_diameter, 18e-3);
    assert_relative_eq!(p.bearing.contact_angle, 15.0 * PI / 180.0, max_relative = 1e-15);
    assert_eq!(p.bearing.inner_conformity, 0.52);
    assert_eq!(p.bearing.outer_conformity, 0.53);
    assert_eq!(p.bearing.youngs_modulus, 208e9);
    assert_eq!(p.bearing.poisson_ratio, 0.3);
    assert_eq!(p.bearing.preload, 50.0);
    assert_eq!(p.bearing.span, 0.020);
    assert_eq!(p.bearing.arrangement, Arrangement::DB);
    assert_eq!(p.bearing.cage_formula, CageFormula::Standard);
    assert_eq!(p.bearing.contact_damping, 1.38e3);
    assert_eq!(p.bearing.cage_imbalance, 1e-7);
    assert_eq!(p.drive.speed, 0.75);
    assert_eq!(p.drive.start_time, 0.1);
    assert_eq!(p.drive.accel_time, 0.01);
    assert_eq!(p.drive.hold_time, 2.0);
    assert_eq!(p.drive.decel_time, 0.01);
    assert_eq!(p.drive.ripple_amplitude, 0.0);
    assert_eq!([p.environment.gravity_x, p.environment.gravity_y, p.environment.gravity_z], [0.0; 3]);
    assert_eq!([p.plate.offset_x, p.plate.offset_y, p.plate.offset_z], [0.0; 3]);
    assert_eq!(p.initial.angle, 0.0);
    assert_eq!(p.get("bearing.arrangement").unwrap(), 0.0, "DB is choice 0");
    // The reference set is admissible.
    p.validate().unwrap();
}

// ---------------------------------------------------------------------------------------------------
// The table: names, get/set, agreement with the file format
// ---------------------------------------------------------------------------------------------------

#[test]
fn table_names_are_unique_and_structured() {
    let mut seen = BTreeSet::new();
    for s in PARAMETER_TABLE {
        assert!(seen.insert(s.name), "duplicate name {}", s.name);
        let parts: Vec<&str> = s.name.split('.').collect();
        assert_eq!(parts.len(), 2, "{} is not section.key", s.name);
        assert!(parts.iter().all(|p| !p.is_empty()), "{}", s.name);
        assert!(std::ptr::eq(find_parameter(s.name).unwrap(), s));
    }
}

/// Flattens a TOML document of sections into "section.key" → value.
fn toml_keys(text: &str) -> Vec<(String, toml::Value)> {
    let doc: toml::Table = toml::from_str(text).unwrap();
    let mut keys = Vec::new();
    for (section, value) in doc {
        let table = value.as_table().unwrap_or_else(|| panic!("top-level '{section}' is not a section"));
        for (key, v) in table {
            assert!(!v.is_table(), "{section}.{key} is nested deeper than section.key");
            keys.push((format!("{section}.{key}"), v.clone()));
        }
    }
    keys
}

#[test]
fn table_names_are_exactly_the_toml_sections_and_keys() {
    let keys = toml_keys(&Parameters::default().to_toml());
    let from_file: BTreeSet<String> = keys.iter().map(|(k, _)| k.clone()).collect();
    let from_table: BTreeSet<String> = PARAMETER_TABLE.iter().map(|s| s.name.to_string()).collect();
    let missing_in_table: Vec<_> = from_file.difference(&from_table).collect();
    let missing_in_file: Vec<_> = from_table.difference(&from_file).collect();
    assert!(missing_in_table.is_empty(), "file keys without a table row: {missing_in_table:?}");
    assert!(missing_in_file.is_empty(), "table rows without a file key: {missing_in_file:?}");
    assert_eq!(keys.len(), PARAMETER_TABLE.len());

    // The JSON form has the same structure.
    let json: serde_json::Value = serde_json::from_str(&Parameters::default().to_json()).unwrap();
    let mut json_keys = BTreeSet::new();
    for (section, v) in json.as_object().unwrap() {
        for key in v.as_object().unwrap().keys() {
            json_keys.insert(format!("{section}.{key}"));
        }
    }
    assert_eq!(json_keys, from_table);
}

#[test]
fn file_values_agree_with_table_getters_for_every_name() {
    // Change every parameter so a getter reading the wrong field cannot agree by accident.
    let mut p = Parameters::default();
    for s in PARAMETER_TABLE {
        let v = inside_value(s, &p);
        p.set(s.name, v).unwrap();
    }
    for (name, value) in toml_keys(&p.to_toml()) {
        let s = spec(&name);
        let stored = (s.get)(&p);
        match s.kind {
            ValueKind::Choice(_) => {
                assert_eq!(value.as_str(), Some(s.format(stored).as_str()), "{name}: file label vs table label")
            }
            ValueKind::Integer => assert_eq!(value.as_integer(), Some(stored as i64), "{name}"),
            ValueKind::Real => assert_eq!(value.as_float(), Some(stored), "{name}"),
        }
    }
}

fn finite(b: Bound) -> Option<f64> {
    match b {
        Bound::Unbounded => None,
        Bound::Inclusive(v) | Bound::Exclusive(v) => Some(v),
    }
}

/// A value strictly inside the range of `s` and different from its current value in `p`.
fn inside_value(s: &ParameterSpec, p: &Parameters) -> f64 {
    let current = (s.get)(p);
    match s.kind {
        ValueKind::Choice(labels) => (labels.len() - 1) as f64 - current,
        _ => {
            let lo = finite(s.min).unwrap_or(-10.0);
            let hi = finite(s.max).unwrap_or(10.0);
            let mut v = lo + 0.37 * (hi - lo);
            if s.kind == ValueKind::Integer {
                v = v.round();
            }
            if v == current {
                v = lo + 0.61 * (hi - lo);
                if s.kind == ValueKind::Integer {
                    v = v.round();
                }
            }
            assert_ne!(v, current, "{}", s.name);
            v
        }
    }
}

#[test]
fn every_name_round_trips_get_and_set_without_touching_the_others() {
    let defaults = Parameters::default();
    for s in PARAMETER_TABLE {
        let v = inside_value(s, &defaults);
        let mut p = defaults.clone();
        p.set(s.name, v).unwrap_or_else(|e| panic!("{}: setting {v}: {e}", s.name));
        assert_eq!(p.get(s.name).unwrap(), v, "{}", s.name);
        assert_ne!(p, defaults, "{}: set changed nothing", s.name);
        for other in PARAMETER_TABLE.iter().filter(|o| o.name != s.name) {
            assert_eq!(p.get(other.name).unwrap(), defaults.get(other.name).unwrap(), "setting {} changed {}", s.name, other.name);
        }
        // Setting the default back restores the struct exactly.
        p.set(s.name, defaults.get(s.name).unwrap()).unwrap();
        assert_eq!(p, defaults, "{}", s.name);
    }
}

#[test]
fn choices_map_labels_to_the_typed_enums() {
    let mut p = Parameters::default();
    p.set("bearing.arrangement", 1.0).unwrap();
    assert_eq!(p.bearing.arrangement, Arrangement::DF);
    p.set("bearing.arrangement", 0.0).unwrap();
    assert_eq!(p.bearing.arrangement, Arrangement::DB);
    p.set("bearing.cage_formula", 1.0).unwrap();
    assert_eq!(p.bearing.cage_formula, CageFormula::Paper);
    p.set("solver.method", 1.0).unwrap();
    assert_eq!(p.solver.method, SolverMethod::Rk4);
    p.set("solver.method", 2.0).unwrap();
    assert_eq!(p.solver.method, SolverMethod::Rosenbrock);
    p.set("solver.method", 0.0).unwrap();
    assert_eq!(p.solver.method, SolverMethod::Adaptive);
    p.apply_assignment("solver.method=rosenbrock").unwrap();
    assert_eq!(p.solver.method, SolverMethod::Rosenbrock);
    assert_eq!(spec("bearing.arrangement").format(1.0), "DF");
    assert_eq!(spec("bearing.cage_formula").format(1.0), "paper");
    assert_eq!(spec("solver.method").format(1.0), "rk4");
    assert_eq!(spec("solver.method").format(2.0), "rosenbrock");
}

#[test]
fn unknown_names_are_errors_that_name_them() {
    let mut p = Parameters::default();
    // A near miss is suggested; a name near nothing is not guessed at.
    let suggestions = [
        ("bearing.nonsense", None),
        ("preload", Some("bearing.preload")),
        ("", None),
        ("bearing", None),
        ("Bearing.preload", Some("bearing.preload")),
        ("bearing.preloads", Some("bearing.preload")),
        ("bearing.pitch_diametre", Some("bearing.pitch_diameter")),
        ("speed", Some("drive.speed")),
        // Up to a third of the name's length in edits, at most 3: a long name three edits away is
        // suggested, a short one is not.
        ("bearing.preloadxyz", Some("bearing.preload")),
        ("rotr.ms", None),
        // Two sections have a mass: no single guess for the bare key.
        ("mass", None),
    ];
    for (name, suggestion) in suggestions {
        let e = p.get(name).unwrap_err();
        assert_eq!(e, ParameterError::Unknown { name: name.to_string(), suggestion });
        let said = e.to_string();
        match suggestion {
            Some(s) => assert!(said.contains(&format!("'{name}': did you mean {s}? (run")), "{said}"),
            None => assert!(!said.contains("did you mean"), "{said}"),
        }
        assert!(e.to_string().contains(&format!("'{name}'")), "{e}");
        assert!(p.set(name, 1.0).is_err());
    }
    assert_eq!(p, Parameters::default());
}

// ---------------------------------------------------------------------------------------------------
// Files
// ---------------------------------------------------------------------------------------------------

fn modified() -> Parameters {
    let mut p = Parameters::default();
    p.drive.speed = 1.25;
    p.drive.ripple_amplitude = 0.02;
    p.drive.ripple_order = 3.0;
    p.bearing.preload = 80.0;
    p.bearing.balls = 11;
    p.bearing.contact_angle = 25f64.to_radians();
    p.bearing.arrangement = Arrangement::DF;
    p.bearing.cage_formula = CageFormula::Paper;
    p.bearing.hertz_constant = 7.1e9;
    p.solver.method = SolverMethod::Rk4;
    p.solver.max_step = 2e-5;
    p.blade.inertia_normal = 0.006;
    p.mount.tilt_stiffness = 1.5e3;
    p.environment.gravity_y = -9.81;
    p.plate.offset_x = 0.05;
    p.initial.angle = 0.3;
    p.validate().unwrap();
    p
}

#[test]
fn toml_file_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let p = modified();
    let text = p.to_toml();
    assert!(text.contains("arrangement = \"DF\""), "{text}");
    assert!(text.contains("cage_formula = \"paper\""), "{text}");
    assert!(text.contains("method = \"rk4\""), "{text}");
    let path = write(dir.path(), "p.toml", &text);
    assert_eq!(Parameters::from_file(&path).unwrap(), p);
}

#[test]
fn json_file_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let p = modified();
    let path = write(dir.path(), "p.json", &p.to_json());
    assert_eq!(Parameters::from_file(&path).unwrap(), p);
}

#[test]
fn hand_written_toml_with_labels_reads_into_the_typed_fields() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "hand.toml",
        "[bearing]\narrangement = \"DF\"\ncage_formula = \"paper\"\nballs = 9\n\n[solver]\nmethod = \"rk4\"\n",
    );
    let p = Parameters::from_file(&path).unwrap();
    let mut expected = Parameters::default();
    expected.bearing.arrangement = Arrangement::DF;
    expected.bearing.cage_formula = CageFormula::Paper;
    expected.bearing.balls = 9;
    expected.solver.method = SolverMethod::Rk4;
    assert_eq!(p, expected);
}

#[test]
fn partial_files_keep_defaults_for_absent_keys() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "partial.toml", "[bearing]\npreload = 80.0\n\n[drive]\nspeed = -0.5\n");
    let p = Parameters::from_file(&path).unwrap();
    let mut expected = Parameters::default();
    expected.bearing.preload = 80.0;
    expected.drive.speed = -0.5;
    assert_eq!(p, expected);

    // An integer literal for a real parameter is fine too.
    let path = write(dir.path(), "int.toml", "[bearing]\npreload = 80\n");
    assert_eq!(Parameters::from_file(&path).unwrap().bearing.preload, 80.0);

    let path = write(dir.path(), "empty.toml", "");
    assert_eq!(Parameters::from_file(&path).unwrap(), Parameters::default());

    let path = write(dir.path(), "partial.json", r#"{ "shaft": { "mass": 2.5 } }"#);
    let mut expected = Parameters::default();
    expected.shaft.mass = 2.5;
    assert_eq!(Parameters::from_file(&path).unwrap(), expected);
}

fn file_error(path: &Path) -> String {
    let e = Parameters::from_file(path).expect_err("the file must be rejected");
    match &e {
        ParameterError::File { path: p, .. } => assert_eq!(p, &path.display().to_string()),
        other => panic!("expected a file error, got {other:?}"),
    }
    let message = e.to_string();
    assert!(!message.contains('\n'), "one line please: {message}");
    assert!(message.contains(&path.display().to_string()), "{message}");
    message
}

#[test]
fn unknown_keys_in_files_are_errors_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let m = file_error(&write(dir.path(), "a.toml", "[bearing]\npreload = 60\npreloadd = 80\n"));
    assert!(m.contains("preloadd"), "{m}");
    let m = file_error(&write(dir.path(), "b.toml", "[bearings]\npreload = 80\n"));
    assert!(m.contains("bearings"), "{m}");
    let m = file_error(&write(dir.path(), "c.toml", "speed = 0.5\n"));
    assert!(m.contains("speed"), "{m}");
    let m = file_error(&write(dir.path(), "d.json", r#"{ "drive": { "sped": 0.5 } }"#));
    assert!(m.contains("sped"), "{m}");
}

#[test]
fn unsupported_extension_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let m = file_error(&write(dir.path(), "p.yaml", "bearing:\n  preload: 80\n"));
    assert!(m.contains("yaml"), "{m}");
    let m = file_error(&write(dir.path(), "noext", "[bearing]\npreload = 80\n"));
    assert!(m.contains("extension"), "{m}");
}

#[test]
fn malformed_and_missing_files_are_errors_with_the_path() {
    let dir = tempfile::tempdir().unwrap();
    file_error(&write(dir.path(), "bad.toml", "[bearing\npreload = = 80\n"));
    file_error(&write(dir.path(), "bad.json", "{ \"bearing\": { \"preload\": 80 "));
    // Wrong types.
    file_error(&write(dir.path(), "type.toml", "[bearing]\npreload = \"eighty\"\n"));
    let m = file_error(&write(dir.path(), "frac.toml", "[bearing]\nballs = 10.5\n"));
    assert!(m.contains("balls"), "{m}");
    let m = file_error(&write(dir.path(), "label.toml", "[bearing]\narrangement = \"XY\"\n"));
    assert!(m.contains("XY"), "{m}");
    file_error(&dir.path().join("does-not-exist.toml"));
}

#[test]
fn files_are_validated() {
    let dir = tempfile::tempdir().unwrap();
    let m = file_error(&write(dir.path(), "balls.toml", "[bearing]\nballs = 2\n"));
    assert!(m.contains("bearing.balls") && m.contains('2'), "{m}");
    let m = file_error(&write(dir.path(), "nan.toml", "[drive]\nspeed = nan\n"));
    assert!(m.contains("drive.speed"), "{m}");
    let m = file_error(&write(dir.path(), "inf.toml", "[bearing]\npreload = inf\n"));
    assert!(m.contains("bearing.preload"), "{m}");
    let m = file_error(&write(dir.path(), "cross.toml", "[bearing]\nball_diameter = 0.02\n"));
    assert!(m.contains("bearing.ball_diameter") && m.contains("bearing.pitch_diameter"), "{m}");
}

// ---------------------------------------------------------------------------------------------------
// Validation
// ---------------------------------------------------------------------------------------------------

fn step(m: f64) -> f64 {
    if m == 0.0 {
        1e-9
    } else {
        m.abs() * 1e-9
    }
}

/// (value just outside, value just inside) at a lower (`upper == false`) or upper bound.
fn around(s: &ParameterSpec, bound: Bound, upper: bool) -> Option<(f64, f64)> {
    let dir = if upper { 1.0 } else { -1.0 };
    let integer = s.kind == ValueKind::Integer;
    match bound {
        Bound::Unbounded => None,
        Bound::Inclusive(m) if integer => Some((m + dir, m)),
        Bound::Exclusive(m) if integer => Some((m, m - dir)),
        Bound::Inclusive(m) => Some((m + dir * step(m), m)),
        Bound::Exclusive(m) => Some((m, m - dir * step(m))),
    }
}

fn assert_out_of_range(s: &ParameterSpec, value: f64, e: &ParameterError) {
    let m = e.to_string();
    assert!(matches!(e, ParameterError::OutOfRange { .. }), "{}: {e:?}", s.name);
    assert!(m.contains(s.name), "{m}");
    assert!(m.contains(&format!("{value}")), "{m} should show the value {value}");
    assert!(!m.contains('\n'), "{m}");
    // The allowed range, with the right kind of inequality at each end.
    for (bound, upper) in [(s.min, false), (s.max, true)] {
        let text = match (bound, upper) {
            (Bound::Unbounded, _) => continue,
            (Bound::Inclusive(b), false) => format!("{b} ≤"),
            (Bound::Exclusive(b), false) => format!("{b} <"),
            (Bound::Inclusive(b), true) => format!("≤ {b}"),
            (Bound::Exclusive(b), true) => format!("< {b}"),
        };
        assert!(m.contains(&text), "{m} should state the bound '{text}'");
    }
}

#[test]
fn every_bound_rejects_a_value_just_outside_and_admits_one_just_inside() {
    let mut checked = 0;
    for s in PARAMETER_TABLE {
        for (bound, upper) in [(s.min, false), (s.max, true)] {
            let Some((outside, inside)) = around(s, bound, upper) else { continue };
            let mut p = Parameters::default();
            let e = p.set(s.name, outside).expect_err(&format!("{} = {outside} must be rejected", s.name));
            assert_out_of_range(s, outside, &e);
            assert_eq!(p, Parameters::default(), "{}: a rejected set must not change anything", s.name);
            assert!(!s.admits(outside));
            p.set(s.name, inside).unwrap_or_else(|e| panic!("{} = {inside} must be admitted: {e}", s.name));
            assert!(s.admits(inside));

            // `validate` catches the same value when it got into the struct some other way (a file).
            let mut q = Parameters::default();
            (s.set)(&mut q, outside);
            let e = q.validate().expect_err(&format!("validate must reject {} = {outside}", s.name));
            assert_out_of_range(s, outside, &e);
            checked += 1;
        }
    }
    assert!(checked >= 2 * (PARAMETER_TABLE.len() - 3), "only {checked} bounds checked");
}

#[test]
fn nan_and_infinities_are_rejected_for_every_parameter() {
    for s in PARAMETER_TABLE {
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut p = Parameters::default();
            let e = p.set(s.name, v).expect_err(&format!("{} = {v}", s.name));
            let m = e.to_string();
            assert!(m.contains(s.name) && m.contains(&format!("{v}")), "{m}");
            assert_eq!(p, Parameters::default());
            if s.kind == ValueKind::Real {
                (s.set)(&mut p, v);
                let e = p.validate().expect_err(&format!("validate {} = {v}", s.name));
                assert!(e.to_string().contains(s.name), "{e}");
            }
        }
    }
}

#[test]
fn integers_and_choices_reject_fractions_and_out_of_range_indices() {
    let mut p = Parameters::default();
    for v in [10.5, 3.000001, 2.9999] {
        let e = p.set("bearing.balls", v).unwrap_err();
        assert!(e.to_string().contains("bearing.balls"), "{e}");
    }
    for name in ["bearing.arrangement", "bearing.cage_formula", "solver.method"] {
        let ValueKind::Choice(labels) = spec(name).kind else { panic!("{name} is a choice") };
        let past_the_end = labels.len() as f64;
        for v in [past_the_end, -1.0, 0.5, 1.5, 100.0] {
            let e = p.set(name, v).expect_err(&format!("{name} = {v}"));
            let m = e.to_string();
            assert!(m.contains(name) && m.contains(&format!("{v}")), "{m}");
            // The allowed range lists the labels.
            assert!(labels.iter().all(|l| m.contains(l)), "{m}");
        }
    }
    assert_eq!(p, Parameters::default());
}

fn rejected(p: &Parameters, fragment: &str) {
    let e = p.validate().expect_err(&format!("must be rejected: {p:?}"));
    assert!(e.to_string().contains(fragment), "{e} should name {fragment}");
}

#[test]
fn ball_diameter_must_be_smaller_than_pitch_diameter() {
    let mut p = Parameters::default();
    p.bearing.balls = 3; // so that only the D_b < D_m check can fail
    p.bearing.ball_diameter = p.bearing.pitch_diameter;
    rejected(&p, "bearing.ball_diameter");
    p.bearing.ball_diameter = 1.01 * p.bearing.pitch_diameter;
    rejected(&p, "bearing.pitch_diameter");
    p.bearing.ball_diameter = 0.99 * p.bearing.pitch_diameter / PI; // fits with 3 balls
    p.validate().unwrap();
}

#[test]
fn balls_must_fit_on_the_pitch_circle() {
    // Z·D_b < π·D_m with D_b = 4.7625 mm, D_m = 18 mm: π·18/4.7625 = 11.87, so 11 fit and 12 do not.
    let mut p = Parameters::default();
    p.bearing.balls = 11;
    p.validate().unwrap();
    p.bearing.balls = 12;
    rejected(&p, "bearing.balls");
    // Just too large a ball for ten on the default pitch circle, then just small enough.
    let mut p = Parameters::default();
    p.bearing.ball_diameter = PI * p.bearing.pitch_diameter / p.bearing.balls as f64;
    assert!(p.bearing.ball_diameter < p.bearing.pitch_diameter);
    p.bearing.ball_diameter *= 1.0 + 1e-9;
    rejected(&p, "bearing.pitch_diameter");
    p.bearing.ball_diameter *= 1.0 - 1e-6;
    p.validate().unwrap();
}

#[test]
fn the_issue_s_specific_cases() {
    let ok = |name: &str, v: f64| {
        let mut p = Parameters::default();
        p.set(name, v).unwrap_or_else(|e| panic!("{name} = {v}: {e}"));
        p.validate().unwrap_or_else(|e| panic!("{name} = {v}: {e}"));
    };
    let bad = |name: &str, v: f64| {
        let mut p = Parameters::default();
        let e = p.set(name, v).expect_err(&format!("{name} = {v} must be rejected"));
        assert!(e.to_string().contains(name), "{e}");
    };
    // Z ≥ 3
    bad("bearing.balls", 2.0);
    bad("bearing.balls", 0.0);
    bad("bearing.balls", -3.0);
    ok("bearing.balls", 3.0);
    // 0 < α_c < π/2
    bad("bearing.contact_angle", 0.0);
    bad("bearing.contact_angle", -0.1);
    bad("bearing.contact_angle", PI / 2.0);
    bad("bearing.contact_angle", 2.0);
    ok("bearing.contact_angle", 1e-3);
    ok("bearing.contact_angle", PI / 2.0 - 1e-3);
    // conformities > 0.5
    for name in ["bearing.inner_conformity", "bearing.outer_conformity"] {
        bad(name, 0.5);
        bad(name, 0.4);
        ok(name, 0.5 + 1e-6);
    }
    // positive masses and inertias
    for name in ["shaft.mass", "shaft.inertia_transverse"] {
        bad(name, 0.0);
        bad(name, -1.0);
        ok(name, 1e-6);
    }
    for name in [
        "blade.mass",
        "shaft.inertia_polar",
        "blade.inertia_axial",
        "blade.inertia_radial",
        "blade.inertia_normal",
        "bearing.cage_imbalance",
    ] {
        bad(name, -1e-9);
        ok(name, 0.0); // no imbalance / no gyroscopic term are admissible
    }
    // preload > 0
    bad("bearing.preload", 0.0);
    bad("bearing.preload", -50.0);
    ok("bearing.preload", 1e-3);
    // stiffness and damping of the model cannot be negative
    for name in ["bearing.contact_damping", "mount.axial_stiffness", "mount.tilt_damping", "bearing.hertz_constant"] {
        bad(name, -1.0);
    }
    // ramps of the trapezoid take time
    bad("drive.accel_time", 0.0);
    bad("drive.decel_time", 0.0);
    bad("bearing.poisson_ratio", 0.5);
    bad("bearing.youngs_modulus", 0.0);
}

// ---------------------------------------------------------------------------------------------------
// `--set` assignments
// ---------------------------------------------------------------------------------------------------

#[test]
fn assignments_accept_labels_and_indices() {
    let mut p = Parameters::default();
    p.apply_assignment("bearing.arrangement=DF").unwrap();
    assert_eq!(p.bearing.arrangement, Arrangement::DF);
    let mut q = Parameters::default();
    q.apply_assignment("bearing.arrangement=1").unwrap();
    assert_eq!(q.bearing.arrangement, Arrangement::DF);
    assert_eq!(p, q);
    p.apply_assignment("bearing.arrangement=DB").unwrap();
    assert_eq!(p, Parameters::default());

    let mut p = Parameters::default();
    p.apply_assignment("bearing.cage_formula=paper").unwrap();
    p.apply_assignment("solver.method=rk4").unwrap();
    p.apply_assignment("bearing.preload=80").unwrap();
    p.apply_assignment("drive.speed=-1.5e-1").unwrap();
    p.apply_assignment("bearing.balls=9").unwrap();
    let mut expected = Parameters::default();
    expected.bearing.cage_formula = CageFormula::Paper;
    expected.solver.method = SolverMethod::Rk4;
    expected.bearing.preload = 80.0;
    expected.drive.speed = -0.15;
    expected.bearing.balls = 9;
    assert_eq!(p, expected);
}

#[test]
fn malformed_assignments_are_errors_naming_the_parameter() {
    let mut p = Parameters::default();
    let e = p.apply_assignment("bearing.preload=abc").unwrap_err();
    assert!(matches!(e, ParameterError::Malformed { .. }), "{e:?}");
    let m = e.to_string();
    assert!(m.contains("bearing.preload") && m.contains("abc"), "{m}");

    let e = p.apply_assignment("bearing.preload=").unwrap_err();
    assert!(e.to_string().contains("bearing.preload"), "{e}");

    let e = p.apply_assignment("bearing.arrangement=XY").unwrap_err();
    let m = e.to_string();
    assert!(m.contains("bearing.arrangement") && m.contains("XY"), "{m}");
    assert!(m.contains("DB") && m.contains("DF"), "{m} should list the choices");

    let e = p.apply_assignment("nonsense").unwrap_err();
    assert!(matches!(e, ParameterError::Malformed { .. }), "{e:?}");
    assert!(e.to_string().contains("nonsense"), "{e}");

    let e = p.apply_assignment("bearing.nonsense=1").unwrap_err();
    assert_eq!(e, ParameterError::Unknown { name: "bearing.nonsense".into(), suggestion: None });
    assert!(e.to_string().contains("bearing.nonsense"));

    let e = p.apply_assignment("bearing.balls=2").unwrap_err();
    assert!(matches!(e, ParameterError::OutOfRange { name: "bearing.balls", .. }), "{e:?}");
    assert!(p.apply_assignment("bearing.balls=10.5").is_err());
    assert!(p.apply_assignment("bearing.arrangement=2").is_err());
    assert!(p.apply_assignment("bearing.preload=nan").is_err());
    assert!(p.apply_assignment("bearing.preload=inf").is_err());
    assert!(p.apply_assignment("bearing.preload=-inf").is_err());

    assert_eq!(p, Parameters::default(), "failed assignments must not change anything");
}

#[test]
fn allowed_ranges_read_as_the_bounds_say() {
    let spec = |name: &str| PARAMETER_TABLE.iter().find(|s| s.name == name).unwrap_or_else(|| panic!("no {name}"));
    let preload = spec("bearing.preload");
    assert_eq!(preload.allowed(), "0 < value ≤ 1000000");
    assert!(spec("bearing.balls").allowed().starts_with("3 ≤ integer value ≤ "), "{}", spec("bearing.balls").allowed());
    // Every parameter of the table is bounded on both sides; the text of a half-bounded or unbounded
    // one follows the same rule.
    let with = |min: Bound, max: Bound| ParameterSpec { min, max, kind: preload.kind, get: preload.get, set: preload.set, ..*preload };
    assert_eq!(with(Bound::Exclusive(0.0), Bound::Unbounded).allowed(), "0 < value");
    assert_eq!(with(Bound::Unbounded, Bound::Inclusive(2.0)).allowed(), "value ≤ 2");
    assert_eq!(with(Bound::Unbounded, Bound::Unbounded).allowed(), "any finite value");
}

#[test]
fn a_parameter_file_is_read_through_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let read = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        Parameters::from_file(&path)
    };
    // Labels and indices of choices, integers for reals, in TOML and JSON alike.
    let p = read("p.toml", "[bearing]\narrangement = 1\npreload = 80\n[solver]\nmethod = 'rk4'\n").unwrap();
    assert_eq!((p.bearing.arrangement, p.bearing.preload, p.solver.method), (Arrangement::DF, 80.0, SolverMethod::Rk4));
    let q = read("p.json", r#"{"bearing": {"arrangement": "DF", "preload": 80.0}, "solver": {"method": 1}}"#).unwrap();
    assert_eq!(p, q);
    // Each refusal names the file, the parameter or section, and what is allowed.
    let refused = |name: &str, text: &str, fragments: &[&str]| {
        let e = read(name, text).unwrap_err().to_string();
        for f in fragments {
            assert!(e.contains(f), "{name}: '{e}' should mention '{f}'");
        }
    };
    refused("s.toml", "[bearings]\npreload = 80\n", &["s.toml", "unknown section [bearings]: did you mean [bearing]?"]);
    refused("k.toml", "[bearing]\npreloads = 80\n", &["'bearing.preloads': did you mean bearing.preload?"]);
    refused("v.toml", "[bearing]\npreload = 'fifty'\n", &["bearing.preload: cannot read 'fifty' as a number [N], allowed 0 < value"]);
    refused("r.toml", "[bearing]\npreload = -5\n", &["bearing.preload = -5 is out of range"]);
    refused("f.toml", "preload = 80\n", &["'preload' is not a section"]);
    refused("b.json", r#"{"bearing": {"balls": true}}"#, &["bearing.balls: cannot read 'true' as an integer"]);
    refused("n.json", "[1, 2]", &["expected an object of sections"]);
}

/// The rotor's totals gave way to its parts (docs/model.md §3): each old name is refused on a
/// command line and in a file, naming the parameters that replace it, not guessed at by spelling.
#[test]
fn the_rotor_totals_are_refused_naming_the_parts_that_replace_them() {
    let cases = [
        ("rotor.mass", &["shaft.mass", "blade.mass", "derived.rotor_mass"][..]),
        ("rotor.inertia_radial", &["shaft.inertia_transverse", "blade.inertia_radial", "derived.inertia_radial"][..]),
        ("rotor.inertia_normal", &["shaft.inertia_transverse", "blade.inertia_normal", "blade.radius", "derived.inertia_normal"][..]),
        ("rotor.inertia_polar", &["shaft.inertia_polar", "blade.inertia_axial", "derived.inertia_polar"][..]),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (old, new) in cases {
        let mut p = Parameters::default();
        let e = p.apply_assignment(&format!("{old}=1.5")).unwrap_err().to_string();
        assert!(e.contains(old) && e.contains("no more"), "{e}");
        for n in new {
            assert!(e.contains(n), "{old}: '{e}' names {n}");
        }
        assert!(!e.contains("did you mean"), "{e}");
        let (section, key) = old.split_once('.').unwrap();
        let path = write(dir.path(), "old.toml", &format!("[{section}]\n{key} = 1.5\n"));
        let e = file_error(&path);
        assert!(e.contains(old) && new.iter().all(|n| e.contains(n)), "file: {e}");
    }
    assert_eq!(p_default_rotor_mass(), 1.5);
}

fn p_default_rotor_mass() -> f64 {
    Parameters::default().rotor().mass_kg
}
