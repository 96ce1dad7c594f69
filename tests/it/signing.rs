//! MAVLink 2 message signing, pure: frames signed by pymavlink (tests/data/signing_vectors.json,
//! written by tests/data/make_signing_vectors.py) verify and are reproduced byte for byte; the
//! enforced and unenforced link policies; the bounded replay table; the own timestamp across a
//! restart; the key file loader.

use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::{DecodeStats, Decoded, Encoder, Frames, SignWith, decode_frame};
use hexpilot::protocol::signing::{
    DropReason, KeyFileError, LinkPolicy, ONE_MINUTE, OwnTimestamp, SignTimestamp, SigningKey,
    SigningState, StreamKey, StreamTable, Verdict, load_key_file, parse_header, sign_frame,
};
use mavlink::dialects::common::{
    HEARTBEAT_DATA, MavAutopilot, MavMessage, MavModeFlag, MavState, MavType, RADIO_STATUS_DATA,
};
use mavlink::{MAVLinkV1MessageRaw, MavHeader};

struct Vector {
    name: String,
    passphrase: Option<String>,
    key: SigningKey,
    link_id: u8,
    timestamp: SignTimestamp,
    unsigned: Vec<u8>,
    signed: Vec<u8>,
}

fn hex(s: &str) -> Vec<u8> {
    assert!(s.len().is_multiple_of(2), "odd hex {s}");
    (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("hex")).collect()
}

fn key_from_hex(s: &str) -> SigningKey {
    SigningKey::from_bytes(hex(s).try_into().expect("32 bytes"))
}

fn vectors() -> (Vec<Vector>, SigningKey) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/signing_vectors.json");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("vectors")).expect("json");
    let field = |v: &serde_json::Value, k: &str| v[k].as_str().expect(k).to_string();
    let list = doc["vectors"].as_array().expect("vectors array");
    assert!(list.len() >= 8, "expected the committed vectors, got {}", list.len());
    let vs = list
        .iter()
        .map(|v| Vector {
            name: field(v, "name"),
            passphrase: v["passphrase"].as_str().map(str::to_string),
            key: key_from_hex(&field(v, "key_hex")),
            link_id: u8::try_from(v["link_id"].as_u64().expect("link id")).expect("u8"),
            timestamp: SignTimestamp::new(v["timestamp"].as_u64().expect("timestamp")),
            unsigned: hex(&field(v, "unsigned_hex")),
            signed: hex(&field(v, "signed_hex")),
        })
        .collect();
    (vs, key_from_hex(&field(&doc, "other_key_hex")))
}

/// A vehicle signing state with `key` whose own timestamp is `own`.
fn state(key: &SigningKey, own: u64) -> SigningState {
    SigningState::new(key.clone(), OwnTimestamp::from_persisted(own), 256)
}

fn drop_reason(v: Verdict) -> Option<DropReason> {
    match v {
        Verdict::Drop { reason, .. } => Some(reason),
        Verdict::Accept { .. } => None,
    }
}

const WALL: SignTimestamp = SignTimestamp::new(0);

#[test]
fn pymavlink_frames_verify_and_are_reproduced_byte_for_byte() {
    let (vs, _) = vectors();
    for v in &vs {
        if let Some(p) = &v.passphrase {
            assert_eq!(SigningKey::parse(p).expect("passphrase"), v.key, "{}", v.name);
        }
        let ours = sign_frame(&v.unsigned, &v.key, v.link_id, v.timestamp).expect("sign");
        assert_eq!(ours, v.signed, "{}: hexpilot's signed bytes differ from pymavlink's", v.name);
        let sig = parse_header(&v.signed).expect("header").signature.expect("signed");
        assert_eq!((sig.link_id, sig.timestamp), (v.link_id, v.timestamp), "{}", v.name);
        let mut vehicle = state(&v.key, v.timestamp.units_10us());
        let verdict = vehicle.verify(&v.signed, LinkPolicy::Enforced, WALL);
        assert!(verdict.is_authenticated(), "{}: {verdict:?}", v.name);
    }
}

#[test]
fn the_encoder_signs_like_pymavlink() {
    let (vs, _) = vectors();
    let v = vs.iter().find(|v| v.name == "heartbeat_gcs_passphrase").expect("vector");
    let msg = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    });
    let mut enc = Encoder::new(MavId { system_id: 255, component_id: 190 });
    let mut st = state(&v.key, v.timestamp.units_10us() - 1);
    let sign = SignWith { state: &mut st, link_id: v.link_id, wall: WALL };
    assert_eq!(enc.encode_signed(&msg, Some(sign)), v.signed);
    assert_eq!(st.own_timestamp().to_persisted(), v.timestamp.units_10us());
}

#[test]
fn wrong_key_unsigned_replayed_and_stale_frames_drop_only_on_an_enforced_link() {
    let (vs, other) = vectors();
    let arm = vs.iter().find(|v| v.name == "command_long_arm_hex").expect("vector");
    let ts = arm.timestamp.units_10us();
    let cases: [(&str, SigningState, &[u8], DropReason); 3] = [
        ("wrong key", state(&other, ts), &arm.signed, DropReason::BadSignature),
        ("unsigned", state(&arm.key, ts), &arm.unsigned, DropReason::Unsigned),
        // The vehicle is more than a minute ahead of this never-seen stream.
        ("stale", state(&arm.key, ts + ONE_MINUTE + 1), &arm.signed, DropReason::StaleNewStream),
    ];
    for (what, st, frame, reason) in cases {
        let mut enforced = st.clone();
        assert_eq!(drop_reason(enforced.verify(frame, LinkPolicy::Enforced, WALL)), Some(reason));
        assert_eq!(enforced.counters().dropped(reason), 1, "{what}");
        assert_eq!(enforced.streams().len(), 0, "{what}: a dropped frame must not touch the table");
        let mut open = st;
        let v = open.verify(frame, LinkPolicy::Unenforced, WALL);
        assert_eq!(v, Verdict::Accept { authenticated: false, stream: v.stream() }, "{what}");
    }
    // Exactly one minute behind is still a fresh stream.
    let mut edge = state(&arm.key, ts + ONE_MINUTE);
    assert!(edge.verify(&arm.signed, LinkPolicy::Enforced, WALL).is_authenticated());

    // A replay: the same signed ARM twice, then an older frame of the same stream.
    let mut st = state(&arm.key, ts);
    assert!(st.verify(&arm.signed, LinkPolicy::Enforced, WALL).is_authenticated());
    assert_eq!(
        drop_reason(st.verify(&arm.signed, LinkPolicy::Enforced, WALL)),
        Some(DropReason::Replay)
    );
    let older =
        sign_frame(&arm.unsigned, &arm.key, arm.link_id, SignTimestamp::new(ts - 1)).expect("sign");
    assert_eq!(
        drop_reason(st.verify(&older, LinkPolicy::Enforced, WALL)),
        Some(DropReason::Replay)
    );
    let v = st.verify(&arm.signed, LinkPolicy::Unenforced, WALL);
    assert_eq!(v, Verdict::Accept { authenticated: false, stream: v.stream() });
    let newer =
        sign_frame(&arm.unsigned, &arm.key, arm.link_id, SignTimestamp::new(ts + 1)).expect("sign");
    assert!(st.verify(&newer, LinkPolicy::Enforced, WALL).is_authenticated());
    assert_eq!(st.counters().dropped(DropReason::Replay), 2);
    assert_eq!(st.counters().authenticated, 2);
}

#[test]
fn a_tampered_frame_is_a_bad_signature() {
    let (vs, _) = vectors();
    let v = vs.iter().find(|v| v.name == "mission_item_int_hex").expect("vector");
    for at in [5, 12, v.signed.len() - 8, v.signed.len() - 1] {
        let mut f = v.signed.clone();
        f[at] ^= 0x01;
        let mut st = state(&v.key, 0);
        let verdict = st.verify(&f, LinkPolicy::Enforced, WALL);
        assert_eq!(drop_reason(verdict), Some(DropReason::BadSignature), "byte {at}");
    }
}

#[test]
fn mavlink1_drops_on_an_enforced_link_and_radio_status_passes_unsigned() {
    let key = SigningKey::from_passphrase("radio");
    let radio = MavMessage::RADIO_STATUS(RADIO_STATUS_DATA {
        rxerrors: 0,
        fixed: 0,
        rssi: 200,
        remrssi: 190,
        txbuf: 90,
        noise: 20,
        remnoise: 25,
    });
    let mut v1 = MAVLinkV1MessageRaw::new();
    v1.serialize_message(MavHeader { system_id: 255, component_id: 190, sequence: 0 }, &radio);
    let mut st = state(&key, 0);
    assert_eq!(
        drop_reason(st.verify(v1.raw_bytes(), LinkPolicy::Enforced, WALL)),
        Some(DropReason::Mavlink1)
    );
    assert!(st.verify(v1.raw_bytes(), LinkPolicy::Unenforced, WALL).is_accept());
    let v2 = Encoder::new(MavId { system_id: 51, component_id: 68 }).encode(&radio);
    let verdict = st.verify(&v2, LinkPolicy::Enforced, WALL);
    assert_eq!(verdict, Verdict::Accept { authenticated: false, stream: None });
    assert_eq!(
        drop_reason(st.verify(b"\xfd\x01", LinkPolicy::Enforced, WALL)),
        Some(DropReason::Malformed)
    );
}

#[test]
fn the_replay_table_stays_bounded_under_a_flood_of_streams() {
    let key = SigningKey::from_passphrase("flood");
    let other = SigningKey::from_passphrase("not the key");
    let capacity = 256;
    let mut st = SigningState::new(key.clone(), OwnTimestamp::new(), capacity);
    let hb = |sys: u8, comp: u8| {
        Encoder::new(MavId { system_id: sys, component_id: comp }).encode(&MavMessage::HEARTBEAT(
            HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: MavType::MAV_TYPE_GCS,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                base_mode: MavModeFlag::empty(),
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            },
        ))
    };
    // The first stream, remembered before the flood.
    let first = sign_frame(&hb(200, 1), &key, 0, SignTimestamp::new(1_000)).expect("sign");
    assert!(st.verify(&first, LinkPolicy::Enforced, WALL).is_authenticated());
    // 10^5 streams without the key: none enters the table.
    for i in 0..100_000u32 {
        let [a, b, c, _] = i.to_le_bytes();
        let f = sign_frame(&hb(a.max(1), b), &other, c, SignTimestamp::new(2_000 + u64::from(i)))
            .expect("sign");
        assert!(!st.verify(&f, LinkPolicy::Enforced, WALL).is_accept());
    }
    assert_eq!(st.streams().len(), 1);
    // 10^5 correctly signed streams (a key holder gone wrong): the table stays at its bound.
    for i in 0..100_000u32 {
        let [a, b, c, _] = i.to_le_bytes();
        let f = sign_frame(
            &hb(a.max(1), b),
            &key,
            c.wrapping_add(1),
            SignTimestamp::new(2_000 + u64::from(i)),
        )
        .expect("sign");
        assert!(st.verify(&f, LinkPolicy::Enforced, WALL).is_authenticated(), "stream {i}");
        assert!(st.streams().len() <= capacity);
    }
    assert_eq!(st.streams().len(), capacity);
    // The first stream was forgotten. Replayed a minute later (wall clock), it is a new stream
    // more than a minute behind the vehicle's timestamp, so it still fails.
    assert_eq!(st.streams().last(StreamKey { system_id: 200, component_id: 1, link_id: 0 }), None);
    let a_minute_later = SignTimestamp::new(1_000 + ONE_MINUTE + 1);
    let verdict = st.clone().verify(&first, LinkPolicy::Enforced, a_minute_later);
    assert_eq!(drop_reason(verdict), Some(DropReason::StaleNewStream));
    assert_eq!(st.counters().dropped(DropReason::BadSignature), 100_000);
}

#[test]
fn the_own_timestamp_never_goes_back_across_a_restart() {
    let key = SigningKey::from_passphrase("restart");
    let frame = Encoder::new(MavId { system_id: 1, component_id: 1 }).encode(
        &MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 0,
            mavtype: MavType::MAV_TYPE_HELICOPTER,
            autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
            base_mode: MavModeFlag::empty(),
            system_status: MavState::MAV_STATE_STANDBY,
            mavlink_version: 3,
        }),
    );
    let ts_of = |f: &[u8]| parse_header(f).expect("header").signature.expect("signed").timestamp;
    let wall = SignTimestamp::from_unix_us(1_750_000_000_000_000);
    let mut before = SigningState::new(key.clone(), OwnTimestamp::new(), 16);
    let mut last = SignTimestamp::default();
    for _ in 0..1_000 {
        // A burst faster than the clock: the timestamp runs ahead of `wall`.
        let t = ts_of(&before.sign(&frame, 0, wall).expect("sign"));
        assert!(t > last);
        last = t;
    }
    assert!(last.units_10us() > wall.units_10us());
    let saved = before.own_timestamp().to_persisted();
    let streams = before.streams().entries();
    // Restart with the wall clock set back an hour.
    let wall_back = SignTimestamp::new(wall.units_10us() - 360_000_000);
    let mut after = SigningState::with_streams(
        key,
        OwnTimestamp::from_persisted(saved),
        StreamTable::restore(16, &streams),
    );
    let first = ts_of(&after.sign(&frame, 0, wall_back).expect("sign"));
    assert!(first > last, "{first:?} after restart is not after {last:?}");
}

#[test]
fn a_restored_replay_table_refuses_frames_seen_before_the_restart() {
    let (vs, _) = vectors();
    let arm = vs.iter().find(|v| v.name == "command_long_arm_passphrase").expect("vector");
    let mut st = state(&arm.key, 0);
    assert!(st.verify(&arm.signed, LinkPolicy::Enforced, WALL).is_authenticated());
    let stream = StreamKey { system_id: 255, component_id: 190, link_id: arm.link_id };
    assert_eq!(st.streams().entries(), vec![(stream, arm.timestamp)]);
    let saved = (st.own_timestamp().to_persisted(), st.streams().entries());
    let mut after = SigningState::with_streams(
        arm.key.clone(),
        OwnTimestamp::from_persisted(saved.0),
        StreamTable::restore(256, &saved.1),
    );
    assert_eq!(
        drop_reason(after.verify(&arm.signed, LinkPolicy::Enforced, WALL)),
        Some(DropReason::Replay)
    );
}

#[test]
fn frames_split_before_parsing_carry_their_bytes_and_flags() {
    let (vs, _) = vectors();
    let hb = vs.iter().find(|v| v.name == "heartbeat_gcs_hex").expect("vector");
    let arm = vs.iter().find(|v| v.name == "command_long_arm_hex").expect("vector");
    let mut datagram = hb.unsigned.clone();
    datagram.extend_from_slice(&arm.signed);
    let mut stats = DecodeStats::default();
    let mut frames = Frames::new(&datagram);
    let split: Vec<_> = frames.by_ref().collect();
    frames.finish(&mut stats);
    assert_eq!(split.len(), 2);
    assert_eq!((split[0].is_signed(), split[1].is_signed()), (false, true));
    assert_eq!(split[1].bytes(), &arm.signed[..]);
    assert_eq!(split[1].message_id(), 76);
    let decoded = decode_frame(&split[1], &mut stats).expect("decoded");
    assert!(
        matches!(decoded, Decoded::Message { ref msg, .. } if matches!(**msg, MavMessage::COMMAND_LONG(_)))
    );
    assert_eq!((stats.frames, stats.garbage_datagrams), (1, 0));
    Frames::new(b"not mavlink").finish(&mut stats);
    assert_eq!(stats.garbage_datagrams, 1);
}

#[cfg(unix)]
#[test]
fn a_key_file_readable_by_others_is_refused_with_the_fix() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("signing.key");
    std::fs::write(&path, "hexpilot signing test\n").expect("write");
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o644)).expect("chmod");
    let err = load_key_file(&path).expect_err("0644 must be refused");
    assert!(matches!(err, KeyFileError::NotPrivate { mode: 0o644, .. }), "{err:?}");
    let line = err.to_string();
    assert!(line.contains("0644") && line.contains("chmod 600") && !line.contains('\n'), "{line}");
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).expect("chmod");
    let (vs, _) = vectors();
    assert_eq!(load_key_file(&path).expect("0600 is fine"), vs[0].key);
    std::fs::write(&path, "").expect("write");
    let empty = load_key_file(&path).expect_err("empty").to_string();
    assert!(empty.contains("empty"), "{empty}");
    let missing = load_key_file(&dir.path().join("nope")).expect_err("missing").to_string();
    assert!(missing.contains("nope"), "{missing}");
}
