//! Smoothing (paper §3.3): the smoothed trajectory of multi-leg plans passes every waypoint
//! within its acceptance radius and never enters a zone, also with zones hugging the path at
//! the clearance the planner guarantees (docs/dynamics.md §6: `PLANNER_CLEARANCE_M`).

use hexpilot::control::Gains;
use hexpilot::dynamics::Airframe;
use hexpilot::guidance::{ProfileSpec, RefPath, trapezoid_path};
use hexpilot::smoothing::geometry::{circle_polygon, min_zone_clearance_m};
use hexpilot::smoothing::{SmoothError, SmoothResult, smooth};
use nalgebra::Vector3;

/// Smallest horizontal clearance between the planned polyline and a zone that the planner
/// must guarantee (the zone test paths use exactly this): a quarter of a 20 m cell. The
/// planner's conservative rasterisation keeps cell centres at least half a cell from a zone,
/// so its paths have more.
const PLANNER_CLEARANCE_M: f64 = 5.0;
/// Smoothing step, s (the HSIM_SMOOTH_DT default).
const STEP_S: f64 = 0.04;
const ALT_M: f64 = 40.0;

fn spec() -> ProfileSpec {
    ProfileSpec {
        cruise_mps: 15.0,
        vertical_mps: 2.5,
        accel_mps2: 1.0,
        spacing_m: 20.0,
        acceptance_m: 3.0,
    }
}

/// Corner speeds like the planner's turn limit: slower for sharper turns, 0 at the ends.
fn corner_speeds(c: &[Vector3<f64>]) -> Vec<f64> {
    (0..c.len())
        .map(|i| {
            if i < 2 || i + 1 == c.len() {
                return 0.0;
            }
            let a = (c[i] - c[i - 1]).xy().normalize();
            let b = (c[i + 1] - c[i]).xy().normalize();
            let turn = a.dot(&b).clamp(-1.0, 1.0).acos();
            (6.0 * (1.0 - turn / std::f64::consts::PI)).max(1.0)
        })
        .collect()
}

/// Take-off at home, the given horizontal corners at ALT_M, back at the last corner.
fn plan_through(corners_ne: &[(f64, f64)]) -> RefPath {
    let mut c = vec![Vector3::zeros(), Vector3::new(0.0, 0.0, -ALT_M)];
    c.extend(corners_ne.iter().map(|&(n, e)| Vector3::new(n, e, -ALT_M)));
    trapezoid_path(&c, &corner_speeds(&c), &spec()).expect("valid plan")
}

fn assert_passes_every_point(name: &str, path: &RefPath, r: &SmoothResult) {
    assert!(r.finished, "{name}: smoothing did not finish in time ({} s)", r.duration_s);
    for (i, p) in path.points().iter().enumerate() {
        let d =
            r.samples.iter().map(|s| (s.pos_ned_m - p.pos_ned_m).norm()).fold(f64::MAX, f64::min);
        assert!(d <= p.acceptance_m, "{name}: point {i} missed by {d:.2} m");
    }
}

fn traj_ne(r: &SmoothResult) -> Vec<(f64, f64)> {
    r.samples.iter().map(|s| (s.pos_ned_m.x, s.pos_ned_m.y)).collect()
}

#[test]
fn multi_leg_hex_plan_passes_every_waypoint_on_both_airframes() {
    // Headings in multiples of 30° as on the honeycomb: 0°, 60°, 150°, 240°, 300°.
    let corners = [(300.0, 0.0), (450.0, 259.8), (190.2, 409.8), (-49.8, 270.0), (60.0, 80.0)];
    let path = plan_through(&corners);
    for (name, af) in [("skeldar", Airframe::default()), ("small", Airframe::small_5kg())] {
        let r = smooth(&path, &af, &Gains::default(), STEP_S).expect("smooth");
        assert_passes_every_point(name, &path, &r);
        assert!(r.max_cross_track_m < 4.0, "{name}: max deviation {} m", r.max_cross_track_m);
        let d = r.duration_s - path.duration_s();
        assert!(
            d.abs() < 0.15 * path.duration_s() + 10.0,
            "{name}: {} s vs plan {}",
            r.duration_s,
            path.duration_s()
        );
        // The trajectory is smooth: no velocity jumps beyond the controllers' acceleration limits.
        let accel = r
            .samples
            .windows(2)
            .map(|w| (w[1].vel_ned_mps - w[0].vel_ned_mps).norm() / STEP_S)
            .fold(0.0, f64::max);
        let limit = Gains::default().height.output_limit + 0.5;
        assert!(accel < limit, "{name}: acceleration reached {accel} m/s²");
    }
}

#[test]
fn trajectory_never_enters_a_rectangular_zone_hugged_by_the_path() {
    // Zone n ∈ [100, 300], e ∈ [100, 200]; the path circles it at PLANNER_CLEARANCE_M.
    let zone = vec![(100.0, 100.0), (300.0, 100.0), (300.0, 200.0), (100.0, 200.0)];
    let c = PLANNER_CLEARANCE_M;
    let corners = [
        (100.0 - c, 100.0 - c),
        (300.0 + c, 100.0 - c),
        (300.0 + c, 200.0 + c),
        (100.0 - c, 200.0 + c),
        (100.0 - c, 100.0 - c),
    ];
    let path = plan_through(&corners);
    let zones = vec![zone];
    let plan_ne: Vec<(f64, f64)> =
        path.points().iter().map(|p| (p.pos_ned_m.x, p.pos_ned_m.y)).collect();
    assert!(
        (min_zone_clearance_m(&plan_ne, &zones) - c).abs() < 1e-9,
        "test plan must hug the zone"
    );
    assert_both_airframes_stay_clear(&path, &zones);
}

/// Smooths `path` with both airframes: every plan point is passed and no trajectory sample
/// enters a zone.
fn assert_both_airframes_stay_clear(path: &RefPath, zones: &[Vec<(f64, f64)>]) {
    for (name, af) in [("skeldar", Airframe::default()), ("small", Airframe::small_5kg())] {
        let r = smooth(path, &af, &Gains::default(), STEP_S).expect("smooth");
        assert_passes_every_point(name, path, &r);
        let clearance = min_zone_clearance_m(&traj_ne(&r), zones);
        assert!(
            clearance > 0.0,
            "{name}: trajectory entered the zone (clearance {clearance:.2} m)"
        );
    }
}

#[test]
fn trajectory_never_enters_a_circular_zone_hugged_by_the_path() {
    // A 60 m circle at (200, 200); the path is the 12-gon (30° turns, honeycomb headings)
    // whose edges are PLANNER_CLEARANCE_M outside it.
    let (n0, e0, radius) = (200.0, 200.0, 60.0);
    let zone = circle_polygon(n0, e0, radius, 72);
    let ring = radius + PLANNER_CLEARANCE_M;
    let apothem_to_vertex = 1.0 / (std::f64::consts::PI / 12.0).cos();
    let mut corners: Vec<(f64, f64)> = (0..=12)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 12.0 + std::f64::consts::PI;
            (n0 + ring * apothem_to_vertex * a.cos(), e0 + ring * apothem_to_vertex * a.sin())
        })
        .collect();
    corners.push((0.0, 0.0));
    let path = plan_through(&corners);
    let zones = vec![zone];
    let plan_ne: Vec<(f64, f64)> =
        path.points().iter().map(|p| (p.pos_ned_m.x, p.pos_ned_m.y)).collect();
    let plan_clear = min_zone_clearance_m(&plan_ne, &zones);
    assert!(plan_clear < PLANNER_CLEARANCE_M + 0.5, "test plan must hug the zone ({plan_clear} m)");
    assert_both_airframes_stay_clear(&path, &zones);
}

#[test]
fn a_bad_step_is_refused_readably() {
    let path = plan_through(&[(100.0, 0.0)]);
    let err = smooth(&path, &Airframe::default(), &Gains::default(), 0.0).expect_err("step 0");
    assert!(matches!(err, SmoothError::BadStep { .. }));
    assert!(err.to_string().contains("HSIM_SMOOTH_DT"), "{err}");
}

#[test]
fn large_step_smoothing_agrees_with_the_400_hz_flight() {
    assert_eq!(STEP_S, hexpilot::dynamics::PhysicsConfig::default().smoothing_step_s);
    let path = plan_through(&[(300.0, 0.0), (450.0, 259.8), (190.2, 409.8), (60.0, 80.0)]);
    for af in [Airframe::default(), Airframe::small_5kg()] {
        let fine = smooth(&path, &af, &Gains::default(), 0.0025).expect("400 Hz");
        let coarse = smooth(&path, &af, &Gains::default(), STEP_S).expect("coarse");
        assert_passes_every_point("coarse", &path, &coarse);
        let worst = coarse
            .samples
            .iter()
            .map(|s| {
                let k = ((s.t_s / 0.0025).round() as usize).min(fine.samples.len() - 1);
                (fine.samples[k].pos_ned_m - s.pos_ned_m).norm()
            })
            .fold(0.0, f64::max);
        assert!(
            worst < 2.0,
            "mass {}: {STEP_S} s smoothing departs {worst:.2} m from 400 Hz",
            af.mass_kg
        );
        assert!((coarse.duration_s - fine.duration_s).abs() < 1.0);
    }
}
