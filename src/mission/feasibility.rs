//! Feasibility checks on a complete upload, so that what would be refused at arm (or flown
//! wrongly) is refused at upload, with the item named by its seq (the number QGroundControl
//! and MAVSDK put in MISSION_ITEM_INT) and one readable line.
//!
//! Contract: call [`check_feasibility`] on a list that passed
//! [`super::validate::validate_list`] (seq order, frames, coordinate ranges, finite altitudes),
//! before it replaces the stored list; on `Err` send MISSION_ACK with the result for
//! [`ValidationError::field`] and a STATUSTEXT with the error's `Display` text, and keep the
//! stored list. Work is bounded: O(n) per item list, O(v²) per fence polygon of v vertices,
//! and the DO_JUMP expansion stops at [`super::nav::MAX_STEPS`].
//!
//! Rules (mission list):
//! * **Altitude**: a waypoint or loiter altitude must lie in
//!   [`MIN_ALT_REL_M`]`..=`[`Limits::alt_max_rel_m`] above home, the top being the highest
//!   flight level (`floor(HEX_ALT_MAX_M / HEX_LEVEL_M) · HEX_LEVEL_M`, 150 m by default);
//!   a takeoff altitude `0..=` the top (0 takes off to MIS_TAKEOFF_ALT's minimum). Refused,
//!   never clamped. Land items are not checked (they land at ground level).
//! * **0,0**: NAV_WAYPOINT and NAV_LOITER_UNLIM / _TURNS / _TO_ALT at latitude 0, longitude 0
//!   are refused; for NAV_TAKEOFF, NAV_LAND and NAV_LOITER_TIME 0,0 means "here".
//! * **Distances** (PX4's MIS_DIST_1WP, MIS_DIST_WPS; ≤ 0 disables): the first item with a
//!   position no farther than MIS_DIST_1WP from home, consecutive positions (list order) no
//!   farther apart than MIS_DIST_WPS, horizontal great-circle distance.
//! * **DO_JUMP**: a jump to itself is refused, and so is a repeat count that is negative,
//!   fractional or NaN: hexpilot plans the whole mission before flight, so PX4's −1
//!   ("forever") is not supported. The whole expansion must stay within `MAX_STEPS`.
//! * **DO_CHANGE_SPEED**: param2 NaN (unset), −1 (no change), −2 (default) or ≥ 0 m/s; other
//!   negative values and ±inf are refused (speeds above MPC_XY_VEL_MAX are clipped in flight).
//! * **Hold times**: NAV_WAYPOINT hold (param1), NAV_LOITER_TIME and NAV_DELAY (param1) must
//!   be NaN (unset) or `0..=`[`MAX_HOLD_S`] s (one hour). NAV_DELAY −1 (time of day) is refused.
//! * **Home**: home inside a no-flight zone of the stored fence refuses the mission.
//!
//! Rules (fence list): every polygon has at least 3 distinct vertices (1 mm apart), not all on
//! one line, an area of at least [`MIN_POLYGON_AREA_M2`] and no edges that cross, touch or
//! fold back; home must not lie inside an exclusion zone (circle or polygon, any altitude).

use super::fence::{Fence, Shape, Zone};
use super::geometry::{self, Ne};
use super::item::{MissionItem, MissionKind, cmd, frame};
use super::nav::{self, NavError};
use super::validate::{Field, ValidationError};
use crate::geo::{GeoPoint, LocalFrame};
use crate::params::ParamStore;
use thiserror::Error;

/// Lowest altitude above home a waypoint may ask for, m (below is the ground).
pub const MIN_ALT_REL_M: f64 = 1.0;

/// Whether `it` is a `QGC WPL` home line uploaded as a mission item (what MAVProxy's
/// `wp load` sends as item 0, following ArduPilot, which keeps home at seq 0): seq 0, a
/// NAV_WAYPOINT in frame GLOBAL (AMSL, 0 or 5), marked current, below [`MIN_ALT_REL_M`] above
/// `home_alt_amsl_m`. Such an item is accepted, not flown, and reported reached at once.
pub fn is_home_line(it: &MissionItem, home_alt_amsl_m: f64) -> bool {
    it.seq == 0
        && it.command == cmd::NAV_WAYPOINT
        && matches!(it.frame, frame::GLOBAL | frame::GLOBAL_INT)
        && it.current
        && it.alt_rel_m(home_alt_amsl_m) < MIN_ALT_REL_M
}

/// Longest hold, loiter or delay time an item may ask for, s.
pub const MAX_HOLD_S: f64 = 3600.0;

/// Smallest area of a fence polygon, m² (below it is a line or a point).
pub const MIN_POLYGON_AREA_M2: f64 = 1.0;

/// MAV_CMD_NAV_LOITER_TO_ALT.
const NAV_LOITER_TO_ALT: u16 = 31;

/// The limits the checks use, from the parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Highest altitude above home: the top flight level, m.
    pub alt_max_rel_m: f64,
    /// MIS_DIST_1WP, m (≤ 0 = no limit).
    pub dist_1wp_m: f64,
    /// MIS_DIST_WPS, m (≤ 0 = no limit).
    pub dist_wps_m: f64,
}

impl Limits {
    /// From HEX_LEVEL_M, HEX_ALT_MAX_M, MIS_DIST_1WP and MIS_DIST_WPS (missing = no limit).
    pub fn from_params(p: &ParamStore) -> Self {
        Self::from_lookup(&|n| p.get_f64(n))
    }

    /// As [`Limits::from_params`], from a name → value lookup.
    pub fn from_lookup(get: &dyn Fn(&str) -> Option<f64>) -> Self {
        let level_m = get("HEX_LEVEL_M").unwrap_or(15.0);
        let alt_max = get("HEX_ALT_MAX_M").unwrap_or(150.0);
        let top = if level_m > 0.0 { (alt_max / level_m + 1e-9).floor() * level_m } else { 0.0 };
        Self {
            alt_max_rel_m: top,
            dist_1wp_m: get("MIS_DIST_1WP").unwrap_or(0.0),
            dist_wps_m: get("MIS_DIST_WPS").unwrap_or(0.0),
        }
    }
}

/// What the checks need besides the list.
#[derive(Debug, Clone, Copy)]
pub struct Env<'a> {
    /// Home (AMSL altitude for frames 0 and 5).
    pub home: GeoPoint,
    /// The stored fence (for a mission upload).
    pub fence: &'a Fence,
    /// Limits from the parameters.
    pub limits: Limits,
}

/// Why an otherwise valid list cannot be flown. One line each: what, the value, what to do.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Infeasible {
    /// An altitude below [`MIN_ALT_REL_M`] (or below ground for a takeoff).
    #[error(
        "mission item {seq}: altitude {alt_rel_m:.1} m above home is below {min_m} m; send an altitude of {min_m}..{max_m} m above home"
    )]
    TooLow {
        /// The item.
        seq: u16,
        /// Its altitude above home, m.
        alt_rel_m: f64,
        /// The lowest allowed, m.
        min_m: f64,
        /// The highest allowed, m.
        max_m: f64,
    },
    /// An altitude above the top flight level.
    #[error(
        "mission item {seq}: altitude {alt_rel_m:.1} m above home is above the top flight level {max_m} m (HEX_ALT_MAX_M); send at most {max_m} m"
    )]
    TooHigh {
        /// The item.
        seq: u16,
        /// Its altitude above home, m.
        alt_rel_m: f64,
        /// The top level, m.
        max_m: f64,
    },
    /// A place to fly to at latitude 0, longitude 0.
    #[error(
        "mission item {seq}: command {command} at latitude 0, longitude 0 has no real position; send the waypoint's coordinates"
    )]
    NullIsland {
        /// The item.
        seq: u16,
        /// Its command.
        command: u16,
    },
    /// The first position farther from home than MIS_DIST_1WP.
    #[error(
        "mission item {seq}: {dist_m:.0} m from home, farther than MIS_DIST_1WP {limit_m:.0} m; move it closer or raise MIS_DIST_1WP"
    )]
    FirstTooFar {
        /// The item.
        seq: u16,
        /// Distance from home, m.
        dist_m: f64,
        /// The limit, m.
        limit_m: f64,
    },
    /// Two consecutive positions farther apart than MIS_DIST_WPS.
    #[error(
        "mission item {seq}: {dist_m:.0} m from item {from_seq}, farther than MIS_DIST_WPS {limit_m:.0} m; add waypoints between or raise MIS_DIST_WPS"
    )]
    LegTooLong {
        /// The item.
        seq: u16,
        /// The previous item with a position.
        from_seq: u16,
        /// Distance between them, m.
        dist_m: f64,
        /// The limit, m.
        limit_m: f64,
    },
    /// A DO_JUMP to its own seq.
    #[error("mission item {seq}: DO_JUMP jumps to itself; set param1 to another item's seq")]
    JumpToItself {
        /// The item.
        seq: u16,
    },
    /// A DO_JUMP repeat count that is not a whole number ≥ 0.
    #[error(
        "mission item {seq}: DO_JUMP repeat {repeat} is not supported; send a whole number >= 0 (missions are planned whole, so -1 = forever is refused)"
    )]
    JumpRepeat {
        /// The item.
        seq: u16,
        /// The param2 value.
        repeat: f32,
    },
    /// A DO_CHANGE_SPEED speed that is negative (other than −1/−2) or infinite.
    #[error(
        "mission item {seq}: DO_CHANGE_SPEED speed {speed} m/s is invalid; send a speed >= 0, -1 (no change) or -2 (default)"
    )]
    Speed {
        /// The item.
        seq: u16,
        /// The param2 value.
        speed: f32,
    },
    /// A hold, loiter or delay time outside `0..=MAX_HOLD_S`.
    #[error(
        "mission item {seq}: command {command} time {seconds} s is outside 0..{MAX_HOLD_S} s; send a time in seconds"
    )]
    HoldTime {
        /// The item.
        seq: u16,
        /// Its command.
        command: u16,
        /// The param1 value, s.
        seconds: f32,
    },
    /// The mission cannot be interpreted as navigation steps (a jump loop too long, an item without a
    /// position).
    #[error("{0}")]
    Steps(NavError),
    /// A fence polygon with fewer than 3 distinct vertices or (almost) no area.
    #[error(
        "fence item {seq}: polygon has {distinct} distinct vertices and {area_m2:.1} m2 area; send at least 3 distinct vertices enclosing an area"
    )]
    DegeneratePolygon {
        /// The polygon's first item.
        seq: u16,
        /// Distinct vertices.
        distinct: usize,
        /// Its area, m².
        area_m2: f64,
    },
    /// A fence polygon whose edges cross.
    #[error(
        "fence item {seq}: polygon edge from item {edge_a} crosses the edge from item {edge_b}; send the vertices in order around the zone"
    )]
    CrossingEdges {
        /// The polygon's first item.
        seq: u16,
        /// The item starting the first edge.
        edge_a: u16,
        /// The item starting the second edge.
        edge_b: u16,
    },
    /// Home lies inside a no-flight zone.
    #[error(
        "fence item {seq}: home ({lat:.6}, {lon:.6}) lies inside this no-flight zone; the vehicle could not take off; move the zone off home"
    )]
    HomeInExclusion {
        /// The zone's first item.
        seq: u16,
        /// Home latitude, degrees.
        lat: f64,
        /// Home longitude, degrees.
        lon: f64,
    },
}

impl Infeasible {
    /// Which field of the item the refusal is about.
    pub fn field(&self) -> Field {
        match self {
            Infeasible::TooLow { .. } | Infeasible::TooHigh { .. } => Field::Z,
            Infeasible::NullIsland { .. }
            | Infeasible::FirstTooFar { .. }
            | Infeasible::LegTooLong { .. }
            | Infeasible::DegeneratePolygon { .. }
            | Infeasible::CrossingEdges { .. }
            | Infeasible::HomeInExclusion { .. } => Field::X,
            Infeasible::JumpToItself { .. } | Infeasible::HoldTime { .. } => Field::Param1,
            Infeasible::JumpRepeat { .. } | Infeasible::Speed { .. } => Field::Param2,
            Infeasible::Steps(e) => match e {
                NavError::BadJumpTarget { .. } => Field::Param1,
                NavError::EndlessJump { .. } => Field::Param2,
                NavError::NoPosition { .. } => Field::X,
            },
        }
    }
}

impl Infeasible {
    /// The mission item the refusal is about (`None` for a fence refusal).
    pub fn seq(&self) -> Option<u16> {
        match self {
            Infeasible::TooLow { seq, .. }
            | Infeasible::TooHigh { seq, .. }
            | Infeasible::NullIsland { seq, .. }
            | Infeasible::FirstTooFar { seq, .. }
            | Infeasible::LegTooLong { seq, .. }
            | Infeasible::JumpToItself { seq }
            | Infeasible::JumpRepeat { seq, .. }
            | Infeasible::Speed { seq, .. }
            | Infeasible::HoldTime { seq, .. } => Some(*seq),
            Infeasible::Steps(
                NavError::BadJumpTarget { seq, .. }
                | NavError::EndlessJump { seq, .. }
                | NavError::NoPosition { seq, .. },
            ) => Some(*seq),
            Infeasible::DegeneratePolygon { .. }
            | Infeasible::CrossingEdges { .. }
            | Infeasible::HomeInExclusion { .. } => None,
        }
    }

    /// A text of at most 50 bytes for a single STATUSTEXT (prefer the `Display` text, sent
    /// chunked).
    pub fn short(&self) -> String {
        let s = match self {
            Infeasible::TooLow { seq, alt_rel_m, min_m, .. } => {
                format!("Item {seq}: alt {alt_rel_m:.0} m below {min_m} m")
            }
            Infeasible::TooHigh { seq, alt_rel_m, max_m } => {
                format!("Item {seq}: alt {alt_rel_m:.0} m above top {max_m} m")
            }
            Infeasible::NullIsland { seq, .. } => {
                format!("Item {seq}: lat/lon 0,0; send coordinates")
            }
            Infeasible::FirstTooFar { seq, dist_m, .. } => {
                format!("Item {seq}: {dist_m:.0} m from home > MIS_DIST_1WP")
            }
            Infeasible::LegTooLong { seq, dist_m, .. } => {
                format!("Item {seq}: leg {dist_m:.0} m > MIS_DIST_WPS")
            }
            Infeasible::JumpToItself { seq } => format!("Item {seq}: DO_JUMP to itself"),
            Infeasible::JumpRepeat { seq, repeat } => {
                format!("Item {seq}: DO_JUMP repeat {repeat}; send >= 0")
            }
            Infeasible::Speed { seq, speed } => format!("Item {seq}: speed {speed} m/s invalid"),
            Infeasible::HoldTime { seq, seconds, .. } => {
                format!("Item {seq}: time {seconds} s not 0..{MAX_HOLD_S}")
            }
            Infeasible::Steps(e) => e.to_string(),
            Infeasible::DegeneratePolygon { seq, .. } => {
                format!("Fence item {seq}: polygon degenerate")
            }
            Infeasible::CrossingEdges { seq, .. } => {
                format!("Fence item {seq}: polygon edges cross")
            }
            Infeasible::HomeInExclusion { seq, .. } => {
                format!("Fence item {seq}: home inside no-fly zone")
            }
        };
        super::validate::truncate_50(s)
    }
}

impl From<Infeasible> for ValidationError {
    fn from(e: Infeasible) -> Self {
        ValidationError::Infeasible(e)
    }
}

/// Checks a complete, validated list of `kind` against `env` (see the module doc for the
/// rules). Rally lists are not checked.
///
/// # Errors
/// The first problem, as [`ValidationError::Infeasible`] (or the fence error if the fence
/// list does not parse).
pub fn check_feasibility(
    kind: MissionKind,
    items: &[MissionItem],
    env: &Env<'_>,
) -> Result<(), ValidationError> {
    match kind {
        MissionKind::Mission => check_mission(items, env).map_err(ValidationError::from),
        MissionKind::Fence => {
            let fence = Fence::from_items(items)?;
            check_fence(&fence, env.home).map_err(ValidationError::from)
        }
        MissionKind::Rally => Ok(()),
    }
}

fn check_mission(items: &[MissionItem], env: &Env<'_>) -> Result<(), Infeasible> {
    check_home(env.fence, env.home)?;
    let mut prev: Option<(u16, f64, f64)> = None;
    for it in items {
        if is_home_line(it, env.home.alt_amsl_m) && items.len() > 1 {
            continue;
        }
        check_item(it, env)?;
        if let Some((lat, lon)) = position(it) {
            check_distance(it.seq, (lat, lon), prev, env)?;
            prev = Some((it.seq, lat, lon));
        }
    }
    nav::steps(items, 0, env.home.alt_amsl_m).map_err(Infeasible::Steps)?;
    Ok(())
}

/// The item's latitude/longitude if it names a real position (not 0,0 = "here").
fn position(it: &MissionItem) -> Option<(f64, f64)> {
    let real = frame::is_global(it.frame) && !(it.x == 0 && it.y == 0);
    (real && super::validate::needs_position(it.command)).then(|| (it.lat_deg(), it.lon_deg()))
}

fn check_item(it: &MissionItem, env: &Env<'_>) -> Result<(), Infeasible> {
    let seq = it.seq;
    let goes_to_a_point = matches!(
        it.command,
        cmd::NAV_WAYPOINT | cmd::NAV_LOITER_UNLIM | cmd::NAV_LOITER_TURNS | NAV_LOITER_TO_ALT
    );
    let at_null_island = frame::is_global(it.frame) && it.x == 0 && it.y == 0;
    if goes_to_a_point && at_null_island {
        return Err(Infeasible::NullIsland { seq, command: it.command });
    }
    let max_m = env.limits.alt_max_rel_m;
    let alt = |it: &MissionItem| {
        if frame::is_global(it.frame) { it.alt_rel_m(env.home.alt_amsl_m) } else { f64::from(it.z) }
    };
    let alt_range = match it.command {
        _ if goes_to_a_point => Some(MIN_ALT_REL_M),
        cmd::NAV_LOITER_TIME if !at_null_island => Some(MIN_ALT_REL_M),
        cmd::NAV_TAKEOFF | 84 => Some(0.0),
        _ => None,
    };
    if let Some(min_m) = alt_range {
        let alt_rel_m = alt(it);
        if alt_rel_m < min_m {
            return Err(Infeasible::TooLow { seq, alt_rel_m, min_m, max_m });
        }
        if alt_rel_m > max_m + 1e-6 {
            return Err(Infeasible::TooHigh { seq, alt_rel_m, max_m });
        }
    }
    check_params(it)
}

fn check_params(it: &MissionItem) -> Result<(), Infeasible> {
    let seq = it.seq;
    let hold_ok = |s: f32| s.is_nan() || (0.0..=MAX_HOLD_S as f32).contains(&s);
    match it.command {
        cmd::NAV_WAYPOINT | cmd::NAV_LOITER_TIME | cmd::NAV_DELAY if !hold_ok(it.param1) => {
            Err(Infeasible::HoldTime { seq, command: it.command, seconds: it.param1 })
        }
        cmd::DO_JUMP if it.param1 == f32::from(seq) => Err(Infeasible::JumpToItself { seq }),
        cmd::DO_JUMP if !(it.param2 >= 0.0 && it.param2.fract() == 0.0) => {
            Err(Infeasible::JumpRepeat { seq, repeat: it.param2 })
        }
        cmd::DO_CHANGE_SPEED => {
            let v = it.param2;
            let ok = v.is_nan() || v == -1.0 || v == -2.0 || (v >= 0.0 && v.is_finite());
            if ok { Ok(()) } else { Err(Infeasible::Speed { seq, speed: v }) }
        }
        _ => Ok(()),
    }
}

fn check_distance(
    seq: u16,
    (lat, lon): (f64, f64),
    prev: Option<(u16, f64, f64)>,
    env: &Env<'_>,
) -> Result<(), Infeasible> {
    match prev {
        None if env.limits.dist_1wp_m > 0.0 => {
            let dist_m = geometry::distance_m(env.home.lat_deg, env.home.lon_deg, lat, lon);
            if dist_m > env.limits.dist_1wp_m {
                return Err(Infeasible::FirstTooFar {
                    seq,
                    dist_m,
                    limit_m: env.limits.dist_1wp_m,
                });
            }
        }
        Some((from_seq, plat, plon)) if env.limits.dist_wps_m > 0.0 => {
            let dist_m = geometry::distance_m(plat, plon, lat, lon);
            if dist_m > env.limits.dist_wps_m {
                let limit_m = env.limits.dist_wps_m;
                return Err(Infeasible::LegTooLong { seq, from_seq, dist_m, limit_m });
            }
        }
        _ => {}
    }
    Ok(())
}

/// Refuses a fence whose polygons are degenerate or self-crossing, or that puts home inside
/// an exclusion zone.
fn check_fence(fence: &Fence, home: GeoPoint) -> Result<(), Infeasible> {
    let frame = LocalFrame::new(home);
    for z in &fence.zones {
        if let Shape::Polygon(v) = &z.shape {
            let ne: Vec<Ne> = v.iter().map(|(lat, lon)| frame.to_ne_m(*lat, *lon)).collect();
            let distinct = geometry::distinct_vertices(&ne);
            let area_m2 = geometry::signed_area_m2(&ne).abs();
            let flat = geometry::all_on_one_line(&ne, 0.01);
            let crossing = geometry::first_crossing(&ne);
            // A bow tie has no net area but is a crossing, not a line.
            if distinct < 3 || flat || (area_m2 < MIN_POLYGON_AREA_M2 && crossing.is_none()) {
                return Err(Infeasible::DegeneratePolygon { seq: z.first_seq, distinct, area_m2 });
            }
            if let Some((a, b)) = crossing {
                let at = |i: usize| z.first_seq.saturating_add(i as u16);
                return Err(Infeasible::CrossingEdges {
                    seq: z.first_seq,
                    edge_a: at(a),
                    edge_b: at(b),
                });
            }
        }
    }
    check_home(fence, home)
}

fn check_home(fence: &Fence, home: GeoPoint) -> Result<(), Infeasible> {
    let frame = LocalFrame::new(home);
    match fence.exclusions().find(|z| contains_home(z, &frame)) {
        Some(z) => Err(Infeasible::HomeInExclusion {
            seq: z.first_seq,
            lat: home.lat_deg,
            lon: home.lon_deg,
        }),
        None => Ok(()),
    }
}

fn contains_home(z: &Zone, frame: &LocalFrame) -> bool {
    let home = frame.origin();
    match &z.shape {
        Shape::Circle { lat_deg, lon_deg, radius_m } => {
            geometry::distance_m(home.lat_deg, home.lon_deg, *lat_deg, *lon_deg) < *radius_m
        }
        Shape::Polygon(v) => {
            let ne: Vec<Ne> = v.iter().map(|(lat, lon)| frame.to_ne_m(*lat, *lon)).collect();
            geometry::contains(&ne, (0.0, 0.0))
        }
    }
}
