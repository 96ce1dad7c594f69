//! The upload half of the mission service (the ground station writes a list to the vehicle):
//! MISSION_COUNT → MISSION_REQUEST_INT(0..n−1) → items → whole-list validation → a
//! [`MissionEvent::Commit`](super::mission_protocol::MissionEvent::Commit) for the owner of the store → its verdict → MISSION_ACK. Uploads
//! are atomic: items collect here and reach the owner only as a complete, valid list.

use super::MavId;
use super::mission_protocol::{MissionChange, MissionOutput, MissionService, Refusal, Transfer};
use super::mission_wire::{ack, kind_of, request, wire_type};
use crate::mission::item::{MissionItem, MissionKind};
use crate::mission::validate::{Field, validate_list};
use crate::time::SimTime;
use mavlink::dialects::common::{MISSION_COUNT_DATA, MavMessage, MavMissionResult, MavMissionType};

/// An upload in progress.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Upload {
    /// The uploading peer; requests go to it and only its items count.
    pub(super) partner: MavId,
    /// The list being written.
    pub(super) kind: MissionKind,
    /// Announced item count (1..=max_items).
    pub(super) count: u16,
    /// Items received so far, seq 0..items.len().
    pub(super) items: Vec<MissionItem>,
    /// Request with MISSION_REQUEST_INT (true) or legacy MISSION_REQUEST (false).
    pub(super) int_mode: bool,
    /// When the outstanding request was last sent.
    pub(super) last_request_at: SimTime,
    /// When the partner was last heard.
    pub(super) last_heard: SimTime,
}

impl Upload {
    /// The seq being requested.
    pub(super) fn next_seq(&self) -> u16 {
        u16::try_from(self.items.len()).unwrap_or(u16::MAX)
    }

    /// The wire mission type of the list being written.
    pub(super) fn wire_type(&self) -> MavMissionType {
        wire_type(self.kind)
    }

    /// The request for the next item, in the current mode.
    pub(super) fn request(&self) -> MavMessage {
        request(self.partner, self.next_seq(), self.kind, self.int_mode)
    }
}

/// The outcome of the last finished upload, so a repeated last item is re-ACKed.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Completed {
    partner: MavId,
    kind: MissionKind,
    last_seq: u16,
    result: MavMissionResult,
}

impl Completed {
    pub(super) fn new(
        partner: MavId,
        kind: MissionKind,
        last_seq: u16,
        r: MavMissionResult,
    ) -> Self {
        Completed { partner, kind, last_seq, result: r }
    }
}

/// A received item: (seq, wire mission type, the converted item if the type is a list kind).
pub(super) type Received = (u16, MavMissionType, Option<MissionItem>);

/// The MAV_MISSION_RESULT for a validation problem.
pub(super) fn result_for(field: Field) -> MavMissionResult {
    match field {
        Field::Sequence => MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
        Field::Frame => MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME,
        Field::Command => MavMissionResult::MAV_MISSION_UNSUPPORTED,
        Field::Param1 => MavMissionResult::MAV_MISSION_INVALID_PARAM1,
        Field::Param2 => MavMissionResult::MAV_MISSION_INVALID_PARAM2,
        Field::X => MavMissionResult::MAV_MISSION_INVALID_PARAM5_X,
        Field::Y => MavMissionResult::MAV_MISSION_INVALID_PARAM6_Y,
        Field::Z => MavMissionResult::MAV_MISSION_INVALID_PARAM7,
    }
}

impl MissionService {
    /// MISSION_COUNT: start (or restart) an upload, clear on count 0, refuse rally and
    /// oversize lists.
    pub(super) fn on_count(
        &mut self,
        now: SimTime,
        from: MavId,
        d: &MISSION_COUNT_DATA,
        out: &mut MissionOutput,
    ) {
        let t = d.mission_type;
        let Some(kind) = kind_of(t) else {
            let why = "Upload type ALL invalid; send 0 or 1";
            return out.refuse(from, MavMissionResult::MAV_MISSION_ERROR, t, why);
        };
        if let Transfer::Upload(u) = &mut self.transfer {
            // A repeated COUNT (the client did not see our first request): request 0 again.
            if u.partner == from && u.items.is_empty() && u.kind == kind && u.count == d.count {
                u.last_heard = now;
                u.last_request_at = now;
                return out.send(from, u.request());
            }
        }
        if self.deny_if_busy(from, t, out) {
            return;
        }
        self.completed = None;
        if d.count == 0 {
            // MISSION_COUNT 0 clears the list (PX4); rally points are not stored.
            let kinds = if kind == MissionKind::Rally { vec![] } else { vec![kind] };
            return self.clear_lists(from, t, kinds, out);
        }
        if kind == MissionKind::Rally {
            let why = "Rally points are not supported; upload refused";
            return out.refuse(from, MavMissionResult::MAV_MISSION_UNSUPPORTED, t, why);
        }
        if d.count > self.max_items {
            let why = format!("Too many items: {} > {}; shorten it", d.count, self.max_items);
            return out.refuse(from, MavMissionResult::MAV_MISSION_NO_SPACE, t, &why);
        }
        let u = Upload {
            partner: from,
            kind,
            count: d.count,
            items: Vec::with_capacity(usize::from(d.count)),
            int_mode: true,
            last_request_at: now,
            last_heard: now,
        };
        out.send(from, u.request());
        self.transfer = Transfer::Upload(u);
    }

    /// MISSION_ITEM_INT (`int_mode` true) or legacy MISSION_ITEM.
    pub(super) fn on_item(
        &mut self,
        now: SimTime,
        from: MavId,
        (seq, t, item): Received,
        int_mode: bool,
        out: &mut MissionOutput,
    ) {
        let Transfer::Upload(u) = &mut self.transfer else {
            return self.reack_last(from, seq, t, out);
        };
        if u.partner != from {
            return; // not the uploading peer: ignore
        }
        u.last_heard = now;
        let Some(item) = item.filter(|i| i.kind == u.kind) else {
            let why = format!("Item {seq}: mission_type {} wrong; resend", t as u8);
            out.refuse(from, MavMissionResult::MAV_MISSION_ERROR, u.wire_type(), &why);
            self.transfer = Transfer::Idle;
            return;
        };
        u.int_mode = int_mode;
        if seq != u.next_seq() {
            return; // a duplicate or a future item: ignore, the retry timer re-requests
        }
        u.items.push(item);
        if u.items.len() < usize::from(u.count) {
            u.last_request_at = now;
            return out.send(from, u.request());
        }
        let done = std::mem::replace(&mut self.transfer, Transfer::Idle);
        if let Transfer::Upload(u) = done {
            self.finish(u, out);
        }
    }

    /// Validates the complete list and hands it to the owner (or refuses it at once).
    fn finish(&mut self, u: Upload, out: &mut MissionOutput) {
        let (partner, kind, t) = (u.partner, u.kind, u.wire_type());
        let last_seq = u.count.saturating_sub(1);
        if let Err(e) = validate_list(kind, &u.items) {
            let r = Refusal::from_validation(&e);
            self.completed = Some(Completed::new(partner, kind, last_seq, r.result));
            return out.refuse(partner, r.result, t, &r.text);
        }
        let change = MissionChange::Replace { kind, items: u.items };
        self.commit(partner, t, Some((kind, last_seq)), change, out);
    }

    /// The last item of a finished upload arriving again: the peer lost our ACK, send it again.
    fn reack_last(&mut self, from: MavId, seq: u16, t: MavMissionType, out: &mut MissionOutput) {
        if let Some(c) = &self.completed
            && c.partner == from
            && c.last_seq == seq
            && kind_of(t) == Some(c.kind)
        {
            out.send(from, ack(from, c.result, t));
        }
    }

    /// MISSION_ACK from a peer: the legacy fallback and cancellation during an upload, the end
    /// of a download.
    pub(super) fn on_ack(
        &mut self,
        now: SimTime,
        from: MavId,
        result: MavMissionResult,
        out: &mut MissionOutput,
    ) {
        match &mut self.transfer {
            Transfer::Upload(u) if u.partner == from => {
                u.last_heard = now;
                match result {
                    // MAVSDK's "use INT" answer to a legacy request, or a legacy-only client
                    // refusing MISSION_REQUEST_INT: switch mode and ask again at once.
                    MavMissionResult::MAV_MISSION_UNSUPPORTED => {
                        u.int_mode = !u.int_mode;
                        u.last_request_at = now;
                        out.send(from, u.request());
                    }
                    MavMissionResult::MAV_MISSION_ACCEPTED => {}
                    // OPERATION_CANCELLED or any error: the peer gave up; keep the old list.
                    _ => self.transfer = Transfer::Idle,
                }
            }
            Transfer::Download(d) if d.partner == from => self.transfer = Transfer::Idle,
            _ => {}
        }
    }
}
