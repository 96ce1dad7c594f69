//! The battery, data-link and geofence failsafes in simulated time, each from a flying
//! mission: the battery drains by the rotor power (hover costs more than cruise); the low,
//! critical and emergency levels act once each as COM_LOW_BAT_ACT asks; a ground station that
//! stops heart-beating for COM_DL_LOSS_T triggers NAV_DLL_ACT and the mode stays after the
//! link returns; a wind drift past GF_MAX_HOR_DIST triggers GF_ACTION, as does an exclusion
//! zone entered.

use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::mission::item::{MissionItem, MissionKind, cmd, frame};
use hexpilot::mission::store::MissionStore;
use hexpilot::params::ParamStore;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::Decoded;
use hexpilot::protocol::command::command_long;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::{SimDuration, SimTime};
use hexpilot::vehicle::config::VehicleConfig;
use hexpilot::vehicle::failsafe::{FailsafeAction, FailsafeCause};
use hexpilot::vehicle::{FlightMode, LandedState, Vehicle, VehicleEvent};
use hexpilot::world::outbound::LinkId;
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::*;
use nalgebra::Vector3;

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };
const GCS: MavId = MavId { system_id: 245, component_id: 190 };
const ME: MavId = MavId { system_id: 1, component_id: 1 };
const NAN: f32 = f32::NAN;

fn item(seq: u16, command: u16, ned: (f64, f64, f64), p1: f32) -> MissionItem {
    let g = LocalFrame::new(HOME).to_geo(Vector3::new(ned.0, ned.1, -ned.2));
    MissionItem {
        seq,
        frame: frame::GLOBAL_RELATIVE_ALT,
        command,
        current: seq == 0,
        autocontinue: true,
        param1: p1,
        param2: NAN,
        param3: NAN,
        param4: NAN,
        x: (g.lat_deg * 1e7).round() as i32,
        y: (g.lon_deg * 1e7).round() as i32,
        z: ned.2 as f32,
        kind: MissionKind::Mission,
    }
}

/// Take off over home, fly `north_m` north at 40 m, loiter there for `loiter_s`.
fn out_and_loiter(north_m: f64, loiter_s: f32) -> MissionStore {
    let mut m = MissionStore::new();
    let items = vec![
        item(0, cmd::NAV_TAKEOFF, (0.0, 0.0, 40.0), NAN),
        item(1, cmd::NAV_WAYPOINT, (north_m, 0.0, 40.0), 0.0),
        item(2, cmd::NAV_LOITER_TIME, (north_m, 0.0, 40.0), loiter_s),
    ];
    m.replace(MissionKind::Mission, items).expect("mission");
    m
}

fn params(set: &[(&str, f64)]) -> ParamStore {
    let mut p = ParamStore::from_embedded().expect("params");
    for (name, value) in set {
        p.set(name, *value).expect("in range");
    }
    p
}

/// A vehicle flying `missions` from home (Mission, then armed) with `set` parameters.
fn flying(set: &[(&str, f64)], missions: &MissionStore) -> (Vehicle, SimTime) {
    flying_with(VehicleConfig::from_params(&params(set)), missions)
}

fn flying_with(cfg: VehicleConfig, missions: &MissionStore) -> (Vehicle, SimTime) {
    let mut v = Vehicle::new(cfg, HOME);
    v.set_mode(FlightMode::Mission, missions, SimTime::ZERO).expect("mission mode");
    v.arm(false, missions, SimTime::ZERO).expect("arm");
    (v, SimTime::ZERO)
}

/// Ticks `v` for `secs` from `t`, calling `each` after every tick; returns the texts said.
fn run(
    v: &mut Vehicle,
    missions: &MissionStore,
    t: &mut SimTime,
    secs: f64,
    mut each: impl FnMut(&Vehicle),
) -> Vec<String> {
    let end = *t + SimDuration::from_secs_f64(secs);
    let mut said = Vec::new();
    while *t < end {
        *t += hexpilot::vehicle::LOGIC_TICK;
        for e in v.tick(*t, missions) {
            if let VehicleEvent::Said(_, s) = e {
                said.push(s);
            }
        }
        each(v);
    }
    said
}

fn count(said: &[String], text: &str) -> usize {
    said.iter().filter(|s| s.contains(text)).count()
}

#[test]
fn battery_drains_faster_in_hover_than_in_cruise() {
    let missions = out_and_loiter(1500.0, 60.0);
    // Calm air (in wind, hovering is flying through the air too: translational lift), and
    // cruise at 10 m/s (faster, the drag the model applies costs more than the lift saves).
    let set = [("BAT1_CAPACITY", 500_000.0), ("HSIM_DIST_ON", 0.0), ("HEX_VS_MAX", 10.0)];
    let (mut v, mut t) = flying(&set, &missions);
    let (mut cruise, mut hover) = (Vec::new(), Vec::new());
    run(&mut v, &missions, &mut t, 260.0, |v| {
        let vel = v.helicopter().true_state().vel_ned_mps;
        let up_m = -v.true_pos_ned_m().z;
        if up_m < 35.0 || vel.z.abs() > 0.3 {
            return;
        }
        let current_a = v.battery().current_a();
        if vel.xy().norm() > 9.0 {
            cruise.push(current_a);
        } else if vel.xy().norm() < 0.3 && v.true_pos_ned_m().x > 1400.0 {
            hover.push(current_a);
        }
    });
    assert!(cruise.len() > 1000 && hover.len() > 1000, "{} {}", cruise.len(), hover.len());
    let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
    let (c, h) = (mean(&cruise), mean(&hover));
    assert!(h > 1.1 * c, "hover {h:.0} A should cost clearly more than cruise {c:.0} A");
    let snap_frac = v.battery().remaining_frac(&v.config().battery);
    assert!(snap_frac < 1.0 && snap_frac > 0.5, "{snap_frac}");
}

#[test]
fn each_battery_level_acts_once_as_com_low_bat_act_asks() {
    let missions = out_and_loiter(400.0, 600.0);
    let set = [("BAT1_CAPACITY", 12_000.0), ("COM_LOW_BAT_ACT", 3.0)];
    let (mut v, mut t) = flying(&set, &missions);
    let mut modes = Vec::new();
    let said = run(&mut v, &missions, &mut t, 200.0, |v| {
        if modes.last() != Some(&v.mode()) {
            modes.push(v.mode());
        }
    });
    assert_eq!(count(&said, "Low battery level, return advised"), 1, "{said:?}");
    assert_eq!(count(&said, "Critical battery level: switching to Return"), 1, "{said:?}");
    assert_eq!(count(&said, "Emergency battery level: switching to Land"), 1, "{said:?}");
    let tail: Vec<_> = modes.iter().skip_while(|m| **m == FlightMode::Mission).collect();
    assert_eq!(tail, [&FlightMode::Return, &FlightMode::Land], "{modes:?}");
    assert!(!v.armed(), "landed and disarmed");
    assert_eq!(v.landed_state(), LandedState::OnGround);
    let causes: Vec<_> = v.incidents().filter_map(|i| i.cause).collect();
    use FailsafeCause::*;
    assert_eq!(causes, [BatteryLow, BatteryCritical, BatteryEmergency]);
}

#[test]
fn warning_only_keeps_flying_the_mission_and_arming_is_refused_when_low() {
    let missions = out_and_loiter(200.0, 600.0);
    let set = [("BAT1_CAPACITY", 6_000.0), ("COM_LOW_BAT_ACT", 0.0)];
    let (mut v, mut t) = flying(&set, &missions);
    let said = run(&mut v, &missions, &mut t, 80.0, |_| {});
    assert_eq!(count(&said, "Low battery level, return advised"), 1, "{said:?}");
    assert_eq!(count(&said, "Critical battery level, land now"), 1, "{said:?}");
    assert_eq!(count(&said, "Emergency battery level, land immediately"), 1, "{said:?}");
    assert_eq!(v.mode(), FlightMode::Mission, "warnings change no mode");
    assert!(v.incidents().all(|i| i.action == Some(FailsafeAction::Warn)));
    v.set_mode(FlightMode::Land, &missions, t).expect("land");
    run(&mut v, &missions, &mut t, 60.0, |_| {});
    assert!(!v.armed());
    let refused = v.arm(false, &missions, t).expect_err("low battery refuses arming");
    assert!(refused.0.contains("BAT_LOW_THR"), "{refused}");
}

fn world(set: &[(&str, f64)], missions: MissionStore) -> World {
    World::new(WorldConfig {
        own: ME,
        home: HOME,
        links: vec![LinkProfile::Normal],
        params: params(set),
        missions,
    })
}

fn send(w: &mut World, msg: MavMessage) {
    let mut out = Vec::new();
    let now = w.now();
    w.handle(LinkId(0), Decoded::Message { from: GCS, msg: Box::new(msg) }, now, &mut out);
}

fn gcs_heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// Advances `w` by `secs`, heart-beating at 1 Hz while `beating`.
fn fly_world(w: &mut World, secs: f64, beating: bool) {
    let end = w.now() + SimDuration::from_secs_f64(secs);
    while w.now() < end {
        if beating {
            send(w, gcs_heartbeat());
        }
        let next = w.now() + SimDuration::from_secs(1);
        w.advance(next, &mut Vec::new());
    }
}

#[test]
fn link_loss_returns_and_the_mode_stays_after_the_link_comes_back() {
    let set = [("NAV_DLL_ACT", 2.0), ("COM_DL_LOSS_T", 5.0)];
    let mut w = world(&set, out_and_loiter(300.0, 600.0));
    send(&mut w, gcs_heartbeat());
    let arm = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    send(&mut w, command_long(MavCmd::MAV_CMD_MISSION_START, ME, [0.0; 7]));
    send(&mut w, command_long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ME, arm));
    fly_world(&mut w, 40.0, true);
    assert_eq!(w.snapshot().mode(), FlightMode::Mission, "flying the mission with the link");
    // Silence (the last HEARTBEAT was 1 s ago): COM_DL_LOSS_T after it, Return.
    fly_world(&mut w, 3.0, false);
    assert_eq!(w.snapshot().mode(), FlightMode::Mission, "not yet COM_DL_LOSS_T");
    fly_world(&mut w, 3.0, false);
    assert_eq!(w.snapshot().mode(), FlightMode::Return);
    assert!(w.vehicle().failsafe_active(FailsafeCause::DataLinkLost));
    // The link returns: the cause clears, Return stays until a client changes mode.
    fly_world(&mut w, 5.0, true);
    assert!(!w.vehicle().failsafe_active(FailsafeCause::DataLinkLost));
    assert_eq!(w.snapshot().mode(), FlightMode::Return, "the failsafe's mode stays");
    let texts: Vec<_> = w.vehicle().incidents().map(|i| i.text.clone()).collect();
    assert_eq!(texts, ["GCS connection loss: switching to Return"]);
    fly_world(&mut w, 120.0, true);
    assert!(!w.snapshot().armed(), "returned home, landed and disarmed");
    assert!(w.vehicle().true_pos_ned_m().xy().norm() < 5.0);
}

#[test]
fn no_ground_station_heard_means_no_link_check() {
    let set = [("NAV_DLL_ACT", 3.0), ("COM_DL_LOSS_T", 5.0)];
    let mut w = world(&set, out_and_loiter(300.0, 600.0));
    let arm = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    send(&mut w, command_long(MavCmd::MAV_CMD_MISSION_START, ME, [0.0; 7]));
    send(&mut w, command_long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ME, arm));
    fly_world(&mut w, 60.0, false);
    assert_eq!(w.snapshot().mode(), FlightMode::Mission);
    assert_eq!(w.vehicle().incidents().count(), 0);
}

#[test]
fn a_wind_drift_past_gf_max_hor_dist_triggers_gf_action() {
    let missions = out_and_loiter(60.0, 600.0);
    let mut cfg =
        VehicleConfig::from_params(&params(&[("GF_MAX_HOR_DIST", 120.0), ("GF_ACTION", 5.0)]));
    // A gale from the south the helicopter cannot stand against: it drifts north.
    cfg.physics.wind_speed_mps = 40.0;
    cfg.physics.wind_from_rad = std::f64::consts::PI;
    cfg.physics.gust_std_mps = 0.0;
    let (mut v, mut t) = flying_with(cfg, &missions);
    let mut max_north_m: f64 = 0.0;
    let said = run(&mut v, &missions, &mut t, 240.0, |v| {
        max_north_m = max_north_m.max(v.true_pos_ned_m().x);
    });
    assert!(max_north_m > 118.0, "drifted {max_north_m:.1} m only");
    assert_eq!(count(&said, "Geofence exceeded max horizontal distance"), 1, "acts once: {said:?}");
    assert!(
        said.iter().any(|s| s.contains("(GF_MAX_HOR_DIST 120 m): switching to Land")),
        "{said:?}"
    );
    assert_eq!(
        v.incidents().filter_map(|i| i.cause).collect::<Vec<_>>(),
        [FailsafeCause::GeofenceBreach]
    );
    assert!(!v.armed(), "landed where it was and disarmed");
}

#[test]
fn a_higher_priority_failsafe_is_not_undone_by_a_lower_one() {
    let missions = out_and_loiter(300.0, 600.0);
    let set = [("GF_MAX_VER_DIST", 30.0), ("GF_ACTION", 5.0)];
    let (mut v, mut t) = flying(&set, &missions);
    let said = run(&mut v, &missions, &mut t, 30.0, |_| {});
    assert!(
        said.iter().any(|s| s.starts_with("Geofence exceeded max vertical distance")),
        "{said:?}"
    );
    assert_eq!(v.mode(), FlightMode::Land);
    let mut ev = Vec::new();
    let cause = FailsafeCause::Traffic;
    v.raise_failsafe(
        cause,
        FailsafeAction::Hold,
        "traffic: switching to Hold",
        &missions,
        t,
        &mut ev,
    );
    assert_eq!(v.mode(), FlightMode::Land, "Hold is less severe than Land");
    assert!(format!("{ev:?}").contains("Failsafe warning: traffic"), "{ev:?}");
}

#[test]
fn an_action_number_px4_does_not_list_is_refused_with_the_list() {
    let mut p = ParamStore::from_embedded().expect("params");
    let err = p.set("NAV_DLL_ACT", 4.0).expect_err("4 is not a NAV_DLL_ACT action");
    assert!(err.to_string().contains("not one of 0, 1, 2, 3, 5, 6"), "{err}");
    assert_eq!(p.get_f64("NAV_DLL_ACT"), Some(0.0), "unchanged");
    p.set("NAV_DLL_ACT", 5.0).expect("Terminate is listed");
    assert!(p.set("GF_ACTION", 6.0).is_err());
    assert!(p.set("COM_LOW_BAT_ACT", 3.0).is_ok());
}
