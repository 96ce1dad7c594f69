//! In-flight replanning (`cargo bench --bench replan`): a vehicle flies a 20 km, 10-waypoint
//! loop (20 m cells) and is one minute into it when a fence with a new no-flight zone across
//! the rest of the route arrives. With deferred planning (as the runtime runs it) the vehicle
//! holds and hands out a plan request; timed: `Vehicle::fence_changed` (the checks and the
//! request) plus `PlanRequest::run` (the replan of the remaining route around the new zone).
//!
//! Before the criterion group runs, one pass is printed (wall clock) with the plan's size.
#![expect(clippy::disallowed_methods, reason = "benchmarks measure wall time")]

use criterion::{Criterion, criterion_group, criterion_main};
use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::mission::item::{MissionItem, MissionKind, cmd, frame};
use hexpilot::mission::store::MissionStore;
use hexpilot::params::ParamStore;
use hexpilot::planner::zones::ZoneNe;
use hexpilot::time::{SimDuration, SimTime};
use hexpilot::vehicle::config::VehicleConfig;
use hexpilot::vehicle::script::ops::Op;
use hexpilot::vehicle::{FlightMode, LOGIC_TICK, Vehicle, VehicleEvent};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::Instant;

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };

fn item(seq: u16, command: u16, ned: (f64, f64, f64), p1: f32, kind: MissionKind) -> MissionItem {
    let g = LocalFrame::new(HOME).to_geo(Vector3::new(ned.0, ned.1, -ned.2));
    let fence = kind == MissionKind::Fence;
    MissionItem {
        seq,
        frame: if fence { frame::GLOBAL } else { frame::GLOBAL_RELATIVE_ALT },
        command,
        current: seq == 0,
        autocontinue: true,
        param1: p1,
        param2: 0.0,
        param3: 0.0,
        param4: if fence { 0.0 } else { f32::NAN },
        x: (g.lat_deg * 1e7).round() as i32,
        y: (g.lon_deg * 1e7).round() as i32,
        z: ned.2 as f32,
        kind,
    }
}

/// A loop of 10 waypoints on a 3.25 km circle through home (about 20 km), at 40 m.
fn loop_mission() -> Vec<MissionItem> {
    let m = MissionKind::Mission;
    let r = 3250.0;
    let mut items = vec![item(0, cmd::NAV_TAKEOFF, (0.0, 0.0, 40.0), 0.0, m)];
    for k in 1..=10u16 {
        let a = f64::from(k) * std::f64::consts::TAU / 10.0;
        let ned = (r * a.sin(), r - r * a.cos(), 40.0);
        items.push(item(k, cmd::NAV_WAYPOINT, ned, 0.0, m));
    }
    items
}

/// The vehicle one minute into the loop, deferred planning on, and the store with the new
/// fence: a 150 m no-flight circle on the planned route 800 m ahead of the vehicle.
fn scenario() -> (Vehicle, MissionStore, SimTime) {
    let cfg = VehicleConfig::from_params(&ParamStore::from_embedded().expect("params"));
    let mut store = MissionStore::new();
    store.replace(MissionKind::Mission, loop_mission()).expect("mission");
    let mut v = Vehicle::new(cfg, HOME);
    let mut t = SimTime::ZERO;
    v.arm(false, &store, t).expect("arm");
    v.set_mode(FlightMode::Mission, &store, t).expect("mission");
    let end = t + SimDuration::from_secs(60);
    while t < end {
        t += LOGIC_TICK;
        for e in v.tick(t, &store) {
            if let VehicleEvent::ItemCurrent(seq) = e {
                store.set_current(seq);
            }
        }
    }
    v.set_deferred_planning(true);
    // 800 m further along the planned route than the vehicle (on the first leg).
    let pts: Vec<[f64; 3]> =
        v.planned_travels().iter().flat_map(|tr| &tr.plan.points).map(|q| q.ned_m).collect();
    let here = v.true_pos_ned_m();
    let d2 = |q: &[f64; 3]| (q[0] - here.x).powi(2) + (q[1] - here.y).powi(2);
    let k0 = (0..pts.len()).min_by(|&a, &b| d2(&pts[a]).total_cmp(&d2(&pts[b]))).unwrap_or(0);
    let mut along = 0.0;
    let mut k = k0;
    while k + 1 < pts.len() && along < 800.0 {
        along += ((pts[k + 1][0] - pts[k][0]).powi(2) + (pts[k + 1][1] - pts[k][1]).powi(2)).sqrt();
        k += 1;
    }
    let (n, e) = (pts[k][0], pts[k][1]);
    let fence = vec![item(0, cmd::FENCE_CIRCLE_EXCLUSION, (n, e, 0.0), 150.0, MissionKind::Fence)];
    store.replace(MissionKind::Fence, fence).expect("fence");
    (v, store, t)
}

/// One in-flight replan: the fence change (the vehicle holds) and the plan it asks for.
fn replan(v: &Vehicle, store: &MissionStore, t: SimTime) -> Vec<Op> {
    let mut v = v.clone();
    v.fence_changed(store, t);
    assert!(v.pending_plan().is_some(), "the vehicle holds and waits for the plan");
    let (_, req) = v.take_plan_request().expect("a plan request");
    req.run().expect("a route around the new zone")
}

fn bench(c: &mut Criterion) {
    let (v, store, t) = scenario();
    let p = v.true_pos_ned_m();
    let zone = &ZoneNe::from_fence(store.fence(), &LocalFrame::new(HOME))[0];
    let crossed = v.planned_travels().iter().flat_map(|tr| &tr.plan.points).any(|q| {
        let d = zone.signed_distance_m((q.ned_m[0], q.ned_m[1]));
        d < 0.0 && q.ned_m[0] > p.x
    });
    assert!(crossed, "the route ahead crosses the new zone");
    let t0 = Instant::now();
    let ops = replan(&v, &store, t);
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    for op in &ops {
        if let Op::Follow { travel, .. } = op {
            let clear = travel
                .plan
                .points
                .iter()
                .all(|q| zone.signed_distance_m((q.ned_m[0], q.ned_m[1])) > 0.0);
            assert!(clear, "the new route keeps out of the zone");
        }
    }
    let ops = ops.len();
    println!(
        "in-flight replan, 20 km loop, new zone ahead: {ms:.1} ms (one pass, {ops} ops, from {:.0} m N {:.0} m E)",
        p.x, p.y
    );
    let mut g = c.benchmark_group("replan");
    g.sample_size(10);
    g.bench_function("in_flight_20km_new_zone", |b| {
        b.iter(|| black_box(replan(black_box(&v), &store, t).len()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
