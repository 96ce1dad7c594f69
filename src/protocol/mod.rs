//! The MAVLink protocol services as sans-IO state machines: a message and `now` in, messages
//! out. Nothing here touches a socket or a clock.
pub mod codec;
pub mod command;
pub mod mission_protocol;
pub mod mission_upload;
pub mod mission_wire;
pub mod param_protocol;
pub mod setpoint;
pub mod signing;

pub use crate::mav::{MavId, units as convert};

use mavlink::dialects::common::MavSeverity;

/// A STATUSTEXT for the owner to send (it chunks long texts, numbers them and sends
/// them to every link, so every ground station learns why a request was refused).
#[derive(Debug, Clone, PartialEq)]
pub struct Notice {
    /// MAV_SEVERITY.
    pub severity: MavSeverity,
    /// One readable line: what failed, the value, what to do.
    pub text: String,
}
