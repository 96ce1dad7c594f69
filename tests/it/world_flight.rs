//! Whole-vehicle scenarios in simulated time, no sockets: a mission started in MAVSDK's order
//! (arm, then Mission) and in QGroundControl's (SET_MODE Mission, then arm) is planned, flown
//! item by item and ends landed and disarmed; a mission into a no-flight zone is refused at
//! upload; arming inside a zone is refused; two runs are identical.

use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::mission::item::{MissionItem, MissionKind, cmd, frame};
use hexpilot::mission::store::MissionStore;
use hexpilot::params::ParamStore;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::Decoded;
use hexpilot::protocol::command::command_long;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::{SimDuration, SimTime};
use hexpilot::vehicle::{FlightMode, LandedState, MissionState};
use hexpilot::world::outbound::{LinkId, Outbound, Payload};
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::*;
use nalgebra::Vector3;

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };
const GCS: MavId = MavId { system_id: 245, component_id: 190 };
const ME: MavId = MavId { system_id: 1, component_id: 1 };

fn item(
    seq: u16,
    command: u16,
    ned: (f64, f64, f64),
    p: [f32; 4],
    kind: MissionKind,
) -> MissionItem {
    let g = LocalFrame::new(HOME).to_geo(Vector3::new(ned.0, ned.1, -ned.2));
    MissionItem {
        seq,
        frame: if kind == MissionKind::Fence { frame::GLOBAL } else { frame::GLOBAL_RELATIVE_ALT },
        command,
        current: seq == 0,
        autocontinue: true,
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        x: (g.lat_deg * 1e7).round() as i32,
        y: (g.lon_deg * 1e7).round() as i32,
        z: ned.2 as f32,
        kind,
    }
}

fn square_mission() -> Vec<MissionItem> {
    let m = MissionKind::Mission;
    let nan = f32::NAN;
    vec![
        item(0, cmd::NAV_TAKEOFF, (0.0, 0.0, 15.0), [nan; 4], m),
        item(1, cmd::NAV_WAYPOINT, (120.0, 0.0, 40.0), [0.0, 3.0, 0.0, nan], m),
        item(2, cmd::DO_CHANGE_SPEED, (0.0, 0.0, 0.0), [1.0, 6.0, -1.0, 0.0], m),
        item(3, cmd::NAV_WAYPOINT, (120.0, 120.0, 40.0), [1.0, 3.0, 0.0, nan], m),
        item(4, cmd::NAV_LAND, (0.0, 120.0, 0.0), [nan; 4], m),
    ]
}

fn world(missions: MissionStore) -> World {
    World::new(WorldConfig {
        own: ME,
        home: HOME,
        links: vec![LinkProfile::Normal],
        params: ParamStore::from_embedded().expect("params"),
        missions,
    })
}

fn store(mission: Vec<MissionItem>, fence: Vec<MissionItem>) -> MissionStore {
    let mut s = MissionStore::new();
    s.replace(MissionKind::Fence, fence).expect("fence");
    s.replace(MissionKind::Mission, mission).expect("mission");
    s
}

fn send(w: &mut World, msg: MavMessage) -> Vec<Outbound> {
    let mut out = Vec::new();
    let now = w.now();
    w.handle(LinkId(0), Decoded::Message { from: GCS, msg: Box::new(msg) }, now, &mut out);
    out
}

fn ack_of(out: &[Outbound]) -> Option<MavResult> {
    out.iter().find_map(|o| match &o.payload {
        Payload::Msg(MavMessage::COMMAND_ACK(a)) => Some(a.result),
        _ => None,
    })
}

fn arm(w: &mut World) -> Option<MavResult> {
    ack_of(&send(
        w,
        command_long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ME, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ))
}

fn mission_mode(w: &mut World) -> Option<MavResult> {
    let nan = f32::NAN;
    ack_of(&send(
        w,
        command_long(MavCmd::MAV_CMD_DO_SET_MODE, ME, [1.0, 4.0, 4.0, nan, nan, nan, nan]),
    ))
}

/// Runs until disarmed after completion (or `limit_s`); returns the items reached in order,
/// the closest approach to each position item, and every true position sampled.
struct Flown {
    reached: Vec<u16>,
    track: Vec<Vector3<f64>>,
}

fn fly(w: &mut World, limit_s: u64) -> Flown {
    let mut f = Flown { reached: Vec::new(), track: Vec::new() };
    let mut out = Vec::new();
    while w.now() < SimTime(limit_s * 1_000_000) {
        let next = w.now() + SimDuration::from_millis(100);
        w.advance(next, &mut out);
        for o in out.drain(..) {
            if let Payload::Msg(MavMessage::MISSION_ITEM_REACHED(r)) = o.payload {
                f.reached.push(r.seq);
            }
        }
        f.track.push(w.vehicle().true_pos_ned_m());
        if w.snapshot().mission_state() == MissionState::Complete && !w.snapshot().armed() {
            break;
        }
    }
    f
}

fn closest(track: &[Vector3<f64>], p: Vector3<f64>) -> f64 {
    track.iter().map(|q| (q - p).norm()).fold(f64::INFINITY, f64::min)
}

#[test]
fn mavsdk_order_flies_every_item_and_lands_disarmed() {
    let mut w = world(store(square_mission(), vec![]));
    assert_eq!(arm(&mut w), Some(MavResult::MAV_RESULT_ACCEPTED));
    assert_eq!(w.snapshot().mode(), FlightMode::Hold, "armed in Hold: nothing flies yet");
    assert_eq!(mission_mode(&mut w), Some(MavResult::MAV_RESULT_ACCEPTED));
    let f = fly(&mut w, 900);
    assert_eq!(f.reached, vec![0, 1, 2, 3, 4], "every item reached once, in order");
    assert_eq!(w.snapshot().mission_state(), MissionState::Complete);
    assert!(!w.snapshot().armed() && w.snapshot().landed() == LandedState::OnGround);
    // Position items passed within their acceptance radius (3 m), by the true position.
    assert!(closest(&f.track, Vector3::new(120.0, 0.0, -40.0)) < 3.0 + 1.0);
    assert!(closest(&f.track, Vector3::new(120.0, 120.0, -40.0)) < 3.0 + 1.0);
    let end = *f.track.last().expect("track");
    assert!(
        (end - Vector3::new(0.0, 120.0, 0.0)).norm() < 3.0,
        "landed at the NAV_LAND point: {end:?}"
    );
}

#[test]
#[expect(deprecated, reason = "QGroundControl changes mode with SET_MODE")]
fn qgroundcontrol_order_starts_the_mission_on_arming() {
    let mut w = world(store(square_mission(), vec![]));
    let set_mode = MavMessage::SET_MODE(SET_MODE_DATA {
        custom_mode: FlightMode::Mission.px4_custom_mode(),
        target_system: 1,
        base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
    });
    send(&mut w, set_mode);
    assert_eq!(w.snapshot().mode(), FlightMode::Mission);
    assert_eq!(arm(&mut w), Some(MavResult::MAV_RESULT_ACCEPTED));
    let f = fly(&mut w, 900);
    assert_eq!(f.reached, vec![0, 1, 2, 3, 4]);
    assert!(!w.snapshot().armed());
}

fn zone_across_route() -> Vec<MissionItem> {
    let f = MissionKind::Fence;
    let c = [(40.0, -30.0), (80.0, -30.0), (80.0, 30.0), (40.0, 30.0)];
    c.iter()
        .enumerate()
        .map(|(i, &(n, e))| {
            item(i as u16, cmd::FENCE_POLYGON_EXCLUSION, (n, e, 0.0), [4.0, 0.0, 0.0, 0.0], f)
        })
        .collect()
}

#[test]
fn a_zone_across_the_route_is_flown_around() {
    let mut w = world(store(square_mission(), zone_across_route()));
    assert_eq!(arm(&mut w), Some(MavResult::MAV_RESULT_ACCEPTED));
    assert_eq!(mission_mode(&mut w), Some(MavResult::MAV_RESULT_ACCEPTED));
    let f = fly(&mut w, 900);
    assert_eq!(f.reached, vec![0, 1, 2, 3, 4]);
    let inside =
        f.track.iter().filter(|p| p.x > 40.0 && p.x < 80.0 && p.y > -30.0 && p.y < 30.0).count();
    assert_eq!(inside, 0, "no position sample inside the zone");
}

#[test]
fn a_mission_into_a_zone_is_refused_at_upload_and_the_old_one_kept() {
    let mut w = world(store(square_mission(), zone_across_route()));
    let bad = item(0, cmd::NAV_WAYPOINT, (60.0, 0.0, 40.0), [0.0; 4], MissionKind::Mission);
    let mut out = send(
        &mut w,
        MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: 1,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            opaque_id: 0,
        }),
    );
    assert!(
        out.iter().any(|o| matches!(&o.payload, Payload::Msg(MavMessage::MISSION_REQUEST_INT(_))))
    );
    out = send(
        &mut w,
        MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            param1: 0.0,
            param2: 0.0,
            param3: 0.0,
            param4: 0.0,
            x: bad.x,
            y: bad.y,
            z: 40.0,
            seq: 0,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            target_system: 1,
            target_component: 1,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            current: 1,
            autocontinue: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        }),
    );
    let ack = out.iter().find_map(|o| match &o.payload {
        Payload::Msg(MavMessage::MISSION_ACK(a)) => Some(a.mavtype),
        _ => None,
    });
    assert_eq!(ack, Some(MavMissionResult::MAV_MISSION_INVALID_PARAM5_X));
    assert!(out.iter().any(|o| matches!(&o.payload, Payload::Msg(MavMessage::STATUSTEXT(t))
        if t.text.to_str().unwrap_or("").contains("inside"))));
    assert_eq!(w.missions().count(MissionKind::Mission), 5, "the stored mission is untouched");
}

#[test]
fn arming_inside_a_zone_is_refused() {
    let f = MissionKind::Fence;
    let around_home: Vec<MissionItem> =
        [(-20.0, -20.0), (20.0, -20.0), (20.0, 20.0), (-20.0, 20.0)]
            .iter()
            .enumerate()
            .map(|(i, &(n, e))| {
                item(i as u16, cmd::FENCE_POLYGON_EXCLUSION, (n, e, 0.0), [4.0, 0.0, 0.0, 0.0], f)
            })
            .collect();
    let mut w = world(store(vec![], around_home));
    assert_eq!(arm(&mut w), Some(MavResult::MAV_RESULT_DENIED));
    assert!(!w.snapshot().armed());
}

#[test]
fn two_runs_are_identical() {
    let run = || {
        let mut w = world(store(square_mission(), zone_across_route()));
        arm(&mut w);
        mission_mode(&mut w);
        fly(&mut w, 900)
            .track
            .iter()
            .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
            .collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}

#[test]
fn a_hold_waypoint_turns_to_its_yaw() {
    let m = MissionKind::Mission;
    let nan = f32::NAN;
    let mission = vec![
        item(0, cmd::NAV_TAKEOFF, (0.0, 0.0, 15.0), [nan; 4], m),
        item(1, cmd::NAV_WAYPOINT, (100.0, 0.0, 40.0), [10.0, 3.0, 0.0, 90.0], m),
        item(2, cmd::NAV_LAND, (100.0, 0.0, 0.0), [nan; 4], m),
    ];
    let mut w = world(store(mission, vec![]));
    arm(&mut w);
    mission_mode(&mut w);
    let mut out = Vec::new();
    let mut best_err_deg = f64::INFINITY;
    while w.now() < SimTime(600_000_000) && w.snapshot().armed() {
        w.advance(w.now() + SimDuration::from_millis(100), &mut out);
        out.clear();
        let near = (w.vehicle().true_pos_ned_m() - Vector3::new(100.0, 0.0, -40.0)).norm() < 3.0;
        if near {
            let yaw = w.snapshot().yaw_rad().to_degrees();
            best_err_deg = best_err_deg.min((yaw - 90.0).abs());
        }
    }
    assert!(best_err_deg < 5.0, "heading during the hold came within {best_err_deg:.1}° of 90°");
}

#[test]
fn qgroundcontrol_pause_holds_in_place_and_resume_finishes() {
    let mut w = world(store(square_mission(), vec![]));
    arm(&mut w);
    mission_mode(&mut w);
    let mut out = Vec::new();
    // Fly until the first waypoint is behind us, then pause as QGroundControl does.
    while w.now() < SimTime(300_000_000) && w.snapshot().mission_seq() < 3 {
        w.advance(w.now() + SimDuration::from_millis(100), &mut out);
        out.clear();
    }
    let nan = f32::NAN;
    let pause =
        command_long(MavCmd::MAV_CMD_DO_REPOSITION, ME, [-1.0, 1.0, 0.0, nan, nan, nan, nan]);
    assert_eq!(ack_of(&send(&mut w, pause)), Some(MavResult::MAV_RESULT_ACCEPTED));
    assert_eq!(w.snapshot().mode(), FlightMode::Hold);
    assert_eq!(w.snapshot().mission_state(), MissionState::Paused);
    let t_pause = w.now();
    w.advance(t_pause + SimDuration::from_secs(5), &mut out);
    let at = w.vehicle().true_pos_ned_m();
    w.advance(t_pause + SimDuration::from_secs(20), &mut out);
    out.clear();
    assert!((w.vehicle().true_pos_ned_m() - at).norm() < 3.0, "holds where it paused");
    // Resume (MAVSDK start_mission / QGC "continue"): the rest of the mission is flown.
    assert_eq!(mission_mode(&mut w), Some(MavResult::MAV_RESULT_ACCEPTED));
    let f = fly(&mut w, 900);
    assert!(f.reached.contains(&4), "the mission finished after the resume: {:?}", f.reached);
    assert!(!w.snapshot().armed());
}
