//! A* heuristics in integer cost units (see `moves::COST_UNIT`).
//!
//! * `Dodecagonal` (default): with `m1 ≤ m2 ≤ m3` the sorted |Δq|, |Δr|, |Δs|, the horizontal
//!   part `H = D·m1 + E·(m2 − m1)` is the exact obstacle-free cost with edge cost E and
//!   diagonal cost D (the gauge of the dodecagon of the 12 moves). VTOL adds `P·|Δlevel|`
//!   (Pitches are separate moves); CTOL uses `⌊√(H² + (P·|Δlevel|)²)⌋`, admissible because a
//!   climb costs at least the Euclidean norm of its (horizontal, vertical) cost vector.
//!   Both are norms of the displacement, hence consistent.
//! * `Vancouver` (the paper): `E·m3 + P·|Δlevel|`, hex steps; too high by up to 2/√3 on the
//!   30° rays once diagonals exist.
//! * `Zero`: Dijkstra.

use super::config::{Heuristic, VehicleMode};
use super::hex::Hex;

/// A heuristic bound to one goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalHeuristic {
    kind: Heuristic,
    ctol: bool,
    goal: Hex,
    goal_level: i32,
    edge: u32,
    diag: u32,
    pitch: u32,
}

impl GoalHeuristic {
    /// For `goal` at window level `goal_level`, with edge/diagonal/pitch costs.
    pub fn new(
        kind: Heuristic,
        mode: VehicleMode,
        goal: Hex,
        goal_level: i32,
        costs: (u32, u32, u32),
    ) -> Self {
        GoalHeuristic {
            kind,
            ctol: mode == VehicleMode::Ctol,
            goal,
            goal_level,
            edge: costs.0,
            diag: costs.1,
            pitch: costs.2,
        }
    }

    /// The estimate for cell `h` at window level `level`.
    #[inline]
    pub fn eval(&self, h: Hex, level: i32) -> u32 {
        let dq = (h.q - self.goal.q).unsigned_abs();
        let dr = (h.r - self.goal.r).unsigned_abs();
        let ds = (h.q + h.r - self.goal.q - self.goal.r).unsigned_abs();
        let dl = (level - self.goal_level).unsigned_abs();
        let (lo, hi) = if dq < dr { (dq, dr) } else { (dr, dq) };
        let (m1, m2, m3) = if ds < lo {
            (ds, lo, hi)
        } else if ds < hi {
            (lo, ds, hi)
        } else {
            (lo, hi, ds)
        };
        match self.kind {
            Heuristic::Zero => 0,
            Heuristic::Vancouver => self.edge * m3 + self.pitch * dl,
            Heuristic::Dodecagonal => {
                let horiz = self.diag * m1 + self.edge * (m2 - m1);
                if self.ctol {
                    let v = f64::from(self.pitch * dl);
                    (f64::from(horiz).hypot(v)).floor() as u32
                } else {
                    horiz + self.pitch * dl
                }
            }
        }
    }
}
