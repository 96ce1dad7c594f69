//! Modes flown from outside the vehicle (offboard setpoints, sticks, orbit): which of them
//! are supported, and the directive each one gives the helicopter while no script runs. The
//! directive is what the outside asked for; the limits of the helicopter (speed, tilt, climb)
//! still apply in guidance and control.

use super::{FlightMode, Vehicle};
use crate::guidance::Directive;
use crate::time::SimTime;

impl Vehicle {
    /// Whether `mode` (an external one) can be entered at all.
    pub(super) fn external_mode_supported(&self, mode: FlightMode) -> bool {
        matches!(mode, FlightMode::Offboard)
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
            FlightMode::Offboard => self.offboard_directive(),
            _ => None,
        }
    }
}
