//! A whole vehicle (World) driven by offboard setpoint messages in simulated time, for the
//! offboard tests: setpoint builders, a streaming loop that samples the true state every
//! 10 ms, and the STATUSTEXT lines said.

use hexpilot::geo::GeoPoint;
use hexpilot::mission::store::MissionStore;
use hexpilot::params::ParamStore;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::Decoded;
use hexpilot::protocol::command::command_long;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::SimDuration;
use hexpilot::vehicle::FlightMode;
use hexpilot::world::outbound::{LinkId, Outbound, Payload};
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::*;
use nalgebra::Vector3;

pub const HOME: GeoPoint = GeoPoint { lat_deg: 47.397742, lon_deg: 8.545594, alt_amsl_m: 488.0 };
pub const GCS: MavId = MavId { system_id: 245, component_id: 190 };
pub const ME: MavId = MavId { system_id: 1, component_id: 1 };

/// The vehicle and what it said.
pub struct Sim {
    pub w: World,
    pub out: Vec<Outbound>,
}

/// One sample of the true state.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub t_s: f64,
    pub pos: Vector3<f64>,
    pub vel: Vector3<f64>,
    /// The larger of |roll| and |pitch| (the stabilisers limit each to HCTL_TILT_MAX), rad.
    pub tilt_rad: f64,
    pub yaw_rad: f64,
    pub yaw_rate_radps: f64,
}

impl Sim {
    /// A vehicle at home with the embedded parameters, `set` applied.
    pub fn new(set: &[(&str, f64)]) -> Self {
        let mut params = ParamStore::from_embedded().expect("params");
        for (n, v) in set {
            params.set(n, *v).expect("known parameter");
        }
        let w = World::new(WorldConfig {
            own: ME,
            home: HOME,
            links: vec![LinkProfile::Onboard],
            params,
            missions: MissionStore::new(),
        });
        Self { w, out: Vec::new() }
    }

    /// Sends `msg` from the GCS now.
    pub fn send(&mut self, msg: MavMessage) -> Vec<Outbound> {
        let mut out = Vec::new();
        let now = self.w.now();
        self.w.handle(LinkId(0), Decoded::Message { from: GCS, msg: Box::new(msg) }, now, &mut out);
        self.out.extend(out.iter().cloned());
        out
    }

    /// A COMMAND_LONG's ACK result.
    pub fn command(&mut self, cmd: MavCmd, p: [f32; 7]) -> Option<MavResult> {
        let out = self.send(command_long(cmd, ME, p));
        out.iter().find_map(|o| match &o.payload {
            Payload::Msg(MavMessage::COMMAND_ACK(a)) => Some(a.result),
            _ => None,
        })
    }

    /// DO_SET_MODE Offboard.
    pub fn offboard_mode(&mut self) -> Option<MavResult> {
        let nan = f32::NAN;
        self.command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 6.0, 0.0, nan, nan, nan, nan])
    }

    pub fn arm(&mut self) -> Option<MavResult> {
        self.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    }

    /// Advances by `secs` without setpoints.
    pub fn wait(&mut self, secs: f64) -> Vec<Sample> {
        self.stream(secs, 0.0, |_| None)
    }

    /// Streams `make(t_s)` at `hz` (0: none) for `secs`, sampling the true state every 10 ms.
    pub fn stream(
        &mut self,
        secs: f64,
        hz: f64,
        make: impl Fn(f64) -> Option<MavMessage>,
    ) -> Vec<Sample> {
        let start = self.w.now();
        let end = start + SimDuration::from_secs_f64(secs);
        let period =
            if hz > 0.0 { SimDuration::from_secs_f64(1.0 / hz) } else { SimDuration(u64::MAX / 4) };
        let mut next_send = start;
        let mut samples = Vec::new();
        while self.w.now() < end {
            let t_s = self.w.now().saturating_since(start).as_secs_f64();
            if hz > 0.0 && self.w.now() >= next_send {
                if let Some(m) = make(t_s) {
                    self.send(m);
                }
                next_send += period;
            }
            let to = self.w.now() + SimDuration::from_millis(10);
            let mut out = Vec::new();
            self.w.advance(to, &mut out);
            self.out.extend(out);
            let s = self.w.vehicle().helicopter().true_state();
            let (roll, pitch, yaw) = s.euler_rad();
            samples.push(Sample {
                t_s: t_s + 0.01,
                pos: s.pos_ned_m,
                vel: s.vel_ned_mps,
                tilt_rad: roll.abs().max(pitch.abs()),
                yaw_rad: yaw,
                yaw_rate_radps: s.rate_frd_radps.z,
            });
        }
        samples
    }

    /// Takes off to 20 m (NAV_TAKEOFF, arm) and waits until it holds there.
    pub fn airborne(set: &[(&str, f64)]) -> Self {
        let mut sim = Self::new(set);
        let nan = f32::NAN;
        let alt = (HOME.alt_amsl_m + 20.0) as f32;
        assert_eq!(
            sim.command(MavCmd::MAV_CMD_NAV_TAKEOFF, [nan, nan, nan, nan, nan, nan, alt]),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        assert_eq!(sim.arm(), Some(MavResult::MAV_RESULT_ACCEPTED));
        sim.wait(25.0);
        assert_eq!(sim.w.vehicle().mode(), FlightMode::Hold);
        sim
    }

    /// Streams `make` at 20 Hz for a second, then switches to Offboard (ACCEPTED).
    pub fn enter_offboard(&mut self, make: impl Fn(f64) -> Option<MavMessage>) {
        self.stream(1.0, 20.0, make);
        assert_eq!(self.offboard_mode(), Some(MavResult::MAV_RESULT_ACCEPTED));
        assert_eq!(self.w.vehicle().mode(), FlightMode::Offboard);
    }

    /// The STATUSTEXT lines said so far, chunks joined.
    pub fn texts(&self) -> Vec<String> {
        let mut lines: Vec<(u16, String)> = Vec::new();
        for o in &self.out {
            if let Payload::Msg(MavMessage::STATUSTEXT(t)) = &o.payload {
                let chunk = t.text.to_str().unwrap_or("").to_string();
                match lines.last_mut() {
                    Some((id, line)) if *id == t.id && t.id != 0 => line.push_str(&chunk),
                    _ => lines.push((t.id, chunk)),
                }
            }
        }
        lines.into_iter().map(|(_, l)| l).collect()
    }

    /// How many messages with `id` went out.
    pub fn count(&self, pred: impl Fn(&MavMessage) -> bool) -> usize {
        self.out.iter().filter(|o| matches!(&o.payload, Payload::Msg(m) if pred(m))).count()
    }
}

/// SET_POSITION_TARGET_LOCAL_NED in `frame` with `mask` (POSITION_TARGET_TYPEMASK bits).
pub fn local(
    frame: MavFrame,
    mask: u16,
    pos: [f32; 3],
    vel: [f32; 3],
    acc: [f32; 3],
    yaw: f32,
    yaw_rate: f32,
) -> MavMessage {
    MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
        time_boot_ms: 0,
        x: pos[0],
        y: pos[1],
        z: pos[2],
        vx: vel[0],
        vy: vel[1],
        vz: vel[2],
        afx: acc[0],
        afy: acc[1],
        afz: acc[2],
        yaw,
        yaw_rate,
        type_mask: PositionTargetTypemask::from_bits_truncate(mask),
        target_system: ME.system_id,
        target_component: ME.component_id,
        coordinate_frame: frame,
    })
}

/// Position + yaw in LOCAL_NED (MAVSDK's set_position_ned).
pub fn pos_yaw(n: f32, e: f32, d: f32, yaw_rad: f32) -> MavMessage {
    local(MavFrame::MAV_FRAME_LOCAL_NED, 0x09F8, [n, e, d], [0.0; 3], [0.0; 3], yaw_rad, 0.0)
}

/// Velocity + yaw in LOCAL_NED (MAVSDK's set_velocity_ned).
pub fn vel_yaw(vn: f32, ve: f32, vd: f32, yaw_rad: f32) -> MavMessage {
    local(MavFrame::MAV_FRAME_LOCAL_NED, 0x09C7, [0.0; 3], [vn, ve, vd], [0.0; 3], yaw_rad, 0.0)
}

/// The last `secs` of `samples`.
pub fn tail(samples: &[Sample], secs: f64) -> &[Sample] {
    let end = samples.last().map_or(0.0, |s| s.t_s);
    let i = samples.iter().position(|s| s.t_s >= end - secs).unwrap_or(0);
    &samples[i..]
}

/// Largest horizontal acceleration between samples 10 ms apart (smoothed over 100 ms), m/s².
pub fn max_accel(samples: &[Sample]) -> f64 {
    samples
        .windows(11)
        .map(|w| (w[10].vel - w[0].vel).xy().norm() / (w[10].t_s - w[0].t_s))
        .fold(0.0, f64::max)
}

/// Largest tilt, rad.
pub fn max_tilt(samples: &[Sample]) -> f64 {
    samples.iter().map(|s| s.tilt_rad).fold(0.0, f64::max)
}

/// Angle difference wrapped to ±π.
pub fn angle_err(a: f64, b: f64) -> f64 {
    (a - b + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}
