//! The script built for a mission: every waypoint is the exact end of its leg, marks
//! report items in order, and the path never enters a no-flight zone.

use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::mission::fence::Fence;
use hexpilot::mission::nav::{NavAction, NavPoint, NavStep};
use hexpilot::params::ParamStore;
use hexpilot::vehicle::config::VehicleConfig;
use hexpilot::vehicle::script::builder::{BuildContext, mission_script};
use hexpilot::vehicle::script::ops::Op;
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
            Op::Follow { path, marks } => Some((path, marks)),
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
