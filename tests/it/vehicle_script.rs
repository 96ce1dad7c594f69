//! The route and script built for a mission: every waypoint is the exact end of its leg, marks
//! report items in order, speed changes limit the following legs, and the route shown as one
//! plan starts on the ground and ends with the landing.

use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::mission::fence::Fence;
use hexpilot::mission::item::{MissionItem, MissionKind, cmd, frame};
use hexpilot::mission::nav::{NavAction, NavPoint, NavStep};
use hexpilot::params::ParamStore;
use hexpilot::planner::Maneuver;
use hexpilot::vehicle::config::VehicleConfig;
use hexpilot::vehicle::script::builder::mission_script;
use hexpilot::vehicle::script::ops::Op;
use hexpilot::vehicle::script::route::{BuildContext, home_route};
use hexpilot::vehicle::script::route_plan::route_plan;
use nalgebra::Vector3;

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };

fn wp(frame: &LocalFrame, seq: u16, n: f64, e: f64, alt: f64) -> NavStep {
    let g = frame.to_geo(Vector3::new(n, e, -alt));
    NavStep {
        seq,
        action: NavAction::Waypoint {
            to: NavPoint { lat_deg: g.lat_deg, lon_deg: g.lon_deg, alt_rel_m: alt },
            hold_s: 0.0,
            acceptance_m: Some(2.0),
            yaw_deg: None,
        },
    }
}

#[test]
fn each_leg_ends_exactly_at_its_waypoint() {
    let params = ParamStore::from_embedded().expect("params");
    let cfg = VehicleConfig::from_params(&params);
    let frame = LocalFrame::new(HOME);
    let fence = Fence::default();
    let steps = vec![
        NavStep { seq: 0, action: NavAction::Takeoff { alt_rel_m: 20.0, at: None } },
        wp(&frame, 1, 150.0, 0.0, 40.0),
        wp(&frame, 2, 150.0, 150.0, 40.0),
        NavStep { seq: 3, action: NavAction::Land { at: None } },
    ];
    let ctx = BuildContext { cfg: &cfg, frame: &frame, fence: &fence };
    let ops = mission_script(ctx, &steps, Vector3::zeros(), true, 10.0).expect("plans");
    let follows: Vec<_> = ops
        .iter()
        .filter_map(|o| match o {
            Op::Follow { path, marks, .. } => Some((path, marks)),
            _ => None,
        })
        .collect();
    assert_eq!(follows.len(), 1, "{ops:#?}");
    let (path, marks) = follows[0];
    let pts = path.points();
    for (i, p) in pts.iter().enumerate() {
        eprintln!(
            "{i}: {:?} v={:.1} t={:.1} acc={}",
            p.pos_ned_m.as_slice(),
            p.speed_mps,
            p.t_s,
            p.acceptance_m
        );
    }
    eprintln!("marks {marks:?}");
    assert_eq!(marks.iter().map(|m| m.1).collect::<Vec<_>>(), vec![1, 2]);
    let last = pts.last().expect("points").pos_ned_m;
    assert!((last - Vector3::new(150.0, 150.0, -40.0)).norm() < 1e-6, "{last:?}");
    let first_goal = pts[marks[0].0].pos_ned_m;
    assert!((first_goal - Vector3::new(150.0, 0.0, -40.0)).norm() < 1e-6, "{first_goal:?}");
}

fn item(seq: u16, command: u16, p2: f32, n: f64, e: f64, alt: f32) -> MissionItem {
    let g = LocalFrame::new(HOME).to_geo(Vector3::new(n, e, 0.0));
    MissionItem {
        seq,
        frame: frame::GLOBAL_RELATIVE_ALT,
        command,
        current: seq == 0,
        autocontinue: true,
        param1: 0.0,
        param2: p2,
        param3: 0.0,
        param4: f32::NAN,
        x: (g.lat_deg * 1e7).round() as i32,
        y: (g.lon_deg * 1e7).round() as i32,
        z: alt,
        kind: MissionKind::Mission,
    }
}

#[test]
fn items_change_speed_and_return() {
    let cfg = VehicleConfig::from_params(&ParamStore::from_embedded().expect("params"));
    let frame = LocalFrame::new(HOME);
    let items = [
        item(0, cmd::NAV_TAKEOFF, 0.0, 0.0, 0.0, 30.0),
        item(1, cmd::NAV_WAYPOINT, 0.0, 600.0, 0.0, 45.0),
        item(2, cmd::DO_CHANGE_SPEED, 5.0, 0.0, 0.0, 0.0),
        item(3, cmd::NAV_WAYPOINT, 0.0, 600.0, 600.0, 45.0),
        item(4, cmd::NAV_RETURN_TO_LAUNCH, 0.0, 0.0, 0.0, 0.0),
    ];
    let route = home_route(&cfg, &HOME, &items, &Fence::default()).expect("route");
    // The waypoints fly through as one travel; the return is planned from the hover after them.
    let travels: Vec<_> = route.travels().collect();
    assert_eq!(travels.len(), 2);
    assert_eq!(travels[0].reached, vec![vec![1, 2], vec![3]]);
    assert_eq!(travels[0].goals[0].speed_max_mps, Some(cfg.cruise_mps));
    assert_eq!(travels[0].goals[1].speed_max_mps, Some(5.0));
    let (plan, ends) = route_plan(&route, &frame, cfg.planner.vz_mps).expect("plan");
    assert_eq!((plan.legs.len(), ends.len()), (3, 3));
    assert_eq!(plan.legs[1].item_seq, Some(3));
    let top = |leg: usize| {
        plan.points.iter().filter(|p| p.leg == leg).map(|p| p.speed_mps).fold(0.0, f64::max)
    };
    let (leg1, leg2) = (top(0), top(1));
    assert!(
        leg1 > 5.0 + 1e-6 && leg1 <= cfg.cruise_mps + 1e-9 && leg2 <= 5.0 + 1e-9,
        "{leg1} {leg2}"
    );
    assert_eq!(plan.points[0].maneuver, Maneuver::Start);
    assert_eq!(plan.points[1].maneuver, Maneuver::Takeoff);
    assert!((plan.points[1].t_s - 30.0 / cfg.planner.vz_mps).abs() < 1e-9);
    let last = plan.points.last().expect("points");
    assert_eq!((last.maneuver, last.alt_rel_m), (Maneuver::Land, 0.0));
    assert!(last.ned_m[0].abs() < 1e-6 && last.ned_m[1].abs() < 1e-6, "lands at home");
    assert!(plan.points.windows(2).all(|w| w[1].t_s >= w[0].t_s), "time runs forward");
    // A takeoff at 10 m is flown as written (the levels fit the mission's altitudes); one
    // below the safety floor HEX_ALT_MIN_M climbs to its altitude, then on to the lowest level
    // before the first leg, as the vehicle does.
    let mut low = items;
    low[0].z = 10.0;
    let route = home_route(&cfg, &HOME, &low, &Fence::default()).expect("route");
    let (plan, _) = route_plan(&route, &frame, cfg.planner.vz_mps).expect("plan");
    assert_eq!((plan.points[1].maneuver, plan.points[1].alt_rel_m), (Maneuver::Takeoff, 10.0));
    assert_ne!(plan.points[2].maneuver, Maneuver::Pitch, "no climb to a level above 10 m");
    let lowest = cfg.min_level_alt_m();
    assert!(lowest < 10.0, "the floor {lowest} m is below the mission");
    low[0].z = (lowest / 2.0) as f32;
    let route = home_route(&cfg, &HOME, &low, &Fence::default()).expect("route");
    let (plan, _) = route_plan(&route, &frame, cfg.planner.vz_mps).expect("plan");
    assert_eq!(plan.points[1].maneuver, Maneuver::Takeoff);
    assert_eq!((plan.points[2].maneuver, plan.points[2].alt_rel_m), (Maneuver::Pitch, lowest));
}
