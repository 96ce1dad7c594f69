//! Offboard: setpoint-to-response latency in simulated time (the time from a velocity step
//! setpoint, sent as SET_POSITION_TARGET_LOCAL_NED to a whole vehicle, to 90 % of the step in
//! the model's true velocity), printed once; and the CPU cost of that 10 s simulated response
//! through the World (decode, offboard, guidance, controllers, model, telemetry encoding).

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use hexpilot::geo::GeoPoint;
use hexpilot::mission::store::MissionStore;
use hexpilot::params::ParamStore;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::Decoded;
use hexpilot::protocol::command::command_long;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::SimDuration;
use hexpilot::world::outbound::LinkId;
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::*;

const HOME: GeoPoint = GeoPoint { lat_deg: 47.397742, lon_deg: 8.545594, alt_amsl_m: 488.0 };
const GCS: MavId = MavId { system_id: 245, component_id: 190 };
const ME: MavId = MavId { system_id: 1, component_id: 1 };
const STEP_MPS: f32 = 5.0;

fn send(w: &mut World, msg: MavMessage) {
    let now = w.now();
    let mut out = Vec::new();
    w.handle(LinkId(0), Decoded::Message { from: GCS, msg: Box::new(msg) }, now, &mut out);
}

fn vel_north(v: f32) -> MavMessage {
    MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
        time_boot_ms: 0,
        x: 0.0,
        y: 0.0,
        z: 0.0,
        vx: v,
        vy: 0.0,
        vz: 0.0,
        afx: 0.0,
        afy: 0.0,
        afz: 0.0,
        yaw: 0.0,
        yaw_rate: 0.0,
        type_mask: PositionTargetTypemask::from_bits_truncate(0x09C7),
        target_system: 1,
        target_component: 1,
        coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
    })
}

/// Advances `secs` streaming `msg` at 50 Hz; calls `each` after every 10 ms tick.
fn stream(w: &mut World, msg: &MavMessage, secs: f64, mut each: impl FnMut(&World) -> bool) {
    let end = w.now() + SimDuration::from_secs_f64(secs);
    let mut out = Vec::new();
    let mut k = 0u64;
    while w.now() < end {
        if k.is_multiple_of(2) {
            send(w, msg.clone());
        }
        k += 1;
        let to = w.now() + SimDuration::from_millis(10);
        w.advance(to, &mut out);
        out.clear();
        if each(w) {
            return;
        }
    }
}

/// A vehicle hovering at 20 m in Offboard with a zero velocity setpoint.
fn hovering_in_offboard() -> World {
    let params = ParamStore::from_embedded().expect("params");
    let mut w = World::new(WorldConfig {
        own: ME,
        home: HOME,
        links: vec![LinkProfile::Onboard],
        params,
        missions: MissionStore::new(),
    });
    let nan = f32::NAN;
    let alt = (HOME.alt_amsl_m + 20.0) as f32;
    send(
        &mut w,
        command_long(MavCmd::MAV_CMD_NAV_TAKEOFF, ME, [nan, nan, nan, nan, nan, nan, alt]),
    );
    send(
        &mut w,
        command_long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ME, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    );
    stream(&mut w, &vel_north(0.0), 25.0, |_| false);
    send(
        &mut w,
        command_long(MavCmd::MAV_CMD_DO_SET_MODE, ME, [1.0, 6.0, 0.0, nan, nan, nan, nan]),
    );
    stream(&mut w, &vel_north(0.0), 5.0, |_| false);
    w
}

/// Simulated seconds from the step to 90 % of it in the true north velocity.
fn latency_90_s(w: &mut World) -> f64 {
    let start = w.now();
    let mut reached = None;
    stream(w, &vel_north(STEP_MPS), 10.0, |w| {
        let v = w.vehicle().helicopter().true_state().vel_ned_mps.x;
        let hit = v >= 0.9 * f64::from(STEP_MPS);
        if hit {
            reached = Some(w.now().saturating_since(start).as_secs_f64());
        }
        hit
    });
    reached.unwrap_or(f64::INFINITY)
}

fn offboard(c: &mut Criterion) {
    let lat = latency_90_s(&mut hovering_in_offboard());
    println!("offboard velocity step 0 -> {STEP_MPS} m/s: 90 % after {lat:.2} s simulated");
    c.bench_function("offboard_velocity_step_10s_sim", |b| {
        b.iter_batched(
            hovering_in_offboard,
            |mut w| stream(&mut w, &vel_north(STEP_MPS), 10.0, |_| false),
            BatchSize::LargeInput,
        );
    });
}

criterion_group!(benches, offboard);
criterion_main!(benches);
