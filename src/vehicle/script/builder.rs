//! Compiles what the vehicle is asked to do into a script, planning every travel leg on
//! the honeycomb around the fence: a mission (its navigation steps), a return to launch, a goto
//! and a takeoff. Consecutive fly-through waypoints are planned as one multi-leg plan so the
//! speed profile runs through them; a waypoint with a hold time ends the plan at hover.

use super::ops::Op;
use super::path::{LegEnd, ref_path};
use crate::geo::LocalFrame;
use crate::mission::fence::Fence;
use crate::mission::nav::{NavAction, NavPoint, NavStep};
use crate::planner::mission::{StartState, Waypoint, plan_mission};
use crate::vehicle::config::VehicleConfig;
use nalgebra::Vector3;

/// What a script is built from.
pub struct BuildContext<'a> {
    /// Settings.
    pub cfg: &'a VehicleConfig,
    /// The local frame around home.
    pub frame: &'a LocalFrame,
    /// The fence to plan around.
    pub fence: &'a Fence,
}

/// A leg target being collected into a plan.
struct Goal {
    pos_ned_m: Vector3<f64>,
    acceptance_m: f64,
    heading_deg: Option<f64>,
    seq: Option<u16>,
    /// Straight speed limit on the leg to this goal, m/s.
    speed_max_mps: f64,
    /// Items reached together with this goal (speed changes, camera items after it).
    trailing: Vec<u16>,
}

/// The builder's running state: where the vehicle will be when the ops so far are flown.
pub struct Builder<'a> {
    ctx: BuildContext<'a>,
    ops: Vec<Op>,
    pos_ned_m: Vector3<f64>,
    speed_limit_mps: f64,
    pending: Vec<Goal>,
    landed: bool,
}

impl<'a> Builder<'a> {
    /// Starts at `pos_ned_m` with the mission cruise speed `speed_mps`.
    pub fn new(ctx: BuildContext<'a>, pos_ned_m: Vector3<f64>, speed_mps: f64) -> Self {
        Self {
            ctx,
            ops: Vec::new(),
            pos_ned_m,
            speed_limit_mps: speed_mps,
            pending: Vec::new(),
            landed: false,
        }
    }

    /// The ops built, ending with a disarm if the script lands.
    ///
    /// # Errors
    /// A readable planning failure.
    pub fn finish(mut self) -> Result<Vec<Op>, String> {
        self.flush()?;
        if self.landed {
            self.ops.push(Op::Disarm { after_s: self.ctx.cfg.disarm_after_land_s });
        }
        Ok(self.ops)
    }

    fn ned(&self, p: &NavPoint) -> Vector3<f64> {
        let (n, e) = self.ctx.frame.to_ne_m(p.lat_deg, p.lon_deg);
        Vector3::new(n, e, -p.alt_rel_m)
    }

    /// Adds one mission step.
    ///
    /// # Errors
    /// A readable planning failure.
    pub fn step(&mut self, s: &NavStep) -> Result<(), String> {
        match s.action {
            NavAction::Takeoff { alt_rel_m, .. } => {
                self.flush()?;
                self.climb_to(alt_rel_m.max(1.0), Some(s.seq));
            }
            NavAction::Waypoint { to, hold_s, acceptance_m, yaw_deg } => {
                let acc = acceptance_m.unwrap_or(self.ctx.cfg.acceptance_m);
                self.goal(self.ned(&to), acc, yaw_deg, Some(s.seq));
                if hold_s > 0.0 {
                    self.flush()?;
                    self.ops.push(Op::Wait {
                        pos_ned_m: self.pos_ned_m,
                        duration_s: hold_s,
                        yaw_rad: yaw_deg.map(f64::to_radians),
                        seq: None,
                    });
                }
            }
            NavAction::LoiterTime { at, time_s } => {
                if let Some(p) = at {
                    self.goal(self.ned(&p), self.ctx.cfg.acceptance_m, None, None);
                }
                self.flush()?;
                self.ops.push(Op::Wait {
                    pos_ned_m: self.pos_ned_m,
                    duration_s: time_s,
                    yaw_rad: None,
                    seq: Some(s.seq),
                });
            }
            NavAction::Delay { delay_s } => {
                self.flush()?;
                self.ops.push(Op::Wait {
                    pos_ned_m: self.pos_ned_m,
                    duration_s: delay_s,
                    yaw_rad: None,
                    seq: Some(s.seq),
                });
            }
            NavAction::ChangeSpeed { speed_mps } => {
                // Applies to the following legs; no need to stop the plan here.
                self.speed_limit_mps = speed_mps;
                self.trailing_or_reached(s.seq);
            }
            NavAction::Land { at } => self.land(at, Some(s.seq))?,
            NavAction::ReturnToLaunch => self.return_home(Some(s.seq))?,
            NavAction::NoOp => self.trailing_or_reached(s.seq),
        }
        Ok(())
    }

    /// An item with nothing to fly: reached with the pending goal before it, or at once.
    fn trailing_or_reached(&mut self, seq: u16) {
        match self.pending.last_mut() {
            Some(g) => g.trailing.push(seq),
            None => self.ops.push(Op::Reached { seq }),
        }
    }

    /// Climbs vertically to `alt_rel_m` above home.
    pub fn climb_to(&mut self, alt_rel_m: f64, seq: Option<u16>) {
        let target = Vector3::new(self.pos_ned_m.x, self.pos_ned_m.y, -alt_rel_m);
        self.ops.push(Op::Climb { target_ned_m: target, seq });
        self.pos_ned_m = target;
        self.landed = false;
    }

    /// Flies to `pos_ned_m` (planned), then the script continues from there.
    pub fn goal(
        &mut self,
        pos_ned_m: Vector3<f64>,
        acceptance_m: f64,
        heading_deg: Option<f64>,
        seq: Option<u16>,
    ) {
        let speed_max_mps = self.speed_limit_mps;
        self.pending.push(Goal {
            pos_ned_m,
            acceptance_m,
            heading_deg,
            seq,
            speed_max_mps,
            trailing: Vec::new(),
        });
    }

    /// Lands at `at` (lat, lon) or where the previous ops end.
    ///
    /// # Errors
    /// A readable planning failure.
    pub fn land(&mut self, at: Option<(f64, f64)>, seq: Option<u16>) -> Result<(), String> {
        if let Some((lat, lon)) = at {
            let (n, e) = self.ctx.frame.to_ne_m(lat, lon);
            let here = self.pending.last().map_or(self.pos_ned_m, |g| g.pos_ned_m);
            if (Vector3::new(n, e, here.z) - here).norm() > 1.0 {
                self.goal(Vector3::new(n, e, here.z), self.ctx.cfg.acceptance_m, None, None);
            }
        }
        self.flush()?;
        self.ops.push(Op::Land { north_m: self.pos_ned_m.x, east_m: self.pos_ned_m.y, seq });
        self.pos_ned_m.z = 0.0;
        self.landed = true;
        Ok(())
    }

    /// Climbs to the return altitude, flies home around the fence and lands there.
    ///
    /// # Errors
    /// A readable planning failure.
    pub fn return_home(&mut self, seq: Option<u16>) -> Result<(), String> {
        self.flush()?;
        if let Some(seq) = seq {
            // As PX4: a Return item is current and reached when the return begins.
            self.ops.push(Op::Reached { seq });
        }
        let alt = self.ctx.cfg.rtl_alt_m.max(-self.pos_ned_m.z);
        if (alt + self.pos_ned_m.z).abs() > 0.5 {
            self.climb_to(alt, None);
        }
        if self.pos_ned_m.xy().norm() > 1.0 {
            self.goal(Vector3::new(0.0, 0.0, -alt), self.ctx.cfg.acceptance_m, None, None);
        }
        self.land(None, None)
    }

    /// Plans the pending goals as one multi-leg plan and appends the path to fly.
    fn flush(&mut self) -> Result<(), String> {
        if self.pending.is_empty() {
            return Ok(());
        }
        let goals = std::mem::take(&mut self.pending);
        if self.landed || -self.pos_ned_m.z < self.ctx.cfg.min_level_alt_m() - 0.5 {
            // Legs are planned on flight levels: climb to the lowest one first.
            self.climb_to(self.ctx.cfg.min_level_alt_m(), None);
        }
        let start = StartState {
            north_m: self.pos_ned_m.x,
            east_m: self.pos_ned_m.y,
            alt_rel_m: -self.pos_ned_m.z,
            heading_deg: 0.0,
            speed_mps: 0.0,
        };
        // Legs run on flight levels; a goal above or below them is planned at the nearest
        // level and the leg's last segment climbs or descends to its exact altitude.
        let (lo, hi) = self.ctx.cfg.level_alt_range_m();
        let waypoints: Vec<Waypoint> = goals
            .iter()
            .map(|g| Waypoint {
                north_m: g.pos_ned_m.x,
                east_m: g.pos_ned_m.y,
                alt_rel_m: (-g.pos_ned_m.z).clamp(lo, hi),
                heading_deg: g.heading_deg,
                speed_max_mps: Some(g.speed_max_mps),
                item_seq: g.seq,
            })
            .collect();
        let plan =
            plan_mission(&self.ctx.cfg.planner, self.ctx.frame, self.ctx.fence, &start, &waypoints)
                .map_err(|e| e.to_string())?;
        let ends: Vec<LegEnd> = goals
            .iter()
            .map(|g| LegEnd { pos_ned_m: g.pos_ned_m, acceptance_m: g.acceptance_m })
            .collect();
        let (path, leg_points) =
            ref_path(&plan, self.pos_ned_m, &ends).map_err(|e| e.to_string())?;
        let mut marks = Vec::new();
        for (g, idx) in goals.iter().zip(&leg_points) {
            marks.extend(g.seq.iter().chain(&g.trailing).map(|s| (*idx, *s)));
        }
        self.ops.push(Op::Follow { path, marks });
        if let Some(last) = goals.last() {
            self.pos_ned_m = last.pos_ned_m;
        }
        Ok(())
    }
}

/// The script of a mission's steps flown from `pos_ned_m` (on the ground: with a takeoff to
/// MIS_TAKEOFF_ALT first unless the mission starts with one).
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
    let takeoff_alt = ctx.cfg.takeoff_alt_m;
    let mut b = Builder::new(ctx, pos_ned_m, speed_mps);
    b.landed = on_ground;
    let starts_with_takeoff = steps
        .iter()
        .find(|s| s.action != NavAction::NoOp)
        .is_some_and(|s| matches!(s.action, NavAction::Takeoff { .. }));
    if on_ground && !starts_with_takeoff {
        b.climb_to(takeoff_alt, None);
    }
    for s in steps {
        b.step(s)?;
    }
    b.finish()
}
