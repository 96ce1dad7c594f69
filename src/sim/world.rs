//! `SimWorld`: one vehicle as a pure state machine. `handle` takes a decoded message from a
//! link; `advance` moves simulated time forward and emits due telemetry. Neither reads a clock
//! nor touches a socket: both return [`Outbound`] messages for the runtime to send.

use super::outbound::{Dest, LinkId, Outbound, Payload};
use crate::geo::GeoPoint;
use crate::protocol::MavId;
use crate::protocol::codec::Decoded;
use crate::protocol::command::CommandRequest;
use crate::telemetry::encode::{self, statustext};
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
}

/// One simulated vehicle.
#[derive(Debug)]
pub struct SimWorld {
    pub(super) own: MavId,
    pub(super) state: VehicleState,
    pub(super) links: Vec<Scheduler>,
    pub(super) now: SimTime,
}

impl SimWorld {
    /// A vehicle standing disarmed at home.
    pub fn new(cfg: WorldConfig) -> Self {
        Self {
            own: cfg.own,
            state: VehicleState::on_ground_at(cfg.home),
            links: cfg.links.iter().map(|p| Scheduler::new(*p)).collect(),
            now: SimTime::ZERO,
        }
    }

    /// The vehicle's identity.
    pub fn own(&self) -> MavId {
        self.own
    }

    /// The current vehicle state.
    pub fn state(&self) -> &VehicleState {
        &self.state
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

    /// Advances simulated time to `now` and emits the telemetry due on each link.
    pub fn advance(&mut self, now: SimTime, out: &mut Vec<Outbound>) {
        if now > self.now {
            self.now = now;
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
        self.links.iter().filter_map(Scheduler::next_deadline).min()
    }

    /// Queues a STATUSTEXT to every link.
    pub(super) fn say(&self, severity: MavSeverity, text: &str, out: &mut Vec<Outbound>) {
        tracing::info!(target: "hexpilot::statustext", "{text}");
        out.push(Outbound::msg(Dest::AllLinks, statustext(severity, text)));
    }
}
