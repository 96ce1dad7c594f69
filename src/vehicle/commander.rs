//! Arming and mode changes (PX4's commander): pre-arm checks, what each mode does when it is
//! entered armed or disarmed, and the guided requests (takeoff, goto, speed, replanning after
//! the mission changed). MAVSDK arms then switches to Mission; QGroundControl switches to
//! Mission then arms; pymavlink sends MISSION_START. All three start the mission the moment the
//! vehicle is armed in Mission.
//!
//! Every request returns an [`Outcome`]: the events it caused, or a [`Refusal`] with the reason,
//! in which case nothing changed.

use super::VehicleEvent;
use super::script::ops::Op;
use super::zones::zone_containing;
use super::{FlightMode, LandedState, MissionState, Outcome, Refusal, Severity, Vehicle};
use crate::mission::item::MissionKind;
use crate::mission::store::MissionStore;
use crate::time::SimTime;
use nalgebra::Vector3;

impl Vehicle {
    /// Arms after the pre-arm checks (skipped when `force`); armed in Mission or Takeoff, that
    /// mode's flight starts at once.
    ///
    /// # Errors
    /// The failed check or why the mode's flight cannot start.
    pub fn arm(&mut self, force: bool, missions: &MissionStore, now: SimTime) -> Outcome {
        let mut events = Vec::new();
        if self.armed || self.arming_after_plan() {
            return Ok(events);
        }
        if !force
            && self.cfg.prearm_checks
            && let Some(reason) = self.prearm_failure(missions)
        {
            return Err(Refusal(format!("Arming denied: {reason}")));
        }
        if !force && let Some(reason) = self.sticks_missing(self.mode, now) {
            return Err(Refusal(format!("Arming denied: {reason}")));
        }
        self.armed = true;
        let started = match self.mode {
            FlightMode::Mission => self.start_mission(missions, now, &mut events),
            FlightMode::Takeoff => {
                let alt = self.pending_takeoff_alt_m.take().unwrap_or(self.cfg.takeoff_alt_m);
                self.start_takeoff(alt, missions, now, &mut events);
                Ok(())
            }
            _ => Ok(()),
        };
        if let Err(reason) = started {
            self.set_disarmed();
            return Err(Refusal(format!("Arming denied: {reason}")));
        }
        if self.arm_when_planned() {
            return Ok(events);
        }
        events.push(VehicleEvent::Said(Severity::Info, "Armed".into()));
        Ok(events)
    }

    /// Disarms; in the air only when `force`d (MAVSDK's kill), as PX4 does.
    ///
    /// # Errors
    /// Not landed and not forced.
    pub fn disarm(&mut self, force: bool) -> Outcome {
        if !self.armed {
            return Ok(Vec::new());
        }
        if self.landed_state() != LandedState::OnGround && !force {
            return Err(Refusal("Disarming denied: not landed; land first or force (kill)".into()));
        }
        self.set_disarmed();
        Ok(vec![VehicleEvent::Said(Severity::Info, "Disarmed".into())])
    }

    fn prearm_failure(&self, missions: &MissionStore) -> Option<String> {
        if !self.home().is_valid() {
            return Some("no valid home position; pass --home LAT,LON,ALT".into());
        }
        if let Some(why) = self.failure_prearm() {
            return Some(why);
        }
        let bat = &self.cfg.battery;
        if self.monitored_battery_level() != super::battery::BatteryLevel::Ok {
            let charge = self.monitored_remaining_frac().unwrap_or(0.0) * 100.0;
            let low = bat.low_frac * 100.0;
            return Some(format!(
                "Low battery level: {charge:.0}% at or under BAT_LOW_THR {low:.0}%; charge it"
            ));
        }
        if let Some(zone) = zone_containing(&self.frame, missions.fence(), self.pos_ned_m()) {
            return Some(format!("vehicle inside {zone}"));
        }
        None
    }

    /// Switches mode; the next heartbeat already shows it. Armed, the mode's flight starts.
    ///
    /// # Errors
    /// Why the mode's flight cannot start (the mode stays as it was).
    pub fn set_mode(&mut self, mode: FlightMode, missions: &MissionStore, now: SimTime) -> Outcome {
        let mut events = Vec::new();
        if mode.is_external() && !self.external_mode_supported(mode) {
            return Err(Refusal(format!(
                "{} mode not supported; use Position, Altitude, Stabilized, Offboard, Hold, Mission, Return, Land or Takeoff",
                mode.name()
            )));
        }
        if let Some(reason) = self.external_entry_refusal(mode, now) {
            return Err(Refusal(format!("{} refused: {reason}", mode.name())));
        }
        let planned = !self.script.is_empty() || self.pending_plan().is_some();
        if mode == self.mode && (mode != FlightMode::Mission || planned) {
            return Ok(events);
        }
        self.external_entry(mode, now).map_err(Refusal)?;
        if self.armed
            && let Err(reason) = self.enter_armed(mode, missions, now, &mut events)
        {
            return Err(Refusal(format!("{} refused: {reason}", mode.name())));
        }
        if self.mode == FlightMode::Mission && mode != FlightMode::Mission {
            self.pause_mission();
        }
        self.mode = mode;
        self.release_failsafe_mode();
        Ok(events)
    }

    /// What entering `mode` does while armed.
    fn enter_armed(
        &mut self,
        mode: FlightMode,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) -> Result<(), String> {
        let airborne = !self.heli.on_ground();
        match mode {
            FlightMode::Mission => self.start_mission(missions, now, events),
            FlightMode::Takeoff => {
                let alt = self.pending_takeoff_alt_m.take().unwrap_or(self.cfg.takeoff_alt_m);
                self.start_takeoff(alt, missions, now, events);
                Ok(())
            }
            FlightMode::Return if airborne => self.start_return(missions, now, events),
            FlightMode::Land if airborne => {
                self.start_land(now, events);
                Ok(())
            }
            _ => {
                self.hold_here();
                Ok(())
            }
        }
    }

    pub(super) fn pause_mission(&mut self) {
        if self.mission_state == MissionState::Active {
            self.mission_state = MissionState::Paused;
        }
    }

    /// Takes off to `alt_amsl_m` (None: MIS_TAKEOFF_ALT above home). Disarmed, it selects
    /// Takeoff so that arming takes off (QGroundControl's order).
    ///
    /// # Errors
    /// A target not above home, or already flying.
    pub fn takeoff(
        &mut self,
        alt_amsl_m: Option<f64>,
        missions: &MissionStore,
        now: SimTime,
    ) -> Outcome {
        let alt = match alt_amsl_m {
            Some(amsl) => amsl - self.home().alt_amsl_m,
            None => self.cfg.takeoff_alt_m,
        };
        if !(alt.is_finite() && alt > 0.5) {
            return Err(Refusal(format!(
                "Takeoff refused: altitude {alt:.1} m above home is not positive"
            )));
        }
        if !self.heli.on_ground() {
            return Err(Refusal("Takeoff refused: already flying".into()));
        }
        self.pending_takeoff_alt_m = Some(alt);
        let outcome = self.set_mode(FlightMode::Takeoff, missions, now);
        if outcome.is_err() {
            self.pending_takeoff_alt_m = None;
        }
        outcome
    }

    /// Flies to (`lat_lon_deg`, `alt_amsl_m`) (None: where it is) and holds there (goto).
    ///
    /// # Errors
    /// Not flying, or no way there around the fence.
    pub fn reposition(
        &mut self,
        lat_lon_deg: Option<(f64, f64)>,
        alt_amsl_m: Option<f64>,
        missions: &MissionStore,
        now: SimTime,
    ) -> Outcome {
        if !self.armed || self.heli.on_ground() {
            return Err(Refusal("Reposition refused: not flying; take off first".into()));
        }
        let here = self.pos_ned_m();
        let (n, e) = match lat_lon_deg {
            Some((lat, lon)) => self.frame.to_ne_m(lat, lon),
            None => (here.x, here.y),
        };
        let down = alt_amsl_m.map_or(here.z, |amsl| self.home().alt_amsl_m - amsl);
        let mut events = Vec::new();
        if let Err(reason) = self.start_goto(Vector3::new(n, e, down), missions, now, &mut events) {
            return Err(Refusal(format!("Reposition refused: {reason}")));
        }
        if self.mode == FlightMode::Mission {
            self.pause_mission();
        }
        self.mode = FlightMode::Hold;
        Ok(events)
    }

    /// Sets the cruise speed to `speed_mps` and replans a mission being flown.
    ///
    /// # Errors
    /// A speed above HEX_VS_MAX.
    pub fn change_speed(
        &mut self,
        speed_mps: f64,
        missions: &MissionStore,
        now: SimTime,
    ) -> Outcome {
        let max = self.cfg.planner.straight_max_mps;
        if speed_mps > max {
            return Err(Refusal(format!(
                "Speed {speed_mps} m/s refused: above HEX_VS_MAX {max} m/s"
            )));
        }
        self.speed_override_mps = Some(speed_mps);
        Ok(self.replan(missions, now))
    }

    /// The stored mission was replaced or cleared: forget a finished run of a cleared mission
    /// and replan the one being flown.
    pub fn mission_changed(&mut self, missions: &MissionStore, now: SimTime) -> Vec<VehicleEvent> {
        if missions.count(MissionKind::Mission) == 0 {
            self.mission_state = MissionState::NotStarted;
        }
        self.replan(missions, now)
    }

    /// Replans the running mission from the store's current item (after set-current, a new
    /// upload or a speed change); a failure holds where the vehicle is.
    pub fn replan(&mut self, missions: &MissionStore, now: SimTime) -> Vec<VehicleEvent> {
        let mut events = Vec::new();
        if self.mode != FlightMode::Mission || !self.armed || self.heli.on_ground() {
            return events;
        }
        if let Err(reason) = self.start_mission(missions, now, &mut events) {
            self.hold_here();
            self.mode = FlightMode::Hold;
            events.push(VehicleEvent::Said(
                Severity::Critical,
                format!("Replan failed, holding: {reason}"),
            ));
        }
        events
    }
}

/// Height above home above which the vehicle counts as having flown since arming, m.
const FLOWN_ABOVE_M: f64 = 1.0;

/// Height above home under which an armed vehicle counts as sitting on the ground, m.
const ON_GROUND_BELOW_M: f64 = 0.5;

/// What the ground rules remember between ticks.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GroundWatch {
    /// Whether the vehicle has been above [`FLOWN_ABOVE_M`] since it was armed.
    flown: bool,
    /// Since when it sits armed on the ground without taking off.
    since: Option<SimTime>,
}

impl Vehicle {
    /// PX4's ground rules, checked every tick while armed:
    /// * touching the ground outside a landing (the script flies anything but a Land, its
    ///   disarm or a climb away from the ground) after having flown is a failure: the
    ///   vehicle stays down, disarms and says so;
    /// * taking off is a climb op of the script, or in Offboard a target that climbs
    ///   (`Vehicle::offboard_climbing`);
    /// * armed on the ground and not taking off, it disarms after COM_DISARM_PRFLT if it has
    ///   not flown since arming, after COM_DISARM_LAND if it has (touchdown in Hold, Return,
    ///   a mission) or when Land is the mode. A script's own Land/disarm ops do their part.
    pub(super) fn ground_rules(&mut self, now: SimTime, events: &mut Vec<VehicleEvent>) {
        if !self.armed {
            return;
        }
        let alt_m = -self.true_pos_ned_m().z;
        if alt_m > FLOWN_ABOVE_M {
            self.ground.flown = true;
        }
        let op = self.script.current();
        let landing = matches!(op, Some(Op::Land { .. } | Op::Disarm { .. }));
        let taking_off = matches!(op, Some(Op::Climb { target_ned_m, .. })
            if -target_ned_m.z > alt_m + 0.2)
            || self.sticks_climbing(now)
            || self.offboard_climbing(alt_m);
        if alt_m > ON_GROUND_BELOW_M || landing || taking_off {
            self.ground.since = None;
            return;
        }
        if self.ground.flown && op.is_some() && self.heli.on_ground() {
            let what =
                if self.mode == FlightMode::Mission { "a landing item" } else { "a landing" };
            self.set_disarmed();
            self.pause_mission();
            events.push(VehicleEvent::Said(
                Severity::Critical,
                format!(
                    "Failure: touched the ground outside {what} ({} mode); landed and disarmed",
                    self.mode.name()
                ),
            ));
            return;
        }
        let since = *self.ground.since.get_or_insert(now);
        let after_land = self.ground.flown || self.mode == FlightMode::Land;
        let (limit_s, name) = if after_land {
            (self.cfg.disarm_after_land_s, "COM_DISARM_LAND")
        } else {
            (self.cfg.disarm_preflight_s, "COM_DISARM_PRFLT")
        };
        let enabled = if after_land { limit_s >= 0.0 } else { limit_s > 0.0 };
        if enabled && now.saturating_since(since).as_secs_f64() >= limit_s {
            let why = if after_land { "after landing" } else { "on the ground without taking off" };
            self.set_disarmed();
            events.push(VehicleEvent::Said(
                Severity::Info,
                format!("Disarmed {why} for {limit_s} s ({name})"),
            ));
        }
    }
}
