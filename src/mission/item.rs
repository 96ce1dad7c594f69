//! A stored mission item, in the shape of MAVLink's MISSION_ITEM_INT.
//!
//! Items are stored exactly as uploaded (every command MAVSDK and QGroundControl emit is kept,
//! even those the vehicle ignores), so a download returns what was uploaded. Interpretation into
//! navigation goals happens elsewhere; this type only carries and checks the raw fields.

use serde::{Deserialize, Serialize};

/// Which of the three item lists an item belongs to (MAV_MISSION_TYPE).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum MissionKind {
    /// MAV_MISSION_TYPE_MISSION (0): navigation and DO items.
    Mission,
    /// MAV_MISSION_TYPE_FENCE (1): fence polygons, circles and the return point.
    Fence,
    /// MAV_MISSION_TYPE_RALLY (2): rally points (not stored by hexpilot).
    Rally,
}

impl MissionKind {
    /// The MAV_MISSION_TYPE number.
    pub fn as_u8(self) -> u8 {
        match self {
            MissionKind::Mission => 0,
            MissionKind::Fence => 1,
            MissionKind::Rally => 2,
        }
    }

    /// From a MAV_MISSION_TYPE number (255 = ALL is not a single kind).
    pub fn from_u8(v: u8) -> Option<Self> {
        match v {
            0 => Some(MissionKind::Mission),
            1 => Some(MissionKind::Fence),
            2 => Some(MissionKind::Rally),
            _ => None,
        }
    }
}

/// MAV_FRAME numbers hexpilot accepts in items.
pub mod frame {
    /// MAV_FRAME_GLOBAL: altitude AMSL.
    pub const GLOBAL: u8 = 0;
    /// MAV_FRAME_MISSION: not a position (DO items).
    pub const MISSION: u8 = 2;
    /// MAV_FRAME_GLOBAL_RELATIVE_ALT: altitude relative to home.
    pub const GLOBAL_RELATIVE_ALT: u8 = 3;
    /// MAV_FRAME_GLOBAL_INT (deprecated alias of 0 in MISSION_ITEM_INT).
    pub const GLOBAL_INT: u8 = 5;
    /// MAV_FRAME_GLOBAL_RELATIVE_ALT_INT (deprecated alias of 3).
    pub const GLOBAL_RELATIVE_ALT_INT: u8 = 6;

    /// Whether `f` carries a latitude/longitude in x/y.
    pub fn is_global(f: u8) -> bool {
        matches!(f, GLOBAL | GLOBAL_RELATIVE_ALT | GLOBAL_INT | GLOBAL_RELATIVE_ALT_INT)
    }

    /// Whether `z` is relative to home (else AMSL) for a global frame.
    pub fn is_relative_alt(f: u8) -> bool {
        matches!(f, GLOBAL_RELATIVE_ALT | GLOBAL_RELATIVE_ALT_INT)
    }

    /// Whether hexpilot accepts the frame at all.
    pub fn is_supported(f: u8) -> bool {
        is_global(f) || f == MISSION
    }
}

/// MAV_CMD numbers hexpilot interprets (others are stored and reported reached without effect).
pub mod cmd {
    /// MAV_CMD_NAV_WAYPOINT.
    pub const NAV_WAYPOINT: u16 = 16;
    /// MAV_CMD_NAV_LOITER_UNLIM.
    pub const NAV_LOITER_UNLIM: u16 = 17;
    /// MAV_CMD_NAV_LOITER_TURNS.
    pub const NAV_LOITER_TURNS: u16 = 18;
    /// MAV_CMD_NAV_LOITER_TIME.
    pub const NAV_LOITER_TIME: u16 = 19;
    /// MAV_CMD_NAV_RETURN_TO_LAUNCH.
    pub const NAV_RETURN_TO_LAUNCH: u16 = 20;
    /// MAV_CMD_NAV_LAND.
    pub const NAV_LAND: u16 = 21;
    /// MAV_CMD_NAV_TAKEOFF.
    pub const NAV_TAKEOFF: u16 = 22;
    /// MAV_CMD_NAV_DELAY.
    pub const NAV_DELAY: u16 = 93;
    /// MAV_CMD_DO_JUMP.
    pub const DO_JUMP: u16 = 177;
    /// MAV_CMD_DO_CHANGE_SPEED.
    pub const DO_CHANGE_SPEED: u16 = 178;
    /// MAV_CMD_NAV_FENCE_RETURN_POINT.
    pub const FENCE_RETURN_POINT: u16 = 5000;
    /// MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION.
    pub const FENCE_POLYGON_INCLUSION: u16 = 5001;
    /// MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION.
    pub const FENCE_POLYGON_EXCLUSION: u16 = 5002;
    /// MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION.
    pub const FENCE_CIRCLE_INCLUSION: u16 = 5003;
    /// MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION.
    pub const FENCE_CIRCLE_EXCLUSION: u16 = 5004;
    /// MAV_CMD_NAV_RALLY_POINT.
    pub const RALLY_POINT: u16 = 5100;

    /// Whether `c` is one of the fence commands (valid only in a fence list).
    pub fn is_fence(c: u16) -> bool {
        (FENCE_RETURN_POINT..=FENCE_CIRCLE_EXCLUSION).contains(&c)
    }
}

/// One item as stored: the fields of MISSION_ITEM_INT, with x/y as degE7 for global frames.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MissionItem {
    /// Position in its list, 0-based.
    pub seq: u16,
    /// MAV_FRAME number (see [`frame`]).
    pub frame: u8,
    /// MAV_CMD number.
    pub command: u16,
    /// Whether this was marked current at upload (informational; the store keeps the current seq).
    pub current: bool,
    /// Whether the mission continues automatically after this item.
    pub autocontinue: bool,
    /// Command parameter 1 (meaning per command; NaN = unset).
    pub param1: f32,
    /// Command parameter 2.
    pub param2: f32,
    /// Command parameter 3.
    pub param3: f32,
    /// Command parameter 4.
    pub param4: f32,
    /// Latitude in degE7 for global frames; otherwise parameter 5 as an integer.
    pub x: i32,
    /// Longitude in degE7 for global frames; otherwise parameter 6 as an integer.
    pub y: i32,
    /// Altitude in metres (relative or AMSL per frame); otherwise parameter 7.
    pub z: f32,
    /// Which list it belongs to.
    pub kind: MissionKind,
}

impl MissionItem {
    /// Latitude in degrees (meaningful for global frames).
    pub fn lat_deg(&self) -> f64 {
        f64::from(self.x) * 1e-7
    }

    /// Longitude in degrees (meaningful for global frames).
    pub fn lon_deg(&self) -> f64 {
        f64::from(self.y) * 1e-7
    }

    /// Whether this item carries a position (global frame).
    pub fn has_position(&self) -> bool {
        frame::is_global(self.frame)
    }

    /// Altitude relative to home in metres, given home's AMSL altitude.
    pub fn alt_rel_m(&self, home_alt_amsl_m: f64) -> f64 {
        if frame::is_relative_alt(self.frame) {
            f64::from(self.z)
        } else {
            f64::from(self.z) - home_alt_amsl_m
        }
    }
}
