//! The airspace in flight: external targets pass through the fence guard
//! ([`super::fence_guard`]) with one STATUSTEXT per episode, and a fence changed in flight
//! reroutes whatever the vehicle does:
//!
//! * Mission, Return and a goto (Hold with a script) are replanned from where the vehicle is,
//!   through the planning request (deferred: the vehicle holds while the runtime plans);
//! * a vehicle inside a new zone, within its margin, or whose stopping point is, first leaves
//!   by the shortest way (to the nearest point the planner counts as free, whose straight way
//!   crosses no other zone) and says so; then it carries on (replans, holds, lands);
//! * no way out, or no route around the new zones: GF_ACTION (a warning or none: it holds).

use super::failsafe::{FailsafeAction, FailsafeCause};
use super::fence_guard::FenceGuard;
use super::script::ops::Op;
use super::{FlightMode, Severity, Vehicle, VehicleEvent};
use crate::guidance::{Directive, TrackTarget};
use crate::mission::fence::Fence;
use crate::mission::item::MissionKind;
use crate::mission::store::MissionStore;
use crate::planner::hex::{Hex, circumradius_m};
use crate::planner::zones::ZoneNe;
use crate::time::{SimDuration, SimTime};
use crate::vehicle::MissionState;
use nalgebra::Vector3;

/// How long without a limit ends an episode (the next limit is said again).
pub const EPISODE_GAP: SimDuration = SimDuration::from_secs(1);
/// An escape point counts as reached within this horizontal distance, m…
const ESCAPE_REACHED_M: f64 = 1.5;
/// …flying slower than this, m/s.
const ESCAPE_SLOW_MPS: f64 = 0.8;
/// Farthest escape searched, in cells from the stopping point.
const ESCAPE_RINGS: i32 = 40;
/// Clearance beyond the margin an escape that needs no plan keeps, m.
const ESCAPE_EXTRA_M: f64 = 1.0;

/// Which zone limits the external target, said once per episode.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Episode {
    zone: Option<String>,
    last: SimTime,
}

impl Episode {
    /// The guard limited (`Some(zone)`) or passed the target at `now`: the zone to say when an
    /// episode begins (a new zone, or after [`EPISODE_GAP`] without a limit).
    pub fn update(&mut self, zone: Option<&str>, now: SimTime) -> Option<String> {
        match zone {
            Some(z) => {
                let new = self.zone.as_deref() != Some(z);
                self.zone = Some(z.to_string());
                self.last = now;
                new.then(|| z.to_string())
            }
            None => {
                if self.zone.is_some() && now.saturating_since(self.last) >= EPISODE_GAP {
                    self.zone = None;
                }
                None
            }
        }
    }
}

/// What the vehicle does once clear of the zones.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Then {
    Mission,
    Return,
    Goto(Vector3<f64>),
    Land,
    Hold,
}

impl Then {
    fn planned(self) -> bool {
        matches!(self, Then::Mission | Then::Return | Then::Goto(_))
    }
}

/// A way out being flown.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Escape {
    to_ned_m: Vector3<f64>,
    mode: FlightMode,
    then: Then,
}

/// What the vehicle remembers about the airspace between ticks.
#[derive(Debug, Clone, Default)]
pub(super) struct Airspace {
    episode: Episode,
    escape: Option<Escape>,
    /// The guard for the stored fence, with the fence version it was built for.
    guard: Option<(u32, FenceGuard)>,
    /// When a position setpoint in a zone was last refused aloud.
    refusal_said: Option<SimTime>,
}

/// A refused position setpoint is said again only after this long.
pub const ZONE_REFUSAL_REPEAT: SimDuration = SimDuration::from_secs(10);

impl Vehicle {
    /// The fence guard for `fence` with this vehicle's margin (HEX_MARGIN_M) and braking
    /// (HCTL_BRAKE_A). `fence_guard(f).refusal(pos)` refuses a position setpoint in a zone.
    pub fn fence_guard(&self, fence: &Fence) -> FenceGuard {
        let margin = self.cfg.planner.margin_m;
        FenceGuard::new(fence, &self.frame, margin, self.cfg.gains.guidance.brake_mps2)
    }

    /// Keeps the guard for the stored fence (rebuilt when the fence or the margin changed).
    pub(super) fn refresh_guard(&mut self, missions: &MissionStore) {
        let version = missions.version(MissionKind::Fence);
        let margin = self.cfg.planner.margin_m;
        let fresh = self.airspace.guard.as_ref().is_some_and(|(v, g)| {
            // (A store swapped for another with the same version: its zones tell.)
            let same_zones = !g.is_empty() || missions.fence().zones.is_empty();
            *v == version && g.margin_m() == margin && same_zones
        });
        if !fresh {
            self.airspace.guard = Some((version, self.fence_guard(missions.fence())));
        }
    }

    /// Why an external position target inside a zone (or its margin) of the stored fence is
    /// refused, said at most every [`ZONE_REFUSAL_REPEAT`]: `Some(events)` when refused.
    pub(super) fn refuse_in_zone(
        &mut self,
        target: &TrackTarget,
        now: SimTime,
    ) -> Option<Vec<VehicleEvent>> {
        let pos = target.pos_ned_m?;
        let (_, guard) = self.airspace.guard.as_ref()?;
        let why = guard.refusal(pos)?;
        let due = self
            .airspace
            .refusal_said
            .is_none_or(|t| now.saturating_since(t) >= ZONE_REFUSAL_REPEAT);
        if !due {
            return Some(Vec::new());
        }
        self.airspace.refusal_said = Some(now);
        let text = format!("Setpoint refused: {why}; keeping the previous one");
        Some(vec![VehicleEvent::Said(Severity::Warning, text)])
    }

    /// A hold where the vehicle is, facing where it faces.
    pub(super) fn sensed_yaw_hold(&self) -> TrackTarget {
        let s = self.heli.sensed_state();
        TrackTarget::hold(s.pos_ned_m, s.euler_rad().2)
    }

    /// An external directive limited by the fence guard; says which zone limits it once per
    /// episode.
    pub(super) fn guard_external(
        &mut self,
        d: Directive<'static>,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) -> Directive<'static> {
        let Directive::Track(target) = d else { return d };
        let Some((_, guard)) = self.airspace.guard.as_ref() else { return d };
        if guard.is_empty() {
            return d;
        }
        let g = guard.limit(&target, self.pos_ned_m());
        if let Some(zone) = self.airspace.episode.update(g.zone.as_deref(), now) {
            let m = self.cfg.planner.margin_m;
            events.push(VehicleEvent::Said(
                Severity::Warning,
                format!("Fence: setpoint limited {m:.0} m short of {zone}; following the rest"),
            ));
        }
        Directive::Track(g.target)
    }

    /// The fence was replaced or cleared: what the vehicle flies is rerouted around the new
    /// zones (see the module documentation).
    pub fn fence_changed(&mut self, missions: &MissionStore, now: SimTime) -> Vec<VehicleEvent> {
        let flying = self.armed && !self.heli.on_ground();
        let events = self.reroute_for_fence(missions, now);
        if flying {
            // What the vehicle did about the new fence is an incident of the flight (reports).
            let n = missions.fence().zones.len();
            let did: Vec<&str> = events
                .iter()
                .filter_map(|e| match e {
                    VehicleEvent::Said(_, text) => Some(text.as_str()),
                    _ => None,
                })
                .collect();
            let text = match did.is_empty() {
                true => format!("Fence changed in flight ({n} zones)"),
                false => did.join("; "),
            };
            self.log_incident(&text, now);
        }
        events
    }

    fn reroute_for_fence(&mut self, missions: &MissionStore, now: SimTime) -> Vec<VehicleEvent> {
        let mut events = Vec::new();
        if missions.count(MissionKind::Mission) == 0 {
            self.mission_state = MissionState::NotStarted;
        }
        self.airspace.escape = None;
        self.refresh_guard(missions);
        if !self.armed || self.heli.on_ground() {
            return events;
        }
        if self.mode == FlightMode::Mission && missions.count(MissionKind::Mission) == 0 {
            // The mission went with the fence (a clear-all): as a cleared mission, it holds.
            events.extend(self.replan(missions, now));
        }
        let then = self.continuation();
        let guard = self.fence_guard(missions.fence());
        let pos = self.pos_ned_m();
        let vel = self.heli.sensed_state().vel_ned_mps;
        let brake = self.cfg.gains.guidance.brake_mps2.max(0.1);
        let stop = pos + Vector3::new(vel.x, vel.y, 0.0) * (vel.xy().norm() / (2.0 * brake));
        if let Some(zone) = self.too_close(&guard, missions.fence(), pos, stop, then) {
            self.leave(&guard, missions, (pos, stop), (then, &zone), now, &mut events);
            return events;
        }
        if then.planned() {
            self.carry_on(then, missions, now, &mut events);
        }
        events
    }

    /// What the current mode goes on with after a fence change.
    fn continuation(&self) -> Then {
        let running = !self.script.is_empty() || self.pending_plan().is_some();
        let following = matches!(self.script.current(), Some(Op::Follow { .. } | Op::Climb { .. }));
        match self.mode {
            FlightMode::Mission if running => Then::Mission,
            FlightMode::Return => match self.script.current() {
                Some(Op::Land { .. } | Op::Disarm { .. }) => Then::Land,
                _ => Then::Return,
            },
            FlightMode::Land => Then::Land,
            FlightMode::Hold if following => match self.script.last() {
                Some(Op::Wait { pos_ned_m, .. }) => Then::Goto(*pos_ned_m),
                _ => Then::Hold,
            },
            FlightMode::Hold => self.pending_goto().map_or(Then::Hold, Then::Goto),
            _ => Then::Hold,
        }
    }

    /// The zone the vehicle (or where it would stop) is inside or too close to, if any; for
    /// a planned continuation also a start the planner counts as blocked.
    fn too_close(
        &self,
        guard: &FenceGuard,
        fence: &Fence,
        pos: Vector3<f64>,
        stop: Vector3<f64>,
        then: Then,
    ) -> Option<String> {
        let alt = -pos.z;
        for p in [pos, stop] {
            if let Some((free, zone)) = guard.free_m((p.x, p.y), alt)
                && free < 0.0
            {
                return Some(zone);
            }
        }
        if then.planned() {
            let zones = ZoneNe::from_fence(fence, &self.frame);
            let cell = Hex::from_ne_m(pos.x, pos.y, self.cfg.planner.cell_m);
            return self.cell_blocked(&zones, cell, alt);
        }
        None
    }

    /// The planner's test: the zone blocking `cell` at `alt_m` (its disc grown by the margin
    /// touches a no-flight zone, or lies outside every inclusion zone).
    fn cell_blocked(&self, zones: &[ZoneNe], cell: Hex, alt_m: f64) -> Option<String> {
        let pc = &self.cfg.planner;
        let p = cell.to_ne_m(pc.cell_m);
        let rad = circumradius_m(pc.cell_m);
        let applies = |z: &&ZoneNe| z.applies_at(alt_m, pc.level_m, pc.margin_m);
        if let Some(z) = zones
            .iter()
            .filter(applies)
            .find(|z| !z.inclusion && z.blocks_cell(p, rad, pc.margin_m))
        {
            return Some(z.label.clone());
        }
        let mut incl = zones.iter().filter(|z| z.inclusion).filter(applies).peekable();
        let first = incl.peek().map(|z| z.label.clone());
        let inside = incl.any(|z| z.contains_cell(p, rad, pc.margin_m));
        first.filter(|_| !inside).map(|l| format!("the outside of {l}"))
    }

    /// The nearest point out of every zone's reach from `stop` (for a planned continuation: a
    /// cell centre the planner counts as free), whose straight way from `pos` enters no zone
    /// `pos` is clear of; None when boxed in.
    fn escape_point(
        &self,
        guard: &FenceGuard,
        fence: &Fence,
        (pos, stop): (Vector3<f64>, Vector3<f64>),
        then: Then,
    ) -> Option<Vector3<f64>> {
        let cell_m = self.cfg.planner.cell_m;
        let alt = -pos.z;
        let zones = ZoneNe::from_fence(fence, &self.frame);
        let centre = Hex::from_ne_m(stop.x, stop.y, cell_m);
        let mut best: Option<(f64, Vector3<f64>)> = None;
        for dq in -ESCAPE_RINGS..=ESCAPE_RINGS {
            for dr in -ESCAPE_RINGS..=ESCAPE_RINGS {
                let cell = Hex::new(centre.q + dq, centre.r + dr);
                if cell.hex_distance(centre) > ESCAPE_RINGS {
                    continue;
                }
                let (n, e) = cell.to_ne_m(cell_m);
                let d = ((n - stop.x).powi(2) + (e - stop.y).powi(2)).sqrt();
                if best.is_some_and(|b| b.0 <= d) {
                    continue;
                }
                let free = guard.free_m((n, e), alt).is_none_or(|f| f.0 >= ESCAPE_EXTRA_M);
                let ok = free
                    && (!then.planned() || self.cell_blocked(&zones, cell, alt).is_none())
                    && guard.way_clear((pos.x, pos.y), (n, e), alt);
                if ok {
                    best = Some((d, Vector3::new(n, e, pos.z)));
                }
            }
        }
        let best = best.map(|b| b.1)?;
        if then.planned() {
            return Some(best);
        }
        // Needing no plan: the point on the way to that cell where the margin is cleared.
        Some(self.nearest_clear_on_way(guard, stop, best))
    }

    /// The first point of the way `from → to` that is clear of every margin (by
    /// [`ESCAPE_EXTRA_M`]); `to` itself if none is sooner.
    fn nearest_clear_on_way(
        &self,
        guard: &FenceGuard,
        from: Vector3<f64>,
        to: Vector3<f64>,
    ) -> Vector3<f64> {
        let steps = 64;
        (0..=steps)
            .map(|k| from + (to - from) * (f64::from(k) / f64::from(steps)))
            .find(|p| guard.free_m((p.x, p.y), -p.z).is_none_or(|f| f.0 >= ESCAPE_EXTRA_M))
            .unwrap_or(to)
    }

    /// Leaves the zone by the shortest way (or, boxed in, GF_ACTION).
    fn leave(
        &mut self,
        guard: &FenceGuard,
        missions: &MissionStore,
        (pos, stop): (Vector3<f64>, Vector3<f64>),
        (then, zone): (Then, &str),
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) {
        let Some(to) = self.escape_point(guard, missions.fence(), (pos, stop), then) else {
            let why = format!("boxed in at {zone}: no way out");
            self.no_route(&why, missions, now, events);
            return;
        };
        let dist = (to - pos).xy().norm();
        events.push(VehicleEvent::Said(
            Severity::Warning,
            format!("Fence: too close to {zone}; leaving by the shortest way ({dist:.0} m)"),
        ));
        // A plan still being made was made for the old fence.
        self.drop_pending_plan();
        self.airspace.escape = Some(Escape { to_ned_m: to, mode: self.mode, then });
        let wait = Op::Wait { pos_ned_m: to, duration_s: f64::INFINITY, yaw_rad: None, seq: None };
        self.run_script(vec![wait], now, events);
    }

    /// Whether the vehicle is flying the way out of a zone a new fence put it in or near (the
    /// geofence breach detector does not act meanwhile).
    pub(super) fn escaping_zone(&self) -> bool {
        self.airspace.escape.is_some()
    }

    /// Once a way out is flown: carry on with what the mode does (tick stage).
    pub(super) fn airspace_tick(
        &mut self,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) {
        let Some(e) = self.airspace.escape else { return };
        let flying_it = matches!(self.script.current(),
            Some(Op::Wait { pos_ned_m, .. }) if *pos_ned_m == e.to_ned_m);
        if !self.armed || self.mode != e.mode || !flying_it {
            // A client changed mode, or a failsafe acted: the way out is over.
            self.airspace.escape = None;
            return;
        }
        let s = self.heli.sensed_state();
        let reached = (s.pos_ned_m - e.to_ned_m).xy().norm() < ESCAPE_REACHED_M
            && s.vel_ned_mps.xy().norm() < ESCAPE_SLOW_MPS;
        if !reached {
            return;
        }
        self.airspace.escape = None;
        events.push(VehicleEvent::Said(Severity::Info, "Fence: clear of the zones".into()));
        match e.then {
            Then::Hold => self.hold_here(),
            Then::Land => {
                self.start_land(now, events);
            }
            planned => self.carry_on(planned, missions, now, events),
        }
    }

    /// Replans the mode's flight from here around the fence; no route: GF_ACTION.
    fn carry_on(
        &mut self,
        then: Then,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) {
        let (what, result) = match then {
            Then::Mission => ("mission", self.start_mission(missions, now, events)),
            Then::Return => ("return", self.start_return(missions, now, events)),
            Then::Goto(t) => ("goto", self.start_goto(t, missions, now, events)),
            Then::Land | Then::Hold => return,
        };
        match result {
            Ok(()) if self.pending_plan().is_some() => self.mark_airspace_replan(),
            Ok(()) => {
                self.clear_failsafe(FailsafeCause::GeofenceBreach);
                events.push(VehicleEvent::Said(
                    Severity::Info,
                    format!("Fence changed: {what} replanned around the zones"),
                ));
            }
            Err(reason) => self.no_route(&reason, missions, now, events),
        }
    }

    /// No route around the zones: GF_ACTION (a warning, none, or a cause already active: the
    /// vehicle holds where it is, it never flies on into a zone).
    pub(super) fn no_route(
        &mut self,
        reason: &str,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) {
        let text = format!("Geofence: no route around the zones ({reason})");
        let action = self.cfg.failsafe.geofence_action();
        let moved = action.is_some_and(|a| {
            let said = format!("{text}; GF_ACTION {}", a.name());
            let cause = FailsafeCause::GeofenceBreach;
            self.raise_failsafe(cause, a, &said, missions, now, events) && a != FailsafeAction::Warn
        });
        if !moved {
            if self.mode == FlightMode::Mission {
                self.pause_mission();
            }
            self.hold_here();
            self.mode = FlightMode::Hold;
            events.push(VehicleEvent::Said(Severity::Critical, format!("{text}; holding")));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_episode_is_said_once_until_a_gap_or_another_zone() {
        let mut e = Episode::default();
        let t = |ms: u64| SimTime::ZERO + SimDuration::from_millis(ms);
        assert_eq!(e.update(Some("a"), t(0)).as_deref(), Some("a"));
        assert_eq!(e.update(Some("a"), t(10)), None);
        assert_eq!(e.update(None, t(500)), None);
        assert_eq!(e.update(Some("a"), t(600)), None, "a short pause is the same episode");
        assert_eq!(e.update(Some("b"), t(610)).as_deref(), Some("b"));
        assert_eq!(e.update(None, t(2000)), None);
        assert_eq!(e.update(Some("b"), t(2010)).as_deref(), Some("b"));
    }
}
