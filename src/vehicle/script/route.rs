//! The mission interpreter, second stage: navigation steps (`mission::nav::steps`) → the route
//! the vehicle flies, with every travel leg planned on the honeycomb around the fence. Pure:
//! the vehicle compiles the route into a script ([`super::builder`]); `hexpilot plan` and
//! `hexpilot smooth` show and smooth the same route ([`home_route`], [`super::route_plan`]), so
//! what the planner tool prints is what the vehicle flies.
//!
//! Consecutive fly-through waypoints are planned as one multi-leg plan (a [`Travel`]) so the
//! speed profile runs through them; a waypoint with a hold time, a loiter, a delay, a landing or
//! a return ends the plan at hover. Legs run on flight levels: from the ground (or below the
//! lowest level) the route climbs to the lowest level first.

use super::path::LegEnd;
use crate::geo::{GeoPoint, LocalFrame};
use crate::mission::fence::Fence;
use crate::mission::item::MissionItem;
use crate::mission::nav::{NavAction, NavError, NavPoint, NavStep, steps};
use crate::planner::mission::{StartState, Waypoint, plan_mission};
use crate::planner::{Plan, PlanError};
use crate::vehicle::config::VehicleConfig;
use nalgebra::Vector3;
use thiserror::Error;

/// What a route is planned with.
pub struct BuildContext<'a> {
    /// Settings.
    pub cfg: &'a VehicleConfig,
    /// The local frame around home.
    pub frame: &'a LocalFrame,
    /// The fence to plan around.
    pub fence: &'a Fence,
}

/// Why a route cannot be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RouteError {
    /// The items cannot be interpreted (a bad DO_JUMP, an item without a position).
    #[error(transparent)]
    Steps(#[from] NavError),
    /// A leg cannot be planned.
    #[error(transparent)]
    Plan(#[from] PlanError),
}

/// One planner call: fly-through goals planned as one multi-leg plan from a hover.
#[derive(Debug, Clone, PartialEq)]
pub struct Travel {
    /// Exact position the travel starts from, NED m from home.
    pub from_ned_m: Vector3<f64>,
    /// The start state given to the planner.
    pub start: StartState,
    /// The goals given to the planner (altitudes clamped to the flight levels).
    pub goals: Vec<Waypoint>,
    /// The exact end of each leg (the mission's position and acceptance radius).
    pub ends: Vec<LegEnd>,
    /// Mission items reached at each leg's end, in order (the goal's own item first).
    pub reached: Vec<Vec<u16>>,
    /// The planner's output.
    pub plan: Plan,
}

/// One piece of a route.
#[derive(Debug, Clone, PartialEq)]
pub enum Segment {
    /// Climb (or descend) vertically to `target_ned_m`.
    Climb {
        /// Target, NED m.
        target_ned_m: Vector3<f64>,
        /// Mission item, if any.
        seq: Option<u16>,
    },
    /// Fly a planned multi-leg plan.
    Travel(Travel),
    /// Hover at a point for a while.
    Wait {
        /// Where, NED m.
        pos_ned_m: Vector3<f64>,
        /// How long, s.
        duration_s: f64,
        /// Heading to hold, rad (`None` = the heading when the wait begins).
        yaw_rad: Option<f64>,
        /// Mission item, if any.
        seq: Option<u16>,
    },
    /// Descend and touch down over a point.
    Land {
        /// North, m.
        north_m: f64,
        /// East, m.
        east_m: f64,
        /// Mission item, if any.
        seq: Option<u16>,
    },
    /// A mission item with nothing to fly: reached at once.
    Reached {
        /// The item.
        seq: u16,
    },
    /// Wait on the ground, then disarm.
    Disarm {
        /// Seconds after touchdown.
        after_s: f64,
    },
}

/// What the vehicle will fly, in order, from `start_ned_m`.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// Where the route starts, NED m from home.
    pub start_ned_m: Vector3<f64>,
    /// The pieces in flight order.
    pub segments: Vec<Segment>,
}

impl Route {
    /// The planned travels in flight order.
    pub fn travels(&self) -> impl Iterator<Item = &Travel> {
        self.segments.iter().filter_map(|s| match s {
            Segment::Travel(t) => Some(t),
            _ => None,
        })
    }
}

/// A leg target being collected into a travel.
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

/// The route being built: where the vehicle will be when the segments so far are flown.
pub struct RouteBuilder<'a> {
    ctx: BuildContext<'a>,
    start_ned_m: Vector3<f64>,
    segments: Vec<Segment>,
    pos_ned_m: Vector3<f64>,
    speed_limit_mps: f64,
    pending: Vec<Goal>,
    landed: bool,
}

impl<'a> RouteBuilder<'a> {
    /// Starts in the air at `pos_ned_m` with the cruise speed `speed_mps`.
    pub fn new(ctx: BuildContext<'a>, pos_ned_m: Vector3<f64>, speed_mps: f64) -> Self {
        Self {
            ctx,
            start_ned_m: pos_ned_m,
            segments: Vec::new(),
            pos_ned_m,
            speed_limit_mps: speed_mps,
            pending: Vec::new(),
            landed: false,
        }
    }

    /// The route built, ending with a disarm if it lands.
    ///
    /// # Errors
    /// A leg that cannot be planned.
    pub fn finish(mut self) -> Result<Route, RouteError> {
        self.flush()?;
        if self.landed {
            self.segments.push(Segment::Disarm { after_s: self.ctx.cfg.disarm_after_land_s });
        }
        Ok(Route { start_ned_m: self.start_ned_m, segments: self.segments })
    }

    fn ned(&self, p: &NavPoint) -> Vector3<f64> {
        let (n, e) = self.ctx.frame.to_ne_m(p.lat_deg, p.lon_deg);
        Vector3::new(n, e, -p.alt_rel_m)
    }

    fn wait(&mut self, duration_s: f64, yaw_rad: Option<f64>, seq: Option<u16>) {
        let pos_ned_m = self.pos_ned_m;
        self.segments.push(Segment::Wait { pos_ned_m, duration_s, yaw_rad, seq });
    }

    /// Adds one navigation step.
    ///
    /// # Errors
    /// A leg that cannot be planned.
    pub fn step(&mut self, s: &NavStep) -> Result<(), RouteError> {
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
                    self.wait(hold_s, yaw_deg.map(f64::to_radians), None);
                }
            }
            NavAction::LoiterTime { at, time_s } => {
                if let Some(p) = at {
                    self.goal(self.ned(&p), self.ctx.cfg.acceptance_m, None, None);
                }
                self.flush()?;
                self.wait(time_s, None, Some(s.seq));
            }
            NavAction::Delay { delay_s } => {
                self.flush()?;
                self.wait(delay_s, None, Some(s.seq));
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
            None => self.segments.push(Segment::Reached { seq }),
        }
    }

    /// Climbs vertically to `alt_rel_m` above home.
    pub fn climb_to(&mut self, alt_rel_m: f64, seq: Option<u16>) {
        let target = Vector3::new(self.pos_ned_m.x, self.pos_ned_m.y, -alt_rel_m);
        self.segments.push(Segment::Climb { target_ned_m: target, seq });
        self.pos_ned_m = target;
        self.landed = false;
    }

    /// Flies to `pos_ned_m` (planned), then the route continues from there.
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

    /// Lands at `at` (lat, lon) or where the previous segments end.
    ///
    /// # Errors
    /// A leg that cannot be planned.
    pub fn land(&mut self, at: Option<(f64, f64)>, seq: Option<u16>) -> Result<(), RouteError> {
        if let Some((lat, lon)) = at {
            let (n, e) = self.ctx.frame.to_ne_m(lat, lon);
            let here = self.pending.last().map_or(self.pos_ned_m, |g| g.pos_ned_m);
            if (Vector3::new(n, e, here.z) - here).norm() > 1.0 {
                self.goal(Vector3::new(n, e, here.z), self.ctx.cfg.acceptance_m, None, None);
            }
        }
        self.flush()?;
        let (north_m, east_m) = (self.pos_ned_m.x, self.pos_ned_m.y);
        self.segments.push(Segment::Land { north_m, east_m, seq });
        self.pos_ned_m.z = 0.0;
        self.landed = true;
        Ok(())
    }

    /// Climbs to the return altitude, flies home around the fence and lands there.
    ///
    /// # Errors
    /// A leg that cannot be planned.
    pub fn return_home(&mut self, seq: Option<u16>) -> Result<(), RouteError> {
        self.flush()?;
        if let Some(seq) = seq {
            // As PX4: a Return item is current and reached when the return begins.
            self.segments.push(Segment::Reached { seq });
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

    /// Plans the pending goals as one travel.
    fn flush(&mut self) -> Result<(), RouteError> {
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
        // A goal above or below the levels is planned at the nearest level and the leg's last
        // segment (the reference path, see `path`) climbs or descends to its exact altitude.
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
        let plan = plan_mission(
            &self.ctx.cfg.planner,
            self.ctx.frame,
            self.ctx.fence,
            &start,
            &waypoints,
        )?;
        let travel = Travel {
            from_ned_m: self.pos_ned_m,
            start,
            goals: waypoints,
            ends: goals
                .iter()
                .map(|g| LegEnd { pos_ned_m: g.pos_ned_m, acceptance_m: g.acceptance_m })
                .collect(),
            reached: goals
                .iter()
                .map(|g| g.seq.iter().chain(&g.trailing).copied().collect())
                .collect(),
            plan,
        };
        self.segments.push(Segment::Travel(travel));
        if let Some(last) = goals.last() {
            self.pos_ned_m = last.pos_ned_m;
        }
        Ok(())
    }
}

/// The route of a mission's steps flown from `pos_ned_m` (on the ground: with a climb to
/// MIS_TAKEOFF_ALT first unless the mission starts with a takeoff).
///
/// # Errors
/// A leg that cannot be planned, naming the item, leg or zone.
pub fn mission_route(
    ctx: BuildContext<'_>,
    steps: &[NavStep],
    pos_ned_m: Vector3<f64>,
    on_ground: bool,
    speed_mps: f64,
) -> Result<Route, RouteError> {
    let takeoff_alt = ctx.cfg.takeoff_alt_m;
    let mut b = RouteBuilder::new(ctx, pos_ned_m, speed_mps);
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

/// The route the vehicle flies for mission `items` armed on the ground at `home`, at the
/// cruise speed, around `fence`: what `hexpilot plan` and `hexpilot smooth` show.
///
/// # Errors
/// Items that cannot be interpreted or a leg that cannot be planned.
pub fn home_route(
    cfg: &VehicleConfig,
    home: &GeoPoint,
    items: &[MissionItem],
    fence: &Fence,
) -> Result<Route, RouteError> {
    let frame = LocalFrame::new(*home);
    let steps = steps(items, 0, home.alt_amsl_m)?;
    let ctx = BuildContext { cfg, frame: &frame, fence };
    mission_route(ctx, &steps, Vector3::zeros(), true, cfg.cruise_mps)
}
