//! A 500-item mission upload through the sans-IO mission service (COUNT, 500 × REQUEST_INT /
//! MISSION_ITEM_INT, whole-list validation, the owner's commit, ACK): time per complete upload.
use criterion::{Criterion, criterion_group, criterion_main};
use hexpilot::mission::item::MissionKind;
use hexpilot::mission::store::MissionStore;
use hexpilot::protocol::MavId;
use hexpilot::protocol::mission_protocol::{
    MissionChange, MissionEvent, MissionOutput, MissionService,
};
use hexpilot::time::{SimDuration, SimTime};
use mavlink::dialects::common::*;
use std::hint::black_box;

const N: u16 = 500;

fn items() -> Vec<MavMessage> {
    (0..N)
        .map(|seq| {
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
                current: u8::from(seq == 0),
                autocontinue: 1,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            })
        })
        .collect()
}

/// Commits what the service hands over, as the world does; returns the number of replies.
fn commit_all(svc: &mut MissionService, store: &mut MissionStore, out: MissionOutput) -> usize {
    let mut replies = out.replies.len();
    for ev in out.events {
        if let MissionEvent::Commit(MissionChange::Replace { kind, items }) = ev {
            let verdict = store
                .replace(kind, items)
                .map_err(|e| hexpilot::protocol::mission_protocol::Refusal::from_validation(&e));
            replies += svc.finish_commit(verdict).replies.len();
        }
    }
    replies
}

fn bench(c: &mut Criterion) {
    let own = MavId { system_id: 1, component_id: 1 };
    let gcs = MavId { system_id: 245, component_id: 190 };
    let msgs = items();
    let count = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: N,
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    });
    c.bench_function("mission_upload_500_items", |b| {
        let mut svc = MissionService::new(own, 1000);
        let mut store = MissionStore::new();
        let mut now = SimTime(0);
        b.iter(|| {
            let out = svc.handle(now, gcs, &count, &store);
            let mut replies = commit_all(&mut svc, &mut store, out);
            for m in &msgs {
                now += SimDuration::from_millis(1);
                let out = svc.handle(now, gcs, m, &store);
                replies += commit_all(&mut svc, &mut store, out);
            }
            assert_eq!(store.count(MissionKind::Mission), N);
            black_box(replies)
        });
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
