//! Offboard setpoints decoded from MAVLink: SET_POSITION_TARGET_LOCAL_NED (84),
//! SET_POSITION_TARGET_GLOBAL_INT (86) and SET_ATTITUDE_TARGET (82), read as PX4's mavlink
//! receiver reads them. Pure: a message in, a [`SetpointRequest`] (still relative to its frame:
//! the vehicle resolves offsets, body axes and geodetic points with its own state) or a
//! [`SetpointRefusal`] out.
//!
//! `type_mask` (POSITION_TARGET_TYPEMASK), as PX4:
//! * the position is used only when all three of the x, y, z ignore bits are clear (one set
//!   ignores the whole position); the same for velocity (vx, vy, vz) and acceleration (ax, ay,
//!   az);
//! * the force bit (512) makes afx/afy/afz a force: PX4 does not fly force setpoints, so the
//!   acceleration is then ignored;
//! * yaw (bit 1024 clear) and yaw rate (bit 2048 clear) are independent;
//! * bits above 2048 (ArduPilot's takeoff/land/loiter hints) are ignored;
//! * a setpoint with no position, velocity or acceleration left is refused (PX4 publishes no
//!   control mode for it); so is a used field that is NaN or infinite.
//!
//! Frames: LOCAL_NED (1): NED from home; LOCAL_OFFSET_NED (7): position an offset from where the
//! vehicle is, velocity and acceleration NED; BODY_NED (8): position as LOCAL_NED, velocity and
//! acceleration in the heading's axes (forward, right, down); BODY_OFFSET_NED (9): position an
//! offset in the heading's axes, velocity and acceleration too. For GLOBAL_INT: GLOBAL_INT (5,
//! and 0) altitude above mean sea level, GLOBAL_RELATIVE_ALT_INT (6, and 3) above home,
//! GLOBAL_TERRAIN_ALT_INT (11, and 10) above home (hexpilot's ground is flat at home level);
//! velocity and acceleration NED.
//!
//! SET_ATTITUDE_TARGET (ATTITUDE_TARGET_TYPEMASK): bit 128 clear: the quaternion is flown (body
//! rates with it are feed-forward); bit 128 set: each body rate whose bit (1, 2, 4) is clear is
//! flown; bit 64 clear: the thrust 0..1 (0.5 hovers), set: hover thrust. THRUST_BODY_SET (32)
//! is refused (a helicopter has no sideways thrust). A message with nothing to fly is refused.

use crate::mav::units::e7_to_deg;
use mavlink::dialects::common::{
    AttitudeTargetTypemask as Att, MavFrame, MavMessage, PositionTargetTypemask as Pt,
    SET_ATTITUDE_TARGET_DATA, SET_POSITION_TARGET_GLOBAL_INT_DATA,
    SET_POSITION_TARGET_LOCAL_NED_DATA,
};
use nalgebra::Vector3;

/// Axes a vector is given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axes {
    /// North, east, down.
    Ned,
    /// Forward and right along the vehicle's heading, down (PX4's BODY_NED for velocities).
    Heading,
}

/// Where a position setpoint is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PositionRef {
    /// NED from home, m.
    Ned(Vector3<f64>),
    /// An offset from where the vehicle is, in `Axes`, m.
    Offset(Vector3<f64>, Axes),
    /// A geodetic point: latitude and longitude, degrees, and an altitude.
    Global {
        /// Latitude, degrees.
        lat_deg: f64,
        /// Longitude, degrees.
        lon_deg: f64,
        /// Altitude, m.
        alt_m: f64,
        /// Whether `alt_m` is above home (else above mean sea level).
        above_home: bool,
    },
}

/// A position/velocity/acceleration/heading setpoint, each part optional.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionSetpoint {
    /// The position, if used.
    pub position: Option<PositionRef>,
    /// The velocity, m/s, and its axes, if used.
    pub velocity: Option<(Vector3<f64>, Axes)>,
    /// The acceleration, m/s², and its axes, if used.
    pub acceleration: Option<(Vector3<f64>, Axes)>,
    /// Heading, rad (0 north, positive east), if used.
    pub yaw_rad: Option<f64>,
    /// Heading rate, rad/s, if used.
    pub yaw_rate_radps: Option<f64>,
}

/// An attitude setpoint: a quaternion (w, x, y, z; body FRD to NED) and/or body rates, thrust.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeRequest {
    /// The quaternion (w, x, y, z), normalised, if used.
    pub quat_wxyz: Option<[f64; 4]>,
    /// Body rates (roll, pitch, yaw), rad/s, each if used.
    pub rate_frd_radps: [Option<f64>; 3],
    /// Thrust 0..1, if used.
    pub thrust_frac: Option<f64>,
}

/// A decoded offboard setpoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SetpointRequest {
    /// From SET_POSITION_TARGET_LOCAL_NED or _GLOBAL_INT.
    Position(PositionSetpoint),
    /// From SET_ATTITUDE_TARGET.
    Attitude(AttitudeRequest),
}

/// Why a setpoint was refused (PX4 ignores these too). The text is one line for a STATUSTEXT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SetpointRefusal {
    /// A frame the message does not take.
    #[error(
        "Offboard setpoint refused: frame {frame} not supported by {message}; use LOCAL_NED, LOCAL_OFFSET_NED, BODY_NED, BODY_OFFSET_NED or GLOBAL(_RELATIVE_ALT/_TERRAIN_ALT)_INT"
    )]
    Frame {
        /// The message name.
        message: &'static str,
        /// The MAV_FRAME number.
        frame: u8,
    },
    /// Every part ignored.
    #[error(
        "Offboard setpoint refused: type_mask {type_mask:#06x} leaves no position, velocity or acceleration to fly; clear the x/y/z, vx/vy/vz or ax/ay/az bits"
    )]
    NothingToFly {
        /// The type_mask sent.
        type_mask: u16,
    },
    /// Only a force was given.
    #[error(
        "Offboard setpoint refused: force setpoints (type_mask bit 512) are not supported, as in PX4; send an acceleration or a velocity"
    )]
    Force,
    /// A used field is NaN or infinite.
    #[error("Offboard setpoint refused: a used field of {message} is NaN or infinite")]
    NonFinite {
        /// The message name.
        message: &'static str,
    },
    /// Latitude/longitude out of range.
    #[error("Offboard setpoint refused: latitude/longitude {lat_e7}/{lon_e7} degE7 out of range")]
    LatLon {
        /// Latitude sent, degE7.
        lat_e7: i32,
        /// Longitude sent, degE7.
        lon_e7: i32,
    },
    /// The quaternion has (almost) zero length.
    #[error("Offboard attitude refused: the quaternion has zero length; send a unit quaternion")]
    ZeroQuaternion,
    /// A 3D thrust vector.
    #[error(
        "Offboard attitude refused: thrust_body (type_mask bit 32) is not supported by a helicopter; send thrust"
    )]
    ThrustBody,
    /// Nothing set in SET_ATTITUDE_TARGET.
    #[error(
        "Offboard attitude refused: type_mask {type_mask:#04x} ignores attitude, rates and thrust"
    )]
    NoAttitude {
        /// The type_mask sent.
        type_mask: u8,
    },
}

impl SetpointRefusal {
    /// A small number per kind of reason (refusals are said once per kind, not per message).
    pub fn kind(&self) -> u8 {
        match self {
            SetpointRefusal::Frame { .. } => 0,
            SetpointRefusal::NothingToFly { .. } => 1,
            SetpointRefusal::Force => 2,
            SetpointRefusal::NonFinite { .. } => 3,
            SetpointRefusal::LatLon { .. } => 4,
            SetpointRefusal::ZeroQuaternion => 5,
            SetpointRefusal::ThrustBody => 6,
            SetpointRefusal::NoAttitude { .. } => 7,
        }
    }
}

/// A decoded setpoint message: who it is for and what it asks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Addressed {
    /// target_system (0: broadcast).
    pub target_system: u8,
    /// target_component (0: broadcast).
    pub target_component: u8,
    /// The setpoint or why it is refused.
    pub setpoint: Result<SetpointRequest, SetpointRefusal>,
}

/// The setpoint in `msg`, or None when `msg` is not a setpoint message.
pub fn decode(msg: &MavMessage) -> Option<Addressed> {
    let (ts, tc, setpoint) = match msg {
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(d) => {
            (d.target_system, d.target_component, local_ned(d))
        }
        MavMessage::SET_POSITION_TARGET_GLOBAL_INT(d) => {
            (d.target_system, d.target_component, global_int(d))
        }
        MavMessage::SET_ATTITUDE_TARGET(d) => (d.target_system, d.target_component, attitude(d)),
        _ => return None,
    };
    Some(Addressed { target_system: ts, target_component: tc, setpoint })
}

/// The three bits of one part all clear.
fn used(mask: Pt, bits: Pt) -> bool {
    !mask.intersects(bits)
}

fn vec3(x: f32, y: f32, z: f32) -> Vector3<f64> {
    Vector3::new(f64::from(x), f64::from(y), f64::from(z))
}

fn finite(v: &Vector3<f64>) -> bool {
    v.iter().all(|c| c.is_finite())
}

/// The parts of a position target shared by both messages (velocity, acceleration, yaw), with
/// the velocity/acceleration axes of the frame.
fn common_parts(
    mask: Pt,
    vel: Vector3<f64>,
    acc: Vector3<f64>,
    yaw: f32,
    yaw_rate: f32,
    axes: Axes,
    message: &'static str,
) -> Result<PositionSetpoint, SetpointRefusal> {
    let use_vel = used(
        mask,
        Pt::POSITION_TARGET_TYPEMASK_VX_IGNORE
            | Pt::POSITION_TARGET_TYPEMASK_VY_IGNORE
            | Pt::POSITION_TARGET_TYPEMASK_VZ_IGNORE,
    );
    let acc_bits = Pt::POSITION_TARGET_TYPEMASK_AX_IGNORE
        | Pt::POSITION_TARGET_TYPEMASK_AY_IGNORE
        | Pt::POSITION_TARGET_TYPEMASK_AZ_IGNORE;
    let force = mask.contains(Pt::POSITION_TARGET_TYPEMASK_FORCE_SET);
    let use_acc = used(mask, acc_bits) && !force;
    let use_yaw = !mask.contains(Pt::POSITION_TARGET_TYPEMASK_YAW_IGNORE);
    let use_rate = !mask.contains(Pt::POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE);
    let bad = (use_vel && !finite(&vel))
        || (use_acc && !finite(&acc))
        || (use_yaw && !yaw.is_finite())
        || (use_rate && !yaw_rate.is_finite());
    if bad {
        return Err(SetpointRefusal::NonFinite { message });
    }
    Ok(PositionSetpoint {
        position: None,
        velocity: use_vel.then_some((vel, axes)),
        acceleration: use_acc.then_some((acc, axes)),
        yaw_rad: use_yaw.then_some(f64::from(yaw)),
        yaw_rate_radps: use_rate.then_some(f64::from(yaw_rate)),
    })
}

/// Refuses a setpoint with nothing to fly (a force alone says so).
fn check_something(sp: PositionSetpoint, mask: Pt) -> Result<SetpointRequest, SetpointRefusal> {
    if sp.position.is_some() || sp.velocity.is_some() || sp.acceleration.is_some() {
        return Ok(SetpointRequest::Position(sp));
    }
    let acc_bits = Pt::POSITION_TARGET_TYPEMASK_AX_IGNORE
        | Pt::POSITION_TARGET_TYPEMASK_AY_IGNORE
        | Pt::POSITION_TARGET_TYPEMASK_AZ_IGNORE;
    if mask.contains(Pt::POSITION_TARGET_TYPEMASK_FORCE_SET) && used(mask, acc_bits) {
        return Err(SetpointRefusal::Force);
    }
    Err(SetpointRefusal::NothingToFly { type_mask: mask.bits() })
}

const POS_BITS: Pt = Pt::POSITION_TARGET_TYPEMASK_X_IGNORE
    .union(Pt::POSITION_TARGET_TYPEMASK_Y_IGNORE)
    .union(Pt::POSITION_TARGET_TYPEMASK_Z_IGNORE);

#[expect(deprecated, reason = "MAVSDK and PX4 still use BODY_NED and BODY_OFFSET_NED")]
fn local_ned(d: &SET_POSITION_TARGET_LOCAL_NED_DATA) -> Result<SetpointRequest, SetpointRefusal> {
    const NAME: &str = "SET_POSITION_TARGET_LOCAL_NED";
    let (pos_frame, axes) = match d.coordinate_frame {
        MavFrame::MAV_FRAME_LOCAL_NED => (None, Axes::Ned),
        MavFrame::MAV_FRAME_LOCAL_OFFSET_NED => (Some(Axes::Ned), Axes::Ned),
        MavFrame::MAV_FRAME_BODY_NED => (None, Axes::Heading),
        MavFrame::MAV_FRAME_BODY_OFFSET_NED => (Some(Axes::Heading), Axes::Heading),
        f => return Err(SetpointRefusal::Frame { message: NAME, frame: f as u8 }),
    };
    let mask = d.type_mask;
    let vel = vec3(d.vx, d.vy, d.vz);
    let acc = vec3(d.afx, d.afy, d.afz);
    let mut sp = common_parts(mask, vel, acc, d.yaw, d.yaw_rate, axes, NAME)?;
    if used(mask, POS_BITS) {
        let p = vec3(d.x, d.y, d.z);
        if !finite(&p) {
            return Err(SetpointRefusal::NonFinite { message: NAME });
        }
        sp.position = Some(match pos_frame {
            None => PositionRef::Ned(p),
            Some(a) => PositionRef::Offset(p, a),
        });
    }
    check_something(sp, mask)
}

#[expect(deprecated, reason = "clients still send the *_INT frame numbers")]
fn global_int(d: &SET_POSITION_TARGET_GLOBAL_INT_DATA) -> Result<SetpointRequest, SetpointRefusal> {
    const NAME: &str = "SET_POSITION_TARGET_GLOBAL_INT";
    let above_home = match d.coordinate_frame {
        MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT => false,
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
        | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT
        | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT => true,
        f => return Err(SetpointRefusal::Frame { message: NAME, frame: f as u8 }),
    };
    let mask = d.type_mask;
    let vel = vec3(d.vx, d.vy, d.vz);
    let acc = vec3(d.afx, d.afy, d.afz);
    let mut sp = common_parts(mask, vel, acc, d.yaw, d.yaw_rate, Axes::Ned, NAME)?;
    if used(mask, POS_BITS) {
        if !crate::mav::units::latlon_e7_in_range(d.lat_int, d.lon_int) {
            return Err(SetpointRefusal::LatLon { lat_e7: d.lat_int, lon_e7: d.lon_int });
        }
        if !d.alt.is_finite() {
            return Err(SetpointRefusal::NonFinite { message: NAME });
        }
        sp.position = Some(PositionRef::Global {
            lat_deg: e7_to_deg(d.lat_int),
            lon_deg: e7_to_deg(d.lon_int),
            alt_m: f64::from(d.alt),
            above_home,
        });
    }
    check_something(sp, mask)
}

fn attitude(d: &SET_ATTITUDE_TARGET_DATA) -> Result<SetpointRequest, SetpointRefusal> {
    const NAME: &str = "SET_ATTITUDE_TARGET";
    let mask = d.type_mask;
    if mask.contains(Att::ATTITUDE_TARGET_TYPEMASK_THRUST_BODY_SET) {
        return Err(SetpointRefusal::ThrustBody);
    }
    let quat_wxyz = if mask.contains(Att::ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE) {
        None
    } else {
        let q = d.q.map(f64::from);
        if !q.iter().all(|c| c.is_finite()) {
            return Err(SetpointRefusal::NonFinite { message: NAME });
        }
        let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
        if n < 1e-3 {
            return Err(SetpointRefusal::ZeroQuaternion);
        }
        Some(q.map(|c| c / n))
    };
    let rate_bits = [
        Att::ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE,
        Att::ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE,
        Att::ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE,
    ];
    let rates = [d.body_roll_rate, d.body_pitch_rate, d.body_yaw_rate];
    let mut rate_frd_radps = [None; 3];
    for i in 0..3 {
        if !mask.contains(rate_bits[i]) {
            if !rates[i].is_finite() {
                return Err(SetpointRefusal::NonFinite { message: NAME });
            }
            rate_frd_radps[i] = Some(f64::from(rates[i]));
        }
    }
    let thrust_frac = if mask.contains(Att::ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE) {
        None
    } else if d.thrust.is_finite() {
        Some(f64::from(d.thrust).clamp(0.0, 1.0))
    } else {
        return Err(SetpointRefusal::NonFinite { message: NAME });
    };
    if quat_wxyz.is_none() && rate_frd_radps.iter().all(Option::is_none) && thrust_frac.is_none() {
        return Err(SetpointRefusal::NoAttitude { type_mask: mask.bits() });
    }
    Ok(SetpointRequest::Attitude(AttitudeRequest { quat_wxyz, rate_frd_radps, thrust_frac }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn local(frame: MavFrame, mask: u16) -> SET_POSITION_TARGET_LOCAL_NED_DATA {
        SET_POSITION_TARGET_LOCAL_NED_DATA {
            time_boot_ms: 0,
            x: 1.0,
            y: 2.0,
            z: -3.0,
            vx: 4.0,
            vy: 5.0,
            vz: -0.5,
            afx: 0.1,
            afy: 0.2,
            afz: 0.3,
            yaw: 0.5,
            yaw_rate: 0.1,
            type_mask: Pt::from_bits_truncate(mask),
            target_system: 1,
            target_component: 1,
            coordinate_frame: frame,
        }
    }

    fn pos_sp(d: &SET_POSITION_TARGET_LOCAL_NED_DATA) -> PositionSetpoint {
        match local_ned(d) {
            Ok(SetpointRequest::Position(p)) => p,
            other => panic!("expected a position setpoint, got {other:?}"),
        }
    }

    #[test]
    fn one_position_bit_ignores_the_whole_position_as_px4() {
        // Only z ignored (and accelerations, yaw rate): no position, the velocity is flown.
        let sp = pos_sp(&local(MavFrame::MAV_FRAME_LOCAL_NED, 0x09C4));
        assert_eq!(sp.position, None);
        assert!(sp.velocity.is_some());
        let sp = pos_sp(&local(MavFrame::MAV_FRAME_LOCAL_NED, 0b0000_1111_1111_1000));
        assert_eq!(sp.position, Some(PositionRef::Ned(Vector3::new(1.0, 2.0, -3.0))));
        assert_eq!(sp.velocity, None);
        assert_eq!(sp.yaw_rad, None);
    }

    #[test]
    #[expect(deprecated, reason = "MAVSDK sends BODY_NED")]
    fn mavsdk_forms_decode() {
        // MAVSDK set_position_ned: position + yaw.
        let sp = pos_sp(&local(MavFrame::MAV_FRAME_LOCAL_NED, 0x09F8));
        assert!(sp.position.is_some() && sp.velocity.is_none() && sp.yaw_rad.is_some());
        assert_eq!(sp.yaw_rate_radps, None);
        // MAVSDK set_velocity_body: velocity in the heading's axes + yaw rate.
        let sp = pos_sp(&local(MavFrame::MAV_FRAME_BODY_NED, 0x05C7));
        assert_eq!(sp.velocity, Some((Vector3::new(4.0, 5.0, -0.5), Axes::Heading)));
        assert_eq!(sp.yaw_rate_radps.map(|r| (r * 10.0).round()), Some(1.0));
        assert_eq!(sp.position, None);
        let sp = pos_sp(&local(MavFrame::MAV_FRAME_BODY_OFFSET_NED, 0x0DF8));
        assert!(matches!(sp.position, Some(PositionRef::Offset(_, Axes::Heading))));
    }

    #[test]
    #[expect(deprecated, reason = "GLOBAL_INT is still sent")]
    fn force_nothing_nan_and_frames_are_refused() {
        let force = local(MavFrame::MAV_FRAME_LOCAL_NED, 0b0000_1110_0011_1111);
        assert_eq!(local_ned(&force), Err(SetpointRefusal::Force));
        let none = local(MavFrame::MAV_FRAME_LOCAL_NED, 0x0FFF);
        assert!(matches!(local_ned(&none), Err(SetpointRefusal::NothingToFly { .. })));
        let mut nan = local(MavFrame::MAV_FRAME_LOCAL_NED, 0x0DF8);
        nan.x = f32::NAN;
        assert!(matches!(local_ned(&nan), Err(SetpointRefusal::NonFinite { .. })));
        // A NaN in an ignored field is fine (MAVSDK sends NaN there).
        nan.x = 1.0;
        nan.vx = f32::NAN;
        assert!(local_ned(&nan).is_ok());
        let global = local(MavFrame::MAV_FRAME_GLOBAL_INT, 0x0DF8);
        assert!(matches!(local_ned(&global), Err(SetpointRefusal::Frame { frame: 5, .. })));
    }

    #[test]
    fn attitude_masks_follow_px4() {
        let d = SET_ATTITUDE_TARGET_DATA {
            time_boot_ms: 0,
            q: [2.0, 0.0, 0.0, 0.0],
            body_roll_rate: 0.1,
            body_pitch_rate: 0.2,
            body_yaw_rate: 0.3,
            thrust: 0.6,
            target_system: 1,
            target_component: 1,
            type_mask: Att::from_bits_truncate(0x07),
            thrust_body: [0.0; 3],
        };
        let Ok(SetpointRequest::Attitude(a)) = attitude(&d) else { panic!("attitude") };
        assert_eq!(a.quat_wxyz, Some([1.0, 0.0, 0.0, 0.0]));
        assert_eq!(a.rate_frd_radps, [None; 3]);
        assert!((a.thrust_frac.unwrap_or(0.0) - 0.6).abs() < 1e-6);
        let rates = SET_ATTITUDE_TARGET_DATA { type_mask: Att::from_bits_truncate(0x80), ..d };
        let Ok(SetpointRequest::Attitude(a)) = attitude(&rates) else { panic!("rates") };
        assert_eq!(a.quat_wxyz, None);
        assert!(a.rate_frd_radps.iter().all(Option::is_some));
        let none = SET_ATTITUDE_TARGET_DATA { type_mask: Att::from_bits_truncate(0xC7), ..d };
        assert!(matches!(attitude(&none), Err(SetpointRefusal::NoAttitude { .. })));
        let zero = SET_ATTITUDE_TARGET_DATA { q: [0.0; 4], ..d };
        assert_eq!(attitude(&zero), Err(SetpointRefusal::ZeroQuaternion));
    }
}
