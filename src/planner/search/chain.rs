//! The search nodes of one branch seen as a maneuver chain, so the paper's Algorithm 2 can
//! walk and clamp the stored intervals of a new node's ancestors (faithful mode only).
//!
//! `(id, false)` is the state after its macro move's final Straight; `(id, true)` is the Turn
//! or Pitch node inside the macro. The latter's interval is recomputed from the parent: a Turn
//! or Pitch keeps the envelope unchanged, so the recomputed value equals what Algorithm 2 would
//! have stored there.

use super::nodes::NodeStore;
use super::state::{State, parent_state};
use crate::planner::hex::step_len_cells;
use crate::planner::lattice::Lattice;
use crate::planner::moves::{MOVES, MoveTable, START_MOVE, Sq};
use crate::planner::speed::{Interval, SpeedChain, Step, StepKind, alg1};

/// A view of the node store as chains.
pub struct SearchChain<'a> {
    /// The nodes.
    pub nodes: &'a mut NodeStore,
    /// The lattice.
    pub lat: &'a Lattice,
    /// The leg's moves and limits.
    pub table: &'a MoveTable,
}

impl SearchChain<'_> {
    fn parent(&self, id: u32) -> Option<u32> {
        let mv = self.nodes.mv(id);
        if mv == START_MOVE {
            return None;
        }
        let s = State::from_id(id, self.lat);
        parent_state(self.lat, self.table.mode, s, mv).map(|p| p.id(self.lat))
    }

    fn mid_step(&self, id: u32, mv: u8) -> Step {
        let lim = self.table.limits;
        let (k, dl) = MOVES[mv as usize];
        if k != 0 {
            let l = lim.turn[(k.unsigned_abs() - 1) as usize].unwrap_or(Interval::new(0.0, 0.0));
            Step { kind: StepKind::Turn, s_m: 0.0, lim: l }
        } else {
            let par = State::from_id(id, self.lat).heading & 1;
            Step { kind: StepKind::Pitch, s_m: 0.0, lim: lim.pitch_for(dl, par) }
        }
    }
}

impl SpeedChain for SearchChain<'_> {
    type Id = (u32, bool);

    fn interval(&self, (id, mid): (u32, bool)) -> Interval {
        if mid {
            let p = self.parent(id).map_or(Interval::new(0.0, 0.0), |p| self.interval((p, false)));
            alg1(p, &self.mid_step(id, self.nodes.mv(id)), self.table.limits.dy).unwrap_or(p)
        } else {
            self.nodes.sq(id).to_iv()
        }
    }

    fn set_interval(&mut self, (id, mid): (u32, bool), iv: Interval) {
        if !mid {
            self.nodes.set_sq(id, Sq::from_iv(iv));
        }
    }

    fn step(&self, (id, mid): (u32, bool)) -> Step {
        let mv = self.nodes.mv(id);
        if mid {
            return self.mid_step(id, mv);
        }
        if mv == START_MOVE {
            return Step {
                kind: StepKind::Start,
                s_m: 0.0,
                lim: Interval::new(0.0, f64::INFINITY),
            };
        }
        let h = State::from_id(id, self.lat).heading;
        let s_m = step_len_cells(h) * self.lat.cell_m;
        let lim = self.table.limits;
        let dl = MOVES[mv as usize].1;
        let lim = if dl == 0 { lim.straight } else { lim.straight_after_pitch(dl, h & 1) };
        Step { kind: StepKind::Straight, s_m, lim }
    }

    fn pred(&self, (id, mid): (u32, bool)) -> Option<(u32, bool)> {
        let mv = self.nodes.mv(id);
        if !mid && mv != 0 && mv != START_MOVE {
            return Some((id, true));
        }
        self.parent(id).map(|p| (p, false))
    }
}
