//! Bad input from the network never stops the vehicle: random datagrams — garbage, valid frames
//! with flipped bytes, and well-formed messages with random fields — are decoded and handled by
//! the whole world, with time advancing, without a panic; the stored mission only ever changes
//! by a whole valid upload.

use hexpilot::geo::GeoPoint;
use hexpilot::mission::item::MissionKind;
use hexpilot::mission::store::MissionStore;
use hexpilot::params::ParamStore;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::{DecodeStats, Encoder, decode_datagram};
use hexpilot::protocol::command::command_long;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::SimDuration;
use hexpilot::world::outbound::LinkId;
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::*;
use proptest::prelude::*;

fn world() -> World {
    World::new(WorldConfig {
        own: MavId { system_id: 1, component_id: 1 },
        home: GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 },
        links: vec![LinkProfile::Normal, LinkProfile::Onboard],
        params: ParamStore::from_embedded().expect("params"),
        missions: MissionStore::new(),
    })
}

/// A well-formed message with random fields, of a kind the vehicle handles.
fn message(kind: u8, a: u32, b: f32, c: u16) -> MavMessage {
    let me = MavId { system_id: 1, component_id: (a % 3) as u8 };
    let cmd: MavCmd =
        num_traits::FromPrimitive::from_u32(a % 600).unwrap_or(MavCmd::MAV_CMD_NAV_WAYPOINT);
    let mt = [
        MavMissionType::MAV_MISSION_TYPE_MISSION,
        MavMissionType::MAV_MISSION_TYPE_FENCE,
        MavMissionType::MAV_MISSION_TYPE_RALLY,
    ][(a % 3) as usize];
    match kind % 6 {
        0 => command_long(cmd, me, [b, b * 2.0, f32::NAN, -b, b, f32::INFINITY, b]),
        1 => MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: c,
            target_system: 1,
            target_component: 1,
            mission_type: mt,
            opaque_id: a,
        }),
        2 => MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            param1: b,
            param2: b,
            param3: b,
            param4: b,
            x: a as i32,
            y: -(a as i32),
            z: b,
            seq: c % 8,
            command: cmd,
            target_system: 1,
            target_component: 1,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            current: 0,
            autocontinue: 1,
            mission_type: mt,
        }),
        3 => MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq: c,
            target_system: 1,
            target_component: 1,
            mission_type: mt,
        }),
        4 => MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: b,
            target_system: 1,
            target_component: 1,
            param_id: "MIS_TAKEOFF_ALT".into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }),
        _ => MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            target_system: 1,
            target_component: 1,
            mavtype: MavMissionResult::MAV_MISSION_UNSUPPORTED,
            mission_type: mt,
            opaque_id: 0,
        }),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn random_datagrams_never_panic(
        inputs in prop::collection::vec((any::<u8>(), any::<u32>(), any::<f32>(), any::<u16>(), prop::collection::vec(any::<u8>(), 0..80), any::<u8>()), 1..60)
    ) {
        let mut w = world();
        let mut enc = Encoder::new(MavId { system_id: 255, component_id: 190 });
        let mut stats = DecodeStats::default();
        let mut out = Vec::new();
        let before = w.missions().items(MissionKind::Mission).to_vec();
        for (kind, a, b, c, garbage, flip) in inputs {
            let mut bytes = enc.encode(&message(kind, a, b, c));
            match flip % 3 {
                0 => {}
                1 => {
                    let i = usize::from(flip) % bytes.len();
                    bytes[i] ^= 0x5A;
                }
                _ => bytes = garbage,
            }
            for d in decode_datagram(&bytes, &mut stats) {
                let now = w.now();
                w.handle(LinkId(u8::from(flip % 2 == 0)), d, now, &mut out);
            }
            let next = w.now() + SimDuration::from_millis(u64::from(c % 700));
            w.advance(next, &mut out);
            out.clear();
            let now_items = w.missions().items(MissionKind::Mission);
            // Either untouched, or replaced by a list that the store itself accepted.
            prop_assert!(now_items == before.as_slice() || now_items.iter().enumerate().all(|(i, it)| usize::from(it.seq) == i));
        }
    }
}
