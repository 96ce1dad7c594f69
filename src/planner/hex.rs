//! Hexagonal cell geometry: axial/cube coordinates, the 12 headings, distances and the mapping
//! between cells and the local north/east plane (metres) around home.
//!
//! Conventions: cell `(q, r) = (0, 0)` is centred on home. With centre spacing `d` (m), the axial
//! basis vectors are `q → (north d, east 0)` and `r → (north d/2, east d·√3/2)`. Heading index
//! `k ∈ 0..12` means a course of `k · 30°` clockwise from north. Even headings point to the six
//! edge neighbours (distance `d`), odd headings to the six "diagonal" neighbours (distance `√3·d`,
//! cube coordinates changed by ±2/∓1/∓1), following Red Blob Games' hexagon notes.

/// Number of headings (30° apart).
pub const HEADINGS: usize = 12;

/// √3.
pub const SQRT3: f64 = 1.732_050_807_568_877_2;

/// Axial step `(dq, dr)` of a Straight along each heading index (0° = north, clockwise).
pub const STEP: [(i32, i32); HEADINGS] = [
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 2),
    (-1, 1),
    (-2, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -2),
    (1, -1),
    (2, -1),
];

/// A hexagonal cell in axial coordinates (cube `s = −q − r`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Hex {
    /// Axial q (grows to the north).
    pub q: i32,
    /// Axial r (grows to the north-east at 60°).
    pub r: i32,
}

impl Hex {
    /// The cell `(q, r)`.
    pub const fn new(q: i32, r: i32) -> Self {
        Hex { q, r }
    }

    /// The third cube coordinate.
    pub const fn s(self) -> i32 {
        -self.q - self.r
    }

    /// The neighbour one Straight away along heading index `heading` (taken modulo 12).
    pub fn step(self, heading: usize) -> Hex {
        let (dq, dr) = STEP[heading % HEADINGS];
        Hex::new(self.q + dq, self.r + dr)
    }

    /// The six edge neighbours (distance d), in heading order 0°, 60°, …, 300°.
    pub fn edge_neighbours(self) -> [Hex; 6] {
        std::array::from_fn(|i| self.step(2 * i))
    }

    /// The six diagonal neighbours (distance √3·d), in heading order 30°, 90°, …, 330°.
    pub fn diagonal_neighbours(self) -> [Hex; 6] {
        std::array::from_fn(|i| self.step(2 * i + 1))
    }

    /// Absolute cube coordinate differences to `other`, sorted ascending (m1 ≤ m2 ≤ m3 = m1+m2).
    pub fn sorted_cube_deltas(self, other: Hex) -> [i32; 3] {
        let mut m =
            [(self.q - other.q).abs(), (self.r - other.r).abs(), (self.s() - other.s()).abs()];
        m.sort_unstable();
        m
    }

    /// Hex-step ("Vancouver") distance: edge steps needed without diagonals.
    pub fn hex_distance(self, other: Hex) -> i32 {
        self.sorted_cube_deltas(other)[2]
    }

    /// Dodecagonal distance in cell spacings: the shortest obstacle-free path using edge (1) and
    /// diagonal (√3) steps, `√3·m1 + (m2 − m1)`.
    pub fn dodecagonal_distance(self, other: Hex) -> f64 {
        let [m1, m2, _] = self.sorted_cube_deltas(other);
        SQRT3 * f64::from(m1) + f64::from(m2 - m1)
    }

    /// Euclidean distance between centres in cell spacings.
    pub fn euclidean_distance(self, other: Hex) -> f64 {
        let dq = f64::from(self.q - other.q);
        let dr = f64::from(self.r - other.r);
        (dq * dq + dr * dr + dq * dr).sqrt()
    }

    /// Centre of the cell in local metres `(north, east)` for centre spacing `cell_m`.
    pub fn to_ne_m(self, cell_m: f64) -> (f64, f64) {
        let q = f64::from(self.q);
        let r = f64::from(self.r);
        (cell_m * (q + 0.5 * r), cell_m * r * SQRT3 * 0.5)
    }

    /// The cell containing the local point `(north_m, east_m)` (cube rounding).
    pub fn from_ne_m(north_m: f64, east_m: f64, cell_m: f64) -> Hex {
        let rf = east_m / (cell_m * SQRT3 * 0.5);
        let qf = north_m / cell_m - 0.5 * rf;
        cube_round(qf, rf)
    }
}

/// Rounds fractional axial coordinates to the nearest cell.
fn cube_round(qf: f64, rf: f64) -> Hex {
    let sf = -qf - rf;
    let (mut q, mut r, s) = (qf.round(), rf.round(), sf.round());
    let (dq, dr, ds) = ((q - qf).abs(), (r - rf).abs(), (s - sf).abs());
    if dq > dr && dq > ds {
        q = -r - s;
    } else if dr > ds {
        r = -q - s;
    }
    Hex::new(q as i32, r as i32)
}

/// Whether heading index `h` points to a diagonal neighbour.
pub const fn is_diagonal(h: usize) -> bool {
    h % 2 == 1
}

/// Length of one Straight along heading `h`, in cell spacings (1 or √3).
pub fn step_len_cells(h: usize) -> f64 {
    if is_diagonal(h) { SQRT3 } else { 1.0 }
}

/// Heading index `h` as degrees clockwise from north.
pub fn heading_deg(h: usize) -> f64 {
    (h % HEADINGS) as f64 * 30.0
}

/// The heading index nearest to `deg` (degrees clockwise from north; any real value).
pub fn heading_from_deg(deg: f64) -> usize {
    let k = (deg / 30.0).round().rem_euclid(HEADINGS as f64);
    (k as usize) % HEADINGS
}

/// Heading index `h` turned by `k` steps of 30° (positive = clockwise).
pub fn turned(h: usize, k: i32) -> usize {
    (h as i32 + k).rem_euclid(HEADINGS as i32) as usize
}

/// Circumradius of a cell (centre to vertex) for centre spacing `cell_m`: `d / √3`.
pub fn circumradius_m(cell_m: f64) -> f64 {
    cell_m / SQRT3
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_have_the_right_length_and_direction() {
        for h in 0..HEADINGS {
            let (n, e) = Hex::new(0, 0).step(h).to_ne_m(1.0);
            let len = (n * n + e * e).sqrt();
            assert!((len - step_len_cells(h)).abs() < 1e-12, "heading {h}: {len}");
            let course = e.atan2(n).to_degrees().rem_euclid(360.0);
            assert!((course - heading_deg(h)).abs() < 1e-9, "heading {h}: {course}");
        }
    }

    #[test]
    fn diagonals_are_hex_distance_two_and_edges_one() {
        let o = Hex::new(3, -2);
        for n in o.edge_neighbours() {
            assert_eq!(o.hex_distance(n), 1);
        }
        for n in o.diagonal_neighbours() {
            assert_eq!(o.hex_distance(n), 2);
            assert!((o.dodecagonal_distance(n) - SQRT3).abs() < 1e-12);
        }
    }

    #[test]
    fn centre_round_trips_and_nearby_points_stay_in_cell() {
        for q in -7..7 {
            for r in -7..7 {
                let h = Hex::new(q, r);
                let (n, e) = h.to_ne_m(20.0);
                assert_eq!(Hex::from_ne_m(n, e, 20.0), h);
                // Inside the inscribed circle (radius d/2) the cell does not change.
                for k in 0..12 {
                    let a = f64::from(k) * 0.5;
                    assert_eq!(Hex::from_ne_m(n + 9.9 * a.cos(), e + 9.9 * a.sin(), 20.0), h);
                }
            }
        }
    }

    #[test]
    fn headings_round_and_turn() {
        assert_eq!(heading_from_deg(359.0), 0);
        assert_eq!(heading_from_deg(-30.0), 11);
        assert_eq!(heading_from_deg(100.0), 3);
        assert_eq!(turned(11, 2), 1);
        assert_eq!(turned(0, -3), 9);
    }
}
