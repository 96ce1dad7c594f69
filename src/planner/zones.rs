//! Fence zones projected into the local north/east plane (metres), with signed distances, and
//! the conservative test that decides whether a cell is blocked by a zone.
//!
//! A cell is treated as the disc of its circumradius `d/√3` around the centre, which contains
//! the hexagon. An exclusion zone blocks the cell when that disc, grown by the safety margin,
//! touches the zone; an inclusion zone allows the cell only when the grown disc lies inside it.

use crate::geo::LocalFrame;
use crate::mission::fence::{Fence, Shape, Zone};

/// A zone's shape in local metres.
#[derive(Debug, Clone, PartialEq)]
pub enum ShapeNe {
    /// Polygon vertices `(north_m, east_m)`.
    Polygon(Vec<(f64, f64)>),
    /// Circle centre `(north_m, east_m)` and radius, m.
    Circle {
        /// Centre `(north_m, east_m)`.
        centre: (f64, f64),
        /// Radius, m.
        radius_m: f64,
    },
}

/// A fence zone in local metres.
#[derive(Debug, Clone, PartialEq)]
pub struct ZoneNe {
    /// Shape in metres.
    pub shape: ShapeNe,
    /// Inclusion (allowed area) or exclusion (no-flight zone).
    pub inclusion: bool,
    /// Altitude band relative to home, m; `None` = all altitudes.
    pub alt_band_rel_m: Option<(f64, f64)>,
    /// A readable name, e.g. `exclusion circle (fence item 4)`.
    pub label: String,
}

impl ZoneNe {
    /// Projects a fence zone into `frame`.
    pub fn from_zone(z: &Zone, frame: &LocalFrame) -> ZoneNe {
        let (shape, kind) = match &z.shape {
            Shape::Polygon(v) => (
                ShapeNe::Polygon(v.iter().map(|&(la, lo)| frame.to_ne_m(la, lo)).collect()),
                "polygon",
            ),
            Shape::Circle { lat_deg, lon_deg, radius_m } => (
                ShapeNe::Circle { centre: frame.to_ne_m(*lat_deg, *lon_deg), radius_m: *radius_m },
                "circle",
            ),
        };
        let side = if z.inclusion { "inclusion" } else { "exclusion" };
        ZoneNe {
            shape,
            inclusion: z.inclusion,
            alt_band_rel_m: z.alt_band_rel_m,
            label: format!("{side} {kind} (fence item {})", z.first_seq),
        }
    }

    /// All zones of a fence, in fence order.
    pub fn from_fence(f: &Fence, frame: &LocalFrame) -> Vec<ZoneNe> {
        f.zones.iter().map(|z| ZoneNe::from_zone(z, frame)).collect()
    }

    /// Signed distance from `p = (north, east)` to the zone boundary, m: negative inside.
    pub fn signed_distance_m(&self, p: (f64, f64)) -> f64 {
        match &self.shape {
            ShapeNe::Circle { centre, radius_m } => {
                ((p.0 - centre.0).powi(2) + (p.1 - centre.1).powi(2)).sqrt() - radius_m
            }
            ShapeNe::Polygon(v) => polygon_signed_distance(v, p),
        }
    }

    /// Bounding box `(n_min, e_min, n_max, e_max)`, m.
    pub fn bbox_m(&self) -> (f64, f64, f64, f64) {
        match &self.shape {
            ShapeNe::Circle { centre, radius_m } => {
                (centre.0 - radius_m, centre.1 - radius_m, centre.0 + radius_m, centre.1 + radius_m)
            }
            ShapeNe::Polygon(v) => v.iter().fold(
                (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY),
                |b, &(n, e)| (b.0.min(n), b.1.min(e), b.2.max(n), b.3.max(e)),
            ),
        }
    }

    /// Whether the zone applies to flight level altitude `alt_m` (relative to home): the band,
    /// grown by half a level height plus `margin_m`, overlaps the level's altitude.
    pub fn applies_at(&self, alt_m: f64, level_m: f64, margin_m: f64) -> bool {
        match self.alt_band_rel_m {
            None => true,
            Some((lo, hi)) => {
                let grow = 0.5 * level_m + margin_m;
                alt_m + grow >= lo && alt_m - grow <= hi
            }
        }
    }

    /// Whether this exclusion zone blocks a cell centred at `p` whose circumradius is
    /// `radius_m`, with `margin_m` clearance.
    pub fn blocks_cell(&self, p: (f64, f64), radius_m: f64, margin_m: f64) -> bool {
        self.signed_distance_m(p) <= radius_m + margin_m
    }

    /// Whether this inclusion zone fully contains the grown cell disc at `p`.
    pub fn contains_cell(&self, p: (f64, f64), radius_m: f64, margin_m: f64) -> bool {
        self.signed_distance_m(p) <= -(radius_m + margin_m)
    }
}

fn segment_distance(a: (f64, f64), b: (f64, f64), p: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (cx, cy) = (a.0 + t * dx - p.0, a.1 + t * dy - p.1);
    (cx * cx + cy * cy).sqrt()
}

/// Signed distance to a simple polygon (even-odd inside test), negative inside.
pub fn polygon_signed_distance(v: &[(f64, f64)], p: (f64, f64)) -> f64 {
    if v.is_empty() {
        return f64::INFINITY;
    }
    let mut inside = false;
    let mut dist = f64::INFINITY;
    let mut j = v.len() - 1;
    for i in 0..v.len() {
        let (a, b) = (v[j], v[i]);
        dist = dist.min(segment_distance(a, b, p));
        if (b.1 > p.1) != (a.1 > p.1) {
            let n_at = b.0 + (p.1 - b.1) * (a.0 - b.0) / (a.1 - b.1);
            if p.0 < n_at {
                inside = !inside;
            }
        }
        j = i;
    }
    if inside { -dist } else { dist }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygon_distance_sign_and_value() {
        let sq = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)];
        assert!((polygon_signed_distance(&sq, (5.0, 5.0)) + 5.0).abs() < 1e-12);
        assert!((polygon_signed_distance(&sq, (15.0, 5.0)) - 5.0).abs() < 1e-12);
        assert!((polygon_signed_distance(&sq, (13.0, 14.0)) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn bands_grow_by_half_a_level() {
        let z = ZoneNe {
            shape: ShapeNe::Circle { centre: (0.0, 0.0), radius_m: 10.0 },
            inclusion: false,
            alt_band_rel_m: Some((0.0, 60.0)),
            label: String::new(),
        };
        assert!(z.applies_at(60.0, 15.0, 5.0));
        assert!(z.applies_at(72.0, 15.0, 5.0));
        assert!(!z.applies_at(75.0, 15.0, 5.0));
    }
}
