//! MAVLink message building and item conversion for the mission service: every reply is built
//! here with every field set explicitly (the generated `Default` is not zero for enums and
//! flags), addressed to the peer it answers.
// Legacy MISSION_ITEM / MISSION_REQUEST / MISSION_SET_CURRENT are deprecated in common.xml but
// pymavlink scripts and MAVSDK still use them (spec §4.1, §4.6).
#![allow(deprecated)]

use super::MavId;
use super::convert::{int_xy_to_legacy, legacy_xy_to_int};
use crate::mission::item::{MissionItem, MissionKind, frame};
use mavlink::dialects::common::{
    MISSION_ACK_DATA, MISSION_COUNT_DATA, MISSION_ITEM_DATA, MISSION_ITEM_INT_DATA,
    MISSION_REQUEST_DATA, MISSION_REQUEST_INT_DATA, MavCmd, MavFrame, MavMessage, MavMissionResult,
    MavMissionType,
};
use mavlink::{MavlinkVersion, MessageData};

/// The wire MAV_MISSION_TYPE for `kind`.
pub fn wire_type(kind: MissionKind) -> MavMissionType {
    match kind {
        MissionKind::Mission => MavMissionType::MAV_MISSION_TYPE_MISSION,
        MissionKind::Fence => MavMissionType::MAV_MISSION_TYPE_FENCE,
        MissionKind::Rally => MavMissionType::MAV_MISSION_TYPE_RALLY,
    }
}

/// The list kind of a wire MAV_MISSION_TYPE (`None` for ALL).
pub fn kind_of(t: MavMissionType) -> Option<MissionKind> {
    MissionKind::from_u8(t as u8)
}

/// MISSION_ACK to `to`.
pub fn ack(to: MavId, result: MavMissionResult, mission_type: MavMissionType) -> MavMessage {
    MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system: to.system_id,
        target_component: to.component_id,
        mavtype: result,
        mission_type,
        opaque_id: 0,
    })
}

/// MISSION_COUNT to `to` (opaque_id 0: not supported).
pub fn count(to: MavId, count: u16, kind: MissionKind) -> MavMessage {
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count,
        target_system: to.system_id,
        target_component: to.component_id,
        mission_type: wire_type(kind),
        opaque_id: 0,
    })
}

/// MISSION_REQUEST_INT (or legacy MISSION_REQUEST when `int_mode` is false) for `seq`.
pub fn request(to: MavId, seq: u16, kind: MissionKind, int_mode: bool) -> MavMessage {
    let (target_system, target_component, mission_type) =
        (to.system_id, to.component_id, wire_type(kind));
    if int_mode {
        MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system,
            target_component,
            mission_type,
        })
    } else {
        MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
            seq,
            target_system,
            target_component,
            mission_type,
        })
    }
}

/// The stored item for a received MISSION_ITEM_INT.
pub fn from_int(d: &MISSION_ITEM_INT_DATA, kind: MissionKind) -> MissionItem {
    MissionItem {
        seq: d.seq,
        frame: d.frame as u8,
        command: d.command as u16,
        current: d.current != 0,
        autocontinue: d.autocontinue != 0,
        param1: d.param1,
        param2: d.param2,
        param3: d.param3,
        param4: d.param4,
        x: d.x,
        y: d.y,
        z: d.z,
        kind,
    }
}

/// The stored item for a received legacy MISSION_ITEM (x/y float degrees for global frames).
/// A non-finite latitude/longitude becomes `i32::MAX`, which validation refuses as out of
/// range instead of silently storing 0.
pub fn from_legacy(d: &MISSION_ITEM_DATA, kind: MissionKind) -> MissionItem {
    let fr = d.frame as u8;
    let global = frame::is_global(fr);
    let xy = |v: f32| {
        if global && !v.is_finite() { i32::MAX } else { legacy_xy_to_int(v, global) }
    };
    MissionItem {
        seq: d.seq,
        frame: fr,
        command: d.command as u16,
        current: d.current != 0,
        autocontinue: d.autocontinue != 0,
        param1: d.param1,
        param2: d.param2,
        param3: d.param3,
        param4: d.param4,
        x: xy(d.x),
        y: xy(d.y),
        z: d.z,
        kind,
    }
}

/// The wire command and frame for a stored item, or `None` if either number is unknown to
/// the dialect (only possible for a hand-edited state file).
fn wire_cmd_frame(command: u16, fr: u8) -> Option<(MavCmd, MavFrame)> {
    // The dialect has no u16 → enum conversion in its public API; decode a MISSION_ITEM_INT
    // payload carrying the numbers instead (command at byte 30, frame at byte 34).
    let mut payload = [0u8; MISSION_ITEM_INT_DATA::ENCODED_LEN];
    payload[30..32].copy_from_slice(&command.to_le_bytes());
    payload[34] = fr;
    let d = MISSION_ITEM_INT_DATA::deser(MavlinkVersion::V2, &payload).ok()?;
    Some((d.command, d.frame))
}

/// MISSION_ITEM_INT (or legacy MISSION_ITEM when `int_mode` is false) for a stored item.
/// `None` if the item's command or frame is not in the dialect.
pub fn item_reply(
    to: MavId,
    it: &MissionItem,
    current: bool,
    int_mode: bool,
) -> Option<MavMessage> {
    let (command, fr) = wire_cmd_frame(it.command, it.frame)?;
    let (target_system, target_component) = (to.system_id, to.component_id);
    let mission_type = wire_type(it.kind);
    let current = u8::from(current);
    let autocontinue = u8::from(it.autocontinue);
    let (param1, param2, param3, param4, z) = (it.param1, it.param2, it.param3, it.param4, it.z);
    Some(if int_mode {
        MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            param1,
            param2,
            param3,
            param4,
            x: it.x,
            y: it.y,
            z,
            seq: it.seq,
            command,
            target_system,
            target_component,
            frame: fr,
            current,
            autocontinue,
            mission_type,
        })
    } else {
        let global = frame::is_global(it.frame);
        MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
            param1,
            param2,
            param3,
            param4,
            x: int_xy_to_legacy(it.x, global),
            y: int_xy_to_legacy(it.y, global),
            z,
            seq: it.seq,
            command,
            target_system,
            target_component,
            frame: fr,
            current,
            autocontinue,
            mission_type,
        })
    })
}
