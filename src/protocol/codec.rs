//! Datagram bytes ⇄ MAVLink messages.
//!
//! Decoding reads every CRC-valid frame in a datagram and parses it with the common dialect.
//! The generated parser refuses a COMMAND_LONG/COMMAND_INT whose command id is not in the
//! dialect's `MavCmd` enum; those are decoded by hand into a [`CommandRequest`] so the vehicle
//! can still answer UNSUPPORTED. Everything else that does not parse is counted and dropped.

use super::MavId;
use super::command::CommandRequest;
use mavlink::dialects::common::MavMessage;
use mavlink::{MAVLinkMessageRaw, MAVLinkV2MessageRaw, MavHeader, Message};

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
    let mut reader = mavlink::MavlinkReader::new(bytes);
    let mut out = Vec::new();
    let mut any_frame = false;
    while let Ok(raw) = reader.read_any_raw_message::<MavMessage>() {
        any_frame = true;
        match decode_raw(&raw) {
            Some(d) => {
                stats.frames += 1;
                out.push(d);
            }
            None => stats.unparsable += 1,
        }
    }
    if !any_frame {
        stats.garbage_datagrams += 1;
    }
    out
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
