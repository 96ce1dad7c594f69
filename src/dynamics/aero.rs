//! The paper's lift formula L = ½·ρ·v²·S·C_L(η) with a piecewise-linear lift coefficient.
//!
//! C_L(η) rises with slope `k_a` up to the stall angle η_c and falls with slope `k_d` after it
//! (paper §3, "partially linear function with an ascending and a descending part"). It is odd in
//! η (a negative attack angle gives negative lift) and never changes sign past stall: beyond
//! the zero crossing of the falling branch it stays at zero.

/// A piecewise-linear lift curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiftCurve {
    /// Slope of the rising part, 1/rad (`k_a`).
    pub slope_per_rad: f64,
    /// Stall angle η_c, rad (> 0).
    pub stall_rad: f64,
    /// Slope of the falling part after stall, 1/rad (`k_d`, ≥ 0).
    pub drop_per_rad: f64,
}

impl LiftCurve {
    /// C_L at attack angle `eta_rad` (dimensionless).
    #[inline]
    pub fn coefficient(&self, eta_rad: f64) -> f64 {
        let a = eta_rad.abs();
        let cl = if a <= self.stall_rad {
            self.slope_per_rad * a
        } else {
            (self.slope_per_rad * self.stall_rad - self.drop_per_rad * (a - self.stall_rad))
                .max(0.0)
        };
        cl.copysign(eta_rad)
    }

    /// The maximal C_L (at the stall angle).
    pub fn max_coefficient(&self) -> f64 {
        self.slope_per_rad * self.stall_rad
    }

    /// The attack angle on the rising branch that gives `cl` (clamped to ±stall), rad.
    #[inline]
    pub fn angle_for(&self, cl: f64) -> f64 {
        (cl / self.slope_per_rad).clamp(-self.stall_rad, self.stall_rad)
    }
}

/// ½·ρ·v²·S: the lift per unit C_L of a surface of area `area_m2` moving at `speed_mps`, N.
#[inline]
pub fn dynamic_force_n(air_density_kgpm3: f64, speed_mps: f64, area_m2: f64) -> f64 {
    0.5 * air_density_kgpm3 * speed_mps * speed_mps * area_m2
}

#[cfg(test)]
mod tests {
    use super::*;

    const CURVE: LiftCurve = LiftCurve { slope_per_rad: 5.7, stall_rad: 0.25, drop_per_rad: 2.0 };

    #[test]
    fn rises_then_falls_after_stall_and_is_odd() {
        assert!((CURVE.coefficient(0.1) - 0.57).abs() < 1e-12);
        let peak = CURVE.coefficient(0.25);
        assert!(CURVE.coefficient(0.3) < peak);
        assert!((CURVE.coefficient(0.3) - (peak - 2.0 * 0.05)).abs() < 1e-12);
        assert_eq!(CURVE.coefficient(-0.1), -CURVE.coefficient(0.1));
        assert_eq!(CURVE.coefficient(3.0), 0.0);
    }

    #[test]
    fn inverse_matches_rising_branch() {
        let eta = CURVE.angle_for(CURVE.coefficient(0.12));
        assert!((eta - 0.12).abs() < 1e-12);
        assert_eq!(CURVE.angle_for(10.0), 0.25);
    }
}
