//! The planner's plan → the guidance's reference path. The plan runs through cell centres; the
//! path starts at the vehicle's exact position and each leg ends at the exact waypoint, so the
//! vehicle passes every waypoint within its own acceptance radius.

use crate::guidance::{GuidanceError, RefPath, RefPoint};
use crate::planner::plan::Plan;
use nalgebra::Vector3;

/// A leg's end as the mission gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegEnd {
    /// Exact target, NED m.
    pub pos_ned_m: Vector3<f64>,
    /// Acceptance radius there, m.
    pub acceptance_m: f64,
}

/// The reference path for `plan`, with the index of each leg's end point in it.
///
/// # Errors
/// If the plan is empty or its points are not finite.
pub fn ref_path(
    plan: &Plan,
    start_ned_m: Vector3<f64>,
    ends: &[LegEnd],
) -> Result<(RefPath, Vec<usize>), GuidanceError> {
    let mut goal_of_point = vec![None; plan.points.len()];
    for (leg, info) in plan.legs.iter().enumerate() {
        if let Some(slot) = goal_of_point.get_mut(info.goal_point) {
            *slot = Some(leg);
        }
    }
    let mut pts: Vec<RefPoint> = Vec::with_capacity(plan.points.len());
    let mut leg_ends = Vec::with_capacity(ends.len());
    let mut replaced_centre: Option<[f64; 3]> = None;
    for (i, p) in plan.points.iter().enumerate() {
        // Turns in place at a goal cell (same centre, zero duration) would send the vehicle
        // from the exact waypoint back to the cell centre: skip them.
        if goal_of_point[i].is_none()
            && replaced_centre == Some(p.ned_m)
            && i + 1 < plan.points.len()
        {
            continue;
        }
        replaced_centre =
            goal_of_point[i].map(|_| p.ned_m).or(replaced_centre.filter(|c| *c == p.ned_m));
        let (pos, acc) = match (i, goal_of_point[i].and_then(|l| ends.get(l))) {
            (_, Some(end)) => (end.pos_ned_m, end.acceptance_m),
            (0, None) => (start_ned_m, 0.0),
            _ => (Vector3::new(p.ned_m[0], p.ned_m[1], p.ned_m[2]), 0.0),
        };
        let t_s = pts.last().map_or(p.t_s, |q: &RefPoint| p.t_s.max(q.t_s));
        pts.push(RefPoint {
            pos_ned_m: pos,
            speed_mps: p.speed_mps.max(0.0),
            t_s,
            acceptance_m: acc,
        });
        if goal_of_point[i].is_some() {
            leg_ends.push(pts.len() - 1);
        }
    }
    Ok((RefPath::new(pts)?, leg_ends))
}
