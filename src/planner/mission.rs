//! Planning a whole mission leg by leg: every leg starts from the previous leg's end state
//! (cell, level, arrival heading and speed interval) and the speed profile is chosen over the
//! whole mission at the end, so a slow-down before a waypoint can begin in the previous leg.

use super::config::PlannerConfig;
use super::error::PlanError;
use super::lattice::{Lattice, Window};
use super::legs::plan_on_lattice;
use super::levels::LevelGrid;
use super::plan::Plan;
pub use super::waypoint::{StartState, Waypoint};
use super::zones::ZoneNe;
use crate::geo::LocalFrame;
use crate::mission::fence::Fence;

/// Largest search area, in states (16 bytes each, touched lazily).
pub const MAX_STATES: usize = 120_000_000;

/// Plans the legs start → `goals[0]` → `goals[1]` → … around `fence`, ending at the minimum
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
    check_config(cfg)?;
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
    // The levels of this plan: the waypoints' own altitudes (see `levels.rs`).
    let alts: Vec<f64> = goals.iter().map(|g| g.alt_rel_m).collect();
    let grid = LevelGrid::choose(cfg, start.alt_rel_m, &alts);
    let zones = ZoneNe::from_fence(fence, frame);
    let (lmin, lmax) = grid.range(cfg);
    if lmin > lmax {
        return Err(PlanError::BadConfig(format!(
            "no flight level between HEX_ALT_MIN_M {} m and HEX_ALT_MAX_M {} m",
            cfg.alt_min_m, cfg.alt_max_m
        )));
    }
    let (lmin, lmax) = searched_levels(cfg, &grid, start, &alts, &zones, (lmin, lmax));
    let cfg = &PlannerConfig { level_m: grid.step_m, ..cfg.clone() };
    let mut pts = vec![(start.north_m, start.east_m)];
    pts.extend(goals.iter().map(|g| (g.north_m, g.east_m)));
    let win = Window::around(&pts, cfg.window_m, cfg.cell_m, lmin, lmax);
    if win.nstates() > MAX_STATES {
        return Err(PlanError::AreaTooLarge { states: win.nstates(), max: MAX_STATES });
    }
    let lat = Lattice::with_levels(win, cfg.cell_m, grid, cfg.margin_m, zones);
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

/// The levels worth searching, inside `(lmin, lmax)`: from the lowest to the highest of the
/// start and goals, widened to one level beyond every zone's altitude band (grown by the
/// margin). Outside that span every level has the same blocked cells as the span's nearest
/// edge, so a path through it is never shorter than the same path moved to that edge (one
/// Pitch fewer each way): dropping those levels loses no optimal plan and saves the search
/// their states. An altitude outside `(lmin, lmax)` is left outside, so it is refused.
fn searched_levels(
    cfg: &PlannerConfig,
    grid: &LevelGrid,
    start: &StartState,
    alts: &[f64],
    zones: &[ZoneNe],
    (lmin, lmax): (i32, i32),
) -> (i32, i32) {
    let levels =
        std::iter::once(start.alt_rel_m).chain(alts.iter().copied()).map(|a| grid.nearest(a));
    let (mut lo, mut hi) = levels.fold((i32::MAX, i32::MIN), |(l, h), k| (l.min(k), h.max(k)));
    for (b0, b1) in zones.iter().filter_map(|z| z.alt_band_rel_m) {
        let pad = 0.5 * grid.step_m + cfg.margin_m;
        lo = lo.min(grid.nearest(b0 - pad).saturating_sub(1));
        hi = hi.max(grid.nearest(b1 + pad).saturating_add(1));
    }
    let inside = |k: i32| k.clamp(lmin, lmax);
    (inside(lo).min(inside(hi)), inside(hi))
}

fn check_config(cfg: &PlannerConfig) -> Result<(), PlanError> {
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
    Ok(())
}
