//! What the world asks the runtime to send, and where.

use crate::protocol::MavId;
use mavlink::dialects::common::MavMessage;

/// A link of the vehicle (index into the runtime's sockets).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct LinkId(pub u8);

/// Where an outbound message goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dest {
    /// Every peer of every link.
    AllLinks,
    /// Every peer of one link (its default remote and every address heard from).
    Link(LinkId),
    /// The address the given MAVLink identity was last heard from on this link (falls back
    /// to the whole link if it has not been heard).
    Peer(LinkId, MavId),
}

/// The payload of an outbound message.
#[expect(
    clippy::large_enum_variant,
    reason = "messages are built and sent at once; boxing would allocate per message"
)]
#[derive(Debug, Clone, PartialEq)]
pub enum Payload {
    /// A dialect message.
    Msg(MavMessage),
    /// A COMMAND_ACK for a command id the dialect does not know (encoded by hand).
    RawCommandAck {
        /// The command id.
        command: u16,
        /// MAV_RESULT.
        result: u8,
        /// Addressee.
        to: MavId,
    },
}

/// One message to send.
#[derive(Debug, Clone, PartialEq)]
pub struct Outbound {
    /// Destination.
    pub dest: Dest,
    /// The message.
    pub payload: Payload,
}

impl Outbound {
    /// A dialect message to `dest`.
    pub fn msg(dest: Dest, msg: MavMessage) -> Self {
        Self { dest, payload: Payload::Msg(msg) }
    }
}
