//! The plan: points with maneuver, speed interval, chosen speed and time; built from the legs'
//! search paths. Time stamps follow from one constant acceleration per Straight
//! (`t = 2s / (v₀ + v₁)`; a Straight that starts and ends at rest uses the accelerate/decelerate
//! triangle) and zero time for a Turn in place or a VTOL Pitch (its level change is flown along
//! the Straight after it, which is timed over its climbing length).

use super::hex::Hex;
use super::speed::Dynamics;
use crate::geo::GeoPoint;

/// The maneuver that leads to a plan point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Maneuver {
    /// The first point.
    Start,
    /// Vertical takeoff from the ground to the first level (outside the honeycomb).
    Takeoff,
    /// A Straight to the next cell.
    Straight,
    /// A Turn (VTOL in place; CTOL inside the cell).
    Turn,
    /// A Pitch to the next flight level.
    Pitch,
    /// Vertical descent to the ground (outside the honeycomb).
    Land,
}

impl Maneuver {
    /// The lower-case name used in `plan.json`.
    pub fn name(self) -> &'static str {
        match self {
            Maneuver::Start => "start",
            Maneuver::Takeoff => "takeoff",
            Maneuver::Straight => "straight",
            Maneuver::Turn => "turn",
            Maneuver::Pitch => "pitch",
            Maneuver::Land => "land",
        }
    }
}

/// One plan point.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanPoint {
    /// Local NED position relative to home, m.
    pub ned_m: [f64; 3],
    /// WGS84 position (altitude AMSL).
    pub geo: GeoPoint,
    /// Altitude above home, m.
    pub alt_rel_m: f64,
    /// The cell.
    pub hex: Hex,
    /// Flight level index (`Plan::level_base_m + level · Plan::level_m` = altitude above
    /// home); takeoff/land points carry the level they leave or reach, a VTOL Pitch point the
    /// level it climbs or descends to (its position is where that change starts).
    pub level: i32,
    /// Heading index 0..12 (30° steps).
    pub heading: usize,
    /// Heading, degrees clockwise from north.
    pub heading_deg: f64,
    /// The maneuver that reaches this point.
    pub maneuver: Maneuver,
    /// Feasible speed interval here, m/s.
    pub speed_min_mps: f64,
    /// Feasible speed interval here, m/s.
    pub speed_max_mps: f64,
    /// Chosen (maximal feasible) speed, m/s.
    pub speed_mps: f64,
    /// Time since the plan start, s.
    pub t_s: f64,
    /// The leg (0-based) this point ends; the start point belongs to leg 0.
    pub leg: usize,
}

/// Per-leg summary.
#[derive(Debug, Clone, PartialEq)]
pub struct LegInfo {
    /// Index of the leg's goal point in `points`.
    pub goal_point: usize,
    /// Expanded states.
    pub expansions: u32,
    /// Path length of the leg, m.
    pub length_m: f64,
    /// A* path cost in integer cost units (`moves::COST_UNIT` per cell spacing).
    pub cost_units: u32,
    /// The mission item the leg flies to, if planned from items.
    pub item_seq: Option<u16>,
}

/// A planned mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Points in flight order.
    pub points: Vec<PlanPoint>,
    /// Legs in order.
    pub legs: Vec<LegInfo>,
    /// Total path length (horizontal and vertical), m.
    pub length_m: f64,
    /// Total duration, s.
    pub duration_s: f64,
    /// Total expanded states.
    pub expansions: u64,
    /// Acceleration limits used, m/s².
    pub dynamics: Dynamics,
    /// Cell spacing, m.
    pub cell_m: f64,
    /// Height between this plan's flight levels, m (at most `HEX_LEVEL_M`).
    pub level_m: f64,
    /// Altitude above home of level 0, m: level k flies at `level_base_m + k · level_m`.
    pub level_base_m: f64,
}
