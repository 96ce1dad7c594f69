//! Mission, fence and rally transfer (upload, download, clear, set current), vehicle side,
//! after PX4's `mavlink_mission.cpp` (behaviour documented in docs/protocol.md).
//!
//! A sans-IO state machine: [`MissionService::handle`] takes one received message with the
//! simulated time, the sender's ids and the stored lists (read only) and returns the replies
//! (each with its destination), STATUSTEXT notices and events; [`MissionService::poll`]
//! drives retries and timeouts; nothing here touches a socket or a clock, and nothing here
//! writes the store. A complete upload (or a clear) comes out as [`MissionEvent::Commit`]: the
//! owner checks it against the rest of the vehicle (the fence, home), commits it to the store
//! and answers [`MissionService::finish_commit`] with the verdict, which yields the
//! MISSION_ACK. The upload half lives in `mission_upload.rs`, message building in
//! `mission_wire.rs`.
//!
//! Behaviour where a choice was needed (documented for docs/protocol.md):
//! - One transfer at a time per vehicle. MISSION_COUNT, MISSION_REQUEST_LIST or
//!   MISSION_CLEAR_ALL from a second peer while a transfer is in progress gets
//!   MISSION_ACK DENIED plus a STATUSTEXT. The same peer starting over (a new COUNT or
//!   REQUEST_LIST) abandons its own transfer and starts the new one (PX4 ignores it instead).
//! - An upload silent for 5 s is abandoned with MISSION_ACK OPERATION_CANCELLED plus a
//!   STATUSTEXT (PX4 only sends a STATUSTEXT); the stored list is unchanged.
//! - Item requests (MISSION_REQUEST_INT / MISSION_REQUEST) are answered from the store
//!   whenever the seq is valid, in any order, with or without a preceding REQUEST_LIST.
//! - Rally points are not stored: their count is 0, uploads get MAV_MISSION_UNSUPPORTED.
//! - `opaque_id` is always 0 ("not supported").
// Legacy MISSION_ITEM / MISSION_REQUEST / MISSION_SET_CURRENT are deprecated in common.xml but
// pymavlink scripts and MAVSDK still use them (spec §4.1, §4.6).
#![allow(deprecated)]

use super::mission_upload::{Completed, Upload};
use super::mission_wire::{ack, count, from_int, from_legacy, item_reply, kind_of};
use super::{MavId, Notice};
use crate::mission::item::{MissionItem, MissionKind};
use crate::mission::store::MissionStore;
use crate::mission::validate::ValidationError;
use crate::time::{SimDuration, SimTime};
use mavlink::Message;
use mavlink::dialects::common::{MavMessage, MavMissionResult, MavMissionType, MavSeverity};

/// Re-request an item after this long without it (PX4 MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT).
pub const RETRY_TIMEOUT: SimDuration = SimDuration::from_millis(250);
/// Abandon a transfer after this long without hearing from the peer
/// (PX4 MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT).
pub const PROTOCOL_TIMEOUT: SimDuration = SimDuration::from_secs(5);
/// MAV_COMP_ID_MISSIONPLANNER: mission messages addressed to it are ours too.
pub const COMP_ID_MISSIONPLANNER: u8 = 190;

/// A change to the stored lists that a transfer has asked for.
#[derive(Debug, Clone, PartialEq)]
pub enum MissionChange {
    /// Replace the list of `kind` with `items` (complete and valid as a list: seq, frames,
    /// coordinates, fence vertex counts).
    Replace {
        /// The list written.
        kind: MissionKind,
        /// Its items, seq 0..n−1.
        items: Vec<MissionItem>,
    },
    /// Clear these lists (MISSION_CLEAR_ALL, or MISSION_COUNT 0).
    Clear(Vec<MissionKind>),
}

/// Something the owner of the store must act on after a message.
#[derive(Debug, Clone, PartialEq)]
pub enum MissionEvent {
    /// Check and commit this change, then call [`MissionService::finish_commit`] with the
    /// verdict; the service holds the transfer (and its ACK) until then.
    Commit(MissionChange),
    /// MISSION_SET_CURRENT asked for this mission seq; the owner sets it (and emits
    /// MISSION_CURRENT) or refuses it.
    SetCurrent(u16),
}

/// What one call produced: replies with their destination (the peer they answer), STATUSTEXT
/// notices and events, each in order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MissionOutput {
    /// Messages to send, each with the peer it is addressed to.
    pub replies: Vec<(MavId, MavMessage)>,
    /// STATUSTEXTs to send (after the replies).
    pub notices: Vec<Notice>,
    /// Events for the owner of the store, in order.
    pub events: Vec<MissionEvent>,
}

impl MissionOutput {
    pub(super) fn send(&mut self, to: MavId, msg: MavMessage) {
        self.replies.push((to, msg));
    }

    /// A WARNING STATUSTEXT.
    pub(super) fn warn(&mut self, text: impl Into<String>) {
        self.notices
            .push(Notice { severity: MavSeverity::MAV_SEVERITY_WARNING, text: text.into() });
    }

    /// A MISSION_ACK with `result` plus a WARNING STATUSTEXT saying why.
    pub(super) fn refuse(&mut self, to: MavId, r: MavMissionResult, t: MavMissionType, why: &str) {
        self.send(to, ack(to, r, t));
        self.warn(why);
    }

    /// Appends another output (replies, notices and events keep their order).
    pub fn append(&mut self, other: MissionOutput) {
        self.replies.extend(other.replies);
        self.notices.extend(other.notices);
        self.events.extend(other.events);
    }
}

/// A refusal of a complete upload: the MISSION_ACK result and the STATUSTEXT line (what failed,
/// the value, what to do).
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal {
    /// The MAV_MISSION_RESULT to ACK with (ACCEPTED is treated as DENIED).
    pub result: MavMissionResult,
    /// The STATUSTEXT text.
    pub text: String,
}

impl Refusal {
    /// The refusal for a list validation error, with its MAV_MISSION_RESULT.
    pub fn from_validation(e: &ValidationError) -> Self {
        Refusal { result: super::mission_upload::result_for(e.field()), text: e.to_string() }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub(super) struct Download {
    pub(super) partner: MavId,
    pub(super) kind: MissionKind,
    pub(super) served: Vec<bool>,
    pub(super) last_heard: Stamp,
}

/// A complete change handed to the owner, waiting for its verdict (the ACK goes out then).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Committing {
    pub(super) partner: MavId,
    /// The wire type to echo in the ACK.
    pub(super) wire_type: MavMissionType,
    /// For an upload: its kind and last seq (so a repeated last item is re-ACKed later).
    pub(super) upload: Option<(MissionKind, u16)>,
}

#[derive(Debug, Clone, PartialEq)]
pub(super) enum Transfer {
    Idle,
    Upload(Upload),
    Download(Download),
    Committing(Committing),
}

impl Transfer {
    /// The peer of the transfer in progress, if any.
    fn partner(&self) -> Option<MavId> {
        match self {
            Transfer::Idle => None,
            Transfer::Upload(u) => Some(u.partner),
            Transfer::Download(d) => Some(d.partner),
            Transfer::Committing(c) => Some(c.partner),
        }
    }
}

/// The vehicle-side mission transfer state machine (one per vehicle).
#[derive(Debug, Clone)]
pub struct MissionService {
    pub(super) own: MavId,
    pub(super) max_items: u16,
    pub(super) transfer: Transfer,
    pub(super) completed: Option<Completed>,
    /// The runtime's wall clock, if it gives one.
    pub(super) wall: Option<SimTime>,
}

/// A moment on both clocks: simulated time and the runtime's monotonic wall clock (as µs
/// since start). A protocol timeout fires only when its duration has passed on both, so a
/// fast `--speedup` or a loaded machine never cancels a transfer before a client could have
/// answered in wall time; with the wall clock equal to the simulated one (tests) it is plain
/// simulated time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stamp {
    /// Simulated time.
    pub sim: SimTime,
    /// Wall time since the runtime started, µs.
    pub wall: SimTime,
}

impl Stamp {
    /// Whether `d` has passed since `since` on both clocks.
    pub fn passed(self, since: Stamp, d: SimDuration) -> bool {
        self.sim >= since.sim + d && self.wall >= since.wall + d
    }
}

impl MissionService {
    /// A service for the vehicle `own` (its autopilot component) storing at most `max_items`
    /// items per list.
    pub fn new(own: MavId, max_items: u16) -> Self {
        MissionService { own, max_items, transfer: Transfer::Idle, completed: None, wall: None }
    }

    /// Changes the item limit (MIS_ITEMS_MAX set at run time); the next MISSION_COUNT is
    /// checked against it, a transfer in progress keeps the count it was started with.
    pub fn set_max_items(&mut self, max_items: u16) {
        self.max_items = max_items;
    }

    /// Whether a mission message addressed to (`ts`, `tc`) is for this vehicle: the system
    /// must be ours, the component ours, 0 or MAV_COMP_ID_MISSIONPLANNER (PX4's rule).
    pub fn is_for_us(&self, ts: u8, tc: u8) -> bool {
        ts == self.own.system_id
            && (tc == self.own.component_id || tc == 0 || tc == COMP_ID_MISSIONPLANNER)
    }

    /// Tells the service the runtime's monotonic wall clock (µs since start). Until it is
    /// called the wall clock is taken to be the simulated one (tests, `fly`).
    pub fn set_wall(&mut self, wall: SimTime) {
        self.wall = Some(wall);
    }

    fn stamp(&self, now: SimTime) -> Stamp {
        Stamp { sim: now, wall: self.wall.unwrap_or(now) }
    }

    /// The peer of the transfer in progress, if any.
    pub fn partner(&self) -> Option<MavId> {
        self.transfer.partner()
    }

    /// Whether a transfer (upload or download) is in progress.
    pub fn busy(&self) -> bool {
        self.transfer != Transfer::Idle
    }

    /// Handles one received message from `from` (the sender's header ids) at `now`, reading
    /// the stored lists from `store`. Messages that are not mission messages for this vehicle
    /// produce nothing. A complete upload or a clear comes out as [`MissionEvent::Commit`].
    pub fn handle(
        &mut self,
        now: SimTime,
        from: MavId,
        msg: &MavMessage,
        store: &MissionStore,
    ) -> MissionOutput {
        let mut out = MissionOutput::default();
        let now = self.stamp(now);
        self.expire(now, &mut out);
        let targets = (msg.target_system_id(), msg.target_component_id());
        let (Some(ts), Some(tc)) = targets else { return out };
        if !self.is_for_us(ts, tc) {
            return out;
        }
        let o = &mut out;
        match msg {
            MavMessage::MISSION_COUNT(d) => self.on_count(now, from, d, o),
            MavMessage::MISSION_ITEM_INT(d) => {
                let item = kind_of(d.mission_type).map(|k| from_int(d, k));
                let received = (d.seq, d.mission_type, item);
                self.on_item(now, from, received, true, o);
            }
            MavMessage::MISSION_ITEM(d) => {
                let item = kind_of(d.mission_type).map(|k| from_legacy(d, k));
                let received = (d.seq, d.mission_type, item);
                self.on_item(now, from, received, false, o);
            }
            MavMessage::MISSION_REQUEST_INT(d) => {
                self.on_request(now, from, d.seq, d.mission_type, true, store, o);
            }
            MavMessage::MISSION_REQUEST(d) => {
                self.on_request(now, from, d.seq, d.mission_type, false, store, o);
            }
            MavMessage::MISSION_REQUEST_LIST(d) => {
                self.on_request_list(now, from, d.mission_type, store, o);
            }
            MavMessage::MISSION_ACK(d) => self.on_ack(now, from, d.mavtype, o),
            MavMessage::MISSION_CLEAR_ALL(d) => self.on_clear(from, d.mission_type, o),
            MavMessage::MISSION_SET_CURRENT(d) => o.events.push(MissionEvent::SetCurrent(d.seq)),
            _ => {}
        }
        out
    }

    /// The owner's verdict on the change of the last [`MissionEvent::Commit`]: `Ok` once it is
    /// committed to the store, or the refusal (the store must then be as it was). Yields the
    /// MISSION_ACK (and the refusal's STATUSTEXT). Without a change waiting, nothing.
    pub fn finish_commit(&mut self, verdict: Result<(), Refusal>) -> MissionOutput {
        let mut out = MissionOutput::default();
        let Transfer::Committing(c) = std::mem::replace(&mut self.transfer, Transfer::Idle) else {
            return out;
        };
        let (to, t) = (c.partner, c.wire_type);
        let result = match verdict {
            Ok(()) => {
                out.send(to, ack(to, MavMissionResult::MAV_MISSION_ACCEPTED, t));
                MavMissionResult::MAV_MISSION_ACCEPTED
            }
            Err(r) => {
                let result = match r.result {
                    MavMissionResult::MAV_MISSION_ACCEPTED => MavMissionResult::MAV_MISSION_DENIED,
                    other => other,
                };
                out.refuse(to, result, t, &r.text);
                result
            }
        };
        self.completed =
            c.upload.map(|(kind, last_seq)| Completed::new(to, kind, last_seq, result));
        out
    }

    /// Hands a complete change to the owner and waits for its verdict.
    pub(super) fn commit(
        &mut self,
        partner: MavId,
        wire_type: MavMissionType,
        upload: Option<(MissionKind, u16)>,
        change: MissionChange,
        out: &mut MissionOutput,
    ) {
        self.completed = None;
        self.transfer = Transfer::Committing(Committing { partner, wire_type, upload });
        out.events.push(MissionEvent::Commit(change));
    }

    /// Drives retries (re-request after [`RETRY_TIMEOUT`]) and timeouts (abandon after
    /// [`PROTOCOL_TIMEOUT`]). Call at or after [`MissionService::next_deadline`].
    pub fn poll(&mut self, now: SimTime) -> MissionOutput {
        let mut out = MissionOutput::default();
        let now = self.stamp(now);
        self.expire(now, &mut out);
        if let Transfer::Upload(u) = &mut self.transfer
            && now.passed(u.last_request_at, RETRY_TIMEOUT)
        {
            u.last_request_at = now;
            out.send(u.partner, u.request());
        }
        out
    }

    /// When [`MissionService::poll`] next has something to do; `None` when idle.
    pub fn next_deadline(&self) -> Option<SimTime> {
        match &self.transfer {
            Transfer::Idle | Transfer::Committing(_) => None,
            Transfer::Upload(u) => {
                let retry = u.last_request_at.sim + RETRY_TIMEOUT;
                Some(retry.min(u.last_heard.sim + PROTOCOL_TIMEOUT))
            }
            Transfer::Download(d) => Some(d.last_heard.sim + PROTOCOL_TIMEOUT),
        }
    }

    /// Abandons a transfer whose peer has been silent for [`PROTOCOL_TIMEOUT`].
    fn expire(&mut self, now: Stamp, out: &mut MissionOutput) {
        match &self.transfer {
            Transfer::Upload(u) if now.passed(u.last_heard, PROTOCOL_TIMEOUT) => {
                let why = format!("Upload timed out at item {}; resend it", u.next_seq());
                out.refuse(
                    u.partner,
                    MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
                    u.wire_type(),
                    &why,
                );
                self.transfer = Transfer::Idle;
            }
            Transfer::Download(d) if now.passed(d.last_heard, PROTOCOL_TIMEOUT) => {
                self.transfer = Transfer::Idle;
            }
            _ => {}
        }
    }

    /// If another peer's transfer is in progress, refuses with DENIED and returns true. The
    /// same peer's own transfer is abandoned (it is starting over).
    pub(super) fn deny_if_busy(
        &mut self,
        from: MavId,
        t: MavMissionType,
        out: &mut MissionOutput,
    ) -> bool {
        match self.transfer.partner() {
            Some(p) if p != from => {
                out.refuse(
                    from,
                    MavMissionResult::MAV_MISSION_DENIED,
                    t,
                    "Busy: another transfer running; retry later",
                );
                true
            }
            Some(_) => {
                self.transfer = Transfer::Idle;
                false
            }
            None => false,
        }
    }

    fn on_request_list(
        &mut self,
        now: Stamp,
        from: MavId,
        t: MavMissionType,
        store: &MissionStore,
        out: &mut MissionOutput,
    ) {
        let Some(kind) = kind_of(t) else {
            out.refuse(
                from,
                MavMissionResult::MAV_MISSION_ERROR,
                t,
                "List type ALL invalid; request 0, 1 or 2",
            );
            return;
        };
        if self.deny_if_busy(from, t, out) {
            return;
        }
        let n = store.count(kind);
        out.send(from, count(from, n, kind));
        if n > 0 {
            let served = vec![false; usize::from(n)];
            self.transfer =
                Transfer::Download(Download { partner: from, kind, served, last_heard: now });
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn on_request(
        &mut self,
        now: Stamp,
        from: MavId,
        seq: u16,
        t: MavMissionType,
        int_mode: bool,
        store: &MissionStore,
        out: &mut MissionOutput,
    ) {
        let Some(kind) = kind_of(t) else {
            out.refuse(
                from,
                MavMissionResult::MAV_MISSION_ERROR,
                t,
                "Request type ALL invalid; use 0, 1 or 2",
            );
            return;
        };
        if matches!(&self.transfer, Transfer::Upload(u) if u.partner == from) {
            return; // the peer is uploading to us; a request from it makes no sense
        }
        let items = store.items(kind);
        let Some(it) = items.get(usize::from(seq)) else {
            let why = format!("Request for item {seq}: list has {}", items.len());
            out.refuse(from, MavMissionResult::MAV_MISSION_INVALID_SEQUENCE, t, &why);
            return;
        };
        let current = kind == MissionKind::Mission && seq == store.current_seq();
        match item_reply(from, it, current, int_mode) {
            Some(m) => out.send(from, m),
            None => {
                let why = format!("Item {seq}: cmd {} unknown; clear, reupload", it.command);
                out.refuse(from, MavMissionResult::MAV_MISSION_ERROR, t, &why);
            }
        }
        if let Transfer::Download(d) = &mut self.transfer
            && d.partner == from
            && d.kind == kind
        {
            d.last_heard = now;
            if let Some(s) = d.served.get_mut(usize::from(seq)) {
                *s = true;
            }
            if d.served.iter().all(|s| *s) {
                self.transfer = Transfer::Idle;
            }
        }
    }

    fn on_clear(&mut self, from: MavId, t: MavMissionType, out: &mut MissionOutput) {
        if self.deny_if_busy(from, t, out) {
            return;
        }
        let kinds = match kind_of(t) {
            Some(MissionKind::Rally) => vec![],
            Some(k) => vec![k],
            None => vec![MissionKind::Mission, MissionKind::Fence],
        };
        self.clear_lists(from, t, kinds, out);
    }

    /// Asks the owner to clear `kinds` (nothing to clear: ACCEPTED at once, as PX4 does for
    /// rally points it does not store).
    pub(super) fn clear_lists(
        &mut self,
        from: MavId,
        t: MavMissionType,
        kinds: Vec<MissionKind>,
        out: &mut MissionOutput,
    ) {
        if kinds.is_empty() {
            self.completed = None;
            return out.send(from, ack(from, MavMissionResult::MAV_MISSION_ACCEPTED, t));
        }
        self.commit(from, t, None, MissionChange::Clear(kinds), out);
    }
}
