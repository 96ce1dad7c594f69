//! Mission-file parsing: QGroundControl `.plan` and `QGC WPL 110` `.waypoints`.

use hexpilot::mission::fence::Shape;
use hexpilot::mission::item::{MissionKind, cmd, frame};
use hexpilot::mission_file::{MissionFile, MissionFileError, MissionFormat};
use std::path::Path;

const PLAN: &str = r#"{
  "fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
  "mission": {
    "version": 2, "firmwareType": 12, "vehicleType": 2, "cruiseSpeed": 15, "hoverSpeed": 5,
    "plannedHomePosition": [58.3925, 15.5708, 90],
    "items": [
      {"type": "SimpleItem", "autoContinue": true, "command": 22, "doJumpId": 1, "frame": 3,
       "params": [0, 0, 0, null, 58.3925, 15.5708, 40]},
      {"type": "SimpleItem", "autoContinue": false, "command": 16, "doJumpId": 2, "frame": 3,
       "params": [2, 0, 0, 90, 58.395, 15.575, 60]},
      {"type": "SimpleItem", "autoContinue": true, "command": 178, "doJumpId": 3, "frame": 2,
       "params": [1, 12, -1, 0, 0, 0, 0]},
      {"type": "SimpleItem", "autoContinue": true, "command": 20, "doJumpId": 4, "frame": 2,
       "params": [0, 0, 0, 0, 0, 0, 0]}
    ]
  },
  "geoFence": {
    "version": 2,
    "polygons": [{"version": 1, "inclusion": false,
                  "polygon": [[58.393, 15.571], [58.394, 15.571], [58.394, 15.573]]}],
    "circles": [{"version": 1, "inclusion": true,
                 "circle": {"center": [58.3925, 15.5708], "radius": 2000}}]
  },
  "rallyPoints": {"version": 2, "points": []}
}"#;

#[test]
fn plan_items_home_and_fence_are_read() {
    let m = MissionFile::parse(PLAN).expect("valid plan");
    assert_eq!(m.format, MissionFormat::QgcPlan);
    assert_eq!(m.home.alt_amsl_m, 90.0);
    assert_eq!(m.items.len(), 4);
    let wp = &m.items[1];
    assert_eq!((wp.seq, wp.command, wp.frame), (1, cmd::NAV_WAYPOINT, frame::GLOBAL_RELATIVE_ALT));
    assert_eq!((wp.x, wp.y, wp.z), (583_950_000, 155_750_000, 60.0));
    assert_eq!((wp.param1, wp.param4), (2.0, 90.0));
    assert!(!wp.autocontinue);
    assert!(m.items[0].param4.is_nan(), "null params become NaN");
    assert_eq!(m.items[2].param2, 12.0);
    assert!(m.items.iter().all(|i| i.kind == MissionKind::Mission));
    assert_eq!(m.fence_items.len(), 4);
    assert!(m.fence_items.iter().all(|i| i.kind == MissionKind::Fence));
    assert_eq!(m.fence.zones.len(), 2);
    assert!(!m.fence.zones[0].inclusion);
    assert!(matches!(&m.fence.zones[0].shape, Shape::Polygon(v) if v.len() == 3));
    assert!(m.fence.zones[1].inclusion);
    assert!(matches!(m.fence.zones[1].shape, Shape::Circle { radius_m, .. } if radius_m == 2000.0));
}

#[test]
fn complex_items_are_refused_readably() {
    let text = PLAN.replace(
        r#"{"type": "SimpleItem", "autoContinue": true, "command": 20"#,
        r#"{"type": "ComplexItem", "complexItemType": "survey", "command": 20"#,
    );
    let err = MissionFile::parse(&text).expect_err("survey is refused");
    assert!(matches!(err, MissionFileError::ComplexItem { index: 3, .. }), "{err}");
    assert!(err.to_string().contains("survey"));
}

#[test]
fn bad_plans_name_the_field() {
    let no_home = PLAN.replace("\"plannedHomePosition\": [58.3925, 15.5708, 90],", "");
    let err = MissionFile::parse(&no_home).expect_err("home is required");
    assert!(err.to_string().contains("plannedHomePosition"), "{err}");
    let short = PLAN.replace("[2, 0, 0, 90, 58.395, 15.575, 60]", "[2, 0, 0]");
    let err = MissionFile::parse(&short).expect_err("params[7] required");
    assert!(err.to_string().contains("mission.items[1].params"), "{err}");
    assert!(matches!(MissionFile::parse("hello"), Err(MissionFileError::UnknownFormat { .. })));
    assert!(matches!(MissionFile::parse("{ nope"), Err(MissionFileError::Json(_))));
}

#[test]
fn waypoints_line_zero_is_home() {
    let text = "QGC WPL 110\n\
        0\t1\t0\t16\t0\t0\t0\t0\t58.3925\t15.5708\t90.0\t1\n\
        1\t0\t3\t22\t0\t0\t0\t0\t58.3925\t15.5708\t30\t1\n\
        2\t0\t3\t16\t0\t0\t0\t45\t58.3950\t15.5750\t40\t1\n\
        3\t0\t3\t21\t0\t0\t0\t0\t0\t0\t0\t0\n";
    let m = MissionFile::parse(text).expect("valid wpl");
    assert_eq!(m.format, MissionFormat::Wpl110);
    assert_eq!((m.home.lat_deg, m.home.lon_deg, m.home.alt_amsl_m), (58.3925, 15.5708, 90.0));
    assert_eq!(m.items.len(), 3);
    assert_eq!(m.items.iter().map(|i| i.seq).collect::<Vec<_>>(), vec![0, 1, 2]);
    assert_eq!(m.items[0].command, cmd::NAV_TAKEOFF);
    assert_eq!((m.items[1].x, m.items[1].param4), (583_950_000, 45.0));
    assert!(!m.items[2].autocontinue);
    assert!(m.fence.zones.is_empty());
}

#[test]
fn bad_waypoint_lines_name_the_line() {
    let text = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t58.3925\t15.5708\t90.0\t1\n1\t0\t3\tx\n";
    let err = MissionFile::parse(text).expect_err("short line");
    assert!(matches!(err, MissionFileError::WplLine { line: 3, .. }), "{err}");
    assert!(matches!(MissionFile::parse("QGC WPL 110\n"), Err(MissionFileError::NoHome)));
}

#[test]
fn shipped_examples_parse() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut seen = 0;
    for name in ["short_hop.plan", "nfz_detour.plan", "long_loop.plan", "home_square.waypoints"] {
        let m = MissionFile::load(&dir.join(name)).expect(name);
        assert!((m.home.lat_deg - 58.3925).abs() < 1e-9, "{name}");
        assert_eq!(m.items.first().map(|i| i.command), Some(cmd::NAV_TAKEOFF), "{name}");
        seen += 1;
    }
    assert_eq!(seen, 4);
    let nfz = MissionFile::load(&dir.join("nfz_detour.plan")).expect("nfz");
    assert!(nfz.fence.exclusions().count() >= 2);
    let err = MissionFile::load(&dir.join("missing.plan")).expect_err("missing");
    assert!(matches!(err, MissionFileError::Io { .. }));
}
