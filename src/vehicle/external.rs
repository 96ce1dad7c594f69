//! Modes flown from outside the vehicle (offboard setpoints, sticks, orbit): which of them
//! are supported, and the directive each one gives the helicopter while no script runs. The
//! directive is what the outside asked for; the limits of the helicopter (speed, tilt, climb)
//! still apply in guidance and control.

use super::{FlightMode, Vehicle, VehicleEvent};
use crate::guidance::Directive;
use crate::mission::store::MissionStore;
use crate::time::SimTime;

impl Vehicle {
    /// Whether `mode` (an external one) can be entered at all.
    pub(super) fn external_mode_supported(&self, mode: FlightMode) -> bool {
        matches!(
            mode,
            FlightMode::Position
                | FlightMode::Orbit
                | FlightMode::Offboard
                | FlightMode::Altitude
                | FlightMode::Stabilized
                | FlightMode::Manual
        )
    }

    /// Why a supported external `mode` cannot be entered now, if so: a stick mode without
    /// stick input; Orbit other than through DO_ORBIT.
    pub(super) fn external_entry_refusal(&self, mode: FlightMode, now: SimTime) -> Option<String> {
        if mode == FlightMode::Orbit && self.mode != FlightMode::Orbit {
            return Some("an orbit starts with DO_ORBIT (MAVSDK's do_orbit)".into());
        }
        self.sticks_missing(mode, now)
    }

    /// The external modes' part of a tick ending at `now` (`dt_s` long), before the physics:
    /// the manual control loss detector, the Position mode target and the attitude stick
    /// modes' directive.
    pub(super) fn external_step(
        &mut self,
        now: SimTime,
        dt_s: f64,
        missions: &MissionStore,
        events: &mut Vec<VehicleEvent>,
    ) {
        self.watch_manual_input(now, missions, events);
        self.position_step(now, dt_s);
        self.attitude_modes_step(now, dt_s);
    }

    /// Why `mode` (an external one) cannot be entered at `now`, if it cannot.
    pub(super) fn external_entry(&self, mode: FlightMode, now: SimTime) -> Result<(), String> {
        match mode {
            FlightMode::Offboard => self.offboard_entry(now),
            _ => Ok(()),
        }
    }

    /// The directive for the external mode being flown, or None (no external mode, or nothing
    /// asked yet: the vehicle holds).
    pub(super) fn external_directive(&self) -> Option<Directive<'static>> {
        match self.mode {
            FlightMode::Position => self.position_directive(),
            FlightMode::Orbit => self.orbit_directive(),
            FlightMode::Altitude | FlightMode::Stabilized | FlightMode::Manual => {
                self.attitude_modes_directive()
            }
            FlightMode::Offboard => self.offboard_directive(),
            _ => None,
        }
    }
}
