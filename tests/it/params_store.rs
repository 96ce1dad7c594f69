//! The store refuses bad writes without storing them, and changed values persist in the state
//! directory across a restart; a corrupt or stale overrides file is skipped row by row.

use hexpilot::params::{OVERRIDES_FILE, ParamError, ParamStore, ParamValue};

fn store() -> ParamStore {
    ParamStore::from_embedded().expect("embedded metadata")
}

#[test]
fn accepted_writes_are_stored_and_listed_as_changed() {
    let mut s = store();
    assert!(s.changed().is_empty());
    s.set("MIS_TAKEOFF_ALT", 7.0).expect("in range");
    s.set("MIS_ITEMS_MAX", 20.0).expect("integral");
    assert_eq!(s.get_f32("MIS_TAKEOFF_ALT"), Some(7.0));
    assert_eq!(s.get_i32("MIS_ITEMS_MAX"), Some(20));
    assert_eq!(s.get_f64("MIS_ITEMS_MAX"), Some(20.0));
    let names: Vec<String> = s.changed().into_iter().map(|(n, _)| n).collect();
    assert_eq!(names, ["MIS_ITEMS_MAX", "MIS_TAKEOFF_ALT"]);
    s.set("MIS_TAKEOFF_ALT", 10.0).expect("back to default");
    assert_eq!(s.changed().len(), 1);
}

#[test]
fn refused_writes_are_never_stored() {
    let mut s = store();
    let before = s.get("MPC_XY_CRUISE");
    let cases: Vec<(Result<(), ParamError>, &str)> = vec![
        (s.set("MPC_XY_CRUISE", f64::NAN), "not a finite number"),
        (s.set("MPC_XY_CRUISE", f64::INFINITY), "not a finite number"),
        (s.set("MPC_XY_CRUISE", 1000.0), "out of range 0.5..30 m/s"),
        (s.set("MPC_XY_CRUISE", 0.0), "out of range"),
        (s.set_value("MPC_XY_CRUISE", ParamValue::Int32(5)), "is REAL32, not INT32"),
        (s.set("NO_SUCH_PARAM", 1.0), "unknown parameter \"NO_SUCH_PARAM\""),
    ];
    for (result, needle) in cases {
        let err = result.expect_err(needle);
        assert!(err.to_string().contains(needle), "{err} should contain {needle}");
    }
    assert_eq!(s.get("MPC_XY_CRUISE"), before);
    let int_before = s.get("MIS_ITEMS_MAX");
    assert!(matches!(s.set("MIS_ITEMS_MAX", 2.5), Err(ParamError::NotIntegral { .. })));
    assert!(matches!(s.set("MIS_ITEMS_MAX", 0.0), Err(ParamError::OutOfRange { .. })));
    assert!(matches!(s.set("MIS_ITEMS_MAX", 1e12), Err(ParamError::OutOfRange { .. })));
    assert!(matches!(
        s.set_value("MIS_ITEMS_MAX", ParamValue::Real32(5.0)),
        Err(ParamError::WrongType { .. })
    ));
    assert_eq!(s.get("MIS_ITEMS_MAX"), int_before);
    assert!(s.changed().is_empty());
}

#[test]
fn range_bounds_are_inclusive_in_f32() {
    let mut s = store();
    s.set("MPC_LAND_SPEED", 0.2).expect("min is allowed (f32 nearest to 0.2)");
    s.set("MPC_LAND_SPEED", 2.0).expect("max is allowed");
    assert!(s.set_value("MPC_LAND_SPEED", ParamValue::Real32(2.000_001)).is_err());
}

#[test]
fn changed_values_survive_a_restart() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut first = store();
    first.set("RTL_RETURN_ALT", 55.5).expect("ok");
    first.set("COM_ARM_CHK", 0.0).expect("ok");
    first.save_overrides(dir.path()).expect("saved");
    let text = std::fs::read_to_string(dir.path().join(OVERRIDES_FILE)).expect("written");
    assert_eq!(text.lines().filter(|l| !l.starts_with('#')).count(), 2, "only changed values");

    let mut second = store();
    assert!(second.load_overrides(dir.path()).is_empty());
    assert_eq!(second.get_f64("RTL_RETURN_ALT"), Some(55.5));
    assert_eq!(second.get_i32("COM_ARM_CHK"), Some(0));
    assert_eq!(second.changed(), first.changed());
}

#[test]
fn a_missing_overrides_file_means_defaults() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut s = store();
    assert!(s.load_overrides(dir.path()).is_empty());
    assert!(s.changed().is_empty());
}

#[test]
fn stale_or_corrupt_override_rows_are_skipped_not_fatal() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = "# old file\n1\t1\tRTL_RETURN_ALT\t45\t9\n1\t1\tREMOVED_PARAM\t3\t9\n\
                1\t1\tMPC_XY_CRUISE\t99\t9\ngarbage line here\n\u{0}\u{1}\n";
    std::fs::write(dir.path().join(OVERRIDES_FILE), text).expect("write");
    let mut s = store();
    let warnings = s.load_overrides(dir.path());
    assert_eq!(warnings.len(), 4, "{warnings:#?}");
    assert!(warnings[0].contains("REMOVED_PARAM") && warnings[0].contains(":3:"));
    assert!(warnings[1].contains("MPC_XY_CRUISE") && warnings[1].contains("0.5..30"));
    assert_eq!(s.get_f64("RTL_RETURN_ALT"), Some(45.0), "good rows still apply");
    assert_eq!(s.get_f64("MPC_XY_CRUISE"), Some(10.0), "bad rows leave the default");
}

#[test]
fn non_utf8_overrides_do_not_stop_startup() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join(OVERRIDES_FILE), [0xff, 0xfe, b'\n', 0x80]).expect("write");
    let mut s = store();
    assert!(!s.load_overrides(dir.path()).is_empty());
    assert!(s.changed().is_empty());
}

#[test]
fn overrides_are_relative_to_the_committed_baseline() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut s = store();
    s.load_params_text("1\t1\tMPC_XY_CRUISE\t12\t9\n", "user.params").expect("loads");
    s.commit_baseline();
    // Set back to the default: differs from the --params baseline, so it must persist.
    s.set("MPC_XY_CRUISE", 10.0).expect("ok");
    s.save_overrides(dir.path()).expect("saved");
    let mut restarted = store();
    restarted.load_params_text("1\t1\tMPC_XY_CRUISE\t12\t9\n", "user.params").expect("loads");
    restarted.commit_baseline();
    restarted.load_overrides(dir.path());
    assert_eq!(restarted.get_f64("MPC_XY_CRUISE"), Some(10.0));
}
