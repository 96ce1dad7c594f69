//! The fence guard on a whole vehicle in Offboard, in simulated time: a fence uploaded over
//! MAVLink, a 20 Hz velocity stream aimed at its no-flight square stops the vehicle short of
//! it (said once), and a position setpoint inside the square is refused (said every 10 s, the
//! previous target kept, the stream still alive).

use super::offboard_support::*;
use hexpilot::geo::LocalFrame;
use hexpilot::vehicle::FlightMode;
use mavlink::dialects::common::*;
use nalgebra::Vector3;

/// The square 60..120 m north, -60..60 m east.
const SQUARE: [(f64, f64); 4] = [(60.0, -60.0), (120.0, -60.0), (120.0, 60.0), (60.0, 60.0)];

fn upload_square(sim: &mut Sim) -> MavMissionResult {
    let fence = MavMissionType::MAV_MISSION_TYPE_FENCE;
    let mut out = sim.send(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: SQUARE.len() as u16,
        target_system: 1,
        target_component: 1,
        mission_type: fence,
        opaque_id: 0,
    }));
    for (seq, &(n, e)) in SQUARE.iter().enumerate() {
        let g = LocalFrame::new(HOME).to_geo(Vector3::new(n, e, 0.0));
        out.extend(sim.send(MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            param1: SQUARE.len() as f32,
            param2: 0.0,
            param3: 0.0,
            param4: 0.0,
            x: (g.lat_deg * 1e7).round() as i32,
            y: (g.lon_deg * 1e7).round() as i32,
            z: 0.0,
            seq: seq as u16,
            command: MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
            target_system: 1,
            target_component: 1,
            frame: MavFrame::MAV_FRAME_GLOBAL,
            current: 0,
            autocontinue: 1,
            mission_type: fence,
        })));
    }
    out.iter()
        .find_map(|o| match &o.payload {
            hexpilot::world::outbound::Payload::Msg(MavMessage::MISSION_ACK(a)) => Some(a.mavtype),
            _ => None,
        })
        .expect("a MISSION_ACK")
}

fn inside(p: &Vector3<f64>) -> bool {
    p.x > 60.0 && p.x < 120.0 && p.y > -60.0 && p.y < 60.0
}

#[test]
fn a_velocity_stream_at_a_zone_stops_short_of_it_and_says_so_once() {
    let mut sim = Sim::airborne(&[]);
    assert_eq!(upload_square(&mut sim), MavMissionResult::MAV_MISSION_ACCEPTED);
    sim.enter_offboard(|_| Some(vel_yaw(6.0, 0.0, 0.0, 0.0)));
    let samples = sim.stream(40.0, 20.0, |_| Some(vel_yaw(6.0, 0.0, 0.0, 0.0)));
    assert_eq!(sim.w.vehicle().mode(), FlightMode::Offboard);
    assert!(!samples.iter().any(|s| inside(&s.pos)), "never inside the square");
    let end = samples.last().expect("samples").pos;
    let margin = sim.w.vehicle().config().planner.margin_m;
    assert!(end.x < 60.0 - 0.8 * margin && end.x > 60.0 - margin - 5.0, "stopped short: {end:?}");
    assert!(tail(&samples, 5.0).iter().all(|s| s.vel.xy().norm() < 0.3), "and stays stopped");
    let said = sim.texts().iter().filter(|t| t.contains("Fence: setpoint limited")).count();
    assert_eq!(said, 1, "said once for the episode: {:?}", sim.texts());
}

#[test]
fn a_position_setpoint_inside_a_zone_is_refused_and_the_previous_kept() {
    let mut sim = Sim::airborne(&[]);
    assert_eq!(upload_square(&mut sim), MavMissionResult::MAV_MISSION_ACCEPTED);
    let start = sim.w.vehicle().true_pos_ned_m();
    let (n, e, d) = (start.x as f32, start.y as f32, start.z as f32);
    sim.enter_offboard(move |_| Some(pos_yaw(n, e, d, 0.0)));
    let samples = sim.stream(15.0, 20.0, |_| Some(pos_yaw(90.0, 0.0, -20.0, 0.0)));
    assert_eq!(sim.w.vehicle().mode(), FlightMode::Offboard, "the stream stays alive");
    let moved = samples.iter().map(|s| (s.pos - start).xy().norm()).fold(0.0, f64::max);
    assert!(moved < 2.0, "kept the previous setpoint (moved {moved:.1} m)");
    let refusals: Vec<String> = sim
        .texts()
        .into_iter()
        .filter(|t| t.contains("Setpoint refused: position inside"))
        .collect();
    assert_eq!(refusals.len(), 2, "said at once and again 10 s later: {:?}", sim.texts());
}
