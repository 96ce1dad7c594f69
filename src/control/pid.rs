//! A discretised ideal PID controller with explicit `dt`, anti-windup and derivative on
//! measurement.
//!
//! Law, at step k with error e_k = r_k − y_k (optionally clamped to an error band):
//! * `P = kp·e_k`
//! * `I_k = clamp(I_{k−1} + ki·e_k·dt, ±integral_limit)`, skipped while the output is saturated
//!   in the direction the error would push it further (conditional integration), while
//!   |e_k| > `integral_zone` (integrator separation) or while frozen;
//! * `D = −kd·(ẏ − ṙ)` from a measured rate ([`Pid::update_with_rate`]), or
//!   `D = −kd·(y_k − y_{k−1})/dt` low-pass filtered with time constant `d_filter_s`
//!   ([`Pid::update`]); the setpoint is never differentiated, so steps cause no derivative kick;
//! * `u = clamp(P + I + D, ±output_limit)`.

/// PID gains and limits. Units depend on the loop (documented where each loop is built).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain (per second × kp units).
    pub ki: f64,
    /// Derivative gain (seconds × kp units).
    pub kd: f64,
    /// Largest magnitude of the integral term (output units).
    pub integral_limit: f64,
    /// Largest magnitude of the output.
    pub output_limit: f64,
    /// The error is clamped to `[error_min, error_max]` before use (rate limiting of large
    /// steps: with `D` on a rate, the loop then settles at rate `kp·error_max/kd`).
    pub error_min: f64,
    /// Upper end of the error band.
    pub error_max: f64,
    /// Derivative low-pass time constant for [`Pid::update`], s (0: unfiltered).
    pub d_filter_s: f64,
    /// The integral only runs while |error| ≤ this (integrator separation: large transients
    /// do not charge it, so steps settle without a slow integral tail).
    pub integral_zone: f64,
}

impl PidGains {
    /// Gains with no error band and no derivative filter.
    pub const fn new(kp: f64, ki: f64, kd: f64, integral_limit: f64, output_limit: f64) -> Self {
        Self {
            kp,
            ki,
            kd,
            integral_limit,
            output_limit,
            error_min: f64::NEG_INFINITY,
            error_max: f64::INFINITY,
            d_filter_s: 0.0,
            integral_zone: f64::INFINITY,
        }
    }
}

/// The terms of one PID update (for debug telemetry and tests).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PidOutput {
    /// Proportional term.
    pub p: f64,
    /// Integral term.
    pub i: f64,
    /// Derivative term.
    pub d: f64,
    /// Saturated sum.
    pub output: f64,
}

/// One PID loop with its memory (integral, previous measurement, filtered derivative).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    /// Gains and limits.
    pub gains: PidGains,
    integral: f64,
    prev_measurement: Option<f64>,
    d_filtered: f64,
}

impl Pid {
    /// A loop with zero memory.
    pub fn new(gains: PidGains) -> Self {
        Self { gains, integral: 0.0, prev_measurement: None, d_filtered: 0.0 }
    }

    /// Clears the integral and derivative memory.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.prev_measurement = None;
        self.d_filtered = 0.0;
    }

    /// The current integral term.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Update with the derivative from successive measurements (D on measurement).
    #[inline]
    pub fn update(
        &mut self,
        setpoint: f64,
        measurement: f64,
        dt_s: f64,
        freeze: bool,
    ) -> PidOutput {
        let raw = match self.prev_measurement {
            Some(prev) if dt_s > 0.0 => -self.gains.kd * (measurement - prev) / dt_s,
            _ => 0.0,
        };
        self.prev_measurement = Some(measurement);
        let tau = self.gains.d_filter_s;
        self.d_filtered += (raw - self.d_filtered) * (dt_s / (tau + dt_s)).min(1.0);
        self.finish(setpoint - measurement, self.d_filtered, dt_s, freeze)
    }

    /// Update with a measured rate `measured_rate` and the reference rate `reference_rate`
    /// (D = −kd·(measured − reference)); `error` is setpoint − measurement.
    #[inline]
    pub fn update_with_rate(
        &mut self,
        error: f64,
        measured_rate: f64,
        reference_rate: f64,
        dt_s: f64,
        freeze: bool,
    ) -> PidOutput {
        let d = -self.gains.kd * (measured_rate - reference_rate);
        self.finish(error, d, dt_s, freeze)
    }

    #[inline(always)]
    fn finish(&mut self, error: f64, d: f64, dt_s: f64, freeze: bool) -> PidOutput {
        let g = &self.gains;
        let e = error.clamp(g.error_min, g.error_max);
        let p = g.kp * e;
        let candidate =
            (self.integral + g.ki * e * dt_s).clamp(-g.integral_limit, g.integral_limit);
        let unsat = p + candidate + d;
        let pushes_further =
            (unsat > g.output_limit && e > 0.0) || (unsat < -g.output_limit && e < 0.0);
        if !freeze && !pushes_further && error.abs() <= g.integral_zone {
            self.integral = candidate;
        }
        let output = (p + self.integral + d).clamp(-g.output_limit, g.output_limit);
        PidOutput { p, i: self.integral, d, output }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn given_constant_error_when_stepping_then_integral_grows_by_ki_e_dt() {
        let mut pid = Pid::new(PidGains::new(2.0, 0.5, 0.0, 10.0, 100.0));
        let out = pid.update(1.0, 0.0, 0.1, false);
        assert!((out.p - 2.0).abs() < 1e-12);
        assert!((out.i - 0.05).abs() < 1e-12);
    }

    #[test]
    fn given_saturation_when_error_persists_then_integral_does_not_wind_up() {
        let mut pid = Pid::new(PidGains::new(1.0, 1.0, 0.0, 100.0, 1.5));
        for _ in 0..1000 {
            pid.update(10.0, 0.0, 0.01, false);
        }
        assert!(pid.integral() < 1.0, "integral wound up to {}", pid.integral());
        let out = pid.update(10.0, 0.0, 0.01, false);
        assert_eq!(out.output, 1.5);
    }

    #[test]
    fn given_setpoint_step_then_no_derivative_kick() {
        let mut pid = Pid::new(PidGains::new(1.0, 0.0, 5.0, 1.0, 100.0));
        pid.update(0.0, 0.0, 0.01, false);
        let out = pid.update(10.0, 0.0, 0.01, false);
        assert_eq!(out.d, 0.0);
        let moved = pid.update(10.0, 0.1, 0.01, false);
        assert!((moved.d + 50.0).abs() < 1e-9, "{}", moved.d);
    }

    #[test]
    fn given_error_band_then_p_term_is_clamped_and_freeze_holds_integral() {
        let mut g = PidGains::new(2.0, 1.0, 0.0, 10.0, 100.0);
        g.error_max = 0.5;
        let mut pid = Pid::new(g);
        let out = pid.update_with_rate(3.0, 0.0, 0.0, 0.1, true);
        assert_eq!(out.p, 1.0);
        assert_eq!(out.i, 0.0);
    }
}
