//! Following a time-parameterised reference path: cross-track correction, look-ahead for
//! altitude and heading, speed scheduling, and acceptance-distance waypoint switching.
//!
//! For the current segment a→b (b is the *target* point):
//! * `u` = horizontal projection of the vehicle onto a→b; the foot `c = a + min(u, 1)·(b − a)`
//!   lies on the segment's line (extended backwards, since switching happens up to one
//!   acceptance radius before a); the cross-track error is `|p − c|` (3D);
//! * along-track speed = planned speed interpolated at `u`, corrected towards the schedule
//!   (`k_s·(s_plan(t) − s)`, at most ±`schedule_frac` of it, and never above the segment's larger
//!   planned speed, so the mission's speed limits hold), raised to at least the creep
//!   speed (so a leg starting from a planned stop gets going), and capped by braking to the
//!   speed allowed at b: `√(v_b² + 2·a_brake·d_to_go)` with
//!   `v_b = min(planned v_b, √(a_corner·d_corner/(1 − cos θ)))` for a turn of θ at b;
//! * horizontal velocity target = along-track speed along a→b + `k_xt·(c − p)`;
//! * altitude reference = path altitude a look-ahead `v·t_la` beyond `u`, with the segment's
//!   climb rate as feed-forward; heading = towards b (kept when b is within 5 m horizontally);
//! * b is passed, and the next segment starts, only once the vehicle is within b's acceptance
//!   radius — so every point is passed within its radius by construction.

use super::path::RefPath;
use crate::control::{GuidanceGains, Setpoint};
use nalgebra::{Vector2, Vector3};

/// Horizontal length under which a segment counts as vertical, m.
const VERTICAL_SEGMENT_M: f64 = 0.5;
/// Horizontal distance to the target under which the heading is kept, m.
const KEEP_HEADING_M: f64 = 5.0;

/// Progress along the path.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PathStatus {
    /// Index of the point being flown towards.
    pub target_index: usize,
    /// Index of the last point passed within its acceptance radius (None before the first).
    pub passed_index: Option<usize>,
    /// Distance from the closest point of the current segment, m.
    pub cross_track_m: f64,
    /// Whether the last point was reached.
    pub finished: bool,
}

/// The follower's memory for one path.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PathFollower {
    status: PathStatus,
    time_cursor: usize,
    yaw_ref_rad: Option<f64>,
}

impl PathFollower {
    /// A follower at the start of a path.
    pub fn new() -> Self {
        Self::default()
    }

    /// Progress so far.
    pub fn status(&self) -> PathStatus {
        self.status
    }

    /// The setpoint for the vehicle at `pos_ned_m` with heading `yaw_rad`, at path time `t_s`.
    pub fn update(
        &mut self,
        path: &RefPath,
        g: &GuidanceGains,
        pos_ned_m: &Vector3<f64>,
        yaw_rad: f64,
        t_s: f64,
    ) -> Setpoint {
        let pts = path.points();
        let acc =
            |i: usize| if pts[i].acceptance_m > 0.0 { pts[i].acceptance_m } else { g.acceptance_m };
        let last = pts.len() - 1;
        if self.status.passed_index.is_none() && (pts[0].pos_ned_m - pos_ned_m).norm() <= acc(0) {
            self.status.passed_index = Some(0);
        }
        while !self.status.finished {
            let b = self.status.target_index.max(1).min(last);
            self.status.target_index = b;
            if last == 0 || (pts[b].pos_ned_m - pos_ned_m).norm() > acc(b) {
                break;
            }
            self.status.passed_index = Some(b);
            if b == last {
                self.status.finished = true;
            } else {
                self.status.target_index = b + 1;
            }
        }
        if self.status.finished || last == 0 {
            self.status.target_index = last;
            let end = pts[last].pos_ned_m;
            self.status.cross_track_m = (end - pos_ned_m).norm();
            return self.hold(g, &end, pos_ned_m, yaw_rad);
        }
        self.track(path, g, pos_ned_m, yaw_rad, t_s)
    }

    fn hold(
        &mut self,
        g: &GuidanceGains,
        target: &Vector3<f64>,
        pos: &Vector3<f64>,
        yaw: f64,
    ) -> Setpoint {
        let yaw_ref = *self.yaw_ref_rad.get_or_insert(yaw);
        hold_setpoint(g, target, pos, yaw_ref)
    }

    fn track(
        &mut self,
        path: &RefPath,
        g: &GuidanceGains,
        pos: &Vector3<f64>,
        yaw: f64,
        t_s: f64,
    ) -> Setpoint {
        let pts = path.points();
        let bi = self.status.target_index;
        let (a, b) = (&pts[bi - 1], &pts[bi]);
        let d = b.pos_ned_m - a.pos_ned_m;
        let len_h = d.xy().norm();
        if len_h < VERTICAL_SEGMENT_M {
            self.status.cross_track_m = (pos - b.pos_ned_m).xy().norm();
            return self.hold(g, &b.pos_ned_m, pos, yaw);
        }
        let dir = d.xy() / len_h;
        let rel = (pos - a.pos_ned_m).xy();
        let u_line = rel.dot(&dir) / len_h;
        let u = u_line.clamp(0.0, 1.0);
        // Perpendicular foot on the segment's line (extended backwards, not beyond b): the
        // cross-track error and the lateral correction have no along-track component.
        let foot = a.pos_ned_m + d * u_line.min(1.0);
        self.status.cross_track_m = (foot - pos).norm();

        let planned = a.speed_mps + u * (b.speed_mps - a.speed_mps);
        let s_vehicle = path.cum_len_m(bi - 1) + u * (path.cum_len_m(bi) - path.cum_len_m(bi - 1));
        let s_plan = path.arc_at_time(pts[0].t_s + t_s, &mut self.time_cursor);
        let lim = g.schedule_frac * planned;
        let sched = (g.schedule_p_per_s * (s_plan - s_vehicle)).clamp(-lim, lim);
        let v_b = corner_speed(path, bi, &dir, g).min(b.speed_mps);
        let to_go = (1.0 - u) * len_h;
        let brake = (v_b * v_b + 2.0 * g.brake_mps2 * to_go).sqrt();
        // The schedule may slow the vehicle down or let it catch up, but never beyond the
        // speeds the plan gives this segment (the mission's speed limits).
        let plan_cap = a.speed_mps.max(b.speed_mps).max(g.creep_mps);
        let mut along = (planned + sched).min(plan_cap).max(g.creep_mps).min(brake);
        if u_line > 1.0 {
            // Past b without having come within its acceptance radius (an overshoot): fly back
            // along the segment, as a position hold along-track would. Without this the creep
            // speed and the cross-track pull balance a few metres beyond b and b is never passed.
            along = along.min(g.pos_p_per_s * (1.0 - u_line) * len_h);
        }
        let lateral = (foot - pos).xy() * g.cross_track_p_per_s;
        let vel = dir * along + lateral;

        let u_ahead = (u + along * g.look_ahead_s / len_h).min(1.0);
        let alt_ref_m = -(a.pos_ned_m.z + d.z * u_ahead);
        let climb_ref_mps = -d.z / len_h * along;
        let to_b = (b.pos_ned_m - pos).xy();
        let yaw_ref = if to_b.norm() > KEEP_HEADING_M {
            to_b.y.atan2(to_b.x)
        } else {
            *self.yaw_ref_rad.get_or_insert(yaw)
        };
        self.yaw_ref_rad = Some(yaw_ref);
        Setpoint { alt_ref_m, climb_ref_mps, vel_ref_ne_mps: vel, yaw_ref_rad: yaw_ref }
    }
}

/// Speed allowed at point `bi` for the turn from direction `dir_in` onto the next segment with
/// horizontal extent (∞ if none follows; 0 at the end of the path), m/s.
fn corner_speed(path: &RefPath, bi: usize, dir_in: &Vector2<f64>, g: &GuidanceGains) -> f64 {
    let pts = path.points();
    let b = pts[bi].pos_ned_m.xy();
    let next =
        pts[bi + 1..].iter().map(|p| p.pos_ned_m.xy() - b).find(|v| v.norm() >= VERTICAL_SEGMENT_M);
    match next {
        None => 0.0,
        Some(v) => {
            let cos = dir_in.dot(&(v / v.norm()));
            let k = 1.0 - cos;
            if k < 1e-6 { f64::INFINITY } else { (g.corner_mps2 * g.corner_m / k).sqrt() }
        }
    }
}

/// The setpoint that holds `target` (NED, m) from `pos`: horizontal velocity proportional to the
/// error (`HCTL_POS_P`), capped at `HCTL_REPOS_V`; the target's altitude; heading `yaw_rad`.
pub(crate) fn hold_setpoint(
    g: &GuidanceGains,
    target: &Vector3<f64>,
    pos: &Vector3<f64>,
    yaw_rad: f64,
) -> Setpoint {
    let mut vel = (target - pos).xy() * g.pos_p_per_s;
    let n = vel.norm();
    if n > g.reposition_speed_mps {
        vel *= g.reposition_speed_mps / n;
    }
    Setpoint { alt_ref_m: -target.z, climb_ref_mps: 0.0, vel_ref_ne_mps: vel, yaw_ref_rad: yaw_rad }
}
