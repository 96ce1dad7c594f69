//! Every setpoint form PX4 documents for Offboard, sent as MAVLink to a whole vehicle in
//! simulated time, reaches its setpoint through guidance, the controllers and the helicopter
//! model: position within 1 m, velocity within 0.3 m/s, yaw within 3° after settling, flown
//! with tilt (at most HCTL_TILT_MAX) and bounded accelerations, never a jump. The model flies
//! without wind and sensor noise (HSIM_DIST_ON 0), so the tolerances measure guidance and
//! control; the last test flies a position setpoint in the default wind and GPS noise.

use super::offboard_support::*;
use hexpilot::geo::LocalFrame;
use mavlink::dialects::common::*;
use nalgebra::Vector3;

/// No wind, gusts or sensor noise.
const CALM: &[(&str, f64)] = &[("HSIM_DIST_ON", 0.0)];

/// Most tilt allowed (HCTL_TILT_MAX 22° and a margin for the loops' overshoot), rad.
const TILT_LIMIT_RAD: f64 = 0.43;
/// Most horizontal acceleration the tilt limit allows: g·tan 22° ≈ 4 m/s² on each axis, so
/// ≈ 5.6 m/s² on a diagonal, ≈ 7.5 m/s² with the thrust of a climb; plus gusts.
const ACCEL_LIMIT_MPS2: f64 = 9.0;

fn assert_flown(name: &str, s: &[Sample]) {
    let tilt = max_tilt(s);
    assert!(tilt < TILT_LIMIT_RAD, "{name}: tilt {:.1}°", tilt.to_degrees());
    let acc = max_accel(s);
    assert!(acc < ACCEL_LIMIT_MPS2, "{name}: acceleration {acc:.2} m/s²");
    let jump = s.windows(2).map(|w| (w[1].pos - w[0].pos).norm()).fold(0.0, f64::max);
    assert!(jump < 0.2, "{name}: moved {jump} m in 10 ms");
}

fn assert_tilted(name: &str, s: &[Sample]) {
    assert!(max_tilt(s) > 2f64.to_radians(), "{name}: never tilted (no manoeuvre?)");
}

#[test]
fn position_and_yaw_reach_the_setpoint() {
    let mut sim = Sim::airborne(CALM);
    let target = |_t: f64| Some(pos_yaw(0.0, 0.0, -20.0, 0.0));
    sim.enter_offboard(target);
    let yaw = 90f32.to_radians();
    let s = sim.stream(40.0, 20.0, |_| Some(pos_yaw(30.0, -20.0, -30.0, yaw)));
    assert_flown("position", &s);
    assert_tilted("position", &s);
    for x in tail(&s, 5.0) {
        let err = (x.pos - Vector3::new(30.0, -20.0, -30.0)).norm();
        assert!(err < 1.0, "position error {err} m at {:.1} s", x.t_s);
        let y = angle_err(x.yaw_rad, f64::from(yaw)).abs();
        assert!(y < 3f64.to_radians(), "yaw error {:.1}°", y.to_degrees());
    }
}

#[test]
fn velocity_with_yaw_and_climb_rate_is_tracked() {
    let mut sim = Sim::airborne(CALM);
    sim.enter_offboard(|_| Some(vel_yaw(0.0, 0.0, 0.0, 0.0)));
    let yaw = -45f32.to_radians();
    let s = sim.stream(15.0, 20.0, |_| Some(vel_yaw(3.0, -2.0, -1.0, yaw)));
    assert_flown("velocity", &s);
    assert_tilted("velocity", &s);
    for x in tail(&s, 4.0) {
        let err = (x.vel - Vector3::new(3.0, -2.0, -1.0)).norm();
        assert!(err < 0.3, "velocity error {err} m/s at {:.1} s: {:?}", x.t_s, x.vel);
        let y = angle_err(x.yaw_rad, f64::from(yaw)).abs();
        assert!(y < 3f64.to_radians(), "yaw error {:.1}°", y.to_degrees());
    }
    // Zero velocity holds the altitude reached (the virtual altitude stops).
    let s = sim.stream(10.0, 20.0, |_| Some(vel_yaw(0.0, 0.0, 0.0, yaw)));
    let alt0 = -tail(&s, 5.0)[0].pos.z;
    for x in tail(&s, 5.0) {
        assert!(x.vel.norm() < 0.3, "still moving {:?}", x.vel);
        assert!((-x.pos.z - alt0).abs() < 0.5, "altitude drifts");
    }
}

#[test]
#[expect(deprecated, reason = "MAVSDK's velocity-body form uses BODY_NED")]
fn body_velocity_with_yaw_rate_turns_and_flies_forward() {
    let mut sim = Sim::airborne(CALM);
    let body = |f: f32, rate: f32| {
        local(MavFrame::MAV_FRAME_BODY_NED, 0x05C7, [0.0; 3], [f, 0.0, 0.0], [0.0; 3], 0.0, rate)
    };
    sim.enter_offboard(move |_| Some(body(0.0, 0.0)));
    let s = sim.stream(20.0, 20.0, move |_| Some(body(2.0, 0.2)));
    assert_flown("body velocity", &s);
    for x in tail(&s, 5.0) {
        assert!((x.yaw_rate_radps - 0.2).abs() < 0.05, "yaw rate {}", x.yaw_rate_radps);
        let speed = x.vel.xy().norm();
        assert!((speed - 2.0).abs() < 0.3, "speed {speed} m/s");
        // Forward: the velocity points where the nose pointed (a curve, so within a lag).
        let course = x.vel.y.atan2(x.vel.x);
        assert!(angle_err(course, x.yaw_rad).abs() < 0.35, "course off the heading");
    }
}

#[test]
fn acceleration_alone_accelerates_the_vehicle() {
    let mut sim = Sim::airborne(CALM);
    let acc = |a: f32| {
        local(MavFrame::MAV_FRAME_LOCAL_NED, 0x0C3F, [0.0; 3], [0.0; 3], [a, 0.0, 0.0], 0.0, 0.0)
    };
    sim.enter_offboard(move |_| Some(acc(0.0)));
    let s = sim.stream(6.0, 20.0, move |_| Some(acc(1.0)));
    assert_flown("acceleration", &s);
    let (a, b) = (&s[200], &s[550]);
    let mean = (b.vel.x - a.vel.x) / (b.t_s - a.t_s);
    assert!((mean - 1.0).abs() < 0.3, "mean north acceleration {mean} m/s²");
    assert!(s.iter().all(|x| x.vel.y.abs() < 0.5), "east stays still");
}

#[test]
fn position_with_velocity_and_acceleration_feed_forward_tracks_a_moving_target() {
    let mut sim = Sim::airborne(CALM);
    // A target moving east at 4 m/s, its velocity (and zero acceleration) as feed-forward.
    let moving = |t: f64, mask: u16| {
        let e = (4.0 * t) as f32;
        local(
            MavFrame::MAV_FRAME_LOCAL_NED,
            mask,
            [0.0, e, -20.0],
            [0.0, 4.0, 0.0],
            [0.0; 3],
            0.0,
            0.0,
        )
    };
    sim.enter_offboard(|_| Some(pos_yaw(0.0, 0.0, -20.0, 0.0)));
    for (name, mask) in [("pos+vel", 0x0DC0u16), ("pos+vel+acc", 0x0C00u16)] {
        let start = sim.w.vehicle().true_pos_ned_m().y as f32 / 4.0;
        let t0 = f64::from(start);
        let s = sim.stream(20.0, 20.0, move |t| Some(moving(t + t0, mask)));
        assert_flown(name, &s);
        for x in tail(&s, 5.0) {
            let want_e = 4.0 * (x.t_s + t0);
            let err = (x.pos - Vector3::new(0.0, want_e, -20.0)).norm();
            assert!(err < 1.0, "{name}: {err} m behind the moving target");
            assert!((x.vel.y - 4.0).abs() < 0.3, "{name}: speed {}", x.vel.y);
        }
    }
}

#[test]
fn position_with_yaw_rate_holds_and_turns() {
    let mut sim = Sim::airborne(CALM);
    let spin = |rate: f32| {
        local(
            MavFrame::MAV_FRAME_LOCAL_NED,
            0x05F8,
            [5.0, 5.0, -20.0],
            [0.0; 3],
            [0.0; 3],
            0.0,
            rate,
        )
    };
    sim.enter_offboard(move |_| Some(spin(0.0)));
    let s = sim.stream(25.0, 20.0, move |_| Some(spin(0.3)));
    assert_flown("position+yaw rate", &s);
    for x in tail(&s, 5.0) {
        assert!((x.pos - Vector3::new(5.0, 5.0, -20.0)).norm() < 1.0, "drifts to {:?}", x.pos);
        assert!((x.yaw_rate_radps - 0.3).abs() < 0.05, "yaw rate {}", x.yaw_rate_radps);
    }
}

#[test]
#[expect(deprecated, reason = "BODY_OFFSET_NED is still sent by companions")]
fn offset_frames_are_resolved_from_where_the_vehicle_is() {
    let mut sim = Sim::airborne(CALM);
    sim.enter_offboard(|_| Some(pos_yaw(0.0, 0.0, -20.0, 90f32.to_radians())));
    sim.stream(15.0, 20.0, |_| Some(pos_yaw(0.0, 0.0, -20.0, 90f32.to_radians())));
    let here = sim.w.vehicle().pos_ned_m();
    // BODY_OFFSET_NED 10 m forward facing east: 10 m east of here (sent once, then held).
    let m = local(
        MavFrame::MAV_FRAME_BODY_OFFSET_NED,
        0x0DF8,
        [10.0, 0.0, 0.0],
        [0.0; 3],
        [0.0; 3],
        0.0,
        0.0,
    );
    sim.send(m);
    let s = sim.stream(20.0, 0.0, |_| None);
    let end = s.last().map(|x| x.pos).unwrap_or_default();
    let want = here + Vector3::new(0.0, 10.0, 0.0);
    // Sent once: the loss failsafe holds after 1 s; check the target it resolved instead.
    let target = sim.w.vehicle().offboard().target();
    let got = match target {
        Some(hexpilot::vehicle::offboard::OffboardTarget::Track(t)) => t.pos_ned_m,
        _ => None,
    };
    let got = got.expect("a position target");
    assert!((got - want).norm() < 0.5, "resolved {got:?}, wanted {want:?}");
    assert!((end - here).norm() < 3.0, "after the loss it held near where it was");
    // LOCAL_OFFSET_NED, streamed: each setpoint an offset from where the vehicle is then, so
    // a stream of 1 m north offsets keeps it moving north.
    assert_eq!(sim.offboard_mode_after_stream(), Some(MavResult::MAV_RESULT_ACCEPTED));
    let north = local(
        MavFrame::MAV_FRAME_LOCAL_OFFSET_NED,
        0x0DF8,
        [2.0, 0.0, 0.0],
        [0.0; 3],
        [0.0; 3],
        0.0,
        0.0,
    );
    let s = sim.stream(10.0, 20.0, move |_| Some(north.clone()));
    assert_flown("offset stream", &s);
    let moved = s.last().map(|x| x.pos.x).unwrap_or(0.0) - s[0].pos.x;
    assert!(moved > 5.0, "moved {moved} m north");
}

impl Sim {
    /// Streams a hold-here setpoint for a second and switches to Offboard.
    fn offboard_mode_after_stream(&mut self) -> Option<MavResult> {
        let p = self.w.vehicle().true_pos_ned_m();
        let (n, e, d) = (p.x as f32, p.y as f32, p.z as f32);
        self.stream(1.0, 20.0, move |_| Some(pos_yaw(n, e, d, 0.0)));
        self.offboard_mode()
    }
}

#[test]
fn a_global_relative_goto_reaches_the_point() {
    let mut sim = Sim::airborne(CALM);
    sim.enter_offboard(|_| Some(pos_yaw(0.0, 0.0, -20.0, 0.0)));
    let g = LocalFrame::new(HOME).to_geo(Vector3::new(-40.0, 25.0, 0.0));
    let goto = move |_t: f64| {
        #[expect(deprecated, reason = "MAVSDK and pymavlink send the *_INT frame number")]
        let frame = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT;
        Some(MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
            time_boot_ms: 0,
            lat_int: (g.lat_deg * 1e7).round() as i32,
            lon_int: (g.lon_deg * 1e7).round() as i32,
            alt: 25.0,
            vx: 0.0,
            vy: 0.0,
            vz: 0.0,
            afx: 0.0,
            afy: 0.0,
            afz: 0.0,
            yaw: 0.0,
            yaw_rate: 0.0,
            type_mask: PositionTargetTypemask::from_bits_truncate(0x0DF8),
            target_system: 1,
            target_component: 1,
            coordinate_frame: frame,
        }))
    };
    let s = sim.stream(35.0, 10.0, goto);
    assert_flown("global goto", &s);
    for x in tail(&s, 5.0) {
        let err = (x.pos - Vector3::new(-40.0, 25.0, -25.0)).norm();
        assert!(err < 1.0, "{err} m from the global target");
    }
}

#[test]
fn set_attitude_target_tilts_and_thrust_climbs() {
    let mut sim = Sim::airborne(CALM);
    let att = |q: [f32; 4], thrust: f32, mask: u8| {
        MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
            time_boot_ms: 0,
            q,
            body_roll_rate: 0.0,
            body_pitch_rate: 0.0,
            body_yaw_rate: 0.0,
            thrust,
            target_system: 1,
            target_component: 1,
            type_mask: AttitudeTargetTypemask::from_bits_truncate(mask),
            thrust_body: [0.0; 3],
        })
    };
    sim.enter_offboard(move |_| Some(att([1.0, 0.0, 0.0, 0.0], 0.5, 0x07)));
    let roll = 8f64.to_radians();
    let q = nalgebra::UnitQuaternion::from_euler_angles(roll, 0.0, 0.0);
    let qa = [q.w as f32, q.i as f32, q.j as f32, q.k as f32];
    let thrust = (0.5 / roll.cos()) as f32;
    let s = sim.stream(4.0, 50.0, move |_| Some(att(qa, thrust, 0x07)));
    assert_flown("attitude", &s);
    let last = s.last().copied().expect("samples");
    let r = sim.w.vehicle().helicopter().true_state().euler_rad().0;
    assert!((r - roll).abs() < 1f64.to_radians(), "roll {:.1}°", r.to_degrees());
    assert!(last.vel.y > 1.0, "rolled right, it accelerates east: {:?}", last.vel);
    assert!(last.vel.z.abs() < 0.5, "tilt-compensated thrust keeps the altitude");
    // Level at 0.6 thrust climbs; a 0.3 rad/s yaw rate alone (thrust ignored) turns.
    let s = sim.stream(3.0, 50.0, move |_| Some(att([1.0, 0.0, 0.0, 0.0], 0.6, 0x07)));
    assert!(s.last().map_or(0.0, |x| -x.vel.z) > 1.0, "thrust 0.6 climbs");
    let rate = MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
        time_boot_ms: 0,
        q: [1.0, 0.0, 0.0, 0.0],
        body_roll_rate: 0.0,
        body_pitch_rate: 0.0,
        body_yaw_rate: 0.3,
        thrust: 0.5,
        target_system: 1,
        target_component: 1,
        type_mask: AttitudeTargetTypemask::from_bits_truncate(0x80),
        thrust_body: [0.0; 3],
    });
    let s = sim.stream(6.0, 50.0, move |_| Some(rate.clone()));
    for x in tail(&s, 2.0) {
        assert!((x.yaw_rate_radps - 0.3).abs() < 0.05, "yaw rate {}", x.yaw_rate_radps);
    }
}

#[test]
fn a_position_setpoint_holds_in_the_default_wind_and_gps_noise() {
    let mut sim = Sim::airborne(&[]);
    sim.enter_offboard(|_| Some(pos_yaw(0.0, 0.0, -20.0, 0.0)));
    let s = sim.stream(40.0, 20.0, |_| Some(pos_yaw(20.0, 20.0, -25.0, 0.0)));
    assert_flown("windy position", &s);
    for x in tail(&s, 10.0) {
        let err = (x.pos - Vector3::new(20.0, 20.0, -25.0)).norm();
        assert!(err < 2.5, "{err} m off in the wind");
    }
}
