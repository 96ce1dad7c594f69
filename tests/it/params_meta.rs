//! Parameter metadata: the embedded groups match params/*.toml on disk, validate, and the rules
//! (name length, uniqueness, ranges, INT32 integrality) are enforced.

use std::path::Path;

use hexpilot::params::{GROUPS, MetaError, ParamStore, ParamType, metadata, parse_groups};

fn disk_groups() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("params");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("params/ exists") {
        let path = entry.expect("dir entry").path();
        if path.extension().and_then(|e| e.to_str()) == Some("toml") {
            let stem = path.file_stem().and_then(|s| s.to_str()).expect("utf-8 name").to_string();
            out.push((stem, std::fs::read_to_string(&path).expect("readable")));
        }
    }
    out.sort();
    out
}

#[test]
fn every_toml_file_on_disk_is_embedded_and_identical() {
    let disk = disk_groups();
    assert!(!disk.is_empty());
    for (stem, text) in &disk {
        let embedded = GROUPS.iter().find(|(g, _)| g == stem);
        let Some((_, embedded_text)) = embedded else {
            panic!(
                "params/{stem}.toml is not in params::GROUPS; add \
                 (\"{stem}\", include_str!(\"../../params/{stem}.toml\")) to src/params/mod.rs"
            );
        };
        assert_eq!(embedded_text, text, "embedded params/{stem}.toml differs from disk");
    }
    assert_eq!(GROUPS.len(), disk.len(), "GROUPS names a file that is not on disk");
}

#[test]
fn embedded_metadata_validates_sorted_and_has_the_required_parameters() {
    let metas = metadata().expect("embedded metadata validates");
    let names: Vec<&str> = metas.iter().map(|m| m.name.as_str()).collect();
    let mut sorted = names.clone();
    sorted.sort_unstable();
    assert_eq!(names, sorted, "index order is by name");
    for required in ["MIS_TAKEOFF_ALT", "RTL_RETURN_ALT", "MPC_XY_CRUISE", "NAV_ACC_RAD"] {
        let m = metas.iter().find(|m| m.name == required).expect(required);
        assert_eq!(m.ty, ParamType::Real32, "{required} is REAL32 (MAVSDK reads it as float)");
    }
    let takeoff = metas.iter().find(|m| m.name == "MIS_TAKEOFF_ALT").expect("present");
    assert_eq!((takeoff.default, takeoff.unit.as_str()), (10.0, "m"));
    for m in &metas {
        assert!(m.name.len() <= 16 && m.min <= m.default && m.default <= m.max, "{m:?}");
    }
}

#[test]
fn index_order_and_count_are_stable_across_loads() {
    let a = ParamStore::from_embedded().expect("loads");
    let b = ParamStore::from_embedded().expect("loads");
    assert_eq!(a.len(), b.len());
    for i in 0..a.len() {
        assert_eq!(a.at(i).map(|(m, _)| &m.name), b.at(i).map(|(m, _)| &m.name));
    }
}

fn entry(name: &str, ty: &str, default: &str, min: &str, max: &str) -> String {
    format!(
        "[[param]]\nname = \"{name}\"\ntype = \"{ty}\"\ndefault = {default}\nmin = {min}\n\
         max = {max}\nunit = \"m\"\ndescription = \"Test.\"\n"
    )
}

fn problem(text: &str) -> String {
    match parse_groups(&[("test", text)]) {
        Err(MetaError::Invalid { problem, .. }) => problem,
        other => panic!("expected a validation error, got {other:?}"),
    }
}

#[test]
fn invalid_entries_are_refused_with_a_readable_reason() {
    assert!(problem(&entry("ABCDEFGHIJKLMNOPQ", "REAL32", "1", "0", "2")).contains("1..=16"));
    assert!(problem(&entry("lower", "REAL32", "1", "0", "2")).contains("A-Z"));
    assert!(problem(&entry("A", "REAL32", "3", "0", "2")).contains("min <= default <= max"));
    assert!(problem(&entry("A", "REAL32", "1", "2", "0")).contains("min <= default <= max"));
    assert!(problem(&entry("A", "INT32", "1", "0.5", "2")).contains("not a 32-bit integer"));
    assert!(problem(&entry("A", "REAL32", "nan", "0", "2")).contains("finite"));
    let twice = entry("A", "REAL32", "1", "0", "2") + &entry("A", "REAL32", "1", "0", "2");
    assert!(problem(&twice).contains("already declared"));
    // Exactly 16 characters is allowed.
    assert!(parse_groups(&[("t", &entry("ABCDEFGHIJKLMNOP", "REAL32", "1", "0", "2"))]).is_ok());
}

#[test]
fn syntax_errors_and_unknown_fields_name_the_file() {
    let err = parse_groups(&[("broken", "[[param]]\nname = ")]).expect_err("syntax");
    assert!(err.to_string().contains("params/broken.toml"), "{err}");
    let extra = entry("A", "REAL32", "1", "0", "2") + "colour = \"red\"\n";
    let err = parse_groups(&[("extra", &extra)]).expect_err("unknown field");
    assert!(err.to_string().contains("colour"), "{err}");
    let bad_type = entry("A", "REAL64", "1", "0", "2");
    assert!(parse_groups(&[("t", &bad_type)]).is_err());
}
