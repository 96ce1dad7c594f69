//! The mission service driven as a sans-IO state machine: MavMessage values and simulated time
//! in, replies and events out. No sockets, no sleeping.
#![allow(deprecated)] // legacy MISSION_ITEM / MISSION_REQUEST / MISSION_SET_CURRENT are tested

use hexpilot::mission::item::{MissionItem, MissionKind};
use hexpilot::mission::store::MissionStore;
use hexpilot::mission::validate::validate_list;
use hexpilot::protocol::mission_protocol::{
    MissionChange, MissionEvent, MissionOutput, MissionService, Refusal,
};
use hexpilot::protocol::{MavId, Notice};
use hexpilot::time::{SimDuration, SimTime};
use mavlink::dialects::common::*;

const VEH: MavId = MavId { system_id: 1, component_id: 1 };
const GCS: MavId = MavId { system_id: 245, component_id: 190 };
const GCS2: MavId = MavId { system_id: 255, component_id: 230 };
const MAX_ITEMS: u16 = 50;
const MIS: MavMissionType = MavMissionType::MAV_MISSION_TYPE_MISSION;
const FEN: MavMissionType = MavMissionType::MAV_MISSION_TYPE_FENCE;
const RAL: MavMissionType = MavMissionType::MAV_MISSION_TYPE_RALLY;
const ALL: MavMissionType = MavMissionType::MAV_MISSION_TYPE_ALL;

type Check = fn(MissionKind, &[MissionItem]) -> Result<(), Refusal>;

fn no_check(_: MissionKind, _: &[MissionItem]) -> Result<(), Refusal> {
    Ok(())
}

/// The service plus an owner of the store that commits what the service hands it, as the
/// vehicle's world does: `check`, then replace or clear, then `finish_commit`.
struct Rig {
    svc: MissionService,
    store: MissionStore,
    now: SimTime,
    check: Check,
}

impl Rig {
    fn new() -> Self {
        Rig {
            svc: MissionService::new(VEH, MAX_ITEMS),
            store: MissionStore::new(),
            now: SimTime(0),
            check: no_check,
        }
    }
    fn send(&mut self, from: MavId, msg: MavMessage) -> MissionOutput {
        let out = self.svc.handle(self.now, from, &msg, &self.store);
        self.own(out)
    }
    fn advance_ms(&mut self, ms: u64) {
        self.now += SimDuration::from_millis(ms);
    }
    fn poll(&mut self) -> MissionOutput {
        let out = self.svc.poll(self.now);
        self.own(out)
    }
    /// Acts on the service's events as the owner of the store.
    fn own(&mut self, mut out: MissionOutput) -> MissionOutput {
        for ev in out.events.clone() {
            match ev {
                MissionEvent::Commit(change) => {
                    let verdict = self.commit(change);
                    out.append(self.svc.finish_commit(verdict));
                }
                MissionEvent::SetCurrent(seq) => {
                    if !self.store.set_current(seq) {
                        let text = format!("Set current {seq} refused");
                        out.notices
                            .push(Notice { severity: MavSeverity::MAV_SEVERITY_WARNING, text });
                    }
                }
            }
        }
        out
    }
    fn commit(&mut self, change: MissionChange) -> Result<(), Refusal> {
        match change {
            MissionChange::Replace { kind, items } => {
                (self.check)(kind, &items)?;
                self.store.replace(kind, items).map_err(|e| Refusal::from_validation(&e))
            }
            MissionChange::Clear(kinds) => {
                kinds.into_iter().for_each(|k| self.store.clear(k));
                Ok(())
            }
        }
    }
}

/// The kinds whose replacement the service handed to the owner.
fn replaced(out: &MissionOutput) -> Vec<MissionKind> {
    out.events
        .iter()
        .filter_map(|e| match e {
            MissionEvent::Commit(MissionChange::Replace { kind, .. }) => Some(*kind),
            _ => None,
        })
        .collect()
}

/// The kinds whose clearing the service handed to the owner.
fn cleared(out: &MissionOutput) -> Vec<MissionKind> {
    out.events
        .iter()
        .flat_map(|e| match e {
            MissionEvent::Commit(MissionChange::Clear(kinds)) => kinds.clone(),
            _ => vec![],
        })
        .collect()
}

// ---- message builders (every field explicit) ----

#[allow(clippy::too_many_arguments)]
fn item_int(
    seq: u16,
    command: MavCmd,
    frame: MavFrame,
    p: [f32; 4],
    x: i32,
    y: i32,
    z: f32,
    t: MavMissionType,
) -> MISSION_ITEM_INT_DATA {
    MISSION_ITEM_INT_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        x,
        y,
        z,
        seq,
        command,
        target_system: 1,
        target_component: 1,
        frame,
        current: u8::from(seq == 0),
        autocontinue: 1,
        mission_type: t,
    }
}

fn legacy(d: &MISSION_ITEM_INT_DATA) -> MavMessage {
    MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
        param1: d.param1,
        param2: d.param2,
        param3: d.param3,
        param4: d.param4,
        x: (f64::from(d.x) * 1e-7) as f32,
        y: (f64::from(d.y) * 1e-7) as f32,
        z: d.z,
        seq: d.seq,
        command: d.command,
        target_system: d.target_system,
        target_component: d.target_component,
        frame: d.frame,
        current: d.current,
        autocontinue: d.autocontinue,
        mission_type: d.mission_type,
    })
}

const NAN4: [f32; 4] = [f32::NAN; 4];
const LAT: i32 = 473_977_420;
const LON: i32 = 85_455_940;

/// The 12 items MAVSDK 4.1 emitted for the spec's probe (§4.2): 22, 178, 16, 178, 1001, 1000,
/// 2000, 16, 93, 16, 21, 1001.
fn mavsdk_mission() -> Vec<MISSION_ITEM_INT_DATA> {
    use MavCmd::*;
    use MavFrame::{MAV_FRAME_GLOBAL_RELATIVE_ALT as REL, MAV_FRAME_MISSION as MSN};
    let n = f32::NAN;
    let rows: [(MavCmd, MavFrame, [f32; 4], i32, i32, f32); 12] = [
        (MAV_CMD_NAV_TAKEOFF, REL, NAN4, LAT, LON, 10.0),
        (MAV_CMD_DO_CHANGE_SPEED, MSN, [1.0, 5.0, -1.0, 0.0], 0, 0, n),
        (MAV_CMD_NAV_WAYPOINT, REL, [0.5, 2.0, 0.0, 90.0], LAT + 1000, LON, 10.0),
        (MAV_CMD_DO_CHANGE_SPEED, MSN, [1.0, 3.0, -1.0, 0.0], 0, 0, n),
        (MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE, MSN, [-2.0, -2.0, -1.0, -1.0], 0, 0, n),
        (MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW, MSN, [-45.0, 0.0, n, n], 12, 0, 0.0),
        (MAV_CMD_IMAGE_START_CAPTURE, MSN, [0.0, 0.0, 1.0, 0.0], 0, 0, n),
        (MAV_CMD_NAV_WAYPOINT, REL, [0.5, 1.0, 0.0, n], LAT + 2000, LON + 1000, 12.0),
        (MAV_CMD_NAV_DELAY, MSN, [3.0, -1.0, -1.0, -1.0], 0, 0, n),
        (MAV_CMD_NAV_WAYPOINT, REL, [0.5, 1.0, 0.0, n], LAT, LON + 2000, 12.0),
        (MAV_CMD_NAV_LAND, REL, NAN4, LAT, LON + 2000, 0.0),
        (MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE, MSN, [-3.0, -3.0, -1.0, -1.0], 0, 0, n),
    ];
    rows.iter()
        .enumerate()
        .map(|(i, &(c, f, p, x, y, z))| item_int(i as u16, c, f, p, x, y, z, MIS))
        .collect()
}

fn waypoints(n: u16, lat0: i32) -> Vec<MISSION_ITEM_INT_DATA> {
    (0..n)
        .map(|i| {
            let f = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT;
            let p = [0.0, 1.0, 0.0, f32::NAN];
            let x = lat0 + i32::from(i) * 100;
            item_int(i, MavCmd::MAV_CMD_NAV_WAYPOINT, f, p, x, LON, 20.0, MIS)
        })
        .collect()
}

fn fence_items() -> Vec<MISSION_ITEM_INT_DATA> {
    use MavCmd::*;
    let g = MavFrame::MAV_FRAME_GLOBAL;
    let p3 = [3.0, 0.0, 0.0, 0.0];
    vec![
        item_int(0, MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, g, p3, LAT, LON, 0.0, FEN),
        item_int(1, MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, g, p3, LAT + 5000, LON, 0.0, FEN),
        item_int(2, MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, g, p3, LAT, LON + 5000, 0.0, FEN),
        item_int(
            3,
            MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
            g,
            [30.0, 0.0, 0.0, 0.0],
            LAT,
            LON,
            0.0,
            FEN,
        ),
        item_int(
            4,
            MAV_CMD_NAV_FENCE_RETURN_POINT,
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            [0.0; 4],
            LAT - 3000,
            LON,
            15.0,
            FEN,
        ),
    ]
}

fn count(n: u16, t: MavMissionType) -> MavMessage {
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: n,
        target_system: 1,
        target_component: 1,
        mission_type: t,
        opaque_id: 0,
    })
}

fn req_int(seq: u16, t: MavMissionType) -> MavMessage {
    MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq,
        target_system: 1,
        target_component: 1,
        mission_type: t,
    })
}

fn req_legacy(seq: u16, t: MavMissionType) -> MavMessage {
    MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
        seq,
        target_system: 1,
        target_component: 1,
        mission_type: t,
    })
}

fn req_list(t: MavMissionType) -> MavMessage {
    MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: t,
    })
}

fn ack_msg(r: MavMissionResult, t: MavMissionType) -> MavMessage {
    MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system: 1,
        target_component: 1,
        mavtype: r,
        mission_type: t,
        opaque_id: 0,
    })
}

fn clear(t: MavMissionType) -> MavMessage {
    MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: t,
    })
}

fn set_current(seq: u16) -> MavMessage {
    MavMessage::MISSION_SET_CURRENT(MISSION_SET_CURRENT_DATA {
        seq,
        target_system: 1,
        target_component: 1,
    })
}

// ---- reply inspection ----

/// (result, mission_type) of every MISSION_ACK, checking it is addressed to its destination.
fn acks(out: &MissionOutput) -> Vec<(MavMissionResult, MavMissionType)> {
    out.replies
        .iter()
        .filter_map(|(to, m)| match m {
            MavMessage::MISSION_ACK(d) => {
                assert_eq!((d.target_system, d.target_component), (to.system_id, to.component_id));
                Some((d.mavtype, d.mission_type))
            }
            _ => None,
        })
        .collect()
}

/// (seq, is_int, mission_type) of every item request.
fn requests(out: &MissionOutput) -> Vec<(u16, bool, MavMissionType)> {
    out.replies
        .iter()
        .filter_map(|(to, m)| match m {
            MavMessage::MISSION_REQUEST_INT(d) => {
                assert_eq!((d.target_system, d.target_component), (to.system_id, to.component_id));
                Some((d.seq, true, d.mission_type))
            }
            MavMessage::MISSION_REQUEST(d) => {
                assert_eq!((d.target_system, d.target_component), (to.system_id, to.component_id));
                Some((d.seq, false, d.mission_type))
            }
            _ => None,
        })
        .collect()
}

fn texts(out: &MissionOutput) -> Vec<String> {
    out.notices.iter().map(|n| n.text.clone()).collect()
}

fn dests(out: &MissionOutput) -> Vec<MavId> {
    out.replies.iter().map(|(to, _)| *to).collect()
}

/// A snapshot that compares NaN parameters as equal.
fn snap(store: &MissionStore) -> String {
    format!("{store:?}")
}

/// Uploads `items` as MISSION_ITEM_INT from `from`, asserting the request sequence; returns the
/// output of the last item.
fn upload(rig: &mut Rig, from: MavId, items: &[MISSION_ITEM_INT_DATA]) -> MissionOutput {
    let t = items[0].mission_type;
    let out = rig.send(from, count(items.len() as u16, t));
    assert_eq!(requests(&out), vec![(0, true, t)]);
    assert_eq!(dests(&out), vec![from]);
    let mut last = out;
    for (i, it) in items.iter().enumerate() {
        rig.advance_ms(10);
        last = rig.send(from, MavMessage::MISSION_ITEM_INT(it.clone()));
        if i + 1 < items.len() {
            assert_eq!(requests(&last), vec![(i as u16 + 1, true, t)]);
        }
    }
    last
}

fn stored_matches(store: &MissionStore, kind: MissionKind, items: &[MISSION_ITEM_INT_DATA]) {
    let got = store.items(kind);
    assert_eq!(got.len(), items.len());
    for (g, w) in got.iter().zip(items) {
        assert_eq!((g.seq, g.command, g.frame), (w.seq, w.command as u16, w.frame as u8));
        assert_eq!((g.x, g.y), (w.x, w.y));
        let same = |a: f32, b: f32| a.to_bits() == b.to_bits();
        assert!(same(g.param1, w.param1) && same(g.param4, w.param4) && same(g.z, w.z), "{g:?}");
    }
}

#[test]
fn clean_upload_and_download_with_int_items() {
    let mut rig = Rig::new();
    let items = mavsdk_mission();
    let out = upload(&mut rig, GCS, &items);
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_ACCEPTED, MIS)]);
    assert_eq!(replaced(&out), vec![MissionKind::Mission]);
    stored_matches(&rig.store, MissionKind::Mission, &items);
    assert_eq!(rig.store.version(MissionKind::Mission), 1);
    assert!(!rig.svc.busy());

    let out = rig.send(GCS, req_list(MIS));
    assert!(matches!(&out.replies[..], [(to, MavMessage::MISSION_COUNT(c))]
        if *to == GCS && c.count == 12 && c.mission_type == MIS && c.target_system == 245));
    for (i, want) in items.iter().enumerate() {
        let out = rig.send(GCS, req_int(i as u16, MIS));
        let [(to, MavMessage::MISSION_ITEM_INT(got))] = &out.replies[..] else {
            panic!("expected one MISSION_ITEM_INT, got {out:?}")
        };
        assert_eq!(*to, GCS);
        assert_eq!((got.target_system, got.target_component), (245, 190));
        assert_eq!(
            (got.seq, got.command, got.frame, got.x, got.y),
            (want.seq, want.command, want.frame, want.x, want.y)
        );
        assert_eq!(got.mission_type, MIS);
        assert_eq!(got.current, u8::from(i == 0));
        assert_eq!(got.param2.to_bits(), want.param2.to_bits());
    }
    assert!(!rig.svc.busy(), "every item served ends the download");
    assert!(rig.send(GCS, ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED, MIS)).replies.is_empty());
}

#[test]
fn clean_upload_and_download_with_legacy_items() {
    let mut rig = Rig::new();
    let items = waypoints(4, LAT);
    let out = rig.send(GCS2, count(4, MIS));
    assert_eq!(requests(&out), vec![(0, true, MIS)], "starts with MISSION_REQUEST_INT");
    for (i, it) in items.iter().enumerate() {
        let out = rig.send(GCS2, legacy(it));
        if i < 3 {
            assert_eq!(requests(&out), vec![(i as u16 + 1, false, MIS)], "switched to legacy");
        } else {
            assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_ACCEPTED, MIS)]);
        }
    }
    let stored = rig.store.items(MissionKind::Mission);
    for (s, w) in stored.iter().zip(&items) {
        assert!((s.x - w.x).abs() <= 20 && (s.y - w.y).abs() <= 20, "{s:?} vs {w:?}");
    }
    rig.send(GCS2, req_list(MIS));
    let out = rig.send(GCS2, req_legacy(2, MIS));
    let [(_, MavMessage::MISSION_ITEM(got))] = &out.replies[..] else { panic!("{out:?}") };
    assert_eq!(got.seq, 2);
    assert!((f64::from(got.x) - f64::from(items[2].x) * 1e-7).abs() < 1e-5, "x in degrees");
    assert_eq!(got.mission_type, MIS);
}

#[test]
fn legacy_fallback_on_unsupported_nack_and_back() {
    let mut rig = Rig::new();
    let out = rig.send(GCS, count(2, MIS));
    assert_eq!(requests(&out), vec![(0, true, MIS)]);
    let out = rig.send(GCS, ack_msg(MavMissionResult::MAV_MISSION_UNSUPPORTED, MIS));
    assert_eq!(requests(&out), vec![(0, false, MIS)], "falls back to MISSION_REQUEST");
    // MAVSDK NACKs a legacy request with UNSUPPORTED meaning "use INT": back to INT.
    let out = rig.send(GCS, ack_msg(MavMissionResult::MAV_MISSION_UNSUPPORTED, MIS));
    assert_eq!(requests(&out), vec![(0, true, MIS)]);
    assert!(rig.svc.busy(), "a NACK UNSUPPORTED does not end the upload");
}

#[test]
fn lost_item_is_rerequested_after_250_ms_and_not_before() {
    let mut rig = Rig::new();
    let items = waypoints(3, LAT);
    rig.send(GCS, count(3, MIS));
    rig.advance_ms(5);
    let out = rig.send(GCS, MavMessage::MISSION_ITEM_INT(items[0].clone()));
    assert_eq!(requests(&out), vec![(1, true, MIS)]);
    let asked_at = rig.now;
    assert_eq!(rig.svc.next_deadline(), Some(asked_at + SimDuration::from_millis(250)));
    rig.advance_ms(249);
    assert!(rig.poll().replies.is_empty(), "no retry before 250 ms");
    rig.advance_ms(1);
    let out = rig.poll();
    assert_eq!(requests(&out), vec![(1, true, MIS)]);
    assert_eq!(dests(&out), vec![GCS]);
    // The upload then completes normally.
    rig.send(GCS, MavMessage::MISSION_ITEM_INT(items[1].clone()));
    let out = rig.send(GCS, MavMessage::MISSION_ITEM_INT(items[2].clone()));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_ACCEPTED, MIS)]);
}

#[test]
fn retries_exhausted_leave_the_stored_mission_unchanged() {
    let mut rig = Rig::new();
    upload(&mut rig, GCS, &waypoints(3, LAT));
    let before = snap(&rig.store);
    let second = waypoints(5, LAT + 50_000);
    rig.send(GCS, count(5, MIS));
    rig.send(GCS, MavMessage::MISSION_ITEM_INT(second[0].clone()));
    rig.send(GCS, MavMessage::MISSION_ITEM_INT(second[1].clone()));
    let silent_from = rig.now;
    let (mut retries, mut final_out) = (0, None);
    while let Some(deadline) = rig.svc.next_deadline() {
        rig.now = deadline;
        let out = rig.poll();
        retries += requests(&out).len();
        if !acks(&out).is_empty() {
            final_out = Some(out);
        }
    }
    let out = final_out.expect("a final ACK after the timeout");
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_OPERATION_CANCELLED, MIS)]);
    assert_eq!(rig.now - silent_from, SimDuration::from_secs(5));
    assert_eq!(retries, 19, "one re-request every 250 ms until 5 s");
    assert!(!texts(&out).is_empty());
    assert_eq!(snap(&rig.store), before);
    // A late item is ignored.
    let out = rig.send(GCS, MavMessage::MISSION_ITEM_INT(second[2].clone()));
    assert!(out.replies.is_empty() && out.events.is_empty());
    assert_eq!(snap(&rig.store), before);
}

#[test]
fn count_zero_clears() {
    let mut rig = Rig::new();
    upload(&mut rig, GCS, &waypoints(3, LAT));
    let out = rig.send(GCS, count(0, MIS));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_ACCEPTED, MIS)]);
    assert_eq!(cleared(&out), vec![MissionKind::Mission]);
    assert!(rig.store.items(MissionKind::Mission).is_empty());
    assert_eq!(rig.store.version(MissionKind::Mission), 2);
    assert!(!rig.svc.busy());
}

#[test]
fn too_many_items_is_no_space() {
    let mut rig = Rig::new();
    let out = rig.send(GCS, count(MAX_ITEMS + 1, MIS));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_NO_SPACE, MIS)]);
    let t = texts(&out);
    assert!(t.len() == 1 && t[0].contains("51") && t[0].len() <= 50, "{t:?}");
    assert!(!rig.svc.busy());
    let out = rig.send(GCS, count(u16::MAX, FEN));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_NO_SPACE, FEN)]);
}

#[test]
fn item_of_the_wrong_mission_type_is_an_error() {
    let mut rig = Rig::new();
    upload(&mut rig, GCS, &waypoints(2, LAT));
    let before = snap(&rig.store);
    rig.send(GCS, count(2, MIS));
    let mut wrong = waypoints(1, LAT).remove(0);
    wrong.mission_type = FEN;
    let out = rig.send(GCS, MavMessage::MISSION_ITEM_INT(wrong));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_ERROR, MIS)]);
    assert!(!rig.svc.busy());
    assert_eq!(snap(&rig.store), before);
}

#[test]
fn duplicate_of_the_last_item_is_reacked() {
    let mut rig = Rig::new();
    let items = waypoints(3, LAT);
    upload(&mut rig, GCS, &items);
    let out = rig.send(GCS, MavMessage::MISSION_ITEM_INT(items[2].clone()));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_ACCEPTED, MIS)]);
    assert!(out.events.is_empty(), "no second replace");
    assert_eq!(rig.store.version(MissionKind::Mission), 1);
    assert!(rig.send(GCS, MavMessage::MISSION_ITEM_INT(items[1].clone())).replies.is_empty());
    assert!(rig.send(GCS2, MavMessage::MISSION_ITEM_INT(items[2].clone())).replies.is_empty());
}

#[test]
fn unexpected_seq_is_ignored_and_second_count_rerequests_zero() {
    let mut rig = Rig::new();
    let items = waypoints(3, LAT);
    rig.send(GCS, count(3, MIS));
    let out = rig.send(GCS, count(3, MIS));
    assert_eq!(requests(&out), vec![(0, true, MIS)], "COUNT again while 0 outstanding");
    assert!(rig.send(GCS, MavMessage::MISSION_ITEM_INT(items[2].clone())).replies.is_empty());
    let out = rig.send(GCS, MavMessage::MISSION_ITEM_INT(items[0].clone()));
    assert_eq!(requests(&out), vec![(1, true, MIS)]);
}

#[test]
fn fence_upload_polygon_and_circle_echoes_fence_type() {
    let mut rig = Rig::new();
    let items = fence_items();
    let out = rig.send(GCS, count(5, FEN));
    assert_eq!(requests(&out), vec![(0, true, FEN)]);
    let mut last = out;
    for it in &items {
        last = rig.send(GCS, MavMessage::MISSION_ITEM_INT(it.clone()));
        for (_, _, t) in requests(&last) {
            assert_eq!(t, FEN);
        }
    }
    assert_eq!(acks(&last), vec![(MavMissionResult::MAV_MISSION_ACCEPTED, FEN)]);
    assert_eq!(replaced(&last), vec![MissionKind::Fence]);
    let fence = rig.store.fence();
    assert_eq!(fence.zones.len(), 2);
    assert!(fence.return_point.is_some());
    assert!(rig.store.items(MissionKind::Mission).is_empty());
    let out = rig.send(GCS, req_list(FEN));
    assert!(
        matches!(&out.replies[..], [(_, MavMessage::MISSION_COUNT(c))] if c.count == 5 && c.mission_type == FEN)
    );
    let out = rig.send(GCS, req_int(3, FEN));
    assert!(matches!(&out.replies[..], [(_, MavMessage::MISSION_ITEM_INT(i))]
        if i.mission_type == FEN && i.command == MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION && i.param1 == 30.0));
}

#[test]
fn inconsistent_fence_and_fence_items_in_a_mission_are_refused() {
    let mut rig = Rig::new();
    let mut items = fence_items();
    items[1].param1 = 4.0;
    let out = upload(&mut rig, GCS, &items);
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_INVALID_PARAM1, FEN)]);
    assert!(rig.store.items(MissionKind::Fence).is_empty());
    let mut in_mission = fence_items();
    in_mission.truncate(3);
    in_mission.iter_mut().for_each(|i| i.mission_type = MIS);
    let out = upload(&mut rig, GCS, &in_mission);
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_UNSUPPORTED, MIS)]);
}

#[test]
fn invalid_coordinates_are_refused_with_the_previous_mission_intact() {
    let mut rig = Rig::new();
    upload(&mut rig, GCS, &mavsdk_mission());
    let before = snap(&rig.store);
    let mut bad = waypoints(4, LAT);
    bad[2].x = 910_000_000;
    let out = upload(&mut rig, GCS, &bad);
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_INVALID_PARAM5_X, MIS)]);
    let t = texts(&out);
    assert!(t.len() == 1 && t[0].to_lowercase().contains("item 2") && t[0].contains("91"), "{t:?}");
    assert!(out.events.is_empty());
    assert_eq!(snap(&rig.store), before);
    // Legacy NaN latitude: refused too, not stored as 0.
    let good = waypoints(2, LAT);
    rig.send(GCS, count(2, MIS));
    rig.send(GCS, legacy(&good[0]));
    let MavMessage::MISSION_ITEM(mut nan) = legacy(&good[1]) else { unreachable!() };
    nan.y = f32::NAN;
    let out = rig.send(GCS, MavMessage::MISSION_ITEM(nan));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_INVALID_PARAM6_Y, MIS)]);
    assert_eq!(snap(&rig.store), before);
    // A waypoint in frame 2 is an unsupported frame.
    let mut frame2 = waypoints(1, LAT);
    frame2[0].frame = MavFrame::MAV_FRAME_MISSION;
    let out = upload(&mut rig, GCS, &frame2);
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME, MIS)]);
    assert_eq!(snap(&rig.store), before);
}

#[test]
fn extra_check_refusal_keeps_the_previous_mission_and_says_why() {
    let mut rig = Rig::new();
    upload(&mut rig, GCS, &waypoints(2, LAT));
    let before = snap(&rig.store);
    rig.check = |kind: MissionKind, items: &[MissionItem]| -> Result<(), Refusal> {
        match items.iter().find(|i| kind == MissionKind::Mission && i.x > LAT + 150) {
            Some(i) => Err(Refusal {
                result: MavMissionResult::MAV_MISSION_DENIED,
                text: format!("WP {} is in no-fly zone 0; move it", i.seq),
            }),
            None => Ok(()),
        }
    };
    let items = waypoints(3, LAT);
    rig.send(GCS, count(3, MIS));
    let mut out = MissionOutput::default();
    for it in &items {
        out = rig.send(GCS, MavMessage::MISSION_ITEM_INT(it.clone()));
    }
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_DENIED, MIS)]);
    assert_eq!(texts(&out), vec!["WP 2 is in no-fly zone 0; move it".to_string()]);
    assert_eq!(snap(&rig.store), before);
    assert!(!rig.svc.busy(), "the refusal ends the transfer");
    // The repeated last item gets the same refusal again (the client lost the ACK).
    let again = rig.send(GCS, MavMessage::MISSION_ITEM_INT(items[2].clone()));
    assert_eq!(acks(&again), vec![(MavMissionResult::MAV_MISSION_DENIED, MIS)]);
}

#[test]
fn set_current_in_and_out_of_range() {
    let mut rig = Rig::new();
    upload(&mut rig, GCS, &waypoints(4, LAT));
    let out = rig.send(GCS, set_current(2));
    assert_eq!(out.events, vec![MissionEvent::SetCurrent(2)]);
    assert_eq!(rig.store.current_seq(), 2);
    let out = rig.send(GCS, req_int(2, MIS));
    assert!(matches!(&out.replies[..], [(_, MavMessage::MISSION_ITEM_INT(i))] if i.current == 1));
    let out = rig.send(GCS, req_int(0, MIS));
    assert!(matches!(&out.replies[..], [(_, MavMessage::MISSION_ITEM_INT(i))] if i.current == 0));
    let out = rig.send(GCS, set_current(4));
    assert_eq!(out.events, vec![MissionEvent::SetCurrent(4)], "the owner decides");
    assert_eq!(texts(&out).len(), 1);
    assert_eq!(rig.store.current_seq(), 2);
}

#[test]
fn clear_all_per_type_echoes_the_type() {
    let mut rig = Rig::new();
    upload(&mut rig, GCS, &waypoints(2, LAT));
    upload(&mut rig, GCS, &fence_items());
    let out = rig.send(GCS, clear(RAL));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_ACCEPTED, RAL)]);
    let out = rig.send(GCS, clear(FEN));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_ACCEPTED, FEN)]);
    assert!(rig.store.fence().zones.is_empty() && rig.store.count(MissionKind::Mission) == 2);
    upload(&mut rig, GCS, &fence_items());
    let out = rig.send(GCS, clear(ALL));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_ACCEPTED, ALL)]);
    assert_eq!(cleared(&out), vec![MissionKind::Mission, MissionKind::Fence]);
    assert_eq!(rig.store.count(MissionKind::Mission) + rig.store.count(MissionKind::Fence), 0);
    let out = rig.send(GCS, clear(MIS));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_ACCEPTED, MIS)]);
}

#[test]
fn rally_uploads_are_refused_and_count_is_zero() {
    let mut rig = Rig::new();
    let out = rig.send(GCS, count(2, RAL));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_UNSUPPORTED, RAL)]);
    assert!(texts(&out)[0].contains("Rally"));
    assert!(!rig.svc.busy());
    let out = rig.send(GCS, req_list(RAL));
    assert!(
        matches!(&out.replies[..], [(_, MavMessage::MISSION_COUNT(c))] if c.count == 0 && c.mission_type == RAL)
    );
}

#[test]
fn second_peer_is_denied_while_a_transfer_runs() {
    let mut rig = Rig::new();
    let items = waypoints(2, LAT);
    rig.send(GCS, count(2, MIS));
    let out = rig.send(GCS2, count(3, MIS));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_DENIED, MIS)]);
    assert_eq!(dests(&out), vec![GCS2]);
    assert_eq!(texts(&out).len(), 1, "the refusal says why");
    let out = rig.send(GCS2, req_list(FEN));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_DENIED, FEN)]);
    rig.send(GCS, MavMessage::MISSION_ITEM_INT(items[0].clone()));
    let out = rig.send(GCS, MavMessage::MISSION_ITEM_INT(items[1].clone()));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_ACCEPTED, MIS)]);
}

#[test]
fn client_cancel_leaves_the_store_untouched() {
    let mut rig = Rig::new();
    upload(&mut rig, GCS, &waypoints(2, LAT));
    let before = snap(&rig.store);
    let items = waypoints(3, LAT + 9000);
    rig.send(GCS, count(3, MIS));
    rig.send(GCS, MavMessage::MISSION_ITEM_INT(items[0].clone()));
    let out = rig.send(GCS, ack_msg(MavMissionResult::MAV_MISSION_OPERATION_CANCELLED, MIS));
    assert!(out.replies.is_empty() && out.events.is_empty());
    assert!(!rig.svc.busy() && rig.svc.next_deadline().is_none());
    assert_eq!(snap(&rig.store), before);
}

#[test]
fn addressing_follows_px4() {
    let mut rig = Rig::new();
    for (ts, tc, ours) in
        [(1, 1, true), (1, 0, true), (1, 190, true), (1, 5, false), (2, 1, false), (0, 0, false)]
    {
        let msg = MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: ts,
            target_component: tc,
            mission_type: MIS,
        });
        let out = rig.send(GCS, msg);
        assert_eq!(!out.replies.is_empty(), ours, "target {ts}/{tc}");
    }
}

#[test]
fn mavproxy_style_download_out_of_order() {
    let mut rig = Rig::new();
    let items = waypoints(6, LAT);
    upload(&mut rig, GCS, &items);
    rig.send(GCS2, req_list(MIS));
    for seq in [4u16, 3, 2, 1, 0, 5] {
        let out = rig.send(GCS2, req_int(seq, MIS));
        assert!(
            matches!(&out.replies[..], [(to, MavMessage::MISSION_ITEM_INT(i))] if *to == GCS2 && i.seq == seq)
        );
    }
    let out = rig.send(GCS2, req_int(6, MIS));
    assert_eq!(acks(&out), vec![(MavMissionResult::MAV_MISSION_INVALID_SEQUENCE, MIS)]);
}

#[test]
fn persistence_round_trip_and_corrupt_file() {
    use hexpilot::mission::persist;
    let dir = tempfile::tempdir().expect("tempdir");
    assert_eq!(
        snap(&persist::load(dir.path()).expect("missing file is empty")),
        snap(&MissionStore::new())
    );
    let mut rig = Rig::new();
    upload(&mut rig, GCS, &mavsdk_mission());
    upload(&mut rig, GCS, &fence_items());
    rig.send(GCS, set_current(3));
    persist::save(dir.path(), &rig.store).expect("save");
    let loaded = persist::load(dir.path()).expect("load");
    assert_eq!(snap(&loaded), snap(&rig.store), "NaN params, fence and current seq survive");
    std::fs::write(persist::path_in(dir.path()), b"{ not json").expect("write");
    let err = persist::load(dir.path()).expect_err("corrupt file");
    assert!(matches!(err, persist::PersistError::Corrupt { .. }));
    assert!(!err.to_string().contains('\n'));
    let aside = persist::set_aside(dir.path()).expect("set aside");
    assert!(aside.exists() && !persist::path_in(dir.path()).exists());
    let bad = r#"{"format":1,"current_seq":0,"mission_version":1,"fence_version":0,"fence":[],
        "mission":[{"seq":0,"frame":3,"command":16,"current":true,"autocontinue":true,
        "params":[0,0,0,null],"x":950000000,"y":0,"z":10,"kind":"Mission"}]}"#;
    std::fs::write(persist::path_in(dir.path()), bad).expect("write");
    assert!(matches!(persist::load(dir.path()), Err(persist::PersistError::Invalid { .. })));
}

mod random_sequences {
    //! Random MavMessage-like sequences: never a panic, never a partially replaced store.
    use super::*;
    use proptest::prelude::*;

    #[derive(Debug, Clone)]
    enum Op {
        Count(u16, u8),
        Item {
            seq: u16,
            cmd: u8,
            frame: u8,
            x: i32,
            y: i32,
            z: f32,
            p1: f32,
            t: u8,
            legacy: bool,
        },
        Request(u16, u8, bool),
        List(u8),
        Ack(u8, u8),
        Clear(u8),
        SetCurrent(u16),
        Good(u16, bool),
        /// COUNT n then items 0..upto of a valid list (fence circles or waypoints).
        Upload {
            n: u16,
            upto: u16,
            fence: bool,
        },
        Advance(u16),
        Poll,
    }

    const TYPES: [MavMissionType; 4] = [MIS, FEN, RAL, ALL];
    const CMDS: [MavCmd; 9] = [
        MavCmd::MAV_CMD_NAV_WAYPOINT,
        MavCmd::MAV_CMD_NAV_TAKEOFF,
        MavCmd::MAV_CMD_DO_CHANGE_SPEED,
        MavCmd::MAV_CMD_DO_JUMP,
        MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
        MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
        MavCmd::MAV_CMD_NAV_FENCE_RETURN_POINT,
        MavCmd::MAV_CMD_NAV_RALLY_POINT,
        MavCmd::MAV_CMD_IMAGE_START_CAPTURE,
    ];
    const FRAMES: [MavFrame; 6] = [
        MavFrame::MAV_FRAME_GLOBAL,
        MavFrame::MAV_FRAME_MISSION,
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        MavFrame::MAV_FRAME_LOCAL_NED,
        MavFrame::MAV_FRAME_BODY_FRD,
    ];
    const RESULTS: [MavMissionResult; 4] = [
        MavMissionResult::MAV_MISSION_ACCEPTED,
        MavMissionResult::MAV_MISSION_UNSUPPORTED,
        MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
        MavMissionResult::MAV_MISSION_ERROR,
    ];

    fn small_or_any_u16() -> impl Strategy<Value = u16> {
        prop_oneof![4 => 0u16..8, 1 => any::<u16>()]
    }

    fn coord() -> impl Strategy<Value = i32> {
        prop_oneof![4 => (LAT - 5000)..(LAT + 5000), 1 => any::<i32>()]
    }

    fn float() -> impl Strategy<Value = f32> {
        prop_oneof![4 => 0.0f32..10.0, 1 => any::<f32>(), 1 => Just(f32::NAN), 1 => Just(3.0f32)]
    }

    fn op() -> impl Strategy<Value = Op> {
        prop_oneof![
            3 => (small_or_any_u16(), 0u8..4).prop_map(|(n, t)| Op::Count(n, t)),
            8 => (small_or_any_u16(), 0u8..9, 0u8..6, coord(), coord(), float(), float(), 0u8..4, any::<bool>())
                .prop_map(|(seq, cmd, frame, x, y, z, p1, t, legacy)| Op::Item { seq, cmd, frame, x, y, z, p1, t, legacy }),
            2 => (small_or_any_u16(), 0u8..4, any::<bool>()).prop_map(|(s, t, i)| Op::Request(s, t, i)),
            1 => (0u8..4).prop_map(Op::List),
            2 => (0u8..4, 0u8..4).prop_map(|(r, t)| Op::Ack(r, t)),
            1 => (0u8..4).prop_map(Op::Clear),
            1 => small_or_any_u16().prop_map(Op::SetCurrent),
            6 => (0u16..6, any::<bool>()).prop_map(|(s, f)| Op::Good(s, f)),
            3 => (1u16..8, 0u16..9, any::<bool>()).prop_map(|(n, upto, fence)| Op::Upload { n, upto, fence }),
            2 => (0u16..6000).prop_map(Op::Advance),
            2 => Just(Op::Poll),
        ]
    }

    fn message(op: &Op) -> Option<MavMessage> {
        let t = |i: &u8| TYPES[usize::from(*i)];
        Some(match op {
            Op::Count(n, ty) => count(*n, t(ty)),
            Op::Item { seq, cmd, frame, x, y, z, p1, t: ty, legacy: l } => {
                let c = CMDS[usize::from(*cmd)];
                let d = item_int(
                    *seq,
                    c,
                    FRAMES[usize::from(*frame)],
                    [*p1, 0.0, 0.0, 0.0],
                    *x,
                    *y,
                    *z,
                    t(ty),
                );
                if *l { legacy(&d) } else { MavMessage::MISSION_ITEM_INT(d) }
            }
            Op::Request(s, ty, true) => req_int(*s, t(ty)),
            Op::Request(s, ty, false) => req_legacy(*s, t(ty)),
            Op::List(ty) => req_list(t(ty)),
            Op::Ack(r, ty) => ack_msg(RESULTS[usize::from(*r)], t(ty)),
            Op::Clear(ty) => clear(t(ty)),
            Op::SetCurrent(s) => set_current(*s),
            Op::Good(seq, fence) => MavMessage::MISSION_ITEM_INT(good(*seq, *fence)),
            Op::Advance(_) | Op::Poll | Op::Upload { .. } => return None,
        })
    }

    fn good(seq: u16, fence: bool) -> MISSION_ITEM_INT_DATA {
        if fence {
            let c = MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION;
            let p = [20.0, 0.0, 0.0, 0.0];
            item_int(seq, c, MavFrame::MAV_FRAME_GLOBAL, p, LAT, LON, 0.0, FEN)
        } else {
            waypoints(seq + 1, LAT).remove(usize::from(seq))
        }
    }

    fn messages(op: &Op) -> Vec<MavMessage> {
        match op {
            Op::Upload { n, upto, fence } => {
                let t = if *fence { FEN } else { MIS };
                let items =
                    (0..(*upto).min(*n)).map(|i| MavMessage::MISSION_ITEM_INT(good(i, *fence)));
                std::iter::once(count(*n, t)).chain(items).collect()
            }
            other => message(other).into_iter().collect(),
        }
    }

    fn check_lists(before: &MissionStore, after: &MissionStore, out: &MissionOutput) {
        for kind in [MissionKind::Mission, MissionKind::Fence] {
            let replaced = replaced(out).contains(&kind);
            let cleared = cleared(out).contains(&kind);
            let (b, a) = (before.items(kind), after.items(kind));
            if replaced {
                assert!(!a.is_empty() && validate_list(kind, a).is_ok(), "{a:?}");
                assert_eq!(after.version(kind), before.version(kind) + 1);
            } else if cleared {
                assert!(a.is_empty());
            } else {
                assert_eq!(format!("{b:?}"), format!("{a:?}"), "list changed without an event");
                assert_eq!(after.version(kind), before.version(kind));
            }
        }
        for n in &out.notices {
            assert!(!n.text.is_empty());
        }
        for (to, m) in &out.replies {
            use mavlink::Message;
            let tgt = (m.target_system_id(), m.target_component_id());
            assert_eq!(tgt, (Some(to.system_id), Some(to.component_id)), "{m:?}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        #[test]
        fn random_sequences_never_panic_or_half_replace(
            ops in proptest::collection::vec((op(), 0usize..3), 1..120)
        ) {
            let peers = [GCS, GCS2, MavId { system_id: 7, component_id: 0 }];
            let mut rig = Rig::new();
            for (op, peer) in &ops {
                match op {
                    Op::Advance(ms) => rig.advance_ms(u64::from(*ms)),
                    Op::Poll => {
                        let before = rig.store.clone();
                        let out = rig.poll();
                        check_lists(&before, &rig.store, &out);
                    }
                    _ => {
                        for m in messages(op) {
                            let before = rig.store.clone();
                            let out = rig.send(peers[*peer], m);
                            check_lists(&before, &rig.store, &out);
                        }
                    }
                }
            }
        }
    }
}
