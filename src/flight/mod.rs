//! The flying vehicle: the closed-loop helicopter ([`crate::guidance::HeliSim`]) and the
//! script it is flying ([`ops`]). Missions, Return, goto, Takeoff and Land are compiled into
//! scripts by [`script_builder`], with every travel leg planned on the honeycomb.
pub mod config;
pub mod ops;
pub mod path;
pub mod script_builder;

use crate::guidance::{Command, HeliSim, SimError};
use crate::time::SimTime;
use crate::vehicle::LandedState;
use config::FlightConfig;
use nalgebra::{UnitQuaternion, Vector3};
use ops::{Op, OpEvent, Script};

/// Altitude under which a climb from the ground counts as "taking off", m.
const TAKING_OFF_BELOW_M: f64 = 2.0;

/// The vehicle in flight (or on the ground).
#[derive(Debug, Clone)]
pub struct Flight {
    heli: HeliSim,
    script: Script,
    hold_ned_m: Vector3<f64>,
    hold_yaw_rad: f64,
    armed: bool,
}

impl Flight {
    /// A vehicle resting on the ground at home, disarmed.
    pub fn new(cfg: &FlightConfig) -> Self {
        let heli = HeliSim::new(cfg.airframe, cfg.gains, cfg.sim, cfg.sim.seed, Vector3::zeros());
        Self {
            heli,
            script: Script::default(),
            hold_ned_m: Vector3::zeros(),
            hold_yaw_rad: 0.0,
            armed: false,
        }
    }

    /// Simulated time reached by the physics.
    pub fn now(&self) -> SimTime {
        self.heli.now()
    }

    /// Arms or disarms the rotor.
    pub fn set_armed(&mut self, armed: bool) {
        self.armed = armed;
        if !armed {
            self.script = Script::default();
        }
    }

    /// Replaces whatever is being flown with `ops`, starting them at `now`.
    pub fn run(&mut self, ops: Vec<Op>, now: SimTime) -> Vec<OpEvent> {
        self.script = Script::new(ops);
        self.tick(now)
    }

    /// Stops the script and hovers where the vehicle is (on the ground: stays there).
    pub fn hold_here(&mut self) {
        self.script = Script::default();
        let s = self.heli.sensed_state();
        self.hold_ned_m = s.pos_ned_m;
        self.hold_yaw_rad = s.euler_rad().2;
    }

    /// Whether a script is being flown.
    pub fn busy(&self) -> bool {
        !self.script.is_empty()
    }

    /// Runs the physics up to `t` with the current command.
    ///
    /// # Errors
    /// If the controllers refuse (non-finite state).
    pub fn step_to(&mut self, t: SimTime) -> Result<(), SimError> {
        let dt = t.saturating_since(self.heli.now());
        if dt.as_micros() == 0 {
            return Ok(());
        }
        // The command borrows only the script, so the helicopter can be stepped mutably.
        let cmd = command_for(
            self.armed,
            &self.script,
            self.heli.on_ground(),
            self.hold_ned_m,
            self.hold_yaw_rad,
        );
        self.heli.step(&cmd, dt)
    }

    /// Advances the script at `now`; returns what happened. When the script ends in the air the
    /// vehicle hovers where it is.
    pub fn tick(&mut self, now: SimTime) -> Vec<OpEvent> {
        let mut events = Vec::new();
        self.script.tick(now, &self.heli, &mut events);
        if events.contains(&OpEvent::Finished) {
            self.hold_here();
        }
        events
    }

    /// The sensed (noisy) state telemetry reports.
    pub fn pos_ned_m(&self) -> Vector3<f64> {
        self.heli.sensed_state().pos_ned_m
    }

    /// Sensed velocity, NED m/s.
    pub fn vel_ned_mps(&self) -> Vector3<f64> {
        self.heli.sensed_state().vel_ned_mps
    }

    /// Sensed attitude, body FRD → NED.
    pub fn attitude(&self) -> UnitQuaternion<f64> {
        self.heli.sensed_state().att_frd_to_ned
    }

    /// Sensed body rates, FRD rad/s.
    pub fn rates_frd_radps(&self) -> Vector3<f64> {
        self.heli.sensed_state().rate_frd_radps
    }

    /// The true position (for zone checks and reports), NED m.
    pub fn true_pos_ned_m(&self) -> Vector3<f64> {
        self.heli.true_state().pos_ned_m
    }

    /// Collective as a fraction 0..1.
    pub fn throttle_frac(&self) -> f64 {
        self.heli.collective().clamp(0.0, 1.0)
    }

    /// Whether the skids rest on the ground.
    pub fn on_ground(&self) -> bool {
        self.heli.on_ground()
    }

    /// Cross-track error of the path being followed, m (0 otherwise).
    pub fn cross_track_m(&self) -> f64 {
        match self.script.current() {
            Some(Op::Follow { .. }) => self.heli.progress().path.cross_track_m,
            _ => 0.0,
        }
    }

    /// MAV_LANDED_STATE as PX4 reports it.
    pub fn landed_state(&self) -> LandedState {
        let alt = -self.heli.sensed_state().pos_ned_m.z;
        match self.script.current() {
            Some(Op::Land { .. }) if !self.heli.on_ground() => LandedState::Landing,
            Some(Op::Climb { .. }) if self.armed && alt < TAKING_OFF_BELOW_M => {
                LandedState::TakingOff
            }
            _ if self.heli.on_ground() => LandedState::OnGround,
            _ => LandedState::InAir,
        }
    }
}

/// What the helicopter is told to do: motors off when disarmed, the script's op, else idle on
/// the ground or hover at the hold point.
fn command_for(
    armed: bool,
    script: &Script,
    on_ground: bool,
    hold_ned_m: Vector3<f64>,
    hold_yaw_rad: f64,
) -> Command<'_> {
    if !armed {
        return Command::MotorsOff;
    }
    if let Some(c) = script.command() {
        return c;
    }
    if on_ground {
        Command::Idle
    } else {
        Command::HoldPosition { pos_ned_m: hold_ned_m, yaw_rad: hold_yaw_rad }
    }
}
