//! COMMAND_LONG and COMMAND_INT as one request type, and the COMMAND_ACK reply.
//!
//! MAVSDK sends unset parameters as NaN ("keep current"); [`CommandRequest::param`] returns
//! `None` for them. COMMAND_INT carries x/y as degE7 integers; COMMAND_LONG carries them as
//! float degrees in params 5/6. [`CommandRequest::lat_lon_deg`] hides the difference.

use super::MavId;
use super::convert::e7_to_deg;
use mavlink::dialects::common::{
    COMMAND_ACK_DATA, COMMAND_INT_DATA, COMMAND_LONG_DATA, MavMessage, MavResult,
};

/// A command as received, from either message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandRequest {
    /// MAV_CMD number.
    pub command: u16,
    /// Params 1..7 (for COMMAND_INT, params 5/6 are x/y as given, degE7).
    pub params: [f32; 7],
    /// `Some(frame)` for COMMAND_INT (x/y are degE7), `None` for COMMAND_LONG.
    pub int_frame: Option<u8>,
    /// COMMAND_INT x (degE7) as received; 0 for COMMAND_LONG.
    pub x: i32,
    /// COMMAND_INT y (degE7) as received; 0 for COMMAND_LONG.
    pub y: i32,
    /// Addressed system.
    pub target_system: u8,
    /// Addressed component.
    pub target_component: u8,
    /// COMMAND_LONG confirmation counter (0 for the first send and MAVSDK's retries).
    pub confirmation: u8,
}

fn f32_at(p: &[u8], off: usize) -> f32 {
    let mut b = [0u8; 4];
    for (i, x) in b.iter_mut().enumerate() {
        *x = p.get(off + i).copied().unwrap_or(0);
    }
    f32::from_le_bytes(b)
}

fn u16_at(p: &[u8], off: usize) -> u16 {
    u16::from_le_bytes([p.get(off).copied().unwrap_or(0), p.get(off + 1).copied().unwrap_or(0)])
}

fn u8_at(p: &[u8], off: usize) -> u8 {
    p.get(off).copied().unwrap_or(0)
}

impl CommandRequest {
    /// From a parsed COMMAND_LONG.
    pub fn from_long(d: &COMMAND_LONG_DATA) -> Self {
        Self {
            command: d.command as u16,
            params: [d.param1, d.param2, d.param3, d.param4, d.param5, d.param6, d.param7],
            int_frame: None,
            x: 0,
            y: 0,
            target_system: d.target_system,
            target_component: d.target_component,
            confirmation: d.confirmation,
        }
    }

    /// From a parsed COMMAND_INT.
    pub fn from_int(d: &COMMAND_INT_DATA) -> Self {
        Self {
            command: d.command as u16,
            params: [d.param1, d.param2, d.param3, d.param4, d.x as f32, d.y as f32, d.z],
            int_frame: Some(d.frame as u8),
            x: d.x,
            y: d.y,
            target_system: d.target_system,
            target_component: d.target_component,
            confirmation: 0,
        }
    }

    /// From a raw COMMAND_LONG payload (MAVLink 2 trims trailing zeros; missing bytes are 0).
    pub fn from_long_payload(p: &[u8]) -> Self {
        let mut params = [0f32; 7];
        for (i, v) in params.iter_mut().enumerate() {
            *v = f32_at(p, 4 * i);
        }
        Self {
            command: u16_at(p, 28),
            params,
            int_frame: None,
            x: 0,
            y: 0,
            target_system: u8_at(p, 30),
            target_component: u8_at(p, 31),
            confirmation: u8_at(p, 32),
        }
    }

    /// From a raw COMMAND_INT payload.
    pub fn from_int_payload(p: &[u8]) -> Self {
        let x = f32_at(p, 16).to_bits() as i32;
        let y = f32_at(p, 20).to_bits() as i32;
        Self {
            command: u16_at(p, 28),
            params: [
                f32_at(p, 0),
                f32_at(p, 4),
                f32_at(p, 8),
                f32_at(p, 12),
                x as f32,
                y as f32,
                f32_at(p, 24),
            ],
            int_frame: Some(u8_at(p, 32)),
            x,
            y,
            target_system: u8_at(p, 30),
            target_component: u8_at(p, 31),
            confirmation: 0,
        }
    }

    /// Param `n` (1-based), or `None` if NaN (MAVSDK's "unset") or out of 1..=7.
    pub fn param(&self, n: usize) -> Option<f32> {
        self.params.get(n.wrapping_sub(1)).copied().filter(|v| !v.is_nan())
    }

    /// The latitude/longitude in degrees carried by params 5/6 (COMMAND_LONG) or x/y
    /// (COMMAND_INT), if both are set and non-zero-and-finite.
    pub fn lat_lon_deg(&self) -> Option<(f64, f64)> {
        let (lat, lon) = if self.int_frame.is_some() {
            if self.x == 0 && self.y == 0 {
                return None;
            }
            (e7_to_deg(self.x), e7_to_deg(self.y))
        } else {
            let (a, b) = (self.params[4], self.params[5]);
            if !a.is_finite() || !b.is_finite() || (a == 0.0 && b == 0.0) {
                return None;
            }
            (f64::from(a), f64::from(b))
        };
        (lat.abs() <= 90.0 && lon.abs() <= 180.0).then_some((lat, lon))
    }
}

/// The COMMAND_ACK for `req` with `result`, addressed back to the requester.
pub fn ack(req: &CommandRequest, result: MavResult, to: MavId) -> Option<MavMessage> {
    let command = num_traits_from_u16(req.command)?;
    Some(MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
        command,
        result,
        progress: 0,
        result_param2: 0,
        target_system: to.system_id,
        target_component: to.component_id,
    }))
}

fn num_traits_from_u16(v: u16) -> Option<mavlink::dialects::common::MavCmd> {
    num_traits::FromPrimitive::from_u16(v)
}

/// A COMMAND_LONG as a client sends it (for headless runs and tests): `target` is addressed,
/// `p` are params 1..7, confirmation 0.
pub fn command_long(
    command: mavlink::dialects::common::MavCmd,
    target: MavId,
    p: [f32; 7],
) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        param5: p[4],
        param6: p[5],
        param7: p[6],
        command,
        target_system: target.system_id,
        target_component: target.component_id,
        confirmation: 0,
    })
}
