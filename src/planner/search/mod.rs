//! A* over `(cell, level, heading)` states with macro moves and a speed interval per state.
//!
//! State ids are dense, with a cell's levels adjacent:
//! `id = ((anchor · nlev) + level) · 16 + heading`, where the anchor is the cell the state's
//! final Straight started from (see [`State::id`]); the per-state memory is a [`NodeStore`] of
//! flat arrays reused across legs. The open list is a [`BucketQueue`] ordered by `(f, g, id)`
//! ([`HeapQueue`] for the inconsistent heuristic). An expansion (`expand.rs`) loads the g values
//! of all its successors first (one cache line for the same-level ones, one per Pitch) so the
//! cache misses overlap, then relaxes the legal ones, computing a successor's interval only
//! when its g would improve or tie the stored one.
//!
//! With [`SpeedAlgorithm::Exact`] a node's interval is its forward reachable set (Algorithm 1),
//! never changed afterwards, so branches cannot leak into each other; the exact backward pass
//! runs on the final path. With [`SpeedAlgorithm::Faithful`], Algorithm 2 runs after every
//! (re)labelled node and clamps the stored intervals of its ancestors, as in the paper.
//! A state reached twice at equal g keeps the label with the larger maximum, then the smaller
//! minimum, then the smaller move code, so labels do not depend on expansion order.

mod chain;
mod expand;
pub(super) mod heuristic;
mod nodes;
mod query;
mod queue;
mod state;

pub use query::{LegPath, LegQuery, SearchFailure};
pub use state::State;

use crate::planner::config::{Heuristic, SpeedAlgorithm};
use crate::planner::hex::{HEADINGS, turned};
use crate::planner::lattice::Lattice;
use crate::planner::moves::{MOVES, START_MOVE, Sq};
use crate::planner::speed::Interval;
use expand::{Ctx, Run, Turns};
use heuristic::GoalHeuristic;
use nodes::{NodeStore, SLOTS};
use queue::{BucketQueue, HeapQueue, NO_LABEL, OpenList};
use state::{block_id, decode, parent_state};

/// The reusable search memory for one lattice.
#[derive(Debug)]
pub struct Searcher {
    nodes: NodeStore,
    queue: BucketQueue,
    heap: HeapQueue,
    /// Use the heap for every heuristic (the benchmark's baseline).
    heap_only: bool,
    /// Store every interval even where the queue entries carry them (tests compare both).
    always_track: bool,
    stack: Vec<u32>,
}

impl Searcher {
    /// The same search with a plain binary-heap open list for every heuristic (the baseline the
    /// benchmark compares the bucket queue against).
    pub fn with_binary_heap(lat: &Lattice) -> Self {
        Searcher { heap_only: true, ..Searcher::new(lat, 64) }
    }

    /// Search memory sized for `lat` (zeroed lazily; only touched pages cost), with an open
    /// list whose f-values span at most `span` cost units.
    pub fn new(lat: &Lattice, span: u32) -> Self {
        Searcher {
            nodes: NodeStore::new(lat.win.ncells() * lat.win.nlev * SLOTS as usize),
            queue: BucketQueue::new(span),
            heap: HeapQueue::default(),
            heap_only: false,
            always_track: false,
            stack: Vec::new(),
        }
    }

    /// Runs A* for `q` on `lat`.
    ///
    /// # Errors
    /// [`SearchFailure`] when the goal is unreachable or the budget runs out.
    pub fn search(&mut self, lat: &Lattice, q: &LegQuery) -> Result<LegPath, SearchFailure> {
        // The Vancouver heuristic is inconsistent: use the binary-heap open list for it.
        let track = self.always_track;
        if self.heap_only || q.heuristic == Heuristic::Vancouver {
            let mut run = Run { nodes: &mut self.nodes, queue: &mut self.heap };
            search_with(&mut run, &mut self.stack, (lat, q), track)
        } else {
            let mut run = Run { nodes: &mut self.nodes, queue: &mut self.queue };
            search_with(&mut run, &mut self.stack, (lat, q), track)
        }
    }
}

/// A* for `q` on `lat` with the open list of `run` (`always_track`: store every interval).
fn search_with<Q: OpenList>(
    run: &mut Run<'_, Q>,
    stack: &mut Vec<u32>,
    (lat, q): (&Lattice, &LegQuery),
    always_track: bool,
) -> Result<LegPath, SearchFailure> {
    let t = &q.table;
    let costs = (t.cost_s[0], t.cost_s[1], t.cost_vert);
    let goal_hex = lat.hex_of(q.goal.0);
    let heur = GoalHeuristic::new(q.heuristic, t.mode, goal_hex, q.goal.1 as i32, costs);
    let start_id = q.start.id(lat);
    let start_sq = Sq::from_iv(q.start_iv);
    let f0 = heur.eval(lat.hex_of(q.start.cell), q.start.lev as i32);
    let deep = labels_cannot_bind(q);
    run.queue.reset(f0, deep);
    // With zero minimum speeds every label's minimum is 0, so the maximum carried in a queue
    // entry is the whole label, unless Algorithm 2 (faithful) changed the stored one since, or
    // an equal-g relabel that could not update the entry (flagged in the node).
    let entry_labels = deep && q.speed_alg == SpeedAlgorithm::Exact && run.queue.carries_labels();
    // Such a leg stores no intervals: every relabel updates its entry.
    run.nodes.begin_leg(always_track || !entry_labels);
    let entry = run.queue.push(f0, 0, start_id, start_sq.hi2.to_bits());
    run.nodes.set(start_id, 0, START_MOVE, start_sq, entry);
    let mut ctx = Ctx {
        lat,
        q,
        heur,
        nlev: lat.win.nlev,
        goal_ids: goal_ids(lat, q),
        turns: Turns::new(&q.table),
        straight_cost: std::array::from_fn(|h| t.cost_s[h & 1]),
        target: q.target.map(Sq::from_iv),
        inconsistent: q.heuristic == Heuristic::Vancouver,
        expansions: 0,
        speed_rejects: 0,
    };
    while let Some((g, id, label)) = run.queue.pop() {
        let word = run.nodes.hot_word(id);
        if run.nodes.unpack(word) != Some((g, false)) {
            continue;
        }
        run.nodes.close(id);
        ctx.expansions += 1;
        let (s, hex) = decode(lat, id);
        if ctx.is_goal(id) {
            return Ok(reconstruct(run.nodes, stack, &ctx, id, g));
        }
        if ctx.expansions >= q.budget {
            return Err(SearchFailure::OverBudget { expansions: ctx.expansions });
        }
        let iv = if entry_labels && label != NO_LABEL && !NodeStore::relabelled(word) {
            Sq { lo2: 0.0, hi2: f32::from_bits(label) }
        } else {
            run.nodes.sq(id)
        };
        run.expand(&mut ctx, (s, hex), g, iv);
    }
    Err(SearchFailure::Unreachable { expansions: ctx.expansions, speed_rejects: ctx.speed_rejects })
}

/// The path to `goal` (reached at cost `cost`), following the parent moves back to the start.
fn reconstruct(nodes: &NodeStore, stack: &mut Vec<u32>, c: &Ctx, goal: u32, cost: u32) -> LegPath {
    stack.clear();
    let mut id = goal;
    loop {
        stack.push(id);
        let mv = nodes.mv(id);
        if mv == START_MOVE {
            break;
        }
        let s = State::from_id(id, c.lat);
        let p = parent_state(c.lat, c.q.table.mode, s, mv)
            .expect("parent of a reached state is in the window");
        id = p.id(c.lat);
    }
    let ids: Vec<u32> = stack.iter().rev().copied().collect();
    let states: Vec<State> = ids.iter().map(|&i| State::from_id(i, c.lat)).collect();
    let moves: Vec<u8> = ids.iter().map(|&i| nodes.mv(i)).collect();
    let intervals = if nodes.tracks_intervals() {
        ids.iter().map(|&i| nodes.sq(i).to_iv()).collect()
    } else {
        replay_intervals(c, &states, &moves)
    };
    LegPath { states, moves, intervals, cost, expansions: c.expansions }
}

/// The stored labels along a path, recomputed from the start interval and the moves exactly
/// as the search computed them (for legs that do not store intervals: exact labels never
/// change once set, and an equal-g relabel takes the label of the new parent).
fn replay_intervals(c: &Ctx, states: &[State], moves: &[u8]) -> Vec<Interval> {
    let t = &c.q.table;
    let mut iv = Sq::from_iv(c.q.start_iv);
    let mut out = Vec::with_capacity(states.len());
    out.push(iv.to_iv());
    for (i, (s, &mv)) in states.iter().zip(moves).enumerate().skip(1) {
        let par = s.heading & 1;
        let (k, dl) = MOVES[mv as usize];
        let next = if k != 0 {
            t.lim_t[(k.unsigned_abs() - 1) as usize]
                .and_then(|lim| iv.meet(lim))
                .and_then(|it| t.straight(it, par))
        } else if dl != 0 {
            t.pitch_straight(iv, mv, par)
        } else {
            t.straight(iv, par)
        };
        let next = if i + 1 == states.len() {
            next.and_then(|x| c.target.map_or(Some(x), |tg| x.meet(tg)))
        } else {
            next
        };
        iv = next.expect("the label of a reached state replays");
        out.push(iv.to_iv());
    }
    out
}

/// Deep (LIFO) tie-breaking is safe when no label can ever refuse a move: every minimum speed
/// is zero, so every forward interval starts at 0 and every maneuver limit meets it. Otherwise
/// ties go to smaller g, which makes labels independent of the heuristic.
fn labels_cannot_bind(q: &LegQuery) -> bool {
    let lim = &q.table.limits;
    q.start_iv.lo == 0.0
        && lim.straight.lo == 0.0
        && lim.pitch.iter().flatten().all(|p| p.lo == 0.0)
        && lim.turn.iter().flatten().all(|t| t.lo == 0.0)
        && q.target.is_none_or(|t| t.lo == 0.0)
}

/// The ids of the goal states by heading (see `Ctx::goal_ids`). A goal whose anchor would lie
/// outside the window cannot be reached by any move, so it gets no id.
fn goal_ids(lat: &Lattice, q: &LegQuery) -> [u32; SLOTS as usize] {
    let (cell, lev) = q.goal;
    let par = (lat.hex_of(cell).r & 1) as usize;
    std::array::from_fn(|h| {
        let wanted = h < HEADINGS && q.goal_heading.is_none_or(|g| g == h);
        let anchor = (cell as isize).checked_add(lat.delta[par][turned(h % HEADINGS, 6)]);
        match anchor {
            Some(a) if wanted && a >= 0 && (a as usize) < lat.win.ncells() => {
                block_id(lat.win.nlev, lev, a as usize) + h as u32
            }
            _ => u32::MAX,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::config::PlannerConfig;
    use crate::planner::lattice::Window;
    use crate::planner::legs::queue_span;
    use crate::planner::moves::{Limits, MoveTable};
    use crate::planner::zones::{ShapeNe, ZoneNe};

    /// The deep search stores no intervals: its queue entries carry them and the path replays
    /// them. Storing them as well must give the same path, moves and intervals.
    #[test]
    fn replayed_intervals_equal_stored_ones() {
        let cfg = PlannerConfig { alt_min_m: 30.0, alt_max_m: 60.0, ..PlannerConfig::default() };
        let (lmin, lmax) = cfg.level_range();
        let win =
            Window { c0: 0, w0: 0, ncols: 48, nrows: 48, lmin, nlev: (lmax - lmin + 1) as usize };
        let zones = (0..6)
            .map(|i| ZoneNe {
                shape: ShapeNe::Circle {
                    centre: (100.0 + 130.0 * f64::from(i), 90.0 + 110.0 * f64::from(i % 3)),
                    radius_m: 45.0,
                },
                inclusion: false,
                alt_band_rel_m: (i % 2 == 0).then_some((0.0, 40.0)),
                label: format!("zone {i}"),
            })
            .collect();
        let lat = Lattice::new(win, cfg.cell_m, cfg.level_m, cfg.margin_m, zones);
        let table = MoveTable::new(&cfg, Limits::for_leg(&cfg, cfg.straight_max_mps));
        let free: Vec<(usize, usize)> = (0..win.ncells())
            .flat_map(|c| (0..win.nlev).map(move |l| (c, l)))
            .filter(|&(c, l)| !lat.is_blocked(c, l))
            .collect();
        let mut plain = Searcher::new(&lat, queue_span(&table));
        let mut tracking =
            Searcher { always_track: true, ..Searcher::new(&lat, queue_span(&table)) };
        let mut compared = 0;
        for k in 0..40 {
            let (s, g) = (free[(k * 7919) % free.len()], free[(k * 104_729 + 17) % free.len()]);
            let q = LegQuery {
                start: State { cell: s.0, lev: s.1, heading: k % HEADINGS },
                start_iv: Interval::new(0.0, 0.0),
                goal: g,
                goal_heading: None,
                target: Some(Interval::new(0.0, 0.0)),
                table: table.clone(),
                heuristic: Heuristic::Dodecagonal,
                speed_alg: SpeedAlgorithm::Exact,
                budget: u32::MAX,
            };
            let a = plain.search(&lat, &q);
            assert_eq!(a, tracking.search(&lat, &q), "query {k}");
            compared += usize::from(a.is_ok_and(|p| p.states.len() > 10));
        }
        assert!(compared > 20, "only {compared} long paths compared");
    }
}
