//! MAV_CMD_INJECT_FAILURE in simulated time, each case from a mission in flight: the refusal
//! while SYS_FAILURE_EN is 0, every simulated unit's telemetry and reaction (GPS off / stuck /
//! wrong → unhealthy GPS, receiver fix or position, Land; baro; battery monitor; tail rotor →
//! a growing yaw rate; main rotor at 100 m → a hard impact; MAVLink signal → the link stops
//! sending and is restored), the refusal of what is not simulated, and the incident log.

use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::mission::item::{MissionItem, MissionKind, cmd, frame};
use hexpilot::mission::store::MissionStore;
use hexpilot::params::ParamStore;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::Decoded;
use hexpilot::protocol::command::command_long;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::SimDuration;
use hexpilot::vehicle::FlightMode;
use hexpilot::world::outbound::{LinkId, Outbound, Payload};
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::*;
use nalgebra::Vector3;

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };
const GCS: MavId = MavId { system_id: 245, component_id: 190 };
const ME: MavId = MavId { system_id: 1, component_id: 1 };
const GPS_BIT: u32 = 0x20;
const BARO_BIT: u32 = 0x08;
const BATTERY_BIT: u32 = 0x0200_0000;

fn item(seq: u16, command: u16, ned: (f64, f64, f64), p: [f32; 4]) -> MissionItem {
    let g = LocalFrame::new(HOME).to_geo(Vector3::new(ned.0, ned.1, -ned.2));
    MissionItem {
        seq,
        frame: frame::GLOBAL_RELATIVE_ALT,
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
        kind: MissionKind::Mission,
    }
}

/// Takeoff to `alt_m`, a waypoint straight above home held `hold_s`, one 300 m away, land.
fn mission(alt_m: f64, hold_s: f32) -> MissionStore {
    let nan = f32::NAN;
    let items = vec![
        item(0, cmd::NAV_TAKEOFF, (0.0, 0.0, alt_m), [nan; 4]),
        item(1, cmd::NAV_WAYPOINT, (0.0, 0.0, alt_m), [hold_s, 3.0, 0.0, nan]),
        item(2, cmd::NAV_WAYPOINT, (300.0, 0.0, alt_m), [0.0, 3.0, 0.0, nan]),
        item(3, cmd::NAV_LAND, (300.0, 0.0, 0.0), [nan; 4]),
    ];
    let mut s = MissionStore::new();
    s.replace(MissionKind::Mission, items).expect("mission");
    s
}

fn world(missions: MissionStore, failure_en: bool) -> World {
    world_with(missions, failure_en, &[])
}

fn world_with(missions: MissionStore, failure_en: bool, set: &[(&str, f64)]) -> World {
    let mut params = ParamStore::from_embedded().expect("params");
    params.set("SYS_FAILURE_EN", f64::from(u8::from(failure_en))).expect("SYS_FAILURE_EN");
    for (name, value) in set {
        params.set(name, *value).expect("a valid parameter");
    }
    World::new(WorldConfig {
        own: ME,
        home: HOME,
        links: vec![LinkProfile::Normal, LinkProfile::Onboard],
        params,
        missions,
    })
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

fn texts(out: &[Outbound]) -> String {
    out.iter()
        .filter_map(|o| match &o.payload {
            Payload::Msg(MavMessage::STATUSTEXT(t)) => {
                Some(t.text.to_str().unwrap_or("").to_string())
            }
            _ => None,
        })
        .collect::<Vec<_>>()
        .join(" | ")
}

fn inject(w: &mut World, unit: f32, kind: f32, instance: f32) -> (Option<MavResult>, String) {
    let p = [unit, kind, instance, 0.0, 0.0, 0.0, 0.0];
    let out = send(w, command_long(MavCmd::MAV_CMD_INJECT_FAILURE, ME, p));
    (ack_of(&out), texts(&out))
}

/// Advances `secs` and returns what was sent.
fn run(w: &mut World, secs: f64) -> Vec<Outbound> {
    let mut out = Vec::new();
    let end = w.now() + SimDuration::from_secs_f64(secs);
    while w.now() < end {
        let next = w.now() + SimDuration::from_millis(100);
        w.advance(next, &mut out);
    }
    out
}

fn last_sys_status(out: &[Outbound]) -> SYS_STATUS_DATA {
    out.iter()
        .rev()
        .find_map(|o| match &o.payload {
            Payload::Msg(MavMessage::SYS_STATUS(s)) => Some(s.clone()),
            _ => None,
        })
        .expect("a SYS_STATUS")
}

fn last_gps(out: &[Outbound]) -> GPS_RAW_INT_DATA {
    out.iter()
        .rev()
        .find_map(|o| match &o.payload {
            Payload::Msg(MavMessage::GPS_RAW_INT(g)) => Some(g.clone()),
            _ => None,
        })
        .expect("a GPS_RAW_INT")
}

/// Arms and starts the mission, then flies until the vehicle holds above home at `alt_m`.
fn flying(alt_m: f64, failure_en: bool) -> World {
    flying_with(alt_m, failure_en, &[])
}

fn flying_with(alt_m: f64, failure_en: bool, set: &[(&str, f64)]) -> World {
    let mut w = world_with(mission(alt_m, 600.0), failure_en, set);
    let arm = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    send(&mut w, command_long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ME, arm));
    let nan = f32::NAN;
    send(
        &mut w,
        command_long(MavCmd::MAV_CMD_DO_SET_MODE, ME, [1.0, 4.0, 4.0, nan, nan, nan, nan]),
    );
    for _ in 0..600 {
        run(&mut w, 1.0);
        let v = w.vehicle();
        let speed = v.helicopter().true_state().vel_ned_mps.norm();
        if v.mode() == FlightMode::Mission
            && (-v.true_pos_ned_m().z - alt_m).abs() < 1.0
            && speed < 0.3
        {
            return w;
        }
    }
    panic!("never reached the hover at {alt_m} m in the mission");
}

#[test]
fn injection_is_refused_while_sys_failure_en_is_0() {
    let mut w = flying(30.0, false);
    let (ack, text) = inject(&mut w, 4.0, 1.0, 0.0);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_DENIED));
    assert!(text.contains("SYS_FAILURE_EN"), "{text}");
    assert!(w.vehicle().failures().gps.is_none());
}

#[test]
fn what_is_not_simulated_is_unsupported_and_named() {
    let mut w = flying(30.0, true);
    let (ack, text) = inject(&mut w, 0.0, 1.0, 0.0);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_UNSUPPORTED));
    assert!(text.contains("gyro off"), "{text}");
    let (ack, text) = inject(&mut w, 4.0, 8.0, 0.0);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_UNSUPPORTED));
    assert!(text.contains("GPS drift"), "{text}");
    let (ack, _) = inject(&mut w, 101.0, 1.0, 7.0);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_UNSUPPORTED), "there is no motor 7");
    assert!(!w.vehicle().failures().any());
}

#[test]
fn gps_off_makes_the_gps_unhealthy_and_lands_without_position_control() {
    let mut w = flying(30.0, true);
    let before = last_sys_status(&run(&mut w, 2.0));
    assert_ne!(before.onboard_control_sensors_health.bits() & GPS_BIT, 0);
    let (ack, text) = inject(&mut w, 4.0, 1.0, 0.0);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED));
    assert!(text.contains("CMD_INJECT_FAILURE, GPS off"), "{text}");
    let out = run(&mut w, 3.0);
    assert_eq!(last_sys_status(&out).onboard_control_sensors_health.bits() & GPS_BIT, 0);
    assert_eq!(last_gps(&out).fix_type, GpsFixType::GPS_FIX_TYPE_NO_FIX);
    assert!(texts(&out).contains("no valid position estimate"), "{}", texts(&out));
    assert_eq!(w.vehicle().mode(), FlightMode::Land);
    // Descends without position control: the estimate stays where the fix was lost while
    // the wind moves the vehicle; it reaches the ground.
    let frozen = w.vehicle().pos_ned_m();
    let mut landed = false;
    for _ in 0..120 {
        run(&mut w, 1.0);
        if w.vehicle().helicopter().on_ground() {
            landed = true;
            break;
        }
    }
    assert!(landed, "still in the air at {:?}", w.vehicle().true_pos_ned_m());
    let est = w.vehicle().pos_ned_m();
    assert!((est.xy() - frozen.xy()).norm() < 1e-9, "the horizontal estimate is held");
    let drift = (w.vehicle().true_pos_ned_m().xy() - frozen.xy()).norm();
    assert!(drift > 1.0, "drifted {drift} m with the wind");
    let (ack, _) = inject(&mut w, 4.0, 0.0, 0.0);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED));
    let out = run(&mut w, 2.0);
    assert_ne!(last_sys_status(&out).onboard_control_sensors_health.bits() & GPS_BIT, 0);
    assert_eq!(last_gps(&out).fix_type, GpsFixType::GPS_FIX_TYPE_3D_FIX);
    let log: Vec<String> = w.vehicle().incidents().map(|i| i.text.clone()).collect();
    assert!(log.iter().any(|t| t == "CMD_INJECT_FAILURE, GPS off"), "{log:?}");
    assert!(log.iter().any(|t| t == "CMD_INJECT_FAILURE, GPS ok"), "{log:?}");
}

#[test]
fn gps_stuck_freezes_the_receiver_and_gps_wrong_moves_it() {
    let mut w = flying(30.0, true);
    inject(&mut w, 4.0, 2.0, 0.0);
    let a = last_gps(&run(&mut w, 1.0));
    let b = last_gps(&run(&mut w, 5.0));
    assert_eq!(b.fix_type, GpsFixType::GPS_FIX_TYPE_3D_FIX, "a stuck receiver keeps its fix");
    assert_eq!((a.lat, a.lon), (b.lat, b.lon), "stuck");
    assert_eq!(w.vehicle().mode(), FlightMode::Land);

    let mut w = flying(30.0, true);
    inject(&mut w, 4.0, 4.0, 0.0);
    let out = run(&mut w, 2.0);
    let g = last_gps(&out);
    let truth = LocalFrame::new(HOME).to_geo(w.vehicle().true_pos_ned_m());
    let north_m = (f64::from(g.lat) * 1e-7 - truth.lat_deg) * 111_000.0;
    assert!((north_m - 100.0).abs() < 10.0, "wrong by {north_m} m north");
    assert_eq!(last_sys_status(&out).onboard_control_sensors_health.bits() & GPS_BIT, 0);
    assert_eq!(w.vehicle().mode(), FlightMode::Land);
}

#[test]
fn baro_off_is_unhealthy_and_the_mission_goes_on() {
    let mut w = flying(30.0, true);
    let (ack, text) = inject(&mut w, 3.0, 1.0, 0.0);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED));
    assert!(text.contains("baro off"), "{text}");
    let s = last_sys_status(&run(&mut w, 3.0));
    assert_eq!(s.onboard_control_sensors_health.bits() & BARO_BIT, 0);
    assert_ne!(s.onboard_control_sensors_health.bits() & GPS_BIT, 0);
    assert_eq!(w.vehicle().mode(), FlightMode::Mission);
}

#[test]
fn battery_off_reads_nothing_and_wrong_reads_low() {
    let mut w = flying(30.0, true);
    let ok = last_sys_status(&run(&mut w, 2.0));
    inject(&mut w, 100.0, 4.0, 0.0);
    let wrong = last_sys_status(&run(&mut w, 2.0));
    let ratio = f64::from(wrong.voltage_battery) / f64::from(ok.voltage_battery);
    assert!((ratio - 0.8).abs() < 0.02, "wrong voltage ratio {ratio}");
    assert_ne!(wrong.onboard_control_sensors_health.bits() & BATTERY_BIT, 0, "undetected");
    inject(&mut w, 100.0, 1.0, 0.0);
    let out = run(&mut w, 3.0);
    let off = last_sys_status(&out);
    assert_eq!((off.voltage_battery, off.battery_remaining), (u16::MAX, -1));
    assert_eq!(off.onboard_control_sensors_health.bits() & BATTERY_BIT, 0);
    let bat = out.iter().rev().find_map(|o| match &o.payload {
        Payload::Msg(MavMessage::BATTERY_STATUS(b)) => Some(b.clone()),
        _ => None,
    });
    let bat = bat.expect("a BATTERY_STATUS");
    assert_eq!((bat.voltages[0], bat.battery_remaining), (u16::MAX, -1));
    inject(&mut w, 100.0, 0.0, 0.0);
    let back = last_sys_status(&run(&mut w, 2.0));
    assert!(back.voltage_battery > 1000 && back.battery_remaining > 0);
}

#[test]
fn a_wrong_battery_reading_fools_the_battery_failsafe_as_a_real_one_would() {
    // Full pack, low level at 50 %: only the wrong monitor (50 % of the charge) is under it.
    let mut w = flying_with(30.0, true, &[("BAT_LOW_THR", 0.5)]);
    let before = texts(&run(&mut w, 3.0));
    assert!(!before.contains("Low battery level"), "{before}");
    inject(&mut w, 100.0, 4.0, 0.0);
    let out = run(&mut w, 3.0);
    assert!(texts(&out).contains("Low battery level, return advised"), "{}", texts(&out));
    let bat = out.iter().rev().find_map(|o| match &o.payload {
        Payload::Msg(MavMessage::BATTERY_STATUS(b)) => Some(b.clone()),
        _ => None,
    });
    let bat = bat.expect("a BATTERY_STATUS");
    assert_eq!(bat.charge_state, MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_LOW);
    assert!(w.vehicle().battery().remaining_frac(&w.vehicle().config().battery) > 0.9);
}

#[test]
fn tail_rotor_off_spins_the_airframe_faster_and_faster() {
    let mut w = flying(60.0, true);
    let (ack, text) = inject(&mut w, 101.0, 1.0, 2.0);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED));
    assert!(text.contains("tail rotor"), "{text}");
    let mut rates = Vec::new();
    for _ in 0..6 {
        run(&mut w, 0.5);
        rates.push(w.vehicle().helicopter().true_state().rate_frd_radps.z.abs());
    }
    assert!(rates[1] > rates[0] && rates[3] > rates[1], "yaw rate grows: {rates:?}");
    assert!(rates[5] > 1.0, "spinning at {} rad/s after 3 s", rates[5]);
}

#[test]
fn main_rotor_off_at_100_m_hovering_falls_and_does_not_land_softly() {
    let mut w = flying(100.0, true);
    let (ack, text) = inject(&mut w, 101.0, 1.0, 1.0);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED));
    assert!(text.contains("main rotor"), "{text}");
    let mut impact_mps = 0.0;
    let mut t_s = 0.0;
    while t_s < 60.0 && !w.vehicle().helicopter().on_ground() {
        impact_mps = w.vehicle().helicopter().true_state().vel_ned_mps.z;
        run(&mut w, 0.1);
        t_s += 0.1;
    }
    assert!(w.vehicle().helicopter().on_ground(), "still falling after {t_s} s");
    // No autorotation in the model: the rotor spools down and the fall is nearly free.
    assert!(impact_mps > 15.0, "hit the ground at {impact_mps} m/s after {t_s} s");
    assert!(t_s < 10.0, "a 100 m fall took {t_s} s");
}

#[test]
fn mavlink_signal_off_stops_sending_on_that_link_and_ok_restores_it() {
    let mut w = flying(30.0, true);
    let (ack, _) = inject(&mut w, 105.0, 1.0, 2.0);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED), "the OFF is still answered");
    run(&mut w, 0.1);
    assert!(w.sends_on(LinkId(0)) && !w.sends_on(LinkId(1)), "instance 2 is the second link");
    let (ack, _) = inject(&mut w, 105.0, 0.0, 2.0);
    assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED));
    assert!(w.sends_on(LinkId(1)), "restored at once, so its ACK goes out");
    inject(&mut w, 105.0, 1.0, 0.0);
    run(&mut w, 0.1);
    assert!(!w.sends_on(LinkId(0)) && !w.sends_on(LinkId(1)), "instance 0 is every link");
    assert_eq!(w.vehicle().mode(), FlightMode::Mission, "flying on");
    inject(&mut w, 105.0, 0.0, 0.0);
    assert!(w.sends_on(LinkId(0)) && w.sends_on(LinkId(1)));
}

#[test]
fn two_runs_with_failures_are_identical() {
    let track = || {
        let mut w = flying(30.0, true);
        inject(&mut w, 4.0, 1.0, 0.0);
        run(&mut w, 20.0);
        w.vehicle().true_pos_ned_m()
    };
    assert_eq!(track(), track());
}

#[test]
fn arming_without_a_position_estimate_is_denied() {
    let mut w = world(mission(30.0, 0.0), true);
    run(&mut w, 1.0);
    inject(&mut w, 4.0, 1.0, 0.0);
    let arm = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let out = send(&mut w, command_long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ME, arm));
    assert_eq!(ack_of(&out), Some(MavResult::MAV_RESULT_DENIED));
    assert!(texts(&out).contains("no valid position estimate"), "{}", texts(&out));
    inject(&mut w, 4.0, 0.0, 0.0);
    let out = send(&mut w, command_long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ME, arm));
    assert_eq!(ack_of(&out), Some(MavResult::MAV_RESULT_ACCEPTED), "{}", texts(&out));
}
