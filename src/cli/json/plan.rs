//! `plan.json`: the contract read by tools and tests. Keys (units in the names, `alt_m`
//! relative to home):
//! `{"points":[{"lat","lon","alt_m","level","heading_deg","maneuver","speed_min_mps",
//! "speed_max_mps","speed_mps","t_s"}], "limits":{"accel_mps2","decel_mps2","cell_m","level_m"},
//! "stats":{"expansions","plan_ms","length_m","duration_s"}}`.

use hexpilot::planner::Plan;
use serde_json::{Value, json};

/// The plan as `plan.json`; `plan_ms` is the wall time the caller measured.
pub fn plan_json(plan: &Plan, plan_ms: f64) -> Value {
    let points: Vec<Value> = plan
        .points
        .iter()
        .map(|p| {
            json!({
                "lat": p.geo.lat_deg,
                "lon": p.geo.lon_deg,
                "alt_m": p.alt_rel_m,
                "level": p.level,
                "heading_deg": p.heading_deg,
                "maneuver": p.maneuver.name(),
                "speed_min_mps": p.speed_min_mps,
                "speed_max_mps": p.speed_max_mps,
                "speed_mps": p.speed_mps,
                "t_s": p.t_s,
            })
        })
        .collect();
    json!({
        "points": points,
        "limits": {
            "accel_mps2": plan.dynamics.accel_mps2,
            "decel_mps2": plan.dynamics.decel_mps2,
            "cell_m": plan.cell_m,
            "level_m": plan.level_m,
        },
        "stats": {
            "expansions": plan.expansions,
            "plan_ms": plan_ms,
            "length_m": plan.length_m,
            "duration_s": plan.duration_s,
        },
    })
}
