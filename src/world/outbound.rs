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
    /// The source address of a request (the runtime's handle for it), on this link, for the
    /// given identity: replies go back where the request came from, whatever was heard
    /// since. The runtime falls back to [`Dest::Peer`] if it no longer knows the handle.
    Reply(LinkId, PeerRef, MavId),
}

/// An opaque handle for the source address of a datagram, assigned by the runtime (the core
/// never sees addresses). [`PeerRef::UNKNOWN`] means "no address known" (tests, `fly`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct PeerRef(pub u64);

impl PeerRef {
    /// No known source address.
    pub const UNKNOWN: PeerRef = PeerRef(0);

    /// Replies to a request from `(link, id)` heard at this handle.
    pub fn reply(self, link: LinkId, id: MavId) -> Dest {
        if self == PeerRef::UNKNOWN { Dest::Peer(link, id) } else { Dest::Reply(link, self, id) }
    }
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
