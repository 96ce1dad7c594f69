//! Everything the vehicle needs from the parameters. The world re-derives it whenever a
//! parameter changes ([`crate::vehicle::Vehicle::apply_params`]): the flight settings apply at
//! once, the airframe, physics and gains (`apply = "disarmed"` in `params/*.toml`) when the
//! vehicle is disarmed on the ground.

use super::battery::BatteryConfig;
use super::failsafe::FailsafeConfig;
use super::manual::ManualConfig;
use super::traffic::TrafficConfig;
use crate::control::Gains;
use crate::dynamics::{Airframe, PhysicsConfig};
use crate::params::ParamStore;
use crate::planner::config::PlannerConfig;

/// Vehicle settings in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleConfig {
    /// Airframe constants.
    pub airframe: Airframe,
    /// Controller gains.
    pub gains: Gains,
    /// Physics rate, disturbances and seed.
    pub physics: PhysicsConfig,
    /// Honeycomb planner settings.
    pub planner: PlannerConfig,
    /// Takeoff altitude above home when none is given (MIS_TAKEOFF_ALT), m.
    pub takeoff_alt_m: f64,
    /// Return altitude above home (RTL_RETURN_ALT), m.
    pub rtl_alt_m: f64,
    /// Mission cruise speed (MPC_XY_CRUISE), m/s.
    pub cruise_mps: f64,
    /// Largest horizontal speed a DO_CHANGE_SPEED may ask for (MPC_XY_VEL_MAX), m/s; above it
    /// the request is clipped.
    pub max_xy_mps: f64,
    /// Default acceptance radius (NAV_ACC_RAD), m.
    pub acceptance_m: f64,
    /// Time on the ground after touchdown before disarming (COM_DISARM_LAND), s.
    pub disarm_after_land_s: f64,
    /// Time armed on the ground without taking off before disarming (COM_DISARM_PRFLT), s;
    /// <= 0 never.
    pub disarm_preflight_s: f64,
    /// The battery pack and its warning levels.
    pub battery: BatteryConfig,
    /// Whether pre-arm checks run (COM_ARM_CHK).
    pub prearm_checks: bool,
    /// Failsafe actions and timeouts.
    pub failsafe: FailsafeConfig,
    /// ADS-B traffic avoidance (NAV_TRAFF_*).
    pub traffic: TrafficConfig,
    /// Stick input, stick scaling and orbit limits.
    pub manual: ManualConfig,
}

impl VehicleConfig {
    /// Reads every setting from `p` (defaults where a name is missing).
    pub fn from_params(p: &ParamStore) -> Self {
        let get = |n: &str| p.get_f64(n);
        let or = |n: &str, d: f64| p.get_f64(n).unwrap_or(d);
        Self {
            airframe: Airframe::from_lookup(&get),
            gains: Gains::from_lookup(&get),
            physics: PhysicsConfig::from_lookup(&get),
            planner: PlannerConfig::from_lookup(&get),
            takeoff_alt_m: or("MIS_TAKEOFF_ALT", 10.0),
            rtl_alt_m: or("RTL_RETURN_ALT", 30.0),
            cruise_mps: or("MPC_XY_CRUISE", 10.0),
            max_xy_mps: or("MPC_XY_VEL_MAX", 15.0),
            acceptance_m: or("NAV_ACC_RAD", 5.0),
            disarm_after_land_s: or("COM_DISARM_LAND", 2.0),
            disarm_preflight_s: or("COM_DISARM_PRFLT", 10.0),
            battery: BatteryConfig::from_lookup(&get),
            prearm_checks: or("COM_ARM_CHK", 1.0) != 0.0,
            failsafe: FailsafeConfig::from_lookup(&get),
            traffic: TrafficConfig::from_lookup(&get),
            manual: ManualConfig::from_lookup(&get),
        }
    }

    /// Whether `other` differs from `self` in what only applies disarmed on the ground (the
    /// airframe, physics and controller gains the helicopter is built with; the smoothing
    /// step is for `hexpilot smooth` only and does not count).
    pub fn helicopter_differs(&self, other: &Self) -> bool {
        let mut physics = other.physics;
        physics.smoothing_step_s = self.physics.smoothing_step_s;
        // The wind applies at once (`Vehicle::apply_params`), never waiting for the ground.
        physics.wind_speed_mps = self.physics.wind_speed_mps;
        physics.wind_from_rad = self.physics.wind_from_rad;
        physics.gust_std_mps = self.physics.gust_std_mps;
        self.airframe != other.airframe || self.gains != other.gains || self.physics != physics
    }

    /// The lowest flight level's altitude above home, m (legs are planned from there).
    pub fn min_level_alt_m(&self) -> f64 {
        self.level_alt_range_m().0
    }

    /// The altitudes above home of the lowest and highest flight levels, m.
    pub fn level_alt_range_m(&self) -> (f64, f64) {
        let (lmin, lmax) = self.planner.level_range();
        (f64::from(lmin) * self.planner.level_m, f64::from(lmax) * self.planner.level_m)
    }
}
