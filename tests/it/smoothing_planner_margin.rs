//! The planner's safety margin is what keeps the smoothed (flown) trajectory out of zones: real
//! honeycomb plans between zones that hug the direct route, smoothed through the helicopter
//! model, never enter a zone, and the plan itself keeps at least `HEX_MARGIN_M` from every zone.

use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::mission::fence::{Fence, Shape, Zone};
use hexpilot::params::ParamStore;
use hexpilot::planner::mission::{StartState, Waypoint, plan_mission};
use hexpilot::planner::zones::ZoneNe;
use hexpilot::smoothing::smooth;
use hexpilot::vehicle::config::VehicleConfig;
use hexpilot::vehicle::script::path::{LegEnd, ref_path};
use nalgebra::Vector3;

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };

fn polygon(frame: &LocalFrame, ne: &[(f64, f64)], seq: u16) -> Zone {
    let v = ne.iter().map(|&(n, e)| {
        let g = frame.to_geo(Vector3::new(n, e, 0.0));
        (g.lat_deg, g.lon_deg)
    });
    Zone {
        shape: Shape::Polygon(v.collect()),
        inclusion: false,
        alt_band_rel_m: None,
        first_seq: seq,
    }
}

fn circle(frame: &LocalFrame, n: f64, e: f64, r: f64, seq: u16) -> Zone {
    let g = frame.to_geo(Vector3::new(n, e, 0.0));
    Zone {
        shape: Shape::Circle { lat_deg: g.lat_deg, lon_deg: g.lon_deg, radius_m: r },
        inclusion: false,
        alt_band_rel_m: None,
        first_seq: seq,
    }
}

/// Smallest distance from any point of the polyline `pts` (sampled every metre) to a zone.
fn clearance(zones: &[ZoneNe], pts: &[(f64, f64)]) -> f64 {
    let mut best = f64::INFINITY;
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let n = ((b.0 - a.0).hypot(b.1 - a.1)).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let p = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            for z in zones {
                best = best.min(z.signed_distance_m(p));
            }
        }
    }
    best
}

fn fly_between_zones(zones: Vec<Zone>, goals_ne: &[(f64, f64)]) {
    let params = ParamStore::from_embedded().expect("params");
    let cfg = VehicleConfig::from_params(&params);
    let frame = LocalFrame::new(HOME);
    let fence = Fence { zones, return_point: None };
    let alt = cfg.min_level_alt_m();
    let start =
        StartState { north_m: 0.0, east_m: 0.0, alt_rel_m: alt, heading_deg: 0.0, speed_mps: 0.0 };
    let goals: Vec<Waypoint> = goals_ne
        .iter()
        .map(|&(n, e)| Waypoint {
            north_m: n,
            east_m: e,
            alt_rel_m: alt,
            heading_deg: None,
            speed_max_mps: None,
            item_seq: None,
        })
        .collect();
    let plan = plan_mission(&cfg.planner, &frame, &fence, &start, &goals).expect("a route exists");
    let ends: Vec<LegEnd> = goals_ne
        .iter()
        .map(|&(n, e)| LegEnd { pos_ned_m: Vector3::new(n, e, -alt), acceptance_m: 3.0 })
        .collect();
    let (path, _) = ref_path(&plan, Vector3::new(0.0, 0.0, -alt), &ends).expect("path");
    let zones_ne = ZoneNe::from_fence(&fence, &frame);

    let plan_ne: Vec<(f64, f64)> =
        path.points().iter().map(|p| (p.pos_ned_m.x, p.pos_ned_m.y)).collect();
    let plan_clear = clearance(&zones_ne, &plan_ne);
    assert!(
        plan_clear >= cfg.planner.margin_m - 1e-6,
        "plan clearance {plan_clear:.2} m < HEX_MARGIN_M {} m",
        cfg.planner.margin_m
    );

    let step_s = params.get_f64("HSIM_SMOOTH_DT").expect("HSIM_SMOOTH_DT");
    let r = smooth(&path, &cfg.airframe, &cfg.gains, step_s).expect("smooths");
    let traj: Vec<(f64, f64)> = r.samples.iter().map(|s| (s.pos_ned_m.x, s.pos_ned_m.y)).collect();
    let traj_clear = clearance(&zones_ne, &traj);
    assert!(traj_clear > 0.0, "trajectory enters a zone (clearance {traj_clear:.2} m)");
    for &(n, e) in goals_ne {
        let closest = r
            .samples
            .iter()
            .map(|s| (s.pos_ned_m - Vector3::new(n, e, -alt)).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(closest <= 3.0 + 1e-6, "waypoint ({n}, {e}) missed by {closest:.2} m");
    }
}

#[test]
fn a_zone_square_on_the_direct_route_is_flown_around() {
    let frame = LocalFrame::new(HOME);
    let block = polygon(&frame, &[(250.0, -60.0), (350.0, -60.0), (350.0, 60.0), (250.0, 60.0)], 0);
    fly_between_zones(vec![block], &[(600.0, 0.0)]);
}

#[test]
fn a_corridor_between_hugging_zones_is_flown_through() {
    let frame = LocalFrame::new(HOME);
    // Two zones leave a 90 m gap across the route; circles hug the legs after it.
    let west =
        polygon(&frame, &[(200.0, -400.0), (300.0, -400.0), (300.0, -45.0), (200.0, -45.0)], 0);
    let east = polygon(&frame, &[(200.0, 45.0), (300.0, 45.0), (300.0, 400.0), (200.0, 400.0)], 4);
    let c1 = circle(&frame, 500.0, 60.0, 40.0, 8);
    let c2 = circle(&frame, 650.0, 160.0, 35.0, 9);
    fly_between_zones(vec![west, east, c1, c2], &[(450.0, 0.0), (700.0, 80.0)]);
}
