//! Planning while connected: with deferred planning the vehicle hands its plan requests out
//! ([`World::take_plan_request`]) and the runtime runs them on a worker, so links, heartbeats
//! and streams keep their rates. The command that started the plan gets its final result when
//! [`World::plan_finished`] brings it (ACCEPTED; DENIED with a STATUSTEXT if planning failed;
//! FAILED if the result was dropped because the vehicle moved on). Before that, an arm command
//! is answered PX4's way, COMMAND_ACK `MAV_RESULT_IN_PROGRESS` at once and again every
//! [`PROGRESS_EVERY`] (MAVSDK's Action waits through it for the final ACK); every other command
//! (mode changes, MISSION_START, DO_REPOSITION, ...) gets no ACK until the final one, because
//! MAVSDK's mode-change path treats an IN_PROGRESS as its answer and breaks on the second.

use super::World;
use super::outbound::{Dest, LinkId, Outbound, PeerRef};
use crate::protocol::MavId;
use crate::time::{SimDuration, SimTime};
use crate::vehicle::Severity;
use crate::vehicle::planning::{PlanRequest, PlanResult};
use mavlink::dialects::common::{COMMAND_ACK_DATA, MavCmd, MavMessage, MavResult};

/// How often IN_PROGRESS is repeated while a plan runs, simulated time.
pub const PROGRESS_EVERY: SimDuration = SimDuration::from_millis(500);

/// A command waiting for plan `plan`.
#[derive(Debug, Clone)]
struct Waiter {
    plan: u64,
    dest: Dest,
    ack: COMMAND_ACK_DATA,
    /// Answered IN_PROGRESS while it waits (arming only).
    progress: bool,
}

/// Commands waiting for plans.
#[derive(Debug, Clone, Default)]
pub(super) struct PlanWaits {
    waiters: Vec<Waiter>,
    next_progress: Option<SimTime>,
}

/// Most commands that wait for plans at once (retries of the same command are folded).
const MAX_WAITERS: usize = 16;

impl World {
    /// Hands plans out instead of running them inline (the runtime does; `fly` and the tests
    /// keep the default, inline).
    pub fn set_deferred_planning(&mut self, deferred: bool) {
        self.vehicle.set_deferred_planning(deferred);
    }

    /// The plan request to run, once; the result goes to [`Self::plan_finished`].
    pub fn take_plan_request(&mut self) -> Option<(u64, PlanRequest)> {
        self.vehicle.take_plan_request()
    }

    /// Applies the result of plan `id` and answers the commands that waited for it.
    pub fn plan_finished(
        &mut self,
        id: u64,
        result: PlanResult,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) {
        let code = match self.vehicle.plan_finished(id, result, &self.missions, now) {
            Some(Ok(events)) => {
                self.apply_vehicle_events(events, out);
                MavResult::MAV_RESULT_ACCEPTED
            }
            Some(Err(refusal)) => {
                self.say(Severity::Critical, &refusal.0, out);
                MavResult::MAV_RESULT_DENIED
            }
            None => {
                tracing::info!("plan {id} dropped: the vehicle moved on");
                MavResult::MAV_RESULT_FAILED
            }
        };
        self.answer_waiters(|w| w.plan == id, code, out);
    }

    /// After a message was handled: a COMMAND_ACK ACCEPTED for a command that started the
    /// pending plan (or repeats one that waits) becomes IN_PROGRESS and waits for the plan.
    pub(super) fn hold_acks_for_plan(
        &mut self,
        plan_before: Option<u64>,
        start: usize,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) {
        let Some(plan) = self.vehicle.pending_plan() else { return };
        // Commands that waited for a plan a newer one replaced fail.
        let mut superseded = Vec::new();
        self.answer_waiters(|w| w.plan != plan, MavResult::MAV_RESULT_FAILED, &mut superseded);
        let new = plan_before != Some(plan);
        let mut held = Vec::new();
        for (i, o) in out.iter_mut().enumerate().skip(start) {
            let super::outbound::Payload::Msg(MavMessage::COMMAND_ACK(ack)) = &mut o.payload else {
                continue;
            };
            let waits =
                self.plan_waits.waiters.iter().any(|w| {
                    w.ack.command == ack.command && w.ack.target_system == ack.target_system
                });
            if ack.result != MavResult::MAV_RESULT_ACCEPTED || !(new || waits) {
                continue;
            }
            let progress = ack.command == MavCmd::MAV_CMD_COMPONENT_ARM_DISARM;
            if progress {
                ack.result = MavResult::MAV_RESULT_IN_PROGRESS;
            } else {
                held.push(i);
            }
            if !waits && self.plan_waits.waiters.len() < MAX_WAITERS {
                let w = Waiter { plan, dest: o.dest, ack: ack.clone(), progress };
                self.plan_waits.waiters.push(w);
            }
        }
        for i in held.into_iter().rev() {
            out.remove(i);
        }
        if !self.plan_waits.waiters.is_empty() && self.plan_waits.next_progress.is_none() {
            self.plan_waits.next_progress = Some(now + PROGRESS_EVERY);
        }
        out.append(&mut superseded);
    }

    /// Repeats IN_PROGRESS to the waiting commands when due.
    pub(super) fn plan_progress(&mut self, now: SimTime, out: &mut Vec<Outbound>) {
        let Some(due) = self.plan_waits.next_progress else { return };
        if now < due {
            return;
        }
        if self.plan_waits.waiters.is_empty() {
            self.plan_waits.next_progress = None;
            return;
        }
        for w in self.plan_waits.waiters.iter().filter(|w| w.progress) {
            out.push(Outbound::msg(w.dest, MavMessage::COMMAND_ACK(w.ack.clone())));
        }
        self.plan_waits.next_progress = Some(now.max(due) + PROGRESS_EVERY);
    }

    /// When IN_PROGRESS is next repeated.
    pub(super) fn plan_deadline(&self) -> Option<SimTime> {
        self.plan_waits.next_progress
    }

    fn answer_waiters(
        &mut self,
        which: impl Fn(&Waiter) -> bool,
        code: MavResult,
        out: &mut Vec<Outbound>,
    ) {
        let (done, keep): (Vec<_>, Vec<_>) = self.plan_waits.waiters.drain(..).partition(which);
        self.plan_waits.waiters = keep;
        for mut w in done {
            w.ack.result = code;
            w.ack.progress = if code == MavResult::MAV_RESULT_ACCEPTED { 100 } else { 0 };
            out.push(Outbound::msg(w.dest, MavMessage::COMMAND_ACK(w.ack)));
        }
        if self.plan_waits.waiters.is_empty() {
            self.plan_waits.next_progress = None;
        }
    }
}

/// Charges the messages pushed since `start` that are not stream telemetry to the budget of
/// the links they go to: replies are never dropped, but the streams yield to them, so a peer
/// that floods requests cannot raise a link past its budget for long.
pub(super) fn charge_replies(
    links: &mut [crate::telemetry::scheduler::Scheduler],
    out: &[Outbound],
    start: usize,
    now: SimTime,
) {
    let mut per_link = vec![0u64; links.len()];
    for o in out.iter().skip(start) {
        match o.dest {
            Dest::Link(_) => {}
            Dest::AllLinks => per_link.iter_mut().for_each(|n| *n += 1),
            Dest::Peer(l, _) | Dest::Reply(l, _, _) => {
                if let Some(n) = per_link.get_mut(usize::from(l.0)) {
                    *n += 1;
                }
            }
        }
    }
    for (s, n) in links.iter_mut().zip(per_link) {
        if n > 0 {
            s.charge(n, now);
        }
    }
}

/// Points the replies to `(link, from)` pushed since `start` at the request's source address.
pub(super) fn reply_to_source(
    out: &mut [Outbound],
    start: usize,
    link: LinkId,
    from: MavId,
    peer: PeerRef,
) {
    for o in out.iter_mut().skip(start) {
        if o.dest == Dest::Peer(link, from) {
            o.dest = peer.reply(link, from);
        }
    }
}
