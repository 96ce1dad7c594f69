//! The upload half of the mission service (the ground station writes a list to the vehicle):
//! MISSION_COUNT → MISSION_REQUEST_INT(0..n−1) → items → whole-list validation → the
//! runtime's extra check → replace the stored list → MISSION_ACK. Uploads are atomic: items
//! collect here and reach the store only when the complete list is accepted.

use super::MavId;
use super::mission_protocol::{
    ExtraCheck, MissionEvent, MissionOutput, MissionService, Refusal, Transfer,
};
use super::mission_wire::{ack, kind_of, request, wire_type};
use crate::mission::item::{MissionItem, MissionKind};
use crate::mission::store::MissionStore;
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

/// A received item: (seq, wire mission type, the converted item if the type is a list kind).
pub(super) type Received = (u16, MavMissionType, Option<MissionItem>);

/// The MAV_MISSION_RESULT for a validation problem.
fn result_for(field: Field) -> MavMissionResult {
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

/// MISSION_COUNT 0: clear the list and ACK ACCEPTED (PX4).
fn clear_by_count(
    from: MavId,
    kind: MissionKind,
    t: MavMissionType,
    store: &mut MissionStore,
    out: &mut MissionOutput,
) {
    store.clear(kind);
    if kind != MissionKind::Rally {
        out.events.push(MissionEvent::Cleared(kind));
    }
    if kind == MissionKind::Mission {
        out.events.push(MissionEvent::CurrentSet(0));
    }
    out.send(from, ack(from, MavMissionResult::MAV_MISSION_ACCEPTED, t));
}

impl MissionService {
    /// MISSION_COUNT: start (or restart) an upload, clear on count 0, refuse rally and
    /// oversize lists.
    pub(super) fn on_count(
        &mut self,
        now: SimTime,
        from: MavId,
        d: &MISSION_COUNT_DATA,
        store: &mut MissionStore,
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
            return clear_by_count(from, kind, t, store, out);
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
    #[allow(clippy::too_many_arguments)]
    pub(super) fn on_item(
        &mut self,
        now: SimTime,
        from: MavId,
        (seq, t, item): Received,
        int_mode: bool,
        store: &mut MissionStore,
        extra_check: ExtraCheck<'_>,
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
            self.finish(u, store, extra_check, out);
        }
    }

    /// Validates the complete list, applies the extra check, replaces the store and ACKs.
    fn finish(
        &mut self,
        u: Upload,
        store: &mut MissionStore,
        extra_check: ExtraCheck<'_>,
        out: &mut MissionOutput,
    ) {
        let (partner, kind, t) = (u.partner, u.kind, u.wire_type());
        let last_seq = u.count.saturating_sub(1);
        let checked = match validate_list(kind, &u.items) {
            Err(e) => Err(Refusal { result: result_for(e.field()), text: e.short() }),
            Ok(()) => extra_check(kind, &u.items),
        };
        let outcome = checked.and_then(|()| {
            store
                .replace(kind, u.items)
                .map_err(|e| Refusal { result: result_for(e.field()), text: e.short() })
        });
        let result = match outcome {
            Ok(()) => {
                out.events.push(MissionEvent::Replaced(kind));
                if kind == MissionKind::Mission {
                    out.events.push(MissionEvent::CurrentSet(store.current_seq()));
                }
                out.send(partner, ack(partner, MavMissionResult::MAV_MISSION_ACCEPTED, t));
                MavMissionResult::MAV_MISSION_ACCEPTED
            }
            Err(r) => {
                let result = match r.result {
                    MavMissionResult::MAV_MISSION_ACCEPTED => MavMissionResult::MAV_MISSION_DENIED,
                    other => other,
                };
                out.refuse(partner, result, t, &r.text);
                result
            }
        };
        self.completed = Some(Completed { partner, kind, last_seq, result });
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
