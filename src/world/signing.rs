//! MAVLink 2 signing in the world: the gate every received frame passes before any service
//! sees it, SETUP_SIGNING, and the signing of outgoing frames.
//!
//! Per frame, in this order: a sender claiming system id 0 or the vehicle's own id is dropped
//! on every link; then, when the vehicle has a key, the link's policy from `MAV_SIGN_CFG`
//! (0: nothing enforced, 1: every link except the unsigned ones, 2: every link) decides with
//! [`SigningState::verify`]; only then is the frame decoded and handled. Sans-IO: the runtime
//! passes the wall clock in as a [`SignTimestamp`] and persists what [`World::take_key_change`]
//! and [`World::signing_snapshot`] return.

use super::World;
use super::outbound::{LinkId, PeerRef};
use crate::protocol::MavId;
use crate::protocol::codec::{DecodeStats, Decoded, RawFrame, SignWith, decode_frame};
use crate::protocol::signing::{
    DEFAULT_STREAM_CAPACITY, DropReason, LinkPolicy, OwnTimestamp, SignTimestamp, SigningKey,
    SigningState, StreamKey, StreamTable, Verdict,
};
use crate::vehicle::Severity;
use mavlink::dialects::common::{MavMessage, SETUP_SIGNING_DATA};

/// The parameter that says which links enforce signing.
pub const SIGN_CFG_PARAM: &str = "MAV_SIGN_CFG";

/// The link id the vehicle puts in the signatures it sends on `link` (GCS 1, API 2, ...).
pub fn signature_link_id(link: LinkId) -> u8 {
    link.0.wrapping_add(1)
}

/// How signing starts: the key (if any), the persisted own timestamp and replay table, and
/// which links are exempt under `MAV_SIGN_CFG` = 1.
#[derive(Debug, Clone, Default)]
pub struct SigningSetup {
    /// The key from the command line or the state dir; `None`: no signing until SETUP_SIGNING.
    pub key: Option<SigningKey>,
    /// The own timestamp as persisted (never goes back).
    pub own: OwnTimestamp,
    /// The replay table as persisted.
    pub streams: Vec<(StreamKey, SignTimestamp)>,
    /// Links named by `--unsigned-link`: not enforced when `MAV_SIGN_CFG` is 1.
    pub unsigned_links: Vec<LinkId>,
    /// The local link (the API link) that may set the first key with SETUP_SIGNING.
    pub local_link: Option<LinkId>,
}

/// Why the gate dropped a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DropCause {
    /// The link enforces signing and the frame failed it.
    Signing(DropReason),
    /// The sender claimed system id 0 or the vehicle's own system id.
    SenderId(u32),
}

impl DropCause {
    /// Short words for logs.
    pub fn as_str(self) -> &'static str {
        match self {
            DropCause::Signing(r) => r.as_str(),
            DropCause::SenderId(0) => "sender system id 0",
            DropCause::SenderId(_) => "sender claims the vehicle's own system id",
        }
    }
}

/// What became of one received frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameOutcome {
    /// Decoded and handled; `authenticated` when signed with the current key and fresh.
    Handled {
        /// The sender.
        from: MavId,
        /// Signed with the vehicle's key.
        authenticated: bool,
    },
    /// Dropped before any service saw it.
    Dropped(DropCause),
    /// Passed the gate but the dialect could not parse it (counted in [`DecodeStats`]).
    Unparsable,
}

/// A frame after the signing gate.
#[derive(Debug)]
pub enum Gated {
    /// Passed and decoded; `authenticated` when signed with the current key and fresh.
    Pass {
        /// The message.
        decoded: Decoded,
        /// Signed with the vehicle's key.
        authenticated: bool,
    },
    /// Dropped before any service saw it.
    Dropped(DropCause),
    /// Passed the gate but the dialect could not parse it (counted in [`DecodeStats`]).
    Unparsable,
}

/// The sender of a decoded frame.
pub fn sender_of(decoded: &Decoded) -> MavId {
    match decoded {
        Decoded::Message { from, .. } | Decoded::UnknownCommand { from, .. } => *from,
    }
}

/// A key change the runtime must persist.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum KeyChange {
    /// A new key (store it, 0600).
    Set(SigningKey),
    /// Signing disabled (remove the stored key).
    Cleared,
}

/// What the runtime persists so a restart keeps the timestamp monotonic and the replay rule.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SigningSnapshot {
    /// [`OwnTimestamp::to_persisted`].
    pub own: u64,
    /// [`StreamTable::entries`].
    pub streams: Vec<(StreamKey, SignTimestamp)>,
}

/// Dropped-frame counts since start.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GateCounts {
    /// Dropped by the signing policy, by reason (in [`DropReason::ALL`] order).
    pub signing: [u64; 6],
    /// Dropped for a sender system id of 0 or the vehicle's own.
    pub sender_id: u64,
    /// Frames accepted as authenticated.
    pub authenticated: u64,
}

impl GateCounts {
    /// Frames dropped for `reason`.
    pub fn dropped(&self, reason: DropReason) -> u64 {
        DropReason::ALL.iter().position(|r| *r == reason).map_or(0, |i| self.signing[i])
    }
}

/// The world's signing state.
#[derive(Debug, Clone)]
pub struct Signing {
    /// `None` while the vehicle has no key.
    state: Option<SigningState>,
    /// The own timestamp and replay table kept while there is no key.
    parked: (OwnTimestamp, StreamTable),
    unsigned_links: Vec<LinkId>,
    local_link: Option<LinkId>,
    counts: GateCounts,
    key_change: Option<KeyChange>,
}

impl Default for Signing {
    fn default() -> Self {
        Self::new(SigningSetup::default())
    }
}

impl Signing {
    /// The state `setup` describes.
    pub fn new(setup: SigningSetup) -> Self {
        let streams = StreamTable::restore(DEFAULT_STREAM_CAPACITY, &setup.streams);
        let (state, parked) = match setup.key {
            Some(k) => {
                (Some(SigningState::with_streams(k, setup.own, streams)), Default::default())
            }
            None => (None, (setup.own, streams)),
        };
        Self {
            state,
            parked,
            unsigned_links: setup.unsigned_links,
            local_link: setup.local_link,
            counts: GateCounts::default(),
            key_change: None,
        }
    }

    /// Whether the vehicle has a key.
    pub fn has_key(&self) -> bool {
        self.state.is_some()
    }

    /// Drop counts.
    pub fn counts(&self) -> GateCounts {
        self.counts
    }

    fn set_key(&mut self, key: SigningKey, initial: SignTimestamp) {
        match self.state.as_mut() {
            Some(s) => s.set_key(key.clone(), initial),
            None => {
                let (mut own, streams) = std::mem::take(&mut self.parked);
                own.observe(initial);
                self.state = Some(SigningState::with_streams(key.clone(), own, streams));
            }
        }
        self.key_change = Some(KeyChange::Set(key));
    }

    fn clear_key(&mut self) {
        if let Some(s) = self.state.take() {
            self.parked = (s.own_timestamp(), s.streams().clone());
        }
        self.key_change = Some(KeyChange::Cleared);
    }
}

/// `MAV_SIGN_CFG` values.
fn sign_cfg(world: &World) -> i32 {
    world.params.get_i32(SIGN_CFG_PARAM).unwrap_or(1)
}

impl World {
    /// Sets up signing (key, persisted timestamp and replay table, exempt links).
    pub fn with_signing(mut self, setup: SigningSetup) -> Self {
        self.signing = Signing::new(setup);
        self
    }

    /// The signing state.
    pub fn signing(&self) -> &Signing {
        &self.signing
    }

    /// What `link` demands of received frames now: `None` when there is no key (nothing to
    /// check), else from `MAV_SIGN_CFG` (read per frame, so a change applies at once).
    pub fn link_policy(&self, link: LinkId) -> Option<LinkPolicy> {
        self.signing.state.as_ref()?;
        let exempt = self.signing.unsigned_links.contains(&link);
        Some(match sign_cfg(self) {
            0 => LinkPolicy::Unenforced,
            1 if exempt => LinkPolicy::Unenforced,
            _ => LinkPolicy::Enforced,
        })
    }

    /// Gates, decodes and handles one frame received on `link` from an address the runtime
    /// has not named (see the module doc). `wall` is the wall clock as a signing timestamp,
    /// `now` simulated time.
    pub fn receive_frame(
        &mut self,
        link: LinkId,
        frame: &RawFrame,
        wall: SignTimestamp,
        now: crate::time::SimTime,
        stats: &mut DecodeStats,
        out: &mut Vec<super::Outbound>,
    ) -> FrameOutcome {
        match self.gate_frame(link, frame, wall, stats) {
            Gated::Pass { decoded, authenticated } => {
                let from = sender_of(&decoded);
                self.handle_gated(link, PeerRef::UNKNOWN, decoded, authenticated, now, out);
                FrameOutcome::Handled { from, authenticated }
            }
            Gated::Dropped(cause) => FrameOutcome::Dropped(cause),
            Gated::Unparsable => FrameOutcome::Unparsable,
        }
    }

    /// The signing gate and the sender-id check for one frame received on `link`, then the
    /// decode: nothing has been handled yet (the runtime learns the sender first, so that only
    /// frames that pass make their sender a peer).
    pub fn gate_frame(
        &mut self,
        link: LinkId,
        frame: &RawFrame,
        wall: SignTimestamp,
        stats: &mut DecodeStats,
    ) -> Gated {
        let sender = frame.system_id();
        if sender == 0 || sender == u32::from(self.own.system_id) {
            self.signing.counts.sender_id += 1;
            return Gated::Dropped(DropCause::SenderId(sender));
        }
        let policy = self.link_policy(link);
        let authenticated = match (policy, self.signing.state.as_mut()) {
            (Some(p), Some(state)) => match state.verify(frame.bytes(), p, wall) {
                Verdict::Accept { authenticated, .. } => authenticated,
                Verdict::Drop { reason, .. } => {
                    let i = DropReason::ALL.iter().position(|r| *r == reason).unwrap_or(0);
                    self.signing.counts.signing[i] += 1;
                    return Gated::Dropped(DropCause::Signing(reason));
                }
            },
            _ => false,
        };
        self.signing.counts.authenticated += u64::from(authenticated);
        match decode_frame(frame, stats) {
            Some(decoded) => Gated::Pass { decoded, authenticated },
            None => Gated::Unparsable,
        }
    }

    /// Handles a frame that passed [`World::gate_frame`], from the address the runtime calls
    /// `peer` (replies go back there).
    pub fn handle_gated(
        &mut self,
        link: LinkId,
        peer: PeerRef,
        decoded: Decoded,
        authenticated: bool,
        now: crate::time::SimTime,
        out: &mut Vec<super::Outbound>,
    ) {
        match decoded {
            Decoded::Message { msg, .. } if matches!(*msg, MavMessage::SETUP_SIGNING(_)) => {
                if let MavMessage::SETUP_SIGNING(d) = *msg {
                    self.handle_setup_signing(link, &d, authenticated, out);
                }
            }
            d => self.handle_from(link, peer, d, now, out),
        }
    }

    /// SETUP_SIGNING: accepted when signed with the current key (an all-zero key disables
    /// signing), or, with no key yet, from the local link only. Never logs the key.
    fn handle_setup_signing(
        &mut self,
        link: LinkId,
        d: &SETUP_SIGNING_DATA,
        authenticated: bool,
        out: &mut Vec<super::Outbound>,
    ) {
        if !self.own.is_addressed_by(d.target_system, d.target_component) {
            return;
        }
        let key = SigningKey::from_bytes(d.secret_key);
        let initial = SignTimestamp::new(d.initial_timestamp);
        let has_key = self.signing.has_key();
        let verdict = match (authenticated, has_key, key.is_zero()) {
            (true, _, true) => Ok("Signing disabled by SETUP_SIGNING"),
            (true, _, false) => Ok("Signing key replaced by SETUP_SIGNING"),
            (false, true, _) => Err("it was not signed with the current key"),
            (false, false, true) => Err("an all-zero key disables signing, which is off already"),
            (false, false, false) if Some(link) == self.signing.local_link => {
                Ok("Signing key set by SETUP_SIGNING; signing is now on")
            }
            (false, false, false) => {
                Err("with no key set, a first key is only accepted on the API link")
            }
        };
        match verdict {
            Ok(text) => {
                if key.is_zero() {
                    self.signing.clear_key();
                } else {
                    self.signing.set_key(key, initial);
                }
                self.say(Severity::Info, text, out);
            }
            Err(why) => {
                let text = format!("SETUP_SIGNING refused: {why}");
                self.say(Severity::Warning, &text, out);
            }
        }
    }

    /// How to sign the next frame sent on `link`: `None` when there is no key or
    /// `MAV_SIGN_CFG` is 0 (frames go out unsigned). Links exempt from enforcement still get
    /// signed frames: clients that cannot sign accept them (the MAVLink C library and
    /// pymavlink without a key read signed frames and ignore the signature).
    pub fn sign_with(&mut self, link: LinkId, wall: SignTimestamp) -> Option<SignWith<'_>> {
        if sign_cfg(self) == 0 {
            return None;
        }
        let state = self.signing.state.as_mut()?;
        Some(SignWith { state, link_id: signature_link_id(link), wall })
    }

    /// The key change since the last call, for the runtime to persist.
    pub fn take_key_change(&mut self) -> Option<KeyChange> {
        self.signing.key_change.take()
    }

    /// The own timestamp and replay table to persist.
    pub fn signing_snapshot(&self) -> SigningSnapshot {
        let (own, streams) = match &self.signing.state {
            Some(s) => (s.own_timestamp(), s.streams().entries()),
            None => (self.signing.parked.0, self.signing.parked.1.entries()),
        };
        SigningSnapshot { own: own.to_persisted(), streams }
    }
}
