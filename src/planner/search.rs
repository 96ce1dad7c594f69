//! A* over `(cell, level, heading)` states with macro moves and a speed interval per state.
//!
//! State ids are dense, with a cell's levels adjacent:
//! `id = ((anchor · nlev) + level) · 16 + heading`, where the anchor is the cell the state's
//! final Straight started from (see [`State::id`]); the per-state memory is a [`NodeStore`] of flat arrays reused across legs. The open list is a
//! [`BucketQueue`] ordered by `(f, g, id)`. An expansion loads the g values of all its
//! successors first (one cache line for the same-level ones, one per Pitch) so the cache misses
//! overlap, then relaxes the legal ones, computing a successor's interval only when its g
//! would improve or tie the stored one.
//!
//! With [`SpeedAlgorithm::Exact`] a node's interval is its forward reachable set (Algorithm 1),
//! never changed afterwards, so branches cannot leak into each other; the exact backward pass
//! runs on the final path. With [`SpeedAlgorithm::Faithful`], Algorithm 2 runs after every
//! (re)labelled node and clamps the stored intervals of its ancestors, as in the paper.
//! A state reached twice at equal g keeps the label with the larger maximum, then the smaller
//! minimum, then the smaller move code, so labels do not depend on expansion order.

use super::config::{Heuristic, SpeedAlgorithm, VehicleMode};
use super::heuristic::GoalHeuristic;
use super::hex::{HEADINGS, Hex, STEP, turned};
use super::lattice::Lattice;
use super::moves::{MOVES, MoveTable, START_MOVE, Sq};
use super::nodes::{NodeStore, SLOTS};
use super::queue::BucketQueue;
use super::search_chain::SearchChain;
use super::speed::{Interval, alg2};

/// A state: local cell index, window level index, heading index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct State {
    /// Local cell index.
    pub cell: usize,
    /// Level index within the window.
    pub lev: usize,
    /// Heading index 0..12.
    pub heading: usize,
}

/// One leg's search problem.
#[derive(Debug, Clone)]
pub struct LegQuery {
    /// Start state.
    pub start: State,
    /// Speed interval at the start, m/s.
    pub start_iv: Interval,
    /// Goal cell and level.
    pub goal: (usize, usize),
    /// Required arrival heading, if any.
    pub goal_heading: Option<usize>,
    /// Required speed interval at the goal, if any.
    pub target: Option<Interval>,
    /// Moves, costs and limits.
    pub table: MoveTable,
    /// Heuristic.
    pub heuristic: Heuristic,
    /// Speed algorithm.
    pub speed_alg: SpeedAlgorithm,
    /// Expansion budget.
    pub budget: u32,
}

/// A found path.
#[derive(Debug, Clone, PartialEq)]
pub struct LegPath {
    /// States from start to goal.
    pub states: Vec<State>,
    /// Move code that produced each state (`START_MOVE` for the start).
    pub moves: Vec<u8>,
    /// Stored interval of each state at the end of the search, m/s.
    pub intervals: Vec<Interval>,
    /// Path cost in cost units.
    pub cost: u32,
    /// Expanded states.
    pub expansions: u32,
}

/// Why a leg search failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchFailure {
    /// The open list ran empty.
    Unreachable {
        /// Expanded states.
        expansions: u32,
        /// Geometrically legal moves rejected by the speed limits.
        speed_rejects: u32,
    },
    /// The budget was exhausted.
    OverBudget {
        /// Expanded states.
        expansions: u32,
    },
}

impl State {
    /// The dense id. A state is stored under its *anchor*, the cell its final Straight started
    /// from (one step back along the heading): `id = ((anchor · nlev) + level) · 16 + heading`
    /// (slots 12–15 of a block are unused). All same-level successors of a state in cell `c`
    /// are then anchored at `c`, i.e. lie in one block, instead of in seven different cells.
    pub fn id(self, lat: &Lattice) -> u32 {
        let anchor = lat.step(self.cell, turned(self.heading, 6));
        block_id(lat.win.nlev, self.lev, anchor) + self.heading as u32
    }
    /// From a dense id.
    pub fn from_id(id: u32, lat: &Lattice) -> State {
        decode(lat, lat.win.nlev, id).0
    }
}

/// The first id of the block of nodes anchored at `(lev, anchor)`.
#[inline]
fn block_id(nlev: usize, lev: usize, anchor: usize) -> u32 {
    ((anchor * nlev + lev) as u32) << 4
}

/// The state of `id` and the hex of its cell.
#[inline]
fn decode(lat: &Lattice, nlev: usize, id: u32) -> (State, Hex) {
    // 32-bit division: ids are u32 and so is every cell count that fits MAX_STATES.
    let (cl, n) = (id >> 4, nlev as u32);
    let (anchor, lev, heading) = ((cl / n) as usize, (cl % n) as usize, (id & 15) as usize);
    let ha = lat.hex_of(anchor);
    let cell = lat.step_par(anchor, (ha.r & 1) as usize, heading);
    (State { cell, lev, heading }, offset(ha, heading, 1))
}

/// The predecessor of `s` reached by move `mv` (inverse of the successor rule).
pub fn parent_state(lat: &Lattice, mode: VehicleMode, s: State, mv: u8) -> Option<State> {
    let (k, dl) = MOVES[mv as usize];
    let (dq, dr) = STEP[s.heading];
    let back = if mode == VehicleMode::Ctol && dl != 0 { 2 } else { 1 };
    let h = lat.hex_of(s.cell);
    let ph = Hex::new(h.q - back * dq, h.r - back * dr);
    let lev = s.lev as i32 - dl;
    (lev >= 0).then_some(())?;
    Some(State { cell: lat.cell_of(ph)?, lev: lev as usize, heading: turned(s.heading, -k) })
}

/// The reusable search memory for one lattice.
#[derive(Debug)]
pub struct Searcher {
    nodes: NodeStore,
    queue: BucketQueue,
    heap: BucketQueue,
    stack: Vec<u32>,
}

/// A legal successor about to be relaxed.
#[derive(Debug, Clone, Copy)]
struct Succ {
    id: u32,
    g: u32,
    mv: u8,
}

impl Searcher {
    /// The same search with a plain binary-heap open list for every heuristic (the baseline the
    /// benchmark compares the bucket queue against).
    pub fn with_binary_heap(lat: &Lattice) -> Self {
        let mut s = Searcher::new(lat, 64);
        s.queue = BucketQueue::new_heap();
        s
    }

    /// Search memory sized for `lat` (zeroed lazily; only touched pages cost), with an open
    /// list whose f-values span at most `span` cost units.
    pub fn new(lat: &Lattice, span: u32) -> Self {
        Searcher {
            nodes: NodeStore::new(lat.win.ncells() * lat.win.nlev * SLOTS as usize),
            queue: BucketQueue::new(span),
            heap: BucketQueue::new_heap(),
            stack: Vec::new(),
        }
    }

    /// Runs A* for `q` on `lat`.
    ///
    /// # Errors
    /// [`SearchFailure`] when the goal is unreachable or the budget runs out.
    pub fn search(&mut self, lat: &Lattice, q: &LegQuery) -> Result<LegPath, SearchFailure> {
        // The Vancouver heuristic is inconsistent: use the binary-heap open list for it.
        let heap = q.heuristic == Heuristic::Vancouver;
        if heap {
            std::mem::swap(&mut self.queue, &mut self.heap);
        }
        let r = self.search_inner(lat, q);
        if heap {
            std::mem::swap(&mut self.queue, &mut self.heap);
        }
        r
    }

    fn search_inner(&mut self, lat: &Lattice, q: &LegQuery) -> Result<LegPath, SearchFailure> {
        self.nodes.begin_leg();
        let t = &q.table;
        let costs = (t.cost_s[0], t.cost_s[1], t.cost_vert);
        let goal_hex = lat.hex_of(q.goal.0);
        let heur = GoalHeuristic::new(q.heuristic, t.mode, goal_hex, q.goal.1 as i32, costs);
        let start_id = q.start.id(lat);
        self.nodes.set(start_id, 0, START_MOVE, Sq::from_iv(q.start_iv));
        let f0 = heur.eval(lat.hex_of(q.start.cell), q.start.lev as i32);
        self.queue.reset(f0, labels_cannot_bind(q));
        self.queue.push(f0, 0, start_id);
        let mut ctx = Ctx {
            lat,
            q,
            heur,
            nlev: lat.win.nlev,
            goal_ids: goal_ids(lat, q),
            turns: Turns::new(&q.table),
            target: q.target.map(Sq::from_iv),
            inconsistent: q.heuristic == Heuristic::Vancouver,
            expansions: 0,
            speed_rejects: 0,
        };
        while let Some((g, id)) = self.queue.pop() {
            if self.nodes.g_closed(id) != Some((g, false)) {
                continue;
            }
            self.nodes.close(id);
            ctx.expansions += 1;
            let (s, hex) = decode(lat, lat.win.nlev, id);
            if ctx.is_goal(id) {
                return Ok(self.reconstruct(&ctx, id, g));
            }
            if ctx.expansions >= q.budget {
                return Err(SearchFailure::OverBudget { expansions: ctx.expansions });
            }
            self.expand(&mut ctx, (s, hex), g, self.nodes.sq(id));
        }
        Err(SearchFailure::Unreachable {
            expansions: ctx.expansions,
            speed_rejects: ctx.speed_rejects,
        })
    }

    /// Relaxes the legal successors of `s` (cost so far `g`, interval `iv`) in reverse move
    /// order: Pitch down, Pitch up, Turns by +3..−3, Straight. In LIFO mode the Straight is then
    /// pushed last and popped first, so equal-cost paths keep going straight instead of
    /// zig-zagging between edge and diagonal moves. A successor's speed interval is computed
    /// only once its g would improve (or tie) the stored one.
    #[inline]
    fn expand(&mut self, c: &mut Ctx, (s, hex): (State, Hex), g: u32, iv: Sq) {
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
        let pitch_sq = || iv.meet(t.lim_p).and_then(|it| t.straight(it, par));
        if let Some(p) = down {
            self.try_move(c, p, w_down, from, pitch_sq);
        }
        if let Some(p) = up {
            self.try_move(c, p, w_up, from, pitch_sq);
        }
        // Bit j of `rel`: the Straight along heading h + j − 3 is legal. The turns by
        // +3..=+1, −1..=−3 steps of 30° (bits 6..=4, 2..=0) are taken from the top down.
        let rel = ((mask | mask << HEADINGS) >> ((h + HEADINGS - 3) % HEADINGS)) & 0x7F;
        let mut turns = rel & c.turns.allowed;
        while turns != 0 {
            let j = 31 - turns.leading_zeros() as usize;
            turns &= !(1 << j);
            let h2 = (h + j + HEADINGS - 3) % HEADINGS;
            let m = Succ { id: block + h2 as u32, g: g + t.cost_s[h2 & 1], mv: TURN_MOVE[j] };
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
            let b = self.nodes.sq(m.id);
            let pm = self.nodes.mv(m.id);
            let better = sq.hi2 > b.hi2
                || (sq.hi2 == b.hi2 && (sq.lo2 < b.lo2 || (sq.lo2 == b.lo2 && m.mv < pm)));
            if better {
                self.nodes.set(m.id, m.g, m.mv, sq);
                self.faithful(c, m.id);
            }
            return;
        }
        self.nodes.set(m.id, m.g, m.mv, sq);
        // The successor's cell and level follow from its heading and move (a CTOL climb
        // covers two cells); only queued successors need them.
        let dl = MOVES[m.mv as usize].1;
        let steps = if dl != 0 && c.q.table.mode == VehicleMode::Ctol { 2 } else { 1 };
        let hex = offset(from.0, (m.id & 15) as usize, steps);
        let f = m.g + c.heur.eval(hex, from.1 as i32 + dl);
        self.queue.push(f, m.g, m.id);
        self.faithful(c, m.id);
    }

    fn faithful(&mut self, c: &Ctx, id: u32) {
        if c.q.speed_alg == SpeedAlgorithm::Faithful {
            let mut chain = SearchChain { nodes: &mut self.nodes, lat: c.lat, table: &c.q.table };
            alg2(&mut chain, (id, false), c.q.table.limits.dy);
        }
    }

    fn reconstruct(&mut self, c: &Ctx, goal: u32, cost: u32) -> LegPath {
        self.stack.clear();
        let mut id = goal;
        loop {
            self.stack.push(id);
            let mv = self.nodes.mv(id);
            if mv == START_MOVE {
                break;
            }
            let s = State::from_id(id, c.lat);
            let p = parent_state(c.lat, c.q.table.mode, s, mv)
                .expect("parent of a reached state is in the window");
            id = p.id(c.lat);
        }
        let ids: Vec<u32> = self.stack.iter().rev().copied().collect();
        LegPath {
            states: ids.iter().map(|&i| State::from_id(i, c.lat)).collect(),
            moves: ids.iter().map(|&i| self.nodes.mv(i)).collect(),
            intervals: ids.iter().map(|&i| self.nodes.sq(i).to_iv()).collect(),
            cost,
            expansions: c.expansions,
        }
    }
}

/// Deep (LIFO) tie-breaking is safe when no label can ever refuse a move: every minimum speed
/// is zero, so every forward interval starts at 0 and every maneuver limit meets it. Otherwise
/// ties go to smaller g, which makes labels independent of the heuristic.
fn labels_cannot_bind(q: &LegQuery) -> bool {
    let lim = &q.table.limits;
    q.start_iv.lo == 0.0
        && lim.straight.lo == 0.0
        && lim.pitch.lo == 0.0
        && lim.turn.iter().flatten().all(|t| t.lo == 0.0)
        && q.target.is_none_or(|t| t.lo == 0.0)
}

#[inline]
fn offset(hex: Hex, h: usize, k: i32) -> Hex {
    let (dq, dr) = STEP[h];
    Hex::new(hex.q + k * dq, hex.r + k * dr)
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

struct Ctx<'a> {
    lat: &'a Lattice,
    q: &'a LegQuery,
    heur: GoalHeuristic,
    nlev: usize,
    /// The id of the goal state with heading `h` at index `h` (`u32::MAX` where that heading
    /// cannot be a goal): a state is a goal iff its id is there.
    goal_ids: [u32; SLOTS as usize],
    turns: Turns,
    target: Option<Sq>,
    inconsistent: bool,
    expansions: u32,
    speed_rejects: u32,
}

/// Move code of the turn by `j − 3` steps of 30° (index 3, no turn, is the Straight).
const TURN_MOVE: [u8; 7] = [1, 2, 3, 0, 4, 5, 6];

/// The turns a leg allows, indexed by `j` = turn steps + 3.
#[derive(Debug, Clone, Copy)]
struct Turns {
    /// Bit j set: the turn by `j − 3` steps is allowed (bit 3 is clear).
    allowed: u32,
    /// Its speed limits (squared).
    lim: [Sq; 7],
}

impl Turns {
    fn new(t: &MoveTable) -> Self {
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
    fn is_goal(&self, id: u32) -> bool {
        self.goal_ids[(id & 15) as usize] == id
    }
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
