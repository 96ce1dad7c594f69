//! The shipped example missions plan with default parameters.

use hexpilot::mission_file::MissionFile;
use hexpilot::planner::{Maneuver, PlannerConfig, plan_items};
use std::path::Path;

#[test]
fn every_example_plans_with_defaults() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    for name in ["short_hop.plan", "nfz_detour.plan", "long_loop.plan", "home_square.waypoints"] {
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
    }
}
