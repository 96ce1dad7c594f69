//! Simulation-mode disturbances, all drawn from one seed: mean wind and gusts, GPS noise and
//! glitches, IMU noise, actuator bias and delay.
//!
//! Each channel has its own random stream (derived from the seed with [`sub_seed`]), so turning
//! one disturbance off does not change the others. Coefficients are precomputed for the fixed
//! physics step and the delay line is allocated once: stepping allocates nothing.
//!
//! [`sub_seed`]: super::rng::sub_seed

use super::integrator::rotation_exp;
use super::physics_config::PhysicsConfig;
use super::rng::{GaussMarkov, NoiseStream};
use super::state::{Actuators, RigidBodyState};
use nalgebra::Vector3;

/// Random stream numbers (documented so the seed → sample mapping is reproducible).
const STREAM_GUST: u64 = 1;
const STREAM_GPS: u64 = 2;
const STREAM_GLITCH: u64 = 3;
const STREAM_IMU: u64 = 4;
const STREAM_BIAS: u64 = 5;

/// The disturbance generators of one simulated vehicle.
#[derive(Debug, Clone)]
pub struct Disturbances {
    on: bool,
    dt_s: f64,
    mean_wind_ned_mps: Vector3<f64>,
    gust: [GaussMarkov; 3],
    gps: [GaussMarkov; 3],
    gps_vel_std_mps: f64,
    glitch_prob_per_step: f64,
    glitch_offset_m: f64,
    glitch_steps: u32,
    glitch_left: u32,
    glitch_ne_m: (f64, f64),
    gyro_std_radps: f64,
    att_std_rad: f64,
    bias: [f64; 4],
    delay_line: Vec<Actuators>,
    delay_head: usize,
    delay_primed: bool,
    gust_rng: NoiseStream,
    gps_rng: NoiseStream,
    glitch_rng: NoiseStream,
    imu_rng: NoiseStream,
}

impl Disturbances {
    /// Generators for `cfg` with random seed `seed`, stepped every `dt_s` seconds.
    pub fn new(cfg: &PhysicsConfig, seed: u64, dt_s: f64) -> Self {
        let on = cfg.disturbances_on;
        let (s, c) = cfg.wind_from_rad.sin_cos();
        let g = cfg.gust_std_mps;
        let p = cfg.gps_pos_std_m;
        let mut bias_rng = NoiseStream::new(seed, STREAM_BIAS);
        let mut bias = [0.0; 4];
        for b in &mut bias {
            *b = cfg.actuator_bias * (2.0 * bias_rng.uniform() - 1.0);
        }
        let delay_steps =
            if on { (cfg.actuator_delay_s / dt_s).round().max(0.0) as usize } else { 0 };
        Self {
            on,
            dt_s,
            mean_wind_ned_mps: Vector3::new(-c, -s, 0.0) * cfg.wind_speed_mps,
            gust: [
                GaussMarkov::new(g, cfg.gust_tau_s, dt_s),
                GaussMarkov::new(g, cfg.gust_tau_s, dt_s),
                GaussMarkov::new(0.5 * g, cfg.gust_tau_s, dt_s),
            ],
            gps: [
                GaussMarkov::new(p, cfg.gps_tau_s, dt_s),
                GaussMarkov::new(p, cfg.gps_tau_s, dt_s),
                GaussMarkov::new(1.5 * p, cfg.gps_tau_s, dt_s),
            ],
            gps_vel_std_mps: cfg.gps_vel_std_mps,
            glitch_prob_per_step: (cfg.glitch_per_h / 3600.0 * dt_s).clamp(0.0, 1.0),
            glitch_offset_m: cfg.glitch_offset_m,
            glitch_steps: (cfg.glitch_s / dt_s).round().max(1.0) as u32,
            glitch_left: 0,
            glitch_ne_m: (0.0, 0.0),
            gyro_std_radps: cfg.gyro_std_radps,
            att_std_rad: cfg.att_std_rad,
            bias,
            delay_line: vec![Actuators::default(); delay_steps + 1],
            delay_head: 0,
            delay_primed: false,
            gust_rng: NoiseStream::new(seed, STREAM_GUST),
            gps_rng: NoiseStream::new(seed, STREAM_GPS),
            glitch_rng: NoiseStream::new(seed, STREAM_GLITCH),
            imu_rng: NoiseStream::new(seed, STREAM_IMU),
        }
    }

    /// Whether any disturbance is active.
    pub fn enabled(&self) -> bool {
        self.on
    }

    /// The physics step these generators were built for, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Advances the gusts one step and returns the wind, NED, m/s (zero when disabled).
    #[inline]
    pub fn wind_ned_mps(&mut self) -> Vector3<f64> {
        if !self.on {
            return Vector3::zeros();
        }
        let r = &mut self.gust_rng;
        let gust =
            Vector3::new(self.gust[0].advance(r), self.gust[1].advance(r), self.gust[2].advance(r));
        self.mean_wind_ned_mps + gust
    }

    /// The sensed state for true state `truth` (GPS position/velocity, attitude, gyro), one step.
    #[inline]
    pub fn sense(&mut self, truth: &RigidBodyState) -> RigidBodyState {
        if !self.on {
            return *truth;
        }
        let r = &mut self.gps_rng;
        let pos_err =
            Vector3::new(self.gps[0].advance(r), self.gps[1].advance(r), self.gps[2].advance(r));
        let vel_err = Vector3::new(r.normal(), r.normal(), r.normal()) * self.gps_vel_std_mps;
        let glitch = self.glitch();
        let i = &mut self.imu_rng;
        let att_err = Vector3::new(i.normal(), i.normal(), i.normal()) * self.att_std_rad;
        let gyro_err = Vector3::new(i.normal(), i.normal(), i.normal()) * self.gyro_std_radps;
        RigidBodyState {
            pos_ned_m: truth.pos_ned_m + pos_err + glitch,
            vel_ned_mps: truth.vel_ned_mps + vel_err,
            att_frd_to_ned: truth.att_frd_to_ned * rotation_exp(&att_err),
            rate_frd_radps: truth.rate_frd_radps + gyro_err,
        }
    }

    /// The current GPS glitch offset (starting or ending glitches as they occur).
    fn glitch(&mut self) -> Vector3<f64> {
        let r = &mut self.glitch_rng;
        if self.glitch_left == 0 && r.uniform() < self.glitch_prob_per_step {
            let bearing = r.uniform() * std::f64::consts::TAU;
            self.glitch_ne_m =
                (bearing.cos() * self.glitch_offset_m, bearing.sin() * self.glitch_offset_m);
            self.glitch_left = self.glitch_steps;
        }
        if self.glitch_left == 0 {
            return Vector3::zeros();
        }
        self.glitch_left -= 1;
        Vector3::new(self.glitch_ne_m.0, self.glitch_ne_m.1, 0.0)
    }

    /// Whether a GPS glitch is active.
    pub fn glitch_active(&self) -> bool {
        self.glitch_left > 0
    }

    /// Applies bias and transport delay to commanded actuators; returns what reaches the rotor.
    #[inline]
    pub fn actuate(&mut self, cmd: &Actuators) -> Actuators {
        if !self.on {
            return *cmd;
        }
        let b = &self.bias;
        let biased = Actuators {
            collective: cmd.collective + b[0],
            cyclic_roll: cmd.cyclic_roll + b[1],
            cyclic_pitch: cmd.cyclic_pitch + b[2],
            tail: cmd.tail + b[3],
            rotor_on: cmd.rotor_on,
        };
        if !self.delay_primed {
            self.delay_line.fill(biased);
            self.delay_primed = true;
        }
        let n = self.delay_line.len();
        self.delay_line[self.delay_head] = biased;
        self.delay_head = (self.delay_head + 1) % n;
        self.delay_line[self.delay_head]
    }

    /// The per-channel actuator biases (collective, roll, pitch, tail), fraction of range.
    pub fn actuator_bias(&self) -> [f64; 4] {
        self.bias
    }
}
