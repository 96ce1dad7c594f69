//! The flight controller: two attitude stabilisers and four movement PIDs (paper §3.1–3.2),
//! feeding the mixer.
//!
//! How the stabiliser and velocity outputs combine on the cyclic (the paper leaves it open):
//! **in cascade**. The vx/vy velocity PIDs output a horizontal acceleration, which becomes the
//! stabilisers' roll/pitch *setpoint* (`θ_ref = −atan(a_fwd/g)`, `φ_ref = atan(a_right/g)`,
//! each clamped to ±tilt_max); the stabilisers then drive the cyclic. With no velocity demand
//! the setpoint is 0 and the stabilisers hold the model level, as in the paper. A parallel sum
//! (cyclic = stabiliser + velocity PID) was rejected: the stabiliser's integral would fight the
//! steady tilt needed against drag.

use super::ControlError;
use super::gains::Gains;
use super::mixer;
use super::pid::{Pid, PidOutput};
use crate::dynamics::{Actuators, Airframe, GRAVITY_MPS2, RigidBodyState, RotorCoefficients};
use nalgebra::{Vector2, Vector3};

/// What the movement controllers should achieve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// Altitude reference, m above home (= −NED down).
    pub alt_ref_m: f64,
    /// Climb-rate reference (feed-forward for the height D term), m/s, positive up.
    pub climb_ref_mps: f64,
    /// Horizontal velocity target (north, east), m/s.
    pub vel_ref_ne_mps: Vector2<f64>,
    /// Heading target, rad (0 = north, positive east).
    pub yaw_ref_rad: f64,
}

/// What the stabilisers and the collective should achieve when flying an attitude directly
/// (no position or velocity loop): the attitude path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeSetpoint {
    /// Roll reference, rad (clamped to ±tilt_max).
    pub roll_rad: f64,
    /// Pitch reference, rad (clamped to ±tilt_max).
    pub pitch_rad: f64,
    /// Heading reference, rad (0 = north, positive east).
    pub yaw_rad: f64,
    /// Reference rates (feed-forward for the stabilisers' and yaw loop's D terms), rad/s,
    /// used as Euler rates (roll, pitch, heading).
    pub rate_ref_radps: Vector3<f64>,
    /// Body-axis thrust fraction 0..1: the rotor is asked for `2·thrust·m·g` (0.5 hovers).
    pub thrust_frac: f64,
}

/// The terms of every loop in the last update (debug telemetry, tests).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlTerms {
    /// Height loop (output: vertical acceleration, m/s²).
    pub height: PidOutput,
    /// North velocity loop (output: m/s²).
    pub vel_north: PidOutput,
    /// East velocity loop (output: m/s²).
    pub vel_east: PidOutput,
    /// Roll stabiliser (output: rad/s²).
    pub roll: PidOutput,
    /// Pitch stabiliser (output: rad/s²).
    pub pitch: PidOutput,
    /// Yaw loop (output: rad/s²).
    pub yaw: PidOutput,
    /// Roll error (setpoint from the velocity loop − measured), rad.
    pub roll_error_rad: f64,
    /// Pitch error (setpoint from the velocity loop − measured), rad.
    pub pitch_error_rad: f64,
}

/// The six PIDs and the mixer for one airframe.
#[derive(Debug, Clone)]
pub struct CascadeController {
    airframe: Airframe,
    coeffs: RotorCoefficients,
    tan_tilt_max: f64,
    gains: Gains,
    height: Pid,
    vel_north: Pid,
    vel_east: Pid,
    roll: Pid,
    pitch: Pid,
    yaw: Pid,
    terms: ControlTerms,
}

/// Refuses a non-finite state or setpoint.
fn validate(sp: &Setpoint, sensed: &RigidBodyState) -> Result<(), ControlError> {
    if !sensed.is_finite() {
        return Err(ControlError::NonFiniteState);
    }
    let v =
        [sp.alt_ref_m, sp.climb_ref_mps, sp.vel_ref_ne_mps.x, sp.vel_ref_ne_mps.y, sp.yaw_ref_rad];
    if !v.iter().all(|x| x.is_finite()) {
        return Err(ControlError::NonFiniteSetpoint);
    }
    Ok(())
}

/// tan φ and tan θ of the sensed attitude, from the quaternion (ZYX Euler angles).
#[inline]
fn tilt_tangents(s: &RigidBodyState) -> (f64, f64) {
    let q = &s.att_frd_to_ned;
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let tan_roll = 2.0 * (w * x + y * z) / (1.0 - 2.0 * (x * x + y * y));
    let sin_pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0);
    let tan_pitch = sin_pitch / (1.0 - sin_pitch * sin_pitch).sqrt().max(1e-12);
    (tan_roll, tan_pitch)
}

/// atan(a) − atan(b) in one call: atan((a − b)/(1 + ab)), valid while both angles are within
/// ±90° of each other's sum (tilts here are below ±60°).
#[inline]
fn angle_difference(tan_a: f64, tan_b: f64) -> f64 {
    ((tan_a - tan_b) / (1.0 + tan_a * tan_b)).atan()
}

/// Angle `a` wrapped to (−π, π], rad.
#[inline]
pub fn wrap_angle_rad(a: f64) -> f64 {
    let w = (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if w <= -std::f64::consts::PI { w + std::f64::consts::TAU } else { w }
}

impl CascadeController {
    /// Controllers with zero memory for `airframe` and `gains`.
    pub fn new(airframe: Airframe, gains: Gains) -> Self {
        Self {
            coeffs: airframe.coefficients(),
            tan_tilt_max: gains.tilt_max_rad.tan(),
            airframe,
            gains,
            height: Pid::new(gains.height),
            vel_north: Pid::new(gains.velocity),
            vel_east: Pid::new(gains.velocity),
            roll: Pid::new(gains.attitude),
            pitch: Pid::new(gains.attitude),
            yaw: Pid::new(gains.yaw),
            terms: ControlTerms::default(),
        }
    }

    /// Clears every integral and derivative memory.
    pub fn reset(&mut self) {
        for p in [
            &mut self.height,
            &mut self.vel_north,
            &mut self.vel_east,
            &mut self.roll,
            &mut self.pitch,
            &mut self.yaw,
        ] {
            p.reset();
        }
    }

    /// The gains in use.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The loop terms of the last update.
    pub fn terms(&self) -> &ControlTerms {
        &self.terms
    }

    /// One control step of `dt_s` from the sensed state. Integrators are frozen while
    /// `on_ground`. Fails (without changing memory) on a non-finite state or setpoint.
    pub fn update(
        &mut self,
        sp: &Setpoint,
        sensed: &RigidBodyState,
        speed_frac: f64,
        on_ground: bool,
        dt_s: f64,
    ) -> Result<Actuators, ControlError> {
        validate(sp, sensed)?;
        let vel = sensed.vel_ned_mps;
        let freeze = on_ground;
        let alt = -sensed.pos_ned_m.z;
        let err = sp.alt_ref_m - alt;
        let h = self.height.update_with_rate(err, -vel.z, sp.climb_ref_mps, dt_s, freeze);
        let accel_ne = self.velocity_accel(sp, &vel, dt_s, freeze);
        let tilt_ref = self.tilt_for(accel_ne, sensed.heading_cos_sin());
        let alpha =
            self.attitude_accel(tilt_ref, sp.yaw_ref_rad, &Vector3::zeros(), sensed, dt_s, freeze);
        // cos φ·cos θ is the (3,3) element of the rotation matrix: 1 − 2(x² + y²).
        let q = &sensed.att_frd_to_ned;
        let tilt_cos = 1.0 - 2.0 * (q.i * q.i + q.j * q.j);
        self.terms.height = h;
        Ok(self.mix(sensed, h.output, tilt_cos, &alpha, speed_frac, None))
    }

    /// One control step of the attitude path: the stabilisers and the yaw loop towards `sp`'s
    /// angles, the collective from its thrust (not tilt-compensated: the thrust is along the
    /// body axis, as PX4's attitude setpoint). Integrators are frozen while `on_ground`.
    ///
    /// # Errors
    /// A non-finite state or setpoint (memory unchanged).
    pub fn update_attitude(
        &mut self,
        sp: &AttitudeSetpoint,
        sensed: &RigidBodyState,
        speed_frac: f64,
        on_ground: bool,
        dt_s: f64,
    ) -> Result<Actuators, ControlError> {
        if !sensed.is_finite() {
            return Err(ControlError::NonFiniteState);
        }
        let r = &sp.rate_ref_radps;
        let v = [sp.roll_rad, sp.pitch_rad, sp.yaw_rad, r.x, r.y, r.z, sp.thrust_frac];
        if !v.iter().all(|x| x.is_finite()) {
            return Err(ControlError::NonFiniteSetpoint);
        }
        let lim = self.gains.tilt_max_rad;
        let tilt_ref = (sp.roll_rad.clamp(-lim, lim).tan(), sp.pitch_rad.clamp(-lim, lim).tan());
        let alpha = self.attitude_accel(tilt_ref, sp.yaw_rad, r, sensed, dt_s, on_ground);
        // Thrust 2·t·m·g along the body axis: the mixer's vertical acceleration at tilt 1.
        let accel_up = (2.0 * sp.thrust_frac.clamp(0.0, 1.0) - 1.0) * GRAVITY_MPS2;
        self.terms.height = PidOutput::default();
        // The collective for that thrust in still air: a climb or descent then changes the
        // inflow as on a real rotor, so a fixed thrust settles at a climb rate.
        Ok(self.mix(sensed, accel_up, 1.0, &alpha, speed_frac, Some(0.0)))
    }

    /// Collective for vertical acceleration `accel_up` at `tilt_cos` (the inflow from body-z
    /// air speed `body_w_mps`, None: the measured one), cyclic and tail for body angular
    /// acceleration `alpha`.
    fn mix(
        &self,
        sensed: &RigidBodyState,
        accel_up: f64,
        tilt_cos: f64,
        alpha: &Vector3<f64>,
        speed_frac: f64,
        body_w_mps: Option<f64>,
    ) -> Actuators {
        let af = &self.airframe;
        let rc = &self.coeffs;
        let body_w = body_w_mps.unwrap_or_else(|| {
            sensed.att_frd_to_ned.inverse_transform_vector(&sensed.vel_ned_mps).z
        });
        let (collective, thrust_n) =
            mixer::collective(af, rc, accel_up, tilt_cos, speed_frac, body_w);
        let rate = &sensed.rate_frd_radps;
        let (cr, cp, ct) = mixer::moments(af, rc, alpha, rate, speed_frac, thrust_n);
        Actuators { collective, cyclic_roll: cr, cyclic_pitch: cp, tail: ct, rotor_on: true }
            .clamped()
    }

    /// The stabilisers (roll, pitch towards the tilt with tangents `tilt_ref`) and the yaw loop
    /// (towards `yaw_ref_rad`), with reference rates `rate_ref`: body angular acceleration,
    /// rad/s².
    fn attitude_accel(
        &mut self,
        (tan_roll_ref, tan_pitch_ref): (f64, f64),
        yaw_ref_rad: f64,
        rate_ref: &Vector3<f64>,
        sensed: &RigidBodyState,
        dt_s: f64,
        freeze: bool,
    ) -> Vector3<f64> {
        let rate = sensed.rate_frd_radps;
        let (tan_roll, tan_pitch) = tilt_tangents(sensed);
        let roll_err = angle_difference(tan_roll_ref, tan_roll);
        let pitch_err = angle_difference(tan_pitch_ref, tan_pitch);
        let r = self.roll.update_with_rate(roll_err, rate.x, rate_ref.x, dt_s, freeze);
        let p = self.pitch.update_with_rate(pitch_err, rate.y, rate_ref.y, dt_s, freeze);
        let y_err = wrap_angle_rad(yaw_ref_rad - sensed.yaw_rad());
        let y = self.yaw.update_with_rate(y_err, rate.z, rate_ref.z, dt_s, freeze);
        self.terms.roll = r;
        self.terms.pitch = p;
        self.terms.yaw = y;
        self.terms.roll_error_rad = roll_err;
        self.terms.pitch_error_rad = pitch_err;
        Vector3::new(r.output, p.output, y.output)
    }

    /// Velocity PIDs plus a drag feed-forward at the reference velocity, NED m/s².
    fn velocity_accel(
        &mut self,
        sp: &Setpoint,
        vel: &Vector3<f64>,
        dt_s: f64,
        freeze: bool,
    ) -> Vector2<f64> {
        let n = self.vel_north.update(sp.vel_ref_ne_mps.x, vel.x, dt_s, freeze);
        let e = self.vel_east.update(sp.vel_ref_ne_mps.y, vel.y, dt_s, freeze);
        self.terms.vel_north = n;
        self.terms.vel_east = e;
        let af = &self.airframe;
        let v = sp.vel_ref_ne_mps;
        let quad = 0.5 * af.air_density_kgpm3 * af.drag_area_m2[0] * v.norm() / af.mass_kg;
        Vector2::new(n.output, e.output) + v * (af.linear_drag_per_s + quad)
    }

    /// Tangents of the roll and pitch setpoints that produce horizontal acceleration `accel_ne` at the
    /// heading with cosine and sine `(c, s)`.
    fn tilt_for(&self, accel_ne: Vector2<f64>, (c, s): (f64, f64)) -> (f64, f64) {
        let fwd = c * accel_ne.x + s * accel_ne.y;
        let right = -s * accel_ne.x + c * accel_ne.y;
        // tan θ = −a_fwd/g; cos θ = 1/√(1 + tan²θ) (on the clamped angle's tangent).
        let tan_lim = self.tan_tilt_max;
        let tan_pitch = (-fwd / GRAVITY_MPS2).clamp(-tan_lim, tan_lim);
        let cos_pitch = 1.0 / (1.0 + tan_pitch * tan_pitch).sqrt();
        let tan_roll = (right * cos_pitch / GRAVITY_MPS2).clamp(-tan_lim, tan_lim);
        (tan_roll, tan_pitch)
    }
}
