//! ACK means stored: the world saves a mission, fence or parameter change through its
//! `StateSink` before it answers. A failed save answers MISSION_ACK ERROR / PARAM_ERROR with a
//! STATUSTEXT naming the path and the OS error, and the state stays as it was. Also: commands
//! with coordinates, altitudes or speeds out of range are DENIED with a STATUSTEXT.

use hexpilot::geo::GeoPoint;
use hexpilot::mission::item::MissionKind;
use hexpilot::mission::store::MissionStore;
use hexpilot::params::{ParamStore, ParamValue};
use hexpilot::persist::SaveError;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::Decoded;
use hexpilot::protocol::command::command_long;
use hexpilot::protocol::param_protocol::encode_value;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::SimDuration;
use hexpilot::world::outbound::{LinkId, Outbound, Payload};
use hexpilot::world::sink::{DirSink, StateSink};
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::*;
use std::fs;

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };
const GCS: MavId = MavId { system_id: 245, component_id: 190 };
const ME: MavId = MavId { system_id: 1, component_id: 1 };

fn world() -> World {
    World::new(WorldConfig {
        own: ME,
        home: HOME,
        links: vec![LinkProfile::Normal],
        params: ParamStore::from_embedded().expect("params"),
        missions: MissionStore::new(),
    })
}

fn send(w: &mut World, msg: MavMessage) -> Vec<Outbound> {
    let mut out = Vec::new();
    let now = w.now();
    w.handle(LinkId(0), Decoded::Message { from: GCS, msg: Box::new(msg) }, now, &mut out);
    out
}

fn texts(out: &[Outbound]) -> String {
    out.iter()
        .filter_map(|o| match &o.payload {
            Payload::Msg(MavMessage::STATUSTEXT(t)) => Some(t.text.to_str().unwrap_or("").into()),
            _ => None,
        })
        .collect::<Vec<String>>()
        .join("")
}

fn param_set(w: &mut World, name: &str, value: ParamValue) -> Vec<Outbound> {
    let (param_value, param_type) = encode_value(value);
    send(
        w,
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value,
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
            param_type,
        }),
    )
}

fn waypoint(seq: u16, n_m: f64) -> MISSION_ITEM_INT_DATA {
    crate::support::waypoint_40m(HOME, seq, n_m, 0.0)
}

/// Uploads `n` waypoints; returns the MISSION_ACK result and every STATUSTEXT.
fn upload(w: &mut World, n: u16) -> (Option<MavMissionResult>, String) {
    let ack = |out: &[Outbound]| {
        out.iter().find_map(|o| match &o.payload {
            Payload::Msg(MavMessage::MISSION_ACK(a)) => Some(a.mavtype),
            _ => None,
        })
    };
    let mut out = send(
        w,
        MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: n,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            opaque_id: 0,
        }),
    );
    for seq in 0..n {
        if ack(&out).is_some() {
            break;
        }
        out = send(w, MavMessage::MISSION_ITEM_INT(waypoint(seq, 20.0 * f64::from(seq + 1))));
    }
    (ack(&out), texts(&out))
}

/// A state directory that breaks after start: the directory is replaced by a regular file
/// (which stops writes even as root).
fn broken_dir() -> (tempfile::TempDir, std::path::PathBuf) {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("state");
    fs::create_dir(&dir).expect("state dir");
    (tmp, dir)
}

fn break_it(dir: &std::path::Path) {
    fs::remove_dir_all(dir).expect("remove");
    fs::write(dir, b"not a directory").expect("file in its place");
}

#[test]
fn an_upload_is_accepted_only_once_stored() {
    let (_tmp, dir) = broken_dir();
    let mut w = world().with_sink(Box::new(DirSink::new(dir.clone())));
    assert_eq!(upload(&mut w, 3).0, Some(MavMissionResult::MAV_MISSION_ACCEPTED));
    let stored = hexpilot::mission::persist::load(&dir).expect("stored before the ACK");
    assert_eq!(stored.count(MissionKind::Mission), 3);

    break_it(&dir);
    let (ack, said) = upload(&mut w, 5);
    assert_eq!(ack, Some(MavMissionResult::MAV_MISSION_ERROR));
    let path = hexpilot::mission::persist::path_in(&dir).display().to_string();
    assert!(said.contains("Mission not stored") && said.contains(&path), "{said}");
    assert!(said.contains("os error"), "names the OS error: {said}");
    assert_eq!(w.missions().count(MissionKind::Mission), 3, "old mission kept");
}

#[test]
fn a_parameter_is_echoed_only_once_stored() {
    let (_tmp, dir) = broken_dir();
    let mut w = world().with_sink(Box::new(DirSink::new(dir.clone())));
    let out = param_set(&mut w, "MIS_TAKEOFF_ALT", ParamValue::Real32(12.0));
    assert!(out.iter().any(|o| matches!(&o.payload, Payload::Msg(MavMessage::PARAM_VALUE(_)))));
    let text = fs::read_to_string(hexpilot::params::overrides_path(&dir)).expect("stored");
    assert!(text.contains("MIS_TAKEOFF_ALT"), "{text}");

    break_it(&dir);
    let out = param_set(&mut w, "MIS_TAKEOFF_ALT", ParamValue::Real32(15.0));
    let err = out.iter().find_map(|o| match &o.payload {
        Payload::Msg(MavMessage::PARAM_ERROR(e)) => Some(e.error),
        _ => None,
    });
    assert_eq!(err, Some(MavParamError::MAV_PARAM_ERROR_PERMISSION_DENIED));
    let echo = out.iter().find_map(|o| match &o.payload {
        Payload::Msg(MavMessage::PARAM_VALUE(v)) => Some(v.param_value),
        _ => None,
    });
    assert_eq!(echo, Some(12.0), "the unchanged value is echoed");
    let said = texts(&out);
    let path = hexpilot::params::overrides_path(&dir).display().to_string();
    assert!(said.contains("MIS_TAKEOFF_ALT not stored") && said.contains(&path), "{said}");
    assert_eq!(w.params().get_f32("MIS_TAKEOFF_ALT"), Some(12.0), "old value kept");
    assert_eq!(w.vehicle().config().takeoff_alt_m, 12.0, "and still applied");
}

/// A sink that fails every save, counting the attempts.
#[derive(Debug, Default)]
struct Failing(usize);

impl Failing {
    fn err() -> SaveError {
        SaveError {
            path: "/nowhere/x".into(),
            step: "writing a temporary file",
            source: std::io::Error::other("disk on fire"),
        }
    }
}

impl StateSink for Failing {
    fn save_missions(&mut self, _: &MissionStore) -> Result<(), SaveError> {
        self.0 += 1;
        Err(Self::err())
    }
    fn save_params(&mut self, _: &ParamStore) -> Result<(), SaveError> {
        self.0 += 1;
        Err(Self::err())
    }
}

#[test]
fn a_failing_sink_keeps_missions_and_a_clear_too() {
    let mut w = world();
    assert_eq!(upload(&mut w, 2).0, Some(MavMissionResult::MAV_MISSION_ACCEPTED));
    let mut w = w.with_sink(Box::new(Failing::default()));
    let out = send(
        &mut w,
        MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        }),
    );
    let ack = out.iter().find_map(|o| match &o.payload {
        Payload::Msg(MavMessage::MISSION_ACK(a)) => Some(a.mavtype),
        _ => None,
    });
    assert_eq!(ack, Some(MavMissionResult::MAV_MISSION_ERROR));
    assert!(texts(&out).contains("disk on fire"), "{}", texts(&out));
    assert_eq!(w.missions().count(MissionKind::Mission), 2, "clear not applied");
    let out = param_set(&mut w, "MIS_ITEMS_MAX", ParamValue::Int32(1));
    assert!(texts(&out).contains("MIS_ITEMS_MAX not stored"));
    assert_eq!(w.params().get_i32("MIS_ITEMS_MAX"), Some(1000));
    assert_eq!(upload(&mut w, 2).0, Some(MavMissionResult::MAV_MISSION_ERROR), "limit not applied");
}

// --- commands with coordinates ---------------------------------------------------------------

fn command(w: &mut World, cmd: MavCmd, p: [f32; 7]) -> (Option<MavResult>, String) {
    let out = send(w, command_long(cmd, ME, p));
    let ack = out.iter().find_map(|o| match &o.payload {
        Payload::Msg(MavMessage::COMMAND_ACK(a)) => Some(a.result),
        _ => None,
    });
    (ack, texts(&out))
}

fn flying() -> World {
    let mut w = world();
    let nan = f32::NAN;
    command(&mut w, MavCmd::MAV_CMD_NAV_TAKEOFF, [nan; 7]);
    let (ack, _) =
        command(&mut w, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED));
    let mut out = Vec::new();
    let end = w.now() + SimDuration::from_secs(15);
    w.advance(end, &mut out);
    w
}

#[test]
fn reposition_refuses_out_of_range_coordinates_and_altitudes() {
    let mut w = flying();
    let nan = f32::NAN;
    let (lat, lon) = (HOME.lat_deg as f32, HOME.lon_deg as f32);
    let amsl = HOME.alt_amsl_m as f32;
    let reposition = MavCmd::MAV_CMD_DO_REPOSITION;
    for (p, why) in [
        ([-1.0, 1.0, 0.0, nan, 91.0, lon, nan], "latitude 91"),
        ([-1.0, 1.0, 0.0, nan, lat, 181.0, nan], "longitude 181"),
        ([-1.0, 1.0, 0.0, nan, f32::INFINITY, lon, nan], "latitude inf"),
        ([-1.0, 1.0, 0.0, nan, lat, nan, nan], "longitude NaN"),
        ([-1.0, 1.0, 0.0, nan, nan, nan, amsl - 1000.0], "altitude -1000.0 m"),
        ([-1.0, 1.0, 0.0, nan, nan, nan, amsl + 1.0e6], "altitude 1000000.0 m"),
        ([-1.0, 1.0, 0.0, nan, lat + 1.0, lon, nan], "km away"),
    ] {
        let (ack, said) = command(&mut w, reposition, p);
        assert_eq!(ack, Some(MavResult::MAV_RESULT_DENIED), "{why}: {said}");
        assert!(said.contains("Reposition refused") && said.contains(why), "{why}: {said}");
    }
    let ok = [-1.0, 1.0, 0.0, nan, lat + 0.0005, lon, amsl + 30.0];
    assert_eq!(command(&mut w, reposition, ok).0, Some(MavResult::MAV_RESULT_ACCEPTED));
}

#[test]
fn takeoff_and_land_refuse_bad_positions_and_altitudes() {
    let mut w = world();
    let nan = f32::NAN;
    let amsl = HOME.alt_amsl_m as f32;
    let (ack, said) =
        command(&mut w, MavCmd::MAV_CMD_NAV_TAKEOFF, [nan, nan, nan, nan, nan, nan, amsl - 50.0]);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_DENIED));
    assert!(said.contains("Takeoff refused: altitude -50.0 m"), "{said}");
    let (ack, said) =
        command(&mut w, MavCmd::MAV_CMD_NAV_TAKEOFF, [nan, nan, nan, nan, 95.0, 15.0, nan]);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_DENIED));
    assert!(said.contains("latitude 95"), "{said}");
    let (ack, said) =
        command(&mut w, MavCmd::MAV_CMD_NAV_LAND, [nan, nan, nan, nan, 58.0, -200.0, nan]);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_DENIED));
    assert!(said.contains("Land refused: longitude -200"), "{said}");
    let (ack, said) =
        command(&mut w, MavCmd::MAV_CMD_NAV_TAKEOFF, [nan, nan, nan, nan, nan, nan, amsl + 20.0]);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED), "{said}");
}

#[test]
fn change_speed_refuses_negative_nan_and_zero() {
    let mut w = world();
    let nan = f32::NAN;
    let speed = MavCmd::MAV_CMD_DO_CHANGE_SPEED;
    for v in [-5.0, nan, 0.0, f32::INFINITY, -3.0] {
        let (ack, said) = command(&mut w, speed, [1.0, v, -1.0, nan, nan, nan, nan]);
        assert_eq!(ack, Some(MavResult::MAV_RESULT_DENIED), "{v}");
        assert!(said.contains(&format!("Speed {v} m/s refused")), "{v}: {said}");
    }
    for v in [-1.0, -2.0, 6.0] {
        let (ack, said) = command(&mut w, speed, [1.0, v, -1.0, nan, nan, nan, nan]);
        assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED), "{v}: {said}");
    }
}
