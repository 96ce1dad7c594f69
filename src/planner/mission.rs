//! Planning a whole mission leg by leg: every leg starts from the previous leg's end state
//! (cell, level, arrival heading and speed interval) and the speed profile is chosen over the
//! whole mission at the end, so a slow-down before a waypoint can begin in the previous leg.

use super::PlanError;
use super::assemble::{append_leg, chain_point, finish, leg_end_interval};
use super::config::PlannerConfig;
use super::hex::{Hex, heading_from_deg};
use super::lattice::{Lattice, Window};
use super::moves::{Limits, MoveTable};
use super::plan::{ChainPoint, LegInfo, Plan};
use super::search::{LegQuery, SearchFailure, Searcher, State};
use super::speed::{Interval, Step, StepKind};
use super::zones::ZoneNe;
use crate::geo::LocalFrame;
use crate::mission::fence::Fence;

/// Largest search area, in states (16 bytes each, touched lazily).
pub const MAX_STATES: usize = 120_000_000;

/// Where a plan starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartState {
    /// North of home, m.
    pub north_m: f64,
    /// East of home, m.
    pub east_m: f64,
    /// Altitude above home, m.
    pub alt_rel_m: f64,
    /// Course, degrees clockwise from north (rounded to 30°).
    pub heading_deg: f64,
    /// Current speed along the path, m/s.
    pub speed_mps: f64,
}

/// A waypoint to plan to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// North of home, m.
    pub north_m: f64,
    /// East of home, m.
    pub east_m: f64,
    /// Altitude above home, m.
    pub alt_rel_m: f64,
    /// Required arrival course, degrees (rounded to 30°), if the mission gives a yaw.
    pub heading_deg: Option<f64>,
    /// Straight speed limit on this leg, m/s (`None` = `HEX_VS_MAX`).
    pub speed_max_mps: Option<f64>,
    /// The mission item this waypoint comes from.
    pub item_seq: Option<u16>,
}

/// Plans the legs start → goals[0] → goals[1] → … around `fence`, ending at the minimum
/// Straight speed (hover for a VTOL).
///
/// # Errors
/// A [`PlanError`] naming the zone, leg or constraint.
pub fn plan_mission(
    cfg: &PlannerConfig,
    frame: &LocalFrame,
    fence: &Fence,
    start: &StartState,
    goals: &[Waypoint],
) -> Result<Plan, PlanError> {
    let (lmin, lmax) = check_config(cfg)?;
    if goals.is_empty() {
        return Err(PlanError::NoWaypoints);
    }
    let first = (start.north_m, start.east_m, start.alt_rel_m);
    let all =
        std::iter::once(first).chain(goals.iter().map(|g| (g.north_m, g.east_m, g.alt_rel_m)));
    for (leg, (n, e, a)) in all.enumerate() {
        if !(n.is_finite() && e.is_finite() && a.is_finite()) {
            return Err(PlanError::NotFinite { leg, north_m: n, east_m: e, alt_m: a });
        }
    }
    if !start.speed_mps.is_finite() || !start.heading_deg.is_finite() {
        return Err(PlanError::BadConfig(format!(
            "start speed {} m/s and heading {} deg must be finite",
            start.speed_mps, start.heading_deg
        )));
    }
    let mut pts = vec![(start.north_m, start.east_m)];
    pts.extend(goals.iter().map(|g| (g.north_m, g.east_m)));
    let win = Window::around(&pts, cfg.window_m, cfg.cell_m, lmin, lmax);
    if win.nstates() > MAX_STATES {
        return Err(PlanError::AreaTooLarge { states: win.nstates(), max: MAX_STATES });
    }
    let lat =
        Lattice::new(win, cfg.cell_m, cfg.level_m, cfg.margin_m, ZoneNe::from_fence(fence, frame));
    plan_on_lattice(cfg, frame, &lat, start, goals)
}

/// Plans a single leg (goto, Return) from `start` to `goal`.
///
/// # Errors
/// As [`plan_mission`].
pub fn plan_to(
    cfg: &PlannerConfig,
    frame: &LocalFrame,
    fence: &Fence,
    start: &StartState,
    goal: &Waypoint,
) -> Result<Plan, PlanError> {
    plan_mission(cfg, frame, fence, start, std::slice::from_ref(goal))
}

fn check_config(cfg: &PlannerConfig) -> Result<(i32, i32), PlanError> {
    let (lmin, lmax) = cfg.level_range();
    if !(cfg.cell_m > 0.0 && cfg.level_m > 0.0) {
        return Err(PlanError::BadConfig("HEX_CELL_M and HEX_LEVEL_M must be positive".into()));
    }
    if lmin > lmax {
        return Err(PlanError::BadConfig(format!(
            "no flight level between HEX_ALT_MIN_M {} m and HEX_ALT_MAX_M {} m with HEX_LEVEL_M {} m",
            cfg.alt_min_m, cfg.alt_max_m, cfg.level_m
        )));
    }
    Ok((lmin, lmax))
}

/// The search-queue span for `cfg`'s costs and heuristic.
pub fn queue_span(table: &MoveTable) -> u32 {
    2 * table.max_move_cost() + 8 * table.cost_s[0] + 2 * table.cost_vert + 16
}

/// Snaps a point to a free state of `lat`: `Ok((cell, lev))`, or the error from `on_blocked`.
fn snap(
    cfg: &PlannerConfig,
    lat: &Lattice,
    (n, e, alt): (f64, f64, f64),
    leg: usize,
) -> Result<(usize, usize), PlanError> {
    if !(n.is_finite() && e.is_finite() && alt.is_finite()) {
        return Err(PlanError::NotFinite { leg, north_m: n, east_m: e, alt_m: alt });
    }
    let lv = (alt / cfg.level_m).round() as i32;
    let lmax = lat.win.lmin + lat.win.nlev as i32 - 1;
    if lv < lat.win.lmin || lv > lmax {
        return Err(PlanError::AltitudeOutOfRange {
            leg,
            alt_m: alt,
            min_m: f64::from(lat.win.lmin) * cfg.level_m,
            max_m: f64::from(lmax) * cfg.level_m,
        });
    }
    let lev = (lv - lat.win.lmin) as usize;
    let cell = lat.cell_of(Hex::from_ne_m(n, e, cfg.cell_m));
    let blocked = cell.is_none_or(|c| lat.is_blocked(c, lev));
    if !blocked {
        return Ok((cell.unwrap_or(0), lev));
    }
    let zone = match cell {
        Some(c) => lat.blocking_zones(c, lev, cfg.margin_m).join(", "),
        None => "no cell of the search area".to_string(),
    };
    let alt_m = f64::from(lv) * cfg.level_m;
    Err(if leg == 0 {
        PlanError::StartBlocked { north_m: n, east_m: e, alt_m, zone }
    } else {
        PlanError::GoalBlocked { leg, north_m: n, east_m: e, alt_m, zone }
    })
}

/// Plans on an already built lattice (used by benchmarks to separate rasterisation).
///
/// # Errors
/// As [`plan_mission`].
pub fn plan_on_lattice(
    cfg: &PlannerConfig,
    frame: &LocalFrame,
    lat: &Lattice,
    start: &StartState,
    goals: &[Waypoint],
) -> Result<Plan, PlanError> {
    let (cell, lev) = snap(cfg, lat, (start.north_m, start.east_m, start.alt_rel_m), 0)?;
    let state = State { cell, lev, heading: heading_from_deg(start.heading_deg) };
    let start_iv = Interval::new(start.speed_mps.max(0.0), start.speed_mps.max(0.0));
    let probe = MoveTable::new(cfg, Limits::for_leg(cfg, cfg.straight_max_mps));
    let start_step =
        Step { kind: StepKind::Start, s_m: 0.0, lim: Interval::new(0.0, f64::INFINITY) };
    let mut lp = LegPlanner {
        cfg,
        lat,
        searcher: Searcher::new(lat, queue_span(&probe)),
        state,
        iv: start_iv,
        chain: vec![chain_point(lat, state, start_step, start_iv, 0, 0.0)],
        legs: Vec::with_capacity(goals.len()),
    };
    for (k, g) in goals.iter().enumerate() {
        lp.leg(k, g, k + 1 == goals.len())?;
    }
    finish(cfg, frame, start_iv, lp.chain, lp.legs)
}

/// The running state of a mission being planned leg by leg.
struct LegPlanner<'a> {
    cfg: &'a PlannerConfig,
    lat: &'a Lattice,
    searcher: Searcher,
    state: State,
    iv: Interval,
    chain: Vec<ChainPoint>,
    legs: Vec<LegInfo>,
}

impl LegPlanner<'_> {
    /// Plans leg `k` (0-based) to `g`; the last leg must end at the minimum speed.
    fn leg(&mut self, k: usize, g: &Waypoint, last: bool) -> Result<(), PlanError> {
        let (cfg, leg) = (self.cfg, k + 1);
        let goal = snap(cfg, self.lat, (g.north_m, g.east_m, g.alt_rel_m), leg)?;
        let limits = Limits::for_leg(cfg, g.speed_max_mps.unwrap_or(cfg.straight_max_mps));
        let target = last.then(|| Interval::new(limits.straight.lo, limits.straight.lo));
        let goal_heading = g.heading_deg.map(heading_from_deg);
        let here = goal == (self.state.cell, self.state.lev);
        if here && goal_heading.is_none_or(|h| h == self.state.heading) {
            return self.empty_leg(leg, target, g.item_seq);
        }
        let q = LegQuery {
            start: self.state,
            start_iv: self.iv,
            goal,
            goal_heading,
            target,
            table: MoveTable::new(cfg, limits),
            heuristic: cfg.heuristic,
            speed_alg: cfg.speed_alg,
            budget: cfg.max_expansions,
        };
        let path = self.searcher.search(self.lat, &q).map_err(|f| self.failure(leg, f))?;
        let first = self.chain.len();
        append_leg(cfg, self.lat, &path, &limits, k, &mut self.chain);
        if let (Some(t), Some(p)) = (target, self.chain.last_mut()) {
            p.target = Some(t);
        }
        let point = self.chain.len() - 1;
        self.iv = leg_end_interval(cfg, self.iv, &self.chain[first..], &path, &limits).ok_or(
            PlanError::SpeedInfeasible {
                leg,
                point,
                constraint: "no speed reaches the waypoint".into(),
            },
        )?;
        self.legs.push(LegInfo {
            goal_point: point,
            expansions: path.expansions,
            length_m: self.chain[first..].iter().map(|c| c.len_m).sum(),
            cost_units: path.cost,
            item_seq: g.item_seq,
        });
        self.state = *path.states.last().expect("a path has at least its start");
        Ok(())
    }

    /// Already at the goal: an empty leg (the search would accept the start at any speed).
    fn empty_leg(
        &mut self,
        leg: usize,
        target: Option<Interval>,
        item_seq: Option<u16>,
    ) -> Result<(), PlanError> {
        let point = self.chain.len() - 1;
        if let Some(t) = target {
            let iv = self.iv;
            self.iv = iv.intersect(t).ok_or_else(|| PlanError::SpeedInfeasible {
                leg,
                point,
                constraint: format!(
                    "already at the final waypoint at {:.1}..{:.1} m/s and cannot stop there; add a waypoint before it",
                    iv.lo, iv.hi
                ),
            })?;
            self.chain[point].target = Some(t);
        }
        self.legs.push(LegInfo {
            goal_point: point,
            expansions: 0,
            length_m: 0.0,
            cost_units: 0,
            item_seq,
        });
        Ok(())
    }

    fn failure(&self, leg: usize, f: SearchFailure) -> PlanError {
        let (cfg, iv) = (self.cfg, self.iv);
        match f {
            SearchFailure::Unreachable { expansions, speed_rejects }
                if expansions <= 1 && speed_rejects > 0 =>
            {
                PlanError::SpeedInfeasible {
                    leg,
                    point: self.chain.len() - 1,
                    constraint: format!(
                        "start interval {:.1}..{:.1} m/s fits no maneuver limit (HEX_VS_MAX {:.1}, HEX_VT_MAX {:.1}, HEX_VP_MAX {:.1}, HEX_DEC {:.1})",
                        iv.lo,
                        iv.hi,
                        cfg.straight_max_mps,
                        cfg.turn_max_mps,
                        cfg.pitch_max_mps,
                        cfg.decel_mps2
                    ),
                }
            }
            SearchFailure::Unreachable { expansions, speed_rejects } => {
                PlanError::Unreachable { leg, expansions, speed_rejects }
            }
            SearchFailure::OverBudget { .. } => {
                PlanError::OverBudget { leg, budget: cfg.max_expansions }
            }
        }
    }
}
