//! Turning legs' search paths into the plan: the maneuver chain (Turn and Pitch nodes inside
//! macro moves made explicit), the speed profile over the whole mission (exact: forward,
//! targets, backward, maxima; faithful: the intervals the search stored), its final check,
//! and time stamps and positions.

use super::config::{PlannerConfig, SpeedAlgorithm, VehicleMode};
use super::error::PlanError;
use super::hex::{HEADINGS, Hex, STEP, heading_deg, step_len_cells};
use super::lattice::Lattice;
use super::moves::{Limits, MOVES};
use super::plan::{LegInfo, Maneuver, Plan, PlanPoint};
use super::search::{LegPath, State};
use super::speed::{Dynamics, Interval, Step, StepKind, alg1, backward, check_profile};
use crate::geo::LocalFrame;
use nalgebra::Vector3;

/// The interval the next leg starts with.
pub(super) fn leg_end_interval(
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

pub(super) fn chain_point(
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
        climb_from: None,
    }
}

pub(super) fn append_leg(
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
        let mut straight = (lim.straight, s_m);
        if dl != 0 {
            let par = s.heading & 1;
            let step = Step { kind: StepKind::Pitch, s_m: 0.0, lim: lim.pitch_for(dl, par) };
            let iv = alg1(piv, &step, lim.dy).unwrap_or(piv);
            // CTOL: a climbing segment to the next cell. VTOL: the level change is flown along
            // the following Straight; the Pitch point marks where it starts (no length).
            let mut cp = chain_point(lat, State { lev: s.lev, ..p }, step, iv, leg, 0.0);
            if ctol {
                let (dq, dr) = STEP[s.heading];
                cp.hex = Hex::new(cp.hex.q + dq, cp.hex.r + dr);
                cp.len_m = s_m.hypot(cfg.level_m);
            } else {
                cp.climb_from = Some(lat.win.lmin + p.lev as i32);
                straight = (lim.straight_after_pitch(dl, par), s_m.hypot(cfg.level_m));
            }
            out.push(cp);
        }
        let step = Step { kind: StepKind::Straight, s_m, lim: straight.0 };
        out.push(chain_point(lat, s, step, path.intervals[i], leg, straight.1));
    }
}

/// The chosen speed interval per chain point, checked.
fn profile(
    cfg: &PlannerConfig,
    start_iv: Interval,
    chain: &[ChainPoint],
) -> Result<Vec<Interval>, PlanError> {
    let dy = Limits::for_leg(cfg, cfg.straight_max_mps).dy;
    let leg_of = |i: usize| chain.get(i).map_or(0, |c| c.leg) + 1;
    let ivs = match cfg.speed_alg {
        SpeedAlgorithm::Exact => {
            exact_profile(start_iv, chain, dy).map_err(|i| PlanError::SpeedInfeasible {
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
    Ok(ivs)
}

/// Builds the plan: speeds (maximal feasible), time stamps and positions.
pub(super) fn finish(
    cfg: &PlannerConfig,
    lat: &Lattice,
    frame: &LocalFrame,
    start_iv: Interval,
    chain: Vec<ChainPoint>,
    legs: Vec<LegInfo>,
) -> Result<Plan, PlanError> {
    let dy = Limits::for_leg(cfg, cfg.straight_max_mps).dy;
    let ivs = profile(cfg, start_iv, &chain)?;
    let mut t_s = 0.0;
    let mut points = Vec::with_capacity(chain.len());
    for (i, c) in chain.iter().enumerate() {
        if i > 0 {
            t_s += segment_time_s(&c.step, c.len_m, ivs[i - 1].hi, ivs[i].hi, dy, cfg.vz_mps);
        }
        let (n, e) = c.hex.to_ne_m(cfg.cell_m);
        let alt = lat.alt_of_level_m(c.climb_from.unwrap_or(c.level));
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
            speed_mps: ivs[i].hi,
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
        level_base_m: lat.base_m,
    })
}

/// A chain point before speeds are chosen.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainPoint {
    /// The cell.
    pub hex: Hex,
    /// Global level index.
    pub level: i32,
    /// Heading index.
    pub heading: usize,
    /// The maneuver and its limits.
    pub step: Step,
    /// Interval stored by the search (faithful mode) or forward interval.
    pub search_iv: Interval,
    /// Target interval at this point (leg goals), if any.
    pub target: Option<Interval>,
    /// Leg index.
    pub leg: usize,
    /// Geometric length of the maneuver (CTOL Pitch: climbing length; a Straight flown with a
    /// VTOL level change: its climbing length), m.
    pub len_m: f64,
    /// A VTOL Pitch point: the level it leaves (its position is there; the level change is
    /// flown along the next Straight).
    pub climb_from: Option<i32>,
}

/// Speed interval and chosen speed per point: exact (forward with targets, backward, maxima).
///
/// # Errors
/// The index of the first point whose interval is empty.
pub fn exact_profile(
    start: Interval,
    chain: &[ChainPoint],
    dy: Dynamics,
) -> Result<Vec<Interval>, usize> {
    let steps: Vec<Step> = chain.iter().map(|c| c.step).collect();
    let mut iv = Vec::with_capacity(chain.len());
    let mut prev = start;
    for (i, c) in chain.iter().enumerate() {
        let mut cur =
            if i == 0 { start.intersect(c.step.lim) } else { alg1(prev, &c.step, dy) }.ok_or(i)?;
        if let Some(t) = c.target {
            cur = cur.intersect(t).ok_or(i)?;
        }
        iv.push(cur);
        prev = cur;
    }
    backward(&mut iv, &steps, dy)?;
    Ok(iv)
}

/// Duration of maneuver `step` from speed `v0` to `v1`, s.
pub fn segment_time_s(step: &Step, len_m: f64, v0: f64, v1: f64, dy: Dynamics, vz_mps: f64) -> f64 {
    match step.kind {
        StepKind::Start | StepKind::Turn => 0.0,
        StepKind::Pitch => len_m / v1.max(vz_mps),
        StepKind::Straight if v0 + v1 > 1e-9 => 2.0 * len_m / (v0 + v1),
        StepKind::Straight => {
            let (a, d) = (dy.accel_mps2, dy.decel_mps2);
            let peak = (2.0 * len_m * a * d / (a + d)).sqrt();
            peak / a + peak / d
        }
    }
}
