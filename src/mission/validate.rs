//! Whole-list validation of an uploaded (or loaded) mission or fence list, after PX4's rules:
//! seq runs 0..n−1, frames 0, 3, 5, 6 (and 2 for items without a position), coordinates finite
//! and in range, fence commands only in fence lists (vertex counts consistent), mission
//! commands only in mission lists. Every other command is accepted and stored, even the ones
//! hexpilot ignores (MAVSDK and QGroundControl emit camera, gimbal and speed items).
//!
//! Pure: no MAVLink types here; the protocol maps [`ValidationError::field`] to a
//! MAV_MISSION_RESULT.

use super::fence::{Fence, FenceError};
use super::item::{MissionItem, MissionKind, cmd, frame};
use thiserror::Error;

/// Which part of an item a validation error is about (maps to MAV_MISSION_RESULT).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    /// The seq numbering (MAV_MISSION_INVALID_SEQUENCE).
    Sequence,
    /// The frame (MAV_MISSION_UNSUPPORTED_FRAME).
    Frame,
    /// The command, in the wrong list (MAV_MISSION_UNSUPPORTED).
    Command,
    /// param1 (MAV_MISSION_INVALID_PARAM1).
    Param1,
    /// x / latitude (MAV_MISSION_INVALID_PARAM5_X).
    X,
    /// y / longitude (MAV_MISSION_INVALID_PARAM6_Y).
    Y,
    /// z / altitude (MAV_MISSION_INVALID_PARAM7).
    Z,
    /// param2 (MAV_MISSION_INVALID_PARAM2).
    Param2,
}

/// Why an item list is refused. `Display` is the full one-line reason (send it as a chunked
/// STATUSTEXT); [`ValidationError::short`] is a ≤ 50-byte version for a single STATUSTEXT.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ValidationError {
    /// Item `index` carries seq `seq` (or a different list kind).
    #[error("item {index}: seq {seq} or list kind is out of order; send items numbered 0..n-1")]
    Sequence {
        /// Position in the list.
        index: usize,
        /// The seq it carries.
        seq: u16,
    },
    /// A frame hexpilot does not accept for this command.
    #[error(
        "item {seq}: frame {frame} is not supported for command {command}; send frame 0 (altitude AMSL) or 3 (above home), 2 for items without a position (terrain frame 10 is refused: hexpilot has no terrain data)"
    )]
    Frame {
        /// Offending item.
        seq: u16,
        /// Its frame.
        frame: u8,
        /// Its command.
        command: u16,
    },
    /// A command that does not belong in this list (fence command in a mission, ...).
    #[error("item {seq}: command {command} does not belong in a {kind:?} list")]
    WrongList {
        /// Offending item.
        seq: u16,
        /// Its command.
        command: u16,
        /// The list it was uploaded to.
        kind: MissionKind,
    },
    /// A latitude outside ±90° (degE7).
    #[error("item {seq}: latitude {lat_e7} degE7 is out of range; send -90..90 degrees x 1e7")]
    Latitude {
        /// Offending item.
        seq: u16,
        /// The raw value.
        lat_e7: i32,
    },
    /// A longitude outside ±180° (degE7).
    #[error("item {seq}: longitude {lon_e7} degE7 is out of range; send -180..180 degrees x 1e7")]
    Longitude {
        /// Offending item.
        seq: u16,
        /// The raw value.
        lon_e7: i32,
    },
    /// A position item whose altitude is NaN or infinite.
    #[error("item {seq}: altitude {z} m is not a finite number; send an altitude in metres")]
    Altitude {
        /// Offending item.
        seq: u16,
        /// The value seen.
        z: f32,
    },
    /// A DO_JUMP whose target is not an item of the list.
    #[error("item {seq}: DO_JUMP target {target} is not an item of this {count}-item mission")]
    JumpTarget {
        /// Offending item.
        seq: u16,
        /// The param1 value.
        target: f32,
        /// Items in the list.
        count: usize,
    },
    /// The fence items do not form a valid fence.
    #[error("{0}")]
    Fence(#[from] FenceError),
    /// The list is well-formed but cannot be flown ([`super::feasibility`]).
    #[error("{0}")]
    Infeasible(super::feasibility::Infeasible),
}

impl ValidationError {
    /// Which field the error is about.
    pub fn field(&self) -> Field {
        match self {
            ValidationError::Sequence { .. } => Field::Sequence,
            ValidationError::Frame { .. } => Field::Frame,
            ValidationError::WrongList { .. } => Field::Command,
            ValidationError::Latitude { .. } => Field::X,
            ValidationError::Longitude { .. } => Field::Y,
            ValidationError::Altitude { .. } => Field::Z,
            ValidationError::JumpTarget { .. } => Field::Param1,
            ValidationError::Fence(f) => match f {
                FenceError::BadVertexCount { .. }
                | FenceError::TruncatedPolygon { .. }
                | FenceError::BadRadius { .. } => Field::Param1,
                FenceError::BadCoordinate { .. } => Field::X,
                FenceError::NotAFenceCommand { .. } => Field::Command,
            },
            ValidationError::Infeasible(e) => e.field(),
        }
    }

    /// The mission (or fence) item the error is about, if one item is.
    pub fn seq(&self) -> Option<u16> {
        match self {
            ValidationError::Sequence { index, .. } => u16::try_from(*index).ok(),
            ValidationError::Frame { seq, .. }
            | ValidationError::WrongList { seq, .. }
            | ValidationError::Latitude { seq, .. }
            | ValidationError::Longitude { seq, .. }
            | ValidationError::Altitude { seq, .. }
            | ValidationError::JumpTarget { seq, .. } => Some(*seq),
            ValidationError::Fence(_) => None,
            ValidationError::Infeasible(e) => e.seq(),
        }
    }

    /// A one-line text of at most 50 characters for a STATUSTEXT: what failed, the value,
    /// what to do.
    pub fn short(&self) -> String {
        let s = match self {
            ValidationError::Sequence { index, seq } => {
                format!("Item {index}: seq {seq} out of order; resend 0..n-1")
            }
            ValidationError::Frame { seq, frame, .. } => {
                format!("Item {seq}: frame {frame} unsupported; use 0/3/5/6")
            }
            ValidationError::WrongList { seq, command, kind } => {
                format!("Item {seq}: cmd {command} not allowed in {kind:?} list")
            }
            ValidationError::Latitude { seq, lat_e7 } => {
                format!("Item {seq}: lat {:.5} out of range; fix it", f64::from(*lat_e7) * 1e-7)
            }
            ValidationError::Longitude { seq, lon_e7 } => {
                format!("Item {seq}: lon {:.5} out of range; fix it", f64::from(*lon_e7) * 1e-7)
            }
            ValidationError::Altitude { seq, z } => {
                format!("Item {seq}: altitude {z} invalid; send metres")
            }
            ValidationError::JumpTarget { seq, target, .. } => {
                format!("Item {seq}: DO_JUMP target {target} not in list")
            }
            ValidationError::Fence(f) => fence_short(f),
            ValidationError::Infeasible(e) => e.short(),
        };
        truncate_50(s)
    }
}

fn fence_short(f: &FenceError) -> String {
    match f {
        FenceError::BadVertexCount { seq, count } => {
            format!("Fence item {seq}: vertex count {count} inconsistent")
        }
        FenceError::TruncatedPolygon { seq, expected, got } => {
            format!("Fence item {seq}: polygon has {got} of {expected} vertices")
        }
        FenceError::BadRadius { seq, radius } => {
            format!("Fence item {seq}: radius {radius} m must be > 0")
        }
        FenceError::BadCoordinate { seq, lat, lon } => {
            format!("Fence item {seq}: ({lat:.3},{lon:.3}) out of range")
        }
        FenceError::NotAFenceCommand { seq, command } => {
            format!("Fence item {seq}: cmd {command} is not a fence cmd")
        }
    }
}

/// Cuts `s` to at most 50 bytes at a character boundary (STATUSTEXT's text field).
pub fn truncate_50(mut s: String) -> String {
    if s.len() > 50 {
        let mut end = 50;
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        s.truncate(end);
    }
    s
}

/// Whether a command needs a position (x/y/z are a location), so it must use a global frame.
pub fn needs_position(command: u16) -> bool {
    matches!(
        command,
        cmd::NAV_WAYPOINT
            | cmd::NAV_LOITER_UNLIM
            | cmd::NAV_LOITER_TURNS
            | cmd::NAV_LOITER_TIME
            | cmd::NAV_LAND
            | cmd::NAV_TAKEOFF
            | 31 // NAV_LOITER_TO_ALT
            | 84 // NAV_VTOL_TAKEOFF
            | 85 // NAV_VTOL_LAND
            | cmd::RALLY_POINT
    ) || cmd::is_fence(command)
}

/// Validates a complete list of `kind` (items in upload order).
///
/// # Errors
/// The first problem found, naming the item.
pub fn validate_list(kind: MissionKind, items: &[MissionItem]) -> Result<(), ValidationError> {
    for (index, it) in items.iter().enumerate() {
        if usize::from(it.seq) != index || it.kind != kind {
            return Err(ValidationError::Sequence { index, seq: it.seq });
        }
        check_command_list(kind, it)?;
        check_frame_and_position(it)?;
        if kind == MissionKind::Mission && it.command == cmd::DO_JUMP {
            let t = it.param1;
            if !(t.is_finite() && t >= 0.0 && t.fract() == 0.0 && (t as usize) < items.len()) {
                return Err(ValidationError::JumpTarget {
                    seq: it.seq,
                    target: t,
                    count: items.len(),
                });
            }
        }
    }
    if kind == MissionKind::Fence {
        Fence::from_items(items)?;
    }
    Ok(())
}

fn check_command_list(kind: MissionKind, it: &MissionItem) -> Result<(), ValidationError> {
    let is_fence = cmd::is_fence(it.command);
    let is_rally = it.command == cmd::RALLY_POINT;
    let ok = match kind {
        MissionKind::Mission => !is_fence && !is_rally,
        MissionKind::Fence => is_fence,
        MissionKind::Rally => is_rally,
    };
    if ok {
        Ok(())
    } else {
        Err(ValidationError::WrongList { seq: it.seq, command: it.command, kind })
    }
}

fn check_frame_and_position(it: &MissionItem) -> Result<(), ValidationError> {
    let global = frame::is_global(it.frame);
    let frame_ok = if needs_position(it.command) { global } else { frame::is_supported(it.frame) };
    if !frame_ok {
        return Err(ValidationError::Frame { seq: it.seq, frame: it.frame, command: it.command });
    }
    if global && needs_position(it.command) {
        if it.x.unsigned_abs() > 900_000_000 {
            return Err(ValidationError::Latitude { seq: it.seq, lat_e7: it.x });
        }
        if it.y.unsigned_abs() > 1_800_000_000 {
            return Err(ValidationError::Longitude { seq: it.seq, lon_e7: it.y });
        }
        if !it.z.is_finite() {
            return Err(ValidationError::Altitude { seq: it.seq, z: it.z });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wp(seq: u16, command: u16, fr: u8) -> MissionItem {
        MissionItem {
            seq,
            frame: fr,
            command,
            current: seq == 0,
            autocontinue: true,
            param1: f32::NAN,
            param2: f32::NAN,
            param3: f32::NAN,
            param4: f32::NAN,
            x: 473_977_420,
            y: 85_455_940,
            z: 10.0,
            kind: MissionKind::Mission,
        }
    }

    #[test]
    fn mavsdk_style_mission_is_accepted() {
        // 22, 178, 16, 178, 1001, 1000, 2000, 16, 93, 16, 21, 1001 (spec §4.2 probe).
        let cmds = [22u16, 178, 16, 178, 1001, 1000, 2000, 16, 93, 16, 21, 1001];
        let items: Vec<_> = cmds
            .iter()
            .enumerate()
            .map(|(i, &c)| {
                let fr =
                    if needs_position(c) { frame::GLOBAL_RELATIVE_ALT } else { frame::MISSION };
                let mut it = wp(i as u16, c, fr);
                if fr == frame::MISSION {
                    (it.x, it.y, it.z) = (if c == 1000 { 12 } else { 0 }, 0, f32::NAN);
                }
                it
            })
            .collect();
        assert_eq!(validate_list(MissionKind::Mission, &items), Ok(()));
    }

    #[test]
    fn refusals_name_the_field_and_fit_statustext() {
        let mut bad_lat = vec![wp(0, 16, 3)];
        bad_lat[0].x = 900_000_001;
        let e = validate_list(MissionKind::Mission, &bad_lat).expect_err("lat out of range");
        assert_eq!(e.field(), Field::X);
        assert!(e.short().len() <= 50, "{}", e.short());
        let frame2_wp = vec![wp(0, 16, frame::MISSION)];
        let e = validate_list(MissionKind::Mission, &frame2_wp).expect_err("frame 2 waypoint");
        assert_eq!(e.field(), Field::Frame);
        let fence_in_mission = vec![wp(0, cmd::FENCE_CIRCLE_EXCLUSION, 0)];
        let e = validate_list(MissionKind::Mission, &fence_in_mission).expect_err("wrong list");
        assert_eq!(e.field(), Field::Command);
        let mut jump = vec![wp(0, 16, 3), wp(1, cmd::DO_JUMP, frame::MISSION)];
        jump[1].param1 = 5.0;
        let e = validate_list(MissionKind::Mission, &jump).expect_err("jump target");
        assert_eq!(e.field(), Field::Param1);
        let mut nan_alt = vec![wp(0, 16, 3)];
        nan_alt[0].z = f32::NAN;
        assert_eq!(
            validate_list(MissionKind::Mission, &nan_alt).map_err(|e| e.field()),
            Err(Field::Z)
        );
    }

    #[test]
    fn truncation_respects_char_boundaries() {
        let s = truncate_50("é".repeat(40));
        assert!(s.len() <= 50 && s.chars().all(|c| c == 'é'));
    }
}
