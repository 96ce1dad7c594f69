//! Plane geometry on north/east metres for the fence checks at upload: polygon area, distinct
//! vertices, crossing edges and point containment. The mission module keeps its own copy of
//! these few formulas so it does not depend on the planner.

/// A point, north and east metres.
pub type Ne = (f64, f64);

/// Mean Earth radius for great-circle distances, m.
const EARTH_RADIUS_M: f64 = 6_371_000.0;

/// Great-circle distance between two WGS84 positions (degrees), m.
pub fn distance_m(lat1_deg: f64, lon1_deg: f64, lat2_deg: f64, lon2_deg: f64) -> f64 {
    let (p1, p2) = (lat1_deg.to_radians(), lat2_deg.to_radians());
    let dp = p2 - p1;
    let dl = (lon2_deg - lon1_deg).to_radians();
    let a = (dp / 2.0).sin().powi(2) + p1.cos() * p2.cos() * (dl / 2.0).sin().powi(2);
    2.0 * EARTH_RADIUS_M * a.sqrt().min(1.0).asin()
}

/// Signed area (shoelace), m²: positive counter-clockwise in the north/east plane's axes.
pub fn signed_area_m2(v: &[Ne]) -> f64 {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum::<f64>()
        / 2.0
}

/// Vertices that differ from every other by more than 1 mm.
pub fn distinct_vertices(v: &[Ne]) -> usize {
    let mut keys: Vec<(i64, i64)> =
        v.iter().map(|p| ((p.0 * 1000.0).round() as i64, (p.1 * 1000.0).round() as i64)).collect();
    keys.sort_unstable();
    keys.dedup();
    keys.len()
}

/// Whether every vertex lies within `tol_m` of one straight line (a polygon without area).
pub fn all_on_one_line(v: &[Ne], tol_m: f64) -> bool {
    let Some(&a) = v.first() else { return true };
    let d2 = |p: Ne| (p.0 - a.0).powi(2) + (p.1 - a.1).powi(2);
    let Some(&b) = v.iter().max_by(|p, q| d2(**p).total_cmp(&d2(**q))) else { return true };
    let len = d2(b).sqrt();
    len <= tol_m || v.iter().all(|p| (orient(a, b, *p) / len).abs() <= tol_m)
}

fn orient(a: Ne, b: Ne, c: Ne) -> f64 {
    (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
}

fn on_segment(a: Ne, b: Ne, p: Ne) -> bool {
    p.0 >= a.0.min(b.0) && p.0 <= a.0.max(b.0) && p.1 >= a.1.min(b.1) && p.1 <= a.1.max(b.1)
}

/// Whether segments `ab` and `cd` share a point (crossing, touching or overlapping).
pub fn segments_meet(a: Ne, b: Ne, c: Ne, d: Ne) -> bool {
    let (d1, d2, d3, d4) = (orient(c, d, a), orient(c, d, b), orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on_segment(c, d, a))
        || (d2 == 0.0 && on_segment(c, d, b))
        || (d3 == 0.0 && on_segment(a, b, c))
        || (d4 == 0.0 && on_segment(a, b, d))
}

/// The first pair of edges `(i, j)` (edge `i` runs from vertex `i` to `i + 1`) that meet
/// although they are not neighbours, or neighbours that fold back over each other. O(n²).
pub fn first_crossing(v: &[Ne]) -> Option<(usize, usize)> {
    let n = v.len();
    if n < 3 {
        return None;
    }
    let edge = |i: usize| (v[i], v[(i + 1) % n]);
    for i in 0..n {
        let (a, b) = edge(i);
        // Neighbour i+1 shares b; it folds back if its far end lies on edge i (a spike).
        let (_, c) = edge((i + 1) % n);
        if orient(a, b, c) == 0.0 && on_segment(a, b, c) {
            return Some((i, (i + 1) % n));
        }
        for j in (i + 2)..n {
            if i == 0 && j == n - 1 {
                continue; // the closing edge shares vertex 0
            }
            let (c, d) = edge(j);
            if segments_meet(a, b, c, d) {
                return Some((i, j));
            }
        }
    }
    None
}

/// Whether `p` lies inside the polygon `v` (even-odd rule; boundary points may go either way).
pub fn contains(v: &[Ne], p: Ne) -> bool {
    let n = v.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (v[i], v[j]);
        if (a.1 > p.1) != (b.1 > p.1) && p.0 < (b.0 - a.0) * (p.1 - a.1) / (b.1 - a.1) + a.0 {
            inside = !inside;
        }
        j = i;
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE: [Ne; 4] = [(0.0, 0.0), (0.0, 10.0), (10.0, 10.0), (10.0, 0.0)];

    #[test]
    fn square_is_simple_with_area_and_contains_its_centre() {
        assert_eq!(signed_area_m2(&SQUARE).abs(), 100.0);
        assert_eq!(first_crossing(&SQUARE), None);
        assert!(contains(&SQUARE, (5.0, 5.0)));
        assert!(!contains(&SQUARE, (15.0, 5.0)));
    }

    #[test]
    fn bow_tie_and_spike_are_found() {
        let bow = [(0.0, 0.0), (10.0, 10.0), (10.0, 0.0), (0.0, 10.0)];
        assert_eq!(first_crossing(&bow), Some((0, 2)));
        let spike = [(0.0, 0.0), (10.0, 0.0), (5.0, 0.0), (5.0, 5.0)];
        assert!(first_crossing(&spike).is_some());
        assert_eq!(distinct_vertices(&[(0.0, 0.0), (0.0, 0.0), (1.0, 1.0)]), 2);
        assert!(all_on_one_line(&[(0.0, 0.0), (5.0, 5.0), (2.0, 2.0)], 0.01));
        assert!(!all_on_one_line(&bow, 0.01));
    }

    #[test]
    fn great_circle_distance_matches_a_degree_of_latitude() {
        let d = distance_m(47.0, 8.0, 48.0, 8.0);
        assert!((d - 111_195.0).abs() < 5.0, "{d}");
    }
}
