//! Compiles a [`Route`] into the script the vehicle flies: every piece becomes an op, every
//! travel a guidance reference path that starts at the exact position the travel starts from and
//! ends each leg at the exact waypoint, with marks reporting the items reached along it.

use super::ops::Op;
use super::path::ref_path;
use super::route::{BuildContext, Route, Segment, mission_route};
use crate::mission::nav::NavStep;
use nalgebra::Vector3;

/// The ops of `route`, in flight order.
///
/// # Errors
/// A travel whose plan gives no usable reference path (empty or not finite).
pub fn compile(route: Route) -> Result<Vec<Op>, String> {
    let mut ops = Vec::with_capacity(route.segments.len());
    for s in route.segments {
        ops.push(match s {
            Segment::Climb { target_ned_m, seq } => Op::Climb { target_ned_m, seq },
            Segment::Travel(t) => {
                let (path, leg_points) =
                    ref_path(&t.plan, t.from_ned_m, &t.ends).map_err(|e| e.to_string())?;
                let marks = leg_points
                    .iter()
                    .zip(&t.reached)
                    .flat_map(|(idx, seqs)| seqs.iter().map(move |s| (*idx, *s)))
                    .collect();
                Op::Follow { path, marks, travel: Box::new(t) }
            }
            Segment::Wait { pos_ned_m, duration_s, yaw_rad, seq } => {
                Op::Wait { pos_ned_m, duration_s, yaw_rad, seq }
            }
            Segment::Land { north_m, east_m, seq } => Op::Land { north_m, east_m, seq },
            Segment::Reached { seq } => Op::Reached { seq },
            Segment::Disarm { after_s } => Op::Disarm { after_s },
        });
    }
    Ok(ops)
}

/// The script of a mission's steps flown from `pos_ned_m`: [`mission_route`], compiled.
///
/// # Errors
/// A readable planning failure naming the item, leg or zone.
pub fn mission_script(
    ctx: BuildContext<'_>,
    steps: &[NavStep],
    pos_ned_m: Vector3<f64>,
    on_ground: bool,
    speed_mps: f64,
) -> Result<Vec<Op>, String> {
    compile(mission_route(ctx, steps, pos_ned_m, on_ground, speed_mps).map_err(|e| e.to_string())?)
}
