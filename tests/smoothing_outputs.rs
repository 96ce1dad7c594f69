//! The smoothing outputs: `traj.json` has exactly the contract keys with lat/lon through the
//! home frame and `alt_m` relative to home; the SVG draws plan, trajectory and zones; the CLI
//! support writes both files.

use hexpilot::control::Gains;
use hexpilot::dynamics::Airframe;
use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::guidance::{ProfileSpec, trapezoid_path};
use hexpilot::smoothing::cli::{SmoothJob, write_outputs};
use hexpilot::smoothing::{smooth, svg, traj_json};
use nalgebra::Vector3;

fn home() -> LocalFrame {
    LocalFrame::new(GeoPoint { lat_deg: 58.4, lon_deg: 15.6, alt_amsl_m: 100.0 })
}

fn small_path() -> hexpilot::guidance::RefPath {
    let c = [
        Vector3::zeros(),
        Vector3::new(0.0, 0.0, -20.0),
        Vector3::new(120.0, 0.0, -20.0),
        Vector3::new(120.0, 60.0, -25.0),
    ];
    let spec = ProfileSpec {
        cruise_mps: 10.0,
        vertical_mps: 2.0,
        accel_mps2: 1.0,
        spacing_m: 20.0,
        acceptance_m: 3.0,
    };
    trapezoid_path(&c, &[0.0, 0.0, 3.0, 0.0], &spec).expect("path")
}

#[test]
fn traj_json_has_exactly_the_contract_keys_and_consistent_values() {
    let path = small_path();
    let r = smooth(&path, &Airframe::default(), &Gains::default(), 0.02).expect("smooth");
    let frame = home();
    let text = traj_json::traj_json(&r, &frame, 1.5, 0.1);
    let v: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    let top: Vec<&str> = v.as_object().expect("object").keys().map(|k| k.as_str()).collect();
    assert_eq!(top, ["samples", "stats"]);
    let stats = v["stats"].as_object().expect("stats");
    let mut keys: Vec<&str> = stats.keys().map(|k| k.as_str()).collect();
    keys.sort_unstable();
    assert_eq!(keys, ["duration_s", "max_cross_track_m", "smooth_ms"]);
    assert_eq!(v["stats"]["smooth_ms"], 1.5);
    let samples = v["samples"].as_array().expect("samples");
    let mut want = [
        "t_s",
        "lat",
        "lon",
        "alt_m",
        "vn_mps",
        "ve_mps",
        "vd_mps",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
    ];
    want.sort_unstable();
    for s in samples {
        let mut k: Vec<&str> = s.as_object().expect("sample").keys().map(|k| k.as_str()).collect();
        k.sort_unstable();
        assert_eq!(k, want);
    }
    // Spacing at least 0.1 s, first and last kept; values match the samples.
    assert!(samples.len() > 10 && samples.len() < r.samples.len());
    let last = r.samples.last().expect("samples");
    let j = &samples[samples.len() - 1];
    assert_eq!(j["t_s"].as_f64(), Some(last.t_s));
    assert!((j["alt_m"].as_f64().expect("alt") + last.pos_ned_m.z).abs() < 1e-9);
    let geo = GeoPoint {
        lat_deg: j["lat"].as_f64().expect("lat"),
        lon_deg: j["lon"].as_f64().expect("lon"),
        alt_amsl_m: 100.0 + j["alt_m"].as_f64().expect("alt"),
    };
    assert!((frame.to_ned_m(geo) - last.pos_ned_m).norm() < 1e-3);
    let yaw = j["yaw_deg"].as_f64().expect("yaw");
    assert!((0.0..360.0).contains(&yaw));
}

#[test]
fn svg_draws_zones_plan_and_trajectory() {
    let zones = vec![
        vec![(10.0, 10.0), (20.0, 10.0), (20.0, 20.0)],
        vec![(50.0, 0.0), (60.0, 0.0), (60.0, 5.0)],
    ];
    let text =
        svg::svg(&[(0.0, 0.0), (100.0, 0.0)], &[(0.0, 0.0), (50.0, 1.0), (100.0, 0.0)], &zones);
    assert!(text.starts_with("<svg"));
    assert_eq!(text.matches("<polygon").count(), 2);
    assert_eq!(text.matches("<polyline").count(), 2);
    assert!(text.trim_end().ends_with("</svg>"));
}

#[test]
fn cli_support_writes_both_files() {
    let dir = tempfile::tempdir().expect("temp dir");
    let json = dir.path().join("traj.json");
    let svg_path = dir.path().join("traj.svg");
    let frame = home();
    let zones = vec![vec![(40.0, 20.0), (80.0, 20.0), (80.0, 40.0), (40.0, 40.0)]];
    let job = SmoothJob {
        airframe: &Airframe::small_5kg(),
        gains: &Gains::default(),
        step_s: 0.04,
        frame: &frame,
        zones_ne: &zones,
    };
    let (r, ms) =
        write_outputs(&small_path(), &job, Some(&json), Some(&svg_path)).expect("written");
    assert!(r.finished && ms >= 0.0);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json")).expect("parse");
    assert_eq!(v["stats"]["duration_s"].as_f64(), Some(r.duration_s));
    assert!(std::fs::read_to_string(&svg_path).expect("svg").contains("<polygon"));
    // A path below a regular file cannot be written.
    let bad = json.join("traj.json");
    let err =
        write_outputs(&small_path(), &job, Some(&bad), None).map(|_| ()).expect_err("below a file");
    assert!(err.to_string().contains("could not write"), "{err}");
}
