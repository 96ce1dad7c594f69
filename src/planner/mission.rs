//! Planning a whole mission leg by leg: every leg starts from the previous leg's end state
//! (cell, level, arrival heading and speed interval) and the speed profile is chosen over the
//! whole mission at the end, so a slow-down before a waypoint can begin in the previous leg.

use super::PlanError;
use super::config::{PlannerConfig, SpeedAlgorithm, VehicleMode};
use super::hex::{HEADINGS, Hex, STEP, heading_deg, heading_from_deg, step_len_cells};
use super::lattice::{Lattice, Window};
use super::moves::{Limits, MOVES, MoveTable};
use super::plan::{ChainPoint, LegInfo, Maneuver, Plan, PlanPoint, exact_profile, segment_time_s};
use super::search::{LegPath, LegQuery, SearchFailure, Searcher, State};
use super::speed::{Interval, Step, StepKind, alg1, check_profile};
use super::zones::ZoneNe;
use crate::geo::LocalFrame;
use crate::mission::fence::Fence;
use nalgebra::Vector3;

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
    let mut state = State { cell, lev, heading: heading_from_deg(start.heading_deg) };
    let start_iv = Interval::new(start.speed_mps.max(0.0), start.speed_mps.max(0.0));
    let mut iv = start_iv;
    let probe = MoveTable::new(cfg, Limits::for_leg(cfg, cfg.straight_max_mps));
    let mut searcher = Searcher::new(lat, queue_span(&probe));
    let start_step =
        Step { kind: StepKind::Start, s_m: 0.0, lim: Interval::new(0.0, f64::INFINITY) };
    let mut chain = vec![chain_point(lat, state, start_step, iv, 0, 0.0)];
    let mut legs = Vec::with_capacity(goals.len());
    for (k, g) in goals.iter().enumerate() {
        let leg = k + 1;
        let goal = snap(cfg, lat, (g.north_m, g.east_m, g.alt_rel_m), leg)?;
        let limits = Limits::for_leg(cfg, g.speed_max_mps.unwrap_or(cfg.straight_max_mps));
        let last = k + 1 == goals.len();
        let target = last.then(|| Interval::new(limits.straight.lo, limits.straight.lo));
        let goal_heading = g.heading_deg.map(heading_from_deg);
        if goal == (state.cell, state.lev) && goal_heading.is_none_or(|h| h == state.heading) {
            // Already there: an empty leg (the search would accept the start at any speed).
            if let Some(t) = target {
                let met = iv.intersect(t).ok_or_else(|| PlanError::SpeedInfeasible {
                    leg,
                    point: chain.len() - 1,
                    constraint: format!(
                        "already at the final waypoint at {:.1}..{:.1} m/s and cannot stop there; add a waypoint before it",
                        iv.lo, iv.hi
                    ),
                })?;
                iv = met;
                if let Some(p) = chain.last_mut() {
                    p.target = Some(t);
                }
            }
            let goal_point = chain.len() - 1;
            legs.push(LegInfo {
                goal_point,
                expansions: 0,
                length_m: 0.0,
                cost_units: 0,
                item_seq: g.item_seq,
            });
            continue;
        }
        let q = LegQuery {
            start: state,
            start_iv: iv,
            goal,
            goal_heading,
            target,
            table: MoveTable::new(cfg, limits),
            heuristic: cfg.heuristic,
            speed_alg: cfg.speed_alg,
            budget: cfg.max_expansions,
        };
        let path = searcher.search(lat, &q).map_err(|f| match f {
            SearchFailure::Unreachable { expansions, speed_rejects } if expansions <= 1 && speed_rejects > 0 => {
                PlanError::SpeedInfeasible {
                    leg,
                    point: chain.len() - 1,
                    constraint: format!(
                        "start interval {:.1}..{:.1} m/s fits no maneuver limit (HEX_VS_MAX {:.1}, HEX_VT_MAX {:.1}, HEX_VP_MAX {:.1}, HEX_DEC {:.1})",
                        iv.lo, iv.hi, cfg.straight_max_mps, cfg.turn_max_mps, cfg.pitch_max_mps, cfg.decel_mps2
                    ),
                }
            }
            SearchFailure::Unreachable { expansions, speed_rejects } => {
                PlanError::Unreachable { leg, expansions, speed_rejects }
            }
            SearchFailure::OverBudget { .. } => PlanError::OverBudget { leg, budget: q.budget },
        })?;
        let first = chain.len();
        append_leg(cfg, lat, &path, &limits, k, &mut chain);
        if let (Some(t), Some(p)) = (target, chain.last_mut()) {
            p.target = Some(t);
        }
        iv = leg_end_interval(cfg, iv, &chain[first..], &path, &limits).ok_or(
            PlanError::SpeedInfeasible {
                leg,
                point: chain.len() - 1,
                constraint: "no speed reaches the waypoint".into(),
            },
        )?;
        let length_m = chain[first..].iter().map(|c| c.len_m).sum();
        legs.push(LegInfo {
            goal_point: chain.len() - 1,
            expansions: path.expansions,
            length_m,
            cost_units: path.cost,
            item_seq: g.item_seq,
        });
        state = *path.states.last().expect("a path has at least its start");
    }
    finish(cfg, frame, start_iv, chain, legs)
}

fn leg_end_interval(
    cfg: &PlannerConfig,
    start: Interval,
    leg_chain: &[ChainPoint],
    path: &LegPath,
    limits: &Limits,
) -> Option<Interval> {
    if cfg.speed_alg == SpeedAlgorithm::Faithful {
        return path.intervals.last().copied();
    }
    let mut iv = start;
    for c in leg_chain {
        iv = alg1(iv, &c.step, limits.dy)?;
        if let Some(t) = c.target {
            iv = iv.intersect(t)?;
        }
    }
    Some(iv)
}

fn chain_point(
    lat: &Lattice,
    s: State,
    step: Step,
    iv: Interval,
    leg: usize,
    len_m: f64,
) -> ChainPoint {
    ChainPoint {
        hex: lat.hex_of(s.cell),
        level: lat.win.lmin + s.lev as i32,
        heading: s.heading,
        step,
        search_iv: iv,
        target: None,
        leg,
        len_m,
    }
}

fn append_leg(
    cfg: &PlannerConfig,
    lat: &Lattice,
    path: &LegPath,
    lim: &Limits,
    leg: usize,
    out: &mut Vec<ChainPoint>,
) {
    let ctol = cfg.mode == VehicleMode::Ctol;
    for i in 1..path.states.len() {
        let (p, s, mv) = (path.states[i - 1], path.states[i], path.moves[i]);
        let (k, dl) = MOVES[mv as usize];
        let piv = path.intervals[i - 1];
        let s_m = step_len_cells(s.heading) * cfg.cell_m;
        if k != 0 {
            let l = lim.turn[(k.unsigned_abs() - 1) as usize].unwrap_or(Interval::new(0.0, 0.0));
            let step = Step { kind: StepKind::Turn, s_m: 0.0, lim: l };
            let iv = alg1(piv, &step, lim.dy).unwrap_or(piv);
            out.push(chain_point(lat, State { heading: s.heading, ..p }, step, iv, leg, 0.0));
        }
        if dl != 0 {
            let step = Step { kind: StepKind::Pitch, s_m: 0.0, lim: lim.pitch };
            let iv = alg1(piv, &step, lim.dy).unwrap_or(piv);
            let mut cp = chain_point(lat, State { lev: s.lev, ..p }, step, iv, leg, cfg.level_m);
            if ctol {
                let (dq, dr) = STEP[s.heading];
                cp.hex = Hex::new(cp.hex.q + dq, cp.hex.r + dr);
                cp.len_m = s_m.hypot(cfg.level_m);
            }
            out.push(cp);
        }
        let step = Step { kind: StepKind::Straight, s_m, lim: lim.straight };
        out.push(chain_point(lat, s, step, path.intervals[i], leg, s_m));
    }
}

fn finish(
    cfg: &PlannerConfig,
    frame: &LocalFrame,
    start_iv: Interval,
    chain: Vec<ChainPoint>,
    legs: Vec<LegInfo>,
) -> Result<Plan, PlanError> {
    let dy = Limits::for_leg(cfg, cfg.straight_max_mps).dy;
    let leg_of = |i: usize| chain.get(i).map_or(0, |c| c.leg) + 1;
    let ivs = match cfg.speed_alg {
        SpeedAlgorithm::Exact => {
            exact_profile(start_iv, &chain, dy).map_err(|i| PlanError::SpeedInfeasible {
                leg: leg_of(i),
                point: i,
                constraint: "no speed satisfies the limits and the acceleration bounds here".into(),
            })?
        }
        SpeedAlgorithm::Faithful => chain.iter().map(|c| c.search_iv).collect(),
    };
    if let Some(i) = ivs.iter().position(|iv| iv.lo > iv.hi + 1e-9) {
        return Err(PlanError::SpeedInfeasible {
            leg: leg_of(i),
            point: i,
            constraint: format!(
                "back-propagation left an empty interval {:.2}..{:.2} m/s (HEX_SPEED_ALG = 1; use 0)",
                ivs[i].lo, ivs[i].hi
            ),
        });
    }
    let speeds: Vec<f64> = ivs.iter().map(|i| i.hi).collect();
    let steps: Vec<Step> = chain.iter().map(|c| c.step).collect();
    check_profile(&speeds, &steps, dy, 1e-6).map_err(|(i, what)| PlanError::SpeedInfeasible {
        leg: leg_of(i),
        point: i,
        constraint: format!("{what} (v = {:.2} m/s)", speeds[i]),
    })?;
    let mut t_s = 0.0;
    let mut points = Vec::with_capacity(chain.len());
    for (i, c) in chain.iter().enumerate() {
        if i > 0 {
            t_s += segment_time_s(&c.step, c.len_m, speeds[i - 1], speeds[i], dy, cfg.vz_mps);
        }
        let (n, e) = c.hex.to_ne_m(cfg.cell_m);
        let alt = f64::from(c.level) * cfg.level_m;
        let maneuver = match c.step.kind {
            StepKind::Start => Maneuver::Start,
            StepKind::Straight => Maneuver::Straight,
            StepKind::Turn => Maneuver::Turn,
            StepKind::Pitch => Maneuver::Pitch,
        };
        points.push(PlanPoint {
            ned_m: [n, e, -alt],
            geo: frame.to_geo(Vector3::new(n, e, -alt)),
            alt_rel_m: alt,
            hex: c.hex,
            level: c.level,
            heading: c.heading % HEADINGS,
            heading_deg: heading_deg(c.heading),
            maneuver,
            speed_min_mps: ivs[i].lo,
            speed_max_mps: ivs[i].hi,
            speed_mps: speeds[i],
            t_s,
            leg: c.leg,
        });
    }
    Ok(Plan {
        length_m: chain.iter().map(|c| c.len_m).sum(),
        duration_s: t_s,
        expansions: legs.iter().map(|l| u64::from(l.expansions)).sum(),
        legs,
        points,
        dynamics: dy,
        cell_m: cfg.cell_m,
        level_m: cfg.level_m,
    })
}
