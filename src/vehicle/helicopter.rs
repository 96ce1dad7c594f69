//! The closed-loop helicopter: model, disturbances, controllers and guidance, stepped at a
//! fixed physics rate.
//!
//! One physics step: sense (noisy state) → guidance (setpoint for the directive) → controllers →
//! actuator bias and delay → wind → model step. The helicopter has no clock of its own: the
//! caller passes simulated time in. Physics steps lie on a fixed grid (`k · step` from time
//! zero); [`Helicopter::advance`] runs every step that ends inside the interval it is given, so
//! consecutive calls never drift and never split a step.

use crate::control::{CascadeController, ControlError, Gains, Setpoint};
use crate::dynamics::{
    Actuators, Airframe, Disturbances, HeliModel, PhysicsConfig, RigidBodyState,
};
use crate::guidance::follower::{PathFollower, PathStatus, hold_setpoint};
use crate::guidance::{Directive, TrackTarget};
use crate::time::{SimDuration, SimTime};
use nalgebra::Vector3;

/// Why a physics step failed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The controllers refused the step.
    #[error("physics step failed: {0}")]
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

/// A helicopter in closed loop (model, disturbances, controllers, guidance).
#[derive(Debug, Clone)]
pub struct Helicopter {
    model: HeliModel,
    ctrl: CascadeController,
    dist: Disturbances,
    gains: Gains,
    step_us: u64,
    dt_s: f64,
    sensed: RigidBodyState,
    applied: Actuators,
    follower: PathFollower,
    mode_key: (u8, u64, usize),
    yaw_hold_rad: f64,
    touched_down: bool,
    /// Rotor shaft energy drawn since it was last taken, J.
    energy_j: f64,
}

impl Helicopter {
    /// A helicopter at `start_pos_ned_m` over ground at NED down 0 (home level), heading north.
    /// At or below the ground it starts resting there with the rotor stopped; above it, it
    /// starts hovering with the rotor at nominal speed. Disturbances use `seed`.
    pub fn new(
        airframe: Airframe,
        gains: Gains,
        cfg: PhysicsConfig,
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
            ctrl: CascadeController::new(airframe, gains),
            dist: Disturbances::new(&cfg, seed, dt_s),
            gains,
            step_us,
            dt_s,
            applied: Actuators::default(),
            follower: PathFollower::new(),
            mode_key: (u8::MAX, 0, 0),
            yaw_hold_rad: 0.0,
            touched_down: false,
            energy_j: 0.0,
        }
    }

    /// Brings the rotor to nominal speed at once (an armed vehicle that has finished spooling;
    /// smoothing and tests start from here).
    pub fn spin_up(&mut self) {
        self.model.set_rotor_speed(1.0);
    }

    /// Runs every physics step that ends in (`from`, `to`] with `directive`: a whole number of
    /// fixed steps, whatever the interval (a step that would end after `to` runs in a later
    /// call).
    ///
    /// # Errors
    /// If the controllers refuse a step (non-finite state or setpoint).
    pub fn advance(
        &mut self,
        directive: &Directive,
        from: SimTime,
        to: SimTime,
    ) -> Result<(), StepError> {
        let first = from.as_micros() / self.step_us;
        let end = to.as_micros() / self.step_us;
        for k in first..end {
            self.step(directive, SimTime(k * self.step_us))?;
        }
        Ok(())
    }

    /// Runs `n` physics steps from `start` (the first step starts there); returns the time
    /// reached.
    ///
    /// # Errors
    /// If the controllers refuse a step.
    pub fn step_n(
        &mut self,
        directive: &Directive,
        start: SimTime,
        n: u64,
    ) -> Result<SimTime, StepError> {
        let mut t = start;
        for _ in 0..n {
            self.step(directive, t)?;
            t += SimDuration(self.step_us);
        }
        Ok(t)
    }

    /// One physics step starting at `t` (path directives read their path time from it).
    ///
    /// # Errors
    /// If the controllers refuse the step.
    #[inline]
    pub fn step(&mut self, cmd: &Directive, t: SimTime) -> Result<(), StepError> {
        let key = cmd.mode_key();
        if key != self.mode_key {
            self.mode_key = key;
            self.follower = PathFollower::new();
            self.yaw_hold_rad = self.sensed.yaw_rad();
            self.touched_down = false;
        }
        self.sensed = self.dist.sense(self.model.state());
        let act = match self.setpoint(cmd, t) {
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
        self.energy_j += self.model.last_power_w() * self.dt_s;
        if matches!(cmd, Directive::Land { .. }) && self.model.on_ground() {
            self.touched_down = true;
        }
        Ok(())
    }

    /// The setpoint for a flying command, or None for fixed actuators.
    fn setpoint(&mut self, cmd: &Directive, now: SimTime) -> Option<Setpoint> {
        let pos = self.sensed.pos_ned_m;
        let g = &self.gains.guidance;
        match *cmd {
            Directive::MotorsOff | Directive::Idle => None,
            Directive::HoldPosition { pos_ned_m, yaw_rad } => {
                Some(self.hold(&pos_ned_m, &pos, yaw_rad))
            }
            Directive::ClimbTo { pos_ned_m } => {
                Some(self.hold(&pos_ned_m, &pos, self.yaw_hold_rad))
            }
            Directive::FollowPath { path, start } => {
                let t = now.saturating_since(start).as_secs_f64();
                let yaw = self.sensed.yaw_rad();
                Some(self.follower.update(path, g, &pos, yaw, t))
            }
            Directive::Track(target) => Some(self.track(&target, &pos)),
            Directive::Land { north_m, east_m } => {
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

    /// The setpoint for an outside target: a position is held (its velocity, if any, added as
    /// feed-forward); a velocity alone is flown at the altitude the vehicle is at, with the
    /// vertical part as climb rate. The heading is the target's, else kept.
    fn track(&self, target: &TrackTarget, pos: &Vector3<f64>) -> Setpoint {
        let yaw = target.yaw_rad.unwrap_or(self.yaw_hold_rad);
        let vel = target.vel_ned_mps.unwrap_or_else(Vector3::zeros);
        match target.pos_ned_m {
            Some(p) => {
                let mut sp = self.hold(&p, pos, yaw);
                sp.vel_ref_ne_mps += vel.xy();
                sp.climb_ref_mps = -vel.z;
                sp
            }
            None => Setpoint {
                alt_ref_m: -pos.z,
                climb_ref_mps: -vel.z,
                vel_ref_ne_mps: vel.xy(),
                yaw_ref_rad: yaw,
            },
        }
    }

    fn hold(&self, target: &Vector3<f64>, pos: &Vector3<f64>, yaw_rad: f64) -> Setpoint {
        hold_setpoint(&self.gains.guidance, target, pos, yaw_rad)
    }

    fn fixed_actuators(&self, cmd: &Directive) -> Actuators {
        let af = self.model.airframe();
        match cmd {
            Directive::MotorsOff => Actuators::default(),
            _ => Actuators {
                collective: af.collective_for_angle(0.0).clamp(0.0, 1.0),
                rotor_on: true,
                ..Actuators::default()
            },
        }
    }

    /// The rotor shaft energy drawn since the last call, J (the battery takes it every tick).
    pub fn take_energy_j(&mut self) -> f64 {
        std::mem::take(&mut self.energy_j)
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

    /// Physics step, µs.
    pub fn physics_step_us(&self) -> u64 {
        self.step_us
    }

    /// Physics step.
    pub fn physics_step(&self) -> SimDuration {
        SimDuration(self.step_us)
    }

    /// The controllers (gains, last loop terms).
    pub fn controller(&self) -> &CascadeController {
        &self.ctrl
    }

    /// The model (airframe, rotor, thrust).
    pub fn model(&self) -> &HeliModel {
        &self.model
    }
}
