//! Mission items → a start state and waypoint goals, and planning them with takeoff and
//! landing points added.
//!
//! * `NAV_TAKEOFF` (22): the plan starts at home on the ground and climbs vertically to the
//!   takeoff altitude (a `takeoff` point), raised or lowered to the nearest flight level
//!   between `HEX_ALT_MIN_M` and `HEX_ALT_MAX_M`. Without a takeoff item the vehicle is
//!   assumed on the ground at home and climbs to the first waypoint's altitude.
//! * `NAV_WAYPOINT` (16): a goal; a finite param4 (yaw, degrees) is the required arrival
//!   course. `NAV_LOITER_*` (17–19): a goal without heading.
//! * `DO_CHANGE_SPEED` (178): param2 > 0 becomes the Straight speed limit of later legs.
//! * `NAV_LAND` (21): a goal at the land position (or none if lat/lon are 0) at the current
//!   altitude, then a vertical `land` point; planning stops there. `NAV_RETURN_TO_LAUNCH` (20):
//!   the same with home as the land position.
//! * Other commands are not flown by the planner and are skipped.

use super::config::PlannerConfig;
use super::error::PlanError;
use super::mission::{StartState, Waypoint, plan_mission};
use super::plan::{Maneuver, Plan, PlanPoint};
use crate::geo::{GeoPoint, LocalFrame};
use crate::mission::fence::Fence;
use crate::mission::item::{MissionItem, cmd, frame};
use nalgebra::Vector3;

/// A mission as the planner sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// Where the airborne plan starts (after the vertical takeoff).
    pub start: StartState,
    /// The goals in order.
    pub goals: Vec<Waypoint>,
    /// Whether the plan ends with a vertical landing.
    pub land_at_end: bool,
}

fn position(
    it: &MissionItem,
    frame_l: &LocalFrame,
    home: &GeoPoint,
) -> Result<(f64, f64, f64), PlanError> {
    if !frame::is_global(it.frame) {
        return Err(PlanError::BadItem {
            seq: it.seq,
            why: format!(
                "frame {} carries no position; use MAV_FRAME_GLOBAL_RELATIVE_ALT (3)",
                it.frame
            ),
        });
    }
    let (n, e) = frame_l.to_ne_m(it.lat_deg(), it.lon_deg());
    Ok((n, e, it.alt_rel_m(home.alt_amsl_m)))
}

/// Interprets `items` (mission list, seq order) around `home`.
///
/// # Errors
/// [`PlanError::NoWaypoints`] or [`PlanError::BadItem`].
pub fn route_from_items(items: &[MissionItem], home: &GeoPoint) -> Result<Route, PlanError> {
    let fr = LocalFrame::new(*home);
    let mut takeoff_alt: Option<f64> = None;
    let mut speed: Option<f64> = None;
    let mut goals: Vec<Waypoint> = Vec::new();
    let mut land_at_end = false;
    for it in items {
        let wp = |(n, e, alt): (f64, f64, f64), heading: Option<f64>| Waypoint {
            north_m: n,
            east_m: e,
            alt_rel_m: alt,
            heading_deg: heading,
            speed_max_mps: speed,
            item_seq: Some(it.seq),
        };
        match it.command {
            cmd::NAV_TAKEOFF if goals.is_empty() => {
                let z = f64::from(it.z);
                takeoff_alt = Some(if frame::is_global(it.frame) {
                    it.alt_rel_m(home.alt_amsl_m)
                } else {
                    z
                });
            }
            cmd::NAV_WAYPOINT => {
                let yaw = f64::from(it.param4);
                goals.push(wp(position(it, &fr, home)?, yaw.is_finite().then_some(yaw)));
            }
            cmd::NAV_LOITER_UNLIM | cmd::NAV_LOITER_TURNS | cmd::NAV_LOITER_TIME => {
                goals.push(wp(position(it, &fr, home)?, None));
            }
            cmd::DO_CHANGE_SPEED if it.param2 > 0.0 => speed = Some(f64::from(it.param2)),
            cmd::NAV_LAND | cmd::NAV_RETURN_TO_LAUNCH => {
                let alt = goals.last().map(|g| g.alt_rel_m).or(takeoff_alt).unwrap_or(0.0);
                let (n, e) = if it.command == cmd::NAV_RETURN_TO_LAUNCH {
                    (0.0, 0.0)
                } else if it.x == 0 && it.y == 0 {
                    goals.last().map_or((0.0, 0.0), |g| (g.north_m, g.east_m))
                } else {
                    let p = position(it, &fr, home)?;
                    (p.0, p.1)
                };
                goals.push(wp((n, e, alt), None));
                land_at_end = true;
                break;
            }
            _ => {}
        }
    }
    let first_alt = goals.first().map(|g| g.alt_rel_m).ok_or(PlanError::NoWaypoints)?;
    let alt = takeoff_alt.unwrap_or(first_alt);
    let start =
        StartState { north_m: 0.0, east_m: 0.0, alt_rel_m: alt, heading_deg: 0.0, speed_mps: 0.0 };
    Ok(Route { start, goals, land_at_end })
}

/// Plans mission `items` from the ground at `home` around `fence`, adding the vertical
/// takeoff at the start and, for a final Land or Return, the vertical landing.
///
/// # Errors
/// Any [`PlanError`].
pub fn plan_items(
    cfg: &PlannerConfig,
    home: &GeoPoint,
    items: &[MissionItem],
    fence: &Fence,
) -> Result<Plan, PlanError> {
    let mut route = route_from_items(items, home)?;
    // The vertical takeoff ends on a flight level: a takeoff altitude outside the levels is
    // raised or lowered to the nearest one (waypoint altitudes outside them are errors).
    let (lmin, lmax) = cfg.level_range();
    let (lo, hi) = (f64::from(lmin) * cfg.level_m, f64::from(lmax) * cfg.level_m);
    if lo <= hi {
        route.start.alt_rel_m = route.start.alt_rel_m.clamp(lo, hi);
    }
    let fr = LocalFrame::new(*home);
    let mut plan = plan_mission(cfg, &fr, fence, &route.start, &route.goals)?;
    let climb_s = plan.points[0].alt_rel_m / cfg.vz_mps;
    for p in &mut plan.points {
        p.t_s += climb_s;
    }
    for l in &mut plan.legs {
        l.goal_point += 1;
    }
    let ground = |p: &PlanPoint, maneuver: Maneuver, t_s: f64| PlanPoint {
        ned_m: [p.ned_m[0], p.ned_m[1], 0.0],
        geo: fr.to_geo(Vector3::new(p.ned_m[0], p.ned_m[1], 0.0)),
        alt_rel_m: 0.0,
        maneuver,
        speed_min_mps: 0.0,
        speed_max_mps: 0.0,
        speed_mps: 0.0,
        t_s,
        ..p.clone()
    };
    let first = ground(&plan.points[0], Maneuver::Start, 0.0);
    plan.points[0].maneuver = Maneuver::Takeoff;
    plan.points.insert(0, first);
    plan.length_m += plan.points[1].alt_rel_m;
    if route.land_at_end {
        let last = plan.points.last().expect("a plan has points").clone();
        let t = last.t_s + last.alt_rel_m / cfg.vz_mps;
        plan.points.push(ground(&last, Maneuver::Land, t));
        plan.length_m += last.alt_rel_m;
    }
    plan.duration_s = plan.points.last().map_or(0.0, |p| p.t_s);
    Ok(plan)
}
