//! The closed-loop simulated helicopter: model, disturbances, controllers and guidance, stepped
//! at a fixed physics rate whatever the caller's step.
//!
//! One physics step: sense (noisy state) → guidance (setpoint for the command) → controllers →
//! actuator bias and delay → wind → model step. The caller advances time in integer
//! microseconds ([`HeliSim::step`]) or in whole physics steps ([`HeliSim::step_n`]); leftover
//! microseconds carry over to the next call, so time never drifts.

use super::command::Command;
use super::follower::{PathFollower, PathStatus};
use crate::control::{ControlError, FlightController, Gains, Setpoint};
use crate::dynamics::{Actuators, Airframe, Disturbances, HeliModel, RigidBodyState, SimConfig};
use crate::time::{SimDuration, SimTime};
use nalgebra::Vector3;

/// Why a simulation step failed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The controllers refused the step.
    #[error("simulation step failed: {0}")]
    Control(#[from] ControlError),
}

/// Guidance progress for telemetry and mission logic.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GuidanceProgress {
    /// Path progress (meaningful while following a path).
    pub path: PathStatus,
    /// Whether a Land command has touched down.
    pub touched_down: bool,
}

/// A simulated helicopter in closed loop.
#[derive(Debug, Clone)]
pub struct HeliSim {
    model: HeliModel,
    ctrl: FlightController,
    dist: Disturbances,
    gains: Gains,
    step_us: u64,
    dt_s: f64,
    carry_us: u64,
    now: SimTime,
    sensed: RigidBodyState,
    applied: Actuators,
    follower: PathFollower,
    mode_key: (u8, u64, usize),
    yaw_hold_rad: f64,
    touched_down: bool,
}

impl HeliSim {
    /// A helicopter at `start_pos_ned_m` over ground at NED down 0 (home level), heading north.
    /// At or below the ground it starts resting there with the rotor stopped; above it, it
    /// starts hovering with the rotor at nominal speed. Disturbances use `seed`.
    pub fn new(
        airframe: Airframe,
        gains: Gains,
        cfg: SimConfig,
        seed: u64,
        start_pos_ned_m: Vector3<f64>,
    ) -> Self {
        let state = RigidBodyState::at_rest(start_pos_ned_m, 0.0);
        let mut model = HeliModel::new(airframe, state, 0.0);
        if !model.on_ground() {
            model.set_rotor_speed(1.0);
        }
        let step_us = cfg.physics_step_us();
        let dt_s = step_us as f64 * 1e-6;
        Self {
            sensed: *model.state(),
            model,
            ctrl: FlightController::new(airframe, gains),
            dist: Disturbances::new(&cfg, seed, dt_s),
            gains,
            step_us,
            dt_s,
            carry_us: 0,
            now: SimTime::ZERO,
            applied: Actuators::default(),
            follower: PathFollower::new(),
            mode_key: (u8::MAX, 0, 0),
            yaw_hold_rad: 0.0,
            touched_down: false,
        }
    }

    /// Brings the rotor to nominal speed at once (an armed vehicle that has finished spooling;
    /// smoothing and tests start from here).
    pub fn spin_up(&mut self) {
        self.model.set_rotor_speed(1.0);
    }

    /// Advances by `duration` (whole physics steps; the remainder carries over).
    pub fn step(&mut self, cmd: &Command, duration: SimDuration) -> Result<(), SimError> {
        let total = self.carry_us + duration.as_micros();
        self.carry_us = total % self.step_us;
        self.step_n(cmd, total / self.step_us)
    }

    /// Advances by `n` physics steps.
    pub fn step_n(&mut self, cmd: &Command, n: u64) -> Result<(), SimError> {
        for _ in 0..n {
            self.physics_step(cmd)?;
        }
        Ok(())
    }

    #[inline]
    fn physics_step(&mut self, cmd: &Command) -> Result<(), SimError> {
        let key = cmd.mode_key();
        if key != self.mode_key {
            self.mode_key = key;
            self.follower = PathFollower::new();
            self.yaw_hold_rad = self.sensed.yaw_rad();
            self.touched_down = false;
        }
        self.sensed = self.dist.sense(self.model.state());
        let act = match self.setpoint(cmd) {
            Some(sp) => self.ctrl.update(
                &sp,
                &self.sensed,
                self.model.rotor_speed_frac(),
                self.model.on_ground(),
                self.dt_s,
            )?,
            None => self.fixed_actuators(cmd),
        };
        self.applied = self.dist.actuate(&act);
        let wind = self.dist.wind_ned_mps();
        self.model.step(&self.applied, &wind, self.dt_s);
        if matches!(cmd, Command::Land { .. }) && self.model.on_ground() {
            self.touched_down = true;
        }
        self.now += SimDuration(self.step_us);
        Ok(())
    }

    /// The setpoint for a flying command, or None for fixed actuators.
    fn setpoint(&mut self, cmd: &Command) -> Option<Setpoint> {
        let pos = self.sensed.pos_ned_m;
        let g = &self.gains.guidance;
        match *cmd {
            Command::MotorsOff | Command::Idle => None,
            Command::HoldPosition { pos_ned_m, yaw_rad } => {
                Some(self.hold(&pos_ned_m, &pos, yaw_rad))
            }
            Command::ClimbTo { pos_ned_m } => Some(self.hold(&pos_ned_m, &pos, self.yaw_hold_rad)),
            Command::FollowPath { path, start } => {
                let t = self.now.saturating_since(start).as_secs_f64();
                let yaw = self.sensed.yaw_rad();
                Some(self.follower.update(path, g, &pos, yaw, t))
            }
            Command::Land { north_m, east_m } => {
                if self.touched_down {
                    return None;
                }
                let target = Vector3::new(north_m, east_m, pos.z);
                let mut sp = self.hold(&target, &pos, self.yaw_hold_rad);
                let height = self.model.ground_down_m() - pos.z;
                let rate = if height < g.land_slow_m { g.land_slow_mps } else { g.land_mps };
                sp.alt_ref_m = -pos.z;
                sp.climb_ref_mps = -rate;
                Some(sp)
            }
        }
    }

    fn hold(&self, target: &Vector3<f64>, pos: &Vector3<f64>, yaw_rad: f64) -> Setpoint {
        super::follower::hold_setpoint(&self.gains.guidance, target, pos, yaw_rad)
    }

    fn fixed_actuators(&self, cmd: &Command) -> Actuators {
        let af = self.model.airframe();
        match cmd {
            Command::MotorsOff => Actuators::default(),
            _ => Actuators {
                collective: af.collective_for_angle(0.0).clamp(0.0, 1.0),
                rotor_on: true,
                ..Actuators::default()
            },
        }
    }

    /// The true state.
    pub fn true_state(&self) -> &RigidBodyState {
        self.model.state()
    }

    /// The sensed (noisy) state the controllers saw in the last step.
    pub fn sensed_state(&self) -> &RigidBodyState {
        &self.sensed
    }

    /// Collective actually applied in the last step, 0..1 (the "throttle" of telemetry).
    pub fn collective(&self) -> f64 {
        self.applied.collective.clamp(0.0, 1.0)
    }

    /// Actuators applied in the last step (after bias and delay).
    pub fn applied_actuators(&self) -> &Actuators {
        &self.applied
    }

    /// Whether the vehicle rests on the ground.
    pub fn on_ground(&self) -> bool {
        self.model.on_ground()
    }

    /// Rotor speed fraction 0..1 of nominal.
    pub fn rotor_speed_frac(&self) -> f64 {
        self.model.rotor_speed_frac()
    }

    /// Guidance progress.
    pub fn progress(&self) -> GuidanceProgress {
        GuidanceProgress { path: self.follower.status(), touched_down: self.touched_down }
    }

    /// Simulated time since creation.
    pub fn now(&self) -> SimTime {
        self.now
    }

    /// Physics step, µs.
    pub fn physics_step_us(&self) -> u64 {
        self.step_us
    }

    /// The controllers (gains, last loop terms).
    pub fn controller(&self) -> &FlightController {
        &self.ctrl
    }

    /// The model (airframe, rotor, thrust).
    pub fn model(&self) -> &HeliModel {
        &self.model
    }
}
