//! ADS-B traffic avoidance: tracked targets (a bounded table with expiry, each extrapolated by
//! its reported velocity), the moving no-flight zones they become, and when the route is
//! replanned around them.
//!
//! A target is a cylinder of radius NAV_TRAFF_A_HOR and half height NAV_TRAFF_A_VER around its
//! position. For one plan the cylinder is made static by sweeping it along the target's
//! extrapolated track from now over NAV_TRAFF_COLL_T seconds: a capsule, drawn as the polygon
//! that contains it, with the altitude band the target covers over that time. Every plan the
//! vehicle makes (mission, return, goto) goes around these zones as around the fence.
//!
//! Each tick (after the commander) the traffic stage
//! * acts when a target is closer than the distance (inside its cylinder): NAV_TRAFF_AVOID's
//!   action through [`Vehicle::raise_failsafe`] with PX4's words;
//! * replans the mission or return being flown when a target's swept zone comes near the route
//!   and the plan did not already avoid that prediction (a new target, a prediction that moved
//!   by more than a quarter of the distance, or one whose horizon is half used), at most once
//!   per [`REPLAN_EVERY`]; a replan that fails takes NAV_TRAFF_AVOID's action.

use super::failsafe::{FailsafeAction, FailsafeCause};
use super::{FlightMode, Severity, Vehicle, VehicleEvent};
use crate::geo::LocalFrame;
use crate::mission::fence::{Fence, Shape, Zone};
use crate::mission::store::MissionStore;
use crate::time::{SimDuration, SimTime};
use nalgebra::Vector3;

/// Most targets tracked at once (PX4's ADSB_LIST_MAX default); a new one replaces the target
/// heard from least recently.
pub const MAX_TARGETS: usize = 25;
/// A target not heard from for this long is dropped.
pub const TARGET_TIMEOUT: SimDuration = SimDuration::from_secs(10);
/// Least simulated time between two traffic replans.
pub const REPLAN_EVERY: SimDuration = SimDuration::from_secs(2);
/// Segments of each half circle of a swept zone's polygon.
const CAP_SEGMENTS: usize = 8;
/// The fence item number the traffic zones carry (they are not fence items).
pub const TRAFFIC_ZONE_SEQ: u16 = u16::MAX;
/// How the planner names a traffic zone (replaced by "the traffic zone" in messages).
const TRAFFIC_ZONE_LABEL: &str = "exclusion polygon (fence item 65535)";
/// After a failed replan while the route still avoids the target: the next try comes this
/// much later than [`REPLAN_EVERY`] allows.
const REPLAN_BACKOFF: SimDuration = SimDuration::from_secs(3);

/// The traffic parameters (params/traffic.toml), SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrafficConfig {
    /// NAV_TRAFF_AVOID: 0 disabled, 1 warning, 2 Return, 3 Land, 4 Hold.
    pub avoid: i32,
    /// NAV_TRAFF_A_HOR, m.
    pub hor_m: f64,
    /// NAV_TRAFF_A_VER, m.
    pub ver_m: f64,
    /// NAV_TRAFF_COLL_T, s.
    pub horizon_s: f64,
}

impl TrafficConfig {
    /// Reads the traffic parameters through `get` (PX4's defaults where a name is missing).
    pub fn from_lookup(get: &dyn Fn(&str) -> Option<f64>) -> Self {
        let or = |n: &str, d: f64| get(n).filter(|v| v.is_finite()).unwrap_or(d);
        Self {
            avoid: or("NAV_TRAFF_AVOID", 1.0) as i32,
            hor_m: or("NAV_TRAFF_A_HOR", 500.0).max(1.0),
            ver_m: or("NAV_TRAFF_A_VER", 500.0).max(1.0),
            horizon_s: or("NAV_TRAFF_COLL_T", 60.0).max(1.0),
        }
    }

    /// Whether targets are tracked and avoided at all.
    pub fn enabled(&self) -> bool {
        (1..=4).contains(&self.avoid)
    }

    /// NAV_TRAFF_AVOID as an action: 1 warning, 2 Return, 3 Land, 4 Hold; else none.
    pub fn action(&self) -> Option<FailsafeAction> {
        match self.avoid {
            1 => Some(FailsafeAction::Warn),
            2 => Some(FailsafeAction::Return),
            3 => Some(FailsafeAction::Land),
            4 => Some(FailsafeAction::Hold),
            _ => None,
        }
    }

    /// The end PX4 gives the traffic alert for this action.
    fn action_words(&self) -> &'static str {
        match self.avoid {
            2 => ", returning home",
            3 => ", landing",
            4 => ", holding position",
            _ => "",
        }
    }

    fn horizon(&self) -> SimDuration {
        SimDuration::from_secs_f64(self.horizon_s)
    }
}

/// One ADS-B report in the local frame.
#[derive(Debug, Clone, PartialEq)]
pub struct TrafficReport {
    /// ICAO address.
    pub icao: u32,
    /// Callsign (may be empty).
    pub callsign: String,
    /// Position, NED m from home; `z` is ignored when the altitude is unknown.
    pub pos_ned_m: Vector3<f64>,
    /// Whether the altitude was reported (else the target counts at every altitude).
    pub alt_known: bool,
    /// Velocity over ground, NED m/s (zeros when not reported).
    pub vel_ned_mps: Vector3<f64>,
}

/// A tracked target: its last report and when it came.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// The last report.
    pub report: TrafficReport,
    /// When it came, simulated time.
    pub at: SimTime,
}

impl Target {
    /// The position extrapolated to `t` by the reported velocity, NED m.
    pub fn pos_at(&self, t: SimTime) -> Vector3<f64> {
        let dt = t.as_secs_f64() - self.at.as_secs_f64();
        self.report.pos_ned_m + self.report.vel_ned_mps * dt
    }

    /// Course over ground, degrees 0..360 clockwise from north.
    pub fn heading_deg(&self) -> f64 {
        let v = self.report.vel_ned_mps;
        v.y.atan2(v.x).to_degrees().rem_euclid(360.0)
    }
}

/// Whether `vehicle_ned_m` is outside the cylinder around `target_ned_m`.
pub fn separated(
    cfg: &TrafficConfig,
    vehicle_ned_m: Vector3<f64>,
    target_ned_m: Vector3<f64>,
    alt_known: bool,
) -> bool {
    let d = vehicle_ned_m - target_ned_m;
    d.x.hypot(d.y) >= cfg.hor_m || (alt_known && d.z.abs() >= cfg.ver_m)
}

/// The prediction a plan was made around.
#[derive(Debug, Clone, PartialEq)]
struct Planned {
    icao: u32,
    target: Target,
    from: SimTime,
    /// The horizon its zone was swept over, s.
    horizon_s: f64,
}

/// The tracked targets and what the current plan avoided.
#[derive(Debug, Clone, Default)]
pub struct Traffic {
    targets: Vec<Target>,
    planned: Vec<Planned>,
    last_replan: Option<SimTime>,
}

impl Traffic {
    /// Takes a report at `now`: updates its target or tracks a new one (a full table drops the
    /// target heard from least recently).
    pub fn report(&mut self, r: TrafficReport, now: SimTime) {
        if let Some(t) = self.targets.iter_mut().find(|t| t.report.icao == r.icao) {
            *t = Target { report: r, at: now };
            return;
        }
        if self.targets.len() >= MAX_TARGETS
            && let Some(i) = (0..self.targets.len()).min_by_key(|&i| self.targets[i].at)
        {
            self.targets.remove(i);
        }
        self.targets.push(Target { report: r, at: now });
    }

    /// Drops the targets not heard from for [`TARGET_TIMEOUT`].
    pub fn expire(&mut self, now: SimTime) {
        self.targets.retain(|t| now.saturating_since(t.at) < TARGET_TIMEOUT);
    }

    /// The tracked targets, in the order first heard.
    pub fn targets(&self) -> &[Target] {
        &self.targets
    }
}

/// The polygon (north, east) containing the capsule of `radius_m` around the segment
/// `start`→`end`: two half circles, their vertices pushed out so every edge stays outside.
pub fn capsule_polygon(start: (f64, f64), end: (f64, f64), radius_m: f64) -> Vec<(f64, f64)> {
    let (dn, de) = (end.0 - start.0, end.1 - start.1);
    let axis = if dn.hypot(de) > 1e-6 { de.atan2(dn) } else { 0.0 };
    let step = std::f64::consts::PI / CAP_SEGMENTS as f64;
    let r = radius_m / (0.5 * step).cos();
    let mut v = Vec::with_capacity(2 * CAP_SEGMENTS + 2);
    for (centre, a0) in
        [(end, axis - 0.5 * std::f64::consts::PI), (start, axis + 0.5 * std::f64::consts::PI)]
    {
        for k in 0..=CAP_SEGMENTS {
            let a = a0 + k as f64 * step;
            v.push((centre.0 + r * a.cos(), centre.1 + r * a.sin()));
        }
    }
    v
}

/// The no-flight zone of `target` for a plan made at `now`: its cylinder swept over
/// `horizon_s`, as a fence zone (polygon in degrees, altitude band above home).
pub fn swept_zone(
    cfg: &TrafficConfig,
    target: &Target,
    now: SimTime,
    horizon_s: f64,
    frame: &LocalFrame,
) -> Zone {
    let a = target.pos_at(now);
    let b = target.pos_at(now + SimDuration::from_secs_f64(horizon_s));
    let ne = capsule_polygon((a.x, a.y), (b.x, b.y), cfg.hor_m);
    let vertices = ne
        .into_iter()
        .map(|(n, e)| {
            let g = frame.to_geo(Vector3::new(n, e, 0.0));
            (g.lat_deg, g.lon_deg)
        })
        .collect();
    let band = target.report.alt_known.then(|| {
        let (lo, hi) = ((-a.z).min(-b.z), (-a.z).max(-b.z));
        (lo - cfg.ver_m, hi + cfg.ver_m)
    });
    Zone {
        shape: Shape::Polygon(vertices),
        inclusion: false,
        alt_band_rel_m: band,
        first_seq: TRAFFIC_ZONE_SEQ,
    }
}

/// Distance from `p` to the segment `a`→`b` (north/east), m.
fn distance_to_segment(a: (f64, f64), b: (f64, f64), p: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a.0 + t * dx - p.0).hypot(a.1 + t * dy - p.1)
}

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
        if let Some(action) = cfg.action() {
            let text = Self::traffic_alert(&t, d, cfg.action_words());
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
        if !flying_route || recent {
            return;
        }
        let Some(t) = self.traffic_to_replan(now) else { return };
        self.traffic.last_replan = Some(now);
        let here = self.pos_ned_m();
        let p = t.pos_at(now);
        let d = (here.x - p.x).hypot(here.y - p.y);
        let result = match self.mode {
            FlightMode::Return => self.start_return(missions, now, events),
            _ => self.start_mission(missions, now, events),
        };
        let Err(reason) = result else {
            let text = Self::traffic_alert(&t, d, ", replanning around it");
            events.push(VehicleEvent::Said(Severity::Warning, text.clone()));
            self.log_incident(&text, now);
            return;
        };
        // Nothing changed: the route flown is the one planned before.
        let reason = reason.replace(TRAFFIC_ZONE_LABEL, "the traffic zone");
        let icao = t.report.icao;
        if self.route_still_avoids(&t, now) {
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
            let text = Self::traffic_alert(&t, d, cfg.action_words());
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

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> TrafficConfig {
        TrafficConfig { avoid: 1, hor_m: 30.0, ver_m: 20.0, horizon_s: 30.0 }
    }

    #[test]
    fn the_capsule_polygon_contains_the_swept_cylinder() {
        let poly = capsule_polygon((0.0, 0.0), (0.0, 100.0), 30.0);
        for k in 0..=100 {
            let e = f64::from(k);
            for a in 0..36 {
                let a = f64::from(a) * 10f64.to_radians();
                let p = (29.9 * a.cos(), e + 29.9 * a.sin());
                assert!(crate::planner::zones::polygon_signed_distance(&poly, p) < 0.0, "{p:?}");
            }
        }
        // ... and not much more: 10 m beyond the radius is outside.
        assert!(crate::planner::zones::polygon_signed_distance(&poly, (40.0, 50.0)) > 0.0);
        assert!(crate::planner::zones::polygon_signed_distance(&poly, (0.0, 140.0)) > 0.0);
    }

    #[test]
    fn the_table_is_bounded_and_expires() {
        let mut t = Traffic::default();
        let r = |icao| TrafficReport {
            icao,
            callsign: String::new(),
            pos_ned_m: Vector3::zeros(),
            alt_known: true,
            vel_ned_mps: Vector3::zeros(),
        };
        for i in 0..(MAX_TARGETS as u32 + 5) {
            t.report(r(i), SimTime::ZERO + SimDuration::from_secs(u64::from(i)));
        }
        assert_eq!(t.targets().len(), MAX_TARGETS);
        assert!(t.targets().iter().all(|x| x.report.icao >= 5), "the least recent went first");
        t.expire(SimTime::ZERO + SimDuration::from_secs(MAX_TARGETS as u64 + 5 + 9));
        assert!(t.targets().len() < MAX_TARGETS);
        t.expire(SimTime::ZERO + SimDuration::from_secs(1000));
        assert!(t.targets().is_empty());
    }

    #[test]
    fn separation_is_outside_the_cylinder() {
        let c = cfg();
        let z = Vector3::zeros();
        assert!(!separated(&c, Vector3::new(20.0, 0.0, -10.0), z, true));
        assert!(separated(&c, Vector3::new(31.0, 0.0, 0.0), z, true));
        assert!(separated(&c, Vector3::new(0.0, 0.0, -21.0), z, true));
        assert!(!separated(&c, Vector3::new(0.0, 0.0, -21.0), z, false), "unknown altitude");
    }

    #[test]
    fn avoid_numbers_follow_px4() {
        let c = |v: f64| TrafficConfig::from_lookup(&|n| (n == "NAV_TRAFF_AVOID").then_some(v));
        assert_eq!(c(0.0).action(), None);
        assert!(!c(0.0).enabled());
        assert_eq!(c(1.0).action(), Some(FailsafeAction::Warn));
        assert_eq!(c(2.0).action(), Some(FailsafeAction::Return));
        assert_eq!(c(3.0).action(), Some(FailsafeAction::Land));
        assert_eq!(c(4.0).action(), Some(FailsafeAction::Hold));
        assert_eq!(c(1.0).hor_m, 500.0);
    }
}
