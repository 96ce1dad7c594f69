//! One A* expansion: the legal successors of a state, relaxed against the stored g values and
//! queued. Generic over the open list, so the bucket queue and the binary heap each get their
//! own code without a mode check per push.

use super::chain::SearchChain;
use super::heuristic::GoalHeuristic;
use super::nodes::{NodeStore, SLOTS};
use super::query::LegQuery;
use super::queue::OpenList;
use super::state::{State, block_id, offset};
use crate::planner::config::{SpeedAlgorithm, VehicleMode};
use crate::planner::hex::{HEADINGS, Hex};
use crate::planner::lattice::Lattice;
use crate::planner::moves::{MOVES, MoveTable, Sq};
use crate::planner::speed::alg2;

/// A legal successor about to be relaxed.
#[derive(Debug, Clone, Copy)]
struct Succ {
    id: u32,
    g: u32,
    mv: u8,
}

/// The search memory one expansion writes: nodes and open list.
pub(super) struct Run<'s, Q> {
    /// The nodes.
    pub(super) nodes: &'s mut NodeStore,
    /// The open list.
    pub(super) queue: &'s mut Q,
}

impl<Q: OpenList> Run<'_, Q> {
    /// Relaxes the legal successors of `s` (cost so far `g`, interval `iv`) in reverse move
    /// order: Pitch down, Pitch up, Turns by +3..−3, Straight. In LIFO mode the Straight is then
    /// pushed last and popped first, so equal-cost paths keep going straight instead of
    /// zig-zagging between edge and diagonal moves. A successor's speed interval is computed
    /// only once its g would improve (or tie) the stored one.
    #[inline]
    pub(super) fn expand(&mut self, c: &mut Ctx, (s, hex): (State, Hex), g: u32, iv: Sq) {
        let (lat, t) = (c.lat, &c.q.table);
        let mask = u32::from(lat.mask(s.cell, s.lev));
        // Every same-level successor is anchored at this cell, i.e. lies in this block.
        let block = block_id(c.nlev, s.lev, s.cell);
        let (h, par) = (s.heading, s.heading & 1);
        let col_par = (hex.r & 1) as usize;
        let up = pitch_succ(c, s, (g, mask), col_par, 7);
        let down = pitch_succ(c, s, (g, mask), col_par, 8);
        // Every load before any use, so the (up to three) cache misses overlap.
        let w_up = up.map_or(0, |p| self.nodes.hot_word(p.id));
        let w_down = down.map_or(0, |p| self.nodes.hot_word(p.id));
        let line = self.nodes.block_words(block);
        let from = (hex, s.lev);
        if let Some(p) = down {
            self.try_move(c, p, w_down, from, || t.pitch_straight(iv, 8, par));
        }
        if let Some(p) = up {
            self.try_move(c, p, w_up, from, || t.pitch_straight(iv, 7, par));
        }
        // Bit j of `rel`: the Straight along heading h + j − 3 is legal. The turns by
        // +3..=+1, −1..=−3 steps of 30° (bits 6..=4, 2..=0) are taken from the top down.
        let rel = ((mask | mask << HEADINGS) >> ((h + HEADINGS - 3) % HEADINGS)) & 0x7F;
        let mut turns = rel & c.turns.allowed;
        while turns != 0 {
            let j = 31 - turns.leading_zeros() as usize;
            turns &= !(1 << j);
            let h2 = usize::from(TURN_HEADING[h][j]);
            let m = Succ { id: block + h2 as u32, g: g + c.straight_cost[h2], mv: TURN_MOVE[j] };
            let lim = c.turns.lim[j];
            let sq = || iv.meet(lim).and_then(|it| t.straight(it, h2 & 1));
            self.try_move(c, m, line[h2], from, sq);
        }
        if mask >> h & 1 != 0 {
            let m = Succ { id: block + h as u32, g: g + t.cost_s[par], mv: 0 };
            self.try_move(c, m, line[h], from, || t.straight(iv, par));
        }
    }

    /// Relaxes one successor whose stored hot word was `old` (see [`NodeStore::hot_word`]);
    /// `sq` computes its interval (`None`: refused by a speed limit).
    #[inline(always)]
    fn try_move(
        &mut self,
        c: &mut Ctx,
        m: Succ,
        old: u32,
        from: (Hex, usize),
        sq: impl FnOnce() -> Option<Sq>,
    ) {
        if self.nodes.worse(old, m.g) {
            return;
        }
        let old = self.nodes.unpack(old);
        if let Some((g_old, closed)) = old {
            if m.g > g_old {
                return;
            }
            // Consistent heuristics never improve a closed state; the flag matters only at
            // equal g, or with an inconsistent heuristic.
            if (m.g == g_old || c.inconsistent) && closed {
                return;
            }
        }
        let Some(mut sq) = sq() else {
            c.speed_rejects += 1;
            return;
        };
        if c.is_goal(m.id) {
            match c.target.map_or(Some(sq), |t| sq.meet(t)) {
                Some(x) => sq = x,
                None => return,
            }
        }
        if old.is_some_and(|(g_old, _)| g_old == m.g) {
            let b = if self.nodes.tracks_intervals() {
                self.nodes.sq(m.id)
            } else {
                // The entry carries the label (minimum 0).
                let label = self.queue.label(self.nodes.entry(m.id));
                Sq { lo2: 0.0, hi2: f32::from_bits(label) }
            };
            let pm = self.nodes.mv(m.id);
            let better = sq.hi2 > b.hi2
                || (sq.hi2 == b.hi2 && (sq.lo2 < b.lo2 || (sq.lo2 == b.lo2 && m.mv < pm)));
            if better {
                // The queued entry carries the old label: update it where the queue can.
                if let Some(entry) = self.nodes.relabel(m.id, m.g, m.mv, sq) {
                    self.queue.set_label(entry, sq.hi2.to_bits());
                }
                self.faithful(c, m.id);
            }
            return;
        }
        // The successor's cell and level follow from its heading and move (a CTOL climb
        // covers two cells); only queued successors need them.
        let dl = MOVES[m.mv as usize].1;
        let steps = if dl != 0 && c.q.table.mode == VehicleMode::Ctol { 2 } else { 1 };
        let hex = offset(from.0, (m.id & 15) as usize, steps);
        let f = m.g + c.heur.eval(hex, from.1 as i32 + dl);
        let entry = self.queue.push(f, m.g, m.id, sq.hi2.to_bits());
        self.nodes.set(m.id, m.g, m.mv, sq, entry);
        self.faithful(c, m.id);
    }

    fn faithful(&mut self, c: &Ctx, id: u32) {
        if c.q.speed_alg == SpeedAlgorithm::Faithful {
            let mut chain = SearchChain { nodes: &mut *self.nodes, lat: c.lat, table: &c.q.table };
            alg2(&mut chain, (id, false), c.q.table.limits.dy);
        }
    }
}

/// The legal Pitch+Straight successor of `s` by move `mv` (7 up, 8 down): VTOL climbs in
/// place, CTOL climbs over one cell.
#[inline(always)]
fn pitch_succ(c: &Ctx, s: State, (g, mask): (u32, u32), col_par: usize, mv: u8) -> Option<Succ> {
    let (lat, t) = (c.lat, &c.q.table);
    let (h, par) = (s.heading, s.heading & 1);
    let lev2 = s.lev as i32 + MOVES[mv as usize].1;
    if lev2 < 0 || lev2 >= c.nlev as i32 {
        return None;
    }
    let lev2 = lev2 as usize;
    let mask2 = u32::from(lat.mask(s.cell, lev2));
    if t.mode == VehicleMode::Vtol {
        let id = block_id(c.nlev, lev2, s.cell) + h as u32;
        (mask2 >> h & 1 != 0).then_some(Succ { id, g: g + t.cost_p[0] + t.cost_s[par], mv })
    } else if mask >> h & 1 != 0 && mask2 >> h & 1 != 0 {
        let c1 = lat.step_par(s.cell, col_par, h);
        let ok = u32::from(lat.mask(c1, lev2)) >> h & 1 != 0;
        let id = block_id(c.nlev, lev2, c1) + h as u32;
        ok.then_some(Succ { id, g: g + t.cost_p[par] + t.cost_s[par], mv })
    } else {
        None
    }
}

/// What an expansion needs about the leg, and its counters.
pub(super) struct Ctx<'a> {
    pub(super) lat: &'a Lattice,
    pub(super) q: &'a LegQuery,
    pub(super) heur: GoalHeuristic,
    pub(super) nlev: usize,
    /// The id of the goal state with heading `h` at index `h` (`u32::MAX` where that heading
    /// cannot be a goal): a state is a goal iff its id is there.
    pub(super) goal_ids: [u32; SLOTS as usize],
    pub(super) turns: Turns,
    /// The cost of the Straight along heading h at index h.
    pub(super) straight_cost: [u32; HEADINGS],
    pub(super) target: Option<Sq>,
    pub(super) inconsistent: bool,
    pub(super) expansions: u32,
    pub(super) speed_rejects: u32,
}

/// Move code of the turn by `j − 3` steps of 30° (index 3, no turn, is the Straight).
const TURN_MOVE: [u8; 7] = [1, 2, 3, 0, 4, 5, 6];

/// The heading after turning from `h` by `j − 3` steps of 30°: `TURN_HEADING[h][j]`.
const TURN_HEADING: [[u8; 7]; HEADINGS] = {
    let mut t = [[0u8; 7]; HEADINGS];
    let mut h = 0;
    while h < HEADINGS {
        let mut j = 0;
        while j < 7 {
            t[h][j] = ((h + j + HEADINGS - 3) % HEADINGS) as u8;
            j += 1;
        }
        h += 1;
    }
    t
};

/// The turns a leg allows, indexed by `j` = turn steps + 3.
#[derive(Debug, Clone, Copy)]
pub(super) struct Turns {
    /// Bit j set: the turn by `j − 3` steps is allowed (bit 3 is clear).
    allowed: u32,
    /// Its speed limits (squared).
    lim: [Sq; 7],
}

impl Turns {
    /// The turns of `t`.
    pub(super) fn new(t: &MoveTable) -> Self {
        let mut turns = Turns { allowed: 0, lim: [Sq { lo2: 0.0, hi2: 0.0 }; 7] };
        for (j, &mv) in TURN_MOVE.iter().enumerate() {
            let k = MOVES[mv as usize].0;
            if let Some(lim) = (k != 0).then(|| t.lim_t[(k.unsigned_abs() - 1) as usize]).flatten()
            {
                turns.allowed |= 1 << j;
                turns.lim[j] = lim;
            }
        }
        turns
    }
}

impl Ctx<'_> {
    #[inline]
    pub(super) fn is_goal(&self, id: u32) -> bool {
        self.goal_ids[(id & 15) as usize] == id
    }
}
