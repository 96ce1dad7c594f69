//! Parameters apply when set: every parameter is set through the World (PARAM_SET over the
//! sans-IO boundary) and either changes what the vehicle uses at once, or is flagged in its
//! metadata and the answer's STATUSTEXT says when it applies. The important ones are checked
//! through behaviour: MIS_ITEMS_MAX → NO_SPACE, MIS_DIST_1WP / MIS_DIST_WPS → refused upload,
//! MIS_TAKEOFF_ALT → the altitude flown, MPC_XY_VEL_MAX → a clipped speed change,
//! BAT1_CAPACITY, BAT_LOW_THR and COM_ARM_CHK → prearm, HELI_MASS → flagged in flight, applied after
//! landing.

use hexpilot::geo::GeoPoint;
use hexpilot::mission::store::MissionStore;
use hexpilot::params::{Apply, ParamMeta, ParamStore, ParamType, ParamValue};
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::Decoded;
use hexpilot::protocol::command::command_long;
use hexpilot::protocol::param_protocol::encode_value;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::SimDuration;
use hexpilot::world::outbound::{LinkId, Outbound, Payload};
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::*;

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };
const GCS: MavId = MavId { system_id: 245, component_id: 190 };
const ME: MavId = MavId { system_id: 1, component_id: 1 };

fn world_with(params: ParamStore) -> World {
    World::new(WorldConfig {
        own: ME,
        home: HOME,
        links: vec![LinkProfile::Normal],
        params,
        missions: MissionStore::new(),
    })
}

fn world() -> World {
    world_with(ParamStore::from_embedded().expect("params"))
}

fn send(w: &mut World, msg: MavMessage) -> Vec<Outbound> {
    let mut out = Vec::new();
    let now = w.now();
    w.handle(LinkId(0), Decoded::Message { from: GCS, msg: Box::new(msg) }, now, &mut out);
    out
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

/// The STATUSTEXT lines in `out`, chunks joined.
fn texts(out: &[Outbound]) -> Vec<String> {
    let mut lines: Vec<(u16, String)> = Vec::new();
    for o in out {
        if let Payload::Msg(MavMessage::STATUSTEXT(t)) = &o.payload {
            let chunk = t.text.to_str().unwrap_or("");
            match lines.last_mut() {
                Some((id, line)) if *id == t.id && t.id != 0 => line.push_str(chunk),
                _ => lines.push((t.id, chunk.to_string())),
            }
        }
    }
    lines.into_iter().map(|(_, l)| l).collect()
}

fn echo(out: &[Outbound], name: &str) -> Option<f32> {
    out.iter().find_map(|o| match &o.payload {
        Payload::Msg(MavMessage::PARAM_VALUE(v)) if v.param_id.to_str().ok() == Some(name) => {
            Some(v.param_value)
        }
        _ => None,
    })
}

/// A valid value other than the default: a tenth of the way to the farther bound (integers:
/// one step toward it).
fn other_value(m: &ParamMeta) -> ParamValue {
    let up = m.max - m.default >= m.default - m.min;
    match m.ty {
        ParamType::Int32 => {
            let v = if up { m.default + 1.0 } else { m.default - 1.0 };
            ParamValue::Int32(v as i32)
        }
        ParamType::Real32 => {
            let far = if up { m.max } else { m.min };
            ParamValue::Real32((m.default + (far - m.default) * 0.1) as f32)
        }
    }
}

/// Parameters read at each upload, by the mission service or by the link's signing gate, not
/// part of the vehicle config: their effect is checked through behaviour below (missions) and
/// in `tests/it/signing_world.rs` (MAV_SIGN_CFG applies from the next frame); SYS_FAILURE_EN
/// is read by each MAV_CMD_INJECT_FAILURE (`tests/it/failure_injection.rs`).
const UPLOAD_PARAMS: [&str; 5] =
    ["MIS_ITEMS_MAX", "MIS_DIST_1WP", "MIS_DIST_WPS", "MAV_SIGN_CFG", "SYS_FAILURE_EN"];

#[test]
fn every_parameter_applies_at_once_or_says_when() {
    let metas = ParamStore::from_embedded().expect("params").metas().to_vec();
    let mut counts = [0usize; 4];
    for m in &metas {
        let mut w = world();
        let cfg_before = w.vehicle().config().clone();
        let heli_before = format!("{:?}", w.vehicle().helicopter());
        let v = other_value(m);
        let out = param_set(&mut w, &m.name, v);
        assert_eq!(w.params().get(&m.name), Some(v), "{} stored", m.name);
        assert_eq!(echo(&out, &m.name), Some(encode_value(v).0), "{} echoed", m.name);
        let said = texts(&out).join(" | ");
        let cfg_changed = *w.vehicle().config() != cfg_before;
        match m.apply {
            Apply::Now if UPLOAD_PARAMS.contains(&m.name.as_str()) => {
                assert!(said.is_empty(), "{}: {said}", m.name);
                counts[0] += 1;
            }
            Apply::Now => {
                assert!(cfg_changed, "{} = {v:?} changed nothing the vehicle uses", m.name);
                assert!(said.is_empty(), "{}: {said}", m.name);
                counts[0] += 1;
            }
            Apply::Disarmed => {
                // Disarmed on the ground: at once, the helicopter rebuilt with it.
                assert!(cfg_changed, "{} = {v:?} not applied on the ground", m.name);
                let heli_after = format!("{:?}", w.vehicle().helicopter());
                assert_ne!(heli_after, heli_before, "{}: helicopter not rebuilt", m.name);
                assert!(said.is_empty(), "{}: {said}", m.name);
                counts[1] += 1;
            }
            Apply::Restart => {
                assert!(said.contains("applies after restart"), "{}: {said:?}", m.name);
                counts[2] += 1;
            }
            Apply::Never => {
                assert!(
                    !cfg_changed,
                    "{} is flagged no effect in flight but changed the config",
                    m.name
                );
                assert!(
                    said.contains(&format!("{} stored; no effect in flight", m.name)),
                    "{said:?}"
                );
                counts[3] += 1;
            }
        }
    }
    assert_eq!(counts.iter().sum::<usize>(), metas.len());
    assert!(counts[0] > 20 && counts[1] > 50, "{counts:?}");
}

#[test]
fn a_restart_parameter_is_stored_and_the_answer_says_so() {
    let mut metas = hexpilot::params::metadata().expect("metadata");
    let mut extra = metas[0].clone();
    extra.name = "TEST_REBOOT".into();
    extra.apply = Apply::Restart;
    metas.push(extra.clone());
    let mut w = world_with(ParamStore::new(metas));
    let v = other_value(&extra);
    let out = param_set(&mut w, "TEST_REBOOT", v);
    assert_eq!(w.params().get("TEST_REBOOT"), Some(v));
    assert!(echo(&out, "TEST_REBOOT").is_some());
    assert_eq!(texts(&out), vec!["TEST_REBOOT stored; applies after restart".to_string()]);
}

fn command(w: &mut World, cmd: MavCmd, p: [f32; 7]) -> (Option<MavResult>, Vec<String>) {
    let out = send(w, command_long(cmd, ME, p));
    let ack = out.iter().find_map(|o| match &o.payload {
        Payload::Msg(MavMessage::COMMAND_ACK(a)) => Some(a.result),
        _ => None,
    });
    (ack, texts(&out))
}

fn arm(w: &mut World) -> (Option<MavResult>, Vec<String>) {
    command(w, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
}

fn run_for(w: &mut World, s: u64) {
    let mut out = Vec::new();
    let end = w.now() + SimDuration::from_secs(s);
    while w.now() < end {
        let next = w.now() + SimDuration::from_millis(100);
        w.advance(next, &mut out);
        out.clear();
    }
}

fn real(v: f32) -> ParamValue {
    ParamValue::Real32(v)
}

#[test]
fn battery_minimum_and_arm_check_apply_to_the_next_arm() {
    let mut w = world();
    param_set(&mut w, "BAT1_CAPACITY", real(600.0));
    assert_eq!(arm(&mut w).0, Some(MavResult::MAV_RESULT_ACCEPTED));
    run_for(&mut w, 10);
    let disarm = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let (ack, _) = command(&mut w, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, disarm);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED));
    let left = w.snapshot().battery_remaining_frac();
    assert!(left > 0.15 && left < 0.5, "10 s idling on the ground leaves {left:.2} of 600 mAh");
    param_set(&mut w, "BAT_LOW_THR", real(0.5));
    let (ack, said) = arm(&mut w);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_DENIED));
    assert!(said.iter().any(|t| t.contains("BAT_LOW_THR")), "{said:?}");
    param_set(&mut w, "COM_ARM_CHK", ParamValue::Int32(0));
    assert_eq!(arm(&mut w).0, Some(MavResult::MAV_RESULT_ACCEPTED), "no prearm checks");
}

#[test]
fn takeoff_altitude_set_at_run_time_is_flown() {
    let mut w = world();
    param_set(&mut w, "MIS_TAKEOFF_ALT", real(22.0));
    let nan = f32::NAN;
    let (ack, said) = command(&mut w, MavCmd::MAV_CMD_NAV_TAKEOFF, [nan; 7]);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED), "{said:?}");
    assert_eq!(arm(&mut w).0, Some(MavResult::MAV_RESULT_ACCEPTED));
    run_for(&mut w, 40);
    let alt = -w.vehicle().true_pos_ned_m().z;
    assert!((alt - 22.0).abs() < 1.5, "holding at {alt:.1} m, not MIS_TAKEOFF_ALT 22 m");
}

#[test]
fn a_speed_change_above_mpc_xy_vel_max_is_clipped_to_it() {
    let mut w = world();
    param_set(&mut w, "MPC_XY_VEL_MAX", real(5.0));
    let nan = f32::NAN;
    let (ack, said) =
        command(&mut w, MavCmd::MAV_CMD_DO_CHANGE_SPEED, [1.0, 8.0, -1.0, nan, nan, nan, nan]);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED));
    assert!(said.iter().any(|t| t.contains("clipped to MPC_XY_VEL_MAX 5")), "{said:?}");
}

#[test]
fn airframe_changes_in_flight_wait_for_the_ground() {
    let mut w = world();
    let nan = f32::NAN;
    command(&mut w, MavCmd::MAV_CMD_NAV_TAKEOFF, [nan; 7]);
    assert_eq!(arm(&mut w).0, Some(MavResult::MAV_RESULT_ACCEPTED));
    run_for(&mut w, 20);
    let mass_before = w.vehicle().config().airframe.mass_kg;
    let out = param_set(&mut w, "HELI_MASS", real(180.0));
    assert_eq!(echo(&out, "HELI_MASS"), Some(180.0));
    assert_eq!(texts(&out), vec!["HELI_MASS stored; applies when disarmed on the ground"]);
    assert_eq!(w.vehicle().config().airframe.mass_kg, mass_before, "not in flight");
    let (ack, _) = command(&mut w, MavCmd::MAV_CMD_NAV_LAND, [nan; 7]);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED));
    run_for(&mut w, 60);
    assert!(!w.vehicle().armed(), "landed and disarmed");
    assert_eq!(w.vehicle().config().airframe.mass_kg, 180.0, "applied on the ground");
}

// --- upload limits -------------------------------------------------------------------------

fn waypoint(seq: u16, ned: (f64, f64)) -> MISSION_ITEM_INT_DATA {
    crate::support::waypoint_40m(HOME, seq, ned.0, ned.1)
}

fn mission_ack(out: &[Outbound]) -> Option<MavMissionResult> {
    out.iter().find_map(|o| match &o.payload {
        Payload::Msg(MavMessage::MISSION_ACK(a)) => Some(a.mavtype),
        _ => None,
    })
}

/// Uploads `items` the way a ground station does; returns the MISSION_ACK result.
pub fn upload(w: &mut World, items: &[MISSION_ITEM_INT_DATA]) -> Option<MavMissionResult> {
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
    for item in items {
        if let Some(r) = mission_ack(&out) {
            return Some(r);
        }
        out = send(w, MavMessage::MISSION_ITEM_INT(item.clone()));
    }
    mission_ack(&out)
}

fn line(n: u16, step_m: f64) -> Vec<MISSION_ITEM_INT_DATA> {
    (0..n).map(|i| waypoint(i, (step_m * f64::from(i + 1), 0.0))).collect()
}

#[test]
fn mis_items_max_set_at_run_time_refuses_the_next_long_upload() {
    let mut w = world();
    assert_eq!(upload(&mut w, &line(10, 20.0)), Some(MavMissionResult::MAV_MISSION_ACCEPTED));
    param_set(&mut w, "MIS_ITEMS_MAX", ParamValue::Int32(5));
    assert_eq!(upload(&mut w, &line(10, 20.0)), Some(MavMissionResult::MAV_MISSION_NO_SPACE));
    assert_eq!(w.missions().count(hexpilot::mission::item::MissionKind::Mission), 10, "kept");
    assert_eq!(upload(&mut w, &line(5, 20.0)), Some(MavMissionResult::MAV_MISSION_ACCEPTED));
}

#[test]
fn waypoint_distance_limits_set_at_run_time_refuse_the_next_upload() {
    let mut w = world();
    let far_first = vec![waypoint(0, (1500.0, 0.0))];
    assert_eq!(upload(&mut w, &far_first), Some(MavMissionResult::MAV_MISSION_ACCEPTED));
    param_set(&mut w, "MIS_DIST_1WP", real(1000.0));
    assert_ne!(upload(&mut w, &far_first), Some(MavMissionResult::MAV_MISSION_ACCEPTED));
    let long_leg = vec![waypoint(0, (100.0, 0.0)), waypoint(1, (100.0, 1500.0))];
    assert_eq!(upload(&mut w, &long_leg), Some(MavMissionResult::MAV_MISSION_ACCEPTED));
    param_set(&mut w, "MIS_DIST_WPS", real(1000.0));
    assert_ne!(upload(&mut w, &long_leg), Some(MavMissionResult::MAV_MISSION_ACCEPTED));
}
