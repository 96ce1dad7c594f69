//! Controller gains and guidance settings (the `HCTL_*` parameters, `params/control.toml`).
//!
//! The loops act on accelerations, not on raw actuator fractions: every PID outputs an
//! acceleration (m/s² or rad/s²) that the mixer turns into blade angles through the airframe's
//! control effectiveness. One set of gains therefore flies both airframes. Design (pole
//! placement, see docs/dynamics.md §4): attitude ω = 8 rad/s, ζ = 0.8; yaw ω = 3, ζ = 0.9;
//! height ω = 2, ζ = 0.9; velocity bandwidth ≈ 1.2 rad/s.

use super::pid::PidGains;
use crate::dynamics::param_lookup::{deg_or, value_or};

/// Path-following and mode settings used by guidance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceGains {
    /// Position error → horizontal velocity gain for hold/climb/land, 1/s.
    pub pos_p_per_s: f64,
    /// Horizontal speed limit when holding or repositioning, m/s.
    pub reposition_speed_mps: f64,
    /// Cross-track error → velocity towards the path, 1/s.
    pub cross_track_p_per_s: f64,
    /// Look-ahead time for heading and altitude along the path, s.
    pub look_ahead_s: f64,
    /// Acceptance radius used when a path point gives none (≤ 0), m.
    pub acceptance_m: f64,
    /// Braking deceleration used to approach the next point's speed, m/s².
    pub brake_mps2: f64,
    /// Lateral acceleration assumed at a corner (turn speed limit), m/s².
    pub corner_mps2: f64,
    /// Allowed overshoot at a corner (turn speed limit), m.
    pub corner_m: f64,
    /// Schedule error (time behind plan × speed) → extra speed gain, 1/s.
    pub schedule_p_per_s: f64,
    /// Largest schedule correction as a fraction of the planned speed.
    pub schedule_frac: f64,
    /// Smallest along-track speed while a path point lies ahead, m/s.
    pub creep_mps: f64,
    /// Landing descent rate, m/s.
    pub land_mps: f64,
    /// Landing descent rate in the last `land_slow_m` above ground, m/s.
    pub land_slow_mps: f64,
    /// Height above ground below which the slow landing rate applies, m.
    pub land_slow_m: f64,
}

impl GuidanceGains {
    fn build(get: &dyn Fn(&str) -> Option<f64>) -> Self {
        let v = |n: &str, x: f64| value_or(get, n, x);
        Self {
            pos_p_per_s: v("HCTL_POS_P", 0.5),
            reposition_speed_mps: v("HCTL_REPOS_V", 5.0),
            cross_track_p_per_s: v("HCTL_XTRK_P", 0.8),
            look_ahead_s: v("HCTL_LOOKAHEAD", 1.0),
            acceptance_m: v("HCTL_ACC_RAD", 2.0),
            brake_mps2: v("HCTL_BRAKE_A", 1.5),
            corner_mps2: v("HCTL_CORNER_A", 2.0),
            corner_m: v("HCTL_CORNER_M", 2.0),
            schedule_p_per_s: v("HCTL_SCHED_P", 0.2),
            schedule_frac: v("HCTL_SCHED_MAX", 0.2),
            creep_mps: v("HCTL_CREEP_V", 1.0),
            land_mps: v("HCTL_LAND_V", 1.5),
            land_slow_mps: v("HCTL_LAND_V_SLOW", 0.5),
            land_slow_m: v("HCTL_LAND_SLOW_H", 5.0),
        }
    }
}

/// All controller gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Roll and pitch stabilisers: angle error (rad) → angular acceleration (rad/s²).
    pub attitude: PidGains,
    /// Yaw: heading error (rad) → yaw acceleration (rad/s²); error band from `yaw_rate_max`.
    pub yaw: PidGains,
    /// Height: altitude error (m) → vertical acceleration (m/s²); band from climb limits.
    pub height: PidGains,
    /// Horizontal velocity (each NED axis): error (m/s) → acceleration (m/s²).
    pub velocity: PidGains,
    /// Largest roll/pitch the velocity loop may ask for, rad.
    pub tilt_max_rad: f64,
    /// Largest yaw rate, rad/s.
    pub yaw_rate_max_radps: f64,
    /// Largest climb rate, m/s.
    pub climb_max_mps: f64,
    /// Largest descent rate, m/s.
    pub descent_max_mps: f64,
    /// Guidance settings.
    pub guidance: GuidanceGains,
}

impl Default for Gains {
    fn default() -> Self {
        Self::build(&|_| None)
    }
}

impl Gains {
    /// Reads every `HCTL_*` parameter through `get`, falling back to the defaults.
    pub fn from_lookup(get: &dyn Fn(&str) -> Option<f64>) -> Self {
        Self::build(get)
    }

    fn build(get: &dyn Fn(&str) -> Option<f64>) -> Self {
        let v = |n: &str, x: f64| value_or(get, n, x);
        let pid = |prefix: &str, k: [f64; 6]| {
            let mut g = PidGains::new(
                v(&format!("HCTL_{prefix}_P"), k[0]),
                v(&format!("HCTL_{prefix}_I"), k[1]),
                v(&format!("HCTL_{prefix}_D"), k[2]),
                v(&format!("HCTL_{prefix}_IMAX"), k[3]),
                v(&format!("HCTL_{prefix}_OMAX"), k[4]),
            );
            g.integral_zone = v(&format!("HCTL_{prefix}_IZONE"), k[5]);
            g
        };
        let yaw_rate_max_radps = deg_or(get, "HCTL_YAW_RMAX", 60f64.to_radians());
        let climb_max_mps = v("HCTL_CLIMB_MAX", 3.0);
        let descent_max_mps = v("HCTL_DESC_MAX", 2.0);
        let mut yaw = pid("YAW", [9.0, 1.5, 5.4, 2.0, 8.0, 0.1]);
        let band = yaw_rate_max_radps * yaw.kd / yaw.kp;
        (yaw.error_min, yaw.error_max) = (-band, band);
        let mut height = pid("Z", [4.0, 0.8, 3.6, 2.0, 6.0, 0.5]);
        height.error_max = climb_max_mps * height.kd / height.kp;
        height.error_min = -descent_max_mps * height.kd / height.kp;
        let mut velocity = pid("V", [1.2, 0.25, 0.0, 1.5, 4.0, 0.5]);
        velocity.d_filter_s = v("HCTL_V_DFILT", 0.1);
        Self {
            attitude: pid("ATT", [64.0, 16.0, 12.8, 5.0, 30.0, 0.1]),
            yaw,
            height,
            velocity,
            tilt_max_rad: deg_or(get, "HCTL_TILT_MAX", 22f64.to_radians()),
            yaw_rate_max_radps,
            climb_max_mps,
            descent_max_mps,
            guidance: GuidanceGains::build(get),
        }
    }
}
