//! `SimWorld`: one vehicle as a pure state machine. `handle` takes a decoded message from a
//! link; `advance` moves simulated time forward and emits due telemetry. Neither reads a clock
//! nor touches a socket: both return [`Outbound`] messages for the runtime to send.

use super::outbound::{Dest, LinkId, Outbound, Payload};
use crate::flight::Flight;
use crate::flight::config::FlightConfig;
use crate::geo::{GeoPoint, LocalFrame};
use crate::mav::statustext::statustext_chunks;
use crate::mission::item::MissionKind;
use crate::mission::store::MissionStore;
use crate::params::ParamStore;
use crate::protocol::MavId;
use crate::protocol::Notice;
use crate::protocol::codec::Decoded;
use crate::protocol::command::CommandRequest;
use crate::protocol::mission_protocol::{
    MissionChange, MissionEvent, MissionOutput, MissionService, Refusal,
};
use crate::protocol::param_protocol::ParamService;
use crate::telemetry::encode;
use crate::telemetry::scheduler::{LinkProfile, Scheduler};
use crate::time::SimTime;
use crate::vehicle::VehicleState;
#[expect(deprecated, reason = "PING is still sent by MAVSDK")]
use mavlink::dialects::common::PING_DATA;
use mavlink::dialects::common::{MavMessage, MavSeverity};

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

/// What changed since the runtime last persisted state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Dirty {
    /// A parameter changed.
    pub params: bool,
    /// The stored mission or fence changed.
    pub missions: bool,
}

/// One simulated vehicle.
#[derive(Debug)]
pub struct SimWorld {
    pub(super) own: MavId,
    pub(super) state: VehicleState,
    pub(super) links: Vec<Scheduler>,
    pub(super) now: SimTime,
    pub(super) params: ParamStore,
    param_svc: ParamService,
    pub(super) dirty: Dirty,
    pub(super) missions: MissionStore,
    mission_svc: MissionService,
    /// The link the current mission transfer runs on (for retries).
    mission_link: LinkId,
    /// The flying vehicle.
    pub(super) flight: Flight,
    /// Flight settings from the parameters.
    pub(super) fcfg: FlightConfig,
    /// The local frame around home.
    pub(super) frame: LocalFrame,
    /// Cruise speed set by DO_CHANGE_SPEED, m/s.
    pub(super) speed_override_mps: Option<f64>,
    /// Largest cross-track error seen, m.
    pub(super) max_cross_track_m: f64,
    /// When the vehicle state was last synchronised from the flight.
    pub(super) last_sync: SimTime,
    /// Takeoff altitude asked for before arming (QGroundControl's order), m above home.
    pub(super) pending_takeoff_alt_m: Option<f64>,
    /// The id of the last chunked STATUSTEXT.
    statustext_id: std::cell::Cell<u16>,
}

impl SimWorld {
    /// A vehicle standing disarmed at home.
    pub fn new(cfg: WorldConfig) -> Self {
        let max_items =
            cfg.params.get_i32("MIS_ITEMS_MAX").map_or(1000, |n| n.clamp(1, 65535) as u16);
        let fcfg = FlightConfig::from_params(&cfg.params);
        let mut w = Self {
            own: cfg.own,
            state: VehicleState::on_ground_at(cfg.home),
            links: cfg.links.iter().map(|p| Scheduler::new(*p)).collect(),
            now: SimTime::ZERO,
            params: cfg.params,
            param_svc: ParamService::new(cfg.own),
            dirty: Dirty::default(),
            mission_svc: MissionService::new(cfg.own, max_items),
            missions: cfg.missions,
            mission_link: LinkId(0),
            flight: Flight::new(&fcfg),
            fcfg,
            frame: LocalFrame::new(cfg.home),
            speed_override_mps: None,
            max_cross_track_m: 0.0,
            last_sync: SimTime::ZERO,
            pending_takeoff_alt_m: None,
            statustext_id: std::cell::Cell::new(0),
        };
        w.sync_mission_state();
        w
    }

    /// The vehicle's identity.
    pub fn own(&self) -> MavId {
        self.own
    }

    /// The current vehicle state.
    pub fn state(&self) -> &VehicleState {
        &self.state
    }

    /// The parameters.
    pub fn params(&self) -> &ParamStore {
        &self.params
    }

    /// The vehicle's true position (not the noisy sensed one), NED m from home.
    pub fn true_pos_ned_m(&self) -> nalgebra::Vector3<f64> {
        self.flight.true_pos_ned_m()
    }

    /// The largest path cross-track error seen so far, m.
    pub fn max_cross_track_m(&self) -> f64 {
        self.max_cross_track_m
    }

    /// The stored mission and fence.
    pub fn missions(&self) -> &MissionStore {
        &self.missions
    }

    /// What changed since the last call (the runtime persists it).
    pub fn take_dirty(&mut self) -> Dirty {
        std::mem::take(&mut self.dirty)
    }

    /// Simulated time reached so far.
    pub fn now(&self) -> SimTime {
        self.now
    }

    /// Handles one decoded message that arrived on `link` at `now`.
    pub fn handle(
        &mut self,
        link: LinkId,
        decoded: Decoded,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) {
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
            | MavMessage::PARAM_SET(_) => {
                let r = self.param_svc.handle(now, from, msg, &mut self.params);
                out.extend(r.replies.into_iter().map(|(to, m)| reply(link, to, m)));
                self.say_all(r.notices, out);
                self.dirty.params |= !r.changed.is_empty();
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
        }
        let r = self.mission_svc.handle(now, from, msg, &self.missions);
        self.apply_mission_output(r, out);
    }

    fn apply_mission_output(&mut self, r: MissionOutput, out: &mut Vec<Outbound>) {
        let link = self.mission_link;
        out.extend(r.replies.into_iter().map(|(to, m)| reply(link, to, m)));
        self.say_all(r.notices, out);
        let mut replan = false;
        for ev in r.events {
            match ev {
                MissionEvent::Commit(change) => {
                    let verdict = self.commit_mission_change(change);
                    let committed = verdict.is_ok();
                    let done = self.mission_svc.finish_commit(verdict);
                    self.apply_mission_output(done, out);
                    if !committed {
                        continue;
                    }
                    replan = true;
                }
                MissionEvent::SetCurrent(seq) => {
                    if !self.missions.set_current(seq) {
                        let n = self.missions.count(MissionKind::Mission);
                        let why = format!("Set current {seq} refused: the mission has {n} items");
                        self.say(MavSeverity::MAV_SEVERITY_WARNING, &why, out);
                        continue;
                    }
                }
            }
            self.sync_mission_state();
            out.push(Outbound::msg(Dest::AllLinks, encode::mission_current(&self.state)));
        }
        if replan {
            self.replan_if_flying_mission(self.now, out);
        }
    }

    /// Checks a complete upload (or a clear) against the rest of the vehicle and commits it
    /// to the store; a refusal leaves the store as it was.
    fn commit_mission_change(&mut self, change: MissionChange) -> Result<(), Refusal> {
        match change {
            MissionChange::Replace { kind, items } => {
                super::upload_check::check(self.state.home, &self.missions, kind, &items)?;
                self.missions.replace(kind, items).map_err(|e| Refusal::from_validation(&e))?;
            }
            MissionChange::Clear(kinds) => kinds.into_iter().for_each(|k| self.missions.clear(k)),
        }
        self.dirty.missions = true;
        Ok(())
    }

    /// Copies the store's mission size and current seq into the reported state.
    pub(super) fn sync_mission_state(&mut self) {
        use crate::vehicle::MissionState;
        self.state.mission_total = self.missions.count(MissionKind::Mission);
        self.state.mission_seq = self.missions.current_seq();
        if self.state.mission_total == 0 {
            self.state.mission_state = MissionState::NoMission;
        } else if self.state.mission_state == MissionState::NoMission {
            self.state.mission_state = MissionState::NotStarted;
        }
    }

    /// Advances simulated time to `now` and emits the telemetry due on each link.
    pub fn advance(&mut self, now: SimTime, out: &mut Vec<Outbound>) {
        self.fly_until(now, out);
        self.emit_due(out);
    }

    /// Emits what is due at `self.now`: protocol retries and telemetry.
    pub(super) fn emit_due(&mut self, out: &mut Vec<Outbound>) {
        if self.mission_svc.next_deadline().is_some_and(|d| d <= self.now) {
            let r = self.mission_svc.poll(self.now);
            self.apply_mission_output(r, out);
        }
        for (i, sched) in self.links.iter_mut().enumerate() {
            for stream in sched.due(self.now) {
                out.push(Outbound::msg(
                    Dest::Link(LinkId(i as u8)),
                    encode::encode(stream, &self.state, self.now),
                ));
            }
        }
    }

    /// The next simulated time at which `advance` has something to do.
    pub fn next_deadline(&self) -> Option<SimTime> {
        self.links
            .iter()
            .filter_map(Scheduler::next_deadline)
            .chain(self.mission_svc.next_deadline())
            .min()
    }

    /// Queues the services' notices as STATUSTEXT to every link.
    fn say_all(&self, notices: Vec<Notice>, out: &mut Vec<Outbound>) {
        for n in notices {
            self.say(n.severity, &n.text, out);
        }
    }

    /// Queues a STATUSTEXT (chunked if longer than 50 bytes) to every link.
    pub(super) fn say(&self, severity: MavSeverity, text: &str, out: &mut Vec<Outbound>) {
        tracing::info!(target: "hexpilot::statustext", "{text}");
        let id = self.statustext_id.get().wrapping_add(1).max(1);
        self.statustext_id.set(id);
        for m in statustext_chunks(severity, text, id) {
            out.push(Outbound::msg(Dest::AllLinks, m));
        }
    }
}

/// A service's reply: to the peer that asked, except STATUSTEXT, which every ground station
/// sees (as PX4 logs go to every link), so a GCS learns why another client was refused.
fn reply(link: LinkId, to: MavId, m: MavMessage) -> Outbound {
    let dest =
        if matches!(m, MavMessage::STATUSTEXT(_)) { Dest::AllLinks } else { Dest::Peer(link, to) };
    Outbound::msg(dest, m)
}
