//! Wind: SIM_WIND_SPD / SIM_WIND_DIR / SIM_WIND_TURB set by PARAM_SET in flight apply at once
//! (WIND_COV reports the wind the vehicle flies in, the vehicle leans into it), and smoothing
//! flies in the same wind.

use hexpilot::geo::GeoPoint;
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

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };
const GCS: MavId = MavId { system_id: 245, component_id: 190 };
const ME: MavId = MavId { system_id: 1, component_id: 1 };

fn send(w: &mut World, msg: MavMessage) -> Vec<Outbound> {
    let mut out = Vec::new();
    let now = w.now();
    w.handle(LinkId(0), Decoded::Message { from: GCS, msg: Box::new(msg) }, now, &mut out);
    out
}

fn param_set(w: &mut World, name: &str, value: f32) -> Vec<Outbound> {
    send(
        w,
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: value,
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }),
    )
}

fn run(w: &mut World, secs: f64) -> Vec<Outbound> {
    let mut out = Vec::new();
    let end = w.now() + SimDuration::from_secs_f64(secs);
    while w.now() < end {
        let next = w.now() + SimDuration::from_millis(100);
        w.advance(next, &mut out);
    }
    out
}

fn wind_covs(out: &[Outbound]) -> Vec<WIND_COV_DATA> {
    out.iter()
        .filter_map(|o| match &o.payload {
            Payload::Msg(MavMessage::WIND_COV(c)) => Some(c.clone()),
            _ => None,
        })
        .collect()
}

/// Hovering at 30 m after a takeoff, in calm air until told otherwise.
fn hovering() -> World {
    let mut params = ParamStore::from_embedded().expect("params");
    params.set("SIM_WIND_SPD", 0.0).expect("speed");
    params.set("SIM_WIND_TURB", 0.0).expect("turbulence");
    let mut w = World::new(WorldConfig {
        own: ME,
        home: HOME,
        links: vec![LinkProfile::Normal],
        params,
        missions: hexpilot::mission::store::MissionStore::new(),
    });
    let nan = f32::NAN;
    let alt = (HOME.alt_amsl_m + 30.0) as f32;
    send(
        &mut w,
        command_long(MavCmd::MAV_CMD_NAV_TAKEOFF, ME, [nan, nan, nan, nan, nan, nan, alt]),
    );
    send(
        &mut w,
        command_long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ME, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    );
    run(&mut w, 30.0);
    assert_eq!(w.vehicle().mode(), FlightMode::Hold);
    assert!(-w.vehicle().true_pos_ned_m().z > 25.0);
    w
}

#[test]
fn wind_set_in_flight_applies_at_once_and_wind_cov_reports_it() {
    let mut w = hovering();
    let calm = wind_covs(&run(&mut w, 4.0));
    assert!(calm.iter().all(|c| c.wind_x.hypot(c.wind_y) < 1e-6), "calm: {calm:?}");
    param_set(&mut w, "SIM_WIND_SPD", 8.0);
    param_set(&mut w, "SIM_WIND_DIR", 90.0);
    let covs = wind_covs(&run(&mut w, 4.0));
    let c = covs.last().expect("WIND_COV streams");
    // From the east: it blows towards the west (NED y negative).
    assert!((c.wind_y + 8.0).abs() < 1e-3 && c.wind_x.abs() < 1e-3, "{c:?}");
    assert!((c.wind_alt - (HOME.alt_amsl_m as f32 + 30.0)).abs() < 3.0, "{c:?}");
    assert_eq!(c.var_horiz, 0.0);
    // The vehicle holds against it: the lean shows in its attitude, the hold stays close.
    run(&mut w, 10.0);
    let (roll, _, _) = w.vehicle().helicopter().true_state().euler_rad();
    assert!(roll > 0.02, "leans right (east) into a wind from the east: roll {roll}");
    param_set(&mut w, "SIM_WIND_TURB", 2.0);
    let c = wind_covs(&run(&mut w, 4.0));
    let c = c.last().expect("WIND_COV");
    assert!((c.var_horiz - 8.0).abs() < 1e-3, "2·σ² = 8: {c:?}");
    assert!((c.wind_y + 8.0).abs() > 0.01, "gusts blow: {c:?}");
}

#[test]
fn the_wind_parameters_need_no_landing() {
    let mut w = hovering();
    let out = param_set(&mut w, "SIM_WIND_SPD", 5.0);
    let said = out.iter().any(|o| match &o.payload {
        Payload::Msg(MavMessage::STATUSTEXT(t)) => t.text.to_str().unwrap_or("").contains("disarm"),
        _ => false,
    });
    assert!(!said, "no 'applies after disarm' notice for the wind");
    assert_eq!(w.vehicle().config().physics.wind_speed_mps, 5.0);
}

/// Take-off at home, 300 m north at 40 m, stop there (a path for the smoothing run).
fn north_path() -> hexpilot::guidance::RefPath {
    use hexpilot::guidance::{ProfileSpec, trapezoid_path};
    use nalgebra::Vector3;
    let c = vec![Vector3::zeros(), Vector3::new(0.0, 0.0, -40.0), Vector3::new(300.0, 0.0, -40.0)];
    let spec = ProfileSpec {
        cruise_mps: 12.0,
        vertical_mps: 2.5,
        accel_mps2: 1.0,
        spacing_m: 20.0,
        acceptance_m: 3.0,
    };
    trapezoid_path(&c, &[0.0, 0.0, 0.0], &spec).expect("valid path")
}

#[test]
fn smoothing_flies_in_the_wind_seeded() {
    use hexpilot::control::Gains;
    use hexpilot::dynamics::Airframe;
    use hexpilot::smoothing::{SmoothWind, smooth, smooth_in_wind};
    let (path, af, gains) = (north_path(), Airframe::default(), Gains::default());
    let calm = smooth(&path, &af, &gains, 0.04).expect("calm");
    let wind =
        SmoothWind { speed_mps: 10.0, from_rad: 90f64.to_radians(), gust_std_mps: 1.5, seed: 7 };
    let windy = smooth_in_wind(&path, &af, &gains, 0.04, &wind).expect("windy");
    assert!(calm.finished && windy.finished);
    assert!(
        windy.max_cross_track_m > calm.max_cross_track_m + 0.05,
        "a 10 m/s crosswind pushes the track: {} m vs calm {} m",
        windy.max_cross_track_m,
        calm.max_cross_track_m
    );
    let again = smooth_in_wind(&path, &af, &gains, 0.04, &wind).expect("again");
    assert_eq!(again.max_cross_track_m, windy.max_cross_track_m, "seeded: identical runs");
    let calm_again =
        smooth_in_wind(&path, &af, &gains, 0.04, &SmoothWind::default()).expect("calm");
    assert_eq!(calm_again.max_cross_track_m, calm.max_cross_track_m, "default is calm");
}
