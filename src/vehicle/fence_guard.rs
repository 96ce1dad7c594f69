//! Fence avoidance for targets set from outside the vehicle (ArduPilot's fence avoidance): a
//! [`TrackTarget`] is limited so that the vehicle never enters a no-flight zone of the stored
//! fence nor leaves its inclusion zones, stopping at the planner's margin (`HEX_MARGIN_M`).
//!
//! * a velocity's component towards a boundary is reduced so that the helicopter can brake
//!   (`HCTL_BRAKE_A`, after a reaction allowance [`REACTION_S`]) before the margin; inside the
//!   margin it turns into a slow push back out. The component along the boundary and the
//!   vertical part are followed as asked;
//! * a position beyond a boundary (or whose straight way crosses one) is clipped to where that
//!   straight way first reaches the margin;
//! * [`FenceGuard::refusal`] tells whether a position setpoint lies inside a zone or its margin
//!   (the offboard code refuses it).
//!
//! Pure: zones in local metres (`planner::zones`), positions NED m from home. Horizontal only:
//! a zone applies at the altitudes of its band grown by the margin (every altitude without one).

use crate::geo::LocalFrame;
use crate::guidance::TrackTarget;
use crate::mission::fence::Fence;
use crate::planner::zones::ZoneNe;
use nalgebra::{Vector2, Vector3};

/// Time allowed for the velocity loop to follow a reduced velocity before braking counts, s.
pub const REACTION_S: f64 = 0.8;
/// Gain of the push back out of the margin, 1/s.
const PUSH_OUT_P_PER_S: f64 = 0.5;
/// Fastest push back out of the margin, m/s.
const PUSH_OUT_MAX_MPS: f64 = 1.0;
/// Step of the finite differences giving a boundary's normal, m.
const NORMAL_STEP_M: f64 = 0.05;
/// Smallest march step along a position target's way, m.
const MARCH_MIN_M: f64 = 0.25;
/// A velocity component changed by more than this counts as limited, m/s.
const LIMITED_EPS_MPS: f64 = 1e-6;

/// A target after the guard, and the zone that limited it (None: unchanged).
#[derive(Debug, Clone, PartialEq)]
pub struct Guarded {
    /// The target to fly.
    pub target: TrackTarget,
    /// The readable label of the zone that limited it.
    pub zone: Option<String>,
}

/// The stored fence in local metres with the margin and braking ability it is guarded with.
#[derive(Debug, Clone, PartialEq)]
pub struct FenceGuard {
    zones: Vec<ZoneNe>,
    margin_m: f64,
    brake_mps2: f64,
}

impl FenceGuard {
    /// The guard for `fence` in `frame`, stopping `margin_m` from every boundary with a
    /// braking deceleration of `brake_mps2` (floored at 0.1 m/s²).
    pub fn new(fence: &Fence, frame: &LocalFrame, margin_m: f64, brake_mps2: f64) -> Self {
        Self::from_zones(ZoneNe::from_fence(fence, frame), margin_m, brake_mps2)
    }

    /// The guard for zones already in local metres.
    pub fn from_zones(zones: Vec<ZoneNe>, margin_m: f64, brake_mps2: f64) -> Self {
        Self { zones, margin_m: margin_m.max(0.0), brake_mps2: brake_mps2.max(0.1) }
    }

    /// Whether there is no zone to guard.
    pub fn is_empty(&self) -> bool {
        self.zones.is_empty()
    }

    /// The margin kept from every boundary, m.
    pub fn margin_m(&self) -> f64 {
        self.margin_m
    }

    /// The boundaries that apply at altitude `alt_m` above home: every no-flight zone whose
    /// band (grown by the margin) holds it, and the union of the inclusion zones.
    fn barriers(&self, alt_m: f64) -> Vec<Barrier<'_>> {
        let mut out: Vec<Barrier<'_>> = Vec::new();
        let mut inclusions = Vec::new();
        for z in self.zones.iter().filter(|z| self.applies(z, alt_m)) {
            if z.inclusion {
                inclusions.push(z);
            } else {
                out.push(Barrier::Exclusion(z));
            }
        }
        if !inclusions.is_empty() {
            out.push(Barrier::Inclusions(inclusions));
        }
        out
    }

    /// Whether `z` applies at altitude `alt_m` above home (its band grown by the margin).
    fn applies(&self, z: &ZoneNe, alt_m: f64) -> bool {
        let m = self.margin_m;
        z.alt_band_rel_m.is_none_or(|(lo, hi)| alt_m >= lo - m && alt_m <= hi + m)
    }

    /// How far `p` is beyond the margin of the boundaries applying at `alt_m` (negative:
    /// inside a margin or a zone), m, and the label of the closest; None without zones.
    pub fn free_m(&self, p: (f64, f64), alt_m: f64) -> Option<(f64, String)> {
        self.barriers(alt_m)
            .iter()
            .map(|b| (b.clearance_m(p) - self.margin_m, b.label(p)))
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// Whether the straight way `a → b` at `alt_m` keeps clear of every boundary `a` is clear
    /// of (a way out of one zone must not cross another).
    pub fn way_clear(&self, a: (f64, f64), b: (f64, f64), alt_m: f64) -> bool {
        self.barriers(alt_m)
            .iter()
            .filter(|z| z.clearance_m(a) > 0.0)
            .all(|z| first_contact(z, a, b, 0.0).is_none())
    }

    /// Why a position setpoint at `pos_ned_m` is refused (inside a zone or its margin), or
    /// None.
    pub fn refusal(&self, pos_ned_m: Vector3<f64>) -> Option<String> {
        let p = (pos_ned_m.x, pos_ned_m.y);
        let (free, label) = self.free_m(p, -pos_ned_m.z)?;
        if free >= 0.0 {
            return None;
        }
        Some(if free + self.margin_m < 0.0 {
            format!("position inside {label}")
        } else {
            format!("position within HEX_MARGIN_M {:.0} m of {label}", self.margin_m)
        })
    }

    /// `target` limited for a vehicle at `pos_ned_m`.
    pub fn limit(&self, target: &TrackTarget, pos_ned_m: Vector3<f64>) -> Guarded {
        let mut out = Guarded { target: *target, zone: None };
        if self.zones.is_empty() {
            return out;
        }
        if let Some(goal) = target.pos_ned_m
            && let Some((clipped, label)) = self.clip_position(pos_ned_m, goal)
        {
            out.target.pos_ned_m = Some(clipped);
            out.zone = Some(label);
        }
        if let Some(vel) = target.vel_ned_mps {
            let (v, acc, label) = self.limit_velocity(pos_ned_m, vel, target.acc_ned_mps2);
            out.target.vel_ned_mps = Some(v);
            out.target.acc_ned_mps2 = acc;
            out.zone = out.zone.or(label);
        }
        out
    }

    /// The fastest speed towards a boundary `free_m` beyond the margin that still stops
    /// before it (negative inside the margin: the push back out), m/s.
    pub fn allowed_towards_mps(&self, free_m: f64) -> f64 {
        if free_m <= 0.0 {
            return (free_m * PUSH_OUT_P_PER_S).max(-PUSH_OUT_MAX_MPS);
        }
        // v·t + v²/(2a) = d  →  v = a·(√(t² + 2d/a) − t)
        let a = self.brake_mps2;
        let t = REACTION_S;
        a * ((t * t + 2.0 * free_m / a).sqrt() - t)
    }

    fn limit_velocity(
        &self,
        pos: Vector3<f64>,
        vel: Vector3<f64>,
        acc: Option<Vector3<f64>>,
    ) -> (Vector3<f64>, Option<Vector3<f64>>, Option<String>) {
        let p = (pos.x, pos.y);
        let mut v = vel.xy();
        let mut a = acc;
        let mut label = None;
        for z in self.barriers(-pos.z) {
            let free = z.clearance_m(p) - self.margin_m;
            let n = z.normal(p);
            let towards = -v.dot(&n);
            let allowed = self.allowed_towards_mps(free);
            if towards > allowed + LIMITED_EPS_MPS {
                v += n * (towards - allowed);
                if let Some(acc) = a.as_mut() {
                    let acc_towards = -acc.xy().dot(&n);
                    if acc_towards > 0.0 {
                        acc.x += n.x * acc_towards;
                        acc.y += n.y * acc_towards;
                    }
                }
                label.get_or_insert_with(|| z.label(p));
            }
        }
        (Vector3::new(v.x, v.y, vel.z), a, label)
    }

    /// Where the straight way from `pos` to `goal` first reaches a margin (None: it never
    /// does). From inside a margin, a goal whose way goes deeper is moved to the nearest margin point.
    fn clip_position(
        &self,
        pos: Vector3<f64>,
        goal: Vector3<f64>,
    ) -> Option<(Vector3<f64>, String)> {
        let start = (pos.x, pos.y);
        let mut best: Option<(f64, Vector3<f64>, String)> = None;
        let alt = if self.barriers(-goal.z).len() > self.barriers(-pos.z).len() {
            -goal.z
        } else {
            -pos.z
        };
        for z in self.barriers(alt) {
            let free0 = z.clearance_m(start) - self.margin_m;
            let clipped = if free0 <= 0.0 {
                let n = z.normal(start);
                if (goal.x - pos.x) * n.x + (goal.y - pos.y) * n.y >= 0.0 {
                    // On its way out of the margin (once out, the way ahead is checked).
                    continue;
                }
                (0.0, Vector3::new(pos.x - n.x * free0, pos.y - n.y * free0, goal.z))
            } else {
                let Some(s) = first_contact(&z, start, (goal.x, goal.y), self.margin_m) else {
                    continue;
                };
                let at = pos + (goal - pos) * s;
                (s, Vector3::new(at.x, at.y, goal.z))
            };
            if best.as_ref().is_none_or(|b| clipped.0 < b.0) {
                best = Some((clipped.0, clipped.1, z.label(start)));
            }
        }
        best.map(|(_, p, l)| (p, l))
    }
}

/// The fraction of the way `a → b` at which `margin_m` from `z` is first reached (sphere
/// tracing: a signed distance moves at most as fast as the point), or None.
fn first_contact(z: &Barrier<'_>, a: (f64, f64), b: (f64, f64), margin_m: f64) -> Option<f64> {
    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    if len < 1e-9 {
        return None;
    }
    let at = |s: f64| (a.0 + (b.0 - a.0) * s, a.1 + (b.1 - a.1) * s);
    let free = |s: f64| z.clearance_m(at(s)) - margin_m;
    let (mut prev, mut s) = (0.0, 0.0);
    loop {
        let f = free(s);
        if f <= 0.0 {
            break;
        }
        if s >= 1.0 {
            return None;
        }
        prev = s;
        s = (s + f.max(MARCH_MIN_M) / len).min(1.0);
    }
    if s == 0.0 {
        return Some(0.0);
    }
    // Refine between the last free point and the contact.
    let (mut lo, mut hi) = (prev, s);
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if free(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    Some(lo)
}

/// A boundary the vehicle must keep clear of: one no-flight zone, or the union of the
/// inclusion zones (the allowed area).
#[derive(Debug, Clone)]
enum Barrier<'a> {
    Exclusion(&'a ZoneNe),
    Inclusions(Vec<&'a ZoneNe>),
}

impl Barrier<'_> {
    /// Distance from `p` to the forbidden side, m (negative: on it). For the allowed area: the
    /// deepest any inclusion zone holds `p`.
    fn clearance_m(&self, p: (f64, f64)) -> f64 {
        match self {
            Barrier::Exclusion(z) => z.signed_distance_m(p),
            Barrier::Inclusions(zs) => {
                zs.iter().map(|z| -z.signed_distance_m(p)).fold(f64::NEG_INFINITY, f64::max)
            }
        }
    }

    /// The readable name of the boundary nearest `p`.
    fn label(&self, p: (f64, f64)) -> String {
        match self {
            Barrier::Exclusion(z) => z.label.clone(),
            Barrier::Inclusions(zs) => zs
                .iter()
                .min_by(|a, b| a.signed_distance_m(p).total_cmp(&b.signed_distance_m(p)))
                .map_or_else(String::new, |z| z.label.clone()),
        }
    }

    /// The unit horizontal direction away from the forbidden side at `p`.
    fn normal(&self, p: (f64, f64)) -> Vector2<f64> {
        let h = NORMAL_STEP_M;
        let c = |q: (f64, f64)| self.clearance_m(q);
        let g = Vector2::new(
            c((p.0 + h, p.1)) - c((p.0 - h, p.1)),
            c((p.0, p.1 + h)) - c((p.0, p.1 - h)),
        );
        let n = g.norm();
        if n > 1e-9 { g / n } else { Vector2::new(1.0, 0.0) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::zones::ShapeNe;

    fn circle(n: f64, e: f64, r: f64, inclusion: bool) -> ZoneNe {
        ZoneNe {
            shape: ShapeNe::Circle { centre: (n, e), radius_m: r },
            inclusion,
            alt_band_rel_m: None,
            label: "zone".into(),
        }
    }

    #[test]
    fn velocity_towards_a_zone_slows_and_the_rest_is_kept() {
        let g = FenceGuard::from_zones(vec![circle(100.0, 0.0, 20.0, false)], 5.0, 1.5);
        let pos = Vector3::new(70.0, 0.0, -20.0);
        let t = TrackTarget::velocity(Vector3::new(10.0, 3.0, -1.0), None);
        let out = g.limit(&t, pos);
        let v = out.target.vel_ned_mps.expect("velocity");
        assert!(v.x < g.allowed_towards_mps(5.0) + 1e-6 && v.x > 0.0, "{v:?}");
        assert!((v.y - 3.0).abs() < 1e-6 && (v.z + 1.0).abs() < 1e-9, "{v:?}");
        assert_eq!(out.zone.as_deref(), Some("zone"));
        let away = g.limit(&TrackTarget::velocity(Vector3::new(-10.0, 0.0, 0.0), None), pos);
        assert_eq!(away.zone, None);
    }

    #[test]
    fn inclusion_keeps_the_vehicle_in_and_positions_are_clipped() {
        let g = FenceGuard::from_zones(vec![circle(0.0, 0.0, 100.0, true)], 5.0, 1.5);
        let pos = Vector3::new(0.0, 0.0, -20.0);
        let out = g.limit(&TrackTarget::hold(Vector3::new(0.0, 300.0, -20.0), 0.0), pos);
        let p = out.target.pos_ned_m.expect("position");
        assert!((p.y - 95.0).abs() < 0.05 && p.x.abs() < 1e-6, "{p:?}");
        assert!(g.refusal(Vector3::new(0.0, 97.0, -20.0)).is_some());
        assert!(g.refusal(Vector3::new(0.0, 90.0, -20.0)).is_none());
        assert!(g.allowed_towards_mps(-2.0) < 0.0);
    }
}
