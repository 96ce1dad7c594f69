//! Mission, fence and rally transfer (upload, download, clear, set current), vehicle side,
//! after PX4's `mavlink_mission.cpp` (spec: mavlink-clients.md §4.7; issue 2 §6).
//!
//! A sans-IO state machine: [`MissionService::handle`] takes one received message with the
//! simulated time and the sender's ids and returns the replies (each with its destination)
//! and events; [`MissionService::poll`] drives retries and timeouts; nothing here touches a
//! socket or a clock. The upload half lives in `mission_upload.rs`, message building in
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

use super::MavId;
use super::mission_upload::{Completed, Upload};
use super::mission_wire::{ack, count, from_int, from_legacy, item_reply, kind_of, statustext};
use crate::mission::item::{MissionItem, MissionKind};
use crate::mission::store::MissionStore;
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

/// Something the runtime must act on after a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MissionEvent {
    /// The list of this kind was replaced by a complete, validated upload (persist, replan).
    Replaced(MissionKind),
    /// The list of this kind was cleared (persist, replan).
    Cleared(MissionKind),
    /// The current mission seq changed to this value (emit MISSION_CURRENT now).
    CurrentSet(u16),
}

/// What one call produced: replies with their destination (the peer they answer) and events.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MissionOutput {
    /// Messages to send, each with the peer it is addressed to.
    pub replies: Vec<(MavId, MavMessage)>,
    /// Events for the runtime, in order.
    pub events: Vec<MissionEvent>,
}

impl MissionOutput {
    pub(super) fn send(&mut self, to: MavId, msg: MavMessage) {
        self.replies.push((to, msg));
    }

    /// A MISSION_ACK with `result` plus a WARNING STATUSTEXT saying why.
    pub(super) fn refuse(&mut self, to: MavId, r: MavMissionResult, t: MavMissionType, why: &str) {
        self.send(to, ack(to, r, t));
        self.send(to, statustext(MavSeverity::MAV_SEVERITY_WARNING, why));
    }
}

/// A refusal of a complete upload: the MISSION_ACK result and a STATUSTEXT line (≤ 50 chars:
/// what failed, the value, what to do). Returned by the runtime's extra check.
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal {
    /// The MAV_MISSION_RESULT to ACK with (ACCEPTED is treated as DENIED).
    pub result: MavMissionResult,
    /// The STATUSTEXT text (cut to 50 bytes).
    pub text: String,
}

/// The runtime's extra check on a complete, otherwise valid upload (e.g. a waypoint inside a
/// no-flight zone); `Err` refuses it and leaves the stored list untouched.
pub type ExtraCheck<'a> = &'a dyn Fn(MissionKind, &[MissionItem]) -> Result<(), Refusal>;

#[derive(Debug, Clone, PartialEq)]
pub(super) struct Download {
    pub(super) partner: MavId,
    pub(super) kind: MissionKind,
    pub(super) served: Vec<bool>,
    pub(super) last_heard: SimTime,
}

#[derive(Debug, Clone, PartialEq)]
pub(super) enum Transfer {
    Idle,
    Upload(Upload),
    Download(Download),
}

impl Transfer {
    /// The peer of the transfer in progress, if any.
    fn partner(&self) -> Option<MavId> {
        match self {
            Transfer::Idle => None,
            Transfer::Upload(u) => Some(u.partner),
            Transfer::Download(d) => Some(d.partner),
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
}

impl MissionService {
    /// A service for the vehicle `own` (its autopilot component) storing at most `max_items`
    /// items per list.
    pub fn new(own: MavId, max_items: u16) -> Self {
        MissionService { own, max_items, transfer: Transfer::Idle, completed: None }
    }

    /// Whether a mission message addressed to (`ts`, `tc`) is for this vehicle: the system
    /// must be ours, the component ours, 0 or MAV_COMP_ID_MISSIONPLANNER (PX4's rule).
    pub fn is_for_us(&self, ts: u8, tc: u8) -> bool {
        ts == self.own.system_id
            && (tc == self.own.component_id || tc == 0 || tc == COMP_ID_MISSIONPLANNER)
    }

    /// Whether a transfer (upload or download) is in progress.
    pub fn busy(&self) -> bool {
        self.transfer != Transfer::Idle
    }

    /// Handles one received message from `from` (the sender's header ids) at `now`. Messages
    /// that are not mission messages for this vehicle produce nothing. `extra_check` is applied
    /// to a complete, valid upload before it replaces the stored list.
    pub fn handle(
        &mut self,
        now: SimTime,
        from: MavId,
        msg: &MavMessage,
        store: &mut MissionStore,
        extra_check: ExtraCheck<'_>,
    ) -> MissionOutput {
        let mut out = MissionOutput::default();
        self.expire(now, &mut out);
        let targets = (msg.target_system_id(), msg.target_component_id());
        let (Some(ts), Some(tc)) = targets else { return out };
        if !self.is_for_us(ts, tc) {
            return out;
        }
        let o = &mut out;
        match msg {
            MavMessage::MISSION_COUNT(d) => self.on_count(now, from, d, store, o),
            MavMessage::MISSION_ITEM_INT(d) => {
                let item = kind_of(d.mission_type).map(|k| from_int(d, k));
                let received = (d.seq, d.mission_type, item);
                self.on_item(now, from, received, true, store, extra_check, o);
            }
            MavMessage::MISSION_ITEM(d) => {
                let item = kind_of(d.mission_type).map(|k| from_legacy(d, k));
                let received = (d.seq, d.mission_type, item);
                self.on_item(now, from, received, false, store, extra_check, o);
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
            MavMessage::MISSION_CLEAR_ALL(d) => self.on_clear(from, d.mission_type, store, o),
            MavMessage::MISSION_SET_CURRENT(d) => on_set_current(from, d.seq, store, o),
            _ => {}
        }
        out
    }

    /// Drives retries (re-request after [`RETRY_TIMEOUT`]) and timeouts (abandon after
    /// [`PROTOCOL_TIMEOUT`]). Call at or after [`MissionService::next_deadline`].
    pub fn poll(&mut self, now: SimTime, _store: &MissionStore) -> MissionOutput {
        let mut out = MissionOutput::default();
        self.expire(now, &mut out);
        if let Transfer::Upload(u) = &mut self.transfer
            && now >= u.last_request_at + RETRY_TIMEOUT
        {
            u.last_request_at = now;
            out.send(u.partner, u.request());
        }
        out
    }

    /// When [`MissionService::poll`] next has something to do; `None` when idle.
    pub fn next_deadline(&self) -> Option<SimTime> {
        match &self.transfer {
            Transfer::Idle => None,
            Transfer::Upload(u) => {
                Some((u.last_request_at + RETRY_TIMEOUT).min(u.last_heard + PROTOCOL_TIMEOUT))
            }
            Transfer::Download(d) => Some(d.last_heard + PROTOCOL_TIMEOUT),
        }
    }

    /// Abandons a transfer whose peer has been silent for [`PROTOCOL_TIMEOUT`].
    fn expire(&mut self, now: SimTime, out: &mut MissionOutput) {
        match &self.transfer {
            Transfer::Upload(u) if now >= u.last_heard + PROTOCOL_TIMEOUT => {
                let why = format!("Upload timed out at item {}; resend it", u.next_seq());
                out.refuse(
                    u.partner,
                    MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
                    u.wire_type(),
                    &why,
                );
                self.transfer = Transfer::Idle;
            }
            Transfer::Download(d) if now >= d.last_heard + PROTOCOL_TIMEOUT => {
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
        now: SimTime,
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
        now: SimTime,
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

    fn on_clear(
        &mut self,
        from: MavId,
        t: MavMissionType,
        store: &mut MissionStore,
        out: &mut MissionOutput,
    ) {
        if self.deny_if_busy(from, t, out) {
            return;
        }
        let kinds = match kind_of(t) {
            Some(MissionKind::Rally) => vec![],
            Some(k) => vec![k],
            None => vec![MissionKind::Mission, MissionKind::Fence],
        };
        for k in kinds {
            store.clear(k);
            out.events.push(MissionEvent::Cleared(k));
            if k == MissionKind::Mission {
                out.events.push(MissionEvent::CurrentSet(0));
            }
        }
        self.completed = None;
        out.send(from, ack(from, MavMissionResult::MAV_MISSION_ACCEPTED, t));
    }
}

fn on_set_current(from: MavId, seq: u16, store: &mut MissionStore, out: &mut MissionOutput) {
    if store.set_current(seq) {
        out.events.push(MissionEvent::CurrentSet(seq));
    } else {
        let why = format!(
            "Set current {seq} invalid: {} items; pick one",
            store.count(MissionKind::Mission)
        );
        out.send(from, statustext(MavSeverity::MAV_SEVERITY_WARNING, &why));
    }
}
