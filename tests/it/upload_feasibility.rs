//! `mission::feasibility`: what would be refused at arm (or flown wrongly) is refused at
//! upload, naming the item and the field; the examples in examples/ pass.

use hexpilot::geo::GeoPoint;
use hexpilot::mission::feasibility::{Env, Infeasible, Limits, MAX_HOLD_S, check_feasibility};
use hexpilot::mission::fence::Fence;
use hexpilot::mission::item::{MissionItem, MissionKind, cmd, frame};
use hexpilot::mission::nav::NavError;
use hexpilot::mission::validate::{Field, ValidationError, validate_list};
use hexpilot::mission_file::MissionFile;
use hexpilot::params::ParamStore;

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };

fn limits() -> Limits {
    Limits::from_params(&ParamStore::from_embedded().expect("embedded params"))
}

fn item(seq: u16, command: u16, lat: f64, lon: f64, z: f32) -> MissionItem {
    let positioned = hexpilot::mission::validate::needs_position(command);
    MissionItem {
        seq,
        frame: if positioned { frame::GLOBAL_RELATIVE_ALT } else { frame::MISSION },
        command,
        current: seq == 0,
        autocontinue: true,
        param1: 0.0,
        param2: 0.0,
        param3: 0.0,
        param4: f32::NAN,
        x: (lat * 1e7).round() as i32,
        y: (lon * 1e7).round() as i32,
        z,
        kind: if cmd::is_fence(command) { MissionKind::Fence } else { MissionKind::Mission },
    }
}

/// North/east metres from home as lat/lon.
fn at(north_m: f64, east_m: f64) -> (f64, f64) {
    let dlat = north_m / 111_320.0;
    let dlon = east_m / (111_320.0 * HOME.lat_deg.to_radians().cos());
    (HOME.lat_deg + dlat, HOME.lon_deg + dlon)
}

fn wp(seq: u16, north_m: f64, east_m: f64, alt: f32) -> MissionItem {
    let (lat, lon) = at(north_m, east_m);
    item(seq, cmd::NAV_WAYPOINT, lat, lon, alt)
}

/// takeoff, three waypoints, a speed change, land: the baseline that passes.
fn mission() -> Vec<MissionItem> {
    let (lat, lon) = (HOME.lat_deg, HOME.lon_deg);
    let mut speed = item(2, cmd::DO_CHANGE_SPEED, 0.0, 0.0, 0.0);
    speed.param2 = 8.0;
    vec![
        item(0, cmd::NAV_TAKEOFF, lat, lon, 30.0),
        wp(1, 200.0, 0.0, 40.0),
        speed,
        wp(3, 200.0, 300.0, 60.0),
        item(4, cmd::NAV_LAND, lat, lon, 0.0),
    ]
}

fn check_with(
    kind: MissionKind,
    items: &[MissionItem],
    fence: &Fence,
) -> Result<(), ValidationError> {
    assert_eq!(validate_list(kind, items), Ok(()), "the list itself is valid");
    check_feasibility(kind, items, &Env { home: HOME, fence, limits: limits() })
}

fn check(items: &[MissionItem]) -> Result<(), ValidationError> {
    check_with(MissionKind::Mission, items, &Fence::default())
}

/// The refusal, its field, and a sanity check of its text (names the item, one line).
fn refused(items: &[MissionItem], seq: u16, field: Field) -> Infeasible {
    let e = check(items).expect_err("refused");
    assert_eq!(e.field(), field, "{e}");
    let text = e.to_string();
    assert!(text.contains(&format!("item {seq}")) && !text.contains('\n'), "{text}");
    assert!(e.short().len() <= 50, "{}", e.short());
    match e {
        ValidationError::Infeasible(i) => i,
        other => panic!("not a feasibility refusal: {other}"),
    }
}

#[test]
fn the_baseline_mission_passes() {
    assert_eq!(check(&mission()), Ok(()));
}

#[test]
fn altitudes_outside_ground_to_top_level_are_refused_not_clamped() {
    let top = limits().alt_max_rel_m;
    assert_eq!(top, 150.0, "HEX_ALT_MAX_M 150 / HEX_LEVEL_M 15 by default");
    for (alt, low) in [(-1000.0, true), (0.5, true), (1e6, false), (top as f32 + 1.0, false)] {
        let mut m = mission();
        m[3].z = alt;
        let e = refused(&m, 3, Field::Z);
        assert!(matches!(e, Infeasible::TooLow { .. }) == low, "{alt}: {e}");
    }
    let mut m = mission();
    m[3].z = top as f32;
    assert_eq!(check(&m), Ok(()), "the top level itself is allowed");
    // AMSL frame: 90 m AMSL at a 90 m home is the ground.
    let mut m = mission();
    m[1].frame = frame::GLOBAL;
    m[1].z = 90.0;
    refused(&m, 1, Field::Z);
    let mut m = mission();
    m[0].z = 1e6;
    refused(&m, 0, Field::Z);
}

#[test]
fn zero_zero_is_refused_for_waypoints_but_means_here_for_land() {
    let mut m = mission();
    (m[1].x, m[1].y) = (0, 0);
    assert!(matches!(refused(&m, 1, Field::X), Infeasible::NullIsland { seq: 1, .. }));
    let mut m = mission();
    (m[4].x, m[4].y) = (0, 0);
    assert_eq!(check(&m), Ok(()));
}

#[test]
fn first_waypoint_and_leg_distances_follow_mis_dist_1wp_and_wps() {
    let mut far = mission();
    far.remove(0);
    for (i, it) in far.iter_mut().enumerate() {
        it.seq = i as u16;
    }
    far[0] = wp(0, 0.0, 5_000_000.0, 40.0); // 5,000 km east
    assert!(matches!(refused(&far, 0, Field::X), Infeasible::FirstTooFar { .. }));
    let mut m = mission();
    m[3] = wp(3, 200.0, 6000.0, 60.0);
    let e = refused(&m, 3, Field::X);
    assert!(matches!(e, Infeasible::LegTooLong { from_seq: 1, .. }), "{e}");
    // 0 disables both checks (PX4's rule).
    let l = Limits { dist_1wp_m: 0.0, dist_wps_m: 0.0, ..limits() };
    let env = Env { home: HOME, fence: &Fence::default(), limits: l };
    assert_eq!(check_feasibility(MissionKind::Mission, &m, &env), Ok(()));
}

#[test]
fn do_jump_to_itself_and_negative_repeats_are_refused() {
    let mut m = mission();
    m[2] = item(2, cmd::DO_JUMP, 0.0, 0.0, 0.0);
    (m[2].param1, m[2].param2) = (2.0, 1.0);
    assert!(matches!(refused(&m, 2, Field::Param1), Infeasible::JumpToItself { seq: 2 }));
    for repeat in [-1.0, -5.0, 1.5, f32::NAN] {
        (m[2].param1, m[2].param2) = (1.0, repeat);
        assert!(matches!(refused(&m, 2, Field::Param2), Infeasible::JumpRepeat { .. }));
    }
    (m[2].param1, m[2].param2) = (1.0, 2.0);
    assert_eq!(check(&m), Ok(()));
    // A loop that expands past the step limit is refused now, not at arm.
    m[2].param2 = 1e9;
    let e = refused(&m, 2, Field::Param2);
    assert!(matches!(e, Infeasible::Steps(NavError::EndlessJump { .. })), "{e}");
}

#[test]
fn negative_and_infinite_speeds_are_refused_but_minus_one_and_two_mean_no_change() {
    for (speed, ok) in
        [(-5.0, false), (f32::INFINITY, false), (-1.0, true), (-2.0, true), (f32::NAN, true)]
    {
        let mut m = mission();
        m[2].param2 = speed;
        if ok {
            assert_eq!(check(&m), Ok(()), "{speed}");
        } else {
            assert!(matches!(refused(&m, 2, Field::Param2), Infeasible::Speed { .. }));
        }
    }
}

#[test]
fn absurd_hold_loiter_and_delay_times_are_refused() {
    let (lat, lon) = at(200.0, 0.0);
    for command in [cmd::NAV_WAYPOINT, cmd::NAV_LOITER_TIME, cmd::NAV_DELAY] {
        for secs in [1e9, -1.0, MAX_HOLD_S as f32 + 1.0, f32::INFINITY] {
            let mut m = mission();
            m[1] = item(1, command, lat, lon, 40.0);
            m[1].param1 = secs;
            let e = refused(&m, 1, Field::Param1);
            assert!(matches!(e, Infeasible::HoldTime { .. }), "{command} {secs}: {e}");
        }
        let mut m = mission();
        m[1] = item(1, command, lat, lon, 40.0);
        m[1].param1 = 30.0;
        assert_eq!(check(&m), Ok(()), "{command}");
    }
}

fn polygon(first_seq: u16, command: u16, pts: &[(f64, f64)]) -> Vec<MissionItem> {
    pts.iter()
        .enumerate()
        .map(|(i, (n, e))| {
            let (lat, lon) = at(*n, *e);
            let mut it = item(first_seq + i as u16, command, lat, lon, 0.0);
            it.param1 = pts.len() as f32;
            it
        })
        .collect()
}

fn fence_refused(items: &[MissionItem], seq: u16) -> Infeasible {
    let e = check_with(MissionKind::Fence, items, &Fence::default()).expect_err("refused");
    assert_eq!(e.field(), Field::X);
    assert!(e.to_string().contains(&format!("fence item {seq}")), "{e}");
    match e {
        ValidationError::Infeasible(i) => i,
        other => panic!("{other}"),
    }
}

#[test]
fn degenerate_and_self_intersecting_polygons_are_refused() {
    let ex = cmd::FENCE_POLYGON_EXCLUSION;
    let square = [(500.0, 500.0), (500.0, 600.0), (600.0, 600.0), (600.0, 500.0)];
    assert_eq!(check_with(MissionKind::Fence, &polygon(0, ex, &square), &Fence::default()), Ok(()));
    let bow = [(500.0, 500.0), (600.0, 600.0), (600.0, 500.0), (500.0, 600.0)];
    let e = fence_refused(&polygon(0, ex, &bow), 0);
    assert!(matches!(e, Infeasible::CrossingEdges { edge_a: 0, edge_b: 2, .. }), "{e}");
    let repeated = [(500.0, 500.0), (500.0, 500.0), (600.0, 600.0)];
    let e = fence_refused(&polygon(0, ex, &repeated), 0);
    assert!(matches!(e, Infeasible::DegeneratePolygon { distinct: 2, .. }), "{e}");
    let line = [(500.0, 500.0), (550.0, 550.0), (600.0, 600.0)];
    let mut items = polygon(0, cmd::FENCE_POLYGON_INCLUSION, &square);
    items.extend(polygon(4, ex, &line));
    let e = fence_refused(&items, 4);
    assert!(matches!(e, Infeasible::DegeneratePolygon { seq: 4, .. }), "{e}");
}

#[test]
fn a_fence_with_home_inside_an_exclusion_zone_is_refused() {
    let around_home = [(-50.0, -50.0), (-50.0, 50.0), (50.0, 50.0), (50.0, -50.0)];
    let e = fence_refused(&polygon(0, cmd::FENCE_POLYGON_EXCLUSION, &around_home), 0);
    assert!(matches!(e, Infeasible::HomeInExclusion { .. }), "{e}");
    let mut circle = item(0, cmd::FENCE_CIRCLE_EXCLUSION, HOME.lat_deg, HOME.lon_deg, 0.0);
    circle.param1 = 30.0;
    assert!(matches!(fence_refused(&[circle], 0), Infeasible::HomeInExclusion { .. }));
    // The same zones as inclusion zones are fine, and a mission under a stored fence with home
    // in a no-flight zone is refused too.
    let inc = polygon(0, cmd::FENCE_POLYGON_INCLUSION, &around_home);
    assert_eq!(check_with(MissionKind::Fence, &inc, &Fence::default()), Ok(()));
    let stored = Fence::from_items(&[circle]).expect("fence");
    let e = check_with(MissionKind::Mission, &mission(), &stored).expect_err("home in zone");
    assert!(matches!(e, ValidationError::Infeasible(Infeasible::HomeInExclusion { .. })));
}

#[test]
fn every_example_passes_the_checks() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).expect("examples/") {
        let path = entry.expect("entry").path();
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if !matches!(ext, "plan" | "waypoints") {
            continue;
        }
        let f = MissionFile::load(&path).expect("example loads");
        let env = Env { home: f.home, fence: &f.fence, limits: limits() };
        for (kind, items) in
            [(MissionKind::Mission, &f.items), (MissionKind::Fence, &f.fence_items)]
        {
            validate_list(kind, items).expect("valid list");
            if let Err(e) = check_feasibility(kind, items, &env) {
                panic!("{}: {kind:?}: {e}", path.display());
            }
        }
        checked += 1;
    }
    assert!(checked >= 8, "the example missions ({checked})");
}
