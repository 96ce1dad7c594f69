//! Rigid-body state and actuator commands of the helicopter.

use nalgebra::{UnitQuaternion, Vector3};

/// The kinematic state of the airframe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBodyState {
    /// Position of the landing-gear contact point, NED relative to home, m.
    pub pos_ned_m: Vector3<f64>,
    /// Velocity, NED, m/s.
    pub vel_ned_mps: Vector3<f64>,
    /// Attitude: rotates body FRD vectors into NED.
    pub att_frd_to_ned: UnitQuaternion<f64>,
    /// Body rates (p, q, r) about FRD axes, rad/s.
    pub rate_frd_radps: Vector3<f64>,
}

impl RigidBodyState {
    /// At rest at `pos_ned_m`, level, nose towards `yaw_rad` (0 = north, positive east).
    pub fn at_rest(pos_ned_m: Vector3<f64>, yaw_rad: f64) -> Self {
        Self {
            pos_ned_m,
            vel_ned_mps: Vector3::zeros(),
            att_frd_to_ned: UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_rad),
            rate_frd_radps: Vector3::zeros(),
        }
    }

    /// (roll, pitch, yaw) in rad, aerospace ZYX convention (yaw 0 = north, positive east),
    /// straight from the quaternion (same values as `UnitQuaternion::euler_angles`).
    #[inline]
    pub fn euler_rad(&self) -> (f64, f64, f64) {
        let q = &self.att_frd_to_ned;
        let (w, x, y, z) = (q.w, q.i, q.j, q.k);
        let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
        let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
        let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
        (roll, pitch, yaw)
    }

    /// (cos ψ, sin ψ) of the heading, from the body x axis projected on the horizontal plane
    /// (no trigonometric calls; (1, 0) when the nose points straight up or down).
    #[inline]
    pub fn heading_cos_sin(&self) -> (f64, f64) {
        let q = &self.att_frd_to_ned;
        let (w, x, y, z) = (q.w, q.i, q.j, q.k);
        let c = 1.0 - 2.0 * (y * y + z * z);
        let s = 2.0 * (x * y + w * z);
        let n = (c * c + s * s).sqrt();
        if n > 1e-9 { (c / n, s / n) } else { (1.0, 0.0) }
    }

    /// Yaw (heading) alone, rad: one atan2 instead of the three of [`Self::euler_rad`].
    #[inline]
    pub fn yaw_rad(&self) -> f64 {
        let q = &self.att_frd_to_ned;
        (2.0 * (q.w * q.k + q.i * q.j)).atan2(1.0 - 2.0 * (q.j * q.j + q.k * q.k))
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.pos_ned_m.iter().all(|v| v.is_finite())
            && self.vel_ned_mps.iter().all(|v| v.is_finite())
            && self.att_frd_to_ned.coords.iter().all(|v| v.is_finite())
            && self.rate_frd_radps.iter().all(|v| v.is_finite())
    }
}

/// Normalised actuator commands, as a servo/ESC mixer sees them.
///
/// The airframe maps them to blade angles: collective `0..1` spans
/// [`Airframe::collective_min_rad`](super::Airframe)..`collective_max_rad`; cyclic and tail
/// `-1..1` span ±`cyclic_max_rad` and ±`tail_max_rad`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Actuators {
    /// Collective fraction 0..1 (main-rotor blade attack angle η).
    pub collective: f64,
    /// Roll cyclic −1..1 (σx; positive rolls right, i.e. a positive moment about body x).
    pub cyclic_roll: f64,
    /// Pitch cyclic −1..1 (σy; positive pitches the nose up, a positive moment about body y).
    pub cyclic_pitch: f64,
    /// Tail-rotor pitch −1..1 (τ; positive yaws the nose right, a positive moment about z).
    pub tail: f64,
    /// Whether the engine drives the rotor (false: the rotor spools down to a stop).
    pub rotor_on: bool,
}

impl Actuators {
    /// Everything clamped to its range (NaN becomes the neutral value).
    pub fn clamped(self) -> Self {
        fn c(v: f64, lo: f64, hi: f64, neutral: f64) -> f64 {
            if v.is_nan() { neutral } else { v.clamp(lo, hi) }
        }
        Self {
            collective: c(self.collective, 0.0, 1.0, 0.0),
            cyclic_roll: c(self.cyclic_roll, -1.0, 1.0, 0.0),
            cyclic_pitch: c(self.cyclic_pitch, -1.0, 1.0, 0.0),
            tail: c(self.tail, -1.0, 1.0, 0.0),
            rotor_on: self.rotor_on,
        }
    }
}
