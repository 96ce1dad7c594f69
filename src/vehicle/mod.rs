//! THE vehicle, one owner: its state (armed, mode, mission progress, battery), the commander
//! that arms it and changes modes ([`commander`], [`modes`]), the script it is flying
//! ([`script`]) and the closed-loop helicopter ([`helicopter::Helicopter`]).
//!
//! [`Vehicle::tick`] moves it one logic tick forward in simulated time, in named stages (see
//! there); the world calls it at a fixed rate whatever the telemetry asks for. What happened
//! comes back as [`VehicleEvent`]s, which the world turns into MAVLink; telemetry encodes from
//! [`Vehicle::snapshot`], a view computed from the owner (nothing is copied or synchronised).
//! The vehicle never builds MAVLink messages.

pub mod airspace;
pub mod battery;
pub mod commander;
pub mod config;
pub mod external;
pub mod failsafe;
pub mod failures;
pub mod fence_guard;
pub mod helicopter;
pub mod manual;
pub mod manual_attitude;
pub mod modes;
pub mod offboard;
pub mod orbit;
pub mod planning;
pub mod script;
pub mod snapshot;
pub mod state;
pub mod traffic;
mod traffic_avoid;
pub mod watchdogs;
pub mod zones;

pub use snapshot::Snapshot;
pub use state::{FlightMode, LandedState, MissionState};

use crate::geo::{GeoPoint, LocalFrame};
use crate::guidance::Directive;
use crate::mission::store::MissionStore;
use crate::time::{SimDuration, SimTime};
use battery::Battery;
use config::VehicleConfig;
use helicopter::Helicopter;
use nalgebra::Vector3;
use script::ops::{Op, OpEvent, Script};

/// The vehicle's logic rate: every [`Vehicle::tick`] covers this much simulated time (physics
/// runs the whole fixed steps inside it).
pub const LOGIC_TICK: SimDuration = SimDuration::from_millis(10);

/// How urgent a message to the operator is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    /// Something worth knowing (armed, mission finished).
    Info,
    /// A request that could not be honoured as asked.
    Warning,
    /// A refusal or a failure.
    Critical,
}

/// What the vehicle reports as it flies or obeys.
#[derive(Debug, Clone, PartialEq)]
pub enum VehicleEvent {
    /// A mission item became current (only while flying the mission).
    ItemCurrent(u16),
    /// A mission item was reached (only while flying the mission).
    ItemReached(u16),
    /// The mission was flown to its end.
    MissionFinished,
    /// A message for the operator.
    Said(Severity, String),
}

/// Why the vehicle refused a request: one readable line (what, the value, what to do).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct Refusal(pub String);

/// What a request did: the events it caused, or why it was refused (nothing changed).
pub type Outcome = Result<Vec<VehicleEvent>, Refusal>;

/// Where the vehicle hovers when no script is flying.
#[derive(Debug, Clone, Copy, PartialEq)]
struct HoldPoint {
    pos_ned_m: Vector3<f64>,
    yaw_rad: f64,
}

/// Altitude under which a climb from the ground counts as "taking off", m.
const TAKING_OFF_BELOW_M: f64 = 2.0;

/// One vehicle.
#[derive(Debug, Clone)]
pub struct Vehicle {
    cfg: VehicleConfig,
    /// The local frame around home (its origin is home).
    frame: LocalFrame,
    /// Simulated time the vehicle has been ticked to.
    now: SimTime,
    heli: Helicopter,
    script: Script,
    hold: HoldPoint,
    armed: bool,
    mode: FlightMode,
    /// Mission progress (shown as NoMission while nothing is stored).
    mission_state: MissionState,
    /// Takeoff altitude asked for before arming (QGroundControl's order), m above home.
    pending_takeoff_alt_m: Option<f64>,
    /// Cruise speed set by DO_CHANGE_SPEED, m/s.
    speed_override_mps: Option<f64>,
    battery: Battery,
    /// Largest path cross-track error seen, m.
    max_cross_track_m: f64,
    /// Settings set while flying that apply at the next disarm on the ground (airframe,
    /// physics, gains).
    pending_cfg: Option<VehicleConfig>,
    /// Active failsafe causes and the incident log.
    failsafes: failsafe::Failsafes,
    /// Plans handed out and waited for (deferred planning).
    planning: planning::Planning,
    /// Ground rules: whether it has flown since arming, and since when it sits on the ground.
    ground: commander::GroundWatch,
    /// Injected failures (MAV_CMD_INJECT_FAILURE).
    failures: failures::Failures,
    /// ADS-B targets tracked and what the current plan avoided.
    traffic: traffic::Traffic,
    /// The stick input and the Position mode target.
    manual: manual::ManualState,
    /// The orbit of Orbit mode (DO_ORBIT).
    orbit: Option<orbit::Orbit>,
    /// Altitude, Stabilized and Manual: the heading and altitude references.
    attitude_modes: manual_attitude::AttitudeModeState,
    /// What the failsafe detectors remember between ticks.
    watch: watchdogs::Watch,
    /// The fence guard's episode and a way out of a zone being flown.
    airspace: airspace::Airspace,
    /// Offboard setpoints: the newest, its arrival history, refusals said.
    offboard: offboard::Offboard,
}

impl Vehicle {
    /// A vehicle standing disarmed on the ground at `home`, battery full, in Hold.
    pub fn new(cfg: VehicleConfig, home: GeoPoint) -> Self {
        let heli = Helicopter::new(
            cfg.airframe,
            cfg.gains,
            cfg.physics,
            cfg.physics.seed,
            Vector3::zeros(),
        );
        Self {
            cfg,
            frame: LocalFrame::new(home),
            now: SimTime::ZERO,
            heli,
            script: Script::default(),
            hold: HoldPoint { pos_ned_m: Vector3::zeros(), yaw_rad: 0.0 },
            armed: false,
            mode: FlightMode::Hold,
            mission_state: MissionState::NotStarted,
            pending_takeoff_alt_m: None,
            speed_override_mps: None,
            battery: Battery::full(),
            max_cross_track_m: 0.0,
            pending_cfg: None,
            failsafes: failsafe::Failsafes::default(),
            planning: planning::Planning::default(),
            ground: commander::GroundWatch::default(),
            failures: failures::Failures::default(),
            traffic: traffic::Traffic::default(),
            manual: manual::ManualState::default(),
            orbit: None,
            attitude_modes: manual_attitude::AttitudeModeState::default(),
            watch: watchdogs::Watch::default(),
            airspace: airspace::Airspace::default(),
            offboard: offboard::Offboard::default(),
        }
    }

    /// Re-derives the settings from `params` (after a PARAM_SET). Flight settings apply at
    /// once; the airframe, physics and gains at once when disarmed on the ground (the
    /// helicopter is rebuilt where it stands), else at the next disarm on the ground. Returns
    /// whether some of them wait for that.
    pub fn apply_params(&mut self, params: &crate::params::ParamStore) -> bool {
        let new = VehicleConfig::from_params(params);
        let waits = new.helicopter_differs(&self.cfg);
        let p = new.physics;
        self.heli.set_wind(p.wind_speed_mps, p.wind_from_rad, p.gust_std_mps);
        let physics = crate::dynamics::PhysicsConfig {
            wind_speed_mps: p.wind_speed_mps,
            wind_from_rad: p.wind_from_rad,
            gust_std_mps: p.gust_std_mps,
            ..self.cfg.physics
        };
        self.cfg = VehicleConfig {
            airframe: self.cfg.airframe,
            gains: self.cfg.gains,
            physics,
            ..new.clone()
        };
        self.pending_cfg = waits.then_some(new);
        self.apply_pending_cfg();
        self.pending_cfg.is_some()
    }

    /// Rebuilds the helicopter with pending settings once disarmed on the ground.
    fn apply_pending_cfg(&mut self) {
        if self.armed || !self.heli.on_ground() {
            return;
        }
        let Some(cfg) = self.pending_cfg.take() else { return };
        let p = self.heli.true_state().pos_ned_m;
        let c = &cfg;
        self.heli = Helicopter::new(
            c.airframe,
            c.gains,
            c.physics,
            c.physics.seed,
            Vector3::new(p.x, p.y, 0.0),
        );
        self.cfg.airframe = cfg.airframe;
        self.cfg.gains = cfg.gains;
        self.cfg.physics = cfg.physics;
        self.reapply_failures();
        self.hold_here();
    }

    /// Moves the vehicle from its time to `now` (the world calls it every [`LOGIC_TICK`]);
    /// `missions` holds the stored mission and fence (a failsafe's Return plans around it).
    pub fn tick(&mut self, now: SimTime, missions: &MissionStore) -> Vec<VehicleEvent> {
        let mut events = Vec::new();
        let from = self.now;
        let now = now.max(from);
        self.now = now;
        // 1. outside input: stick loss, the stick target; the fence guard for this fence.
        let dt_s = now.saturating_since(from).as_secs_f64();
        self.external_step(now, dt_s, missions, &mut events);
        self.refresh_guard(missions);
        // 2. physics: guidance → control → actuators → wind → model, whole fixed steps;
        self.fly_physics(from, now, &mut events);
        //    then the reactions to injected failures (position estimate lost: land).
        self.failure_reactions(missions, now, &mut events);
        // 3. script: it judges the new state: items current and reached, ops done.
        let ops = self.advance_script(now);
        // 4. commander: mission finished, Takeoff → Hold, disarm after landing; traffic too
        //    close or a route to replan around it; a way out of a new zone flown.
        self.on_script_events(ops, &mut events);
        self.traffic_stage(now, missions, &mut events);
        self.airspace_tick(missions, now, &mut events);
        // 5. ground rules: no armed vehicle left on the ground (COM_DISARM_*).
        self.ground_rules(now, &mut events);
        // 6. failsafe detectors: offboard setpoints lost (the others after the battery).
        self.offboard_watch(missions, now, &mut events);
        // 7. bookkeeping: path error, battery (the rotor energy of this tick).
        self.max_cross_track_m = self.max_cross_track_m.max(self.cross_track_m());
        let energy_j = self.heli.take_energy_j();
        self.battery.drain(energy_j, dt_s, &self.cfg.battery);
        // 8. watchdogs: battery levels, data link, geofence → failsafes.
        self.watchdogs(missions, now, &mut events);
        // 9. settings that wait for the ground.
        self.apply_pending_cfg();
        events
    }

    /// Runs the physics from `from` to `to` with the directive of the moment (an external
    /// one limited by the fence guard); a controller failure disarms.
    fn fly_physics(&mut self, from: SimTime, to: SimTime, events: &mut Vec<VehicleEvent>) {
        let external = self.external_directive();
        let directive = match external {
            Some(d) if self.armed && self.script.is_empty() => self.guard_external(d, to, events),
            _ => directive_for(self.armed, &self.script, self.heli.on_ground(), &self.hold),
        };
        if let Err(e) = self.heli.advance(&directive, from, to) {
            events.push(VehicleEvent::Said(
                Severity::Critical,
                format!("Flight failure: {e}; disarming"),
            ));
            self.set_disarmed();
        }
    }

    /// Advances the script at `now`; when it ends in the air the vehicle hovers where it is.
    fn advance_script(&mut self, now: SimTime) -> Vec<OpEvent> {
        let mut ops = Vec::new();
        self.script.tick(now, &self.heli, &mut ops);
        if ops.contains(&OpEvent::Finished) {
            self.hold_here();
        }
        ops
    }

    /// Replaces whatever is being flown with `ops`, starting them at `now`.
    fn run_script(&mut self, ops: Vec<Op>, now: SimTime, events: &mut Vec<VehicleEvent>) {
        self.script = Script::new(ops);
        let ops = self.advance_script(now);
        self.on_script_events(ops, events);
    }

    /// Stops the script and hovers where the vehicle is (on the ground: stays there).
    fn hold_here(&mut self) {
        self.script = Script::default();
        let s = self.heli.sensed_state();
        self.hold = HoldPoint { pos_ned_m: s.pos_ned_m, yaw_rad: s.euler_rad().2 };
    }

    fn set_disarmed(&mut self) {
        self.armed = false;
        self.release_failsafe_mode();
        self.ground = commander::GroundWatch::default();
        self.script = Script::default();
    }

    /// The telemetry view of the vehicle now, with the mission progress from `missions`.
    pub fn snapshot<'a>(&'a self, missions: &'a MissionStore) -> Snapshot<'a> {
        Snapshot::new(self, missions)
    }

    /// Simulated time the vehicle has been ticked to.
    pub fn now(&self) -> SimTime {
        self.now
    }

    /// Whether the motors are armed.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// The flight mode.
    pub fn mode(&self) -> FlightMode {
        self.mode
    }

    /// Home (the origin of the NED frame).
    pub fn home(&self) -> GeoPoint {
        self.frame.origin()
    }

    /// The settings the vehicle flies with.
    pub fn config(&self) -> &VehicleConfig {
        &self.cfg
    }

    /// The closed-loop helicopter (true and sensed state, actuators, guidance progress).
    pub fn helicopter(&self) -> &Helicopter {
        &self.heli
    }

    /// The sensed (noisy) position telemetry reports, NED m from home.
    pub fn pos_ned_m(&self) -> Vector3<f64> {
        self.heli.sensed_state().pos_ned_m
    }

    /// The true position (not the noisy sensed one), NED m from home.
    pub fn true_pos_ned_m(&self) -> Vector3<f64> {
        self.heli.true_state().pos_ned_m
    }

    /// The largest path cross-track error seen so far, m.
    pub fn max_cross_track_m(&self) -> f64 {
        self.max_cross_track_m
    }

    /// Cross-track error of the path being followed, m (0 otherwise).
    fn cross_track_m(&self) -> f64 {
        match self.script.current() {
            Some(Op::Follow { .. }) => self.heli.progress().path.cross_track_m,
            _ => 0.0,
        }
    }

    /// MAV_LANDED_STATE as PX4 reports it.
    pub fn landed_state(&self) -> LandedState {
        let alt = -self.pos_ned_m().z;
        let on_ground = self.heli.on_ground();
        match self.script.current() {
            Some(Op::Land { .. }) if !on_ground => LandedState::Landing,
            Some(Op::Climb { .. }) if self.armed && alt < TAKING_OFF_BELOW_M => {
                LandedState::TakingOff
            }
            _ if on_ground => LandedState::OnGround,
            _ => LandedState::InAir,
        }
    }

    /// Mission progress as the vehicle knows it (the store decides NoMission).
    pub fn mission_state(&self) -> MissionState {
        self.mission_state
    }

    /// The battery.
    pub fn battery(&self) -> &Battery {
        &self.battery
    }
}

/// What the helicopter is told to do: motors off when disarmed, the script's op, else idle on
/// the ground or hover at the hold point.
fn directive_for<'a>(
    armed: bool,
    script: &'a Script,
    on_ground: bool,
    hold: &HoldPoint,
) -> Directive<'a> {
    if !armed {
        return Directive::MotorsOff;
    }
    if let Some(d) = script.directive() {
        return d;
    }
    if on_ground {
        Directive::Idle
    } else {
        Directive::HoldPosition { pos_ned_m: hold.pos_ned_m, yaw_rad: hold.yaw_rad }
    }
}
