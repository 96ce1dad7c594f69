//! The traffic stage of the tick and the replanning around ADS-B targets (the model is in
//! [`super::traffic`]): a target too close takes NAV_TRAFF_AVOID's action; a swept zone near
//! the route that the plan did not avoid replans the mission or return being flown.

use super::failsafe::{FailsafeAction, FailsafeCause};
use super::traffic::{
    CHECK_EVERY, Planned, REPLAN_BACKOFF, REPLAN_EVERY, TRAFFIC_ZONE_LABEL, Target, TrafficReport,
    distance_to_segment, separated, swept_zone,
};
use super::{FlightMode, Severity, Vehicle, VehicleEvent};
use crate::mission::fence::Fence;
use crate::mission::store::MissionStore;
use crate::time::{SimDuration, SimTime};
use nalgebra::Vector3;

impl Vehicle {
    /// An ADS-B report arrived at `now` (ignored while NAV_TRAFF_AVOID is 0); the next tick
    /// decides what it changes.
    pub fn traffic_report(&mut self, r: TrafficReport, now: SimTime) {
        if self.cfg.traffic.enabled() {
            self.traffic.report(r, now);
        }
    }

    /// The tracked ADS-B targets.
    pub fn traffic_targets(&self) -> &[Target] {
        self.traffic.targets()
    }

    /// `fence` with every tracked target's swept zone added (what each plan goes around).
    pub(super) fn fence_with_traffic(&self, fence: &Fence) -> Fence {
        let mut f = fence.clone();
        if self.cfg.traffic.enabled() {
            let cfg = &self.cfg.traffic;
            f.zones.extend(self.traffic.targets.iter().map(|t| {
                swept_zone(cfg, t, self.now, self.zone_horizon_s(t, self.now), &self.frame)
            }));
        }
        f
    }

    /// A plan was just made at `now` around the targets tracked now.
    pub(super) fn traffic_planned(&mut self, now: SimTime) {
        let t = &mut self.traffic;
        t.planned = t
            .targets
            .iter()
            .map(|tg| Planned {
                icao: tg.report.icao,
                target: tg.clone(),
                from: now,
                horizon_s: 0.0,
            })
            .collect();
        for i in 0..self.traffic.planned.len() {
            let h = self.zone_horizon_s(&self.traffic.planned[i].target, now);
            self.traffic.planned[i].horizon_s = h;
        }
    }

    /// The horizon `t`'s zone is swept over for a plan made at `now`: NAV_TRAFF_COLL_T, halved
    /// (up to six times) while the zone would hold the vehicle itself (a target coming
    /// towards it): the plan then leads out of the track's near part and is redone soon. A
    /// vehicle inside the cylinder itself keeps the whole horizon (no plan leads out of it).
    fn zone_horizon_s(&self, t: &Target, now: SimTime) -> f64 {
        let cfg = &self.cfg.traffic;
        let p = &self.cfg.planner;
        let clear_m = cfg.hor_m + p.margin_m + p.cell_m / 3f64.sqrt();
        let grow_m = cfg.ver_m + 0.5 * p.level_m + p.margin_m;
        let here = self.pos_ned_m();
        let holds_here = |h: f64| {
            let (a, b) = (t.pos_at(now), t.pos_at(now + SimDuration::from_secs_f64(h)));
            let (lo, hi) = ((-a.z).min(-b.z), (-a.z).max(-b.z));
            let vertical = !t.report.alt_known || (-here.z > lo - grow_m && -here.z < hi + grow_m);
            vertical && distance_to_segment((a.x, a.y), (b.x, b.y), (here.x, here.y)) < clear_m
        };
        let mut h = cfg.horizon_s;
        for _ in 0..6 {
            if !holds_here(h) {
                return h;
            }
            h *= 0.5;
        }
        cfg.horizon_s
    }

    /// The traffic stage of the tick (see the module doc).
    pub(super) fn traffic_stage(
        &mut self,
        now: SimTime,
        missions: &MissionStore,
        events: &mut Vec<VehicleEvent>,
    ) {
        self.traffic.expire(now);
        if !self.cfg.traffic.enabled() || self.traffic.targets.is_empty() {
            self.clear_failsafe(FailsafeCause::Traffic);
            return;
        }
        self.traffic_conflict(now, missions, events);
        self.traffic_replan(now, missions, events);
    }

    /// The first target whose cylinder the vehicle is in, with its horizontal distance.
    fn closest_conflict(&self, now: SimTime) -> Option<(Target, f64)> {
        let here = self.pos_ned_m();
        let cfg = &self.cfg.traffic;
        self.traffic
            .targets
            .iter()
            .map(|t| (t, t.pos_at(now)))
            .filter(|(t, p)| !separated(cfg, here, *p, t.report.alt_known))
            .map(|(t, p)| (t.clone(), (here.x - p.x).hypot(here.y - p.y)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// PX4's traffic alert for `t` at distance `d_m`, ending with `tail`.
    fn traffic_alert(t: &Target, d_m: f64, tail: &str) -> String {
        format!(
            "Traffic alert - ICAO Address {}! Separation Distance {}, Heading {}{tail}",
            t.report.icao,
            d_m.round() as i64,
            t.heading_deg().round() as i64 % 360
        )
    }

    fn traffic_conflict(
        &mut self,
        now: SimTime,
        missions: &MissionStore,
        events: &mut Vec<VehicleEvent>,
    ) {
        let Some((t, d)) = self.closest_conflict(now) else {
            self.clear_failsafe(FailsafeCause::Traffic);
            return;
        };
        let cfg = self.cfg.traffic;
        // On the ground a target passing by is only reported (no disarm, no mode change).
        let (action, words) = if self.heli.on_ground() {
            (cfg.action().map(|_| FailsafeAction::Warn), "")
        } else {
            (cfg.action(), cfg.action_words())
        };
        if let Some(action) = action {
            let text = Self::traffic_alert(&t, d, words);
            self.raise_failsafe(FailsafeCause::Traffic, action, &text, missions, now, events);
        }
    }

    /// The target whose swept zone comes near the route being flown and that the plan did not
    /// avoid as predicted now, if any.
    fn traffic_to_replan(&self, now: SimTime) -> Option<Target> {
        let cfg = &self.cfg.traffic;
        let travels = self.script.planned();
        // A plan made around a zone keeps its cell centres this much farther out (the cell's
        // circumradius and the margin sideways, half a level and the margin vertically); a
        // route nearer than that was not planned around the prediction.
        let pc = &self.cfg.planner;
        let cell_m = travels.first().map_or(pc.cell_m, |t| t.plan.cell_m);
        let level_m = travels.first().map_or(pc.level_m, |t| t.plan.level_m);
        let slack_h_m = (cell_m / 3f64.sqrt() + pc.margin_m - 1.0).max(0.0);
        let slack_v_m = (0.5 * level_m + pc.margin_m - 0.5).max(0.0);
        let here = self.pos_ned_m();
        let route = travels
            .iter()
            .flat_map(|t| {
                t.plan.points.iter().map(|p| Vector3::new(p.ned_m[0], p.ned_m[1], p.ned_m[2]))
            })
            .chain(std::iter::once(here));
        let route: Vec<Vector3<f64>> = route.collect();
        let tol_m = (0.25 * cfg.hor_m).max(2.0);
        self.traffic
            .targets
            .iter()
            .find(|t| {
                let (a, b) = (t.pos_at(now), t.pos_at(now + cfg.horizon()));
                let (lo, hi) = ((-a.z).min(-b.z), (-a.z).max(-b.z));
                let near = route.iter().any(|p| {
                    let vertical = !t.report.alt_known
                        || (-p.z > lo - cfg.ver_m - slack_v_m && -p.z < hi + cfg.ver_m + slack_v_m);
                    vertical
                        && distance_to_segment((a.x, a.y), (b.x, b.y), (p.x, p.y))
                            < cfg.hor_m + slack_h_m
                });
                let covered = self.traffic.planned.iter().any(|q| {
                    let half = SimDuration::from_secs_f64(0.5 * q.horizon_s);
                    q.icao == t.report.icao
                        && now <= q.from + half
                        && (q.target.pos_at(now) - a).norm() < tol_m
                        && (q.target.pos_at(now + half) - t.pos_at(now + half)).norm() < tol_m
                });
                near && !covered
            })
            .cloned()
    }

    fn traffic_replan(
        &mut self,
        now: SimTime,
        missions: &MissionStore,
        events: &mut Vec<VehicleEvent>,
    ) {
        let flying_route = self.armed
            && !self.heli.on_ground()
            && matches!(self.mode, FlightMode::Mission | FlightMode::Return)
            && !self.script.is_empty()
            && self.pending_plan().is_none();
        let recent =
            self.traffic.last_replan.is_some_and(|t| now.saturating_since(t) < REPLAN_EVERY);
        // The route check costs targets × plan points: at most every CHECK_EVERY.
        let checked =
            self.traffic.last_check.is_some_and(|t| now.saturating_since(t) < CHECK_EVERY);
        if !flying_route || recent || checked {
            return;
        }
        self.traffic.last_check = Some(now);
        let Some(t) = self.traffic_to_replan(now) else { return };
        self.traffic.last_replan = Some(now);
        let here = self.pos_ned_m();
        let p = t.pos_at(now);
        let d = (here.x - p.x).hypot(here.y - p.y);
        let result = match self.mode {
            FlightMode::Return => self.start_return(missions, now, events),
            _ => self.start_mission(missions, now, events),
        };
        match result {
            Ok(()) => {
                let text = Self::traffic_alert(&t, d, ", replanning around it");
                events.push(VehicleEvent::Said(Severity::Warning, text.clone()));
                self.log_incident(&text, now);
            }
            Err(reason) => self.traffic_replan_failed(&t, d, &reason, now, missions, events),
        }
    }

    /// A replan around `t` (at `d_m`) failed with `reason`; nothing changed.
    fn traffic_replan_failed(
        &mut self,
        t: &Target,
        d_m: f64,
        reason: &str,
        now: SimTime,
        missions: &MissionStore,
        events: &mut Vec<VehicleEvent>,
    ) {
        let reason = reason.replace(TRAFFIC_ZONE_LABEL, "the traffic zone");
        let icao = t.report.icao;
        if self.route_still_avoids(t, now) {
            // Retried after the back-off; the route planned before keeps clear meanwhile.
            self.traffic.last_replan = Some(now + REPLAN_BACKOFF);
            let text = format!(
                "Traffic: keeping the route planned around ICAO {icao} (no new one: {reason})"
            );
            events.push(VehicleEvent::Said(Severity::Warning, text.clone()));
            self.log_incident(&text, now);
            return;
        }
        events.push(VehicleEvent::Said(
            Severity::Critical,
            format!("Traffic: no route around ICAO {icao}: {reason}"),
        ));
        let cfg = self.cfg.traffic;
        if let Some(action) = cfg.action() {
            let text = Self::traffic_alert(t, d_m, cfg.action_words());
            self.raise_failsafe(FailsafeCause::Traffic, action, &text, missions, now, events);
        }
    }

    /// Whether the route flown was planned around `t` as predicted now, for a horizon that has
    /// not run out.
    fn route_still_avoids(&self, t: &Target, now: SimTime) -> bool {
        let tol_m = (0.25 * self.cfg.traffic.hor_m).max(2.0);
        self.traffic.planned.iter().any(|q| {
            q.icao == t.report.icao
                && now < q.from + SimDuration::from_secs_f64(q.horizon_s)
                && (q.target.pos_at(now) - t.pos_at(now)).norm() < tol_m
        })
    }
}
