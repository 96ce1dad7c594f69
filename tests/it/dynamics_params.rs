//! The parameter files agree with the code: every config's `Default` equals its TOML defaults,
//! every TOML parameter is read by `from_lookup`, names fit MAVLink's 16 characters, and the
//! small-helicopter overlay equals `Airframe::small_5kg()`.

use hexpilot::control::Gains;
use hexpilot::dynamics::{Airframe, PhysicsConfig};
use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};

fn toml_defaults(file: &str) -> BTreeMap<String, f64> {
    let path = format!("{}/params/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("parameter file present");
    let doc: toml::Value = toml::from_str(&text).expect("valid TOML");
    let params = doc.get("param").and_then(|p| p.as_array()).expect("[[param]] entries");
    let mut out = BTreeMap::new();
    for p in params {
        let name = p.get("name").and_then(|v| v.as_str()).expect("name").to_string();
        let v = p.get("default").expect("default");
        let default = v.as_float().or_else(|| v.as_integer().map(|i| i as f64)).expect("number");
        let (min, max) = (p.get("min"), p.get("max"));
        let num = |x: Option<&toml::Value>| {
            x.and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
                .expect("min/max")
        };
        assert!(num(min) <= default && default <= num(max), "{name}: default outside [min, max]");
        assert!(name.len() <= 16, "{name} is longer than 16 characters");
        for key in ["type", "unit", "description"] {
            assert!(p.get(key).and_then(|v| v.as_str()).is_some(), "{name}: missing {key}");
        }
        assert!(out.insert(name.clone(), default).is_none(), "{name} declared twice");
    }
    out
}

/// Builds `T` from `values`, returning it and the names it asked for.
fn build<T>(
    values: &BTreeMap<String, f64>,
    f: impl Fn(&dyn Fn(&str) -> Option<f64>) -> T,
) -> (T, BTreeSet<String>) {
    let asked = RefCell::new(BTreeSet::new());
    let get = |n: &str| {
        asked.borrow_mut().insert(n.to_string());
        values.get(n).copied()
    };
    let t = f(&get);
    (t, asked.into_inner())
}

#[test]
fn airframe_defaults_match_toml_and_every_name_is_read() {
    let toml = toml_defaults("airframe.toml");
    let (af, asked) = build(&toml, Airframe::from_lookup);
    assert_eq!(af, Airframe::default());
    assert_eq!(asked, toml.keys().cloned().collect());
}

#[test]
fn control_defaults_match_toml_and_every_name_is_read() {
    let toml = toml_defaults("control.toml");
    let (g, asked) = build(&toml, Gains::from_lookup);
    assert_eq!(g, Gains::default());
    assert_eq!(asked, toml.keys().cloned().collect());
}

#[test]
fn sim_defaults_match_toml_and_every_name_is_read() {
    // The wind (SIM_WIND_*) is declared beside failure injection in failure.toml.
    let mut toml = toml_defaults("sim.toml");
    toml.extend(
        toml_defaults("failure.toml").into_iter().filter(|(n, _)| n.starts_with("SIM_WIND")),
    );
    let (s, asked) = build(&toml, PhysicsConfig::from_lookup);
    assert_eq!(s, PhysicsConfig::default());
    assert_eq!(asked, toml.keys().cloned().collect());
    assert!(s.physics_rate_hz >= 400);
}

#[test]
fn small_overlay_equals_small_airframe_and_only_lists_differences() {
    let path = format!("{}/params/airframe_small.params", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).expect("overlay present");
    let mut values = toml_defaults("airframe.toml");
    let base = values.clone();
    for line in text.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let f: Vec<&str> = line.split('\t').collect();
        assert_eq!(f.len(), 5, "QGC line needs 5 tab-separated fields: {line:?}");
        assert_eq!((f[0], f[1], f[4]), ("1", "1", "9"));
        let v: f64 = f[3].parse().expect("numeric value");
        assert!(base.contains_key(f[2]), "{} is not an airframe parameter", f[2]);
        assert_ne!(
            base[f[2]], v,
            "{} equals the default; the overlay lists only differences",
            f[2]
        );
        values.insert(f[2].to_string(), v);
    }
    let (af, _) = build(&values, Airframe::from_lookup);
    assert_eq!(af, Airframe::small_5kg());
    assert!((af.mass_kg - 5.0).abs() < 1e-12);
}
