//! The shipped example missions plan with default parameters, every waypoint on a flight level
//! at its own altitude.

use hexpilot::mission_file::MissionFile;
use hexpilot::planner::{Maneuver, PlannerConfig, plan_items};
use std::path::Path;

#[test]
fn every_example_plans_with_defaults() {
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
        let plan = plan_items(&PlannerConfig::default(), &m.home, &m.items, &m.fence)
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
