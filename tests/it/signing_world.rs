//! Signing wired into the world, sans-IO: frames go through `World::receive_frame` as the
//! runtime hands them over. Enforcement per link and `MAV_SIGN_CFG` (applied at once), sender
//! ids, MAVLink 1, SETUP_SIGNING accepted and refused, signed replies.

use hexpilot::geo::GeoPoint;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::{DecodeStats, Encoder, Frames};
use hexpilot::protocol::command::command_long;
use hexpilot::protocol::signing::{
    DropReason, OwnTimestamp, SignTimestamp, SigningKey, parse_header, sign_frame,
    signature_matches,
};
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::SimTime;
use hexpilot::world::outbound::{LinkId, Outbound, Payload};
use hexpilot::world::signing::{DropCause, FrameOutcome, KeyChange, SigningSetup};
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::{
    MavCmd, MavMessage, MavParamType, PARAM_SET_DATA, SETUP_SIGNING_DATA,
};
use mavlink::{MAVLinkV1MessageRaw, MavHeader};

const GCS_LINK: LinkId = LinkId(0);
const API_LINK: LinkId = LinkId(1);
const GCS: MavId = MavId { system_id: 255, component_id: 190 };
const VEHICLE: MavId = MavId { system_id: 1, component_id: 1 };
/// The wall clock in these tests (some day in 2025, in 10 µs units since 2015).
const WALL: SignTimestamp = SignTimestamp::new(31_000_000_000_000);

fn world(key: Option<&SigningKey>, unsigned_links: Vec<LinkId>) -> World {
    World::new(WorldConfig {
        own: VEHICLE,
        home: GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 },
        links: vec![LinkProfile::Normal, LinkProfile::Onboard],
        params: hexpilot::params::ParamStore::from_embedded().expect("embedded params"),
        missions: hexpilot::mission::store::MissionStore::new(),
    })
    .with_signing(SigningSetup {
        key: key.cloned(),
        own: OwnTimestamp::new(),
        streams: Vec::new(),
        unsigned_links,
        local_link: Some(API_LINK),
    })
}

fn arm_msg() -> MavMessage {
    let p = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    command_long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, VEHICLE, p)
}

fn unsigned(from: MavId, msg: &MavMessage) -> Vec<u8> {
    Encoder::new(from).encode(msg)
}

fn signed(from: MavId, msg: &MavMessage, key: &SigningKey, ts: u64) -> Vec<u8> {
    sign_frame(&unsigned(from, msg), key, 0, SignTimestamp::new(ts)).expect("sign")
}

/// Feeds one datagram; returns the outcome of its single frame and what the world sent.
fn feed(w: &mut World, link: LinkId, bytes: &[u8]) -> (FrameOutcome, Vec<Outbound>) {
    let mut out = Vec::new();
    let mut stats = DecodeStats::default();
    let frame = Frames::new(bytes).next().expect("one CRC-valid frame");
    let outcome = w.receive_frame(link, &frame, WALL, SimTime(1_000_000), &mut stats, &mut out);
    (outcome, out)
}

fn has_command_ack(out: &[Outbound]) -> bool {
    out.iter().any(|o| matches!(o.payload, Payload::Msg(MavMessage::COMMAND_ACK(_))))
}

fn statustexts(out: &[Outbound]) -> String {
    out.iter()
        .filter_map(|o| match &o.payload {
            Payload::Msg(MavMessage::STATUSTEXT(s)) => {
                Some(s.text.to_str().unwrap_or("").to_string())
            }
            _ => None,
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn dropped(reason: DropReason) -> FrameOutcome {
    FrameOutcome::Dropped(DropCause::Signing(reason))
}

#[test]
fn an_enforced_link_drops_unsigned_wrong_key_and_replayed_commands_before_any_service() {
    let key = SigningKey::from_passphrase("vehicle key");
    let mut w = world(Some(&key), Vec::new());
    let (o, out) = feed(&mut w, GCS_LINK, &unsigned(GCS, &arm_msg()));
    assert_eq!(o, dropped(DropReason::Unsigned));
    assert!(out.is_empty(), "a dropped frame gets no reply: {out:?}");
    let other = SigningKey::from_passphrase("another key");
    let t = WALL.units_10us();
    let (o, out) = feed(&mut w, GCS_LINK, &signed(GCS, &arm_msg(), &other, t));
    assert_eq!((o, out.is_empty()), (dropped(DropReason::BadSignature), true));
    let good = signed(GCS, &arm_msg(), &key, t);
    let (o, out) = feed(&mut w, GCS_LINK, &good);
    assert_eq!(o, FrameOutcome::Handled { from: GCS, authenticated: true });
    assert!(has_command_ack(&out), "a signed ARM is answered: {out:?}");
    let (o, out) = feed(&mut w, GCS_LINK, &good);
    assert_eq!((o, out.is_empty()), (dropped(DropReason::Replay), true));
    let stale = signed(MavId { system_id: 200, component_id: 1 }, &arm_msg(), &key, t - 7_000_000);
    assert_eq!(feed(&mut w, GCS_LINK, &stale).0, dropped(DropReason::StaleNewStream));
    let c = w.signing().counts();
    assert_eq!(
        [DropReason::Unsigned, DropReason::BadSignature, DropReason::Replay].map(|r| c.dropped(r)),
        [1, 1, 1]
    );
    assert_eq!(c.authenticated, 1);
}

#[test]
fn unsigned_links_and_mav_sign_cfg_apply_at_once() {
    let key = SigningKey::from_passphrase("vehicle key");
    let mut w = world(Some(&key), vec![API_LINK]);
    // MAV_SIGN_CFG 1 (default): the API link is exempt, the GCS link is not.
    let (o, out) = feed(&mut w, API_LINK, &unsigned(GCS, &arm_msg()));
    assert_eq!(o, FrameOutcome::Handled { from: GCS, authenticated: false });
    assert!(has_command_ack(&out));
    assert_eq!(feed(&mut w, GCS_LINK, &unsigned(GCS, &arm_msg())).0, dropped(DropReason::Unsigned));
    // A signed PARAM_SET MAV_SIGN_CFG=2 on the GCS link: the API link enforces from the next frame.
    let set = MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: f32::from_bits(2),
        target_system: 1,
        target_component: 1,
        param_id: "MAV_SIGN_CFG".into(),
        param_type: MavParamType::MAV_PARAM_TYPE_INT32,
    });
    let (o, _) = feed(&mut w, GCS_LINK, &signed(GCS, &set, &key, WALL.units_10us()));
    assert!(matches!(o, FrameOutcome::Handled { authenticated: true, .. }), "{o:?}");
    assert_eq!(w.params().get_i32("MAV_SIGN_CFG"), Some(2));
    assert_eq!(feed(&mut w, API_LINK, &unsigned(GCS, &arm_msg())).0, dropped(DropReason::Unsigned));
    // MAV_SIGN_CFG 0: nothing enforced, replies unsigned.
    let mut w = world(Some(&key), Vec::new());
    let set0 = MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: f32::from_bits(0),
        target_system: 1,
        target_component: 1,
        param_id: "MAV_SIGN_CFG".into(),
        param_type: MavParamType::MAV_PARAM_TYPE_INT32,
    });
    feed(&mut w, GCS_LINK, &signed(GCS, &set0, &key, WALL.units_10us()));
    assert!(w.sign_with(GCS_LINK, WALL).is_none());
    let (o, _) = feed(&mut w, GCS_LINK, &unsigned(GCS, &arm_msg()));
    assert_eq!(o, FrameOutcome::Handled { from: GCS, authenticated: false });
    assert_eq!(w.params().get_i32("MAV_SIGN_CFG"), Some(0));
}

#[test]
fn sender_ids_zero_and_the_vehicles_own_are_dropped_on_every_link_even_without_a_key() {
    let mut w = world(None, Vec::new());
    for (link, from) in [(GCS_LINK, VEHICLE), (API_LINK, MavId { system_id: 0, component_id: 1 })] {
        let (o, out) = feed(&mut w, link, &unsigned(from, &arm_msg()));
        assert!(matches!(o, FrameOutcome::Dropped(DropCause::SenderId(_))), "{o:?}");
        assert!(out.is_empty());
    }
    assert_eq!(w.signing().counts().sender_id, 2);
    let (o, _) = feed(&mut w, GCS_LINK, &unsigned(GCS, &arm_msg()));
    assert_eq!(o, FrameOutcome::Handled { from: GCS, authenticated: false });
}

#[test]
fn mavlink1_is_dropped_on_an_enforced_link_and_handled_on_an_unenforced_one() {
    let key = SigningKey::from_passphrase("vehicle key");
    let mut w = world(Some(&key), vec![API_LINK]);
    let mut raw = MAVLinkV1MessageRaw::new();
    raw.serialize_message(MavHeader { system_id: 255, component_id: 190, sequence: 0 }, &arm_msg());
    let v1 = raw.raw_bytes().to_vec();
    assert_eq!(feed(&mut w, GCS_LINK, &v1).0, dropped(DropReason::Mavlink1));
    let (o, out) = feed(&mut w, API_LINK, &v1);
    assert_eq!(o, FrameOutcome::Handled { from: GCS, authenticated: false });
    assert!(has_command_ack(&out), "answered (in MAVLink 2 by the encoder)");
}

fn setup_signing(secret_key: [u8; 32], initial: u64) -> MavMessage {
    MavMessage::SETUP_SIGNING(SETUP_SIGNING_DATA {
        initial_timestamp: initial,
        target_system: 1,
        target_component: 1,
        secret_key,
    })
}

#[test]
fn setup_signing_is_accepted_only_from_key_holders_or_first_on_the_api_link() {
    let first = SigningKey::from_passphrase("first");
    let mut w = world(None, Vec::new());
    // No key yet: refused on the GCS link, accepted on the API link.
    let (_, out) = feed(&mut w, GCS_LINK, &unsigned(GCS, &setup_signing(*first.as_bytes(), 0)));
    assert!(statustexts(&out).contains("SETUP_SIGNING refused"), "{}", statustexts(&out));
    assert!(!w.signing().has_key() && w.take_key_change().is_none());
    let (_, out) = feed(&mut w, API_LINK, &unsigned(GCS, &setup_signing(*first.as_bytes(), 0)));
    assert!(statustexts(&out).contains("key set"), "{}", statustexts(&out));
    assert_eq!(w.take_key_change(), Some(KeyChange::Set(first.clone())));
    // Now a key exists: unsigned SETUP_SIGNING is dropped on the enforced GCS link, refused on
    // an unenforced one; never does it change the key.
    let second = SigningKey::from_passphrase("second");
    let (o, _) = feed(&mut w, GCS_LINK, &unsigned(GCS, &setup_signing(*second.as_bytes(), 0)));
    assert_eq!(o, dropped(DropReason::Unsigned));
    let other = signed(GCS, &setup_signing(*second.as_bytes(), 0), &second, WALL.units_10us());
    assert_eq!(feed(&mut w, GCS_LINK, &other).0, dropped(DropReason::BadSignature));
    assert!(w.take_key_change().is_none());
    // Signed with the current key: replaced; the statustext never carries the key.
    let t = WALL.units_10us();
    let (_, out) =
        feed(&mut w, GCS_LINK, &signed(GCS, &setup_signing(*second.as_bytes(), 0), &first, t));
    assert!(statustexts(&out).contains("replaced"), "{}", statustexts(&out));
    assert!(!statustexts(&out).contains(&second.to_hex()[..8]));
    assert_eq!(w.take_key_change(), Some(KeyChange::Set(second.clone())));
    assert_eq!(
        feed(&mut w, GCS_LINK, &signed(GCS, &arm_msg(), &first, t + 10)).0,
        dropped(DropReason::BadSignature)
    );
    // All zeros, signed with the current key: signing off.
    let (_, out) =
        feed(&mut w, GCS_LINK, &signed(GCS, &setup_signing([0; 32], 0), &second, t + 20));
    assert!(statustexts(&out).contains("disabled"), "{}", statustexts(&out));
    assert_eq!(w.take_key_change(), Some(KeyChange::Cleared));
    assert!(!w.signing().has_key());
    let (o, _) = feed(&mut w, GCS_LINK, &unsigned(GCS, &arm_msg()));
    assert_eq!(o, FrameOutcome::Handled { from: GCS, authenticated: false });
    // The own timestamp survived the key going away.
    assert!(w.signing_snapshot().own >= t + 20);
}

#[test]
fn replies_are_signed_with_the_key_and_a_link_id_per_link() {
    let key = SigningKey::from_passphrase("vehicle key");
    let mut w = world(Some(&key), vec![API_LINK]);
    let mut enc = Encoder::new(VEHICLE);
    let mut last = 0;
    for (link, id) in [(GCS_LINK, 1), (API_LINK, 2)] {
        let sign = w.sign_with(link, WALL);
        let frame = enc.encode_signed(&arm_msg(), sign);
        let sig = parse_header(&frame).expect("frame").signature.expect("signed");
        assert_eq!(sig.link_id, id);
        assert!(sig.timestamp.units_10us() > last && sig.timestamp >= WALL);
        last = sig.timestamp.units_10us();
        assert!(signature_matches(&key, &frame));
    }
    assert!(world(None, Vec::new()).sign_with(GCS_LINK, WALL).is_none());
}
