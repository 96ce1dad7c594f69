//! The world's flight logic: which script each mode flies, what happens when it ends, and
//! stepping the physics between telemetry deadlines. Mode semantics follow PX4: Takeoff climbs
//! then holds; Mission flies the stored mission (planned whole before it starts); Hold hovers;
//! Return climbs to RTL_RETURN_ALT, flies home around the fence, lands and disarms; Land lands
//! in place and disarms on touchdown.

use super::outbound::{Dest, Outbound};
use super::world::SimWorld;
use crate::flight::ops::{Op, OpEvent};
use crate::flight::script_builder::{BuildContext, Builder, mission_script};
use crate::mission::item::MissionKind;
use crate::mission::nav::expand;
use crate::telemetry::encode::{mission_current, mission_item_reached};
use crate::time::{SimDuration, SimTime};
use crate::vehicle::{FlightMode, MissionState};
use mavlink::dialects::common::MavSeverity;
use nalgebra::Vector3;

/// Mission logic runs at least this often, simulated time.
const LOGIC_TICK: SimDuration = SimDuration::from_millis(20);

impl SimWorld {
    fn build_ctx(&self) -> BuildContext<'_> {
        BuildContext { cfg: &self.fcfg, frame: &self.frame, fence: self.missions.fence() }
    }

    fn cruise_mps(&self) -> f64 {
        self.speed_override_mps.unwrap_or(self.fcfg.cruise_mps)
    }

    /// Plans and starts the stored mission from its current item.
    ///
    /// # Errors
    /// A readable reason (nothing stored, an item that cannot be flown, a leg that cannot be
    /// planned); the vehicle keeps doing what it did.
    pub(super) fn start_mission(
        &mut self,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Result<(), String> {
        let items = self.missions.items(MissionKind::Mission);
        if items.is_empty() {
            return Err("no mission stored; upload one first".into());
        }
        let mut from = self.missions.current_seq();
        if self.state.mission_state == MissionState::Complete {
            from = 0;
        }
        let steps = expand(items, from, self.state.home.alt_amsl_m).map_err(|e| e.to_string())?;
        let ops = mission_script(
            self.build_ctx(),
            &steps,
            self.flight.pos_ned_m(),
            self.flight.on_ground(),
            self.cruise_mps(),
        )?;
        self.state.mission_state = MissionState::Active;
        let events = self.flight.run(ops, now);
        self.on_flight_events(events, out);
        Ok(())
    }

    /// Climbs to `alt_rel_m` above home over the current position, then holds.
    pub(super) fn start_takeoff(&mut self, alt_rel_m: f64, now: SimTime, out: &mut Vec<Outbound>) {
        let mut b = Builder::new(self.build_ctx(), self.flight.pos_ned_m(), self.cruise_mps());
        b.climb_to(alt_rel_m, None);
        let ops = b.finish().unwrap_or_default();
        let events = self.flight.run(ops, now);
        self.on_flight_events(events, out);
    }

    /// Plans the way home around the fence, lands there and disarms.
    ///
    /// # Errors
    /// A readable planning failure.
    pub(super) fn start_return(
        &mut self,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Result<(), String> {
        let mut b = Builder::new(self.build_ctx(), self.flight.pos_ned_m(), self.cruise_mps());
        b.return_home(None)?;
        let ops = b.finish()?;
        let events = self.flight.run(ops, now);
        self.on_flight_events(events, out);
        Ok(())
    }

    /// Lands in place and disarms.
    pub(super) fn start_land(&mut self, now: SimTime, out: &mut Vec<Outbound>) {
        let p = self.flight.pos_ned_m();
        let ops = vec![
            Op::Land { north_m: p.x, east_m: p.y, seq: None },
            Op::Disarm { after_s: self.fcfg.disarm_after_land_s },
        ];
        let events = self.flight.run(ops, now);
        self.on_flight_events(events, out);
    }

    /// Flies to `target_ned_m` (planned around the fence) and holds there.
    ///
    /// # Errors
    /// A readable planning failure.
    pub(super) fn start_goto(
        &mut self,
        target_ned_m: Vector3<f64>,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) -> Result<(), String> {
        let mut b = Builder::new(self.build_ctx(), self.flight.pos_ned_m(), self.cruise_mps());
        b.goal(target_ned_m, self.fcfg.acceptance_m, None, None);
        let ops = b.finish()?;
        let events = self.flight.run(ops, now);
        self.on_flight_events(events, out);
        Ok(())
    }

    /// Reacts to what the script reported.
    pub(super) fn on_flight_events(&mut self, events: Vec<OpEvent>, out: &mut Vec<Outbound>) {
        for ev in events {
            match ev {
                OpEvent::Current(seq)
                    if self.state.mode == FlightMode::Mission && self.missions.set_current(seq) =>
                {
                    self.state.mission_seq = seq;
                    out.push(Outbound::msg(Dest::AllLinks, mission_current(&self.state)));
                }
                OpEvent::Reached(seq) if self.state.mode == FlightMode::Mission => {
                    out.push(Outbound::msg(Dest::AllLinks, mission_item_reached(seq)));
                }
                OpEvent::Disarm => {
                    self.state.armed = false;
                    self.flight.set_armed(false);
                    self.say(MavSeverity::MAV_SEVERITY_INFO, "Landed; disarmed", out);
                }
                OpEvent::Finished => self.on_script_finished(out),
                _ => {}
            }
        }
    }

    fn on_script_finished(&mut self, out: &mut Vec<Outbound>) {
        match self.state.mode {
            FlightMode::Mission => {
                self.state.mission_state = MissionState::Complete;
                self.say(MavSeverity::MAV_SEVERITY_INFO, "Mission finished", out);
                out.push(Outbound::msg(Dest::AllLinks, mission_current(&self.state)));
            }
            FlightMode::Takeoff => self.state.mode = FlightMode::Hold,
            _ => {}
        }
    }

    /// Steps physics and mission logic up to `target`, emitting telemetry at its due times.
    pub(super) fn fly_until(&mut self, target: SimTime, out: &mut Vec<Outbound>) {
        while self.now < target {
            let due = self.next_deadline().unwrap_or(target).max(self.now + SimDuration(1));
            let next = target.min(self.now + LOGIC_TICK).min(due);
            if let Err(e) = self.flight.step_to(next) {
                self.say(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    &format!("Flight failure: {e}; disarming"),
                    out,
                );
                self.state.armed = false;
                self.flight.set_armed(false);
            }
            self.now = next;
            let events = self.flight.tick(next);
            self.on_flight_events(events, out);
            self.sync_from_flight(next.saturating_since(self.last_sync));
            self.emit_due(out);
        }
    }

    fn sync_from_flight(&mut self, dt: SimDuration) {
        self.last_sync = self.now;
        let f = &self.flight;
        self.state.pos_ned_m = f.pos_ned_m();
        self.state.vel_ned_mps = f.vel_ned_mps();
        self.state.att_frd_to_ned = f.attitude();
        self.state.rate_frd_radps = f.rates_frd_radps();
        self.state.throttle_frac = if self.state.armed { f.throttle_frac() } else { 0.0 };
        self.state.landed = f.landed_state();
        self.max_cross_track_m = self.max_cross_track_m.max(f.cross_track_m());
        if self.state.armed {
            let drain = dt.as_secs_f64() / self.fcfg.battery_drain_s.max(1.0);
            self.state.battery_remaining_frac =
                (self.state.battery_remaining_frac - drain).max(0.0);
            self.state.battery_consumed_mah =
                (1.0 - self.state.battery_remaining_frac) * self.fcfg.battery_capacity_mah;
            self.state.battery_current_a =
                self.fcfg.battery_capacity_mah * 3.6 / self.fcfg.battery_drain_s.max(1.0);
        } else {
            self.state.battery_current_a = 0.0;
        }
        self.state.battery_voltage_v = 21.0 + 4.2 * self.state.battery_remaining_frac;
    }
}
