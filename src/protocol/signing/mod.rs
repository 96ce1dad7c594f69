//! MAVLink 2 message signing, sans-IO: keys, the signature trailer, the vehicle's own timestamp,
//! the bounded replay table, and the per-frame verdict.
//!
//! How the shell uses it: parse the key once ([`load_key_file`] or [`SigningKey::parse`]), build
//! one [`SigningState`] per vehicle with the persisted own timestamp, then for every frame the
//! codec splits out of a datagram call [`SigningState::verify`] with the link's [`LinkPolicy`]
//! and the wall clock as a [`SignTimestamp`]; only `Verdict::Accept` frames are decoded and
//! handed to the services. Outgoing frames on a link with a key go through
//! [`SigningState::sign`] (or the codec's `Encoder::encode_signed`). Nothing here reads a clock
//! or a socket; [`load_key_file`] is the one plain `std::fs` read.
mod frame;
mod key;
mod streams;
mod timestamp;
mod verify;

pub use frame::{
    FrameError, FrameHeader, IFLAG_SIGNED, SIGNATURE_LEN, Signature, WireVersion, parse_header,
    sign_frame, signature_matches,
};
pub use key::{KEY_LEN, KeyError, KeyFileError, SigningKey, load_key_file};
pub use streams::{DEFAULT_STREAM_CAPACITY, StreamCheck, StreamKey, StreamTable};
pub use timestamp::{MAX_TIMESTAMP, ONE_MINUTE, OwnTimestamp, SIGNING_EPOCH_UNIX_S, SignTimestamp};
pub use verify::{
    DropReason, LinkPolicy, MSG_RADIO_STATUS, SigningCounters, SigningState, Verdict,
};
