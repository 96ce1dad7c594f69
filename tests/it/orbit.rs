//! DO_ORBIT in simulated time: the vehicle flies the circle at the commanded radius (error
//! under 2 m at steady state) and speed in the commanded direction; over MAVLink the command is
//! ACKed, HEARTBEAT shows POSCTL.ORBIT and ORBIT_EXECUTION_STATUS is streamed; bad radii and
//! speeds are refused.

use super::manual::Sim;
use super::support::centred_sticks;
use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::mission::store::MissionStore;
use hexpilot::params::ParamStore;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::Decoded;
use hexpilot::protocol::command::command_long;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::SimDuration;
use hexpilot::vehicle::orbit::OrbitRequest;
use hexpilot::vehicle::{FlightMode, Vehicle};
use hexpilot::world::outbound::{LinkId, Outbound, Payload};
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::*;
use nalgebra::Vector2;

const HOME: GeoPoint = GeoPoint { lat_deg: 47.397742, lon_deg: 8.545594, alt_amsl_m: 488.0 };
const GCS: MavId = MavId { system_id: 245, component_id: 190 };
const ME: MavId = MavId { system_id: 1, component_id: 1 };

fn flying() -> Sim {
    let mut sim = Sim::new(|c| {
        c.physics.wind_speed_mps = 3.0;
        c.physics.glitch_per_h = 0.0;
    });
    sim.v.takeoff(None, &sim.missions, sim.t).expect("takeoff");
    sim.v.arm(false, &sim.missions, sim.t).expect("arm");
    sim.run(20.0, None);
    assert_eq!(sim.v.mode(), FlightMode::Hold);
    sim
}

fn radius_and_angle(v: &Vehicle, centre: Vector2<f64>) -> (f64, f64) {
    let d = v.true_pos_ned_m().xy() - centre;
    (d.norm(), d.y.atan2(d.x))
}

#[test]
fn orbit_radius_error_under_2m_at_steady_state_in_the_commanded_direction() {
    for (radius, speed) in [(20.0, 4.0), (-15.0, 3.0)] {
        let mut sim = flying();
        let here = sim.v.true_pos_ned_m();
        let req =
            OrbitRequest { radius_m: Some(radius), speed_mps: Some(speed), ..Default::default() };
        sim.v.orbit(&req).expect("orbit");
        assert_eq!(sim.v.mode(), FlightMode::Orbit);
        let centre = here.xy();
        sim.run(40.0, None);
        let mut worst = 0.0f64;
        let mut turned = 0.0f64;
        let mut mean_r = 0.0f64;
        let (_, mut last) = radius_and_angle(&sim.v, centre);
        for _ in 0..600 {
            sim.run(0.1, None);
            let (r, a) = radius_and_angle(&sim.v, centre);
            worst = worst.max((r - radius.abs()).abs());
            mean_r += r;
            let mut da = a - last;
            da = (da + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            turned += da;
            last = a;
        }
        assert!(worst < 2.0, "radius {radius}: error up to {worst:.2} m");
        let mean_r = mean_r / 600.0;
        assert!((mean_r - radius.abs()).abs() < 0.5, "radius {radius}: mean {mean_r:.2} m");
        // 60 s at `speed` around 2πr: the angle turned, clockwise positive (N → E).
        let want = speed * 60.0 / radius.abs() * radius.signum();
        assert!(
            (turned - want).abs() < 0.25 * want.abs(),
            "turned {turned:.2} rad, want {want:.2}"
        );
        assert!((-sim.v.true_pos_ned_m().z - -here.z).abs() < 1.5, "keeps the altitude");
    }
}

#[test]
fn orbit_refuses_bad_radius_and_speed_and_on_the_ground() {
    let mut ground = Sim::new(|_| {});
    let req = OrbitRequest { radius_m: Some(10.0), ..Default::default() };
    assert!(ground.v.orbit(&req).is_err(), "not flying");
    ground.run(0.1, None);
    let mut sim = flying();
    for (r, v) in [(0.5, 1.0), (5000.0, 1.0), (10.0, 12.0), (4.0, 3.5)] {
        let req = OrbitRequest { radius_m: Some(r), speed_mps: Some(v), ..Default::default() };
        let err = sim.v.orbit(&req).expect_err("refused");
        assert!(err.0.starts_with("Orbit refused"), "{err}");
        assert_eq!(sim.v.mode(), FlightMode::Hold, "a refusal changes nothing");
    }
    let bad_yaw = OrbitRequest { radius_m: Some(10.0), yaw: Some(7), ..Default::default() };
    assert!(sim.v.orbit(&bad_yaw).expect_err("yaw 7").0.contains("yaw behaviour 7"));
    let unchanged = OrbitRequest { radius_m: Some(10.0), yaw: Some(5), ..Default::default() };
    sim.v.orbit(&unchanged).expect("UNCHANGED is as NaN");
    assert_eq!(sim.v.mode(), FlightMode::Orbit);
    sim.v.set_mode(FlightMode::Hold, &sim.missions, sim.t).expect("Hold");
    let err = sim.v.set_mode(FlightMode::Orbit, &sim.missions, sim.t).expect_err("DO_ORBIT");
    assert!(err.0.contains("DO_ORBIT"), "{err}");
}

fn send(w: &mut World, msg: MavMessage) -> Vec<Outbound> {
    let mut out = Vec::new();
    let now = w.now();
    w.handle(LinkId(0), Decoded::Message { from: GCS, msg: Box::new(msg) }, now, &mut out);
    out
}

fn msgs(out: &[Outbound]) -> Vec<MavMessage> {
    out.iter()
        .filter_map(|o| match &o.payload {
            Payload::Msg(m) => Some(m.clone()),
            _ => None,
        })
        .collect()
}

fn run(w: &mut World, secs: f64) -> Vec<MavMessage> {
    let mut out = Vec::new();
    let end = w.now() + SimDuration::from_secs_f64(secs);
    w.advance(end, &mut out);
    msgs(&out)
}

fn ack(out: &[Outbound]) -> Option<MavResult> {
    msgs(out).into_iter().find_map(|m| match m {
        MavMessage::COMMAND_ACK(a) => Some(a.result),
        _ => None,
    })
}

#[test]
fn do_orbit_over_mavlink_shows_orbit_mode_and_streams_orbit_status() {
    let mut w = World::new(WorldConfig {
        own: ME,
        home: HOME,
        links: vec![LinkProfile::Normal],
        params: ParamStore::from_embedded().expect("params"),
        missions: MissionStore::new(),
    });
    let nan = f32::NAN;
    send(&mut w, command_long(MavCmd::MAV_CMD_NAV_TAKEOFF, ME, [nan; 7]));
    let arm = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    send(&mut w, command_long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ME, arm));
    run(&mut w, 25.0);
    let centre = LocalFrame::new(HOME).to_geo(nalgebra::Vector3::new(30.0, 0.0, 0.0));
    let p = [-12.0, 3.0, 0.0, nan, centre.lat_deg as f32, centre.lon_deg as f32, 500.0];
    let out = send(&mut w, command_long(MavCmd::MAV_CMD_DO_ORBIT, ME, p));
    assert_eq!(ack(&out), Some(MavResult::MAV_RESULT_ACCEPTED));
    let later = run(&mut w, 60.0);
    let hb = later.iter().rev().find_map(|m| match m {
        MavMessage::HEARTBEAT(h) => Some(h.clone()),
        _ => None,
    });
    let hb = hb.expect("heartbeat");
    assert_eq!(hb.custom_mode, (3 << 16) | (1 << 24), "POSCTL.ORBIT");
    assert!(hb.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED));
    assert!(!hb.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED));
    let status: Vec<_> = later
        .iter()
        .filter_map(|m| match m {
            MavMessage::ORBIT_EXECUTION_STATUS(s) => Some(s.clone()),
            _ => None,
        })
        .collect();
    assert!(status.len() >= 200, "ORBIT_EXECUTION_STATUS at 5 Hz: {}", status.len());
    let s = &status[status.len() - 1];
    assert_eq!(s.radius, -12.0, "counter-clockwise: negative radius");
    assert!((f64::from(s.z) - 500.0).abs() < 1e-3);
    assert!((f64::from(s.x) * 1e-7 - centre.lat_deg).abs() < 1e-5);
    let d = w.vehicle().true_pos_ned_m() - nalgebra::Vector3::new(30.0, 0.0, -12.0);
    assert!((d.xy().norm() - 12.0).abs() < 2.0 && d.z.abs() < 1.5, "on the circle: {d:?}");
    // Too fast for the radius: DENIED with the reason, the orbit goes on.
    let out = send(
        &mut w,
        command_long(MavCmd::MAV_CMD_DO_ORBIT, ME, [nan, 9.0, nan, nan, nan, nan, nan]),
    );
    assert_eq!(ack(&out), Some(MavResult::MAV_RESULT_DENIED));
    assert_eq!(w.vehicle().mode(), FlightMode::Orbit);
}

#[test]
fn manual_control_for_another_system_is_ignored() {
    let mut w = World::new(WorldConfig {
        own: ME,
        home: HOME,
        links: vec![LinkProfile::Normal],
        params: ParamStore::from_embedded().expect("params"),
        missions: MissionStore::new(),
    });
    send(&mut w, centred_sticks(7));
    assert!(!w.vehicle().manual_input_present(w.now()), "for system 7");
    send(&mut w, centred_sticks(1));
    assert!(w.vehicle().manual_input_present(w.now()), "for us");
    let mode = [1.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let out = send(&mut w, command_long(MavCmd::MAV_CMD_DO_SET_MODE, ME, mode));
    assert_eq!(ack(&out), Some(MavResult::MAV_RESULT_ACCEPTED));
    let hb = run(&mut w, 1.5).into_iter().find_map(|m| match m {
        MavMessage::HEARTBEAT(h) => Some(h),
        _ => None,
    });
    let hb = hb.expect("heartbeat");
    assert_eq!(hb.custom_mode, 3 << 16);
    assert!(hb.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED));
}

#[test]
fn available_modes_list_every_mode_and_current_mode_follows_the_mode() {
    let mut w = World::new(WorldConfig {
        own: ME,
        home: HOME,
        links: vec![LinkProfile::Normal],
        params: ParamStore::from_embedded().expect("params"),
        missions: MissionStore::new(),
    });
    let req = |index: f32| [435.0, index, 0.0, 0.0, 0.0, 0.0, 0.0];
    let out = send(&mut w, command_long(MavCmd::MAV_CMD_REQUEST_MESSAGE, ME, req(0.0)));
    assert_eq!(ack(&out), Some(MavResult::MAV_RESULT_ACCEPTED));
    let modes: Vec<_> = msgs(&out)
        .into_iter()
        .filter_map(|m| match m {
            MavMessage::AVAILABLE_MODES(a) => Some(a),
            _ => None,
        })
        .collect();
    assert_eq!(modes.len(), FlightMode::ALL.len());
    for (i, (m, mode)) in modes.iter().zip(FlightMode::ALL).enumerate() {
        assert_eq!((m.mode_index as usize, m.number_modes as usize), (i + 1, modes.len()));
        assert_eq!(m.custom_mode, mode.px4_custom_mode());
        let name: Vec<u8> = m.mode_name.iter().copied().take_while(|b| *b != 0).collect();
        assert_eq!(name, mode.name().as_bytes());
    }
    let position = modes.iter().find(|m| m.custom_mode == 3 << 16).expect("Position listed");
    assert_eq!(position.standard_mode, MavStandardMode::MAV_STANDARD_MODE_POSITION_HOLD);
    let out = send(&mut w, command_long(MavCmd::MAV_CMD_REQUEST_MESSAGE, ME, req(3.0)));
    assert_eq!(
        msgs(&out).iter().filter(|m| matches!(m, MavMessage::AVAILABLE_MODES(_))).count(),
        1
    );
    let out = send(&mut w, command_long(MavCmd::MAV_CMD_REQUEST_MESSAGE, ME, req(13.0)));
    assert_eq!(ack(&out), Some(MavResult::MAV_RESULT_DENIED));
    let current = run(&mut w, 3.0).into_iter().find_map(|m| match m {
        MavMessage::CURRENT_MODE(c) => Some(c),
        _ => None,
    });
    let current = current.expect("CURRENT_MODE streamed");
    assert_eq!(current.custom_mode, FlightMode::Hold.px4_custom_mode());
    assert_eq!(current.intended_custom_mode, current.custom_mode);
}
