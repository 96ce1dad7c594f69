//! The signature trailer of one MAVLink 2 frame: reading it, computing it, appending it.
//!
//! Frame layout (MAVLink 2): STX 0xFD, len, incompat flags, compat flags, seq, sysid, compid,
//! msgid (3 bytes), payload (len), CRC (2), then, when incompat flag 0x01 is set, the 13-byte
//! signature: link id (1), timestamp (6, little-endian), signature (6). The signature is the
//! first 6 bytes of SHA-256(key ‖ every frame byte before the signature value), i.e. key ‖
//! header ‖ payload ‖ CRC ‖ link id ‖ timestamp. The CRC covers the incompat flags, so signing
//! an unsigned frame recomputes it.

use super::key::SigningKey;
use super::timestamp::SignTimestamp;
use mavlink::Message;
use mavlink::dialects::common::MavMessage;
use sha2::{Digest, Sha256};

/// Start byte of a MAVLink 1 frame.
pub const STX_V1: u8 = 0xFE;
/// Start byte of a MAVLink 2 frame.
pub const STX_V2: u8 = 0xFD;
/// Incompat flag: the frame is signed.
pub const IFLAG_SIGNED: u8 = 0x01;
/// Bytes of the signature trailer.
pub const SIGNATURE_LEN: usize = 13;
/// Bytes of the signature value (the truncated SHA-256).
pub const SIGNATURE_VALUE_LEN: usize = 6;
/// Bytes of a MAVLink 2 header including STX.
const HEADER_V2: usize = 10;
/// Bytes of a MAVLink 1 header including STX.
const HEADER_V1: usize = 6;
/// Bytes of the CRC.
const CRC_LEN: usize = 2;

/// MAVLink wire version of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WireVersion {
    /// MAVLink 1 (STX 0xFE): cannot be signed.
    V1,
    /// MAVLink 2 (STX 0xFD).
    V2,
}

/// The signature trailer of a signed frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Signature {
    /// The sender's link id.
    pub link_id: u8,
    /// The sender's timestamp.
    pub timestamp: SignTimestamp,
    /// The 6-byte signature value.
    pub value: [u8; SIGNATURE_VALUE_LEN],
}

/// What signing needs from one frame's header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameHeader {
    /// Wire version.
    pub version: WireVersion,
    /// Incompat flags (0 for MAVLink 1).
    pub incompat_flags: u8,
    /// Sender system id.
    pub system_id: u8,
    /// Sender component id.
    pub component_id: u8,
    /// Message id.
    pub message_id: u32,
    /// The signature trailer, when the signed flag is set.
    pub signature: Option<Signature>,
}

/// Why bytes are not one whole MAVLink frame signing can handle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// Neither 0xFE nor 0xFD first.
    #[error("not a MAVLink frame (first byte {0:#04x})")]
    NotAFrame(u8),
    /// The length does not match the header.
    #[error("frame is {actual} bytes but its header says {expected}")]
    Length {
        /// Bytes the header implies.
        expected: usize,
        /// Bytes given.
        actual: usize,
    },
    /// Incompat flags other than "signed" (the spec defines no other).
    #[error("unknown MAVLink 2 incompat flags {0:#04x}")]
    UnknownFlags(u8),
    /// Asked to sign a frame that cannot or need not be signed.
    #[error("only an unsigned MAVLink 2 frame can be signed")]
    NotSignable,
}

/// Reads the header (and signature trailer) of exactly one frame. Checks lengths, not the CRC
/// (the codec only hands over CRC-valid frames).
///
/// # Errors
/// [`FrameError`] when the bytes are not one whole standard frame.
pub fn parse_header(frame: &[u8]) -> Result<FrameHeader, FrameError> {
    let stx = *frame.first().ok_or(FrameError::Length { expected: HEADER_V2, actual: 0 })?;
    let (version, header_len) = match stx {
        STX_V1 => (WireVersion::V1, HEADER_V1),
        STX_V2 => (WireVersion::V2, HEADER_V2),
        other => return Err(FrameError::NotAFrame(other)),
    };
    if frame.len() < header_len {
        return Err(FrameError::Length { expected: header_len, actual: frame.len() });
    }
    let payload_len = usize::from(frame[1]);
    let flags = if version == WireVersion::V2 { frame[2] } else { 0 };
    if flags & !IFLAG_SIGNED != 0 {
        return Err(FrameError::UnknownFlags(flags));
    }
    let signed = flags & IFLAG_SIGNED != 0;
    let expected = header_len + payload_len + CRC_LEN + if signed { SIGNATURE_LEN } else { 0 };
    if frame.len() != expected {
        return Err(FrameError::Length { expected, actual: frame.len() });
    }
    let (system_id, component_id, message_id) = match version {
        WireVersion::V1 => (frame[3], frame[4], u32::from(frame[5])),
        WireVersion::V2 => {
            (frame[5], frame[6], u32::from_le_bytes([frame[7], frame[8], frame[9], 0]))
        }
    };
    let signature = signed.then(|| read_signature(frame));
    Ok(FrameHeader {
        version,
        incompat_flags: flags,
        system_id,
        component_id,
        message_id,
        signature,
    })
}

/// The trailer of a frame already known to be signed and of the right length.
fn read_signature(frame: &[u8]) -> Signature {
    let t = &frame[frame.len() - SIGNATURE_LEN..];
    let mut ts = [0u8; 6];
    ts.copy_from_slice(&t[1..7]);
    let mut value = [0u8; SIGNATURE_VALUE_LEN];
    value.copy_from_slice(&t[7..]);
    Signature { link_id: t[0], timestamp: SignTimestamp::from_le_bytes(ts), value }
}

/// SHA-256(key ‖ `signed_part`)[..6], where `signed_part` is a frame up to (excluding) its
/// signature value.
pub fn signature_value(key: &SigningKey, signed_part: &[u8]) -> [u8; SIGNATURE_VALUE_LEN] {
    let mut h = Sha256::new();
    h.update(key.as_bytes());
    h.update(signed_part);
    let digest = h.finalize();
    let mut out = [0u8; SIGNATURE_VALUE_LEN];
    out.copy_from_slice(&digest[..SIGNATURE_VALUE_LEN]);
    out
}

/// Whether a signed frame's signature value is the one `key` gives (compared in constant time).
/// `frame` must be a whole signed frame (see [`parse_header`]).
pub fn signature_matches(key: &SigningKey, frame: &[u8]) -> bool {
    let Some(split) = frame.len().checked_sub(SIGNATURE_VALUE_LEN) else {
        return false;
    };
    let (signed_part, value) = frame.split_at(split);
    let expected = signature_value(key, signed_part);
    expected.iter().zip(value).fold(0u8, |acc, (a, b)| acc | (a ^ b)) == 0
}

/// Signs an unsigned MAVLink 2 frame of the common dialect: sets the signed flag, recomputes the
/// CRC, appends link id, timestamp and signature. The bytes are those pymavlink produces for the
/// same key, link id and timestamp.
///
/// # Errors
/// [`FrameError`] when `unsigned` is not one whole unsigned MAVLink 2 frame.
pub fn sign_frame(
    unsigned: &[u8],
    key: &SigningKey,
    link_id: u8,
    timestamp: SignTimestamp,
) -> Result<Vec<u8>, FrameError> {
    let header = parse_header(unsigned)?;
    if header.version != WireVersion::V2 || header.signature.is_some() {
        return Err(FrameError::NotSignable);
    }
    let crc_at = unsigned.len() - CRC_LEN;
    let mut f = Vec::with_capacity(unsigned.len() + SIGNATURE_LEN);
    f.extend_from_slice(&unsigned[..crc_at]);
    f[2] |= IFLAG_SIGNED;
    let crc = mavlink::calculate_crc(&f[1..], MavMessage::extra_crc(header.message_id));
    f.extend_from_slice(&crc.to_le_bytes());
    f.push(link_id);
    f.extend_from_slice(&timestamp.to_le_bytes());
    let value = signature_value(key, &f);
    f.extend_from_slice(&value);
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::MAVLinkV2MessageRaw;

    /// An unsigned HEARTBEAT-sized frame built by hand (msgid 0, payload 9 bytes).
    fn unsigned_heartbeat() -> Vec<u8> {
        let mut f = vec![STX_V2, 9, 0, 0, 7, 1, 1, 0, 0, 0];
        f.extend_from_slice(&[0, 0, 0, 0, 2, 3, 0x51, 4, 3]);
        let crc = mavlink::calculate_crc(&f[1..], MavMessage::extra_crc(0));
        f.extend_from_slice(&crc.to_le_bytes());
        f
    }

    #[test]
    fn signing_agrees_with_the_mavlink_crate() {
        let key = SigningKey::from_passphrase("agree");
        let signed =
            sign_frame(&unsigned_heartbeat(), &key, 3, SignTimestamp::new(123_456)).expect("sign");
        let h = parse_header(&signed).expect("parse");
        let sig = h.signature.expect("signed");
        assert_eq!((sig.link_id, sig.timestamp.units_10us()), (3, 123_456));
        let mut buf = [0u8; mavlink::consts::MAX_FRAME_SIZE];
        buf[..signed.len()].copy_from_slice(&signed);
        let raw = MAVLinkV2MessageRaw::from_bytes_unparsed(buf);
        assert!(raw.has_valid_crc::<MavMessage>());
        let mut theirs = [0u8; 6];
        raw.calculate_signature(key.as_bytes(), &mut theirs);
        assert_eq!(theirs, sig.value);
        assert!(signature_matches(&key, &signed));
        assert!(!signature_matches(&SigningKey::from_passphrase("other"), &signed));
    }

    #[test]
    fn malformed_frames_are_errors_not_panics() {
        assert!(parse_header(&[]).is_err());
        assert_eq!(parse_header(&[0x55, 0, 0]), Err(FrameError::NotAFrame(0x55)));
        let f = unsigned_heartbeat();
        assert!(matches!(parse_header(&f[..f.len() - 1]), Err(FrameError::Length { .. })));
        let mut odd = f.clone();
        odd[2] = 0x02;
        assert_eq!(parse_header(&odd), Err(FrameError::UnknownFlags(0x02)));
        let key = SigningKey::from_passphrase("k");
        let signed = sign_frame(&f, &key, 0, SignTimestamp::new(1)).expect("sign");
        assert_eq!(
            sign_frame(&signed, &key, 0, SignTimestamp::new(2)),
            Err(FrameError::NotSignable)
        );
        assert!(!signature_matches(&key, &[1, 2]));
    }
}
