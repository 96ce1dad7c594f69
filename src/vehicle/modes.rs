//! Which script each mode flies and what happens when it ends. Mode semantics follow PX4:
//! Takeoff climbs then holds; Mission flies the stored mission (planned whole before it
//! starts); Hold hovers; Return climbs to RTL_RETURN_ALT, flies home around the fence, lands
//! and disarms; Land lands in place and disarms on touchdown.

use super::script::builder::compile;
use super::script::ops::{Op, OpEvent};
use super::script::route::{BuildContext, RouteBuilder, Travel};
use super::{FlightMode, MissionState, Severity, Vehicle, VehicleEvent};
use crate::mission::feasibility::is_home_line;
use crate::mission::item::MissionKind;
use crate::mission::nav::steps;
use crate::mission::store::MissionStore;
use crate::time::SimTime;
use nalgebra::Vector3;

impl Vehicle {
    fn build_ctx<'a>(&'a self, missions: &'a MissionStore) -> BuildContext<'a> {
        BuildContext { cfg: &self.cfg, frame: &self.frame, fence: missions.fence() }
    }

    fn cruise_mps(&self) -> f64 {
        self.speed_override_mps.unwrap_or(self.cfg.cruise_mps)
    }

    fn route_builder<'a>(&'a self, missions: &'a MissionStore) -> RouteBuilder<'a> {
        RouteBuilder::new(self.build_ctx(missions), self.pos_ned_m(), self.cruise_mps())
    }

    /// The travels (planner inputs and outputs) of the script being flown, in flight order,
    /// including those already flown; empty when no script runs. Read-only, for tools and tests
    /// that compare what the vehicle flies with what `hexpilot plan` shows.
    pub fn planned_travels(&self) -> &[Travel] {
        self.script.planned()
    }

    /// Plans and starts the stored mission from its current item.
    ///
    /// # Errors
    /// A readable reason (nothing stored, an item that cannot be flown, a leg that cannot be
    /// planned); the vehicle keeps doing what it did.
    pub(super) fn start_mission(
        &mut self,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) -> Result<(), String> {
        let items = missions.items(MissionKind::Mission);
        if items.is_empty() {
            return Err("no mission stored; upload one first".into());
        }
        let mut from = missions.current_seq();
        if self.mission_state == MissionState::Complete {
            from = 0;
        }
        let home_alt_m = self.home().alt_amsl_m;
        if from == 0 && items.len() > 1 && is_home_line(&items[0], home_alt_m) {
            // A QGC WPL home line uploaded as item 0 (MAVProxy's `wp load`): not flown.
            events.push(VehicleEvent::ItemCurrent(0));
            events.push(VehicleEvent::ItemReached(0));
            from = 1;
        }
        let steps = steps(items, from, home_alt_m).map_err(|e| e.to_string())?;
        let req = self.mission_request(missions.fence(), steps);
        self.plan_and_fly(req, now, events)
    }

    /// Climbs to `alt_rel_m` above home over the current position, then holds.
    pub(super) fn start_takeoff(
        &mut self,
        alt_rel_m: f64,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) {
        let mut b = self.route_builder(missions);
        b.climb_to(alt_rel_m, None);
        // A climb plans no leg: neither building nor compiling it can fail.
        let ops = b.finish().map_err(|e| e.to_string()).and_then(compile).unwrap_or_default();
        self.run_script(ops, now, events);
    }

    /// Plans the way home around the fence, lands there and disarms.
    ///
    /// # Errors
    /// A readable planning failure.
    pub(super) fn start_return(
        &mut self,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) -> Result<(), String> {
        let req = self.return_request(missions.fence());
        self.plan_and_fly(req, now, events)
    }

    /// Lands in place and disarms.
    pub(super) fn start_land(&mut self, now: SimTime, events: &mut Vec<VehicleEvent>) {
        let p = self.pos_ned_m();
        let ops = vec![
            Op::Land { north_m: p.x, east_m: p.y, seq: None },
            Op::Disarm { after_s: self.cfg.disarm_after_land_s },
        ];
        self.run_script(ops, now, events);
    }

    /// Flies to `target_ned_m` (planned around the fence) and holds there.
    ///
    /// # Errors
    /// A readable planning failure.
    pub(super) fn start_goto(
        &mut self,
        target_ned_m: Vector3<f64>,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) -> Result<(), String> {
        let req = self.goto_request(missions.fence(), target_ned_m);
        self.plan_and_fly(req, now, events)
    }

    /// Reacts to what the script reported.
    pub(super) fn on_script_events(&mut self, ops: Vec<OpEvent>, events: &mut Vec<VehicleEvent>) {
        let in_mission = |v: &Self| v.mode == FlightMode::Mission;
        for op in ops {
            match op {
                OpEvent::Current(seq) if in_mission(self) => {
                    events.push(VehicleEvent::ItemCurrent(seq));
                }
                OpEvent::Reached(seq) if in_mission(self) => {
                    events.push(VehicleEvent::ItemReached(seq));
                }
                OpEvent::Disarm => {
                    self.set_disarmed();
                    events.push(VehicleEvent::Said(Severity::Info, "Landed; disarmed".into()));
                }
                OpEvent::Finished => self.on_script_finished(events),
                _ => {}
            }
        }
    }

    fn on_script_finished(&mut self, events: &mut Vec<VehicleEvent>) {
        match self.mode {
            FlightMode::Mission => {
                self.mission_state = MissionState::Complete;
                events.push(VehicleEvent::Said(Severity::Info, "Mission finished".into()));
                events.push(VehicleEvent::MissionFinished);
            }
            FlightMode::Takeoff => self.mode = FlightMode::Hold,
            _ => {}
        }
    }
}
