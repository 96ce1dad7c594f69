//! ADS-B traffic avoidance in simulated time: an intruder crossing the route of a flying
//! mission is kept at NAV_TRAFF_A_HOR / NAV_TRAFF_A_VER at every physics step (true positions of
//! both), while without avoidance the same crossing comes closer; ADSB_VEHICLE through
//! `World::handle` is tracked, says PX4's traffic alert and replans; a target on top of the
//! vehicle takes NAV_TRAFF_AVOID's action and is logged as an incident.

use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::mav::units::{deg_to_e7, m_to_mm};
use hexpilot::mission::item::{MissionItem, MissionKind, cmd, frame};
use hexpilot::mission::store::MissionStore;
use hexpilot::params::ParamStore;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::Decoded;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::{SimDuration, SimTime};
use hexpilot::vehicle::config::VehicleConfig;
use hexpilot::vehicle::failsafe::{FailsafeAction, FailsafeCause};
use hexpilot::vehicle::traffic::{TrafficConfig, TrafficReport, separated};
use hexpilot::vehicle::{FlightMode, Vehicle};
use hexpilot::world::outbound::{LinkId, Outbound, Payload};
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::*;
use nalgebra::Vector3;

const HOME: GeoPoint = GeoPoint { lat_deg: 47.397742, lon_deg: 8.545594, alt_amsl_m: 488.0 };
const ALT_M: f64 = 30.0;

fn item(seq: u16, command: u16, ned: (f64, f64, f64)) -> MissionItem {
    let g = LocalFrame::new(HOME).to_geo(Vector3::new(ned.0, ned.1, 0.0));
    let nan = f32::NAN;
    MissionItem {
        seq,
        frame: frame::GLOBAL_RELATIVE_ALT,
        command,
        current: seq == 0,
        autocontinue: true,
        param1: 0.0,
        param2: 0.0,
        param3: 0.0,
        param4: nan,
        x: deg_to_e7(g.lat_deg),
        y: deg_to_e7(g.lon_deg),
        z: ned.2 as f32,
        kind: MissionKind::Mission,
    }
}

/// Take off to 30 m, fly 400 m north, land there.
fn missions() -> MissionStore {
    let mut s = MissionStore::new();
    let items = vec![
        item(0, cmd::NAV_TAKEOFF, (0.0, 0.0, ALT_M)),
        item(1, cmd::NAV_WAYPOINT, (400.0, 0.0, ALT_M)),
        item(2, cmd::NAV_LAND, (400.0, 0.0, 0.0)),
    ];
    s.replace(MissionKind::Mission, items).expect("mission");
    s
}

fn params(avoid: i32) -> ParamStore {
    let mut p = ParamStore::from_embedded().expect("params");
    p.set("NAV_TRAFF_AVOID", f64::from(avoid)).expect("NAV_TRAFF_AVOID");
    p.set("NAV_TRAFF_A_HOR", 30.0).expect("NAV_TRAFF_A_HOR");
    p.set("NAV_TRAFF_A_VER", 15.0).expect("NAV_TRAFF_A_VER");
    p.set("NAV_TRAFF_COLL_T", 40.0).expect("NAV_TRAFF_COLL_T");
    p
}

/// The intruder: from (250 N, 60 E) at 30 m when it appears, flying west at 4 m/s, so that it
/// crosses the route just when the vehicle gets there.
struct Intruder {
    appears: SimTime,
}

impl Intruder {
    const VEL: Vector3<f64> = Vector3::new(0.0, -4.0, 0.0);

    fn pos(&self, t: SimTime) -> Vector3<f64> {
        let dt = t.as_secs_f64() - self.appears.as_secs_f64();
        Vector3::new(250.0, 60.0, -ALT_M) + Self::VEL * dt
    }

    fn report(&self, t: SimTime) -> TrafficReport {
        TrafficReport {
            icao: 0xA1B2C3,
            callsign: "INTRUDR".into(),
            pos_ned_m: self.pos(t),
            alt_known: true,
            vel_ned_mps: Self::VEL,
        }
    }
}

/// Flies the mission with NAV_TRAFF_AVOID = `avoid`, ticking the vehicle once per physics step;
/// returns the closest approach seen (horizontal m when inside the vertical distance), whether
/// the vehicle was ever inside the cylinder, and the vehicle.
fn fly_crossing(avoid: i32) -> (f64, bool, Vehicle) {
    let missions = missions();
    let cfg = VehicleConfig::from_params(&params(avoid));
    let traffic = cfg.traffic;
    let step = SimDuration(cfg.physics.physics_step_us());
    let mut v = Vehicle::new(cfg, HOME);
    v.set_mode(FlightMode::Mission, &missions, SimTime::ZERO).expect("mission mode");
    v.arm(false, &missions, SimTime::ZERO).expect("arm");
    let mut t = SimTime::ZERO;
    // Climb and head north first: the intruder appears while the mission is flown.
    while v.true_pos_ned_m().x < 40.0 {
        t += step;
        v.tick(t, &missions);
        assert!(t.as_secs_f64() < 120.0, "never got going north");
    }
    let intruder = Intruder { appears: t };
    let mut next_report = t;
    let (mut closest_m, mut inside) = (f64::INFINITY, false);
    let end = t + SimDuration::from_secs(120);
    while t < end && v.armed() {
        if t >= next_report {
            v.traffic_report(intruder.report(t), t);
            next_report = t + SimDuration::from_secs(1);
        }
        t += step;
        v.tick(t, &missions);
        let (me, it) = (v.true_pos_ned_m(), intruder.pos(t));
        inside |= !separated(&traffic, me, it, true);
        if (me.z - it.z).abs() < traffic.ver_m {
            closest_m = closest_m.min((me.x - it.x).hypot(me.y - it.y));
        }
    }
    eprintln!(
        "DEBUG avoid={avoid} closest={closest_m:.1} t={:.1} end={:?} inc={:?}",
        t.as_secs_f64(),
        v.true_pos_ned_m(),
        v.incidents().map(|i| (i.at.as_secs_f64(), i.text.clone())).collect::<Vec<_>>()
    );
    (closest_m, inside, v)
}

#[test]
fn a_crossing_intruder_is_kept_at_the_configured_distance_at_every_physics_step() {
    let (closest_m, inside, v) = fly_crossing(1);
    assert!(!inside, "inside the traffic cylinder (closest {closest_m:.1} m)");
    let texts: Vec<&str> = v.incidents().map(|i| i.text.as_str()).collect();
    assert!(
        texts.iter().any(|t| t.starts_with("Traffic alert - ICAO Address 10597059!")
            && t.ends_with("replanning around it")),
        "{texts:?}"
    );
    assert!(!v.failsafe_active(FailsafeCause::Traffic));
    assert!(!v.armed(), "the mission ended landed and disarmed");
    let end = v.true_pos_ned_m();
    assert!((end.x - 400.0).hypot(end.y) < 5.0, "landed at the last item: {end:?}");
}

#[test]
fn without_avoidance_the_same_crossing_comes_closer_than_the_distance() {
    let (closest_m, inside, v) = fly_crossing(0);
    assert!(inside, "the scenario must be a real conflict (closest {closest_m:.1} m)");
    assert_eq!(v.incidents().count(), 0, "NAV_TRAFF_AVOID 0 ignores traffic");
    assert!(v.traffic_targets().is_empty());
}

const ME: MavId = MavId { system_id: 1, component_id: 1 };
const ADSB: MavId = MavId { system_id: 1, component_id: 156 };

fn adsb(
    icao: u32,
    ned: Vector3<f64>,
    heading_cdeg: u16,
    speed_cmps: u16,
    flags: AdsbFlags,
) -> Decoded {
    let g = LocalFrame::new(HOME).to_geo(ned);
    let msg = MavMessage::ADSB_VEHICLE(ADSB_VEHICLE_DATA {
        ICAO_address: icao,
        lat: deg_to_e7(g.lat_deg),
        lon: deg_to_e7(g.lon_deg),
        altitude: m_to_mm(g.alt_amsl_m),
        heading: heading_cdeg,
        hor_velocity: speed_cmps,
        ver_velocity: 0,
        flags,
        squawk: 1200,
        altitude_type: AdsbAltitudeType::ADSB_ALTITUDE_TYPE_GEOMETRIC,
        callsign: "TEST1".into(),
        emitter_type: AdsbEmitterType::ADSB_EMITTER_TYPE_LIGHT,
        tslc: 1,
    });
    Decoded::Message { from: ADSB, msg: Box::new(msg) }
}

fn all_flags() -> AdsbFlags {
    AdsbFlags::ADSB_FLAGS_VALID_COORDS
        | AdsbFlags::ADSB_FLAGS_VALID_ALTITUDE
        | AdsbFlags::ADSB_FLAGS_VALID_HEADING
        | AdsbFlags::ADSB_FLAGS_VALID_VELOCITY
}

fn texts(out: &[Outbound]) -> Vec<String> {
    out.iter()
        .filter_map(|o| match &o.payload {
            Payload::Msg(MavMessage::STATUSTEXT(s)) => {
                Some(s.text.to_str().unwrap_or("").to_string())
            }
            _ => None,
        })
        .collect()
}

fn world(avoid: i32) -> World {
    World::new(WorldConfig {
        own: ME,
        home: HOME,
        links: vec![LinkProfile::Normal],
        params: params(avoid),
        missions: missions(),
    })
}

fn command(w: &mut World, cmd: MavCmd, p: [f32; 7]) {
    let msg = hexpilot::protocol::command::command_long(cmd, ME, p);
    let from = MavId { system_id: 255, component_id: 190 };
    let mut out = Vec::new();
    w.handle(LinkId(0), Decoded::Message { from, msg: Box::new(msg) }, w.now(), &mut out);
}

/// Starts the mission (arm, then Mission) and flies until 40 m north.
fn flying(avoid: i32) -> World {
    let mut w = world(avoid);
    let nan = f32::NAN;
    command(&mut w, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, nan, nan, nan, nan, nan]);
    command(&mut w, MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 4.0, 4.0, nan, nan, nan, nan]);
    let mut out = Vec::new();
    while w.vehicle().true_pos_ned_m().x < 40.0 {
        let t = w.now() + SimDuration::from_millis(100);
        w.advance(t, &mut out);
        assert!(t.as_secs_f64() < 120.0, "never got going north");
    }
    w
}

#[test]
fn adsb_vehicle_through_the_world_is_tracked_alerted_and_replanned_around() {
    let mut w = flying(1);
    assert_eq!(w.vehicle().mode(), FlightMode::Mission);
    let mut out = Vec::new();
    let now = w.now();
    w.handle(
        LinkId(0),
        adsb(77, Vector3::new(250.0, 60.0, -ALT_M), 27000, 400, all_flags()),
        now,
        &mut out,
    );
    let t = w.vehicle().traffic_targets().first().cloned().expect("tracked");
    assert!((t.report.pos_ned_m - Vector3::new(250.0, 60.0, -ALT_M)).norm() < 0.5);
    assert!((t.report.vel_ned_mps - Vector3::new(0.0, -4.0, 0.0)).norm() < 0.01, "{t:?}");
    assert_eq!(t.report.callsign, "TEST1");
    w.advance(now + SimDuration::from_millis(20), &mut out);
    let said = texts(&out).join("");
    assert!(said.contains("Traffic alert - ICAO Address 77! Separation Distance"), "{said}");
    assert!(said.contains("Heading 270, replanning around it"), "{said}");
    assert_eq!(w.vehicle().mode(), FlightMode::Mission, "still flying the mission");
    // The replanned route keeps out of the swept cylinder.
    let cfg = TrafficConfig::from_lookup(&|n| w.params().get_f64(n));
    for travel in w.vehicle().planned_travels() {
        for p in &travel.plan.points {
            let tp = Vector3::new(250.0, 60.0, -ALT_M);
            let lateral = (p.ned_m[1] - 60.0).clamp(-4.0 * 40.0, 0.0); // along the swept track
            let d = (p.ned_m[0] - tp.x).hypot(p.ned_m[1] - (tp.y + lateral));
            let v = (p.ned_m[2] - tp.z).abs();
            assert!(d >= cfg.hor_m || v >= cfg.ver_m, "plan point {:?} in the swept zone", p.ned_m);
        }
    }
    // Later reports of the same prediction replan nothing (not on every report).
    let mut later = Vec::new();
    for k in 1..=8u64 {
        let t = now + SimDuration::from_secs(k);
        let ned = Vector3::new(250.0, 60.0 - 4.0 * k as f64, -ALT_M);
        w.handle(LinkId(0), adsb(77, ned, 27000, 400, all_flags()), t, &mut later);
        w.advance(t, &mut later);
    }
    let again = texts(&later).join("");
    assert!(!again.contains("replanning around it"), "{again}");
    assert_eq!(w.vehicle().incidents().count(), 1);
}

#[test]
fn a_target_on_top_of_the_vehicle_takes_the_nav_traff_avoid_action() {
    let mut w = flying(4);
    let mut out = Vec::new();
    let here = w.vehicle().true_pos_ned_m();
    let now = w.now();
    w.handle(
        LinkId(0),
        adsb(99, here + Vector3::new(10.0, 0.0, 0.0), 0, 0, all_flags()),
        now,
        &mut out,
    );
    w.advance(now + SimDuration::from_millis(20), &mut out);
    assert_eq!(w.vehicle().mode(), FlightMode::Hold, "{:?}", texts(&out));
    assert!(w.vehicle().failsafe_active(FailsafeCause::Traffic));
    let inc = w.vehicle().incidents().last().cloned().expect("incident");
    assert_eq!(inc.cause, Some(FailsafeCause::Traffic));
    assert_eq!(inc.action, Some(FailsafeAction::Hold));
    assert!(inc.text.ends_with(", holding position"), "{}", inc.text);
    assert!(texts(&out).join("").contains("Traffic alert - ICAO Address 99!"));
    // Once the target is gone (no report for 10 s) the cause clears; the mode stays.
    w.advance(now + SimDuration::from_secs(11), &mut out);
    assert!(!w.vehicle().failsafe_active(FailsafeCause::Traffic));
    assert!(w.vehicle().traffic_targets().is_empty());
    assert_eq!(w.vehicle().mode(), FlightMode::Hold);
}

#[test]
fn reports_without_coordinates_or_with_avoidance_off_are_ignored() {
    let mut w = flying(1);
    let mut out = Vec::new();
    let now = w.now();
    let bad = adsb(5, Vector3::new(100.0, 0.0, -ALT_M), 0, 0, AdsbFlags::ADSB_FLAGS_VALID_ALTITUDE);
    w.handle(LinkId(0), bad, now, &mut out);
    assert!(w.vehicle().traffic_targets().is_empty());
    let mut off = flying(0);
    off.handle(
        LinkId(0),
        adsb(6, Vector3::new(60.0, 0.0, -ALT_M), 0, 0, all_flags()),
        now,
        &mut out,
    );
    off.advance(off.now() + SimDuration::from_secs(1), &mut out);
    assert!(off.vehicle().traffic_targets().is_empty());
    assert_eq!(off.vehicle().mode(), FlightMode::Mission);
}
