//! The standard-modes messages (MAVLink's "Standard Modes" microservice, asked for by
//! QGroundControl 5 and MAVSDK 2+): AVAILABLE_MODES, one per mode on REQUEST_MESSAGE, and
//! CURRENT_MODE. Each mode is named as QGroundControl names it, carries its PX4 custom_mode and
//! the MAV_STANDARD_MODE it matches (PX4's mapping).

use crate::vehicle::{FlightMode, Snapshot};
use mavlink::dialects::common::{
    AVAILABLE_MODES_DATA, CURRENT_MODE_DATA, MavMessage, MavModeProperty, MavStandardMode,
};

/// The MAV_STANDARD_MODE of a mode (PX4's mapping; NON_STANDARD for the others).
pub fn standard_mode(mode: FlightMode) -> MavStandardMode {
    use MavStandardMode::*;
    match mode {
        FlightMode::Position => MAV_STANDARD_MODE_POSITION_HOLD,
        FlightMode::Orbit => MAV_STANDARD_MODE_ORBIT,
        FlightMode::Altitude => MAV_STANDARD_MODE_ALTITUDE_HOLD,
        FlightMode::Return => MAV_STANDARD_MODE_SAFE_RECOVERY,
        FlightMode::Mission => MAV_STANDARD_MODE_MISSION,
        FlightMode::Land => MAV_STANDARD_MODE_LAND,
        FlightMode::Takeoff => MAV_STANDARD_MODE_TAKEOFF,
        _ => MAV_STANDARD_MODE_NON_STANDARD,
    }
}

/// A mode's properties: Ready and Orbit cannot be selected by a mode change (Ready is the
/// disarmed idle, an orbit starts with DO_ORBIT); the AUTO modes are flagged AUTO_MODE.
fn properties(mode: FlightMode) -> MavModeProperty {
    let mut p = MavModeProperty::empty();
    if matches!(mode, FlightMode::Ready | FlightMode::Orbit) {
        p |= MavModeProperty::MAV_MODE_PROPERTY_NOT_USER_SELECTABLE;
    }
    if mode.px4_modes().0 == FlightMode::PX4_MAIN_AUTO || mode == FlightMode::Offboard {
        p |= MavModeProperty::MAV_MODE_PROPERTY_AUTO_MODE;
    }
    p
}

/// AVAILABLE_MODES for `index` (1-based, as REQUEST_MESSAGE param2), or every mode for 0;
/// None for an index past the last mode.
pub fn available_modes(index: u32) -> Option<Vec<MavMessage>> {
    let n = FlightMode::ALL.len();
    let one = |i: usize| {
        let mode = FlightMode::ALL[i];
        MavMessage::AVAILABLE_MODES(AVAILABLE_MODES_DATA {
            custom_mode: mode.px4_custom_mode(),
            properties: properties(mode),
            number_modes: n as u8,
            mode_index: (i + 1) as u8,
            standard_mode: standard_mode(mode),
            mode_name: mode.name().into(),
        })
    };
    match index as usize {
        0 => Some((0..n).map(one).collect()),
        i if i <= n => Some(vec![one(i - 1)]),
        _ => None,
    }
}

/// CURRENT_MODE: the mode flown (the intended one is the same: hexpilot changes mode at once).
pub fn current_mode(v: &Snapshot<'_>) -> MavMessage {
    let custom_mode = v.mode().px4_custom_mode();
    MavMessage::CURRENT_MODE(CURRENT_MODE_DATA {
        custom_mode,
        intended_custom_mode: custom_mode,
        standard_mode: standard_mode(v.mode()),
    })
}
