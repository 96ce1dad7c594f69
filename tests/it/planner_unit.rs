//! Planner unit tests: rasterisation, corner cutting, failures, headings, speed changes and the
//! parameter file.

use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::mission::fence::{Fence, Shape, Zone};
use hexpilot::planner::config::{Heuristic, PlannerConfig};
use hexpilot::planner::hex::{Hex, heading_from_deg};
use hexpilot::planner::internals::{GoalHeuristic, Lattice, Window};
use hexpilot::planner::zones::{ShapeNe, ZoneNe};
use hexpilot::planner::{Maneuver, PlanError, StartState, VehicleMode, Waypoint, plan_mission};
use nalgebra::Vector3;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };

fn frame_l() -> LocalFrame {
    LocalFrame::new(HOME)
}

fn circle(n: f64, e: f64, r: f64, inclusion: bool, seq: u16) -> Zone {
    let g = frame_l().to_geo(Vector3::new(n, e, 0.0));
    Zone {
        shape: Shape::Circle { lat_deg: g.lat_deg, lon_deg: g.lon_deg, radius_m: r },
        inclusion,
        alt_band_rel_m: None,
        first_seq: seq,
    }
}

fn start_at(n: f64, e: f64) -> StartState {
    StartState { north_m: n, east_m: e, alt_rel_m: 45.0, heading_deg: 0.0, speed_mps: 0.0 }
}

fn wp(n: f64, e: f64) -> Waypoint {
    Waypoint {
        north_m: n,
        east_m: e,
        alt_rel_m: 45.0,
        heading_deg: None,
        speed_max_mps: None,
        item_seq: None,
    }
}

#[test]
fn every_point_of_a_zone_lies_in_a_blocked_cell() {
    let mut rng = SmallRng::seed_from_u64(3);
    for round in 0..20 {
        let cell_m = rng.gen_range(5.0..40.0);
        let margin_m = rng.gen_range(0.0..10.0);
        let c = (rng.gen_range(100.0..300.0), rng.gen_range(100.0..300.0));
        let r = rng.gen_range(1.0..60.0);
        let shape = if round % 2 == 0 {
            ShapeNe::Circle { centre: c, radius_m: r }
        } else {
            ShapeNe::Polygon(vec![c, (c.0 + r, c.1 + 5.0), (c.0 + 0.5 * r, c.1 + 2.0 * r)])
        };
        let z = ZoneNe { shape, inclusion: false, alt_band_rel_m: None, label: "z".into() };
        let win = Window::around(&[(0.0, 0.0), (400.0, 400.0)], 0.0, cell_m, 2, 3);
        let lat = Lattice::new(win, cell_m, 15.0, margin_m, vec![z.clone()]);
        let (n0, e0, n1, e1) = z.bbox_m();
        let mut inside = 0;
        for _ in 0..4000 {
            let p = (
                rng.gen_range(n0 - margin_m..n1 + margin_m),
                rng.gen_range(e0 - margin_m..e1 + margin_m),
            );
            // Points inside the zone grown by the margin.
            if z.signed_distance_m(p) > margin_m {
                continue;
            }
            inside += 1;
            let cell = lat.cell_of(Hex::from_ne_m(p.0, p.1, cell_m)).expect("inside the window");
            assert!(lat.is_blocked(cell, 0) && lat.is_blocked(cell, 1), "{p:?} free");
        }
        assert!(inside > 0);
    }
}

#[test]
fn free_cells_lie_inside_the_inclusion_zone_with_margin() {
    let cell_m = 20.0;
    let z = ZoneNe {
        shape: ShapeNe::Circle { centre: (200.0, 200.0), radius_m: 150.0 },
        inclusion: true,
        alt_band_rel_m: None,
        label: "incl".into(),
    };
    let win = Window::around(&[(0.0, 0.0), (400.0, 400.0)], 0.0, cell_m, 2, 2);
    let lat = Lattice::new(win, cell_m, 15.0, 5.0, vec![z.clone()]);
    let mut free = 0;
    for cell in 0..win.ncells() {
        if !lat.is_blocked(cell, 0) {
            free += 1;
            let p = lat.hex_of(cell).to_ne_m(cell_m);
            assert!(z.signed_distance_m(p) <= -(cell_m / 3f64.sqrt() + 5.0));
        }
    }
    assert!(free > 100);
}

#[test]
fn diagonals_do_not_cut_corners() {
    let win = Window::around(&[(0.0, 0.0), (200.0, 200.0)], 0.0, 20.0, 2, 2);
    let lat = Lattice::new(win, 20.0, 15.0, 0.0, Vec::new());
    let o = lat.cell_of(Hex::new(5, 4)).expect("cell");
    assert_eq!(lat.mask(o, 0), 0xFFF, "all 12 moves legal in open space");
    // A tiny zone on the edge neighbour at heading 0 (north): the diagonals at 30° and 330°
    // lose a flank, the edge move itself is blocked, everything else stays legal.
    let dot = ZoneNe {
        shape: ShapeNe::Circle { centre: Hex::new(6, 4).to_ne_m(20.0), radius_m: 0.1 },
        inclusion: false,
        alt_band_rel_m: None,
        label: "dot".into(),
    };
    let lat2 = Lattice::new(win, 20.0, 15.0, 0.0, vec![dot]);
    let o2 = lat2.cell_of(Hex::new(5, 4)).expect("cell");
    assert!(lat2.is_blocked(lat2.step(o2, 0), 0));
    let m = lat2.mask(o2, 0);
    assert_eq!(m & 1, 0, "edge move into the blocked cell");
    assert_eq!(m >> 1 & 1, 0, "30° diagonal would graze the blocked cell");
    assert_eq!(m >> 11 & 1, 0, "330° diagonal would graze the blocked cell");
    assert_eq!(m >> 2 & 1, 1, "60° edge move unaffected");
}

#[test]
fn vancouver_overestimates_a_diagonal_and_dodecagonal_does_not() {
    let costs = (10_000, 17_321, 7_500);
    let g = Hex::new(1, 1);
    let v = GoalHeuristic::new(Heuristic::Vancouver, VehicleMode::Vtol, g, 0, costs);
    let d = GoalHeuristic::new(Heuristic::Dodecagonal, VehicleMode::Vtol, g, 0, costs);
    assert_eq!(v.eval(Hex::new(0, 0), 0), 20_000);
    assert_eq!(d.eval(Hex::new(0, 0), 0), 17_321);
    assert_eq!(d.eval(Hex::new(0, 0), 2), 17_321 + 15_000);
}

#[test]
fn start_and_goal_inside_zones_name_the_zone() {
    let cfg = PlannerConfig::default();
    let fence = Fence { zones: vec![circle(0.0, 0.0, 50.0, false, 7)], return_point: None };
    let err = plan_mission(&cfg, &frame_l(), &fence, &start_at(0.0, 0.0), &[wp(500.0, 0.0)])
        .expect_err("start blocked");
    assert!(matches!(err, PlanError::StartBlocked { .. }), "{err}");
    assert!(err.to_string().contains("exclusion circle (fence item 7)"), "{err}");
    let err = plan_mission(
        &cfg,
        &frame_l(),
        &fence,
        &start_at(500.0, 0.0),
        &[wp(300.0, 0.0), wp(10.0, 0.0)],
    )
    .expect_err("goal blocked");
    assert!(matches!(err, PlanError::GoalBlocked { leg: 2, .. }), "{err}");
    assert!(err.to_string().contains("fence item 7"), "{err}");
}

#[test]
fn disconnected_allowed_areas_make_the_leg_unreachable() {
    let cfg = PlannerConfig::default();
    let fence = Fence {
        zones: vec![circle(0.0, 0.0, 200.0, true, 0), circle(800.0, 0.0, 200.0, true, 1)],
        return_point: None,
    };
    let err = plan_mission(&cfg, &frame_l(), &fence, &start_at(0.0, 0.0), &[wp(800.0, 0.0)])
        .expect_err("unreachable");
    assert!(matches!(err, PlanError::Unreachable { leg: 1, .. }), "{err}");
    let err = plan_mission(&cfg, &frame_l(), &fence, &start_at(0.0, 0.0), &[wp(400.0, 0.0)])
        .expect_err("outside");
    assert!(err.to_string().contains("outside the allowed area"), "{err}");
}

#[test]
fn budget_altitude_speed_and_config_failures_are_specific() {
    let none = Fence::default();
    let f = frame_l();
    let small = PlannerConfig { max_expansions: 5, ..PlannerConfig::default() };
    let err = plan_mission(&small, &f, &none, &start_at(0.0, 0.0), &[wp(2000.0, 0.0)])
        .expect_err("budget");
    assert_eq!(err, PlanError::OverBudget { leg: 1, budget: 5 });
    let high = Waypoint { alt_rel_m: 500.0, ..wp(100.0, 0.0) };
    let err = plan_mission(&PlannerConfig::default(), &f, &none, &start_at(0.0, 0.0), &[high])
        .expect_err("altitude");
    assert!(matches!(err, PlanError::AltitudeOutOfRange { leg: 1, .. }), "{err}");
    let fast = StartState { speed_mps: 60.0, ..start_at(0.0, 0.0) };
    let err = plan_mission(&PlannerConfig::default(), &f, &none, &fast, &[wp(300.0, 0.0)])
        .expect_err("speed");
    assert!(matches!(err, PlanError::SpeedInfeasible { leg: 1, .. }), "{err}");
    assert!(err.to_string().contains("HEX_VS_MAX"), "{err}");
    let bad = PlannerConfig { alt_min_m: 100.0, alt_max_m: 50.0, ..PlannerConfig::default() };
    let err =
        plan_mission(&bad, &f, &none, &start_at(0.0, 0.0), &[wp(300.0, 0.0)]).expect_err("config");
    assert!(matches!(err, PlanError::BadConfig(_)), "{err}");
    let err = plan_mission(&PlannerConfig::default(), &f, &none, &start_at(0.0, 0.0), &[])
        .expect_err("empty");
    assert_eq!(err, PlanError::NoWaypoints);
    let nan = Waypoint { east_m: f64::NAN, ..wp(100.0, 0.0) };
    let err = plan_mission(
        &PlannerConfig::default(),
        &f,
        &none,
        &start_at(0.0, 0.0),
        &[wp(50.0, 0.0), nan],
    )
    .expect_err("nan");
    assert!(matches!(err, PlanError::NotFinite { leg: 2, .. }), "{err}");
    let far = wp(4.0e12, -4.0e12);
    let err = plan_mission(&PlannerConfig::default(), &f, &none, &start_at(0.0, 0.0), &[far])
        .expect_err("far");
    assert!(matches!(err, PlanError::AreaTooLarge { .. }), "{err}");
}

#[test]
fn waypoint_heading_is_honoured_and_the_plan_ends_at_rest() {
    let goal = Waypoint { heading_deg: Some(90.0), ..wp(400.0, 200.0) };
    let plan = plan_mission(
        &PlannerConfig::default(),
        &frame_l(),
        &Fence::default(),
        &start_at(0.0, 0.0),
        &[goal],
    )
    .expect("plan");
    let last = plan.points.last().expect("points");
    assert_eq!(last.heading, heading_from_deg(90.0));
    assert_eq!(last.maneuver, Maneuver::Straight);
    assert_eq!(last.speed_mps, 0.0);
    assert!(plan.points.iter().any(|p| p.speed_mps > 5.0), "it does speed up in between");
}

#[test]
fn config_default_matches_params_toml_and_lookup_overrides() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/params/planner.toml"))
        .expect("params/planner.toml");
    let doc: toml::Value = text.parse().expect("valid TOML");
    let params = doc.get("param").and_then(|p| p.as_array()).expect("[[param]]");
    let mut names = Vec::new();
    for p in params {
        let name = p.get("name").and_then(|v| v.as_str()).expect("name").to_string();
        assert!(name.len() <= 16 && name.starts_with("HEX_"), "{name}");
        let dflt = p.get("default").and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)));
        let dflt = dflt.expect("default");
        // from_lookup with only this parameter set to its TOML default must equal Default.
        let one = PlannerConfig::from_lookup(&|n: &str| (n == name).then_some(dflt));
        assert_eq!(one, PlannerConfig::default(), "{name}");
        // And a different in-range value must change the config.
        let min = p.get("min").and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)));
        let max = p.get("max").and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)));
        let other = if dflt > min.expect("min") { min.expect("min") } else { max.expect("max") };
        let changed = PlannerConfig::from_lookup(&|n: &str| (n == name).then_some(other));
        assert_ne!(changed, PlannerConfig::default(), "{name} is not read");
        names.push(name);
    }
    assert_eq!(names.len(), 21);
    assert_eq!(PlannerConfig::from_lookup(&|_| None), PlannerConfig::default());
}
