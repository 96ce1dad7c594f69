//! Targets set from outside the vehicle (offboard setpoints, sticks, orbit), flown by the
//! closed-loop helicopter through [`super::Directive::Track`] and [`super::Directive::Attitude`].
//! Frames: NED relative to home, body FRD; SI units. Every part is optional, as in MAVLink's
//! `type_mask`: what is `None` is not controlled by the target (the helicopter keeps what it
//! has, e.g. the altitude it is at).
//!
//! How `Track` is flown (`crate::vehicle::helicopter`), for every helper that sets one:
//! * a position is held (horizontal error × `HCTL_POS_P`, at most `HCTL_REPOS_V`; the altitude
//!   is the target's); a velocity with it is added as feed-forward;
//! * a velocity without a position is flown as given, horizontally and vertically: the
//!   altitude reference is a virtual one that moves at the asked climb rate from where the
//!   vehicle was, so vz is tracked (0 holds the altitude it is at);
//! * an acceleration is a feed-forward on the velocity loops (horizontal) and the height loop
//!   (vertical); alone (no position, no velocity) it is flown from the velocity the vehicle
//!   has, integrated, as PX4 does for an acceleration-only setpoint;
//! * the heading is the target's yaw; else a yaw rate turns a virtual heading at that rate;
//!   else the heading is kept;
//! * the helicopter's limits apply to every part: tilt (`HCTL_TILT_MAX`), climb and descent
//!   (`HCTL_CLIMB_MAX`, `HCTL_DESC_MAX`), yaw rate (`HCTL_YAW_RMAX`), horizontal speed
//!   (`MPC_XY_VEL_MAX`, applied by the offboard decoder).
//!
//! `Attitude` drives the stabilisers directly (no position or velocity loop): roll and pitch
//! from the quaternion (or integrated from body rates), heading from the quaternion (or a yaw
//! rate), collective from the thrust (see [`AttitudeTarget::thrust_frac`]).

use nalgebra::{UnitQuaternion, Vector3};

/// A position / velocity / acceleration / heading target (PX4's trajectory setpoint).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrackTarget {
    /// Position to reach and hold, NED relative to home, m.
    pub pos_ned_m: Option<Vector3<f64>>,
    /// Velocity to fly (with a position: its feed-forward), NED, m/s.
    pub vel_ned_mps: Option<Vector3<f64>>,
    /// Acceleration feed-forward, NED, m/s².
    pub acc_ned_mps2: Option<Vector3<f64>>,
    /// Heading to hold, rad (0 = north, positive east).
    pub yaw_rad: Option<f64>,
    /// Heading rate, rad/s (positive clockwise seen from above).
    pub yaw_rate_radps: Option<f64>,
}

impl TrackTarget {
    /// Hold `pos_ned_m` facing `yaw_rad`.
    pub fn hold(pos_ned_m: Vector3<f64>, yaw_rad: f64) -> Self {
        Self { pos_ned_m: Some(pos_ned_m), yaw_rad: Some(yaw_rad), ..Self::default() }
    }

    /// Fly `vel_ned_mps` facing `yaw_rad` (None: keep the heading).
    pub fn velocity(vel_ned_mps: Vector3<f64>, yaw_rad: Option<f64>) -> Self {
        Self { vel_ned_mps: Some(vel_ned_mps), yaw_rad, ..Self::default() }
    }

    /// Whether every given part is finite.
    pub fn is_finite(&self) -> bool {
        let v = |x: &Option<Vector3<f64>>| x.is_none_or(|v| v.iter().all(|c| c.is_finite()));
        let s = |x: &Option<f64>| x.is_none_or(f64::is_finite);
        v(&self.pos_ned_m)
            && v(&self.vel_ned_mps)
            && v(&self.acc_ned_mps2)
            && s(&self.yaw_rad)
            && s(&self.yaw_rate_radps)
    }
}

/// An attitude target (PX4's SET_ATTITUDE_TARGET): orientation and/or body rates, and thrust.
///
/// * `att_frd_to_ned` given: roll, pitch and heading are held there; body rates given with it
///   are feed-forward.
/// * no orientation: each given body rate turns a virtual attitude at that rate from the
///   attitude the vehicle had when the target began (roll and pitch clamped to
///   `HCTL_TILT_MAX`); an axis without a rate holds its angle. Body rates are used as Euler
///   rates (exact when level; within a few percent up to the tilt limit).
/// * thrust: body-axis thrust as a fraction 0..1 where 0.5 is the hover thrust (PX4's default
///   `MPC_THR_HOVER`): the main rotor is asked for `2·thrust·m·g` along the body z axis (0 →
///   no lift, 1 → twice the weight, capped by the collective range). None: 0.5.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AttitudeTarget {
    /// Orientation to hold: rotates body FRD vectors into NED.
    pub att_frd_to_ned: Option<UnitQuaternion<f64>>,
    /// Body rates (roll, pitch, yaw about FRD x, y, z), rad/s; each axis optional.
    pub rate_frd_radps: [Option<f64>; 3],
    /// Thrust fraction 0..1 (0.5 hovers), None: 0.5.
    pub thrust_frac: Option<f64>,
}

impl AttitudeTarget {
    /// The thrust fraction that hovers (PX4's `MPC_THR_HOVER` default).
    pub const HOVER_THRUST: f64 = 0.5;

    /// Hold `att_frd_to_ned` with `thrust_frac`.
    pub fn attitude(att_frd_to_ned: UnitQuaternion<f64>, thrust_frac: f64) -> Self {
        Self {
            att_frd_to_ned: Some(att_frd_to_ned),
            rate_frd_radps: [None; 3],
            thrust_frac: Some(thrust_frac),
        }
    }

    /// Turn at body rates `rate_frd_radps` with `thrust_frac`.
    pub fn rates(rate_frd_radps: Vector3<f64>, thrust_frac: f64) -> Self {
        let r = rate_frd_radps;
        Self {
            att_frd_to_ned: None,
            rate_frd_radps: [Some(r.x), Some(r.y), Some(r.z)],
            thrust_frac: Some(thrust_frac),
        }
    }

    /// The thrust fraction in force, clamped to 0..1.
    pub fn thrust(&self) -> f64 {
        self.thrust_frac.unwrap_or(Self::HOVER_THRUST).clamp(0.0, 1.0)
    }

    /// Whether every given part is finite.
    pub fn is_finite(&self) -> bool {
        self.att_frd_to_ned.is_none_or(|q| q.coords.iter().all(|c| c.is_finite()))
            && self.rate_frd_radps.iter().all(|r| r.is_none_or(f64::is_finite))
            && self.thrust_frac.is_none_or(f64::is_finite)
    }
}
