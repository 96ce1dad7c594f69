//! Trajectory smoothing (paper §3.3): fly the closed-loop helicopter model over a reference
//! path with a large time step and no disturbances, and record the trajectory it flies and its
//! deviation from the plan.
//!
//! The run starts at the path's first point — resting on the ground (rotor already spun up)
//! when that point is at or below home level, otherwise hovering — and follows the path until
//! the last point is passed within its acceptance radius, or a time limit of
//! `2 × planned duration + 120 s` is hit (then `finished` is false).

pub mod geometry;

use crate::control::Gains;
use crate::dynamics::{Airframe, PhysicsConfig};
use crate::guidance::{Directive, RefPath};
use crate::time::SimTime;
use crate::vehicle::helicopter::Helicopter;
use nalgebra::{UnitQuaternion, Vector3};

/// One sample of the smoothed trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajSample {
    /// Time since the start of the run, s.
    pub t_s: f64,
    /// Position, NED relative to home, m.
    pub pos_ned_m: Vector3<f64>,
    /// Velocity, NED, m/s.
    pub vel_ned_mps: Vector3<f64>,
    /// Attitude, body FRD → NED (see [`TrajSample::euler_rad`]).
    pub att_frd_to_ned: UnitQuaternion<f64>,
    /// Distance from the planned polyline (segments around the current target), m.
    pub deviation_m: f64,
}

impl TrajSample {
    /// (roll, pitch, yaw), rad, aerospace ZYX (yaw 0 = north, positive east).
    pub fn euler_rad(&self) -> (f64, f64, f64) {
        self.att_frd_to_ned.euler_angles()
    }
}

/// The smoothed trajectory and its statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct SmoothResult {
    /// One sample per step, starting with the initial state at t = 0.
    pub samples: Vec<TrajSample>,
    /// Largest deviation from the planned polyline, m.
    pub max_cross_track_m: f64,
    /// Duration of the smoothed flight, s.
    pub duration_s: f64,
    /// Whether every point was passed (false: the time limit was hit).
    pub finished: bool,
}

/// Why smoothing failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SmoothError {
    /// The step is not in (0, 0.2] s.
    #[error(
        "smoothing refused: step {step_s} s is outside (0, 0.2] s; use e.g. 0.02 s (HSIM_SMOOTH_DT)"
    )]
    BadStep {
        /// The step given, s.
        step_s: f64,
    },
    /// The closed loop failed.
    #[error("smoothing failed: {0}")]
    Sim(#[from] crate::vehicle::helicopter::StepError),
}

/// The wind a smoothing run flies in: the mean wind and seeded gusts of the disturbance model
/// (no sensor noise, no actuator bias). The default is calm.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SmoothWind {
    /// Mean wind speed, m/s (`SIM_WIND_SPD`).
    pub speed_mps: f64,
    /// Direction the wind comes from, rad, 0 = from north (`SIM_WIND_DIR`).
    pub from_rad: f64,
    /// Gust standard deviation, m/s (`SIM_WIND_TURB`).
    pub gust_std_mps: f64,
    /// Seed of the gusts (`HSIM_SEED`).
    pub seed: u64,
}

impl SmoothWind {
    /// The wind of `physics` (calm when its wind is off).
    pub fn of(physics: &PhysicsConfig) -> Self {
        if !physics.wind_on {
            return Self::default();
        }
        Self {
            speed_mps: physics.wind_speed_mps,
            from_rad: physics.wind_from_rad,
            gust_std_mps: physics.gust_std_mps,
            seed: physics.seed,
        }
    }
}

/// Smooths `path` with `airframe` and `gains` at time step `step_s` (seconds), in calm air.
pub fn smooth(
    path: &RefPath,
    airframe: &Airframe,
    gains: &Gains,
    step_s: f64,
) -> Result<SmoothResult, SmoothError> {
    smooth_in_wind(path, airframe, gains, step_s, &SmoothWind::default())
}

/// Smooths `path` as [`smooth`] does, in `wind`.
pub fn smooth_in_wind(
    path: &RefPath,
    airframe: &Airframe,
    gains: &Gains,
    step_s: f64,
    wind: &SmoothWind,
) -> Result<SmoothResult, SmoothError> {
    if !(step_s > 0.0 && step_s <= 0.2) {
        return Err(SmoothError::BadStep { step_s });
    }
    let step_us = (step_s * 1e6).round() as u64;
    let cfg = PhysicsConfig {
        physics_rate_hz: (1e6 / step_us as f64).round().max(1.0) as u32,
        wind_on: wind.speed_mps > 0.0 || wind.gust_std_mps > 0.0,
        wind_speed_mps: wind.speed_mps,
        wind_from_rad: wind.from_rad,
        gust_std_mps: wind.gust_std_mps,
        ..PhysicsConfig::calm()
    };
    let start = path.points()[0].pos_ned_m;
    let mut sim = Helicopter::new(*airframe, *gains, cfg, wind.seed, start);
    sim.spin_up();
    let cmd = Directive::FollowPath { path, start: SimTime::ZERO };
    let limit_s = 2.0 * path.duration_s() + 120.0;
    let max_steps = (limit_s / sim.physics_step_us() as f64 * 1e6).ceil() as usize;
    let mut samples = Vec::with_capacity(max_steps.min(4_000_000) / 2 + 16);
    let mut max_dev: f64 = 0.0;
    let mut t = SimTime::ZERO;
    samples.push(sample(&sim, t, path, &mut max_dev));
    let mut finished = false;
    for _ in 0..max_steps {
        t = sim.step_n(&cmd, t, 1)?;
        samples.push(sample(&sim, t, path, &mut max_dev));
        if sim.progress().path.finished {
            finished = true;
            break;
        }
    }
    let duration_s = t.as_secs_f64();
    Ok(SmoothResult { samples, max_cross_track_m: max_dev, duration_s, finished })
}

fn sample(sim: &Helicopter, t: SimTime, path: &RefPath, max_dev: &mut f64) -> TrajSample {
    let s = sim.true_state();
    let target = sim.progress().path.target_index;
    let dev = geometry::distance_to_path_near(path, target, &s.pos_ned_m);
    *max_dev = max_dev.max(dev);
    TrajSample {
        t_s: t.as_secs_f64(),
        pos_ned_m: s.pos_ned_m,
        vel_ned_mps: s.vel_ned_mps,
        att_frd_to_ned: s.att_frd_to_ned,
        deviation_m: dev,
    }
}
