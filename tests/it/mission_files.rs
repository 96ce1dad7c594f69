//! Mission files as QGroundControl writes them, read the way an upload is checked: `.plan`
//! nulls, complex items flown from their stored items, and `hexpilot plan`, `smooth` and `fly`
//! accepting and refusing the same files with the same words.

use hexpilot::mission::feasibility::Limits;
use hexpilot::mission::item::cmd;
use hexpilot::mission_file::{MissionFile, MissionFileError};
use hexpilot::params::ParamStore;
use hexpilot::vehicle::config::VehicleConfig;
use hexpilot::vehicle::script::route::home_route;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn limits() -> Limits {
    Limits::from_params(&ParamStore::from_embedded().expect("params"))
}

fn data(name: &str) -> PathBuf {
    root().join("tests/data/mission_files").join(name)
}

#[test]
fn a_null_item_altitude_is_nan_and_refused_as_an_upload_is() {
    let f = MissionFile::load(&data("null_altitude.plan")).expect("parses");
    assert!(f.items[2].z.is_nan(), "null altitude stays NaN, not 0");
    let err = f.check(&limits()).expect_err("refused");
    assert!(matches!(err, MissionFileError::Refused { .. }));
    assert!(err.to_string().starts_with("item 2: altitude NaN"), "{err}");
}

#[test]
fn a_null_home_altitude_is_read_as_zero_and_flagged() {
    let f = MissionFile::load_checked(&data("null_home_altitude.plan"), &limits()).expect("ok");
    assert!(!f.home_alt_given);
    assert_eq!(f.home.alt_amsl_m, 0.0);
    assert!((f.home.lat_deg - 58.3925).abs() < 1e-9);
}

#[test]
fn a_ground_level_waypoint_is_refused_with_its_item_number() {
    let err = MissionFile::load_checked(&data("ground_level_waypoint.plan"), &limits())
        .expect_err("refused");
    assert!(err.to_string().starts_with("mission item 2: altitude 0.0 m above home is below"));
    let err =
        MissionFile::load_checked(&data("ground_level.waypoints"), &limits()).expect_err("wpl");
    assert!(err.to_string().contains("mission item 1: altitude 0.0 m"), "{err}");
    assert!(err.to_string().ends_with("(line 4 of the file)"), "{err}");
}

#[test]
fn terrain_frames_and_structure_scans_are_refused_clearly() {
    let err = MissionFile::load_checked(&data("terrain_frame.plan"), &limits()).expect_err("10");
    assert!(err.to_string().contains("frame 10") && err.to_string().contains("terrain"));
    let err = MissionFile::load(&data("structure_scan.plan")).expect_err("structure scan");
    assert!(err.to_string().contains("StructureScan"), "{err}");
}

#[test]
fn a_survey_is_flown_from_the_items_qgroundcontrol_stored() {
    let path = root().join("examples/qgc_survey.plan");
    let f = MissionFile::load_checked(&path, &limits()).expect("survey");
    let text: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("read")).expect("json");
    let stored = text["mission"]["items"][1]["TransectStyleComplexItem"]["Items"]
        .as_array()
        .expect("stored items")
        .len();
    assert_eq!(f.items.len(), 1 + stored + 1, "takeoff, the stored items, return");
    assert!(f.origins[1..=stored].iter().all(|o| o.complex.as_deref() == Some("survey")));
    // Every stored transect waypoint becomes a goal of the route, in order.
    let cfg = VehicleConfig::from_params(&ParamStore::from_embedded().expect("params"));
    let route = home_route(&cfg, &f.home, &f.items, &f.fence).expect("route");
    let wps: Vec<u16> =
        f.items.iter().filter(|i| i.command == cmd::NAV_WAYPOINT).map(|i| i.seq).collect();
    let goals: Vec<u16> =
        route.travels().flat_map(|t| t.goals.iter().filter_map(|g| g.item_seq)).collect();
    for seq in &wps {
        assert!(goals.contains(seq), "waypoint {seq} is a goal: {goals:?}");
    }
}

/// The outcome of one subcommand on a file: Ok, or the refusal's one line.
fn outcome(args: &[&str], file: &Path) -> Result<(), String> {
    let out = Command::new(env!("CARGO_BIN_EXE_hexpilot"))
        .args(args)
        .arg(file)
        .output()
        .expect("runs hexpilot");
    if out.status.success() {
        return Ok(());
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    let line = stderr.lines().rfind(|l| l.contains(": ")).unwrap_or("").to_string();
    Err(line.trim_start_matches("Error: ").trim_start_matches("hexpilot: ").to_string())
}

#[test]
fn plan_smooth_and_fly_accept_and_refuse_the_same_files() {
    let mut files: Vec<PathBuf> = Vec::new();
    for dir in [root().join("examples"), root().join("tests/data/mission_files")] {
        for e in std::fs::read_dir(dir).expect("dir") {
            let p = e.expect("entry").path();
            if p.extension().is_some_and(|x| x == "plan" || x == "waypoints") {
                files.push(p);
            }
        }
    }
    files.sort();
    assert!(files.len() >= 12, "{files:?}");
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out.json");
    let out = out.to_str().expect("utf-8");
    for f in &files {
        let loaded = MissionFile::load_checked(f, &limits()).map_err(|e| e.to_string());
        let plan = outcome(&["plan", "--out", out], f);
        let smooth = outcome(&["smooth", "--out", out], f);
        let fly = outcome(&["fly", "--max-sim-s", "5"], f);
        match &loaded {
            Err(why) => {
                let expect = format!("{}: {why}", f.display());
                assert_eq!(plan.as_ref().err(), Some(&expect), "plan {}", f.display());
                assert_eq!(smooth.as_ref().err(), Some(&expect), "smooth {}", f.display());
                assert_eq!(fly.as_ref().err(), Some(&expect), "fly {}", f.display());
            }
            Ok(_) => {
                assert!(
                    plan.is_ok() && smooth.is_ok(),
                    "{}: accepted, yet plan {plan:?} / smooth {smooth:?}",
                    f.display()
                );
                // Accepted files start flying: 5 s later the mission is not yet done.
                let fly = fly.expect_err("5 s is too short to finish");
                assert!(fly.contains("did not complete within"), "{}: {fly}", f.display());
            }
        }
    }
}
