//! Plane and space geometry for deviations and zone clearance (NED metres).

use crate::guidance::RefPath;
use nalgebra::Vector3;

/// Distance from `p` to the segment a–b (3D), m.
#[inline]
pub fn point_segment_distance_m(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let d = b - a;
    let len2 = d.norm_squared();
    let u = if len2 > 0.0 { ((p - a).dot(&d) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (a + d * u - p).norm()
}

/// Distance from `p` to the path's polyline, searching the segments that end at `target - 2`
/// ..= `target + 1` (the ones the vehicle can be near), m.
pub fn distance_to_path_near(path: &RefPath, target: usize, p: &Vector3<f64>) -> f64 {
    let pts = path.points();
    if pts.len() == 1 {
        return (pts[0].pos_ned_m - p).norm();
    }
    let lo = target.saturating_sub(2).max(1);
    let hi = (target + 1).min(pts.len() - 1);
    (lo..=hi)
        .map(|i| point_segment_distance_m(p, &pts[i - 1].pos_ned_m, &pts[i].pos_ned_m))
        .fold(f64::INFINITY, f64::min)
}

/// Whether (north, east) lies inside the closed polygon `poly` (even–odd rule).
pub fn inside_polygon(poly: &[(f64, f64)], n: f64, e: f64) -> bool {
    let mut inside = false;
    let k = poly.len();
    for i in 0..k {
        let (n1, e1) = poly[i];
        let (n2, e2) = poly[(i + 1) % k];
        if (e1 > e) != (e2 > e) && n < n1 + (e - e1) * (n2 - n1) / (e2 - e1) {
            inside = !inside;
        }
    }
    inside
}

/// Horizontal distance from (north, east) to the boundary of `poly`, m.
pub fn distance_to_polygon_edge_m(poly: &[(f64, f64)], n: f64, e: f64) -> f64 {
    let k = poly.len();
    let p = Vector3::new(n, e, 0.0);
    (0..k)
        .map(|i| {
            let a = Vector3::new(poly[i].0, poly[i].1, 0.0);
            let (n2, e2) = poly[(i + 1) % k];
            point_segment_distance_m(&p, &a, &Vector3::new(n2, e2, 0.0))
        })
        .fold(f64::INFINITY, f64::min)
}

/// Signed horizontal clearance of (north, east) from the zone `poly`: positive outside (the
/// distance to the boundary), negative inside, m.
pub fn zone_clearance_m(poly: &[(f64, f64)], n: f64, e: f64) -> f64 {
    let d = distance_to_polygon_edge_m(poly, n, e);
    if inside_polygon(poly, n, e) { -d } else { d }
}

/// The smallest signed clearance of any of `points_ne` from any of `zones`, m
/// (infinite when there are no zones).
pub fn min_zone_clearance_m(points_ne: &[(f64, f64)], zones: &[Vec<(f64, f64)>]) -> f64 {
    let mut best = f64::INFINITY;
    for z in zones.iter().filter(|z| z.len() >= 3) {
        for &(n, e) in points_ne {
            best = best.min(zone_clearance_m(z, n, e));
        }
    }
    best
}

/// A circle of `radius_m` around (north, east) as a closed polygon of `segments` vertices that
/// contains the circle (vertices on radius / cos(π/segments)).
pub fn circle_polygon(n: f64, e: f64, radius_m: f64, segments: usize) -> Vec<(f64, f64)> {
    let k = segments.max(3);
    let r = radius_m / (std::f64::consts::PI / k as f64).cos();
    (0..k)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / k as f64;
            (n + r * a.cos(), e + r * a.sin())
        })
        .collect()
}
