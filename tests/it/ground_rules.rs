//! The vehicle on the ground and the messages around it, in simulated time without sockets:
//! COM_DISARM_PRFLT and COM_DISARM_LAND, a ground-level waypoint refused at upload (its
//! STATUSTEXT chunked, whole), the QGC WPL home line as item 0, a Return item's progress,
//! DO_REPOSITION holding at its target, the FTP answer and a survey flown from a file.

use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::mission::item::{MissionItem, MissionKind, cmd, frame};
use hexpilot::mission::store::MissionStore;
use hexpilot::mission_file::MissionFile;
use hexpilot::params::ParamStore;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::Decoded;
use hexpilot::protocol::command::command_long;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::SimDuration;
use hexpilot::vehicle::{FlightMode, MissionState};
use hexpilot::world::outbound::{LinkId, Outbound, Payload};
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::*;
use nalgebra::Vector3;
use std::collections::BTreeMap;

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };
const GCS: MavId = MavId { system_id: 245, component_id: 190 };
const ME: MavId = MavId { system_id: 1, component_id: 1 };
const NAN: f32 = f32::NAN;

fn item(seq: u16, command: u16, ned: (f64, f64, f64)) -> MissionItem {
    let g = LocalFrame::new(HOME).to_geo(Vector3::new(ned.0, ned.1, -ned.2));
    MissionItem {
        seq,
        frame: frame::GLOBAL_RELATIVE_ALT,
        command,
        current: seq == 0,
        autocontinue: true,
        param1: NAN,
        param2: NAN,
        param3: NAN,
        param4: NAN,
        x: (g.lat_deg * 1e7).round() as i32,
        y: (g.lon_deg * 1e7).round() as i32,
        z: ned.2 as f32,
        kind: MissionKind::Mission,
    }
}

fn world_with(home: GeoPoint, mission: Vec<MissionItem>) -> World {
    let mut missions = MissionStore::new();
    if !mission.is_empty() {
        missions.replace(MissionKind::Mission, mission).expect("mission");
    }
    World::new(WorldConfig {
        own: ME,
        home,
        links: vec![LinkProfile::Normal],
        params: ParamStore::from_embedded().expect("params"),
        missions,
    })
}

fn send(w: &mut World, msg: MavMessage) -> Vec<Outbound> {
    let mut out = Vec::new();
    let now = w.now();
    w.handle(LinkId(0), Decoded::Message { from: GCS, msg: Box::new(msg) }, now, &mut out);
    out
}

fn command(w: &mut World, c: MavCmd, p: [f32; 7]) -> Vec<Outbound> {
    send(w, command_long(c, ME, p))
}

fn arm(w: &mut World) {
    command(w, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert!(w.snapshot().armed());
}

fn set_mode(w: &mut World, sub: f32) -> Vec<Outbound> {
    command(w, MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 4.0, sub, NAN, NAN, NAN, NAN])
}

fn reached_in(out: Vec<Outbound>, reached: &mut Vec<u16>) {
    for o in out {
        if let Payload::Msg(MavMessage::MISSION_ITEM_REACHED(r)) = o.payload {
            reached.push(r.seq);
        }
    }
}

/// Advances by `s` seconds; returns what the world sent.
fn run(w: &mut World, s: f64) -> Vec<Outbound> {
    let mut out = Vec::new();
    let end = w.now() + SimDuration::from_millis((s * 1e3) as u64);
    while w.now() < end {
        let next = w.now() + SimDuration::from_millis(100);
        w.advance(next, &mut out);
    }
    out
}

/// Every STATUSTEXT in `out`, chunks joined by id; asserts a lone text fits in 50 bytes.
fn texts(out: &[Outbound]) -> Vec<String> {
    let mut whole = Vec::new();
    let mut chunks: BTreeMap<u16, String> = BTreeMap::new();
    for o in out {
        if let Payload::Msg(MavMessage::STATUSTEXT(t)) = &o.payload {
            let s = t.text.to_str().unwrap_or("").to_string();
            if t.id == 0 {
                assert!(s.len() < 50, "a text of 50 bytes or more must be chunked: {s:?}");
                whole.push(s);
            } else {
                chunks.entry(t.id).or_default().push_str(&s);
            }
        }
    }
    whole.extend(chunks.into_values());
    whole
}

#[test]
fn armed_on_the_ground_and_left_alone_disarms_after_com_disarm_prflt() {
    let mut w = world_with(HOME, vec![]);
    arm(&mut w);
    let out = run(&mut w, 9.0);
    assert!(w.snapshot().armed(), "still armed before COM_DISARM_PRFLT (10 s)");
    let mut all = out;
    all.extend(run(&mut w, 2.0));
    assert!(!w.snapshot().armed(), "disarmed after COM_DISARM_PRFLT");
    assert!(texts(&all).iter().any(|t| t.contains("COM_DISARM_PRFLT")), "{:?}", texts(&all));
}

#[test]
fn land_on_the_ground_disarms_after_com_disarm_land() {
    let mut w = world_with(HOME, vec![]);
    arm(&mut w);
    set_mode(&mut w, 6.0); // AUTO.LAND
    assert_eq!(w.snapshot().mode(), FlightMode::Land);
    let out = run(&mut w, 3.0);
    assert!(!w.snapshot().armed(), "disarmed COM_DISARM_LAND (2 s) after Land on the ground");
    assert!(texts(&out).iter().any(|t| t.contains("COM_DISARM_LAND")), "{:?}", texts(&out));
}

fn upload(w: &mut World, items: &[MissionItem]) -> (MavMissionResult, Vec<String>) {
    let mut out = send(
        w,
        MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: items.len() as u16,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            opaque_id: 0,
        }),
    );
    for it in items {
        out.extend(send(
            w,
            MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
                param1: it.param1,
                param2: it.param2,
                param3: it.param3,
                param4: it.param4,
                x: it.x,
                y: it.y,
                z: it.z,
                seq: it.seq,
                command: num_traits::FromPrimitive::from_u16(it.command).expect("known command"),
                target_system: 1,
                target_component: 1,
                frame: num_traits::FromPrimitive::from_u8(it.frame).expect("known frame"),
                current: u8::from(it.current),
                autocontinue: 1,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            }),
        ));
    }
    let result = out
        .iter()
        .find_map(|o| match &o.payload {
            Payload::Msg(MavMessage::MISSION_ACK(a)) => Some(a.mavtype),
            _ => None,
        })
        .expect("a MISSION_ACK");
    (result, texts(&out))
}

#[test]
fn a_ground_level_waypoint_is_refused_at_upload_with_its_item_number_in_one_chunked_text() {
    let mut w = world_with(HOME, vec![]);
    let items = vec![
        item(0, cmd::NAV_TAKEOFF, (0.0, 0.0, 20.0)),
        item(1, cmd::NAV_WAYPOINT, (100.0, 0.0, 20.0)),
        item(2, cmd::NAV_WAYPOINT, (100.0, 100.0, 0.0)),
    ];
    let (result, said) = upload(&mut w, &items);
    assert_eq!(result, MavMissionResult::MAV_MISSION_INVALID_PARAM7);
    let want = "mission item 2: altitude 0.0 m above home is below 1 m; send an altitude of 1..";
    assert!(said.iter().any(|t| t.starts_with(want)), "whole text, chunked: {said:?}");
}

#[test]
fn a_qgc_wpl_home_line_as_item_0_is_reached_at_once_and_the_mission_flies() {
    let mut home_line = item(0, cmd::NAV_WAYPOINT, (0.0, 0.0, 0.0));
    (home_line.frame, home_line.z) = (frame::GLOBAL, HOME.alt_amsl_m as f32);
    let mut items = vec![
        home_line,
        item(1, cmd::NAV_TAKEOFF, (0.0, 0.0, 30.0)),
        item(2, cmd::NAV_WAYPOINT, (150.0, 0.0, 30.0)),
        item(3, cmd::NAV_LAND, (150.0, 0.0, 0.0)),
    ];
    items[1].current = false;
    let mut w = world_with(HOME, vec![]);
    let (result, said) = upload(&mut w, &items);
    assert_eq!(result, MavMissionResult::MAV_MISSION_ACCEPTED, "{said:?}");
    arm(&mut w);
    let mut reached = Vec::new();
    reached_in(set_mode(&mut w, 4.0), &mut reached);
    for _ in 0..300 {
        reached_in(run(&mut w, 1.0), &mut reached);
        if w.snapshot().mission_state() == MissionState::Complete && !w.snapshot().armed() {
            break;
        }
    }
    assert_eq!(reached, vec![0, 1, 2, 3]);
    assert!(!w.snapshot().armed());
}

#[test]
fn a_return_item_is_current_and_reached_when_the_return_begins() {
    let items = vec![
        item(0, cmd::NAV_TAKEOFF, (0.0, 0.0, 30.0)),
        item(1, cmd::NAV_WAYPOINT, (200.0, 0.0, 30.0)),
        item(2, cmd::NAV_RETURN_TO_LAUNCH, (0.0, 0.0, 0.0)),
    ];
    let mut w = world_with(HOME, items);
    arm(&mut w);
    set_mode(&mut w, 4.0);
    let mut reached_airborne = false;
    for _ in 0..600 {
        for o in run(&mut w, 0.5) {
            if let Payload::Msg(MavMessage::MISSION_ITEM_REACHED(r)) = o.payload
                && r.seq == 2
            {
                let far = w.vehicle().true_pos_ned_m().xy().norm() > 150.0;
                reached_airborne = far && w.snapshot().alt_rel_m() > 20.0;
                assert_eq!(w.snapshot().mission_seq(), 2, "MISSION_CURRENT on the Return item");
            }
        }
        if !w.snapshot().armed() {
            break;
        }
    }
    assert!(reached_airborne, "the Return item is reached as the return begins, far from home");
    assert_eq!(w.snapshot().mission_state(), MissionState::Complete);
}

#[test]
fn do_reposition_holds_within_1_m_of_its_target() {
    let mut w = world_with(HOME, vec![]);
    arm(&mut w);
    command(&mut w, MavCmd::MAV_CMD_NAV_TAKEOFF, [NAN, NAN, NAN, NAN, NAN, NAN, 120.0]);
    run(&mut w, 25.0);
    let target = LocalFrame::new(HOME).to_geo(Vector3::new(120.0, 80.0, -40.0));
    send(
        &mut w,
        MavMessage::COMMAND_INT(COMMAND_INT_DATA {
            param1: -1.0,
            param2: 1.0,
            param3: 0.0,
            param4: NAN,
            x: (target.lat_deg * 1e7).round() as i32,
            y: (target.lon_deg * 1e7).round() as i32,
            z: target.alt_amsl_m as f32,
            command: MavCmd::MAV_CMD_DO_REPOSITION,
            target_system: 1,
            target_component: 1,
            frame: MavFrame::MAV_FRAME_GLOBAL,
            current: 0,
            autocontinue: 0,
        }),
    );
    run(&mut w, 60.0);
    let p = w.vehicle().true_pos_ned_m();
    let err = (p - Vector3::new(120.0, 80.0, -40.0)).norm();
    assert!(err < 1.0, "holds {err:.2} m from the target at {p:?}");
}

#[test]
fn ftp_is_answered_at_once_with_a_nak() {
    let mut w = world_with(HOME, vec![]);
    let mut payload = [0u8; 251];
    payload[0] = 5; // seq
    payload[3] = 4; // OpenFileRO
    let out = send(
        &mut w,
        MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload,
        }),
    );
    let r = out
        .iter()
        .find_map(|o| match &o.payload {
            Payload::Msg(MavMessage::FILE_TRANSFER_PROTOCOL(r)) => Some(r.payload),
            _ => None,
        })
        .expect("an FTP answer");
    assert_eq!((r[0], r[3], r[5], r[12]), (6, 129, 4, 10), "seq+1, NAK, OpenFileRO, FileNotFound");
}

#[test]
fn a_survey_file_flies_every_stored_item() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/qgc_survey.plan");
    let f = MissionFile::load(&path).expect("survey");
    let n = f.items.len() as u16;
    let mut w = world_with(f.home, f.items);
    arm(&mut w);
    let mut reached = Vec::new();
    reached_in(set_mode(&mut w, 4.0), &mut reached);
    for _ in 0..900 {
        reached_in(run(&mut w, 1.0), &mut reached);
        if w.snapshot().mission_state() == MissionState::Complete && !w.snapshot().armed() {
            break;
        }
    }
    assert_eq!(reached, (0..n).collect::<Vec<_>>());
}
