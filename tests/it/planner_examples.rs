//! The shipped example missions plan with default parameters, as the vehicle would fly them,
//! every waypoint on a flight level at its own altitude.

use hexpilot::geo::LocalFrame;
use hexpilot::mission_file::MissionFile;
use hexpilot::params::ParamStore;
use hexpilot::planner::Maneuver;
use hexpilot::vehicle::config::VehicleConfig;
use hexpilot::vehicle::script::route::home_route;
use hexpilot::vehicle::script::route_plan::route_plan;
use std::path::Path;

#[test]
fn every_example_plans_with_defaults() {
    let cfg = VehicleConfig::from_params(&ParamStore::from_embedded().expect("params"));
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .expect("examples/")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".plan") || n.ends_with(".waypoints"))
        .collect();
    names.sort();
    for must in ["cruise_15m.plan", "simple_10_20m.plan", "short_hop.plan", "long_loop.plan"] {
        assert!(names.iter().any(|n| n == must), "examples/{must} is missing");
    }
    for name in &names {
        let name = name.as_str();
        let m = MissionFile::load(&dir.join(name)).expect(name);
        let route =
            home_route(&cfg, &m.home, &m.items, &m.fence).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (plan, _) = route_plan(&route, &LocalFrame::new(m.home), cfg.planner.vz_mps)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        eprintln!(
            "{name}: {} points, {:.0} m, {:.0} s, {} expansions",
            plan.points.len(),
            plan.length_m,
            plan.duration_s,
            plan.expansions
        );
        assert_eq!(plan.points[0].maneuver, Maneuver::Start, "{name}");
        assert_eq!(plan.points[1].maneuver, Maneuver::Takeoff, "{name}");
        assert_eq!(plan.points.last().map(|p| p.maneuver), Some(Maneuver::Land), "{name}");
        assert!(plan.points.windows(2).all(|w| w[1].t_s >= w[0].t_s), "{name}: time runs forward");
        // Altitudes as written: each waypoint's goal point flies at the item's altitude.
        for leg in &plan.legs {
            let Some(it) = m.items.iter().find(|it| Some(it.seq) == leg.item_seq) else { continue };
            if it.command != 16 {
                continue;
            }
            let want = it.alt_rel_m(m.home.alt_amsl_m);
            let got = plan.points[leg.goal_point].alt_rel_m;
            assert!(
                (got - want).abs() < 0.05,
                "{name}: item {} at {want} m planned at {got} m",
                it.seq
            );
        }
    }
}
