//! The mission interpreter, first stage: a stored mission list → the linear sequence of
//! navigation steps the vehicle flies: positions with their hold time, acceptance radius and
//! yaw; loiters and delays; speed changes; land and return. DO_JUMP is unrolled with its repeat
//! count, so the whole mission can be planned before takeoff. Camera, gimbal and other DO items
//! become `NoOp` steps that are reported reached without effect.
//!
//! [`steps`] is the only reading of mission items into navigation: the vehicle, the upload
//! feasibility check and `hexpilot plan` / `smooth` / `fly` all go through it, and the second
//! stage (`vehicle::script::route`) plans the steps into legs.

use super::item::{MissionItem, cmd, frame};
use thiserror::Error;

/// Most steps one mission may unroll to (DO_JUMP loops included).
pub const MAX_STEPS: usize = 20_000;

/// A position in the mission: latitude, longitude (degrees) and altitude above home (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavPoint {
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Longitude, degrees.
    pub lon_deg: f64,
    /// Altitude above home, m.
    pub alt_rel_m: f64,
}

/// What one step asks of the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NavAction {
    /// Climb to `alt_rel_m` above the current position (or `at`, if given).
    Takeoff {
        /// Target altitude above home, m.
        alt_rel_m: f64,
        /// Horizontal position of the item if it had one (PX4 ignores it for multicopters).
        at: Option<NavPoint>,
    },
    /// Fly to a point, then hold there for `hold_s`.
    Waypoint {
        /// Target.
        to: NavPoint,
        /// Hold time at the point, s.
        hold_s: f64,
        /// Acceptance radius, m (`None` = the vehicle's default NAV_ACC_RAD).
        acceptance_m: Option<f64>,
        /// Heading at the point, degrees from north (`None` = keep / face along the path).
        yaw_deg: Option<f64>,
    },
    /// Fly to a point (or stay, if `None`) and loiter there for `time_s`.
    LoiterTime {
        /// Where; `None` = the current position.
        at: Option<NavPoint>,
        /// Loiter time, s.
        time_s: f64,
    },
    /// Wait in place for `delay_s`.
    Delay {
        /// Seconds.
        delay_s: f64,
    },
    /// Change the cruise speed for the following legs.
    ChangeSpeed {
        /// Ground speed, m/s.
        speed_mps: f64,
    },
    /// Land at a point (or in place, if `None`).
    Land {
        /// Where; `None` = here.
        at: Option<(f64, f64)>,
    },
    /// Return to launch and land there.
    ReturnToLaunch,
    /// Accepted and reported reached without effect (camera, gimbal, unknown DO items).
    NoOp,
}

/// One step, with the mission seq it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavStep {
    /// The item's seq (what MISSION_CURRENT / MISSION_ITEM_REACHED report).
    pub seq: u16,
    /// What to do.
    pub action: NavAction,
}

/// Why a mission cannot be flown.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NavError {
    /// DO_JUMP to a seq that does not exist.
    #[error(
        "mission item {seq}: DO_JUMP target {target} does not exist; the mission has {len} items"
    )]
    BadJumpTarget {
        /// The DO_JUMP's seq.
        seq: u16,
        /// Its target.
        target: f32,
        /// Mission length.
        len: usize,
    },
    /// DO_JUMP repeating forever, or the unrolled mission exceeds [`MAX_STEPS`].
    #[error(
        "mission item {seq}: DO_JUMP repeats {repeat} times, which unrolls past {MAX_STEPS} steps; use a finite repeat count"
    )]
    EndlessJump {
        /// The DO_JUMP's seq.
        seq: u16,
        /// Its repeat count.
        repeat: f32,
    },
    /// A navigation item without a usable position.
    #[error("mission item {seq}: command {command} needs a global position (frame 0, 3, 5 or 6)")]
    NoPosition {
        /// The item.
        seq: u16,
        /// Its command.
        command: u16,
    },
}

fn point(it: &MissionItem, home_alt_amsl_m: f64) -> Option<NavPoint> {
    if !frame::is_global(it.frame) || (it.x == 0 && it.y == 0) {
        return None;
    }
    Some(NavPoint {
        lat_deg: it.lat_deg(),
        lon_deg: it.lon_deg(),
        alt_rel_m: it.alt_rel_m(home_alt_amsl_m),
    })
}

fn finite(v: f32) -> Option<f64> {
    v.is_finite().then_some(f64::from(v))
}

/// The action of one item (DO_JUMP is handled by [`steps`]).
fn action_of(it: &MissionItem, home_alt_amsl_m: f64) -> Result<NavAction, NavError> {
    let need_point = || {
        point(it, home_alt_amsl_m).ok_or(NavError::NoPosition { seq: it.seq, command: it.command })
    };
    Ok(match it.command {
        cmd::NAV_TAKEOFF => {
            let at = point(it, home_alt_amsl_m);
            let alt_rel_m = if frame::is_global(it.frame) {
                it.alt_rel_m(home_alt_amsl_m)
            } else {
                f64::from(it.z)
            };
            NavAction::Takeoff { alt_rel_m, at }
        }
        cmd::NAV_WAYPOINT => NavAction::Waypoint {
            to: need_point()?,
            hold_s: finite(it.param1).unwrap_or(0.0).max(0.0),
            acceptance_m: finite(it.param2).filter(|r| *r > 0.0),
            yaw_deg: finite(it.param4),
        },
        cmd::NAV_LOITER_TIME => NavAction::LoiterTime {
            at: point(it, home_alt_amsl_m),
            time_s: finite(it.param1).unwrap_or(0.0).max(0.0),
        },
        cmd::NAV_DELAY => NavAction::Delay { delay_s: finite(it.param1).unwrap_or(0.0).max(0.0) },
        cmd::DO_CHANGE_SPEED => match finite(it.param2).filter(|v| *v > 0.0) {
            Some(speed_mps) => NavAction::ChangeSpeed { speed_mps },
            None => NavAction::NoOp,
        },
        cmd::NAV_LAND => {
            NavAction::Land { at: point(it, home_alt_amsl_m).map(|p| (p.lat_deg, p.lon_deg)) }
        }
        cmd::NAV_RETURN_TO_LAUNCH => NavAction::ReturnToLaunch,
        _ => NavAction::NoOp,
    })
}

/// Interprets a mission list into the steps to fly, starting at `start_seq` (altitudes in
/// global frames are made relative to home with `home_alt_amsl_m`).
///
/// # Errors
/// A DO_JUMP to nowhere or without end, or a navigation item without a position.
pub fn steps(
    items: &[MissionItem],
    start_seq: u16,
    home_alt_amsl_m: f64,
) -> Result<Vec<NavStep>, NavError> {
    let mut remaining: Vec<Option<u32>> = vec![None; items.len()];
    let mut steps = Vec::new();
    let mut i = usize::from(start_seq);
    while i < items.len() {
        let it = &items[i];
        if it.command == cmd::DO_JUMP {
            i = jump(it, &mut remaining[i], items.len(), i)?;
            steps.push(NavStep { seq: it.seq, action: NavAction::NoOp });
        } else {
            steps.push(NavStep { seq: it.seq, action: action_of(it, home_alt_amsl_m)? });
            i += 1;
        }
        if steps.len() > MAX_STEPS {
            return Err(NavError::EndlessJump { seq: it.seq, repeat: it.param2 });
        }
    }
    Ok(steps)
}

/// Where a DO_JUMP sends the interpretation next; counts its repeats down.
fn jump(
    it: &MissionItem,
    left: &mut Option<u32>,
    len: usize,
    here: usize,
) -> Result<usize, NavError> {
    let target = it.param1;
    if !(target.is_finite() && target >= 0.0 && (target as usize) < len && target.fract() == 0.0) {
        return Err(NavError::BadJumpTarget { seq: it.seq, target, len });
    }
    let repeat = it.param2;
    if !(repeat.is_finite() && repeat >= 0.0) {
        return Err(NavError::EndlessJump { seq: it.seq, repeat });
    }
    let n = left.get_or_insert(repeat as u32);
    if *n == 0 {
        return Ok(here + 1);
    }
    *n -= 1;
    Ok(target as usize)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::item::MissionKind;

    fn it(seq: u16, command: u16, p: [f32; 4], lat: f64, lon: f64, z: f32) -> MissionItem {
        MissionItem {
            seq,
            frame: if lat == 0.0 { frame::MISSION } else { frame::GLOBAL_RELATIVE_ALT },
            command,
            current: seq == 0,
            autocontinue: true,
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            x: (lat * 1e7) as i32,
            y: (lon * 1e7) as i32,
            z,
            kind: MissionKind::Mission,
        }
    }

    const NAN4: [f32; 4] = [f32::NAN; 4];

    #[test]
    fn mavsdk_style_mission_becomes_steps_in_order() {
        let items = [
            it(0, cmd::NAV_TAKEOFF, NAN4, 58.39, 15.57, 20.0),
            it(1, cmd::DO_CHANGE_SPEED, [1.0, 8.0, -1.0, 0.0], 0.0, 0.0, f32::NAN),
            it(2, cmd::NAV_WAYPOINT, [0.5, 3.0, 0.0, 90.0], 58.391, 15.57, 30.0),
            it(3, 2000, [0.0, 0.0, 1.0, 0.0], 0.0, 0.0, f32::NAN),
            it(4, cmd::NAV_LAND, NAN4, 58.391, 15.571, 0.0),
        ];
        let s = steps(&items, 0, 90.0).expect("valid mission");
        assert_eq!(s.len(), 5);
        assert!(
            matches!(s[0].action, NavAction::Takeoff { alt_rel_m, .. } if (alt_rel_m - 20.0).abs() < 1e-6)
        );
        assert_eq!(s[1].action, NavAction::ChangeSpeed { speed_mps: 8.0 });
        assert!(
            matches!(s[2].action, NavAction::Waypoint { hold_s, acceptance_m: Some(r), yaw_deg: Some(y), .. }
            if hold_s == 0.5 && r == 3.0 && y == 90.0)
        );
        assert_eq!(s[3].action, NavAction::NoOp);
        assert!(matches!(s[4].action, NavAction::Land { at: Some(_) }));
    }

    #[test]
    fn do_jump_repeats_then_falls_through() {
        let items = [
            it(0, cmd::NAV_WAYPOINT, [0.0; 4], 58.39, 15.57, 30.0),
            it(1, cmd::NAV_WAYPOINT, [0.0; 4], 58.391, 15.57, 30.0),
            it(2, cmd::DO_JUMP, [0.0, 2.0, 0.0, 0.0], 0.0, 0.0, 0.0),
            it(3, cmd::NAV_RETURN_TO_LAUNCH, NAN4, 0.0, 0.0, 0.0),
        ];
        let seqs: Vec<u16> = steps(&items, 0, 90.0).expect("valid").iter().map(|s| s.seq).collect();
        assert_eq!(seqs, vec![0, 1, 2, 0, 1, 2, 0, 1, 2, 3]);
        let bad = [it(0, cmd::DO_JUMP, [7.0, 1.0, 0.0, 0.0], 0.0, 0.0, 0.0)];
        assert!(matches!(steps(&bad, 0, 90.0), Err(NavError::BadJumpTarget { .. })));
        let forever = [it(0, cmd::DO_JUMP, [0.0, -1.0, 0.0, 0.0], 0.0, 0.0, 0.0)];
        assert!(matches!(steps(&forever, 0, 90.0), Err(NavError::EndlessJump { .. })));
    }

    #[test]
    fn a_waypoint_without_position_is_refused() {
        let items = [it(0, cmd::NAV_WAYPOINT, [0.0; 4], 0.0, 0.0, 30.0)];
        assert_eq!(steps(&items, 0, 90.0), Err(NavError::NoPosition { seq: 0, command: 16 }));
    }
}
