//! Datagram bytes ⇄ MAVLink messages.
//!
//! Decoding reads every CRC-valid frame in a datagram and parses it with the common dialect.
//! The generated parser refuses a COMMAND_LONG/COMMAND_INT whose command id is not in the
//! dialect's `MavCmd` enum; those are decoded by hand into a [`CommandRequest`] so the vehicle
//! can still answer UNSUPPORTED. Everything else that does not parse is counted and dropped.
//!
//! Signing sits between splitting and parsing: [`Frames`] yields each CRC-valid [`RawFrame`]
//! (its exact bytes, wire version, incompat flags), the shell asks
//! `protocol::signing::SigningState::verify` about it, and only accepted frames go through
//! [`decode_frame`]. [`decode_datagram`] is the unsigned path (split + decode, no verdict).

use super::MavId;
use super::command::CommandRequest;
use super::signing::{FrameError, SignTimestamp, SigningState};
use mavlink::dialects::common::MavMessage;
use mavlink::{MAVLinkMessageRaw, MAVLinkV2MessageRaw, MavHeader, MavlinkVersion, Message};

/// MAVLink id of COMMAND_INT.
const MSG_COMMAND_INT: u32 = 75;
/// MAVLink id of COMMAND_LONG.
const MSG_COMMAND_LONG: u32 = 76;
/// MAVLink id of COMMAND_ACK.
const MSG_COMMAND_ACK: u32 = 77;

/// One thing decoded from a datagram.
#[derive(Debug, Clone, PartialEq)]
pub enum Decoded {
    /// A message of the common dialect.
    Message {
        /// Sender.
        from: MavId,
        /// The message.
        msg: Box<MavMessage>,
    },
    /// A command whose id the dialect does not know (decoded by hand).
    UnknownCommand {
        /// Sender.
        from: MavId,
        /// The command.
        req: CommandRequest,
    },
}

/// Counters of what decoding dropped (for debug logs and tests).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DecodeStats {
    /// Frames decoded into something useful.
    pub frames: u64,
    /// CRC-valid frames the dialect could not parse (bad enum values, sysid 0, ...).
    pub unparsable: u64,
    /// Datagrams that held no valid frame at all.
    pub garbage_datagrams: u64,
}

/// Decodes every frame in one datagram. Never panics, whatever the bytes.
pub fn decode_datagram(bytes: &[u8], stats: &mut DecodeStats) -> Vec<Decoded> {
    let mut frames = Frames::new(bytes);
    let mut out = Vec::new();
    for frame in frames.by_ref() {
        if let Some(d) = decode_frame(&frame, stats) {
            out.push(d);
        }
    }
    frames.finish(stats);
    out
}

/// One CRC-valid frame split out of a datagram, not yet parsed.
pub struct RawFrame {
    raw: MAVLinkMessageRaw,
}

impl std::fmt::Debug for RawFrame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RawFrame").field("bytes", &self.bytes()).finish()
    }
}

impl RawFrame {
    /// The frame's exact bytes (STX to CRC, plus the 13-byte signature when signed): what
    /// signing verifies.
    pub fn bytes(&self) -> &[u8] {
        match &self.raw {
            MAVLinkMessageRaw::V1(r) => r.raw_bytes(),
            MAVLinkMessageRaw::V2(r) => r.raw_bytes(),
        }
    }

    /// MAVLink 1 or 2.
    pub fn version(&self) -> MavlinkVersion {
        self.raw.version()
    }

    /// Incompat flags (0 for MAVLink 1).
    pub fn incompat_flags(&self) -> u8 {
        match &self.raw {
            MAVLinkMessageRaw::V1(_) => 0,
            MAVLinkMessageRaw::V2(r) => r.incompatibility_flags(),
        }
    }

    /// Whether the signed flag is set (the signature itself is not checked here).
    pub fn is_signed(&self) -> bool {
        self.incompat_flags() & super::signing::IFLAG_SIGNED != 0
    }

    /// The message id.
    pub fn message_id(&self) -> u32 {
        self.raw.message_id()
    }

    /// The sender's system id as the header claims it (before any check).
    pub fn system_id(&self) -> u32 {
        self.raw.system_id()
    }
}

/// The CRC-valid frames of one datagram, in order. Call [`Frames::finish`] after the loop to
/// count a datagram that held none.
pub struct Frames<'a> {
    reader: mavlink::MavlinkReader<&'a [u8]>,
    seen: usize,
}

impl<'a> Frames<'a> {
    /// Splits `datagram`.
    pub fn new(datagram: &'a [u8]) -> Self {
        // A buffer the size of the datagram (at least one frame), not the reader's default
        // 16 KiB, which would be allocated and zeroed for every datagram.
        let reader = mavlink::MavlinkReader::with_capacity(datagram.len(), datagram);
        Self { reader, seen: 0 }
    }

    /// Counts the datagram as garbage in `stats` if it held no frame.
    pub fn finish(self, stats: &mut DecodeStats) {
        if self.seen == 0 {
            stats.garbage_datagrams += 1;
        }
    }
}

impl Iterator for Frames<'_> {
    type Item = RawFrame;

    fn next(&mut self) -> Option<RawFrame> {
        let raw = self.reader.read_any_raw_message::<MavMessage>().ok()?;
        self.seen += 1;
        Some(RawFrame { raw })
    }
}

/// Parses one frame; counts it in `stats` as decoded or unparsable.
pub fn decode_frame(frame: &RawFrame, stats: &mut DecodeStats) -> Option<Decoded> {
    let d = decode_raw(&frame.raw);
    match d {
        Some(_) => stats.frames += 1,
        None => stats.unparsable += 1,
    }
    d
}

fn decode_raw(raw: &MAVLinkMessageRaw) -> Option<Decoded> {
    let system_id = u8::try_from(raw.system_id()).ok().filter(|s| *s != 0)?;
    let from = MavId { system_id, component_id: raw.component_id() };
    let (msgid, payload) = (raw.message_id(), raw.payload());
    match MavMessage::parse(raw.version(), msgid, payload) {
        Ok(msg) => Some(Decoded::Message { from, msg: Box::new(msg) }),
        Err(_) if msgid == MSG_COMMAND_LONG => {
            Some(Decoded::UnknownCommand { from, req: CommandRequest::from_long_payload(payload) })
        }
        Err(_) if msgid == MSG_COMMAND_INT => {
            Some(Decoded::UnknownCommand { from, req: CommandRequest::from_int_payload(payload) })
        }
        Err(_) => None,
    }
}

/// Encodes outgoing messages as MAVLink 2 frames from one identity, numbering them.
#[derive(Debug, Clone)]
pub struct Encoder {
    own: MavId,
    sequence: u8,
}

impl Encoder {
    /// An encoder sending as `own`.
    pub fn new(own: MavId) -> Self {
        Self { own, sequence: 0 }
    }

    fn next_header(&mut self) -> MavHeader {
        let h = MavHeader {
            system_id: u32::from(self.own.system_id),
            component_id: self.own.component_id,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        h
    }

    /// One MAVLink 2 frame holding `msg`.
    pub fn encode(&mut self, msg: &MavMessage) -> Vec<u8> {
        let header = self.next_header();
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.serialize_message(header, msg);
        raw.raw_bytes().to_vec()
    }

    /// One MAVLink 2 frame holding `msg`, signed when `sign` is given.
    pub fn encode_signed(&mut self, msg: &MavMessage, sign: Option<SignWith<'_>>) -> Vec<u8> {
        let frame = self.encode(msg);
        sign_or_keep(frame, sign)
    }

    /// [`Encoder::encode_command_ack`], signed when `sign` is given.
    pub fn encode_command_ack_signed(
        &mut self,
        command: u16,
        result: u8,
        to: MavId,
        sign: Option<SignWith<'_>>,
    ) -> Vec<u8> {
        let frame = self.encode_command_ack(command, result, to);
        sign_or_keep(frame, sign)
    }

    /// A COMMAND_ACK frame for a command id the dialect may not know (built by hand).
    pub fn encode_command_ack(&mut self, command: u16, result: u8, to: MavId) -> Vec<u8> {
        let header = self.next_header();
        // COMMAND_ACK payload: command u16, result u8, progress u8, result_param2 i32,
        // target_system u8, target_component u8; MAVLink 2 trims trailing zeros.
        let mut payload = Vec::with_capacity(10);
        payload.extend_from_slice(&command.to_le_bytes());
        payload.push(result);
        payload.push(0);
        payload.extend_from_slice(&0i32.to_le_bytes());
        payload.push(to.system_id);
        payload.push(to.component_id);
        while payload.len() > 1 && payload.last() == Some(&0) {
            payload.pop();
        }
        frame_v2(header, MSG_COMMAND_ACK, &payload, MavMessage::extra_crc(MSG_COMMAND_ACK))
    }
}

/// How to sign one outgoing frame: the vehicle's signing state, the link's id, the wall clock.
#[derive(Debug)]
pub struct SignWith<'a> {
    /// Key and own timestamp.
    pub state: &'a mut SigningState,
    /// The sending link's id (one per link).
    pub link_id: u8,
    /// The wall clock as a signing timestamp.
    pub wall: SignTimestamp,
}

fn sign_or_keep(frame: Vec<u8>, sign: Option<SignWith<'_>>) -> Vec<u8> {
    let Some(s) = sign else { return frame };
    // The encoder only builds whole unsigned MAVLink 2 frames, so signing cannot fail. If it
    // ever did, the frame goes out unsigned (a peer that enforces signing drops it; nothing the
    // vehicle receives is affected) and the error is logged.
    match s.state.sign(&frame, s.link_id, s.wall) {
        Ok(signed) => signed,
        Err(e) => {
            let e: FrameError = e;
            tracing::error!("cannot sign an outgoing frame, sending it unsigned: {e}");
            frame
        }
    }
}

/// Builds a MAVLink 2 frame by hand (header, payload, CRC with the message's CRC extra).
fn frame_v2(header: MavHeader, msgid: u32, payload: &[u8], extra_crc: u8) -> Vec<u8> {
    let mut f = Vec::with_capacity(12 + payload.len());
    f.push(mavlink::MAV_STX_V2);
    f.push(payload.len() as u8);
    f.push(0); // incompat flags
    f.push(0); // compat flags
    f.push(header.sequence);
    f.push(header.system_id as u8);
    f.push(header.component_id);
    f.extend_from_slice(&msgid.to_le_bytes()[..3]);
    f.extend_from_slice(payload);
    let crc = mavlink::calculate_crc(&f[1..], extra_crc);
    f.extend_from_slice(&crc.to_le_bytes());
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{COMMAND_LONG_DATA, MavCmd};

    fn own() -> MavId {
        MavId { system_id: 1, component_id: 1 }
    }

    #[test]
    fn round_trips_a_message_and_counts_garbage() {
        let mut enc = Encoder::new(MavId { system_id: 245, component_id: 190 });
        let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: 148.0,
            param2: f32::NAN,
            param3: f32::NAN,
            param4: f32::NAN,
            param5: f32::NAN,
            param6: f32::NAN,
            param7: f32::NAN,
            command: MavCmd::MAV_CMD_REQUEST_MESSAGE,
            target_system: 1,
            target_component: 1,
            confirmation: 0,
        });
        let mut bytes = enc.encode(&msg);
        let mut stats = DecodeStats::default();
        let out = decode_datagram(&bytes, &mut stats);
        assert_eq!(out.len(), 1);
        assert!(matches!(&out[0], Decoded::Message { from, .. } if from.system_id == 245));
        let n = bytes.len();
        bytes[n - 1] ^= 0xFF; // break the CRC
        assert!(decode_datagram(&bytes, &mut stats).is_empty());
        assert!(decode_datagram(&[0xFD, 3, 0], &mut stats).is_empty());
        assert_eq!(stats.garbage_datagrams, 2);
    }

    #[test]
    fn unknown_command_ids_decode_by_hand_and_ack_by_hand() {
        // A COMMAND_LONG with command 31999 (not in the dialect), built by hand.
        let mut payload = Vec::new();
        for p in [1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0] {
            payload.extend_from_slice(&p.to_le_bytes());
        }
        payload.extend_from_slice(&31_999u16.to_le_bytes());
        payload.extend_from_slice(&[1, 1, 0]);
        let header = MavHeader { system_id: 255, component_id: 0, sequence: 7 };
        let frame = frame_v2(header, MSG_COMMAND_LONG, &payload, MavMessage::extra_crc(76));
        let mut stats = DecodeStats::default();
        let out = decode_datagram(&frame, &mut stats);
        let Some(Decoded::UnknownCommand { req, .. }) = out.first() else {
            panic!("expected an unknown command, got {out:?}");
        };
        assert_eq!(req.command, 31_999);
        assert_eq!(req.params[6], 7.0);
        let ack = Encoder::new(own()).encode_command_ack(
            31_999,
            3,
            MavId { system_id: 255, component_id: 0 },
        );
        let back = decode_datagram(&ack, &mut stats);
        // COMMAND_ACK with an unknown command id cannot be parsed by the dialect either, but the
        // frame must be CRC-valid: it is counted as unparsable, not garbage.
        assert!(back.is_empty());
        assert_eq!(stats.unparsable, 1);
        assert_eq!(stats.garbage_datagrams, 0);
    }
}
