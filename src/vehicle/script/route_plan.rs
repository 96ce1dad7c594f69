//! A route as one planner [`Plan`]: what `hexpilot plan` writes and `hexpilot smooth` smooths.
//! The travels' points in flight order, with the vertical pieces the planner does not plan:
//! a `start` point where the route begins, a `takeoff` point for each climb from the ground
//! (`pitch` for a climb in the air) and a `land` point for each touchdown. Climbs and landings
//! take `altitude / HEX_VZ`, waits their duration (a time gap at one point); the travels keep
//! their own timing, offset to start where the previous piece ends.

use super::path::LegEnd;
use super::route::{Route, Segment, Travel};
use crate::geo::LocalFrame;
use crate::planner::{LegInfo, Maneuver, Plan, PlanPoint};
use nalgebra::Vector3;

/// Why a route has no plan to show.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the mission has no leg to fly; add a waypoint (NAV_WAYPOINT, 16)")]
pub struct NoLegs;

/// The whole route as one plan, with each leg's exact end (for the reference path).
///
/// # Errors
/// [`NoLegs`] if the route has no travel.
pub fn route_plan(
    route: &Route,
    frame: &LocalFrame,
    vz_mps: f64,
) -> Result<(Plan, Vec<LegEnd>), NoLegs> {
    let first = route.travels().next().ok_or(NoLegs)?;
    let template = first.plan.points.first().ok_or(NoLegs)?;
    let mut m = Merge {
        plan: Plan {
            points: Vec::new(),
            legs: Vec::new(),
            length_m: 0.0,
            duration_s: 0.0,
            expansions: 0,
            dynamics: first.plan.dynamics,
            cell_m: first.plan.cell_m,
            level_m: first.plan.level_m,
            // Each travel places its own levels; points carry their altitude, and the level
            // indices of the merged plan are those of the first travel's grid.
            level_base_m: first.plan.level_base_m,
        },
        ends: Vec::new(),
        t_s: 0.0,
        frame,
        vz_mps: vz_mps.max(1e-3),
    };
    m.plan.points.push(m.vertical(template, route.start_ned_m, Maneuver::Start));
    for s in &route.segments {
        match s {
            Segment::Climb { target_ned_m, .. } => m.climb(*target_ned_m),
            Segment::Travel(t) => m.travel(t),
            Segment::Wait { duration_s, .. } => m.t_s += duration_s,
            Segment::Land { north_m, east_m, .. } => m.climb(Vector3::new(*north_m, *east_m, 0.0)),
            Segment::Reached { .. } | Segment::Disarm { .. } => {}
        }
    }
    m.plan.duration_s = m.t_s;
    Ok((m.plan, m.ends))
}

struct Merge<'a> {
    plan: Plan,
    ends: Vec<LegEnd>,
    t_s: f64,
    frame: &'a LocalFrame,
    vz_mps: f64,
}

impl Merge<'_> {
    fn last(&self) -> &PlanPoint {
        // The start point is pushed first and points are never removed.
        &self.plan.points[self.plan.points.len() - 1]
    }

    /// A point at `pos_ned_m` (no speed, the current time) shaped like `like`.
    fn vertical(&self, like: &PlanPoint, pos_ned_m: Vector3<f64>, maneuver: Maneuver) -> PlanPoint {
        let alt = 0.0 - pos_ned_m.z; // +0.0 on the ground, not -0.0
        PlanPoint {
            ned_m: [pos_ned_m.x, pos_ned_m.y, pos_ned_m.z],
            geo: self.frame.to_geo(pos_ned_m),
            alt_rel_m: alt,
            level: (alt / self.plan.level_m).round() as i32,
            maneuver,
            speed_min_mps: 0.0,
            speed_max_mps: 0.0,
            speed_mps: 0.0,
            t_s: self.t_s,
            leg: self.plan.legs.len().saturating_sub(1),
            ..like.clone()
        }
    }

    /// A vertical climb or descent (to the ground: a landing) from the last point.
    fn climb(&mut self, target_ned_m: Vector3<f64>) {
        let last = self.last().clone();
        let dz = (target_ned_m.z - last.ned_m[2]).abs();
        let maneuver = match (last.alt_rel_m < 0.5, target_ned_m.z > -0.5) {
            (_, true) => Maneuver::Land,
            (true, false) => Maneuver::Takeoff,
            (false, false) => Maneuver::Pitch,
        };
        self.t_s += dz / self.vz_mps;
        self.plan.length_m += dz;
        let p = self.vertical(&last, target_ned_m, maneuver);
        self.plan.points.push(p);
    }

    /// A travel's points after its start (the start is where the route already is).
    fn travel(&mut self, t: &Travel) {
        let base = self.plan.points.len() - 1;
        let legs0 = self.plan.legs.len();
        for p in t.plan.points.iter().skip(1) {
            let mut q = p.clone();
            q.t_s += self.t_s;
            q.leg += legs0;
            self.plan.points.push(q);
        }
        self.plan.legs.extend(
            t.plan.legs.iter().map(|l| LegInfo { goal_point: l.goal_point + base, ..l.clone() }),
        );
        self.ends.extend(t.ends.iter().copied());
        self.t_s += t.plan.duration_s;
        self.plan.length_m += t.plan.length_m;
        self.plan.expansions += t.plan.expansions;
    }
}
