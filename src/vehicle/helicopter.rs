//! The closed-loop helicopter: model, disturbances, controllers and guidance, stepped at a
//! fixed physics rate.
//!
//! One physics step: sense (noisy state) → guidance (setpoint for the directive) → controllers →
//! actuator bias and delay → wind → model step. The helicopter has no clock of its own: the
//! caller passes simulated time in. Physics steps lie on a fixed grid (`k · step` from time
//! zero); [`Helicopter::advance`] runs every step that ends inside the interval it is given, so
//! consecutive calls never drift and never split a step.

use crate::control::{
    AttitudeSetpoint, CascadeController, ControlError, Gains, Setpoint, wrap_angle_rad,
};
use crate::dynamics::{
    Actuators, Airframe, Disturbances, HeliModel, PhysicsConfig, RigidBodyState,
};
use crate::guidance::follower::{PathFollower, PathStatus, hold_setpoint};
use crate::guidance::{AttitudeTarget, Directive, TrackTarget};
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
    /// The attitude path's reference (roll, pitch, heading), rad: where body rates turn it.
    att_ref_rad: Vector3<f64>,
    /// A velocity target's virtual altitude reference, m above home (None: not flying one).
    track_alt_ref_m: Option<f64>,
    touched_down: bool,
}

/// Largest distance between a velocity target's virtual altitude reference and the altitude
/// the vehicle is at, m.
const VIRTUAL_ALT_LEAD_M: f64 = 3.0;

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
            att_ref_rad: Vector3::zeros(),
            track_alt_ref_m: None,
            touched_down: false,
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
            let (roll, pitch, yaw) = self.sensed.euler_rad();
            self.att_ref_rad = Vector3::new(roll, pitch, yaw);
            self.track_alt_ref_m = None;
            self.touched_down = false;
        }
        self.sensed = self.dist.sense(self.model.state());
        let act = if let Directive::Attitude(target) = cmd {
            let sp = self.attitude_setpoint(target);
            let (speed, ground) = (self.model.rotor_speed_frac(), self.model.on_ground());
            self.ctrl.update_attitude(&sp, &self.sensed, speed, ground, self.dt_s)?
        } else {
            self.flying_actuators(cmd, t)?
        };
        self.applied = self.dist.actuate(&act);
        let wind = self.dist.wind_ned_mps();
        self.model.step(&self.applied, &wind, self.dt_s);
        if matches!(cmd, Directive::Land { .. }) && self.model.on_ground() {
            self.touched_down = true;
        }
        Ok(())
    }

    /// The actuators for every directive but the attitude path.
    fn flying_actuators(&mut self, cmd: &Directive, t: SimTime) -> Result<Actuators, StepError> {
        Ok(match self.setpoint(cmd, t) {
            Some(sp) => self.ctrl.update(
                &sp,
                &self.sensed,
                self.model.rotor_speed_frac(),
                self.model.on_ground(),
                self.dt_s,
            )?,
            None => self.fixed_actuators(cmd),
        })
    }

    /// The attitude path's setpoint for `target`: the quaternion's angles (its rates as
    /// feed-forward), or the reference turned by the body rates for one step (roll and pitch
    /// within ±tilt_max, the yaw rate within ±yaw_rate_max).
    fn attitude_setpoint(&mut self, target: &AttitudeTarget) -> AttitudeSetpoint {
        let g = &self.gains;
        let [p, q, r] = target.rate_frd_radps;
        let yaw_rate = r.map(|r| r.clamp(-g.yaw_rate_max_radps, g.yaw_rate_max_radps));
        let rate = Vector3::new(p.unwrap_or(0.0), q.unwrap_or(0.0), yaw_rate.unwrap_or(0.0));
        let lim = g.tilt_max_rad;
        match target.att_frd_to_ned {
            Some(att) => {
                let (roll, pitch, yaw) = att.euler_angles();
                self.att_ref_rad = Vector3::new(roll.clamp(-lim, lim), pitch.clamp(-lim, lim), yaw);
            }
            None => {
                let a = &mut self.att_ref_rad;
                a.x = (a.x + rate.x * self.dt_s).clamp(-lim, lim);
                a.y = (a.y + rate.y * self.dt_s).clamp(-lim, lim);
                a.z = wrap_angle_rad(a.z + rate.z * self.dt_s);
            }
        }
        let a = self.att_ref_rad;
        // A reference held at the tilt limit no longer turns: no rate feed-forward there.
        let stop = |angle: f64, rate: f64| {
            if angle.abs() >= lim && angle * rate > 0.0 { 0.0 } else { rate }
        };
        let rate = Vector3::new(stop(a.x, rate.x), stop(a.y, rate.y), rate.z);
        AttitudeSetpoint {
            roll_rad: a.x,
            pitch_rad: a.y,
            yaw_rad: a.z,
            rate_ref_radps: rate,
            thrust_frac: target.thrust(),
        }
    }

    /// The setpoint for a flying command, or None for fixed actuators.
    fn setpoint(&mut self, cmd: &Directive, now: SimTime) -> Option<Setpoint> {
        let pos = self.sensed.pos_ned_m;
        let g = &self.gains.guidance;
        match *cmd {
            Directive::MotorsOff | Directive::Idle | Directive::Attitude(_) => None,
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

    /// The setpoint for an outside target, as `crate::guidance::target` documents: a position
    /// is held (a velocity with it is feed-forward); a velocity alone is flown with a virtual
    /// altitude reference moving at its climb rate; an acceleration is feed-forward (alone: from
    /// the velocity the vehicle has); the heading is the target's, turned by its yaw rate, or
    /// kept. Feed-forwards enter as leads on the loops' references: an acceleration `a` adds
    /// `a/(K_v + D)` to the velocity reference (the velocity loop's P gain and the drag
    /// feed-forward's slope) and `a_up/K_d` to the
    /// climb-rate reference (the height loop's D gain); a yaw rate `r` leads the heading by
    /// `r·K_d/K_p` of the yaw loop, so the loops give `a` and `r` in steady state.
    fn track(&mut self, target: &TrackTarget, pos: &Vector3<f64>) -> Setpoint {
        let g = self.gains;
        let yaw = self.track_yaw(target);
        let acc = target.acc_ned_mps2.unwrap_or_else(Vector3::zeros);
        let climb_lim = |c: f64| c.clamp(-g.descent_max_mps, g.climb_max_mps);
        let mut sp = match (target.pos_ned_m, target.vel_ned_mps) {
            (Some(p), vel) => {
                self.track_alt_ref_m = None;
                let mut sp = self.hold(&p, pos, yaw);
                if let Some(v) = vel {
                    sp.vel_ref_ne_mps += v.xy();
                    sp.climb_ref_mps = climb_lim(-v.z);
                }
                sp
            }
            (None, vel) => {
                // A velocity as asked; an acceleration alone from the velocity the vehicle has.
                let v = vel.unwrap_or(self.sensed.vel_ned_mps);
                let climb = climb_lim(-v.z);
                let alt_ref_m = self.virtual_alt_m(-pos.z, climb);
                Setpoint {
                    alt_ref_m,
                    climb_ref_mps: climb,
                    vel_ref_ne_mps: v.xy(),
                    yaw_ref_rad: yaw,
                }
            }
        };
        // The velocity loop's drag feed-forward grows with the lead too: divide by both.
        let af = self.model.airframe();
        let speed = sp.vel_ref_ne_mps.norm();
        let drag = af.linear_drag_per_s
            + 0.5 * af.air_density_kgpm3 * af.drag_area_m2[0] * speed / af.mass_kg;
        if g.velocity.kp + drag > 0.0 {
            sp.vel_ref_ne_mps += acc.xy() / (g.velocity.kp + drag);
        }
        if g.height.kd > 0.0 {
            sp.climb_ref_mps += -acc.z / g.height.kd;
        }
        sp
    }

    /// The virtual altitude reference of a velocity target: moves at `climb_mps` from the
    /// altitude the vehicle had when the velocity target began, never more than
    /// [`VIRTUAL_ALT_LEAD_M`] from the altitude it is at (no wind-up when it cannot follow), m.
    fn virtual_alt_m(&mut self, alt_m: f64, climb_mps: f64) -> f64 {
        let r = self.track_alt_ref_m.unwrap_or(alt_m) + climb_mps * self.dt_s;
        let r = r.clamp(alt_m - VIRTUAL_ALT_LEAD_M, alt_m + VIRTUAL_ALT_LEAD_M);
        self.track_alt_ref_m = Some(r);
        r
    }

    /// The heading reference of a target: its yaw; else a virtual heading turned by its yaw
    /// rate (within ±`HCTL_YAW_RMAX`), led by the yaw loop's steady lag; else the kept heading.
    fn track_yaw(&mut self, target: &TrackTarget) -> f64 {
        let g = &self.gains;
        if let Some(yaw) = target.yaw_rad {
            self.yaw_hold_rad = yaw;
            return yaw;
        }
        let Some(rate) = target.yaw_rate_radps else { return self.yaw_hold_rad };
        let rate = rate.clamp(-g.yaw_rate_max_radps, g.yaw_rate_max_radps);
        self.yaw_hold_rad = wrap_angle_rad(self.yaw_hold_rad + rate * self.dt_s);
        let lead = if g.yaw.kp > 0.0 { rate * g.yaw.kd / g.yaw.kp } else { 0.0 };
        wrap_angle_rad(self.yaw_hold_rad + lead)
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
