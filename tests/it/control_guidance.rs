//! Guidance in closed loop (Helicopter, no disturbances): take-off, multi-leg path following on
//! both airframes with every waypoint passed within its acceptance radius, and landing.

use hexpilot::control::Gains;
use hexpilot::dynamics::{Airframe, PhysicsConfig};
use hexpilot::guidance::{Directive, ProfileSpec, RefPath, RefPoint, trapezoid_path};
use hexpilot::time::{SimDuration, SimTime};
use hexpilot::vehicle::helicopter::{Helicopter, StepError};
use nalgebra::Vector3;

/// Flies `directive` for `duration` from the test's clock `t`, moving it on.
fn fly_for(
    heli: &mut Helicopter,
    directive: &Directive,
    t: &mut SimTime,
    duration: SimDuration,
) -> Result<(), StepError> {
    let to = *t + duration;
    let r = heli.advance(directive, *t, to);
    *t = to;
    r
}

/// A hand-built 5-leg path at 30–35 m with corners of 90°, 45° and 135° (and a vertical
/// take-off leg), a point every 20 m as the planner makes them, slow at corners.
fn multi_leg_path(cruise_mps: f64) -> RefPath {
    let corners = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(0.0, 0.0, -30.0),
        Vector3::new(200.0, 0.0, -30.0),
        Vector3::new(200.0, 150.0, -35.0),
        Vector3::new(300.0, 250.0, -35.0),
        Vector3::new(150.0, 300.0, -30.0),
        Vector3::new(0.0, 0.0, -30.0),
    ];
    let speeds = [0.0, 0.0, 3.0, 4.0, 3.0, 3.0, 0.0];
    let spec = ProfileSpec {
        cruise_mps,
        vertical_mps: 2.0,
        accel_mps2: 1.0,
        spacing_m: 20.0,
        acceptance_m: 3.0,
    };
    trapezoid_path(&corners, &speeds, &spec).expect("valid path")
}

fn fly(af: Airframe, path: &RefPath) -> (Helicopter, SimTime, Vec<Vector3<f64>>) {
    let mut sim = Helicopter::new(af, Gains::default(), PhysicsConfig::calm(), 3, Vector3::zeros());
    let mut t = SimTime::ZERO;
    let cmd = Directive::FollowPath { path, start: SimTime::ZERO };
    let mut track = Vec::new();
    for _ in 0..6000 {
        fly_for(&mut sim, &cmd, &mut t, SimDuration::from_millis(100)).expect("step");
        track.push(sim.true_state().pos_ned_m);
        if sim.progress().path.finished {
            break;
        }
    }
    (sim, t, track)
}

#[test]
fn both_airframes_take_off_and_fly_a_multi_leg_path_through_every_waypoint() {
    let path = multi_leg_path(12.0);
    for (name, af) in [("skeldar", Airframe::default()), ("small", Airframe::small_5kg())] {
        let (sim, t, track) = fly(af, &path);
        let st = sim.progress().path;
        assert!(st.finished, "{name}: not finished, at point {}", st.target_index);
        for (i, p) in path.points().iter().enumerate() {
            let closest = track.iter().map(|q| (q - p.pos_ned_m).norm()).fold(f64::MAX, f64::min);
            assert!(closest <= p.acceptance_m, "{name}: point {i} missed by {closest} m");
        }
        let secs = t.as_secs_f64();
        assert!(
            secs < 2.0 * path.duration_s() + 30.0,
            "{name}: took {secs} s, plan {}",
            path.duration_s()
        );
    }
}

#[test]
fn cross_track_error_stays_small_on_straight_legs() {
    let path = multi_leg_path(12.0);
    let mut sim = Helicopter::new(
        Airframe::default(),
        Gains::default(),
        PhysicsConfig::calm(),
        3,
        Vector3::zeros(),
    );
    let mut t = SimTime::ZERO;
    let cmd = Directive::FollowPath { path: &path, start: SimTime::ZERO };
    let mut worst: f64 = 0.0;
    for _ in 0..60_000 {
        fly_for(&mut sim, &cmd, &mut t, SimDuration::from_millis(10)).expect("step");
        let p = sim.progress().path;
        if p.finished {
            break;
        }
        worst = worst.max(p.cross_track_m);
    }
    assert!(worst < 6.0, "cross-track reached {worst} m");
}

#[test]
fn climb_then_land_touches_down_gently_and_stays() {
    let af = Airframe::default();
    let mut sim = Helicopter::new(
        af,
        Gains::default(),
        PhysicsConfig::calm(),
        1,
        Vector3::new(5.0, 5.0, 0.0),
    );
    let mut t = SimTime::ZERO;
    assert!(sim.on_ground());
    fly_for(&mut sim, &Directive::Idle, &mut t, SimDuration::from_secs(10)).expect("idle");
    assert!(sim.on_ground() && sim.rotor_speed_frac() > 0.99);
    let top = Vector3::new(5.0, 5.0, -20.0);
    fly_for(&mut sim, &Directive::ClimbTo { pos_ned_m: top }, &mut t, SimDuration::from_secs(25))
        .expect("climb");
    assert!((sim.true_state().pos_ned_m - top).norm() < 0.3, "{:?}", sim.true_state().pos_ned_m);
    let land = Directive::Land { north_m: 5.0, east_m: 5.0 };
    let mut touchdown_speed = None;
    for _ in 0..8000 {
        let vz = sim.true_state().vel_ned_mps.z;
        fly_for(&mut sim, &land, &mut t, SimDuration::from_millis(10)).expect("land");
        assert!(vz <= Gains::default().guidance.land_mps * 1.3, "descending at {vz} m/s");
        if sim.progress().touched_down && touchdown_speed.is_none() {
            touchdown_speed = Some(vz);
        }
    }
    let v = touchdown_speed.expect("touched down");
    assert!(v < 0.8, "touched down at {v} m/s");
    assert!(sim.on_ground());
    assert_eq!(sim.true_state().pos_ned_m.z, 0.0);
    assert!((sim.true_state().pos_ned_m.xy() - top.xy()).norm() < 0.5);
    fly_for(&mut sim, &Directive::MotorsOff, &mut t, SimDuration::from_secs(20)).expect("off");
    assert!(sim.rotor_speed_frac() < 0.01 && sim.on_ground());
}

#[test]
fn caller_step_size_does_not_change_the_flight() {
    let mk = || {
        Helicopter::new(
            Airframe::default(),
            Gains::default(),
            PhysicsConfig::calm(),
            1,
            Vector3::new(0.0, 0.0, -10.0),
        )
    };
    let cmd = Directive::HoldPosition { pos_ned_m: Vector3::new(20.0, 0.0, -15.0), yaw_rad: 1.0 };
    let (mut a, mut ta) = (mk(), SimTime::ZERO);
    let (mut b, mut tb) = (mk(), SimTime::ZERO);
    fly_for(&mut a, &cmd, &mut ta, SimDuration::from_secs(10)).expect("a");
    for _ in 0..10_000 {
        fly_for(&mut b, &cmd, &mut tb, SimDuration::from_micros(1000)).expect("b");
    }
    assert_eq!(ta, tb);
    assert_eq!(a.true_state().pos_ned_m.x.to_bits(), b.true_state().pos_ned_m.x.to_bits());
}

#[test]
fn a_non_finite_path_is_rejected_readably() {
    let bad = RefPoint {
        pos_ned_m: Vector3::new(f64::NAN, 0.0, 0.0),
        speed_mps: 1.0,
        t_s: 0.0,
        acceptance_m: 1.0,
    };
    let err = RefPath::new(vec![bad]).expect_err("NaN must be rejected");
    assert!(err.to_string().contains("point 0"), "{err}");
    assert!(RefPath::new(vec![]).is_err());
}

#[test]
fn climb_from_motors_off_spools_up_then_lifts_off() {
    let mut sim = Helicopter::new(
        Airframe::small_5kg(),
        Gains::default(),
        PhysicsConfig::calm(),
        1,
        Vector3::zeros(),
    );
    let mut t = SimTime::ZERO;
    fly_for(&mut sim, &Directive::MotorsOff, &mut t, SimDuration::from_secs(1)).expect("off");
    assert!(sim.rotor_speed_frac() == 0.0 && sim.on_ground());
    let top = Vector3::new(0.0, 0.0, -10.0);
    fly_for(
        &mut sim,
        &Directive::ClimbTo { pos_ned_m: top },
        &mut t,
        SimDuration::from_millis(500),
    )
    .expect("spool");
    assert!(sim.on_ground(), "must not lift before the rotor is up to speed");
    fly_for(&mut sim, &Directive::ClimbTo { pos_ned_m: top }, &mut t, SimDuration::from_secs(20))
        .expect("climb");
    assert!((sim.true_state().pos_ned_m - top).norm() < 0.3, "{:?}", sim.true_state().pos_ned_m);
}

#[test]
fn a_non_finite_state_is_an_error_not_a_panic() {
    let start = Vector3::new(f64::NAN, 0.0, -10.0);
    let mut sim =
        Helicopter::new(Airframe::default(), Gains::default(), PhysicsConfig::calm(), 1, start);
    let mut t = SimTime::ZERO;
    let cmd = Directive::HoldPosition { pos_ned_m: Vector3::new(0.0, 0.0, -10.0), yaw_rad: 0.0 };
    let err = fly_for(&mut sim, &cmd, &mut t, SimDuration::from_millis(10)).expect_err("NaN state");
    assert!(err.to_string().contains("not finite"), "{err}");
}

#[test]
fn geo_points_convert_through_the_home_frame() {
    use hexpilot::geo::{GeoPoint, LocalFrame};
    let frame = LocalFrame::new(GeoPoint { lat_deg: 58.4, lon_deg: 15.6, alt_amsl_m: 100.0 });
    let ned = Vector3::new(120.0, -40.0, -25.0);
    let p = RefPoint::from_geo(&frame, frame.to_geo(ned), 5.0, 12.0, 3.0);
    assert!((p.pos_ned_m - ned).norm() < 1e-6);
    assert_eq!((p.speed_mps, p.t_s, p.acceptance_m), (5.0, 12.0, 3.0));
}
