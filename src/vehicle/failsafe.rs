//! One failsafe state machine for every cause (PX4's commander failsafes): a cause that becomes
//! active takes its action once, until it clears; the mode the action chose stays after the
//! cause clears, until a client changes mode (PX4). Each detector (link, sticks, offboard
//! setpoints, battery, geofence, position estimate, traffic) decides *when* a cause is active
//! and *which* action its parameter asks for; this module decides *what* an action does.
//!
//! Every failsafe and every injected failure is also kept as an [`Incident`] (simulated time,
//! place, text, action) for `hexpilot fly --report`; the log is bounded.

use super::battery::BatteryLevel;
use super::{FlightMode, Severity, Vehicle, VehicleEvent};
use crate::mission::store::MissionStore;
use crate::time::SimTime;
use nalgebra::Vector3;
use std::collections::VecDeque;

/// Most incidents kept; older ones are dropped first.
pub const MAX_INCIDENTS: usize = 1024;

/// What a failsafe does (the union of PX4's action parameters; each parameter maps its own
/// numbers onto these).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailsafeAction {
    /// Say so, change nothing.
    Warn,
    /// Hover where it is (Hold mode).
    Hold,
    /// Fly home around the zones and land (Return mode).
    Return,
    /// Land where it is (Land mode).
    Land,
    /// Flight termination: motors off at once, whatever the height (it falls).
    Terminate,
    /// Disarm at once (in the air: as Terminate).
    Disarm,
}

impl FailsafeAction {
    /// How severe the action is (PX4's failsafe framework order): a failsafe whose action is
    /// not more severe than the one in force only warns.
    pub fn severity(self) -> u8 {
        match self {
            FailsafeAction::Warn => 0,
            FailsafeAction::Hold => 1,
            FailsafeAction::Return => 2,
            FailsafeAction::Land => 3,
            FailsafeAction::Disarm => 4,
            FailsafeAction::Terminate => 5,
        }
    }

    /// A short readable name.
    pub fn name(self) -> &'static str {
        match self {
            FailsafeAction::Warn => "warning",
            FailsafeAction::Hold => "Hold",
            FailsafeAction::Return => "Return",
            FailsafeAction::Land => "Land",
            FailsafeAction::Terminate => "Terminate",
            FailsafeAction::Disarm => "Disarm",
        }
    }
}

/// The failsafe parameters (params/failsafe.toml), in SI units; the action parameters keep
/// PX4's numbers and are mapped by the functions below.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FailsafeConfig {
    /// NAV_DLL_ACT.
    pub nav_dll_act: i32,
    /// COM_DL_LOSS_T, s.
    pub dl_loss_s: f64,
    /// NAV_RCL_ACT.
    pub nav_rcl_act: i32,
    /// COM_RC_LOSS_T, s.
    pub rc_loss_s: f64,
    /// COM_OBL_RC_ACT.
    pub com_obl_rc_act: i32,
    /// COM_OF_LOSS_T, s.
    pub offboard_loss_s: f64,
    /// COM_LOW_BAT_ACT.
    pub com_low_bat_act: i32,
    /// GF_ACTION.
    pub gf_action: i32,
    /// GF_MAX_HOR_DIST, m (None: no limit).
    pub gf_max_hor_m: Option<f64>,
    /// GF_MAX_VER_DIST, m (None: no limit).
    pub gf_max_ver_m: Option<f64>,
}

impl FailsafeConfig {
    /// Reads the failsafe parameters through `get` (PX4's defaults where a name is missing).
    pub fn from_lookup(get: &dyn Fn(&str) -> Option<f64>) -> Self {
        let or = |n: &str, d: f64| get(n).unwrap_or(d);
        let int = |n: &str, d: f64| or(n, d) as i32;
        let limit = |n: &str| get(n).filter(|v| *v > 0.0);
        Self {
            nav_dll_act: int("NAV_DLL_ACT", 0.0),
            dl_loss_s: or("COM_DL_LOSS_T", 10.0),
            nav_rcl_act: int("NAV_RCL_ACT", 2.0),
            rc_loss_s: or("COM_RC_LOSS_T", 0.5),
            com_obl_rc_act: int("COM_OBL_RC_ACT", 0.0),
            offboard_loss_s: or("COM_OF_LOSS_T", 1.0),
            com_low_bat_act: int("COM_LOW_BAT_ACT", 0.0),
            gf_action: int("GF_ACTION", 2.0),
            gf_max_hor_m: limit("GF_MAX_HOR_DIST"),
            gf_max_ver_m: limit("GF_MAX_VER_DIST"),
        }
    }

    /// NAV_DLL_ACT / NAV_RCL_ACT as an action: 1 Hold, 2 Return, 3 Land, 5 Terminate,
    /// 6 Disarm; 0 (and any other number) disabled.
    pub fn link_loss_action(value: i32) -> Option<FailsafeAction> {
        match value {
            1 => Some(FailsafeAction::Hold),
            2 => Some(FailsafeAction::Return),
            3 => Some(FailsafeAction::Land),
            5 => Some(FailsafeAction::Terminate),
            6 => Some(FailsafeAction::Disarm),
            _ => None,
        }
    }

    /// The data link loss action (NAV_DLL_ACT), None when disabled.
    pub fn data_link_action(&self) -> Option<FailsafeAction> {
        Self::link_loss_action(self.nav_dll_act)
    }

    /// The manual control loss action (NAV_RCL_ACT), None when disabled.
    pub fn manual_control_action(&self) -> Option<FailsafeAction> {
        Self::link_loss_action(self.nav_rcl_act)
    }

    /// COM_LOW_BAT_ACT at a battery level, as PX4's failsafe framework maps it: Low only
    /// warns; Critical returns for 1 (deprecated Return) and 3, lands for 2; Emergency returns
    /// for 1, lands for 2 and 3; 0 (and any other number) warns at every level.
    pub fn battery_action(&self, level: BatteryLevel) -> FailsafeAction {
        match (level, self.com_low_bat_act) {
            (BatteryLevel::Critical, 1 | 3) | (BatteryLevel::Emergency, 1) => {
                FailsafeAction::Return
            }
            (BatteryLevel::Critical | BatteryLevel::Emergency, 2)
            | (BatteryLevel::Emergency, 3) => FailsafeAction::Land,
            _ => FailsafeAction::Warn,
        }
    }

    /// GF_ACTION as an action: 1 warning, 2 Hold, 3 Return, 4 Terminate, 5 Land; 0 none.
    pub fn geofence_action(&self) -> Option<FailsafeAction> {
        match self.gf_action {
            1 => Some(FailsafeAction::Warn),
            2 => Some(FailsafeAction::Hold),
            3 => Some(FailsafeAction::Return),
            4 => Some(FailsafeAction::Terminate),
            5 => Some(FailsafeAction::Land),
            _ => None,
        }
    }
}

/// Why a failsafe fired.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum FailsafeCause {
    /// No HEARTBEAT from any ground station for COM_DL_LOSS_T.
    DataLinkLost,
    /// No MANUAL_CONTROL for COM_RC_LOSS_T in a mode that needs it.
    ManualControlLost,
    /// No offboard setpoint for COM_OF_LOSS_T in Offboard.
    OffboardLost,
    /// Battery under BAT_LOW_THR.
    BatteryLow,
    /// Battery under BAT_CRIT_THR.
    BatteryCritical,
    /// Battery under BAT_EMERGEN_THR.
    BatteryEmergency,
    /// Outside an inclusion zone, inside an exclusion zone, or beyond GF_MAX_HOR/VER_DIST.
    GeofenceBreach,
    /// The position estimate is lost or wrong (GPS failure).
    PositionLost,
    /// An ADS-B target too close.
    Traffic,
}

impl FailsafeCause {
    /// A short readable name.
    pub fn name(self) -> &'static str {
        match self {
            FailsafeCause::DataLinkLost => "data link lost",
            FailsafeCause::ManualControlLost => "manual control lost",
            FailsafeCause::OffboardLost => "offboard setpoints lost",
            FailsafeCause::BatteryLow => "battery low",
            FailsafeCause::BatteryCritical => "battery critical",
            FailsafeCause::BatteryEmergency => "battery emergency",
            FailsafeCause::GeofenceBreach => "geofence breach",
            FailsafeCause::PositionLost => "position lost",
            FailsafeCause::Traffic => "traffic",
        }
    }
}

/// A failsafe or an injected failure, as `hexpilot fly --report` lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct Incident {
    /// When, simulated time.
    pub at: SimTime,
    /// Where (true position), NED m from home.
    pub pos_ned_m: Vector3<f64>,
    /// What happened, one line (the STATUSTEXT said).
    pub text: String,
    /// The failsafe's cause, if it was one.
    pub cause: Option<FailsafeCause>,
    /// The action taken, if any.
    pub action: Option<FailsafeAction>,
}

/// What STATUSTEXT says for a failsafe: `what` happened (PX4's wording, from the detector),
/// and for an action other than a warning the mode it switches to, as PX4's
/// "{cause}: switching to {action}".
pub fn failsafe_text(what: &str, action: FailsafeAction) -> String {
    match action {
        FailsafeAction::Warn => what.to_string(),
        _ => format!("{what}: switching to {}", action.name()),
    }
}

/// Which causes are active, the action in force, and the incident log.
#[derive(Debug, Clone, Default)]
pub struct Failsafes {
    active: Vec<FailsafeCause>,
    /// The action a failsafe took, until a client changes mode or the vehicle disarms.
    in_force: Option<FailsafeAction>,
    log: VecDeque<Incident>,
}

impl Failsafes {
    fn push(&mut self, incident: Incident) {
        if self.log.len() == MAX_INCIDENTS {
            self.log.pop_front();
        }
        self.log.push_back(incident);
    }
}

impl Vehicle {
    /// `cause` is active at `now`. The first time (until [`Vehicle::clear_failsafe`]) it says
    /// `text` (PX4's wording, chosen by the detector; see [`failsafe_text`]), takes `action`
    /// and logs the incident; later calls do nothing. Priorities as PX4's failsafe framework:
    /// while an action at least as severe is in force (a failsafe chose the mode and no client
    /// has changed it since), a new cause only warns ("Failsafe warning: ..."). Returns
    /// whether the cause was new (said and logged).
    pub fn raise_failsafe(
        &mut self,
        cause: FailsafeCause,
        action: FailsafeAction,
        text: &str,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) -> bool {
        if self.failsafes.active.contains(&cause) {
            return false;
        }
        self.failsafes.active.push(cause);
        self.failsafes.active.sort();
        let subsumed = self.armed
            && action != FailsafeAction::Warn
            && self.failsafes.in_force.is_some_and(|f| f.severity() >= action.severity());
        let (taken, said) = if subsumed {
            let kept = self.mode.name();
            let said = format!("Failsafe warning: {}; staying in {kept} (failsafe)", cause.name());
            (FailsafeAction::Warn, said)
        } else {
            (action, text.to_string())
        };
        let severity =
            if taken == FailsafeAction::Warn { Severity::Warning } else { Severity::Critical };
        events.push(VehicleEvent::Said(severity, said.clone()));
        self.failsafes.push(Incident {
            at: now,
            pos_ned_m: self.true_pos_ned_m(),
            text: said,
            cause: Some(cause),
            action: Some(taken),
        });
        if taken != FailsafeAction::Warn && self.armed {
            self.failsafes.in_force = Some(taken);
            self.take_failsafe_action(taken, missions, now, events);
        }
        true
    }

    /// `cause` is no longer active; the mode it chose stays (a client changes it).
    pub fn clear_failsafe(&mut self, cause: FailsafeCause) {
        self.failsafes.active.retain(|c| *c != cause);
    }

    /// The action a failsafe took and that still decides the mode, if any.
    pub fn failsafe_in_force(&self) -> Option<FailsafeAction> {
        self.failsafes.in_force
    }

    /// A client changed the mode, or the vehicle disarmed: no failsafe action is in force
    /// any more (the causes stay active until their detectors clear them).
    pub(super) fn release_failsafe_mode(&mut self) {
        self.failsafes.in_force = None;
    }

    /// Whether `cause` is active.
    pub fn failsafe_active(&self, cause: FailsafeCause) -> bool {
        self.failsafes.active.contains(&cause)
    }

    /// The causes active now, in a fixed order.
    pub fn active_failsafes(&self) -> &[FailsafeCause] {
        &self.failsafes.active
    }

    /// Logs an incident that is not a failsafe (an injected failure, a restored one).
    pub fn log_incident(&mut self, text: &str, now: SimTime) {
        let pos_ned_m = self.true_pos_ned_m();
        self.failsafes.push(Incident {
            at: now,
            pos_ned_m,
            text: text.to_string(),
            cause: None,
            action: None,
        });
    }

    /// Every incident kept, oldest first.
    pub fn incidents(&self) -> impl Iterator<Item = &Incident> {
        self.failsafes.log.iter()
    }

    /// What `action` does. On the ground, anything but a warning ends in disarming (there is
    /// nowhere to go); Return that cannot be planned lands instead.
    fn take_failsafe_action(
        &mut self,
        action: FailsafeAction,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) {
        if action == FailsafeAction::Warn || !self.armed {
            return;
        }
        let flying_it = !self.script.is_empty() || self.pending_plan().is_some();
        let same_mode = matches!(
            (action, self.mode),
            (FailsafeAction::Return, FlightMode::Return) | (FailsafeAction::Land, FlightMode::Land)
        );
        if same_mode && flying_it {
            return;
        }
        if self.mode == FlightMode::Mission {
            self.pause_mission();
        }
        let airborne = !self.heli.on_ground();
        match action {
            FailsafeAction::Warn => {}
            FailsafeAction::Hold => {
                self.hold_here();
                self.mode = FlightMode::Hold;
            }
            FailsafeAction::Return if airborne => {
                if let Err(reason) = self.start_return(missions, now, events) {
                    events.push(VehicleEvent::Said(
                        Severity::Critical,
                        format!("Return failed: {reason}; landing"),
                    ));
                    self.start_land(now, events);
                    self.mode = FlightMode::Land;
                } else {
                    self.mode = FlightMode::Return;
                }
            }
            FailsafeAction::Land | FailsafeAction::Return if airborne => {
                self.start_land(now, events);
                self.mode = FlightMode::Land;
            }
            FailsafeAction::Terminate | FailsafeAction::Disarm => {
                self.set_disarmed();
                events.push(VehicleEvent::Said(
                    Severity::Critical,
                    format!("Flight termination ({}): motors off", action.name()),
                ));
            }
            _ => {
                self.set_disarmed();
                events.push(VehicleEvent::Said(
                    Severity::Info,
                    "Disarmed (failsafe on the ground)".into(),
                ));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geo::GeoPoint;
    use crate::params::ParamStore;
    use crate::time::SimDuration;
    use crate::vehicle::LOGIC_TICK;
    use crate::vehicle::config::VehicleConfig;

    fn flying_vehicle(missions: &MissionStore) -> (Vehicle, SimTime) {
        let params = ParamStore::from_embedded().expect("embedded parameters");
        let home = GeoPoint { lat_deg: 47.397742, lon_deg: 8.545594, alt_amsl_m: 488.0 };
        let mut v = Vehicle::new(VehicleConfig::from_params(&params), home);
        v.takeoff(None, missions, SimTime::ZERO).expect("takeoff");
        v.arm(false, missions, SimTime::ZERO).expect("arm");
        let mut t = SimTime::ZERO;
        while t < SimTime::ZERO + SimDuration::from_secs(15) {
            t += LOGIC_TICK;
            v.tick(t, missions);
        }
        (v, t)
    }

    #[test]
    fn a_cause_acts_once_until_cleared_and_its_mode_stays() {
        let missions = MissionStore::new();
        let (mut v, t) = flying_vehicle(&missions);
        assert_eq!(v.mode(), FlightMode::Hold);
        let mut ev = Vec::new();
        let cause = FailsafeCause::DataLinkLost;
        assert!(v.raise_failsafe(cause, FailsafeAction::Land, "link lost", &missions, t, &mut ev));
        assert_eq!(v.mode(), FlightMode::Land);
        assert!(ev.contains(&VehicleEvent::Said(Severity::Critical, "link lost".into())));
        v.set_mode(FlightMode::Hold, &missions, t).expect("hold");
        assert!(!v.raise_failsafe(cause, FailsafeAction::Land, "again", &missions, t, &mut ev));
        assert_eq!(v.mode(), FlightMode::Hold, "an active cause does not act twice");
        v.clear_failsafe(cause);
        assert_eq!(v.mode(), FlightMode::Hold, "clearing changes no mode");
        assert!(v.raise_failsafe(cause, FailsafeAction::Hold, "lost again", &missions, t, &mut ev));
        assert_eq!(v.incidents().count(), 2);
        assert_eq!(v.incidents().next().map(|i| i.action), Some(Some(FailsafeAction::Land)));
    }

    #[test]
    fn terminate_cuts_the_motors_in_the_air() {
        let missions = MissionStore::new();
        let (mut v, t) = flying_vehicle(&missions);
        let mut ev = Vec::new();
        let cause = FailsafeCause::GeofenceBreach;
        v.raise_failsafe(cause, FailsafeAction::Terminate, "breach", &missions, t, &mut ev);
        assert!(!v.armed());
    }

    #[test]
    fn action_numbers_follow_px4() {
        assert_eq!(FailsafeConfig::link_loss_action(0), None);
        assert_eq!(FailsafeConfig::link_loss_action(2), Some(FailsafeAction::Return));
        assert_eq!(FailsafeConfig::link_loss_action(4), None);
        let cfg = FailsafeConfig::from_lookup(&|n| (n == "GF_ACTION").then_some(4.0));
        assert_eq!(cfg.geofence_action(), Some(FailsafeAction::Terminate));
        assert_eq!(cfg.gf_max_hor_m, None);
    }
}
