//! The shipped example missions plan with default parameters, as the vehicle would fly them.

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
    for name in ["short_hop.plan", "nfz_detour.plan", "long_loop.plan", "home_square.waypoints"] {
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
    }
}
