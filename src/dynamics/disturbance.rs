//! Simulation-mode disturbances, all drawn from one seed: mean wind and gusts, GPS noise and
//! glitches, IMU noise, actuator bias and delay; and injected GPS faults ([`GpsFault`]) in the
//! sensing step.
//!
//! The wind can change while flying ([`Disturbances::set_wind`]): the mean wind is replaced at
//! once and the gusts' spread changes, their current value relaxing to it.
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

/// An injected GPS receiver fault. With any of them the position estimate is lost: the
/// estimator rejects the receiver (no fix, a frozen position, or one that jumped), so the
/// sensed horizontal position stays where it was last known and the horizontal velocity is
/// unknown (sensed as zero: the controllers fly level and the vehicle drifts with the wind);
/// the height still comes from the barometer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GpsFault {
    /// The receiver has no fix (FAILURE_TYPE_OFF).
    Off,
    /// The receiver repeats its last position (FAILURE_TYPE_STUCK).
    Stuck,
    /// The receiver reports a position [`GPS_WRONG_OFFSET_NED_M`] away (FAILURE_TYPE_WRONG).
    Wrong,
}

/// How far a wrong GPS receiver's position is from the truth, NED, m.
pub const GPS_WRONG_OFFSET_NED_M: [f64; 3] = [100.0, 50.0, 0.0];

/// What the GPS receiver reports (GPS_RAW_INT), as opposed to the estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsReading {
    /// Whether the receiver has a 3D fix.
    pub fix: bool,
    /// The position it reports, NED m from home (the last one when it has no fix).
    pub pos_ned_m: Vector3<f64>,
    /// The velocity it reports, NED m/s.
    pub vel_ned_mps: Vector3<f64>,
}

/// The disturbance generators of one simulated vehicle.
#[derive(Debug, Clone)]
pub struct Disturbances {
    on: bool,
    wind_on: bool,
    dt_s: f64,
    mean_wind_ned_mps: Vector3<f64>,
    last_wind_ned_mps: Vector3<f64>,
    gust_std_mps: f64,
    gps_fault: Option<GpsFault>,
    /// The last sensed state before a GPS fault (the estimate holds its position).
    held: Option<RigidBodyState>,
    gps_reading: GpsReading,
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
            wind_on: cfg.wind_on,
            dt_s,
            mean_wind_ned_mps: Vector3::new(-c, -s, 0.0) * cfg.wind_speed_mps,
            last_wind_ned_mps: Vector3::zeros(),
            gust_std_mps: g,
            gps_fault: None,
            held: None,
            gps_reading: GpsReading {
                fix: true,
                pos_ned_m: Vector3::zeros(),
                vel_ned_mps: Vector3::zeros(),
            },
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
        if !self.wind_on {
            return Vector3::zeros();
        }
        let r = &mut self.gust_rng;
        let gust =
            Vector3::new(self.gust[0].advance(r), self.gust[1].advance(r), self.gust[2].advance(r));
        self.last_wind_ned_mps = self.mean_wind_ned_mps + gust;
        self.last_wind_ned_mps
    }

    /// The wind of the last step (mean and gust), NED, m/s.
    pub fn last_wind_ned_mps(&self) -> Vector3<f64> {
        self.last_wind_ned_mps
    }

    /// The gust standard deviation (horizontal; vertical is half), m/s (0 without wind).
    pub fn gust_std_mps(&self) -> f64 {
        if self.wind_on { self.gust_std_mps } else { 0.0 }
    }

    /// Changes the wind now: mean `speed_mps` from `from_rad` (0 = from north), gusts of
    /// standard deviation `gust_std_mps` (vertical half). No effect when the wind is off.
    pub fn set_wind(&mut self, speed_mps: f64, from_rad: f64, gust_std_mps: f64) {
        let (s, c) = from_rad.sin_cos();
        self.mean_wind_ned_mps = Vector3::new(-c, -s, 0.0) * speed_mps;
        self.gust_std_mps = gust_std_mps;
        self.gust[0].set_std(gust_std_mps);
        self.gust[1].set_std(gust_std_mps);
        self.gust[2].set_std(0.5 * gust_std_mps);
    }

    /// Injects (`Some`) or clears (`None`) a GPS fault from the next sensing step on.
    pub fn set_gps_fault(&mut self, fault: Option<GpsFault>) {
        if fault.is_none() {
            self.held = None;
        }
        self.gps_fault = fault;
    }

    /// The injected GPS fault, if any.
    pub fn gps_fault(&self) -> Option<GpsFault> {
        self.gps_fault
    }

    /// What the GPS receiver reported in the last sensing step.
    pub fn gps_reading(&self) -> &GpsReading {
        &self.gps_reading
    }

    /// The sensed state for true state `truth` (GPS position/velocity, attitude, gyro), one
    /// step, with an injected GPS fault applied (see [`GpsFault`]).
    #[inline]
    pub fn sense(&mut self, truth: &RigidBodyState) -> RigidBodyState {
        let noisy = if self.on { self.noisy(truth) } else { *truth };
        let Some(fault) = self.gps_fault else {
            self.gps_reading = GpsReading {
                fix: true,
                pos_ned_m: noisy.pos_ned_m,
                vel_ned_mps: noisy.vel_ned_mps,
            };
            return noisy;
        };
        let held = *self
            .held
            .get_or_insert(RigidBodyState { pos_ned_m: self.gps_reading.pos_ned_m, ..noisy });
        self.gps_reading = match fault {
            GpsFault::Off => {
                GpsReading { fix: false, vel_ned_mps: Vector3::zeros(), ..self.gps_reading }
            }
            GpsFault::Stuck => GpsReading { fix: true, ..self.gps_reading },
            GpsFault::Wrong => GpsReading {
                fix: true,
                pos_ned_m: noisy.pos_ned_m + Vector3::from(GPS_WRONG_OFFSET_NED_M),
                vel_ned_mps: noisy.vel_ned_mps,
            },
        };
        RigidBodyState {
            pos_ned_m: Vector3::new(held.pos_ned_m.x, held.pos_ned_m.y, noisy.pos_ned_m.z),
            vel_ned_mps: Vector3::new(0.0, 0.0, noisy.vel_ned_mps.z),
            ..noisy
        }
    }

    /// The noisy sensed state for `truth` (disturbances on).
    #[inline]
    fn noisy(&mut self, truth: &RigidBodyState) -> RigidBodyState {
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
