//! The command ACK matrix, driven through `World` as a sans-IO state machine: one ACK per
//! command, from component 1, addressed to the sender; NaN parameters mean "keep current";
//! target component 0 or 1 is this vehicle; unknown commands get UNSUPPORTED at once.

#![expect(deprecated, reason = "clients still send the legacy request commands tested here")]

use hexpilot::geo::GeoPoint;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::Decoded;
use hexpilot::protocol::command::command_long;
use hexpilot::telemetry::encode::heartbeat;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::SimTime;
use hexpilot::vehicle::FlightMode;
use hexpilot::world::outbound::{Dest, LinkId, Outbound, Payload};
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::*;

const GCS: MavId = MavId { system_id: 245, component_id: 190 };
const LINK: LinkId = LinkId(0);

fn world() -> World {
    World::new(WorldConfig {
        own: MavId { system_id: 1, component_id: 1 },
        home: GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 },
        links: vec![LinkProfile::Normal, LinkProfile::Onboard],
        params: hexpilot::params::ParamStore::from_embedded().expect("embedded params"),
        missions: hexpilot::mission::store::MissionStore::new(),
    })
}

fn long(command: MavCmd, target_component: u8, p: [f32; 7]) -> Decoded {
    let target = MavId { system_id: 1, component_id: target_component };
    Decoded::Message { from: GCS, msg: Box::new(command_long(command, target, p)) }
}

fn send(w: &mut World, d: Decoded) -> Vec<Outbound> {
    let mut out = Vec::new();
    w.handle(LINK, d, SimTime(1_000_000), &mut out);
    out
}

/// The single COMMAND_ACK in `out`, checking it goes back to the sender.
fn the_ack(out: &[Outbound]) -> COMMAND_ACK_DATA {
    let acks: Vec<_> = out
        .iter()
        .filter_map(|o| match (&o.dest, &o.payload) {
            (Dest::Peer(LINK, to), Payload::Msg(MavMessage::COMMAND_ACK(a))) => {
                assert_eq!(*to, GCS, "ACK must go to the sender");
                Some(a.clone())
            }
            _ => None,
        })
        .collect();
    assert_eq!(acks.len(), 1, "exactly one ACK expected, got {out:?}");
    assert_eq!((acks[0].target_system, acks[0].target_component), (245, 190));
    acks[0].clone()
}

const NAN7: [f32; 7] = [f32::NAN; 7];

fn with(p1: f32, rest: [f32; 6]) -> [f32; 7] {
    [p1, rest[0], rest[1], rest[2], rest[3], rest[4], rest[5]]
}

#[test]
fn request_message_answers_autopilot_version_with_mission_int() {
    let mut w = world();
    for tc in [0, 1] {
        let out =
            send(&mut w, long(MavCmd::MAV_CMD_REQUEST_MESSAGE, tc, with(148.0, [f32::NAN; 6])));
        assert_eq!(the_ack(&out).result, MavResult::MAV_RESULT_ACCEPTED);
        let caps = out.iter().find_map(|o| match &o.payload {
            Payload::Msg(MavMessage::AUTOPILOT_VERSION(v)) => Some(v.capabilities),
            _ => None,
        });
        let caps = caps.expect("AUTOPILOT_VERSION after the ACK");
        assert!(caps.contains(MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_INT));
        assert!(caps.contains(MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_FENCE));
        assert!(!caps.contains(MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_FTP));
    }
}

#[test]
fn other_components_are_ignored_and_unknown_requests_unsupported() {
    let mut w = world();
    assert!(
        send(&mut w, long(MavCmd::MAV_CMD_REQUEST_MESSAGE, 50, with(148.0, [0.0; 6]))).is_empty()
    );
    let out = send(&mut w, long(MavCmd::MAV_CMD_REQUEST_MESSAGE, 1, with(397.0, [0.0; 6])));
    assert_eq!(the_ack(&out).result, MavResult::MAV_RESULT_UNSUPPORTED);
    let out = send(&mut w, long(MavCmd::MAV_CMD_DO_SET_ROI_LOCATION, 1, NAN7));
    assert_eq!(the_ack(&out).result, MavResult::MAV_RESULT_UNSUPPORTED);
}

#[test]
fn legacy_request_commands_answer_their_messages() {
    let mut w = world();
    for (cmd, want) in [
        (MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 148u32),
        (MavCmd::MAV_CMD_GET_HOME_POSITION, 242),
    ] {
        let out = send(&mut w, long(cmd, 1, with(1.0, [0.0; 6])));
        assert_eq!(the_ack(&out).result, MavResult::MAV_RESULT_ACCEPTED);
        assert!(out.iter().any(
            |o| matches!(&o.payload, Payload::Msg(m) if mavlink::Message::message_id(m) == want)
        ));
    }
}

#[test]
fn nan_parameters_are_refused_where_a_value_is_needed() {
    let mut w = world();
    let out =
        send(&mut w, long(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, 1, with(33.0, [f32::NAN; 6])));
    assert_eq!(the_ack(&out).result, MavResult::MAV_RESULT_DENIED);
    let out = send(&mut w, long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1, NAN7));
    assert_eq!(the_ack(&out).result, MavResult::MAV_RESULT_DENIED);
    assert!(!w.snapshot().armed());
}

#[test]
fn message_interval_set_and_get() {
    let mut w = world();
    let out = send(
        &mut w,
        long(
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            1,
            with(245.0, [200_000.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ),
    );
    assert_eq!(the_ack(&out).result, MavResult::MAV_RESULT_ACCEPTED);
    let out = send(&mut w, long(MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL, 1, with(245.0, [0.0; 6])));
    let iv = out.iter().find_map(|o| match &o.payload {
        Payload::Msg(MavMessage::MESSAGE_INTERVAL(m)) => Some(m.interval_us),
        _ => None,
    });
    assert_eq!(iv, Some(200_000));
    let out = send(
        &mut w,
        long(
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            1,
            with(9999.0, [1000.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ),
    );
    assert_eq!(the_ack(&out).result, MavResult::MAV_RESULT_UNSUPPORTED);
}

#[test]
fn arm_is_idempotent_and_shows_in_the_heartbeat() {
    let mut w = world();
    for _ in 0..2 {
        // MAVSDK retries byte-identical copies: each gets the same ACK.
        let out =
            send(&mut w, long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1, with(1.0, [f32::NAN; 6])));
        assert_eq!(the_ack(&out).result, MavResult::MAV_RESULT_ACCEPTED);
    }
    let MavMessage::HEARTBEAT(h) = heartbeat(&w.snapshot()) else { panic!("heartbeat") };
    assert!(h.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
    let out = send(&mut w, long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1, with(0.0, [f32::NAN; 6])));
    assert_eq!(the_ack(&out).result, MavResult::MAV_RESULT_ACCEPTED);
    assert!(!w.snapshot().armed());
}

#[test]
fn do_set_mode_armed_bit_is_not_an_arm_request() {
    let mut w = world();
    let out = send(
        &mut w,
        long(
            MavCmd::MAV_CMD_DO_SET_MODE,
            1,
            with(129.0, [4.0, 5.0, f32::NAN, f32::NAN, f32::NAN, f32::NAN]),
        ),
    );
    assert_eq!(the_ack(&out).result, MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(w.snapshot().mode(), FlightMode::Return);
    assert!(!w.snapshot().armed());
    let out = send(
        &mut w,
        long(
            MavCmd::MAV_CMD_DO_SET_MODE,
            1,
            with(1.0, [3.0, 0.0, f32::NAN, f32::NAN, f32::NAN, f32::NAN]),
        ),
    );
    assert_eq!(the_ack(&out).result, MavResult::MAV_RESULT_DENIED);
    assert!(out.iter().any(|o| matches!(&o.payload, Payload::Msg(MavMessage::STATUSTEXT(_)))));
}

#[test]
fn set_mode_message_changes_the_next_heartbeat_without_an_ack() {
    let mut w = world();
    let out = send(
        &mut w,
        Decoded::Message {
            from: GCS,
            msg: Box::new(MavMessage::SET_MODE(SET_MODE_DATA {
                custom_mode: FlightMode::Land.px4_custom_mode(),
                target_system: 1,
                base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            })),
        },
    );
    assert!(out.iter().all(|o| !matches!(&o.payload, Payload::Msg(MavMessage::COMMAND_ACK(_)))));
    let MavMessage::HEARTBEAT(h) = heartbeat(&w.snapshot()) else { panic!("heartbeat") };
    assert_eq!(h.custom_mode, FlightMode::Land.px4_custom_mode());
}

/// Takes off and flies 10 s, GLOBAL_POSITION_INT asked every `interval_us` on the GCS link (None:
/// the default rate); returns the true position reached and how many were sent on that link.
fn climb_with_stream_interval(interval_us: Option<f32>) -> (nalgebra::Vector3<f64>, usize) {
    let mut w = world();
    if let Some(us) = interval_us {
        let p = with(33.0, [us, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let out = send(&mut w, long(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, 1, p));
        assert_eq!(the_ack(&out).result, MavResult::MAV_RESULT_ACCEPTED);
    }
    let out = send(&mut w, long(MavCmd::MAV_CMD_NAV_TAKEOFF, 1, NAN7));
    assert_eq!(the_ack(&out).result, MavResult::MAV_RESULT_ACCEPTED);
    let out = send(&mut w, long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1, with(1.0, [0.0; 6])));
    assert_eq!(the_ack(&out).result, MavResult::MAV_RESULT_ACCEPTED);
    let mut sent = 0;
    let mut out = Vec::new();
    let mut t = SimTime(1_000_000);
    while t < SimTime(11_000_000) {
        t += hexpilot::time::SimDuration::from_millis(100);
        w.advance(t, &mut out);
        sent += out
            .drain(..)
            .filter(|o| {
                o.dest == Dest::Link(LINK)
                    && matches!(o.payload, Payload::Msg(MavMessage::GLOBAL_POSITION_INT(_)))
            })
            .count();
        let next = w.next_deadline().expect("telemetry is always due");
        assert!(
            next > w.now(),
            "deadline {next:?} not after {:?}: the runtime would spin",
            w.now()
        );
    }
    (w.vehicle().true_pos_ned_m(), sent)
}

#[test]
fn a_one_microsecond_stream_interval_does_not_change_how_the_vehicle_steps() {
    let (default_pos, default_sent) = climb_with_stream_interval(None);
    let (fast_pos, fast_sent) = climb_with_stream_interval(Some(1.0));
    assert!(-default_pos.z > 2.0, "the vehicle must have climbed: {default_pos:?}");
    let bits = |p: nalgebra::Vector3<f64>| p.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(default_pos), bits(fast_pos), "telemetry requests changed the flight");
    let ticks = (10_000_000 / hexpilot::vehicle::LOGIC_TICK.as_micros()) as usize;
    assert!(fast_sent > default_sent, "{fast_sent} sent at 1 µs, {default_sent} by default");
    assert!(fast_sent <= ticks + 1, "{fast_sent} sent in 10 s: more than one per tick");
}
