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
//! Each tick (after the commander) the traffic stage (src/vehicle/traffic_avoid.rs)
//! * acts when a target is closer than the distance (inside its cylinder): NAV_TRAFF_AVOID's
//!   action through [`crate::vehicle::Vehicle::raise_failsafe`] with PX4's words;
//! * replans the mission or return being flown when a target's swept zone comes near the route
//!   and the plan did not already avoid that prediction (a new target, a prediction that moved
//!   by more than a quarter of the distance, or one whose horizon is half used), at most once
//!   per [`REPLAN_EVERY`]; a replan that fails takes NAV_TRAFF_AVOID's action.

use super::failsafe::FailsafeAction;
use crate::geo::LocalFrame;
use crate::mission::fence::{Shape, Zone};
use crate::time::{SimDuration, SimTime};
use nalgebra::Vector3;

/// Most targets tracked at once (PX4's ADSB_LIST_MAX default); a new one replaces the target
/// heard from least recently.
pub const MAX_TARGETS: usize = 25;
/// A target not heard from for this long is dropped.
pub const TARGET_TIMEOUT: SimDuration = SimDuration::from_secs(10);
/// How often the route is checked against the targets' predictions.
pub const CHECK_EVERY: SimDuration = SimDuration::from_millis(100);
/// Least simulated time between two traffic replans.
pub const REPLAN_EVERY: SimDuration = SimDuration::from_secs(2);
/// Segments of each half circle of a swept zone's polygon.
const CAP_SEGMENTS: usize = 8;
/// The fence item number the traffic zones carry (they are not fence items).
pub const TRAFFIC_ZONE_SEQ: u16 = u16::MAX;
/// How the planner names a traffic zone (replaced by "the traffic zone" in messages).
pub(super) const TRAFFIC_ZONE_LABEL: &str = "exclusion polygon (fence item 65535)";
/// After a failed replan while the route still avoids the target: the next try comes this
/// much later than [`REPLAN_EVERY`] allows.
pub(super) const REPLAN_BACKOFF: SimDuration = SimDuration::from_secs(3);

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
    pub(super) fn action_words(&self) -> &'static str {
        match self.avoid {
            2 => ", returning home",
            3 => ", landing",
            4 => ", holding position",
            _ => "",
        }
    }

    pub(super) fn horizon(&self) -> SimDuration {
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
pub(super) struct Planned {
    pub(super) icao: u32,
    pub(super) target: Target,
    pub(super) from: SimTime,
    /// The horizon its zone was swept over, s.
    pub(super) horizon_s: f64,
}

/// The tracked targets and what the current plan avoided.
#[derive(Debug, Clone, Default)]
pub struct Traffic {
    pub(super) targets: Vec<Target>,
    pub(super) planned: Vec<Planned>,
    pub(super) last_replan: Option<SimTime>,
    /// When the route was last checked against the predictions.
    pub(super) last_check: Option<SimTime>,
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
pub(super) fn distance_to_segment(a: (f64, f64), b: (f64, f64), p: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a.0 + t * dx - p.0).hypot(a.1 + t * dy - p.1)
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
