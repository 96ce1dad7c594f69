//! Physics settings: physics rate, seed and every disturbance (the `HSIM_*` parameters and the
//! wind, `SIM_WIND_SPD`, `SIM_WIND_DIR`, `SIM_WIND_TURB`).

use super::param_lookup::{deg_or, value_or};

/// Physics rate and disturbance settings of the vehicle (smoothing uses none of the
/// disturbances, only `smoothing_step_s`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicsConfig {
    /// Physics (and control) rate, Hz. The step is rounded to whole microseconds.
    pub physics_rate_hz: u32,
    /// Seed for every random stream.
    pub seed: u64,
    /// Master switch: false disables every disturbance below (the wind too, unless
    /// `wind_on` is set on its own, as smoothing does).
    pub disturbances_on: bool,
    /// Whether the wind (mean and gusts) blows; follows `disturbances_on` when read from
    /// parameters.
    pub wind_on: bool,
    /// Mean wind speed, m/s.
    pub wind_speed_mps: f64,
    /// Direction the mean wind blows FROM, rad (0 = from north).
    pub wind_from_rad: f64,
    /// Gust standard deviation per axis (horizontal; vertical is half), m/s.
    pub gust_std_mps: f64,
    /// Gust correlation time, s.
    pub gust_tau_s: f64,
    /// GPS position error standard deviation (horizontal; vertical 1.5×), m.
    pub gps_pos_std_m: f64,
    /// GPS position error correlation time, s.
    pub gps_tau_s: f64,
    /// GPS velocity white-noise standard deviation, m/s.
    pub gps_vel_std_mps: f64,
    /// Mean number of GPS glitches per hour.
    pub glitch_per_h: f64,
    /// Horizontal offset of a GPS glitch, m.
    pub glitch_offset_m: f64,
    /// Duration of a GPS glitch, s.
    pub glitch_s: f64,
    /// Gyro white-noise standard deviation, rad/s.
    pub gyro_std_radps: f64,
    /// Attitude estimate noise standard deviation per axis, rad.
    pub att_std_rad: f64,
    /// Largest actuator bias per channel, fraction of range (each channel's bias is drawn
    /// uniformly in ±this from the seed).
    pub actuator_bias: f64,
    /// Actuator transport delay, s (rounded to whole physics steps).
    pub actuator_delay_s: f64,
    /// Time step of the smoothing run, s.
    pub smoothing_step_s: f64,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            physics_rate_hz: 400,
            seed: 1,
            disturbances_on: true,
            wind_on: true,
            wind_speed_mps: 3.0,
            wind_from_rad: 270f64.to_radians(),
            gust_std_mps: 1.0,
            gust_tau_s: 3.0,
            gps_pos_std_m: 0.3,
            gps_tau_s: 5.0,
            gps_vel_std_mps: 0.05,
            glitch_per_h: 2.0,
            glitch_offset_m: 5.0,
            glitch_s: 3.0,
            gyro_std_radps: 0.005,
            att_std_rad: 0.2f64.to_radians(),
            actuator_bias: 0.01,
            actuator_delay_s: 0.02,
            smoothing_step_s: 0.04,
        }
    }
}

impl PhysicsConfig {
    /// The defaults with every disturbance off (hover and step tests, smoothing).
    pub fn calm() -> Self {
        Self { disturbances_on: false, wind_on: false, ..Self::default() }
    }

    /// Physics step in whole microseconds (at least 1).
    pub fn physics_step_us(&self) -> u64 {
        (1_000_000 / u64::from(self.physics_rate_hz.max(1))).max(1)
    }

    /// Physics step, s.
    pub fn physics_dt_s(&self) -> f64 {
        self.physics_step_us() as f64 * 1e-6
    }

    /// Reads every `HSIM_*` and `SIM_WIND_*` parameter through `get`, falling back to [`PhysicsConfig::default`].
    pub fn from_lookup(get: &dyn Fn(&str) -> Option<f64>) -> Self {
        let d = Self::default();
        let v = |n: &str, x: f64| value_or(get, n, x);
        Self {
            physics_rate_hz: v("HSIM_RATE_HZ", f64::from(d.physics_rate_hz)).clamp(50.0, 10_000.0)
                as u32,
            seed: v("HSIM_SEED", d.seed as f64).max(0.0) as u64,
            disturbances_on: v("HSIM_DIST_ON", 1.0) != 0.0,
            wind_on: v("HSIM_DIST_ON", 1.0) != 0.0,
            wind_speed_mps: v("SIM_WIND_SPD", d.wind_speed_mps),
            wind_from_rad: deg_or(get, "SIM_WIND_DIR", d.wind_from_rad),
            gust_std_mps: v("SIM_WIND_TURB", d.gust_std_mps),
            gust_tau_s: v("HSIM_GUST_TAU", d.gust_tau_s),
            gps_pos_std_m: v("HSIM_GPS_STD", d.gps_pos_std_m),
            gps_tau_s: v("HSIM_GPS_TAU", d.gps_tau_s),
            gps_vel_std_mps: v("HSIM_GPS_VSTD", d.gps_vel_std_mps),
            glitch_per_h: v("HSIM_GLITCH_PH", d.glitch_per_h),
            glitch_offset_m: v("HSIM_GLITCH_M", d.glitch_offset_m),
            glitch_s: v("HSIM_GLITCH_S", d.glitch_s),
            gyro_std_radps: v("HSIM_GYRO_STD", d.gyro_std_radps),
            att_std_rad: deg_or(get, "HSIM_ATT_STD", d.att_std_rad),
            actuator_bias: v("HSIM_ACT_BIAS", d.actuator_bias),
            actuator_delay_s: v("HSIM_ACT_DELAY", d.actuator_delay_s),
            smoothing_step_s: v("HSIM_SMOOTH_DT", d.smoothing_step_s),
        }
    }
}
