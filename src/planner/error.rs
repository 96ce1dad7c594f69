//! Planner failures: one readable line each, naming the zone, leg or constraint.

use thiserror::Error;

/// Why a mission or leg could not be planned. Legs are numbered from 1 in messages.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// The mission has nothing to fly to.
    #[error("mission has no waypoints to plan (need at least one position item)")]
    NoWaypoints,
    /// A position item the planner cannot interpret.
    #[error("mission item {seq}: {why}")]
    BadItem {
        /// Item seq.
        seq: u16,
        /// What is wrong and what to do.
        why: String,
    },
    /// A start or waypoint coordinate is NaN or infinite.
    #[error(
        "leg {leg}: position ({north_m}, {east_m}, {alt_m}) is not a finite number; check the item coordinates (leg 0 = start)"
    )]
    NotFinite {
        /// Leg number (0 = start).
        leg: usize,
        /// North of home, m.
        north_m: f64,
        /// East of home, m.
        east_m: f64,
        /// Altitude above home, m.
        alt_m: f64,
    },
    /// The start cell is blocked.
    #[error(
        "start ({north_m:.0} m N, {east_m:.0} m E, {alt_m:.0} m) lies inside {zone}; move the start or the zone"
    )]
    StartBlocked {
        /// North of home, m.
        north_m: f64,
        /// East of home, m.
        east_m: f64,
        /// Altitude above home, m.
        alt_m: f64,
        /// Zone name(s), or why blocked.
        zone: String,
    },
    /// A goal cell is blocked.
    #[error(
        "leg {leg}: goal ({north_m:.0} m N, {east_m:.0} m E, {alt_m:.0} m) lies inside {zone}; move the waypoint or the zone"
    )]
    GoalBlocked {
        /// Leg number (1-based).
        leg: usize,
        /// North of home, m.
        north_m: f64,
        /// East of home, m.
        east_m: f64,
        /// Altitude above home, m.
        alt_m: f64,
        /// Zone name(s).
        zone: String,
    },
    /// A waypoint altitude outside the flight levels.
    #[error(
        "{}altitude {alt_m:.1} m above home is outside the flight levels {min_m:.1}..{max_m:.1} m; fly it between HEX_ALT_MIN_M and HEX_ALT_MAX_M or change them",
        item.map_or(format!("leg {leg}: "), |s| format!("mission item {s} (leg {leg}): "))
    )]
    AltitudeOutOfRange {
        /// Leg number (0 = start).
        leg: usize,
        /// The mission item's sequence number, when the goal came from one.
        item: Option<u16>,
        /// Requested altitude, m.
        alt_m: f64,
        /// Lowest level altitude, m.
        min_m: f64,
        /// Highest level altitude, m.
        max_m: f64,
    },
    /// No flyable path exists for a leg.
    #[error(
        "leg {leg}: no flyable path to the goal ({expansions} states searched, {speed_rejects} maneuvers refused by speed limits); zones or flight levels close it off"
    )]
    Unreachable {
        /// Leg number.
        leg: usize,
        /// Expanded states.
        expansions: u32,
        /// Geometrically legal maneuvers refused by speed limits.
        speed_rejects: u32,
    },
    /// The search budget ran out.
    #[error(
        "leg {leg}: search budget of {budget} expansions exhausted; raise HEX_EXP_MAX or use a larger HEX_CELL_M"
    )]
    OverBudget {
        /// Leg number.
        leg: usize,
        /// The budget.
        budget: u32,
    },
    /// The speed profile cannot satisfy a constraint.
    #[error("leg {leg}: speed infeasible at plan point {point}: {constraint}")]
    SpeedInfeasible {
        /// Leg number.
        leg: usize,
        /// Plan point index.
        point: usize,
        /// The violated constraint.
        constraint: String,
    },
    /// The search area would be too large.
    #[error(
        "search area of {states} states is too large (max {max}); use a larger HEX_CELL_M or fewer levels"
    )]
    AreaTooLarge {
        /// States needed.
        states: usize,
        /// Maximum.
        max: usize,
    },
    /// The configuration is unusable.
    #[error("planner configuration: {0}")]
    BadConfig(String),
}
