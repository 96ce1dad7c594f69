//! Generated files (params/default.params, docs/params.md) match the metadata, and QGC
//! `.params` files round-trip and are validated row by row.

use std::path::Path;

use hexpilot::params::{
    BLESS_COMMAND, ParamLoadError, ParamStore, ParamValue, render_default_params, render_markdown,
};

fn check_generated(rel: &str, expected: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    if std::env::var("HEXPILOT_BLESS").as_deref() == Ok("1") {
        hexpilot::persist::atomic_write(&path, expected.as_bytes()).expect("write generated file");
        return;
    }
    let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        on_disk == expected,
        "{rel} is out of date with params/*.toml; regenerate it with `{BLESS_COMMAND}`"
    );
}

#[test]
fn default_params_file_is_up_to_date() {
    check_generated("params/default.params", &render_default_params());
}

#[test]
fn params_markdown_is_up_to_date() {
    check_generated("docs/params.md", &render_markdown());
}

fn store() -> ParamStore {
    ParamStore::from_embedded().expect("embedded metadata")
}

#[test]
fn default_params_loads_back_to_the_defaults() {
    let mut s = store();
    let n = s.load_params_text(&render_default_params(), "default.params").expect("loads");
    assert_eq!(n, s.len());
    assert!(s.changed().is_empty());
    assert!(render_default_params().contains("1\t1\tMIS_TAKEOFF_ALT\t10\t9\n"));
    assert!(render_default_params().contains("1\t1\tMIS_ITEMS_MAX\t1000\t6\n"));
}

#[test]
fn written_values_round_trip_exactly() {
    let mut a = store();
    // Values with no short decimal form must survive text exactly.
    a.set_value("MPC_XY_CRUISE", ParamValue::Real32(1.0 / 3.0 * 10.0)).expect("in range");
    a.set_value("NAV_ACC_RAD", ParamValue::Real32(f32::from_bits(0x4049_0FDB))).expect("ok");
    a.set("MIS_ITEMS_MAX", 7777.0).expect("in range");
    let text = a.render_all(&["test"]);
    let mut b = store();
    b.load_params_text(&text, "roundtrip.params").expect("loads");
    for i in 0..a.len() {
        let (ma, va) = a.at(i).expect("index");
        let (_, vb) = b.at(i).expect("index");
        match (va, vb) {
            (ParamValue::Real32(x), ParamValue::Real32(y)) => {
                assert_eq!(x.to_bits(), y.to_bits(), "{}", ma.name)
            }
            _ => assert_eq!(va, vb, "{}", ma.name),
        }
    }
}

#[test]
fn spaces_two_column_and_comma_rows_are_tolerated() {
    let mut s = store();
    let text = "# comment\n\n1 1 MPC_XY_CRUISE 12.5 9\r\nRTL_RETURN_ALT 40\nNAV_ACC_RAD,3\n";
    assert_eq!(s.load_params_text(text, "mixed.params").expect("loads"), 3);
    assert_eq!(s.get_f64("MPC_XY_CRUISE"), Some(12.5));
    assert_eq!(s.get_f64("RTL_RETURN_ALT"), Some(40.0));
    assert_eq!(s.get_f64("NAV_ACC_RAD"), Some(3.0));
}

fn rows_error(text: &str) -> Vec<String> {
    let mut s = store();
    let before = s.changed();
    match s.load_params_text(text, "user.params") {
        Err(ParamLoadError::Rows(rows)) => {
            assert_eq!(s.changed(), before, "a failed strict load applies nothing");
            rows.iter().map(ToString::to_string).collect()
        }
        other => panic!("expected row errors, got {other:?}"),
    }
}

#[test]
fn a_user_file_with_typos_fails_loudly_and_applies_nothing() {
    let text =
        "1\t1\tMPC_XY_CRUISE\t12\t9\n1\t1\tMIS_TAKEOF_ALT\t5\t9\n1\t1\tRTL_RETURN_ALT\t9000\t9\n";
    let errs = rows_error(text);
    assert_eq!(errs.len(), 2, "{errs:?}");
    assert!(errs[0].starts_with("user.params:2: unknown parameter \"MIS_TAKEOF_ALT\" (value 5)"));
    assert!(errs[1].starts_with("user.params:3: "), "{}", errs[1]);
    assert!(errs[1].contains("RTL_RETURN_ALT") && errs[1].contains("9000"), "{}", errs[1]);
    assert!(errs[1].contains("0..500 m"), "{}", errs[1]);
}

#[test]
fn bad_types_values_and_shapes_are_row_errors() {
    let e = rows_error("1\t1\tMIS_ITEMS_MAX\t10\t9\n");
    assert!(e[0].contains("INT32") && e[0].contains("type 9"), "{e:?}");
    let e = rows_error("1\t1\tMIS_ITEMS_MAX\t10.5\t6\n");
    assert!(e[0].contains("not an integer"), "{e:?}");
    let e = rows_error("1\t1\tMPC_XY_CRUISE\tnan\t9\n");
    assert!(e[0].contains("not a finite number"), "{e:?}");
    let e = rows_error("1\t1\tMPC_XY_CRUISE\tfast\t9\n");
    assert!(e[0].contains("not a number"), "{e:?}");
    let e = rows_error("1 1 MPC_XY_CRUISE\n");
    assert!(e[0].contains("expected 5"), "{e:?}");
    let e = rows_error("x\t1\tMPC_XY_CRUISE\t3\t9\n");
    assert!(e[0].contains("ids"), "{e:?}");
}

#[test]
fn a_missing_file_is_a_readable_error() {
    let mut s = store();
    let err = s.load_params_file(Path::new("/nonexistent/x.params")).expect_err("missing");
    assert!(err.to_string().contains("/nonexistent/x.params"), "{err}");
}

#[test]
fn an_integral_value_beyond_int32_reports_the_range() {
    let e = rows_error("1\t1\tMIS_ITEMS_MAX\t99999999999\t6\n");
    assert!(e[0].contains("out of range 1..10000"), "{e:?}");
}
