//! MAVLink FTP (FILE_TRANSFER_PROTOCOL): hexpilot has no file system to serve, so every request
//! is answered at once, the way a PX4 without the file gets answered, and clients fall back
//! without waiting for a timeout (MAVProxy's `param fetch` tries `@PARAM/param.pck` over FTP
//! first, then PARAM_REQUEST_LIST as soon as its open is refused):
//! * TerminateSession, ResetSessions: ACK (there is nothing to close);
//! * ListDirectory, OpenFileRO, CalcFileCRC32 (reads of a path): NAK FileNotFound;
//! * ReadFile, BurstReadFile, WriteFile, TruncateFile (need an open session): NAK
//!   InvalidSession;
//! * CreateFile, OpenFileWO, RemoveFile, CreateDirectory, RemoveDirectory, Rename: NAK
//!   FileProtected (nothing may be written);
//! * anything else: NAK UnknownCommand.
//!
//! The reply carries the request's seq + 1, its session and `req_opcode`, as the protocol asks.
//! Bounded work: one reply per request, none for replies (ACK/NAK) or requests for others.

use crate::protocol::MavId;
use mavlink::dialects::common::{FILE_TRANSFER_PROTOCOL_DATA, MavMessage};

/// MAV_FTP_OPCODE values used here.
mod op {
    pub const TERMINATE_SESSION: u8 = 1;
    pub const RESET_SESSIONS: u8 = 2;
    pub const LIST_DIRECTORY: u8 = 3;
    pub const OPEN_FILE_RO: u8 = 4;
    pub const READ_FILE: u8 = 5;
    pub const CREATE_FILE: u8 = 6;
    pub const WRITE_FILE: u8 = 7;
    pub const REMOVE_FILE: u8 = 8;
    pub const CREATE_DIRECTORY: u8 = 9;
    pub const REMOVE_DIRECTORY: u8 = 10;
    pub const OPEN_FILE_WO: u8 = 11;
    pub const TRUNCATE_FILE: u8 = 12;
    pub const RENAME: u8 = 13;
    pub const CALC_FILE_CRC32: u8 = 14;
    pub const BURST_READ_FILE: u8 = 15;
    pub const ACK: u8 = 128;
    pub const NAK: u8 = 129;
}

/// MAV_FTP_ERR values used here.
pub mod err {
    /// The session is not open.
    pub const INVALID_SESSION: u8 = 4;
    /// The opcode is not supported.
    pub const UNKNOWN_COMMAND: u8 = 7;
    /// The file may not be written.
    pub const FILE_PROTECTED: u8 = 9;
    /// No such file or directory.
    pub const FILE_NOT_FOUND: u8 = 10;
}

/// The answer to a FILE_TRANSFER_PROTOCOL request from `from` addressed to `own` (None for
/// one addressed to someone else, or for a reply).
pub fn answer(req: &FILE_TRANSFER_PROTOCOL_DATA, from: MavId, own: MavId) -> Option<MavMessage> {
    if !own.is_addressed_by(req.target_system, req.target_component) {
        return None;
    }
    let p = &req.payload;
    let (seq, session, opcode) = (u16::from_le_bytes([p[0], p[1]]), p[2], p[3]);
    let nak = |e: u8| (op::NAK, Some(e));
    let (reply_op, error) = match opcode {
        op::ACK | op::NAK => return None,
        op::TERMINATE_SESSION | op::RESET_SESSIONS => (op::ACK, None),
        op::LIST_DIRECTORY | op::OPEN_FILE_RO | op::CALC_FILE_CRC32 => nak(err::FILE_NOT_FOUND),
        op::READ_FILE | op::BURST_READ_FILE | op::WRITE_FILE | op::TRUNCATE_FILE => {
            nak(err::INVALID_SESSION)
        }
        op::CREATE_FILE
        | op::OPEN_FILE_WO
        | op::REMOVE_FILE
        | op::CREATE_DIRECTORY
        | op::REMOVE_DIRECTORY
        | op::RENAME => nak(err::FILE_PROTECTED),
        _ => nak(err::UNKNOWN_COMMAND),
    };
    let mut payload = [0u8; 251];
    payload[0..2].copy_from_slice(&seq.wrapping_add(1).to_le_bytes());
    payload[2] = session;
    payload[3] = reply_op;
    payload[5] = opcode;
    if let Some(e) = error {
        payload[4] = 1; // size: one data byte, the error
        payload[12] = e;
    }
    Some(MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
        target_network: 0,
        target_system: from.system_id,
        target_component: from.component_id,
        payload,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(opcode: u8, seq: u16) -> FILE_TRANSFER_PROTOCOL_DATA {
        let mut payload = [0u8; 251];
        payload[0..2].copy_from_slice(&seq.to_le_bytes());
        payload[2] = 3;
        payload[3] = opcode;
        FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload,
        }
    }

    const OWN: MavId = MavId { system_id: 1, component_id: 1 };
    const GCS: MavId = MavId { system_id: 255, component_id: 190 };

    #[test]
    fn open_is_refused_at_once_with_file_not_found() {
        let Some(MavMessage::FILE_TRANSFER_PROTOCOL(r)) =
            answer(&request(op::OPEN_FILE_RO, 65535), GCS, OWN)
        else {
            panic!("an answer");
        };
        assert_eq!((r.target_system, r.target_component), (255, 190));
        let p = r.payload;
        assert_eq!(u16::from_le_bytes([p[0], p[1]]), 0, "seq + 1 wraps");
        assert_eq!((p[2], p[3], p[4], p[5], p[12]), (3, op::NAK, 1, op::OPEN_FILE_RO, 10));
    }

    #[test]
    fn terminate_is_acked_and_replies_or_others_get_nothing() {
        let Some(MavMessage::FILE_TRANSFER_PROTOCOL(r)) =
            answer(&request(op::TERMINATE_SESSION, 7), GCS, OWN)
        else {
            panic!("an answer");
        };
        assert_eq!((r.payload[3], r.payload[4], r.payload[5]), (op::ACK, 0, 1));
        assert!(answer(&request(op::NAK, 1), GCS, OWN).is_none());
        let mut other = request(op::OPEN_FILE_RO, 1);
        other.target_system = 9;
        assert!(answer(&other, GCS, OWN).is_none());
        let Some(MavMessage::FILE_TRANSFER_PROTOCOL(r)) = answer(&request(200, 1), GCS, OWN) else {
            panic!("an answer");
        };
        assert_eq!(r.payload[12], err::UNKNOWN_COMMAND);
    }
}
