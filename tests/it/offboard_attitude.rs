//! The attitude path (`Directive::Attitude`): the stabilisers take roll and pitch from the
//! target, the heading from its quaternion or yaw rate, the collective from its thrust (0.5
//! hovers). Flown through the closed-loop helicopter and the model, in simulated time.

use hexpilot::control::Gains;
use hexpilot::dynamics::{Airframe, PhysicsConfig};
use hexpilot::guidance::{AttitudeTarget, Directive};
use hexpilot::time::{SimDuration, SimTime};
use hexpilot::vehicle::helicopter::Helicopter;
use nalgebra::{UnitQuaternion, Vector3};

fn airframes() -> [(&'static str, Airframe); 2] {
    [("skeldar", Airframe::default()), ("small", Airframe::small_5kg())]
}

/// A helicopter hovering at 50 m without disturbances.
fn hovering(af: Airframe) -> Helicopter {
    let cfg = PhysicsConfig { disturbances_on: false, ..PhysicsConfig::default() };
    Helicopter::new(af, Gains::default(), cfg, 1, Vector3::new(0.0, 0.0, -50.0))
}

/// Flies `target` for `secs`, calling `each` after every 10 ms with the time since the start.
fn fly(
    heli: &mut Helicopter,
    target: AttitudeTarget,
    secs: f64,
    mut each: impl FnMut(f64, &Helicopter),
) {
    let d = Directive::Attitude(target);
    let mut t = SimTime::ZERO;
    let end = SimTime::ZERO + SimDuration::from_secs_f64(secs);
    while t < end {
        let next = t + SimDuration::from_millis(10);
        heli.advance(&d, t, next).expect("finite step");
        t = next;
        each(t.as_secs_f64(), heli);
    }
}

#[test]
fn level_attitude_at_hover_thrust_hovers() {
    for (name, af) in airframes() {
        let mut h = hovering(af);
        let target = AttitudeTarget::attitude(UnitQuaternion::identity(), 0.5);
        fly(&mut h, target, 30.0, |t, h| {
            let s = h.true_state();
            if t > 5.0 {
                assert!(s.vel_ned_mps.z.abs() < 0.3, "{name}: vz {} at {t:.1} s", s.vel_ned_mps.z);
            }
            let (roll, pitch, _) = s.euler_rad();
            assert!(roll.abs() < 0.02 && pitch.abs() < 0.02, "{name}: tilt {roll} {pitch}");
        });
        let alt = -h.true_state().pos_ned_m.z;
        assert!((alt - 50.0).abs() < 5.0, "{name}: altitude {alt} after 30 s at hover thrust");
    }
}

#[test]
fn thrust_above_hover_climbs_and_below_descends() {
    for (name, af) in airframes() {
        for (thrust, sign) in [(0.6, 1.0), (0.4, -1.0)] {
            let mut h = hovering(af);
            let target = AttitudeTarget::attitude(UnitQuaternion::identity(), thrust);
            fly(&mut h, target, 3.0, |_, _| {});
            let climb = -h.true_state().vel_ned_mps.z;
            // A fixed thrust settles at a climb rate (the inflow changes as on a real rotor).
            assert!(climb * sign > 0.3, "{name}: thrust {thrust} gives climb {climb} m/s");
        }
    }
}

#[test]
fn a_quaternion_is_reached_by_tilting_and_the_vehicle_accelerates_that_way() {
    for (name, af) in airframes() {
        let mut h = hovering(af);
        let roll = 10f64.to_radians();
        let yaw = 90f64.to_radians();
        let q = UnitQuaternion::from_euler_angles(roll, 0.0, yaw);
        let thrust = 0.5 / roll.cos();
        let mut max_rate = 0.0f64;
        fly(&mut h, AttitudeTarget::attitude(q, thrust), 12.0, |_, h| {
            max_rate = max_rate.max(h.true_state().rate_frd_radps.x.abs());
        });
        let s = h.true_state();
        let (r, p, y) = s.euler_rad();
        assert!((r - roll).abs() < 1f64.to_radians(), "{name}: roll {}", r.to_degrees());
        assert!(p.abs() < 1f64.to_radians(), "{name}: pitch {}", p.to_degrees());
        assert!((y - yaw).abs() < 3f64.to_radians(), "{name}: yaw {}", y.to_degrees());
        // Facing east, rolled right: the thrust pushes south.
        assert!(s.vel_ned_mps.x < -3.0, "{name}: velocity {:?}", s.vel_ned_mps);
        assert!(max_rate > 0.05 && max_rate < 3.0, "{name}: it rotated ({max_rate} rad/s)");
    }
}

#[test]
fn a_tilt_beyond_the_limit_is_clamped_to_hctl_tilt_max() {
    let mut h = hovering(Airframe::default());
    let q = UnitQuaternion::from_euler_angles(0.0, -60f64.to_radians(), 0.0);
    fly(&mut h, AttitudeTarget::attitude(q, 0.55), 5.0, |_, _| {});
    let (_, pitch, _) = h.true_state().euler_rad();
    let lim = Gains::default().tilt_max_rad;
    assert!((pitch + lim).abs() < 1f64.to_radians(), "pitch {} limit {}", pitch, lim);
}

#[test]
fn body_rates_turn_the_attitude_and_the_heading() {
    for (name, af) in airframes() {
        let mut h = hovering(af);
        let target = AttitudeTarget::rates(Vector3::new(0.0, 0.0, 0.3), 0.5);
        let mut rates = Vec::new();
        fly(&mut h, target, 10.0, |t, h| {
            if t > 4.0 {
                rates.push(h.true_state().rate_frd_radps.z);
            }
        });
        let mean = rates.iter().sum::<f64>() / rates.len() as f64;
        assert!((mean - 0.3).abs() < 0.03, "{name}: mean yaw rate {mean}");
        // A roll rate turns the roll reference until the tilt limit, then holds it there.
        let mut h = hovering(af);
        let target = AttitudeTarget::rates(Vector3::new(0.2, 0.0, 0.0), 0.5);
        fly(&mut h, target, 1.0, |_, _| {});
        let (roll_1s, _, _) = h.true_state().euler_rad();
        assert!((roll_1s - 0.2).abs() < 0.05, "{name}: roll after 1 s at 0.2 rad/s: {roll_1s}");
        fly(&mut h, target, 5.0, |_, _| {});
        let (roll, _, _) = h.true_state().euler_rad();
        let lim = Gains::default().tilt_max_rad;
        assert!((roll - lim).abs() < 1f64.to_radians(), "{name}: roll {roll} limit {lim}");
    }
}
