//! COMMAND_LONG / COMMAND_INT handling: every command gets exactly one COMMAND_ACK from
//! component 1, addressed to the sender, at once (MAVSDK's byte-identical retries are answered
//! the same way, so handlers are idempotent). NaN parameters mean "keep current".
//! Coordinates, altitudes and speeds are range-checked first (`world/command_args.rs`).

use super::World;
use super::command_args::{self, Bounds, SpeedRequest, Target};
use super::outbound::{Dest, LinkId, Outbound, Payload};
use crate::geo::LocalFrame;
use crate::mission::feasibility::Limits;
use crate::protocol::MavId;
use crate::protocol::command::{CommandRequest, ack};
use crate::telemetry::encode;
use crate::telemetry::rates::IntervalError;
use crate::telemetry::scheduler::Stream;
use crate::time::SimTime;
use crate::vehicle::orbit::OrbitRequest;
use crate::vehicle::{FlightMode, Outcome, Severity};
use mavlink::dialects::common::{MESSAGE_INTERVAL_DATA, MavMessage, MavResult};

/// REQUEST_MESSAGE for AVAILABLE_MODES: every mode (index 0 or unset) or the one asked for.
fn available_modes(index: Option<f32>) -> Verdict {
    let index = index.unwrap_or(0.0);
    let modes = (index >= 0.0 && index.fract() == 0.0)
        .then(|| crate::telemetry::modes::available_modes(index as u32))
        .flatten();
    match modes {
        Some(ms) => ms.into_iter().fold(Verdict::accepted(), Verdict::then),
        None => Verdict::with(MavResult::MAV_RESULT_DENIED),
    }
}

/// MAV_CMD numbers handled here.
mod id {
    pub const NAV_RETURN_TO_LAUNCH: u16 = 20;
    pub const DO_ORBIT: u16 = 34;
    pub const NAV_LAND: u16 = 21;
    pub const NAV_TAKEOFF: u16 = 22;
    pub const DO_SET_MODE: u16 = 176;
    pub const DO_CHANGE_SPEED: u16 = 178;
    pub const DO_REPOSITION: u16 = 192;
    pub const DO_SET_MISSION_CURRENT: u16 = 224;
    pub const PREFLIGHT_REBOOT_SHUTDOWN: u16 = 246;
    pub const MISSION_START: u16 = 300;
    pub const COMPONENT_ARM_DISARM: u16 = 400;
    pub const GET_HOME_POSITION: u16 = 410;
    pub const INJECT_FAILURE: u16 = 420;
    pub const GET_MESSAGE_INTERVAL: u16 = 510;
    pub const SET_MESSAGE_INTERVAL: u16 = 511;
    pub const REQUEST_MESSAGE: u16 = 512;
    pub const REQUEST_PROTOCOL_VERSION: u16 = 519;
    pub const REQUEST_AUTOPILOT_CAPABILITIES: u16 = 520;
}

/// MAVLink id of AUTOPILOT_VERSION.
const MSG_AUTOPILOT_VERSION: u32 = 148;
/// MAVLink id of PROTOCOL_VERSION.
const MSG_PROTOCOL_VERSION: u32 = 300;
/// MAVLink id of AVAILABLE_MODES (REQUEST_MESSAGE param2: the mode index, 0 = all).
const MSG_AVAILABLE_MODES: u32 = 435;

/// "Force" magic number in COMPONENT_ARM_DISARM param2.
const ARM_FORCE_MAGIC: f32 = 21196.0;

/// A handler's verdict: the result and any messages to send after the ACK.
struct Verdict {
    /// The ACK result.
    result: MavResult,
    after_ack: Vec<MavMessage>,
}

impl Verdict {
    fn accepted() -> Self {
        Self { result: MavResult::MAV_RESULT_ACCEPTED, after_ack: Vec::new() }
    }
    fn with(result: MavResult) -> Self {
        Self { result, after_ack: Vec::new() }
    }
    fn then(mut self, m: MavMessage) -> Self {
        self.after_ack.push(m);
        self
    }
}

impl World {
    /// Handles one command addressed to anyone; ignores those for other systems/components.
    pub(super) fn handle_command(
        &mut self,
        link: LinkId,
        from: MavId,
        req: &CommandRequest,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) {
        if !self.own.is_addressed_by(req.target_system, req.target_component) {
            return;
        }
        let verdict = self.dispatch_command(link, req, now, out);
        let dest = Dest::Peer(link, from);
        match ack(req, verdict.result, from) {
            Some(m) => out.push(Outbound::msg(dest, m)),
            None => out.push(Outbound {
                dest,
                payload: Payload::RawCommandAck {
                    command: req.command,
                    result: verdict.result as u8,
                    to: from,
                },
            }),
        }
        for m in verdict.after_ack {
            out.push(Outbound::msg(dest, m));
        }
    }

    fn dispatch_command(
        &mut self,
        link: LinkId,
        req: &CommandRequest,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        match req.command {
            id::REQUEST_MESSAGE if req.param(1) == Some(MSG_AVAILABLE_MODES as f32) => {
                available_modes(req.param(2))
            }
            id::REQUEST_MESSAGE => self.request_message(req.param(1), now),
            id::REQUEST_AUTOPILOT_CAPABILITIES => self.request_message(Some(148.0), now),
            id::REQUEST_PROTOCOL_VERSION => self.request_message(Some(300.0), now),
            id::GET_HOME_POSITION => self.request_message(Some(242.0), now),
            id::SET_MESSAGE_INTERVAL => self.set_message_interval(link, req, now, out),
            id::GET_MESSAGE_INTERVAL => self.get_message_interval(link, req),
            id::COMPONENT_ARM_DISARM => self.arm_disarm(req, now, out),
            id::DO_SET_MODE => self.do_set_mode(req, now, out),
            id::MISSION_START => self.switch_mode(FlightMode::Mission, now, out),
            id::NAV_RETURN_TO_LAUNCH => self.switch_mode(FlightMode::Return, now, out),
            id::NAV_LAND => match self.checked_target(req, "Land", out) {
                // Lands where it is; a position given must still be a valid one.
                Ok(_) => self.switch_mode(FlightMode::Land, now, out),
                Err(v) => v,
            },
            id::NAV_TAKEOFF => match self.checked_target(req, "Takeoff", out) {
                // param7 is an AMSL altitude (QGroundControl) or NaN (MAVSDK: MIS_TAKEOFF_ALT).
                Ok(t) => {
                    let r = self.vehicle.takeoff(t.alt_amsl_m, &self.missions, now);
                    self.verdict(r, out)
                }
                Err(v) => v,
            },
            id::DO_SET_MISSION_CURRENT => self.set_mission_current(req, now, out),
            id::DO_REPOSITION => self.reposition(req, now, out),
            id::DO_ORBIT => self.orbit(req, out),
            id::DO_CHANGE_SPEED => self.change_speed(req, now, out),
            id::INJECT_FAILURE => self.inject_failure(req, now, out),
            id::PREFLIGHT_REBOOT_SHUTDOWN => {
                self.say(
                    Severity::Warning,
                    "Reboot/shutdown: restart the hexpilot process instead",
                    out,
                );
                Verdict::with(MavResult::MAV_RESULT_DENIED)
            }
            _ => Verdict::with(MavResult::MAV_RESULT_UNSUPPORTED),
        }
    }

    fn request_message(&self, id: Option<f32>, now: SimTime) -> Verdict {
        let Some(id) = id.filter(|v| *v >= 0.0 && v.fract() == 0.0) else {
            return Verdict::with(MavResult::MAV_RESULT_DENIED);
        };
        let id = id as u32;
        let msg = match id {
            MSG_AUTOPILOT_VERSION => encode::autopilot_version(self.own),
            MSG_PROTOCOL_VERSION => encode::protocol_version(),
            _ => match Stream::from_message_id(id) {
                Some(s) => encode::encode(s, &self.snapshot(), now),
                None => return Verdict::with(MavResult::MAV_RESULT_UNSUPPORTED),
            },
        };
        Verdict::accepted().then(msg)
    }

    fn set_message_interval(
        &mut self,
        link: LinkId,
        req: &CommandRequest,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        let (Some(id), Some(us)) = (req.param(1), req.param(2)) else {
            return Verdict::with(MavResult::MAV_RESULT_DENIED);
        };
        let Some(sched) = self.links.get_mut(usize::from(link.0)) else {
            return Verdict::with(MavResult::MAV_RESULT_FAILED);
        };
        if !(id >= 0.0 && id.fract() == 0.0) {
            return Verdict::with(MavResult::MAV_RESULT_UNSUPPORTED);
        }
        match sched.set_interval_us(id as u32, us, now) {
            Ok(_) => Verdict::accepted(),
            Err(IntervalError::UnknownMessage { .. }) => {
                Verdict::with(MavResult::MAV_RESULT_UNSUPPORTED)
            }
            Err(e) => {
                self.say(Severity::Warning, &e.to_string(), out);
                Verdict::with(MavResult::MAV_RESULT_DENIED)
            }
        }
    }

    fn get_message_interval(&self, link: LinkId, req: &CommandRequest) -> Verdict {
        let Some(id) = req.param(1).filter(|v| *v >= 0.0 && *v < 65536.0) else {
            return Verdict::with(MavResult::MAV_RESULT_DENIED);
        };
        let interval_us =
            self.links.get(usize::from(link.0)).map_or(0, |s| s.interval_us(id as u32));
        Verdict::accepted().then(MavMessage::MESSAGE_INTERVAL(MESSAGE_INTERVAL_DATA {
            interval_us,
            message_id: id as u16,
        }))
    }

    fn do_set_mode(
        &mut self,
        req: &CommandRequest,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        // param1 carries base-mode flags (incl. the armed bit): never an arm request (trap 6).
        let main = req.param(2).unwrap_or(0.0);
        let sub = req.param(3).unwrap_or(0.0);
        match FlightMode::from_px4(main as u8, sub as u8) {
            Some(m) if main.fract() == 0.0 && sub.fract() == 0.0 => self.switch_mode(m, now, out),
            _ => {
                let text = format!(
                    "Mode {main}/{sub} not supported; use Position, Altitude, Stabilized, Offboard, Hold, Mission, Return, Land or Takeoff"
                );
                self.say(Severity::Warning, &text, out);
                Verdict::with(MavResult::MAV_RESULT_DENIED)
            }
        }
    }

    /// SET_MODE (#11), QGroundControl's way: no ACK; the next heartbeat shows the result.
    pub(super) fn handle_set_mode(
        &mut self,
        custom_mode: u32,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) {
        match FlightMode::from_px4_custom_mode(custom_mode) {
            Some(m) => {
                let _ = self.switch_mode(m, now, out);
            }
            None => {
                let text = format!("SET_MODE custom_mode {custom_mode:#x} not supported");
                self.say(Severity::Warning, &text, out);
            }
        }
    }

    fn arm_disarm(
        &mut self,
        req: &CommandRequest,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        let force = req.param(2) == Some(ARM_FORCE_MAGIC);
        match req.param(1) {
            Some(1.0) => {
                let r = self.vehicle.arm(force, &self.missions, now);
                self.verdict(r, out)
            }
            Some(0.0) => {
                let r = self.vehicle.disarm(force);
                self.verdict(r, out)
            }
            _ => Verdict::with(MavResult::MAV_RESULT_DENIED),
        }
    }

    fn switch_mode(&mut self, mode: FlightMode, now: SimTime, out: &mut Vec<Outbound>) -> Verdict {
        let r = self.vehicle.set_mode(mode, &self.missions, now);
        self.verdict(r, out)
    }

    /// DO_SET_MISSION_CURRENT: param1 = seq. In flight, the mission is replanned from there.
    fn set_mission_current(
        &mut self,
        req: &CommandRequest,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        let ok = match req.param(1) {
            Some(seq) if seq >= 0.0 && seq.fract() == 0.0 && seq < 65536.0 => {
                self.missions.set_current(seq as u16)
            }
            _ => false,
        };
        if !ok {
            return Verdict::with(MavResult::MAV_RESULT_DENIED);
        }
        out.push(Outbound::msg(Dest::AllLinks, encode::mission_current(&self.snapshot())));
        let events = self.vehicle.replan(&self.missions, now);
        self.apply_vehicle_events(events, out);
        Verdict::accepted()
    }

    /// DO_REPOSITION (goto): lat/lon (NaN = here), param7 AMSL altitude (NaN = current);
    /// param2 bit 0 switches to Hold, as MAVSDK and QGroundControl ask.
    fn reposition(
        &mut self,
        req: &CommandRequest,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        let t = match self.checked_target(req, "Reposition", out) {
            Ok(t) => t,
            Err(v) => return v,
        };
        let r = self.vehicle.reposition(t.lat_lon_deg, t.alt_amsl_m, &self.missions, now);
        self.verdict(r, out)
    }

    /// DO_ORBIT: param1 radius (sign = direction), param2 speed, param3 yaw behaviour, centre
    /// (NaN, 0/0 or INT32_MAX: here), param7 altitude AMSL whatever the frame (QGroundControl
    /// sends MAV_FRAME_GLOBAL, MAVSDK an AMSL altitude in a relative frame; PX4 reads AMSL).
    fn orbit(&mut self, req: &CommandRequest, out: &mut Vec<Outbound>) -> Verdict {
        let mut r = *req;
        if r.int_frame.is_some() {
            r.int_frame = Some(0);
            if [r.x, r.y].iter().any(|v| *v == i32::MAX || *v == i32::MIN) {
                (r.x, r.y) = (0, 0);
            }
        }
        let t = match self.checked_target(&r, "Orbit", out) {
            Ok(t) => t,
            Err(v) => return v,
        };
        let orbit = OrbitRequest {
            radius_m: req.param(1).map(f64::from),
            speed_mps: req.param(2).map(f64::from),
            yaw: req.param(3).map(|v| v as i32),
            centre_lat_lon_deg: t.lat_lon_deg,
            alt_amsl_m: t.alt_amsl_m,
        };
        let r = self.vehicle.orbit(&orbit);
        self.verdict(r, out)
    }

    /// Params 5/6/7 checked against the world's bounds, or DENIED with the reason said.
    fn checked_target(
        &mut self,
        req: &CommandRequest,
        what: &str,
        out: &mut Vec<Outbound>,
    ) -> Result<Target, Verdict> {
        let home = self.vehicle.home();
        let bounds = Bounds {
            home,
            here: LocalFrame::new(home).to_geo(self.vehicle.pos_ned_m()),
            limits: Limits::from_params(&self.params),
        };
        command_args::target(req, what, &bounds).map_err(|why| {
            self.say(Severity::Critical, &why, out);
            Verdict::with(MavResult::MAV_RESULT_DENIED)
        })
    }

    /// DO_CHANGE_SPEED: param2 = ground speed, m/s (−1 unchanged, −2 MPC_XY_CRUISE; above
    /// MPC_XY_VEL_MAX clipped); replans a mission.
    fn change_speed(
        &mut self,
        req: &CommandRequest,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        let cfg = self.vehicle.config();
        let (cruise, max) = (cfg.cruise_mps, cfg.max_xy_mps);
        let v = match command_args::speed(req, max) {
            Ok(SpeedRequest::Unchanged) => return Verdict::accepted(),
            Ok(SpeedRequest::Default) => cruise,
            Ok(SpeedRequest::Set(v, clipped)) => {
                if clipped {
                    let text = format!("Speed clipped to MPC_XY_VEL_MAX {max} m/s");
                    self.say(Severity::Warning, &text, out);
                }
                v
            }
            Err(why) => {
                self.say(Severity::Critical, &why, out);
                return Verdict::with(MavResult::MAV_RESULT_DENIED);
            }
        };
        let r = self.vehicle.change_speed(v, &self.missions, now);
        self.verdict(r, out)
    }

    /// MAV_CMD_INJECT_FAILURE: param1 FAILURE_UNIT, param2 FAILURE_TYPE, param3 instance.
    /// DENIED while SYS_FAILURE_EN is 0; UNSUPPORTED (with a STATUSTEXT naming the unit and
    /// type) for what is not simulated (vehicle/failures.rs).
    fn inject_failure(
        &mut self,
        req: &CommandRequest,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        if self.params.get_i32("SYS_FAILURE_EN") != Some(1) {
            let text = "Failure injection disabled: set SYS_FAILURE_EN to 1 first";
            self.say(Severity::Critical, text, out);
            return Verdict::with(MavResult::MAV_RESULT_DENIED);
        }
        let whole = |p: Option<f32>| match p {
            Some(v) if (0.0..65536.0).contains(&v) && v.fract() == 0.0 => Some(v as u32),
            None => Some(0),
            _ => None,
        };
        let (Some(unit), Some(kind), Some(instance)) =
            (whole(req.param(1)), whole(req.param(2)), whole(req.param(3)))
        else {
            let text = format!(
                "Failure injection: unit {:?}, type {:?}, instance {:?} must be whole numbers",
                req.param(1),
                req.param(2),
                req.param(3)
            );
            self.say(Severity::Critical, &text, out);
            return Verdict::with(MavResult::MAV_RESULT_DENIED);
        };
        match self.vehicle.inject_failure(unit, kind, instance, now) {
            Ok(events) => {
                // A restored link sends at once (this ACK too); a silenced one after it.
                self.links_silenced &= self.vehicle.failures().links_off;
                self.apply_vehicle_events(events, out);
                Verdict::accepted()
            }
            Err(why) => {
                self.say(Severity::Warning, &why.0, out);
                Verdict::with(MavResult::MAV_RESULT_UNSUPPORTED)
            }
        }
    }

    /// ACCEPTED with the vehicle's events sent, or DENIED with its reason as a STATUSTEXT.
    fn verdict(&mut self, outcome: Outcome, out: &mut Vec<Outbound>) -> Verdict {
        match outcome {
            Ok(events) => {
                self.apply_vehicle_events(events, out);
                Verdict::accepted()
            }
            Err(refusal) => {
                self.say(Severity::Critical, &refusal.0, out);
                Verdict::with(MavResult::MAV_RESULT_DENIED)
            }
        }
    }
}
