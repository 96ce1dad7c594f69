//! Helpers shared by the test modules.

use hexpilot::geo::{GeoPoint, LocalFrame};
use mavlink::dialects::common::{MISSION_ITEM_INT_DATA, MavCmd, MavFrame, MavMissionType};
use nalgebra::Vector3;

/// A NAV_WAYPOINT at 40 m above `home`, `north_m`/`east_m` from it, addressed to system 1.
pub fn waypoint_40m(home: GeoPoint, seq: u16, north_m: f64, east_m: f64) -> MISSION_ITEM_INT_DATA {
    let g = LocalFrame::new(home).to_geo(Vector3::new(north_m, east_m, -40.0));
    MISSION_ITEM_INT_DATA {
        param1: 0.0,
        param2: 0.0,
        param3: 0.0,
        param4: f32::NAN,
        x: (g.lat_deg * 1e7).round() as i32,
        y: (g.lon_deg * 1e7).round() as i32,
        z: 40.0,
        seq,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        target_system: 1,
        target_component: 1,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        current: u8::from(seq == 0),
        autocontinue: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    }
}

/// MANUAL_CONTROL with centred sticks (z 500: hold altitude) for system `target`.
pub fn centred_sticks(target: u8) -> mavlink::dialects::common::MavMessage {
    use mavlink::dialects::common::{MANUAL_CONTROL_DATA, MavMessage};
    MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
        x: 0,
        y: 0,
        z: 500,
        r: 0,
        buttons: 0,
        target,
        buttons2: 0,
        enabled_extensions: 0,
        s: 0,
        t: 0,
        aux1: 0,
        aux2: 0,
        aux3: 0,
        aux4: 0,
        aux5: 0,
        aux6: 0,
    })
}
