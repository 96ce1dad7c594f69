//! The failsafe detectors of the battery, the data link and the geofence: a stage of
//! [`Vehicle::tick`] that decides *when* each cause is active and *which* action its parameter
//! asks for; src/vehicle/failsafe.rs decides what the action does.
//!
//! * Battery (BAT_LOW_THR, BAT_CRIT_THR, BAT_EMERGEN_THR, COM_LOW_BAT_ACT): each level reached
//!   while armed fires once, if it is worse than the level at arming (PX4); disarming clears.
//! * Data link (COM_DL_LOSS_T, NAV_DLL_ACT): armed, no HEARTBEAT from a ground station for
//!   COM_DL_LOSS_T once one was heard (PX4 starts the check at the first); not in Land (PX4).
//!   The link coming back clears the cause; the mode the failsafe chose stays.
//! * Geofence (GF_ACTION, GF_MAX_HOR_DIST, GF_MAX_VER_DIST, the uploaded zones): armed, in
//!   every mode, the sensed position (PX4 uses the estimate) beyond a limit from home, in an
//!   exclusion zone or outside every inclusion zone. It clears after [`GEOFENCE_CLEAR_S`]
//!   inside again.

use super::battery::BatteryLevel;
use super::failsafe::{FailsafeAction, FailsafeCause, failsafe_text};
use super::zones::{FenceZones, zone_containing_in};
use super::{FlightMode, Severity, Vehicle, VehicleEvent};
use crate::mission::store::MissionStore;
use crate::time::SimTime;

/// Time back inside the fence before a geofence breach clears, s (sensor noise at the
/// boundary does not fire the action again and again).
pub const GEOFENCE_CLEAR_S: f64 = 2.0;

/// What the detectors remember between ticks.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Watch {
    /// When a ground station HEARTBEAT was last heard (None: never; no data-link check).
    last_gcs_heartbeat: Option<SimTime>,
    /// Whether the vehicle was armed at the last tick.
    was_armed: bool,
    /// The battery level when it was armed (only worse levels act).
    level_at_arming: BatteryLevel,
    /// Since when the vehicle is inside the fence again during a breach.
    inside_since: Option<SimTime>,
    /// The stored fence in the local frame.
    zones: FenceZones,
}

const BATTERY_CAUSES: [(BatteryLevel, FailsafeCause); 3] = [
    (BatteryLevel::Low, FailsafeCause::BatteryLow),
    (BatteryLevel::Critical, FailsafeCause::BatteryCritical),
    (BatteryLevel::Emergency, FailsafeCause::BatteryEmergency),
];

impl Vehicle {
    /// A ground station (a HEARTBEAT with MAV_TYPE_GCS) was heard at `now`.
    pub fn heard_ground_station(&mut self, now: SimTime) {
        self.watch.last_gcs_heartbeat = Some(now);
    }

    /// Runs every detector at `now` (stage 6 of the tick).
    pub(super) fn watchdogs(
        &mut self,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) {
        if self.armed && !self.watch.was_armed {
            self.watch.level_at_arming = self.monitored_battery_level();
        }
        self.watch.was_armed = self.armed;
        self.watch_battery(missions, now, events);
        self.watch_data_link(missions, now, events);
        self.watch_geofence(missions, now, events);
    }

    fn watch_battery(
        &mut self,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) {
        if !self.armed {
            for (_, cause) in BATTERY_CAUSES {
                self.clear_failsafe(cause);
            }
            return;
        }
        let level = self.monitored_battery_level();
        for (at, cause) in BATTERY_CAUSES {
            if level < at || self.failsafe_active(cause) {
                continue;
            }
            let action = if at > self.watch.level_at_arming {
                self.cfg.failsafe.battery_action(at)
            } else {
                FailsafeAction::Warn
            };
            let text = battery_text(at, action);
            self.raise_failsafe(cause, action, &text, missions, now, events);
        }
    }

    fn watch_data_link(
        &mut self,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) {
        let Some(last) = self.watch.last_gcs_heartbeat else { return };
        let cause = FailsafeCause::DataLinkLost;
        let lost = now.saturating_since(last).as_secs_f64() >= self.cfg.failsafe.dl_loss_s;
        if !lost {
            if self.failsafe_active(cause) {
                self.clear_failsafe(cause);
                events.push(VehicleEvent::Said(Severity::Info, "Data link regained".into()));
            }
            return;
        }
        if !self.armed || self.mode == FlightMode::Land || self.failsafe_active(cause) {
            return;
        }
        let action = self.cfg.failsafe.data_link_action().unwrap_or(FailsafeAction::Warn);
        let text = failsafe_text("GCS connection loss", action);
        self.raise_failsafe(cause, action, &text, missions, now, events);
    }

    fn watch_geofence(
        &mut self,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) {
        let cause = FailsafeCause::GeofenceBreach;
        // Leaving a zone that a new fence put around the vehicle is the reaction already.
        let watching = self.armed && !self.escaping_zone();
        let breach = if watching { self.geofence_breach(missions) } else { None };
        let Some(what) = breach else {
            if self.failsafe_active(cause) {
                let since = *self.watch.inside_since.get_or_insert(now);
                if !self.armed || now.saturating_since(since).as_secs_f64() >= GEOFENCE_CLEAR_S {
                    self.clear_failsafe(cause);
                    self.watch.inside_since = None;
                }
            }
            return;
        };
        self.watch.inside_since = None;
        if self.failsafe_active(cause) {
            return;
        }
        let Some(action) = self.cfg.failsafe.geofence_action() else { return };
        let text = failsafe_text(&what, action);
        self.raise_failsafe(cause, action, &text, missions, now, events);
    }

    /// What is breached at the sensed position, in PX4's words (None: inside).
    fn geofence_breach(&mut self, missions: &MissionStore) -> Option<String> {
        let p = self.pos_ned_m();
        let fs = &self.cfg.failsafe;
        let hor_m = p.x.hypot(p.y);
        if let Some(max) = fs.gf_max_hor_m.filter(|max| hor_m > *max) {
            return Some(format!(
                "Geofence exceeded max horizontal distance by {:.1} m (GF_MAX_HOR_DIST {max} m)",
                hor_m - max
            ));
        }
        let up_m = -p.z;
        if let Some(max) = fs.gf_max_ver_m.filter(|max| up_m > *max) {
            return Some(format!(
                "Geofence exceeded max vertical distance by {:.1} m (GF_MAX_VER_DIST {max} m)",
                up_m - max
            ));
        }
        zone_containing_in(self.watch.zones.get(missions, &self.frame), p)
            .map(|zone| format!("Geofence breached: in {zone}"))
    }
}

/// PX4's battery texts: its warnings as they are, an action as "{level}: switching to ...".
fn battery_text(level: BatteryLevel, action: FailsafeAction) -> String {
    match (level, action) {
        (BatteryLevel::Low, _) | (BatteryLevel::Ok, _) => {
            "Low battery level, return advised".into()
        }
        (BatteryLevel::Critical, FailsafeAction::Warn) => "Critical battery level, land now".into(),
        (BatteryLevel::Emergency, FailsafeAction::Warn) => {
            "Emergency battery level, land immediately".into()
        }
        (BatteryLevel::Critical, a) => failsafe_text("Critical battery level", a),
        (BatteryLevel::Emergency, a) => failsafe_text("Emergency battery level", a),
    }
}
