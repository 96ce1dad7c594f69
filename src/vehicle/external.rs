//! Modes flown from outside the vehicle (offboard setpoints, sticks, orbit): which of them
//! are supported, and the directive each one gives the helicopter while no script runs. The
//! directive is what the outside asked for; the limits of the helicopter (speed, tilt, climb)
//! still apply in guidance and control.

use super::{FlightMode, Vehicle};
use crate::guidance::Directive;

impl Vehicle {
    /// Whether `mode` (an external one) can be entered at all.
    pub(super) fn external_mode_supported(&self, mode: FlightMode) -> bool {
        let _ = mode;
        false
    }

    /// The directive for the external mode being flown, or None (no external mode, or nothing
    /// asked yet: the vehicle holds).
    pub(super) fn external_directive(&self) -> Option<Directive<'static>> {
        None
    }
}
