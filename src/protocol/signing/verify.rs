//! The vehicle's signing state: verifies each received frame against its link's policy before
//! any service sees it, and signs outgoing frames.
//!
//! One [`SigningState`] per vehicle, shared by its links: one key, one own timestamp, one replay
//! table (so a signed frame captured on one link and replayed on another is still a replay).

use super::frame::{self, FrameError, WireVersion};
use super::key::SigningKey;
use super::streams::{StreamCheck, StreamKey, StreamTable};
use super::timestamp::{ONE_MINUTE, OwnTimestamp, SignTimestamp};

/// MAVLink id of RADIO_STATUS, accepted unsigned as the spec recommends (telemetry radios
/// inject it and cannot sign).
pub const MSG_RADIO_STATUS: u32 = 109;

/// What a link demands of received frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkPolicy {
    /// Only correctly signed, fresh MAVLink 2 frames pass (and unsigned RADIO_STATUS).
    Enforced,
    /// Everything passes; signed frames are still checked so the verdict can say whether the
    /// sender holds the key.
    Unenforced,
}

/// Why an enforced link dropped a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum DropReason {
    /// MAVLink 2 without a signature.
    Unsigned,
    /// Signed, but not with the vehicle's key (or altered).
    BadSignature,
    /// Timestamp not newer than the last accepted one of its stream.
    Replay,
    /// A stream not seen before whose timestamp is more than a minute behind the vehicle's own.
    StaleNewStream,
    /// MAVLink 1, which cannot be signed.
    Mavlink1,
    /// Not one whole standard MAVLink frame (unknown incompat flags, wrong length).
    Malformed,
}

impl DropReason {
    /// Every reason, in counter order.
    pub const ALL: [DropReason; 6] = [
        DropReason::Unsigned,
        DropReason::BadSignature,
        DropReason::Replay,
        DropReason::StaleNewStream,
        DropReason::Mavlink1,
        DropReason::Malformed,
    ];

    /// Short words for logs.
    pub fn as_str(self) -> &'static str {
        match self {
            DropReason::Unsigned => "unsigned",
            DropReason::BadSignature => "bad signature",
            DropReason::Replay => "replayed",
            DropReason::StaleNewStream => "stale new stream",
            DropReason::Mavlink1 => "MAVLink 1",
            DropReason::Malformed => "malformed",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// The decision on one received frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Hand the frame to the services.
    Accept {
        /// The signature verified and the timestamp was fresh: the sender holds the key
        /// (what SETUP_SIGNING requires).
        authenticated: bool,
        /// The signed stream, for signed frames.
        stream: Option<StreamKey>,
    },
    /// Drop the frame: no service sees it.
    Drop {
        /// Why.
        reason: DropReason,
        /// The signed stream, for signed frames.
        stream: Option<StreamKey>,
    },
}

impl Verdict {
    /// Whether the frame goes to the services.
    pub fn is_accept(&self) -> bool {
        matches!(self, Verdict::Accept { .. })
    }

    /// The signed stream, for signed frames.
    pub fn stream(&self) -> Option<StreamKey> {
        match self {
            Verdict::Accept { stream, .. } | Verdict::Drop { stream, .. } => *stream,
        }
    }

    /// Whether it was accepted as authenticated.
    pub fn is_authenticated(&self) -> bool {
        matches!(self, Verdict::Accept { authenticated: true, .. })
    }
}

/// Counts of verdicts since start.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SigningCounters {
    /// Frames accepted as authenticated.
    pub authenticated: u64,
    /// Frames accepted without authentication (unenforced link, or unsigned RADIO_STATUS).
    pub unauthenticated: u64,
    dropped: [u64; 6],
}

impl SigningCounters {
    /// Frames dropped for `reason`.
    pub fn dropped(&self, reason: DropReason) -> u64 {
        self.dropped[reason.index()]
    }

    /// Frames dropped for any reason.
    pub fn dropped_total(&self) -> u64 {
        self.dropped.iter().sum()
    }
}

/// The vehicle's key, own timestamp, replay table and counters.
#[derive(Debug, Clone)]
pub struct SigningState {
    key: SigningKey,
    own: OwnTimestamp,
    streams: StreamTable,
    counters: SigningCounters,
}

impl SigningState {
    /// Signing with `key`, continuing the own timestamp `own` (see
    /// [`OwnTimestamp::from_persisted`]), remembering at most `stream_capacity` streams.
    pub fn new(key: SigningKey, own: OwnTimestamp, stream_capacity: usize) -> Self {
        Self {
            key,
            own,
            streams: StreamTable::with_capacity(stream_capacity),
            counters: SigningCounters::default(),
        }
    }

    /// Like [`SigningState::new`], with a replay table restored after a restart.
    pub fn with_streams(key: SigningKey, own: OwnTimestamp, streams: StreamTable) -> Self {
        Self { key, own, streams, counters: SigningCounters::default() }
    }

    /// Decides on one received frame (`frame`: its exact bytes, e.g. the codec's
    /// `RawFrame::bytes`). `wall` is the wall clock as a signing timestamp.
    pub fn verify(&mut self, frame: &[u8], policy: LinkPolicy, wall: SignTimestamp) -> Verdict {
        let verdict = self.decide(frame, policy, wall);
        match verdict {
            Verdict::Accept { authenticated: true, .. } => self.counters.authenticated += 1,
            Verdict::Accept { authenticated: false, .. } => self.counters.unauthenticated += 1,
            Verdict::Drop { reason, .. } => self.counters.dropped[reason.index()] += 1,
        }
        verdict
    }

    fn decide(&mut self, frame: &[u8], policy: LinkPolicy, wall: SignTimestamp) -> Verdict {
        let enforced = policy == LinkPolicy::Enforced;
        let refuse = |reason, stream| {
            if enforced {
                Verdict::Drop { reason, stream }
            } else {
                Verdict::Accept { authenticated: false, stream }
            }
        };
        let header = match frame::parse_header(frame) {
            Ok(h) => h,
            Err(_) => return refuse(DropReason::Malformed, None),
        };
        if header.version == WireVersion::V1 {
            return refuse(DropReason::Mavlink1, None);
        }
        let Some(sig) = header.signature else {
            if header.message_id == MSG_RADIO_STATUS {
                return Verdict::Accept { authenticated: false, stream: None };
            }
            return refuse(DropReason::Unsigned, None);
        };
        let stream = StreamKey {
            system_id: header.system_id,
            component_id: header.component_id,
            link_id: sig.link_id,
        };
        if !frame::signature_matches(&self.key, frame) {
            return refuse(DropReason::BadSignature, Some(stream));
        }
        match self.streams.check(stream, sig.timestamp) {
            StreamCheck::Replay => return refuse(DropReason::Replay, Some(stream)),
            StreamCheck::New => {
                let now = self.own.current(wall).units_10us();
                if sig.timestamp.units_10us().saturating_add(ONE_MINUTE) < now {
                    return refuse(DropReason::StaleNewStream, Some(stream));
                }
            }
            StreamCheck::Newer => {}
        }
        self.streams.accept(stream, sig.timestamp);
        self.own.observe(sig.timestamp);
        Verdict::Accept { authenticated: true, stream: Some(stream) }
    }

    /// Signs an unsigned MAVLink 2 frame for the link with id `link_id`, with the next own
    /// timestamp (`max(wall, last + 1)`).
    ///
    /// # Errors
    /// [`FrameError`] when `unsigned` is not one whole unsigned MAVLink 2 frame.
    pub fn sign(
        &mut self,
        unsigned: &[u8],
        link_id: u8,
        wall: SignTimestamp,
    ) -> Result<Vec<u8>, FrameError> {
        frame::parse_header(unsigned)?;
        let timestamp = self.own.next(wall);
        frame::sign_frame(unsigned, &self.key, link_id, timestamp)
    }

    /// Replaces the key (SETUP_SIGNING); the own timestamp moves up to `initial` if that is
    /// later. The replay table is kept: old frames stay replays.
    pub fn set_key(&mut self, key: SigningKey, initial: SignTimestamp) {
        self.key = key;
        self.own.observe(initial);
    }

    /// The key (to persist it).
    pub fn key(&self) -> &SigningKey {
        &self.key
    }

    /// The own timestamp (persist [`OwnTimestamp::to_persisted`] regularly and at exit).
    pub fn own_timestamp(&self) -> OwnTimestamp {
        self.own
    }

    /// The replay table.
    pub fn streams(&self) -> &StreamTable {
        &self.streams
    }

    /// Verdict counts.
    pub fn counters(&self) -> SigningCounters {
        self.counters
    }
}
