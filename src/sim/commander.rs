//! Arming and mode changes (PX4's commander): pre-arm checks, which mode transitions are
//! allowed, and what the heartbeat reports. Flying the modes is the flight module's job.

use super::commands::Verdict;
use super::outbound::{Dest, Outbound};
use super::world::SimWorld;
use crate::protocol::command::CommandRequest;
use crate::time::SimTime;
use crate::vehicle::{FlightMode, LandedState};
use mavlink::dialects::common::{MavResult, MavSeverity};

/// Minimum battery charge to arm, fraction.
const ARM_MIN_BATTERY_FRAC: f64 = 0.2;

impl SimWorld {
    /// Arms after the pre-arm checks; refusals carry a STATUSTEXT reason.
    pub(super) fn arm(&mut self, force: bool, now: SimTime, out: &mut Vec<Outbound>) -> Verdict {
        if self.state.armed {
            return Verdict::accepted();
        }
        if !force && let Some(reason) = self.prearm_failure() {
            self.say(MavSeverity::MAV_SEVERITY_CRITICAL, &format!("Arming denied: {reason}"), out);
            return Verdict::with(MavResult::MAV_RESULT_DENIED);
        }
        self.state.armed = true;
        self.say(MavSeverity::MAV_SEVERITY_INFO, "Armed", out);
        self.on_armed(now, out)
    }

    /// Disarms; in the air only when forced (MAVSDK's kill), as PX4 does.
    pub(super) fn disarm(
        &mut self,
        force: bool,
        _now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        if !self.state.armed {
            return Verdict::accepted();
        }
        if self.state.landed != LandedState::OnGround && !force {
            self.say(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "Disarming denied: not landed; land first or force (kill)",
                out,
            );
            return Verdict::with(MavResult::MAV_RESULT_DENIED);
        }
        self.state.armed = false;
        self.say(MavSeverity::MAV_SEVERITY_INFO, "Disarmed", out);
        Verdict::accepted()
    }

    fn prearm_failure(&self) -> Option<String> {
        if !self.state.home.is_valid() {
            return Some("no valid home position; pass --home LAT,LON,ALT".into());
        }
        if self.state.battery_remaining_frac < ARM_MIN_BATTERY_FRAC {
            return Some(format!(
                "battery {:.0}% below {:.0}%",
                self.state.battery_remaining_frac * 100.0,
                ARM_MIN_BATTERY_FRAC * 100.0
            ));
        }
        None
    }

    /// Switches mode; the next heartbeat already shows it.
    pub(super) fn switch_mode(
        &mut self,
        mode: FlightMode,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        if mode == self.state.mode {
            return Verdict::accepted();
        }
        if self.state.armed && needs_flight(mode) {
            return self.flight_unavailable(mode, out);
        }
        let _ = now;
        self.state.mode = mode;
        Verdict::accepted()
    }

    fn on_armed(&mut self, _now: SimTime, out: &mut Vec<Outbound>) -> Verdict {
        if needs_flight(self.state.mode) {
            return self.flight_unavailable(self.state.mode, out);
        }
        Verdict::accepted()
    }

    /// NAV_TAKEOFF: altitude in param7 (AMSL, QGroundControl) or NaN (MIS_TAKEOFF_ALT).
    pub(super) fn takeoff(
        &mut self,
        _req: &CommandRequest,
        _now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        self.flight_unavailable(FlightMode::Takeoff, out)
    }

    /// DO_SET_MISSION_CURRENT: param1 = seq.
    pub(super) fn set_mission_current(
        &mut self,
        req: &CommandRequest,
        _now: SimTime,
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
        self.sync_mission_state();
        out.push(Outbound::msg(
            Dest::AllLinks,
            crate::telemetry::encode::mission_current(&self.state),
        ));
        Verdict::accepted()
    }

    /// DO_REPOSITION (goto).
    pub(super) fn reposition(
        &mut self,
        _req: &CommandRequest,
        _now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        self.flight_unavailable(FlightMode::Hold, out)
    }

    /// DO_CHANGE_SPEED in flight.
    pub(super) fn change_speed(
        &mut self,
        _req: &CommandRequest,
        _now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        self.flight_unavailable(self.state.mode, out)
    }

    fn flight_unavailable(&mut self, mode: FlightMode, out: &mut Vec<Outbound>) -> Verdict {
        let text = format!("{} needs the flying model, not wired yet", mode.name());
        self.say(MavSeverity::MAV_SEVERITY_WARNING, &text, out);
        Verdict::with(MavResult::MAV_RESULT_TEMPORARILY_REJECTED)
    }
}

/// Whether being armed in `mode` means the vehicle must fly.
fn needs_flight(mode: FlightMode) -> bool {
    matches!(mode, FlightMode::Mission | FlightMode::Takeoff)
}
