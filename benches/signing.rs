//! MAVLink 2 signing costs: verifying one received signed frame (HEARTBEAT, MISSION_ITEM_INT),
//! received frames/s through split + verify + decode with signing on and off, and signing one
//! outgoing frame.
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::{DecodeStats, Encoder, Frames, SignWith, decode_frame};
use hexpilot::protocol::signing::{
    LinkPolicy, OwnTimestamp, SignTimestamp, SigningKey, SigningState, sign_frame,
};
use mavlink::dialects::common::*;
use std::hint::black_box;

/// Frames signed ahead with increasing timestamps (a fresh vehicle state per pass, so none is a
/// replay).
const FRAMES: usize = 4_096;

fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

fn mission_item(seq: u16) -> MavMessage {
    MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        param1: 0.0,
        param2: 1.0,
        param3: 0.0,
        param4: f32::NAN,
        x: 473_977_420 + i32::from(seq) * 100,
        y: 85_455_940,
        z: 20.0,
        seq,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        target_system: 1,
        target_component: 1,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        current: 0,
        autocontinue: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    })
}

fn key() -> SigningKey {
    SigningKey::from_passphrase("bench")
}

fn vehicle() -> SigningState {
    SigningState::new(key(), OwnTimestamp::new(), 256)
}

/// `(unsigned, signed)` frames of `msg(i)` from a ground station, timestamps 1, 2, 3, ...
fn frames(msg: impl Fn(usize) -> MavMessage) -> (Vec<Vec<u8>>, Vec<Vec<u8>>) {
    let mut enc = Encoder::new(MavId { system_id: 255, component_id: 190 });
    let unsigned: Vec<Vec<u8>> = (0..FRAMES).map(|i| enc.encode(&msg(i))).collect();
    let signed = unsigned
        .iter()
        .zip(1u64..)
        .map(|(f, ts)| sign_frame(f, &key(), 1, SignTimestamp::new(ts)).expect("sign"))
        .collect::<Vec<_>>();
    let mut st = vehicle();
    let wall = SignTimestamp::new(0);
    assert!(signed.iter().all(|f| st.verify(f, LinkPolicy::Enforced, wall).is_authenticated()));
    (unsigned, signed)
}

/// Runs `step` on the frames in turn; after the last one, starts again with a fresh vehicle
/// state (so no frame is a replay; the reset costs 1/[`FRAMES`] of a step).
fn cycling<'a>(
    frames: &'a [Vec<u8>],
    mut step: impl FnMut(&mut SigningState, &[u8]) + 'a,
) -> impl FnMut() + 'a {
    let mut st = vehicle();
    let mut i = 0;
    move || {
        if i == frames.len() {
            st = vehicle();
            i = 0;
        }
        step(&mut st, &frames[i]);
        i += 1;
    }
}

fn verify(c: &mut Criterion) {
    let wall = SignTimestamp::new(0);
    let (_, hb) = frames(|_| heartbeat());
    let (_, item) = frames(|i| mission_item(u16::try_from(i).unwrap_or(0)));
    let mut g = c.benchmark_group("signing/verify");
    g.throughput(Throughput::Elements(1));
    for (name, set) in [("heartbeat", &hb), ("mission_item_int", &item)] {
        g.bench_function(name, |b| {
            b.iter(cycling(set, |st, f| {
                black_box(st.verify(black_box(f), LinkPolicy::Enforced, wall));
            }))
        });
    }
    g.finish();
}

/// Received frames/s: split each one-frame datagram, verify (signing on), decode.
fn receive(c: &mut Criterion) {
    let wall = SignTimestamp::new(0);
    let (unsigned, signed) = frames(|i| if i % 2 == 0 { heartbeat() } else { mission_item(7) });
    let mut g = c.benchmark_group("signing/receive");
    g.throughput(Throughput::Elements(1));
    g.bench_function("signing_off", |b| {
        let mut stats = DecodeStats::default();
        b.iter(cycling(&unsigned, move |_, datagram| {
            for frame in Frames::new(black_box(datagram)) {
                black_box(decode_frame(&frame, &mut stats));
            }
        }))
    });
    g.bench_function("signed_frames_not_verified", |b| {
        let mut stats = DecodeStats::default();
        b.iter(cycling(&signed, move |_, datagram| {
            for frame in Frames::new(black_box(datagram)) {
                black_box(decode_frame(&frame, &mut stats));
            }
        }))
    });
    g.bench_function("signing_on", |b| {
        let mut stats = DecodeStats::default();
        b.iter(cycling(&signed, move |st, datagram| {
            for frame in Frames::new(black_box(datagram)) {
                if st.verify(frame.bytes(), LinkPolicy::Enforced, wall).is_accept() {
                    black_box(decode_frame(&frame, &mut stats));
                }
            }
        }))
    });
    g.finish();
}

/// Encoding one outgoing HEARTBEAT, unsigned and signed.
fn send(c: &mut Criterion) {
    let mut g = c.benchmark_group("signing/encode");
    g.throughput(Throughput::Elements(1));
    let msg = heartbeat();
    let mut enc = Encoder::new(MavId { system_id: 1, component_id: 1 });
    g.bench_function("heartbeat_unsigned", |b| b.iter(|| black_box(enc.encode(black_box(&msg)))));
    let mut st = vehicle();
    g.bench_function("heartbeat_signed", |b| {
        b.iter(|| {
            let sign = SignWith { state: &mut st, link_id: 0, wall: SignTimestamp::new(0) };
            black_box(enc.encode_signed(black_box(&msg), Some(sign)))
        })
    });
    g.finish();
}

criterion_group!(benches, verify, receive, send);
criterion_main!(benches);
