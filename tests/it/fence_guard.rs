//! The fence guard flown for real: a hovering helicopter is given outside targets
//! (`Directive::Track`) that pass through `FenceGuard::limit` every logic tick, as
//! `Vehicle::fly_physics` does in an external mode, and its true position is checked after every
//! physics step: it never enters the zone, it stops outside the margin, and the rest of the
//! setpoint (along the boundary, vertical) is followed.

use hexpilot::geo::GeoPoint;
use hexpilot::guidance::{Directive, TrackTarget};
use hexpilot::mission::store::MissionStore;
use hexpilot::params::ParamStore;
use hexpilot::planner::zones::{ShapeNe, ZoneNe};
use hexpilot::time::{SimDuration, SimTime};
use hexpilot::vehicle::config::VehicleConfig;
use hexpilot::vehicle::fence_guard::FenceGuard;
use hexpilot::vehicle::helicopter::Helicopter;
use hexpilot::vehicle::{LOGIC_TICK, Vehicle};
use nalgebra::Vector3;

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };

/// A helicopter hovering 20 m above home (taken off by the vehicle), the time, and the config.
fn hovering() -> (Helicopter, SimTime, VehicleConfig) {
    let cfg = VehicleConfig::from_params(&ParamStore::from_embedded().expect("params"));
    let missions = MissionStore::new();
    let mut v = Vehicle::new(cfg.clone(), HOME);
    v.takeoff(Some(HOME.alt_amsl_m + 20.0), &missions, SimTime::ZERO).expect("takeoff");
    v.arm(false, &missions, SimTime::ZERO).expect("arm");
    let mut t = SimTime::ZERO;
    while t < SimTime::ZERO + SimDuration::from_secs(20) {
        t += LOGIC_TICK;
        v.tick(t, &missions);
    }
    assert!((v.true_pos_ned_m().z + 20.0).abs() < 1.0, "hovering at 20 m");
    (v.helicopter().clone(), t, cfg)
}

fn guard(zones: Vec<ZoneNe>, cfg: &VehicleConfig) -> FenceGuard {
    FenceGuard::from_zones(zones, cfg.planner.margin_m, cfg.gains.guidance.brake_mps2)
}

fn circle(n: f64, e: f64, r: f64, inclusion: bool) -> ZoneNe {
    ZoneNe {
        shape: ShapeNe::Circle { centre: (n, e), radius_m: r },
        inclusion,
        alt_band_rel_m: None,
        label: "test circle".into(),
    }
}

/// Flies `target` through `g` for `secs`; returns every true position (one per physics step)
/// and whether the guard limited the target at some tick.
fn fly_guarded(
    heli: &mut Helicopter,
    t: &mut SimTime,
    g: &FenceGuard,
    target: TrackTarget,
    secs: u64,
) -> (Vec<Vector3<f64>>, bool) {
    let end = *t + SimDuration::from_secs(secs);
    let mut track = Vec::new();
    let mut limited = false;
    let per_tick = LOGIC_TICK.as_micros() / heli.physics_step_us();
    while *t < end {
        let out = g.limit(&target, heli.sensed_state().pos_ned_m);
        limited |= out.zone.is_some();
        let d = Directive::Track(out.target);
        for _ in 0..per_tick {
            heli.step(&d, *t).expect("step");
            *t += heli.physics_step();
            track.push(heli.true_state().pos_ned_m);
        }
    }
    (track, limited)
}

fn min_clearance(track: &[Vector3<f64>], z: &ZoneNe) -> f64 {
    let c = |p: &Vector3<f64>| {
        let d = z.signed_distance_m((p.x, p.y));
        if z.inclusion { -d } else { d }
    };
    track.iter().map(c).fold(f64::INFINITY, f64::min)
}

fn square(n0: f64, e0: f64, n1: f64, e1: f64, label: &str) -> ZoneNe {
    ZoneNe {
        shape: ShapeNe::Polygon(vec![(n0, e0), (n1, e0), (n1, e1), (n0, e1)]),
        inclusion: false,
        alt_band_rel_m: None,
        label: label.into(),
    }
}

#[test]
fn a_velocity_towards_a_zone_stops_outside_its_margin_and_never_enters() {
    let (mut heli, mut t, cfg) = hovering();
    let zone = square(100.0, -40.0, 160.0, 40.0, "test square");
    let g = guard(vec![zone.clone()], &cfg);
    let target = TrackTarget::velocity(Vector3::new(10.0, 0.0, 0.0), None);
    let (track, limited) = fly_guarded(&mut heli, &mut t, &g, target, 40);
    assert!(limited, "the guard limited the setpoint");
    let closest = min_clearance(&track, &zone);
    assert!(closest > 0.0, "never inside the zone (closest {closest:.2} m)");
    let end = *track.last().expect("track");
    let stopped = zone.signed_distance_m((end.x, end.y));
    assert!(stopped > 0.8 * cfg.planner.margin_m, "stopped {stopped:.2} m from the zone");
    assert!(heli.true_state().vel_ned_mps.norm() < 0.3, "stopped");
}

#[test]
fn a_velocity_at_a_circle_slides_around_it_and_never_enters() {
    let (mut heli, mut t, cfg) = hovering();
    let zone = circle(120.0, 0.0, 30.0, false);
    let g = guard(vec![zone.clone()], &cfg);
    let target = TrackTarget::velocity(Vector3::new(10.0, 0.0, 0.0), None);
    let (track, limited) = fly_guarded(&mut heli, &mut t, &g, target, 40);
    assert!(limited, "the guard limited the setpoint");
    let closest = min_clearance(&track, &zone);
    assert!(closest > 0.0, "never inside the zone (closest {closest:.2} m)");
    let end = *track.last().expect("track");
    assert!(end.x > 160.0, "slid around the circle and went on north: {end:?}");
}

#[test]
fn the_rest_of_the_setpoint_is_followed_along_the_boundary_and_vertically() {
    let (mut heli, mut t, cfg) = hovering();
    // A wall of a zone across the north: a square 100 m north, 400 m wide.
    let wall = ZoneNe {
        shape: ShapeNe::Polygon(vec![
            (100.0, -200.0),
            (160.0, -200.0),
            (160.0, 200.0),
            (100.0, 200.0),
        ]),
        inclusion: false,
        alt_band_rel_m: None,
        label: "test wall".into(),
    };
    let g = guard(vec![wall.clone()], &cfg);
    let target = TrackTarget::velocity(Vector3::new(8.0, 4.0, -0.5), None);
    let (track, limited) = fly_guarded(&mut heli, &mut t, &g, target, 35);
    assert!(limited);
    assert!(min_clearance(&track, &wall) > 0.0, "never inside the wall");
    let end = *track.last().expect("track");
    assert!(end.x < 100.0 - 0.8 * cfg.planner.margin_m, "held short of the wall: {end:?}");
    assert!(end.y > 100.0, "slid east along the wall at the asked 4 m/s: {end:?}");
    assert!(-end.z > 30.0, "climbed at the asked 0.5 m/s: {end:?}");
    let v = heli.true_state().vel_ned_mps;
    assert!(v.x.abs() < 0.3 && (v.y - 4.0).abs() < 0.5, "north stopped, east followed: {v:?}");
}

#[test]
fn a_position_beyond_a_zone_is_clipped_to_its_margin() {
    let (mut heli, mut t, cfg) = hovering();
    let zone = circle(80.0, 0.0, 25.0, false);
    let g = guard(vec![zone.clone()], &cfg);
    let target = TrackTarget::hold(Vector3::new(200.0, 0.0, -20.0), 0.0);
    let (track, limited) = fly_guarded(&mut heli, &mut t, &g, target, 45);
    assert!(limited);
    assert!(min_clearance(&track, &zone) > 0.0, "never inside the zone");
    let end = *track.last().expect("track");
    let from_zone = zone.signed_distance_m((end.x, end.y));
    let m = cfg.planner.margin_m;
    assert!((from_zone - m).abs() < 1.0, "held at the margin: {from_zone:.2} m (margin {m} m)");
    assert!(g.refusal(Vector3::new(80.0, 0.0, -20.0)).is_some_and(|r| r.contains("inside")));
    assert!(g.refusal(Vector3::new(80.0, 28.0, -20.0)).is_some_and(|r| r.contains("HEX_MARGIN_M")));
    assert_eq!(g.refusal(Vector3::new(0.0, 0.0, -20.0)), None);
}

#[test]
fn an_inclusion_zone_keeps_the_vehicle_inside() {
    let (mut heli, mut t, cfg) = hovering();
    let area = circle(0.0, 0.0, 60.0, true);
    let g = guard(vec![area.clone()], &cfg);
    let target = TrackTarget::velocity(Vector3::new(0.0, -10.0, 0.0), None);
    let (track, limited) = fly_guarded(&mut heli, &mut t, &g, target, 30);
    assert!(limited);
    let closest = min_clearance(&track, &area);
    assert!(closest > 0.0, "never outside the allowed area (closest {closest:.2} m)");
    let end = *track.last().expect("track");
    assert!(end.y < -40.0, "flew west up to the boundary: {end:?}");
}
