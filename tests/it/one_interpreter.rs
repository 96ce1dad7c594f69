//! One mission interpreter: for every mission in `examples/`, the legs `hexpilot plan` shows,
//! the legs `hexpilot smooth` smooths and the legs the vehicle plans when a ground station
//! uploads the mission and starts it (over the sans-IO world the UDP runtime drives, and as
//! `hexpilot fly` preloads it) are the same legs: the same goals, leg ends and planner output.

use hexpilot::geo::LocalFrame;
use hexpilot::mission::item::{MissionItem, MissionKind};
use hexpilot::mission::store::MissionStore;
use hexpilot::mission_file::MissionFile;
use hexpilot::params::ParamStore;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::Decoded;
use hexpilot::protocol::command::command_long;
use hexpilot::protocol::mission_wire::item_reply;
use hexpilot::smoothing::{SmoothWind, smooth_in_wind};
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::SimDuration;
use hexpilot::vehicle::config::VehicleConfig;
use hexpilot::vehicle::script::path::ref_path;
use hexpilot::vehicle::script::route::{Route, Travel, home_route};
use hexpilot::vehicle::script::route_plan::route_plan;
use hexpilot::world::outbound::{LinkId, Outbound, Payload};
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::*;
use std::path::{Path, PathBuf};
use std::process::Command;

const GCS: MavId = MavId { system_id: 255, component_id: 190 };
const ME: MavId = MavId { system_id: 1, component_id: 1 };
/// The GPS error of the vehicle standing at home (the simulated sensor), m: where the vehicle
/// believes it stands when it is armed, so where its route starts.
const GPS_AT_HOME_M: f64 = 2.0;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn params_file() -> PathBuf {
    root().join("params/default.params")
}

fn params() -> ParamStore {
    let mut p = ParamStore::from_embedded().expect("built-in parameters");
    p.load_params_file(&params_file()).expect("params/default.params");
    p
}

fn examples() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("examples"))
        .expect("examples/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "plan" || x == "waypoints"))
        .collect();
    v.sort();
    assert!(v.len() >= 4, "the examples are there: {v:?}");
    v
}

fn hexpilot(args: &[&std::ffi::OsStr]) {
    let out = Command::new(env!("CARGO_BIN_EXE_hexpilot")).args(args).output().expect("runs");
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("written")).expect("JSON")
}

fn close(a: f64, b: &serde_json::Value, what: &str) {
    let b = b.as_f64().unwrap_or_else(|| panic!("{what}: {b}"));
    assert!((a - b).abs() <= 1e-9 * a.abs().max(1.0), "{what}: {a} vs {b}");
}

/// `hexpilot plan --out` writes the route's plan, point by point.
fn check_plan_cli(file: &Path, route: &Route, frame: &LocalFrame, cfg: &VehicleConfig) {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("plan.json");
    let pf = params_file();
    hexpilot(&[
        "plan".as_ref(),
        file.as_ref(),
        "--params".as_ref(),
        pf.as_ref(),
        "--out".as_ref(),
        out.as_ref(),
    ]);
    let v = json(&out);
    let (plan, _) = route_plan(route, frame, cfg.planner.vz_mps).expect("plan");
    let pts = v["points"].as_array().expect("points");
    assert_eq!(pts.len(), plan.points.len(), "{}", file.display());
    for (i, (p, q)) in plan.points.iter().zip(pts).enumerate() {
        let at = |k: &str| format!("{} point {i} {k}", file.display());
        assert_eq!(q["maneuver"], p.maneuver.name(), "{}", at("maneuver"));
        assert_eq!(q["level"], p.level, "{}", at("level"));
        close(p.geo.lat_deg, &q["lat"], &at("lat"));
        close(p.geo.lon_deg, &q["lon"], &at("lon"));
        close(p.alt_rel_m, &q["alt_m"], &at("alt_m"));
        close(p.speed_mps, &q["speed_mps"], &at("speed_mps"));
        close(p.t_s, &q["t_s"], &at("t_s"));
    }
    close(plan.length_m, &v["stats"]["length_m"], "length_m");
    close(plan.duration_s, &v["stats"]["duration_s"], "duration_s");
    assert_eq!(v["stats"]["expansions"], plan.expansions);
}

/// `hexpilot smooth --out` smooths the reference path of the route's plan.
fn check_smooth_cli(file: &Path, route: &Route, frame: &LocalFrame, cfg: &VehicleConfig) {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("traj.json");
    let pf = params_file();
    hexpilot(&[
        "smooth".as_ref(),
        file.as_ref(),
        "--params".as_ref(),
        pf.as_ref(),
        "--out".as_ref(),
        out.as_ref(),
    ]);
    let v = json(&out);
    let (plan, ends) = route_plan(route, frame, cfg.planner.vz_mps).expect("plan");
    let (path, _) = ref_path(&plan, route.start_ned_m, &ends).expect("path");
    let step_s = params().get_f64("HSIM_SMOOTH_DT").expect("HSIM_SMOOTH_DT");
    // `hexpilot smooth` flies in the SIM_WIND_* wind of its parameters.
    let wind = SmoothWind::of(&cfg.physics);
    let r = smooth_in_wind(&path, &cfg.airframe, &cfg.gains, step_s, &wind).expect("smooths");
    close(r.duration_s, &v["stats"]["duration_s"], "smooth duration_s");
    close(r.max_cross_track_m, &v["stats"]["max_cross_track_m"], "smooth max_cross_track_m");
}

fn send(w: &mut World, msg: MavMessage) -> Vec<Outbound> {
    let mut out = Vec::new();
    let now = w.now();
    w.handle(LinkId(0), Decoded::Message { from: GCS, msg: Box::new(msg) }, now, &mut out);
    out
}

fn msgs(out: &[Outbound]) -> impl Iterator<Item = &MavMessage> {
    out.iter().filter_map(|o| match &o.payload {
        Payload::Msg(m) => Some(m),
        _ => None,
    })
}

/// Uploads `items` as a ground station does (MISSION_COUNT, answer each MISSION_REQUEST_INT,
/// wait for the MISSION_ACK) and asserts it was accepted.
fn upload(w: &mut World, items: &[MissionItem], t: MavMissionType) {
    if items.is_empty() {
        return;
    }
    let count = MISSION_COUNT_DATA {
        count: items.len() as u16,
        target_system: ME.system_id,
        target_component: ME.component_id,
        mission_type: t,
        opaque_id: 0,
    };
    let mut out = send(w, MavMessage::MISSION_COUNT(count));
    for _ in 0..10_000 {
        let mut next = Vec::new();
        let mut ack = None;
        for m in msgs(&out) {
            match m {
                MavMessage::MISSION_REQUEST_INT(r) if r.mission_type == t => {
                    let it = &items[usize::from(r.seq)];
                    next.push(item_reply(ME, it, it.current, true).expect("a dialect item"));
                }
                MavMessage::MISSION_ACK(a) if a.mission_type == t => ack = Some(a.mavtype),
                _ => {}
            }
        }
        if let Some(r) = ack {
            assert_eq!(r, MavMissionResult::MAV_MISSION_ACCEPTED, "{t:?} upload");
            return;
        }
        out.clear();
        for m in next {
            out.extend(send(w, m));
        }
        if out.is_empty() {
            let until = w.now() + SimDuration::from_millis(10);
            w.advance(until, &mut out);
        }
    }
    panic!("{t:?} upload did not finish");
}

fn command(w: &mut World, cmd: MavCmd, p: [f32; 7]) {
    let out = send(w, command_long(cmd, ME, p));
    let acked = msgs(&out).any(
        |m| matches!(m, MavMessage::COMMAND_ACK(a) if a.result == MavResult::MAV_RESULT_ACCEPTED),
    );
    assert!(acked, "{cmd:?} accepted");
}

/// Arms and switches to Mission (MAVSDK's order, as `hexpilot fly` does); the legs the vehicle
/// planned for the whole mission.
fn vehicle_travels(mut w: World) -> Vec<Travel> {
    let nan = f32::NAN;
    command(&mut w, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, nan, nan, nan, nan, nan]);
    command(&mut w, MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 4.0, 4.0, nan, nan, nan, nan]);
    w.vehicle().planned_travels().to_vec()
}

/// The vehicle starts from where its GPS puts it, within the sensor error of home; everything
/// after the start (goals, leg ends, items, the planner's plan) is the same.
fn assert_same_legs(name: &str, vehicle: &[Travel], route: &Route) {
    let ours: Vec<&Travel> = route.travels().collect();
    assert_eq!(vehicle.len(), ours.len(), "{name}: travels");
    for (i, (v, r)) in vehicle.iter().zip(ours).enumerate() {
        assert!((v.from_ned_m - r.from_ned_m).norm() < GPS_AT_HOME_M, "{name} travel {i} start");
        assert_eq!(v.goals, r.goals, "{name} travel {i}: goals");
        assert_eq!(v.ends, r.ends, "{name} travel {i}: leg ends");
        assert_eq!(v.reached, r.reached, "{name} travel {i}: items reached");
        assert_eq!(v.plan, r.plan, "{name} travel {i}: planner output");
    }
}

#[test]
fn plan_smooth_fly_and_the_vehicle_fly_the_same_legs() {
    let p = params();
    let cfg = VehicleConfig::from_params(&p);
    for file in examples() {
        let name = file.display().to_string();
        let m = MissionFile::load(&file).expect("loads");
        let frame = LocalFrame::new(m.home);
        let route = home_route(&cfg, &m.home, &m.items, &m.fence).expect("plans");
        assert!(route.travels().count() > 0, "{name}: has legs");
        check_plan_cli(&file, &route, &frame, &cfg);
        check_smooth_cli(&file, &route, &frame, &cfg);

        // A ground station uploads fence and mission and starts it.
        let mut w = World::new(WorldConfig { home: m.home, ..world_config() });
        upload(&mut w, &m.fence_items, MavMissionType::MAV_MISSION_TYPE_FENCE);
        upload(&mut w, &m.items, MavMissionType::MAV_MISSION_TYPE_MISSION);
        assert_same_legs(&name, &vehicle_travels(w), &route);

        // `hexpilot fly` preloads the store and starts the same way.
        let mut store = MissionStore::new();
        store.replace(MissionKind::Fence, m.fence_items.clone()).expect("fence");
        store.replace(MissionKind::Mission, m.items.clone()).expect("mission");
        let w = World::new(WorldConfig { home: m.home, missions: store, ..world_config() });
        assert_same_legs(&format!("{name} (fly)"), &vehicle_travels(w), &route);
    }
}

fn world_config() -> WorldConfig {
    WorldConfig {
        own: ME,
        home: hexpilot::geo::GeoPoint { lat_deg: 0.0, lon_deg: 0.0, alt_amsl_m: 0.0 },
        links: vec![LinkProfile::Normal],
        params: params(),
        missions: MissionStore::new(),
    }
}
