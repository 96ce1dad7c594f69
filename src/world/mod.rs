//! `World`: one vehicle with its links' protocol services and telemetry, as a pure state
//! machine. `handle` takes a decoded message from a link; `advance` moves simulated time
//! forward, ticking the vehicle at its fixed logic rate and emitting the telemetry due.
//! Neither reads a clock nor touches a socket: both return [`Outbound`] messages for the
//! runtime to send.

mod command_args;
pub mod commands;
pub mod ftp;
pub mod outbound;
pub mod planning;
pub mod signing;
pub mod sink;
mod stored;
pub mod traffic;
pub mod upload_check;

use crate::geo::GeoPoint;
use crate::mav::statustext::statustext_chunks;
use crate::mission::feasibility;
use crate::mission::item::MissionKind;
use crate::mission::store::MissionStore;
use crate::params::ParamStore;
use crate::protocol::codec::Decoded;
use crate::protocol::command::CommandRequest;
use crate::protocol::mission_protocol::{
    MissionChange, MissionEvent, MissionOutput, MissionService, Refusal,
};
use crate::protocol::param_protocol::ParamService;
use crate::protocol::{MavId, Notice};
use crate::telemetry::encode;
use crate::telemetry::scheduler::{LinkProfile, Scheduler};
use crate::time::{SimDuration, SimTime};
use crate::vehicle::config::VehicleConfig;
use crate::vehicle::manual::Sticks;
use crate::vehicle::{LOGIC_TICK, Severity, Vehicle, VehicleEvent};
#[expect(deprecated, reason = "PING is still sent by MAVSDK")]
use mavlink::dialects::common::PING_DATA;
use mavlink::dialects::common::{MavMessage, MavSeverity, MavType};
use outbound::{Dest, LinkId, Outbound, Payload, PeerRef};

/// How a world is set up.
#[derive(Debug, Clone)]
pub struct WorldConfig {
    /// The vehicle's own identity (system 1+instance, component 1).
    pub own: MavId,
    /// Home position.
    pub home: GeoPoint,
    /// The links, in `LinkId` order, with their default stream profile.
    pub links: Vec<LinkProfile>,
    /// Parameters, loaded (defaults, `--params` file, persisted overrides).
    pub params: ParamStore,
    /// Stored mission and fence (loaded from the state dir).
    pub missions: MissionStore,
}

/// One vehicle and its links.
#[derive(Debug)]
pub struct World {
    own: MavId,
    vehicle: Vehicle,
    links: Vec<Scheduler>,
    params: ParamStore,
    param_svc: ParamService,
    /// Where changes are made durable before they are answered.
    sink: Box<dyn sink::StateSink>,
    missions: MissionStore,
    mission_svc: MissionService,
    /// The link the current mission transfer runs on (for retries).
    mission_link: LinkId,
    /// The source address of the current mission transfer's partner (retries go there).
    mission_peer: PeerRef,
    /// The source of the message being handled.
    handling_peer: PeerRef,
    /// Commands waiting for a plan (deferred planning).
    plan_waits: planning::PlanWaits,
    /// The id of the last chunked STATUSTEXT.
    statustext_id: u16,
    /// Links the vehicle does not send on (injected MAVLink signal failure), bit n = link n;
    /// follows the vehicle's failures at each `advance`, and at once when restored.
    links_silenced: u32,
    /// MAVLink 2 signing: the receive gate, SETUP_SIGNING, outgoing signatures.
    signing: signing::Signing,
    /// When the next ORBIT_EXECUTION_STATUS is due (while orbiting).
    orbit_status_due: SimTime,
}

/// ORBIT_EXECUTION_STATUS interval while orbiting (5 Hz).
pub const ORBIT_STATUS_INTERVAL: SimDuration = SimDuration::from_millis(200);

impl World {
    /// A vehicle standing disarmed at home.
    pub fn new(cfg: WorldConfig) -> Self {
        let max_items = stored::max_items(&cfg.params);
        let vehicle = Vehicle::new(VehicleConfig::from_params(&cfg.params), cfg.home);
        Self {
            own: cfg.own,
            vehicle,
            links: cfg.links.iter().map(|p| Scheduler::new(*p)).collect(),
            params: cfg.params,
            param_svc: ParamService::new(cfg.own),
            sink: Box::new(sink::MemorySink),
            mission_svc: MissionService::new(cfg.own, max_items),
            missions: cfg.missions,
            mission_link: LinkId(0),
            mission_peer: PeerRef::UNKNOWN,
            handling_peer: PeerRef::UNKNOWN,
            plan_waits: planning::PlanWaits::default(),
            statustext_id: 0,
            links_silenced: 0,
            signing: signing::Signing::default(),
            orbit_status_due: SimTime::ZERO,
        }
    }

    /// Stores missions and parameters through `sink` before answering (default: in memory).
    pub fn with_sink(mut self, sink: Box<dyn sink::StateSink>) -> Self {
        self.sink = sink;
        self
    }

    /// Whether the vehicle sends on `link` (false while an injected MAVLink signal failure
    /// silences it; it still receives). The runtime drops what would go out on it.
    pub fn sends_on(&self, link: LinkId) -> bool {
        link.0 >= 32 || self.links_silenced & (1 << link.0) == 0
    }

    /// The vehicle's identity.
    pub fn own(&self) -> MavId {
        self.own
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// What telemetry reports about the vehicle now.
    pub fn snapshot(&self) -> crate::vehicle::Snapshot<'_> {
        self.vehicle.snapshot(&self.missions)
    }

    /// The parameters.
    pub fn params(&self) -> &ParamStore {
        &self.params
    }

    /// The stored mission and fence.
    pub fn missions(&self) -> &MissionStore {
        &self.missions
    }

    /// Simulated time the vehicle has been ticked to.
    pub fn now(&self) -> SimTime {
        self.vehicle.now()
    }

    /// Handles one decoded message that arrived on `link` at `now` from an unknown address.
    pub fn handle(
        &mut self,
        link: LinkId,
        decoded: Decoded,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) {
        self.handle_from(link, PeerRef::UNKNOWN, decoded, now, out);
    }

    /// Handles one decoded message that arrived on `link` at `now` from the address the
    /// runtime calls `peer`: replies to its sender go back to that address.
    pub fn handle_from(
        &mut self,
        link: LinkId,
        peer: PeerRef,
        decoded: Decoded,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) {
        let start = out.len();
        let plan_before = self.vehicle.pending_plan();
        let from = match &decoded {
            Decoded::Message { from, .. } | Decoded::UnknownCommand { from, .. } => *from,
        };
        self.handling_peer = peer;
        self.dispatch(link, decoded, now, out);
        planning::reply_to_source(out, start, link, from, peer);
        self.hold_acks_for_plan(plan_before, start, now, out);
        planning::charge_replies(&mut self.links, out, start, now);
    }

    /// The runtime's monotonic wall clock, µs since it started (as a `SimTime`): protocol
    /// timeouts fire only once their duration has passed on it as well as in simulated time.
    /// Never called in tests and `fly`, where the wall clock is the simulated one.
    pub fn set_wall_clock(&mut self, wall: SimTime) {
        self.mission_svc.set_wall(wall);
    }

    /// The link and source address of the mission transfer in progress (the runtime never
    /// forgets that address while it lasts).
    pub fn transfer_peer(&self) -> Option<(LinkId, PeerRef)> {
        self.mission_svc.busy().then_some((self.mission_link, self.mission_peer))
    }

    fn dispatch(&mut self, link: LinkId, decoded: Decoded, now: SimTime, out: &mut Vec<Outbound>) {
        match decoded {
            Decoded::Message { from, msg } => self.handle_message(link, from, &msg, now, out),
            Decoded::UnknownCommand { from, req } => {
                if self.own.is_addressed_by(req.target_system, req.target_component) {
                    out.push(Outbound {
                        dest: Dest::Peer(link, from),
                        payload: Payload::RawCommandAck {
                            command: req.command,
                            result: 3,
                            to: from,
                        },
                    });
                }
            }
        }
    }

    fn handle_message(
        &mut self,
        link: LinkId,
        from: MavId,
        msg: &MavMessage,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) {
        match msg {
            MavMessage::HEARTBEAT(h) if h.mavtype == MavType::MAV_TYPE_GCS => {
                self.vehicle.heard_ground_station(now);
            }
            MavMessage::COMMAND_LONG(d) => {
                self.handle_command(link, from, &CommandRequest::from_long(d), now, out);
            }
            MavMessage::COMMAND_INT(d) => {
                self.handle_command(link, from, &CommandRequest::from_int(d), now, out);
            }
            MavMessage::MISSION_COUNT(_)
            | MavMessage::MISSION_ITEM_INT(_)
            | MavMessage::MISSION_REQUEST_INT(_)
            | MavMessage::MISSION_REQUEST_LIST(_)
            | MavMessage::MISSION_ACK(_)
            | MavMessage::MISSION_CLEAR_ALL(_) => self.handle_mission(link, from, msg, now, out),
            MavMessage::PARAM_REQUEST_LIST(_)
            | MavMessage::PARAM_REQUEST_READ(_)
            | MavMessage::PARAM_SET(_) => self.handle_params(link, from, msg, now, out),
            MavMessage::ADSB_VEHICLE(d) => self.handle_adsb(d, now),
            MavMessage::MANUAL_CONTROL(d) if d.target == self.own.system_id => {
                let events = self.vehicle.manual_input(manual_sticks(d), now);
                self.apply_vehicle_events(events, out);
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(_)
            | MavMessage::SET_POSITION_TARGET_GLOBAL_INT(_)
            | MavMessage::SET_ATTITUDE_TARGET(_) => self.handle_setpoint(msg, now, out),
            MavMessage::FILE_TRANSFER_PROTOCOL(d) => {
                out.extend(ftp::answer(d, from, self.own).map(|m| reply(link, from, m)));
            }
            _ => self.handle_legacy(link, from, msg, now, out),
        }
    }

    /// Deprecated-in-common.xml messages that real clients still send: SET_MODE
    /// (QGroundControl's mode change), REQUEST_DATA_STREAM (MAVProxy) and PING (MAVSDK).
    #[expect(deprecated, reason = "QGroundControl, MAVProxy and MAVSDK still send these")]
    fn handle_legacy(
        &mut self,
        link: LinkId,
        from: MavId,
        msg: &MavMessage,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) {
        match msg {
            MavMessage::MISSION_ITEM(_)
            | MavMessage::MISSION_REQUEST(_)
            | MavMessage::MISSION_SET_CURRENT(_) => self.handle_mission(link, from, msg, now, out),
            MavMessage::SET_MODE(d) if d.target_system == self.own.system_id => {
                self.handle_set_mode(d.custom_mode, now, out);
            }
            MavMessage::REQUEST_DATA_STREAM(d)
                if self.own.is_addressed_by(d.target_system, d.target_component) =>
            {
                if let Some(s) = self.links.get_mut(usize::from(link.0)) {
                    s.request_data_stream(
                        d.req_stream_id as u8,
                        d.req_message_rate,
                        d.start_stop != 0,
                        now,
                    );
                }
            }
            MavMessage::PING(d) if d.target_system == 0 => {
                out.push(Outbound::msg(
                    Dest::Peer(link, from),
                    MavMessage::PING(PING_DATA {
                        time_usec: d.time_usec,
                        seq: d.seq,
                        target_system: from.system_id,
                        target_component: from.component_id,
                    }),
                ));
            }
            _ => {}
        }
    }

    /// An offboard setpoint addressed to this vehicle goes to it (others are ignored); a
    /// refusal is said once per reason.
    fn handle_setpoint(&mut self, msg: &MavMessage, now: SimTime, out: &mut Vec<Outbound>) {
        let Some(sp) = crate::protocol::setpoint::decode(msg) else { return };
        if !self.own.is_addressed_by(sp.target_system, sp.target_component) {
            return;
        }
        let events = self.vehicle.offboard_setpoint(sp.setpoint, now);
        self.apply_vehicle_events(events, out);
    }

    fn handle_mission(
        &mut self,
        link: LinkId,
        from: MavId,
        msg: &MavMessage,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) {
        if !self.mission_svc.busy() {
            self.mission_link = link;
            self.mission_peer = self.handling_peer;
        }
        let r = self.mission_svc.handle(now, from, msg, &self.missions);
        self.apply_mission_output(r, now, out);
    }

    fn apply_mission_output(&mut self, r: MissionOutput, now: SimTime, out: &mut Vec<Outbound>) {
        let link = self.mission_link;
        out.extend(r.replies.into_iter().map(|(to, m)| reply(link, to, m)));
        self.say_all(r.notices, out);
        let mut changed = false;
        let mut fence_changed = false;
        for ev in r.events {
            match ev {
                MissionEvent::Commit(change) => {
                    let fence = match &change {
                        MissionChange::Replace { kind, .. } => *kind == MissionKind::Fence,
                        MissionChange::Clear(kinds) => kinds.contains(&MissionKind::Fence),
                    };
                    let verdict = self.commit_mission_change(change);
                    let committed = verdict.is_ok();
                    let done = self.mission_svc.finish_commit(verdict);
                    self.apply_mission_output(done, now, out);
                    if !committed {
                        continue;
                    }
                    changed = true;
                    fence_changed |= fence;
                }
                MissionEvent::SetCurrent(seq) => {
                    if !self.missions.set_current(seq) {
                        let n = self.missions.count(MissionKind::Mission);
                        let why = format!("Set current {seq} refused: the mission has {n} items");
                        self.say(Severity::Warning, &why, out);
                        continue;
                    }
                }
            }
            out.push(Outbound::msg(Dest::AllLinks, encode::mission_current(&self.snapshot())));
        }
        if changed {
            // A new fence reroutes every mode (the mission too); a new mission replans itself.
            let events = if fence_changed {
                self.vehicle.fence_changed(&self.missions, now)
            } else {
                self.vehicle.mission_changed(&self.missions, now)
            };
            self.apply_vehicle_events(events, out);
        }
    }

    /// Checks a complete upload (or a clear) against the rest of the vehicle, stores it and
    /// commits it; a refusal or a failed save leaves the store as it was.
    fn commit_mission_change(&mut self, change: MissionChange) -> Result<(), Refusal> {
        match change {
            MissionChange::Replace { kind, items } => {
                let env = feasibility::Env {
                    home: self.vehicle.home(),
                    fence: self.missions.fence(),
                    limits: feasibility::Limits::from_params(&self.params),
                };
                feasibility::check_feasibility(kind, &items, &env)
                    .map_err(|e| Refusal::from_validation(&e))?;
                upload_check::check(self.vehicle.home(), &self.missions, kind, &items)?;
                let mut next = self.missions.clone();
                next.replace(kind, items).map_err(|e| Refusal::from_validation(&e))?;
                self.store_missions(next)
            }
            MissionChange::Clear(kinds) => {
                let mut next = self.missions.clone();
                kinds.into_iter().for_each(|k| next.clear(k));
                self.store_missions(next)
            }
        }
    }

    /// Advances simulated time to `now`: the vehicle ticks every [`LOGIC_TICK`] up to it, and
    /// after each tick the telemetry due by then goes out with that tick's state; protocol
    /// retries due by `now` follow. How often telemetry is asked for never changes how the
    /// vehicle steps.
    pub fn advance(&mut self, now: SimTime, out: &mut Vec<Outbound>) {
        self.links_silenced = self.vehicle.failures().links_off;
        while self.vehicle.now() + LOGIC_TICK <= now {
            let t = self.vehicle.now() + LOGIC_TICK;
            let events = self.vehicle.tick(t, &self.missions);
            self.apply_vehicle_events(events, out);
            self.emit_telemetry(t, out);
            self.emit_orbit_status(t, out);
        }
        if self.mission_svc.next_deadline().is_some_and(|d| d <= now) {
            let start = out.len();
            let r = self.mission_svc.poll(now);
            self.apply_mission_output(r, now, out);
            if let Some(partner) = self.mission_svc.partner() {
                let (link, peer) = (self.mission_link, self.mission_peer);
                planning::reply_to_source(out, start, link, partner, peer);
            }
        }
        self.plan_progress(now, out);
    }

    /// Sends the streams due at `t` on each link.
    fn emit_telemetry(&mut self, t: SimTime, out: &mut Vec<Outbound>) {
        let snap = self.vehicle.snapshot(&self.missions);
        for (i, sched) in self.links.iter_mut().enumerate() {
            for stream in sched.due_where(t, |st| encode::active(st, &snap)) {
                out.push(Outbound::msg(
                    Dest::Link(LinkId(i as u8)),
                    encode::encode(stream, &snap, t),
                ));
            }
        }
    }

    /// ORBIT_EXECUTION_STATUS to every link every [`ORBIT_STATUS_INTERVAL`] while orbiting.
    fn emit_orbit_status(&mut self, t: SimTime, out: &mut Vec<Outbound>) {
        let Some(m) = encode::orbit_execution_status(&self.snapshot(), t) else {
            self.orbit_status_due = SimTime::ZERO;
            return;
        };
        if t >= self.orbit_status_due {
            self.orbit_status_due = t + ORBIT_STATUS_INTERVAL;
            out.push(Outbound::msg(Dest::AllLinks, m));
        }
    }

    /// Turns what the vehicle reported into MAVLink: MISSION_CURRENT when an item becomes
    /// current (and the store's current item follows) or the mission ends,
    /// MISSION_ITEM_REACHED, STATUSTEXT.
    pub(crate) fn apply_vehicle_events(
        &mut self,
        events: Vec<VehicleEvent>,
        out: &mut Vec<Outbound>,
    ) {
        for ev in events {
            match ev {
                VehicleEvent::ItemCurrent(seq) => {
                    if self.missions.set_current(seq) {
                        let m = encode::mission_current(&self.snapshot());
                        out.push(Outbound::msg(Dest::AllLinks, m));
                    }
                }
                VehicleEvent::ItemReached(seq) => {
                    out.push(Outbound::msg(Dest::AllLinks, encode::mission_item_reached(seq)));
                }
                VehicleEvent::MissionFinished => {
                    let m = encode::mission_current(&self.snapshot());
                    out.push(Outbound::msg(Dest::AllLinks, m));
                }
                VehicleEvent::Said(severity, text) => self.say(severity, &text, out),
            }
        }
    }

    /// The next simulated time at which `advance` has something to send: the end of the tick
    /// in which the first stream falls due, or a protocol retry.
    pub fn next_deadline(&self) -> Option<SimTime> {
        let tick = LOGIC_TICK.as_micros();
        let ticked = self.vehicle.now();
        let telemetry = self.links.iter().filter_map(Scheduler::next_deadline).min().map(|due| {
            let ticks = due.saturating_since(ticked).as_micros().div_ceil(tick).max(1);
            ticked + SimDuration(ticks * tick)
        });
        telemetry
            .into_iter()
            .chain(self.mission_svc.next_deadline())
            .chain(self.plan_deadline())
            .min()
    }

    /// Queues the services' notices as STATUSTEXT to every link.
    fn say_all(&mut self, notices: Vec<Notice>, out: &mut Vec<Outbound>) {
        for n in notices {
            self.say_mav(n.severity, &n.text, out);
        }
    }

    /// Queues a STATUSTEXT (chunked if longer than 50 bytes) to every link.
    fn say(&mut self, severity: Severity, text: &str, out: &mut Vec<Outbound>) {
        let severity = match severity {
            Severity::Info => MavSeverity::MAV_SEVERITY_INFO,
            Severity::Warning => MavSeverity::MAV_SEVERITY_WARNING,
            Severity::Critical => MavSeverity::MAV_SEVERITY_CRITICAL,
        };
        self.say_mav(severity, text, out);
    }

    fn say_mav(&mut self, severity: MavSeverity, text: &str, out: &mut Vec<Outbound>) {
        tracing::info!(target: "hexpilot::statustext", "{text}");
        self.statustext_id = self.statustext_id.wrapping_add(1).max(1);
        for m in statustext_chunks(severity, text, self.statustext_id) {
            out.push(Outbound::msg(Dest::AllLinks, m));
        }
    }
}

/// MANUAL_CONTROL's axes as sticks (an unused axis, INT16_MAX, counts as centred).
fn manual_sticks(d: &mavlink::dialects::common::MANUAL_CONTROL_DATA) -> Sticks {
    use crate::mav::units::{stick_axis, stick_throttle};
    let c = Sticks::CENTRED;
    Sticks::new(
        stick_axis(d.x).unwrap_or(c.x),
        stick_axis(d.y).unwrap_or(c.y),
        stick_throttle(d.z).unwrap_or(c.z),
        stick_axis(d.r).unwrap_or(c.r),
    )
}

/// A service's reply: to the peer that asked, except STATUSTEXT, which every ground station
/// sees (as PX4 logs go to every link), so a GCS learns why another client was refused.
fn reply(link: LinkId, to: MavId, m: MavMessage) -> Outbound {
    let dest =
        if matches!(m, MavMessage::STATUSTEXT(_)) { Dest::AllLinks } else { Dest::Peer(link, to) };
    Outbound::msg(dest, m)
}
