//! A fence changed in flight, in simulated time: the vehicle (ticked one physics step at a
//! time, its true position checked after each) replans Mission, Return and a goto around a new
//! zone across its way and never enters it; inside a new zone it leaves by the shortest way and
//! carries on; boxed in, or with no route, GF_ACTION acts; deferred planning holds meanwhile.

use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::mission::item::{MissionItem, MissionKind, cmd, frame};
use hexpilot::mission::store::MissionStore;
use hexpilot::params::ParamStore;
use hexpilot::planner::zones::ZoneNe;
use hexpilot::time::{SimDuration, SimTime};
use hexpilot::vehicle::config::VehicleConfig;
use hexpilot::vehicle::failsafe::FailsafeCause;
use hexpilot::vehicle::{FlightMode, MissionState, Vehicle, VehicleEvent};
use nalgebra::Vector3;

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };
const NAN: f32 = f32::NAN;

fn item(seq: u16, command: u16, ned: (f64, f64, f64), p1: f32, kind: MissionKind) -> MissionItem {
    let g = LocalFrame::new(HOME).to_geo(Vector3::new(ned.0, ned.1, -ned.2));
    MissionItem {
        seq,
        frame: if kind == MissionKind::Fence { frame::GLOBAL } else { frame::GLOBAL_RELATIVE_ALT },
        command,
        current: seq == 0,
        autocontinue: true,
        param1: p1,
        param2: if kind == MissionKind::Fence { 0.0 } else { 2.0 },
        param3: 0.0,
        param4: if kind == MissionKind::Fence { 0.0 } else { NAN },
        x: (g.lat_deg * 1e7).round() as i32,
        y: (g.lon_deg * 1e7).round() as i32,
        z: ned.2 as f32,
        kind,
    }
}

/// A no-flight square, corners (n0, e0) and (n1, e1).
fn square(n0: f64, e0: f64, n1: f64, e1: f64) -> Vec<MissionItem> {
    let f = MissionKind::Fence;
    [(n0, e0), (n1, e0), (n1, e1), (n0, e1)]
        .iter()
        .enumerate()
        .map(|(i, &(n, e))| item(i as u16, cmd::FENCE_POLYGON_EXCLUSION, (n, e, 0.0), 4.0, f))
        .collect()
}

fn circle(n: f64, e: f64, r: f32, inclusion: bool) -> Vec<MissionItem> {
    let c = if inclusion { cmd::FENCE_CIRCLE_INCLUSION } else { cmd::FENCE_CIRCLE_EXCLUSION };
    vec![item(0, c, (n, e, 0.0), r, MissionKind::Fence)]
}

fn north_mission() -> Vec<MissionItem> {
    let m = MissionKind::Mission;
    vec![
        item(0, cmd::NAV_TAKEOFF, (0.0, 0.0, 30.0), 0.0, m),
        item(1, cmd::NAV_WAYPOINT, (400.0, 0.0, 30.0), 0.0, m),
        item(2, cmd::NAV_WAYPOINT, (400.0, 100.0, 30.0), 0.0, m),
    ]
}

fn cfg() -> VehicleConfig {
    VehicleConfig::from_params(&ParamStore::from_embedded().expect("params"))
}

/// A vehicle, the store it flies with, the time and every true position and text so far.
struct Rig {
    v: Vehicle,
    store: MissionStore,
    t: SimTime,
    track: Vec<Vector3<f64>>,
    said: Vec<String>,
}

impl Rig {
    fn new(cfg: VehicleConfig, mission: Vec<MissionItem>) -> Self {
        let mut store = MissionStore::new();
        if !mission.is_empty() {
            store.replace(MissionKind::Mission, mission).expect("mission");
        }
        let v = Vehicle::new(cfg, HOME);
        Rig { v, store, t: SimTime::ZERO, track: Vec::new(), said: Vec::new() }
    }

    fn take(&mut self, events: Vec<VehicleEvent>) {
        for e in events {
            match e {
                VehicleEvent::ItemCurrent(seq) => {
                    self.store.set_current(seq);
                }
                VehicleEvent::Said(_, text) => self.said.push(text),
                _ => {}
            }
        }
    }

    /// Ticks one physics step at a time for `secs` or until `done`.
    fn run(&mut self, secs: f64, done: impl Fn(&Vehicle) -> bool) {
        let step = self.v.helicopter().physics_step();
        let end = self.t + SimDuration::from_micros((secs * 1e6) as u64);
        while self.t < end && !done(&self.v) {
            self.t += step;
            let ev = self.v.tick(self.t, &self.store);
            self.take(ev);
            self.track.push(self.v.true_pos_ned_m());
        }
    }

    fn upload_fence(&mut self, fence: Vec<MissionItem>) {
        self.store.replace(MissionKind::Fence, fence).expect("fence");
        let ev = self.v.fence_changed(&self.store, self.t);
        self.take(ev);
    }

    fn zones(&self) -> Vec<ZoneNe> {
        ZoneNe::from_fence(self.store.fence(), &LocalFrame::new(HOME))
    }

    /// The least clearance of the track from index `from` on (negative: entered).
    fn clearance_since(&self, from: usize, z: &ZoneNe) -> f64 {
        let c = |p: &Vector3<f64>| {
            let d = z.signed_distance_m((p.x, p.y));
            if z.inclusion { -d } else { d }
        };
        self.track[from..].iter().map(c).fold(f64::INFINITY, f64::min)
    }

    fn said(&self, part: &str) -> bool {
        self.said.iter().any(|t| t.contains(part))
    }
}

/// A rig flying `north_mission` until it is `n_m` north.
fn mission_at(cfg: VehicleConfig, n_m: f64) -> Rig {
    let mut r = Rig::new(cfg, north_mission());
    let ev = r.v.arm(false, &r.store, r.t).expect("arm");
    r.take(ev);
    let ev = r.v.set_mode(FlightMode::Mission, &r.store, r.t).expect("mission");
    r.take(ev);
    r.run(120.0, |v| v.true_pos_ned_m().x > n_m);
    assert!(r.v.true_pos_ned_m().x > n_m, "flying north");
    r
}

#[test]
fn a_zone_across_the_mission_is_flown_around() {
    let mut r = mission_at(cfg(), 60.0);
    let from = r.track.len();
    r.upload_fence(square(150.0, -60.0, 220.0, 60.0));
    assert!(r.said("mission replanned around the zones"), "{:?}", r.said);
    r.run(400.0, |v| v.mission_state() == MissionState::Complete);
    assert_eq!(r.v.mission_state(), MissionState::Complete, "{:?}", r.said);
    let z = &r.zones()[0];
    let c = r.clearance_since(from, z);
    assert!(c > 0.0, "never inside the new zone (closest {c:.2} m)");
    let end = r.v.true_pos_ned_m();
    assert!((end - Vector3::new(400.0, 100.0, -30.0)).norm() < 5.0, "at the last item: {end:?}");
}

#[test]
fn return_and_goto_replan_around_a_new_zone() {
    // Goto 300 m north, a zone across the way.
    let mut r = mission_at(cfg(), 20.0);
    let here = r.v.true_pos_ned_m();
    let target = LocalFrame::new(HOME).to_geo(Vector3::new(300.0, 0.0, here.z));
    let ev = r.v.reposition(Some((target.lat_deg, target.lon_deg)), None, &r.store, r.t);
    r.take(ev.expect("goto"));
    r.run(8.0, |_| false);
    let from = r.track.len();
    r.upload_fence(square(120.0, -50.0, 180.0, 50.0));
    assert!(r.said("goto replanned around the zones"), "{:?}", r.said);
    r.run(200.0, |v| (v.true_pos_ned_m() - Vector3::new(300.0, 0.0, -30.0)).norm() < 2.0);
    assert!((r.v.true_pos_ned_m().xy() - nalgebra::Vector2::new(300.0, 0.0)).norm() < 3.0);
    assert!(r.clearance_since(from, &r.zones()[0]) > 0.0, "the goto never entered the zone");
    // Return home, and a second zone across the way back.
    let ev = r.v.set_mode(FlightMode::Return, &r.store, r.t).expect("return");
    r.take(ev);
    r.run(8.0, |_| false);
    let from = r.track.len();
    let mut fence = square(120.0, -50.0, 180.0, 50.0);
    fence.extend(circle(60.0, 0.0, 25.0, false).into_iter().map(|mut i| {
        i.seq = 4;
        i
    }));
    r.upload_fence(fence);
    assert!(r.said("return replanned around the zones"), "{:?}", r.said);
    r.run(300.0, |v| !v.armed());
    assert!(!r.v.armed(), "landed and disarmed at home: {:?}", r.said);
    assert!(r.v.true_pos_ned_m().xy().norm() < 3.0, "at home: {:?}", r.v.true_pos_ned_m());
    for z in r.zones() {
        let c = r.clearance_since(from, &z);
        assert!(c > 0.0, "the return never entered {} (closest {c:.2} m)", z.label);
    }
}

#[test]
fn inside_a_new_zone_it_leaves_by_the_shortest_way_and_the_mission_goes_on() {
    let mut r = mission_at(cfg(), 100.0);
    let p = r.v.true_pos_ned_m();
    // A circle of 30 m around the vehicle, centred 10 m east of it.
    r.upload_fence(circle(p.x, p.y + 10.0, 30.0, false));
    assert!(r.said("leaving by the shortest way"), "{:?}", r.said);
    let z = r.zones()[0].clone();
    r.run(60.0, |v| z.signed_distance_m((v.true_pos_ned_m().x, v.true_pos_ned_m().y)) > 0.0);
    let out = r.v.true_pos_ned_m();
    assert!(out.y < p.y, "left westward, the short way: {out:?} from {p:?}");
    let from = r.track.len();
    r.run(400.0, |v| v.mission_state() == MissionState::Complete);
    assert_eq!(r.v.mission_state(), MissionState::Complete, "{:?}", r.said);
    assert!(r.said("clear of the zones"), "{:?}", r.said);
    assert!(r.clearance_since(from, &z) > 0.0, "once out it never went back in");
}

#[test]
fn in_hold_inside_a_new_zone_it_stops_just_outside_the_margin() {
    let mut r = mission_at(cfg(), 100.0);
    let ev = r.v.set_mode(FlightMode::Hold, &r.store, r.t).expect("hold");
    r.take(ev);
    r.run(10.0, |_| false);
    let p = r.v.true_pos_ned_m();
    r.upload_fence(circle(p.x, p.y, 20.0, false));
    assert!(r.said("leaving by the shortest way"), "{:?}", r.said);
    r.run(60.0, |_| false);
    let z = &r.zones()[0];
    let end = r.v.true_pos_ned_m();
    let d = z.signed_distance_m((end.x, end.y));
    let m = r.v.config().planner.margin_m;
    assert!(d > m && d < m + 10.0, "held {d:.1} m from the zone (margin {m} m)");
    assert_eq!(r.v.mode(), FlightMode::Hold);
}

#[test]
fn boxed_in_gf_action_acts() {
    for (gf_action, mode) in [(2, FlightMode::Hold), (5, FlightMode::Land)] {
        let mut c = cfg();
        c.failsafe.gf_action = gf_action;
        let mut r = mission_at(c, 60.0);
        let p = r.v.true_pos_ned_m();
        // Allowed: only a 12 m circle around the vehicle, smaller than any margin to keep.
        r.upload_fence(circle(p.x, p.y, 12.0, true));
        assert!(r.said("GF_ACTION"), "{:?}", r.said);
        assert_eq!(r.v.mode(), mode, "GF_ACTION {gf_action}");
        assert!(r.v.active_failsafes().contains(&FailsafeCause::GeofenceBreach));
        let cause = Some(FailsafeCause::GeofenceBreach);
        assert!(r.v.incidents().any(|i| i.cause == cause), "a geofence incident is logged");
    }
}

#[test]
fn no_route_to_the_mission_is_gf_action() {
    let mut r = mission_at(cfg(), 60.0);
    // The next waypoint (400 m north) is now inside a zone.
    r.upload_fence(circle(400.0, 0.0, 40.0, false));
    assert!(r.said("no route around the zones"), "{:?}", r.said);
    assert_eq!(r.v.mode(), FlightMode::Hold, "GF_ACTION 2 (Hold, the default)");
    let p = r.v.true_pos_ned_m();
    r.run(20.0, |_| false);
    assert!((r.v.true_pos_ned_m() - p).xy().norm() < 25.0, "holds near where it was");
}

#[test]
fn deferred_planning_holds_meanwhile_and_a_failed_replan_is_gf_action() {
    let mut r = mission_at(cfg(), 60.0);
    r.v.set_deferred_planning(true);
    let from = r.track.len();
    r.upload_fence(square(150.0, -60.0, 220.0, 60.0));
    assert!(r.said("Planning mission; holding"), "{:?}", r.said);
    let (id, req) = r.v.take_plan_request().expect("a request");
    r.run(0.5, |_| false);
    let ev = r.v.plan_finished(id, req.run(), &r.store, r.t).expect("taken").expect("flown");
    r.take(ev);
    r.run(400.0, |v| v.mission_state() == MissionState::Complete);
    assert_eq!(r.v.mission_state(), MissionState::Complete, "{:?}", r.said);
    assert!(r.clearance_since(from, &r.zones()[0]) > 0.0, "never inside the new zone");

    let mut r = mission_at(cfg(), 60.0);
    r.v.set_deferred_planning(true);
    r.upload_fence(square(150.0, -60.0, 220.0, 60.0));
    let (id, _) = r.v.take_plan_request().expect("a request");
    let failed = Err("leg 1: no flyable path".to_string());
    let ev = r.v.plan_finished(id, failed, &r.store, r.t).expect("taken").expect("events");
    r.take(ev);
    assert!(r.said("GF_ACTION"), "{:?}", r.said);
    assert_eq!(r.v.mode(), FlightMode::Hold);
}
