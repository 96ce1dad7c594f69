//! Building a time-parameterised [`RefPath`] from corner points, as a planner would: points
//! every `spacing_m` along each leg, a trapezoidal speed profile between corner speeds, and
//! time stamps from constant-acceleration segments. Used by tests, benchmarks and any caller
//! without a planner.

use super::GuidanceError;
use super::path::{RefPath, RefPoint};
use nalgebra::Vector3;

/// Speed-profile settings for [`trapezoid_path`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileSpec {
    /// Cruise speed on legs with horizontal extent, m/s.
    pub cruise_mps: f64,
    /// Speed on purely vertical legs, m/s.
    pub vertical_mps: f64,
    /// Acceleration and deceleration, m/s².
    pub accel_mps2: f64,
    /// Largest distance between consecutive points, m.
    pub spacing_m: f64,
    /// Acceptance radius of every point, m.
    pub acceptance_m: f64,
}

/// A path through `corners` (NED, m) whose speed at corner i is `corner_speeds[i]` (m/s).
pub fn trapezoid_path(
    corners: &[Vector3<f64>],
    corner_speeds: &[f64],
    spec: &ProfileSpec,
) -> Result<RefPath, GuidanceError> {
    let first = corners.first().ok_or(GuidanceError::EmptyPath)?;
    let speed_at = |i: usize| corner_speeds.get(i).copied().unwrap_or(0.0);
    let mut pts = vec![RefPoint {
        pos_ned_m: *first,
        speed_mps: speed_at(0),
        t_s: 0.0,
        acceptance_m: spec.acceptance_m,
    }];
    for (i, w) in corners.windows(2).enumerate() {
        let d = w[1] - w[0];
        let len = d.norm();
        if len < 1e-9 {
            continue;
        }
        let vertical = d.xy().norm() < 0.5;
        let top = if vertical { spec.vertical_mps } else { spec.cruise_mps };
        let (v0, v1) = (speed_at(i).min(top), speed_at(i + 1).min(top));
        let n = (len / spec.spacing_m.max(1e-3)).ceil().max(1.0) as usize;
        for k in 1..=n {
            let s = len * k as f64 / n as f64;
            let accel = (v0 * v0 + 2.0 * spec.accel_mps2 * s).sqrt();
            let decel = (v1 * v1 + 2.0 * spec.accel_mps2 * (len - s)).sqrt();
            let v = top.min(accel).min(decel);
            let prev = pts.last().copied().ok_or(GuidanceError::EmptyPath)?;
            let ds = len / n as f64;
            let mean = 0.5 * (prev.speed_mps + v);
            let dt = if mean > 1e-6 { ds / mean } else { ds / top.max(0.1) };
            pts.push(RefPoint {
                pos_ned_m: w[0] + d * (s / len),
                speed_mps: if k == n { v1 } else { v },
                t_s: prev.t_s + dt,
                acceptance_m: spec.acceptance_m,
            });
        }
    }
    RefPath::new(pts)
}
