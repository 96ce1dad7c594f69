//! `hexpilot plan` support: plan.json contract, SVG, readable failures.

use hexpilot::planner::cli::{PlanCliError, run_plan};
use std::path::Path;

fn example(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name)
}

#[test]
fn writes_plan_json_with_the_contract_keys_and_an_svg() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (json_path, svg_path) = (dir.path().join("plan.json"), dir.path().join("plan.svg"));
    let summary =
        run_plan(&example("nfz_detour.plan"), &|_| None, Some(&json_path), Some(&svg_path))
            .expect("plans");
    assert!(summary.text.contains("legs") && summary.text.contains("plan.svg"), "{}", summary.text);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).expect("json")).expect("valid");
    let keys = |o: &serde_json::Value| {
        let mut k: Vec<String> = o.as_object().expect("object").keys().cloned().collect();
        k.sort();
        k
    };
    assert_eq!(keys(&v), ["limits", "points", "stats"]);
    assert_eq!(keys(&v["limits"]), ["accel_mps2", "cell_m", "decel_mps2", "level_m"]);
    assert_eq!(keys(&v["stats"]), ["duration_s", "expansions", "length_m", "plan_ms"]);
    let pts = v["points"].as_array().expect("points");
    assert_eq!(pts.len(), summary.plan.points.len());
    let mut expect = [
        "alt_m",
        "heading_deg",
        "lat",
        "level",
        "lon",
        "maneuver",
        "speed_max_mps",
        "speed_min_mps",
        "speed_mps",
        "t_s",
    ];
    expect.sort_unstable();
    for p in pts {
        assert_eq!(keys(p), expect);
    }
    assert_eq!(pts[0]["maneuver"], "start");
    assert_eq!(pts[0]["alt_m"], 0.0);
    assert_eq!(pts.last().expect("last")["maneuver"], "land");
    assert!(pts.iter().any(|p| p["maneuver"] == "turn"));
    assert_eq!(v["limits"]["cell_m"], 20.0);
    let svg = std::fs::read_to_string(&svg_path).expect("svg");
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("exclusion circle") && svg.contains("<line"), "zones and path drawn");
}

#[test]
fn parameters_come_from_the_lookup() {
    let coarse = |n: &str| (n == "HEX_CELL_M").then_some(40.0);
    let s = run_plan(&example("short_hop.plan"), &coarse, None, None).expect("plans");
    assert_eq!(s.plan.cell_m, 40.0);
    assert!(s.text.contains("40 m cells"), "{}", s.text);
}

#[test]
fn failures_are_readable() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string(example("nfz_detour.plan")).expect("read");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
    // Move the second waypoint into the middle of the first exclusion circle.
    let centre = v["geoFence"]["circles"][0]["circle"]["center"].clone();
    v["mission"]["items"][3]["params"][4] = centre[0].clone();
    v["mission"]["items"][3]["params"][5] = centre[1].clone();
    let bad = dir.path().join("bad.plan");
    std::fs::write(&bad, serde_json::to_string(&v).expect("json")).expect("write");
    let err = run_plan(&bad, &|_| None, None, None).expect_err("goal in zone");
    assert!(matches!(err, PlanCliError::Plan(_)), "{err}");
    let msg = err.to_string();
    assert!(msg.contains("leg 2") && msg.contains("exclusion circle (fence item"), "{msg}");
    let err = run_plan(&dir.path().join("nope.plan"), &|_| None, None, None).expect_err("missing");
    assert!(matches!(err, PlanCliError::File(_)), "{err}");
    let not_a_dir = dir.path().join("file.txt");
    std::fs::write(&not_a_dir, "x").expect("write");
    let out = not_a_dir.join("plan.json");
    let err = run_plan(&example("short_hop.plan"), &|_| None, Some(&out), None).expect_err("dir");
    assert!(matches!(err, PlanCliError::Write { .. }), "{err}");
}
