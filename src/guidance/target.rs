//! Targets set from outside the vehicle (offboard setpoints, sticks, orbit), flown by the
//! closed-loop helicopter through [`super::Directive::Track`]. Frames: NED relative to home, SI
//! units. Every part is optional, as in MAVLink's `type_mask`: what is `None` is not controlled
//! by the target (the helicopter keeps what it has, e.g. the altitude it is at).

use nalgebra::Vector3;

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
