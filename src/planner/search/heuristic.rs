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

use crate::planner::config::{Heuristic, VehicleMode};
use crate::planner::hex::Hex;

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
    ///
    /// Branch-free: the cube differences sum to zero, so the largest absolute one is the sum of
    /// the other two, i.e. `m3 = (|Δq| + |Δr| + |Δs|) / 2` and `m2 = m3 − m1`; then
    /// `D·m1 + E·(m2 − m1) = E·m3 − (2E − D)·m1` with only `m1 = min` to find.
    #[inline]
    pub fn eval(&self, h: Hex, level: i32) -> u32 {
        let dq = (h.q - self.goal.q).unsigned_abs();
        let dr = (h.r - self.goal.r).unsigned_abs();
        let ds = (h.q + h.r - self.goal.q - self.goal.r).unsigned_abs();
        let dl = (level - self.goal_level).unsigned_abs();
        let m3 = (dq + dr + ds) >> 1;
        let m1 = dq.min(dr).min(ds);
        match self.kind {
            Heuristic::Zero => 0,
            Heuristic::Vancouver => self.edge * m3 + self.pitch * dl,
            Heuristic::Dodecagonal => {
                let horiz = self.edge * m3 - (2 * self.edge - self.diag) * m1;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition with the sorted differences `m1 ≤ m2 ≤ m3`.
    fn by_sorting(h: Hex, goal: Hex, dl: u32, kind: Heuristic) -> u32 {
        let mut m =
            [(h.q - goal.q).abs(), (h.r - goal.r).abs(), (h.q + h.r - goal.q - goal.r).abs()];
        m.sort_unstable();
        let [m1, m2, m3] = m.map(|x| x as u32);
        match kind {
            Heuristic::Zero => 0,
            Heuristic::Vancouver => 10_000 * m3 + 7_500 * dl,
            Heuristic::Dodecagonal => 17_321 * m1 + 10_000 * (m2 - m1) + 7_500 * dl,
        }
    }

    #[test]
    fn branch_free_form_equals_the_sorted_definition() {
        let goal = Hex::new(3, -5);
        for kind in [Heuristic::Zero, Heuristic::Vancouver, Heuristic::Dodecagonal] {
            let heur =
                GoalHeuristic::new(kind, VehicleMode::Vtol, goal, 2, (10_000, 17_321, 7_500));
            for q in -20..20 {
                for r in -20..20 {
                    for lev in 0..5 {
                        let h = Hex::new(q, r);
                        let want = by_sorting(h, goal, (lev - 2i32).unsigned_abs(), kind);
                        assert_eq!(heur.eval(h, lev), want, "{kind:?} at {h:?} level {lev}");
                    }
                }
            }
        }
    }
}
