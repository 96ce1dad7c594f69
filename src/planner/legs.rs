//! The legs of a mission on an already built lattice: each leg's search starts from the
//! previous leg's end state (cell, level, arrival heading and speed interval); the chain of
//! maneuvers is assembled into a plan at the end.

use super::assemble::{ChainPoint, append_leg, chain_point, finish, leg_end_interval};
use super::config::PlannerConfig;
use super::error::PlanError;
use super::hex::{Hex, heading_from_deg};
use super::lattice::Lattice;
use super::moves::{Limits, MoveTable};
use super::plan::{LegInfo, Plan};
use super::search::{LegQuery, SearchFailure, Searcher, State};
use super::speed::{Interval, Step, StepKind};
use super::waypoint::{StartState, Waypoint};
use crate::geo::LocalFrame;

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
    item_seq: Option<u16>,
) -> Result<(usize, usize), PlanError> {
    if !(n.is_finite() && e.is_finite() && alt.is_finite()) {
        return Err(PlanError::NotFinite { leg, north_m: n, east_m: e, alt_m: alt });
    }
    let lv = ((alt - lat.base_m) / lat.level_m).round().clamp(-1e9, 1e9) as i32;
    let lmax = lat.win.lmin + lat.win.nlev as i32 - 1;
    if lv < lat.win.lmin || lv > lmax {
        return Err(PlanError::AltitudeOutOfRange {
            leg,
            item: item_seq,
            alt_m: alt,
            min_m: cfg.alt_min_m,
            max_m: cfg.alt_max_m,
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
    let alt_m = lat.alt_of_level_m(lv);
    Err(if leg == 0 {
        PlanError::StartBlocked { north_m: n, east_m: e, alt_m, zone }
    } else {
        PlanError::GoalBlocked { leg, north_m: n, east_m: e, alt_m, zone }
    })
}

/// Plans on an already built lattice (used by benchmarks to separate rasterisation).
///
/// # Errors
/// As [`plan_mission`](super::plan_mission).
pub fn plan_on_lattice(
    cfg: &PlannerConfig,
    frame: &LocalFrame,
    lat: &Lattice,
    start: &StartState,
    goals: &[Waypoint],
) -> Result<Plan, PlanError> {
    let (cell, lev) = snap(cfg, lat, (start.north_m, start.east_m, start.alt_rel_m), 0, None)?;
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
    finish(cfg, lat, frame, start_iv, lp.chain, lp.legs)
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
        let goal = snap(cfg, self.lat, (g.north_m, g.east_m, g.alt_rel_m), leg, g.item_seq)?;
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
