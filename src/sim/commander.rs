//! Arming and mode changes (PX4's commander): pre-arm checks, what each mode does when it is
//! entered armed or disarmed, and the guided commands (takeoff, goto, speed, set current).
//! MAVSDK arms then switches to Mission; QGroundControl switches to Mission then arms; pymavlink
//! sends MISSION_START. All three start the mission the moment the vehicle is armed in Mission.

use super::commands::Verdict;
use super::outbound::{Dest, Outbound};
use super::world::SimWorld;
use crate::protocol::command::CommandRequest;
use crate::telemetry::encode::mission_current;
use crate::time::SimTime;
use crate::vehicle::{FlightMode, LandedState};
use mavlink::dialects::common::{MavResult, MavSeverity};
use nalgebra::Vector3;

impl SimWorld {
    /// Arms after the pre-arm checks; refusals carry a STATUSTEXT reason.
    pub(super) fn arm(&mut self, force: bool, now: SimTime, out: &mut Vec<Outbound>) -> Verdict {
        if self.state.armed {
            return Verdict::accepted();
        }
        if !force
            && self.fcfg.prearm_checks
            && let Some(reason) = self.prearm_failure()
        {
            return self.deny(&format!("Arming denied: {reason}"), out);
        }
        self.state.armed = true;
        self.flight.set_armed(true);
        let started = match self.state.mode {
            FlightMode::Mission => self.start_mission(now, out),
            FlightMode::Takeoff => {
                let alt = self.pending_takeoff_alt_m.take().unwrap_or(self.fcfg.takeoff_alt_m);
                self.start_takeoff(alt, now, out);
                Ok(())
            }
            _ => Ok(()),
        };
        if let Err(reason) = started {
            self.state.armed = false;
            self.flight.set_armed(false);
            return self.deny(&format!("Arming denied: {reason}"), out);
        }
        self.say(MavSeverity::MAV_SEVERITY_INFO, "Armed", out);
        Verdict::accepted()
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
            return self.deny("Disarming denied: not landed; land first or force (kill)", out);
        }
        self.state.armed = false;
        self.flight.set_armed(false);
        self.say(MavSeverity::MAV_SEVERITY_INFO, "Disarmed", out);
        Verdict::accepted()
    }

    fn prearm_failure(&self) -> Option<String> {
        if !self.state.home.is_valid() {
            return Some("no valid home position; pass --home LAT,LON,ALT".into());
        }
        if self.state.battery_remaining_frac < self.fcfg.battery_min_frac {
            return Some(format!(
                "battery {:.0}% below SIM_BAT_MIN_PCT",
                self.state.battery_remaining_frac * 100.0
            ));
        }
        let p = self.flight.pos_ned_m();
        if let Some(zone) =
            super::upload_check::zone_containing(&self.frame, self.missions.fence(), p)
        {
            return Some(format!("vehicle inside {zone}"));
        }
        None
    }

    /// Switches mode; the next heartbeat already shows it. Armed, the mode's flight starts.
    pub(super) fn switch_mode(
        &mut self,
        mode: FlightMode,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        if mode == self.state.mode && (mode != FlightMode::Mission || self.flight.busy()) {
            return Verdict::accepted();
        }
        if self.state.armed
            && let Err(reason) = self.enter_armed(mode, now, out)
        {
            return self.deny(&format!("{} refused: {reason}", mode.name()), out);
        }
        if self.state.mode == FlightMode::Mission && mode != FlightMode::Mission {
            self.pause_mission_state();
        }
        self.state.mode = mode;
        Verdict::accepted()
    }

    /// What entering `mode` does while armed.
    fn enter_armed(
        &mut self,
        mode: FlightMode,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Result<(), String> {
        let airborne = !self.flight.on_ground();
        match mode {
            FlightMode::Mission => self.start_mission(now, out),
            FlightMode::Takeoff => {
                let alt = self.pending_takeoff_alt_m.take().unwrap_or(self.fcfg.takeoff_alt_m);
                self.start_takeoff(alt, now, out);
                Ok(())
            }
            FlightMode::Return if airborne => self.start_return(now, out),
            FlightMode::Land if airborne => {
                self.start_land(now, out);
                Ok(())
            }
            _ => {
                self.flight.hold_here();
                Ok(())
            }
        }
    }

    fn pause_mission_state(&mut self) {
        use crate::vehicle::MissionState;
        if self.state.mission_state == MissionState::Active {
            self.state.mission_state = MissionState::Paused;
        }
    }

    /// NAV_TAKEOFF: param7 is an AMSL altitude (QGroundControl) or NaN (MAVSDK: MIS_TAKEOFF_ALT).
    /// Disarmed, it selects Takeoff so that arming takes off (QGroundControl's order).
    pub(super) fn takeoff(
        &mut self,
        req: &CommandRequest,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        let alt = match req.param(7) {
            Some(amsl) => f64::from(amsl) - self.state.home.alt_amsl_m,
            None => self.fcfg.takeoff_alt_m,
        };
        if !(alt.is_finite() && alt > 0.5) {
            return self.deny(
                &format!("Takeoff refused: altitude {alt:.1} m above home is not positive"),
                out,
            );
        }
        if !self.flight.on_ground() {
            return self.deny("Takeoff refused: already flying", out);
        }
        self.pending_takeoff_alt_m = Some(alt);
        let v = self.switch_mode(FlightMode::Takeoff, now, out);
        if v.result != MavResult::MAV_RESULT_ACCEPTED {
            self.pending_takeoff_alt_m = None;
        }
        v
    }

    /// DO_SET_MISSION_CURRENT: param1 = seq. In flight, the mission is replanned from there.
    pub(super) fn set_mission_current(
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
        self.sync_mission_state();
        out.push(Outbound::msg(Dest::AllLinks, mission_current(&self.state)));
        self.replan_if_flying_mission(now, out);
        Verdict::accepted()
    }

    /// Replans the running mission from the current item (after set-current, a new upload or a
    /// speed change); a failure holds where the vehicle is.
    pub(super) fn replan_if_flying_mission(&mut self, now: SimTime, out: &mut Vec<Outbound>) {
        if self.state.mode != FlightMode::Mission || !self.state.armed || self.flight.on_ground() {
            return;
        }
        if let Err(reason) = self.start_mission(now, out) {
            self.flight.hold_here();
            self.state.mode = FlightMode::Hold;
            self.say(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                &format!("Replan failed, holding: {reason}"),
                out,
            );
        }
    }

    /// DO_REPOSITION (goto): lat/lon (NaN = here), param7 AMSL altitude (NaN = current);
    /// param2 bit 0 switches to Hold, as MAVSDK and QGroundControl ask.
    pub(super) fn reposition(
        &mut self,
        req: &CommandRequest,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        if !self.state.armed || self.flight.on_ground() {
            return self.deny("Reposition refused: not flying; take off first", out);
        }
        let here = self.flight.pos_ned_m();
        let (n, e) = match req.lat_lon_deg() {
            Some((lat, lon)) => self.frame.to_ne_m(lat, lon),
            None => (here.x, here.y),
        };
        let down = req.param(7).map_or(here.z, |amsl| self.state.home.alt_amsl_m - f64::from(amsl));
        if let Err(reason) = self.start_goto(Vector3::new(n, e, down), now, out) {
            return self.deny(&format!("Reposition refused: {reason}"), out);
        }
        if self.state.mode == FlightMode::Mission {
            self.pause_mission_state();
        }
        self.state.mode = FlightMode::Hold;
        Verdict::accepted()
    }

    /// DO_CHANGE_SPEED: param2 = ground speed, m/s (−1 or NaN = unchanged); replans a mission.
    pub(super) fn change_speed(
        &mut self,
        req: &CommandRequest,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Verdict {
        let Some(v) = req.param(2).filter(|v| *v > 0.0) else {
            return Verdict::accepted();
        };
        let max = self.fcfg.planner.straight_max_mps;
        if f64::from(v) > max {
            return self.deny(&format!("Speed {v} m/s refused: above HEX_VS_MAX {max} m/s"), out);
        }
        self.speed_override_mps = Some(f64::from(v));
        self.replan_if_flying_mission(now, out);
        Verdict::accepted()
    }

    fn deny(&mut self, text: &str, out: &mut Vec<Outbound>) -> Verdict {
        self.say(MavSeverity::MAV_SEVERITY_CRITICAL, text, out);
        Verdict::with(MavResult::MAV_RESULT_DENIED)
    }
}
