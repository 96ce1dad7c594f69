//! Robustness of the sans-IO world: replies go to the source address of the request and a
//! transfer's retries to the address it started from (not where its ids were heard last); the
//! mission timeout waits for the wall clock too; deferred planning answers IN_PROGRESS, then
//! the final result, flies exactly what inline planning flies, and drops a stale result.

use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::mission::item::{MissionItem, MissionKind, cmd, frame};
use hexpilot::mission::store::MissionStore;
use hexpilot::params::ParamStore;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::Decoded;
use hexpilot::protocol::command::command_long;
use hexpilot::telemetry::encode::heartbeat;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::{SimDuration, SimTime};
use hexpilot::vehicle::{FlightMode, MissionState};
use hexpilot::world::outbound::{Dest, LinkId, Outbound, Payload, PeerRef};
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::*;
use nalgebra::Vector3;

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };
const GCS: MavId = MavId { system_id: 245, component_id: 190 };
const ME: MavId = MavId { system_id: 1, component_id: 1 };
const LINK: LinkId = LinkId(0);

fn wp(seq: u16, command: u16, ned: (f64, f64, f64)) -> MissionItem {
    let g = LocalFrame::new(HOME).to_geo(Vector3::new(ned.0, ned.1, -ned.2));
    MissionItem {
        seq,
        frame: frame::GLOBAL_RELATIVE_ALT,
        command,
        current: seq == 0,
        autocontinue: true,
        param1: 0.0,
        param2: 0.0,
        param3: 0.0,
        param4: f32::NAN,
        x: (g.lat_deg * 1e7).round() as i32,
        y: (g.lon_deg * 1e7).round() as i32,
        z: ned.2 as f32,
        kind: MissionKind::Mission,
    }
}

fn world_with_mission() -> World {
    let mut s = MissionStore::new();
    let items = vec![
        wp(0, cmd::NAV_TAKEOFF, (0.0, 0.0, 15.0)),
        wp(1, cmd::NAV_WAYPOINT, (150.0, 0.0, 40.0)),
        wp(2, cmd::NAV_WAYPOINT, (150.0, 150.0, 40.0)),
    ];
    s.replace(MissionKind::Mission, items).expect("mission");
    World::new(WorldConfig {
        own: ME,
        home: HOME,
        links: vec![LinkProfile::Normal, LinkProfile::Onboard],
        params: ParamStore::from_embedded().expect("params"),
        missions: s,
    })
}

fn msg(m: MavMessage) -> Decoded {
    Decoded::Message { from: GCS, msg: Box::new(m) }
}

fn send_from(w: &mut World, peer: PeerRef, m: MavMessage) -> Vec<Outbound> {
    let mut out = Vec::new();
    let now = w.now();
    w.handle_from(LINK, peer, msg(m), now, &mut out);
    out
}

fn acks(out: &[Outbound]) -> Vec<(Dest, MavResult)> {
    out.iter()
        .filter_map(|o| match &o.payload {
            Payload::Msg(MavMessage::COMMAND_ACK(a)) => Some((o.dest, a.result)),
            _ => None,
        })
        .collect()
}

fn arm_cmd() -> MavMessage {
    command_long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ME, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
}

fn mode_cmd(sub: f32) -> MavMessage {
    let nan = f32::NAN;
    command_long(MavCmd::MAV_CMD_DO_SET_MODE, ME, [1.0, 4.0, sub, nan, nan, nan, nan])
}

fn count_msg(n: u16) -> MavMessage {
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: n,
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    })
}

fn requests(out: &[Outbound]) -> Vec<Dest> {
    out.iter()
        .filter(|o| matches!(o.payload, Payload::Msg(MavMessage::MISSION_REQUEST_INT(_))))
        .map(|o| o.dest)
        .collect()
}

fn cancelled(out: &[Outbound]) -> bool {
    out.iter().any(|o| {
        matches!(&o.payload, Payload::Msg(MavMessage::MISSION_ACK(a))
            if a.mavtype == MavMissionResult::MAV_MISSION_OPERATION_CANCELLED)
    })
}

#[test]
fn a_reply_goes_to_the_source_address_of_its_request() {
    let mut w = world_with_mission();
    let out = send_from(&mut w, PeerRef(7), mode_cmd(3.0));
    assert_eq!(
        acks(&out),
        vec![(Dest::Reply(LINK, PeerRef(7), GCS), MavResult::MAV_RESULT_ACCEPTED)]
    );
    // Without a known address (tests, fly) the reply goes to the id, as before.
    let out = send_from(&mut w, PeerRef::UNKNOWN, mode_cmd(3.0));
    assert_eq!(acks(&out), vec![(Dest::Peer(LINK, GCS), MavResult::MAV_RESULT_ACCEPTED)]);
}

#[test]
fn upload_retries_stay_with_the_address_that_started_it() {
    let mut w = world_with_mission();
    let out = send_from(&mut w, PeerRef(3), count_msg(2));
    assert_eq!(requests(&out), vec![Dest::Reply(LINK, PeerRef(3), GCS)]);
    assert_eq!(w.transfer_peer(), Some((LINK, PeerRef(3))));
    // A heartbeat with the same ids from another address (a spoofer) changes nothing.
    let hb = heartbeat(&w.snapshot());
    send_from(&mut w, PeerRef(9), hb);
    let mut out = Vec::new();
    let t = w.now() + SimDuration::from_millis(300);
    w.advance(t, &mut out);
    let retries = requests(&out);
    assert!(!retries.is_empty(), "a retry was due: {out:?}");
    assert!(retries.iter().all(|d| *d == Dest::Reply(LINK, PeerRef(3), GCS)), "{retries:?}");
}

#[test]
fn the_mission_timeout_waits_for_the_wall_clock_too() {
    let mut w = world_with_mission();
    w.set_wall_clock(SimTime(0));
    send_from(&mut w, PeerRef(1), count_msg(2));
    // Six simulated seconds pass in 0.5 s of wall time (a fast speedup on a loaded machine):
    // no retry storm and no cancel yet.
    let mut out = Vec::new();
    for i in 1..=60u64 {
        w.set_wall_clock(SimTime(i * 500_000 / 60));
        w.advance(SimTime(i * 100_000), &mut out);
    }
    assert!(!cancelled(&out), "cancelled before the client could answer in wall time");
    assert!(requests(&out).len() <= 2, "retries follow the wall clock: {}", requests(&out).len());
    assert!(w.transfer_peer().is_some());
    // Once 5 s of wall time have passed as well, the transfer is abandoned.
    w.set_wall_clock(SimTime(5_100_000));
    w.advance(SimTime(6_100_000), &mut out);
    assert!(cancelled(&out));
    assert_eq!(w.transfer_peer(), None);
}

/// Arms in Mission (MAVSDK's order reversed: mode first) and returns the arm ACKs.
fn arm_in_mission(w: &mut World) -> Vec<(Dest, MavResult)> {
    send_from(w, PeerRef(1), mode_cmd(4.0));
    acks(&send_from(w, PeerRef(1), arm_cmd()))
}

fn track(w: &mut World, secs: u64) -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    let mut t = Vec::new();
    for _ in 0..secs * 10 {
        let next = w.now() + SimDuration::from_millis(100);
        w.advance(next, &mut out);
        t.push(w.vehicle().true_pos_ned_m());
    }
    t
}

#[test]
fn deferred_planning_answers_in_progress_then_accepted_and_flies_like_inline() {
    let mut inline = world_with_mission();
    let a = arm_in_mission(&mut inline);
    assert_eq!(a.iter().map(|x| x.1).collect::<Vec<_>>(), vec![MavResult::MAV_RESULT_ACCEPTED]);

    let mut w = world_with_mission();
    w.set_deferred_planning(true);
    let reply = Dest::Reply(LINK, PeerRef(1), GCS);
    assert_eq!(arm_in_mission(&mut w), vec![(reply, MavResult::MAV_RESULT_IN_PROGRESS)]);
    let (id, req) = w.take_plan_request().expect("a plan request");
    assert!(w.take_plan_request().is_none(), "handed out once");
    // A retry of the command while it plans is answered IN_PROGRESS again.
    let retry = acks(&send_from(&mut w, PeerRef(1), arm_cmd()));
    assert_eq!(retry, vec![(reply, MavResult::MAV_RESULT_IN_PROGRESS)]);
    let mut out = Vec::new();
    let now = w.now();
    w.plan_finished(id, req.run(), now, &mut out);
    assert_eq!(acks(&out), vec![(reply, MavResult::MAV_RESULT_ACCEPTED)]);
    assert_eq!(w.snapshot().mission_state(), MissionState::Active);
    let a = track(&mut w, 30);
    let b = track(&mut inline, 30);
    assert_eq!(a, b, "deferred and inline planning fly the same script");
    assert!(a.last().is_some_and(|p| p.norm() > 20.0), "it flew");
}

#[test]
fn while_it_plans_the_vehicle_waits_on_the_ground_and_in_progress_repeats() {
    let mut w = world_with_mission();
    w.set_deferred_planning(true);
    arm_in_mission(&mut w);
    let (id, req) = w.take_plan_request().expect("a plan request");
    let mut out = Vec::new();
    for _ in 0..11 {
        let next = w.now() + SimDuration::from_millis(100);
        w.advance(next, &mut out);
    }
    let reply = Dest::Reply(LINK, PeerRef(1), GCS);
    let repeated = acks(&out);
    assert_eq!(repeated, vec![(reply, MavResult::MAV_RESULT_IN_PROGRESS); 2]);
    assert!(w.vehicle().true_pos_ned_m().norm() < 0.1, "waits on the ground");
    assert!(out.iter().any(|o| matches!(o.payload, Payload::Msg(MavMessage::HEARTBEAT(_)))));
    let mut out = Vec::new();
    let now = w.now();
    w.plan_finished(id, req.run(), now, &mut out);
    assert_eq!(acks(&out), vec![(reply, MavResult::MAV_RESULT_ACCEPTED)]);
    let t = track(&mut w, 10);
    assert!(t.last().is_some_and(|p| p.norm() > 5.0), "flies once the plan is in");
}

#[test]
fn a_stale_plan_result_is_dropped() {
    let mut w = world_with_mission();
    w.set_deferred_planning(true);
    arm_in_mission(&mut w);
    let (id, req) = w.take_plan_request().expect("a plan request");
    // The operator switches to Hold before the plan comes back.
    send_from(&mut w, PeerRef(1), mode_cmd(3.0));
    let mut out = Vec::new();
    let now = w.now();
    w.plan_finished(id, req.run(), now, &mut out);
    assert_eq!(
        acks(&out),
        vec![(Dest::Reply(LINK, PeerRef(1), GCS), MavResult::MAV_RESULT_FAILED)]
    );
    assert_eq!(w.vehicle().mode(), FlightMode::Hold);
    assert_ne!(w.snapshot().mission_state(), MissionState::Active);
    let t = track(&mut w, 5);
    assert!(t.iter().all(|p| p.norm() < 0.5), "the dropped plan is not flown");
    // An unknown id is dropped too.
    let mut out = Vec::new();
    let now = w.now();
    w.plan_finished(id + 10, Ok(Vec::new()), now, &mut out);
    assert!(acks(&out).is_empty());
}

#[test]
fn a_mode_change_that_plans_is_answered_once_when_the_plan_is_in() {
    let mut w = world_with_mission();
    w.set_deferred_planning(true);
    let reply = Dest::Reply(LINK, PeerRef(1), GCS);
    // Armed in Hold on the ground: nothing to plan, answered at once.
    assert_eq!(
        acks(&send_from(&mut w, PeerRef(1), arm_cmd())),
        vec![(reply, MavResult::MAV_RESULT_ACCEPTED)]
    );
    // Mission needs a plan: no ACK yet (MAVSDK's mode change takes the first ACK as final),
    // none for a retry either, and none repeated while it plans.
    assert!(acks(&send_from(&mut w, PeerRef(1), mode_cmd(4.0))).is_empty());
    assert!(acks(&send_from(&mut w, PeerRef(1), mode_cmd(4.0))).is_empty());
    let (id, req) = w.take_plan_request().expect("a plan request");
    let mut out = Vec::new();
    for _ in 0..10 {
        let next = w.now() + SimDuration::from_millis(100);
        w.advance(next, &mut out);
    }
    assert!(acks(&out).is_empty(), "{:?}", acks(&out));
    let mut out = Vec::new();
    let now = w.now();
    w.plan_finished(id, req.run(), now, &mut out);
    assert_eq!(acks(&out), vec![(reply, MavResult::MAV_RESULT_ACCEPTED)]);
    assert_eq!(w.snapshot().mission_state(), MissionState::Active);
}
