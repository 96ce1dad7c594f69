//! A* over `(cell, level, heading)` states with macro moves and a speed interval per state.
//!
//! State ids are dense: `id = ((cell · nlev) + level) · 12 + heading`. Per state the searcher
//! keeps one 16-byte node (generation tag with closed bit and parent move, g, squared speed
//! interval) in a flat array that is reused across legs by bumping the generation instead of
//! clearing. The open list is a [`BucketQueue`] ordered by `(f, g, id)`.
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
use super::queue::BucketQueue;
use super::speed::{Interval, SpeedChain, Step, StepKind, alg1, alg2};

const CLOSED: u32 = 0x80;

#[derive(Debug, Clone, Copy, Default)]
struct Node {
    tag: u32,
    g: u32,
    lo2: f32,
    hi2: f32,
}

/// Nodes are stored as `[u32; 4]` so the array is allocated zeroed (lazily mapped pages).
type Raw = [u32; 4];

impl Node {
    #[inline]
    fn load(r: &Raw) -> Node {
        Node { tag: r[0], g: r[1], lo2: f32::from_bits(r[2]), hi2: f32::from_bits(r[3]) }
    }
    #[inline]
    fn raw(self) -> Raw {
        [self.tag, self.g, self.lo2.to_bits(), self.hi2.to_bits()]
    }
}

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

/// The reusable search memory for one lattice.
#[derive(Debug)]
pub struct Searcher {
    nodes: Vec<Raw>,
    epoch: u32,
    queue: BucketQueue,
    stack: Vec<u32>,
}

impl State {
    /// The dense id.
    pub fn id(self, nlev: usize) -> u32 {
        (((self.cell * nlev) + self.lev) * HEADINGS + self.heading) as u32
    }
    /// From a dense id.
    pub fn from_id(id: u32, nlev: usize) -> State {
        let id = id as usize;
        let cl = id / HEADINGS;
        State { cell: cl / nlev, lev: cl % nlev, heading: id % HEADINGS }
    }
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

impl Searcher {
    /// Search memory sized for `lat` (lazily zeroed pages; the pages a search touches cost).
    pub fn new(lat: &Lattice, span: u32) -> Self {
        Searcher {
            nodes: vec![[0u32; 4]; lat.win.nstates()],
            epoch: 0,
            queue: BucketQueue::new(span),
            stack: Vec::new(),
        }
    }

    fn next_epoch(&mut self) -> u32 {
        self.epoch += 1;
        if self.epoch >= 1 << 24 {
            self.nodes.fill([0; 4]);
            self.epoch = 1;
        }
        self.epoch
    }

    /// Runs A* for `q` on `lat`.
    ///
    /// # Errors
    /// [`SearchFailure`] when the goal is unreachable or the budget runs out.
    pub fn search(&mut self, lat: &Lattice, q: &LegQuery) -> Result<LegPath, SearchFailure> {
        let epoch = self.next_epoch();
        let nlev = lat.win.nlev;
        let goal_hex = lat.hex_of(q.goal.0);
        let t = &q.table;
        let costs = (t.cost_s[0], t.cost_s[1], t.cost_vert);
        let heur = GoalHeuristic::new(q.heuristic, t.mode, goal_hex, q.goal.1 as i32, costs);
        let start_id = q.start.id(nlev);
        let sq = Sq::from_iv(q.start_iv);
        self.nodes[start_id as usize] =
            Node { tag: epoch << 8 | u32::from(START_MOVE), g: 0, lo2: sq.lo2, hi2: sq.hi2 }.raw();
        let f0 = heur.eval(lat.hex_of(q.start.cell), q.start.lev as i32);
        self.queue.reset(f0);
        self.queue.push(f0, 0, start_id);
        let mut ctx = Ctx {
            lat,
            q,
            heur,
            epoch,
            nlev,
            target: q.target.map(Sq::from_iv),
            expansions: 0,
            speed_rejects: std::cell::Cell::new(0),
        };
        while let Some((g, id)) = self.queue.pop() {
            let n = Node::load(&self.nodes[id as usize]);
            if n.tag >> 8 != epoch || n.tag & CLOSED != 0 || n.g != g {
                continue;
            }
            self.nodes[id as usize][0] |= CLOSED;
            ctx.expansions += 1;
            let s = State::from_id(id, nlev);
            if ctx.is_goal(s.cell, s.lev, s.heading) {
                return Ok(self.reconstruct(&ctx, id, g));
            }
            if ctx.expansions >= q.budget {
                return Err(SearchFailure::OverBudget { expansions: ctx.expansions });
            }
            self.expand(&ctx, s, n);
        }
        Err(SearchFailure::Unreachable {
            expansions: ctx.expansions,
            speed_rejects: ctx.speed_rejects.get(),
        })
    }

    fn expand(&mut self, c: &Ctx, s: State, n: Node) {
        let lat = c.lat;
        let t = &c.q.table;
        let cl = s.cell * c.nlev + s.lev;
        let mask = u32::from(lat.masks[cl]);
        let hex = lat.hex_of(s.cell);
        let iv = Sq { lo2: n.lo2, hi2: n.hi2 };
        let h = s.heading;
        let par = h & 1;
        let (dq, dr) = STEP[h];
        // Straight.
        if mask >> h & 1 != 0 {
            match t.straight(iv, par) {
                Some(iv2) => {
                    let hx = Hex::new(hex.q + dq, hex.r + dr);
                    let to = (lat.step(s.cell, h), s.lev, h);
                    self.relax(c, to, hx, n.g + t.cost_s[par], iv2, 0);
                }
                None => c.reject(),
            }
        }
        // Turn + Straight.
        for mv in 1..=6u8 {
            let k = MOVES[mv as usize].0;
            let h2 = turned(h, k);
            let Some(lim) = t.lim_t[(k.unsigned_abs() - 1) as usize] else { continue };
            if mask >> h2 & 1 == 0 {
                continue;
            }
            let Some(iv2) = iv.meet(lim).and_then(|it| t.straight(it, h2 & 1)) else {
                c.reject();
                continue;
            };
            let (dq2, dr2) = STEP[h2];
            let hx = Hex::new(hex.q + dq2, hex.r + dr2);
            self.relax(c, (lat.step(s.cell, h2), s.lev, h2), hx, n.g + t.cost_s[h2 & 1], iv2, mv);
        }
        // Pitch + Straight.
        for mv in 7..=8u8 {
            let lev2 = s.lev as i32 + MOVES[mv as usize].1;
            if lev2 < 0 || lev2 >= c.nlev as i32 {
                continue;
            }
            let lev2 = lev2 as usize;
            let mask2 = u32::from(lat.masks[s.cell * c.nlev + lev2]);
            let (to, hx, cost) = if t.mode == VehicleMode::Vtol {
                if mask2 >> h & 1 == 0 {
                    continue;
                }
                let to = (lat.step(s.cell, h), lev2, h);
                (to, Hex::new(hex.q + dq, hex.r + dr), n.g + t.cost_p[0] + t.cost_s[par])
            } else {
                if mask >> h & 1 == 0 || mask2 >> h & 1 == 0 {
                    continue;
                }
                let c1 = lat.step(s.cell, h);
                if u32::from(lat.masks[c1 * c.nlev + lev2]) >> h & 1 == 0 {
                    continue;
                }
                let to = (lat.step(c1, h), lev2, h);
                (to, Hex::new(hex.q + 2 * dq, hex.r + 2 * dr), n.g + t.cost_p[par] + t.cost_s[par])
            };
            match iv.meet(t.lim_p).and_then(|it| t.straight(it, par)) {
                Some(iv2) => self.relax(c, to, hx, cost, iv2, mv),
                None => c.reject(),
            }
        }
    }

    #[inline]
    fn relax(
        &mut self,
        c: &Ctx,
        (cell, lev, h): (usize, usize, usize),
        hx: Hex,
        g2: u32,
        iv2: Sq,
        mv: u8,
    ) {
        let iv2 = if c.is_goal(cell, lev, h) {
            match c.target.map_or(Some(iv2), |t| iv2.meet(t)) {
                Some(x) => x,
                None => return,
            }
        } else {
            iv2
        };
        let id2 = State { cell, lev, heading: h }.id(c.nlev);
        let slot = &mut self.nodes[id2 as usize];
        let node = Node::load(slot);
        let fresh = node.tag >> 8 != c.epoch;
        if !fresh {
            if node.tag & CLOSED != 0 || g2 > node.g {
                return;
            }
            if g2 == node.g {
                let pm = (node.tag & 0x0F) as u8;
                let better = iv2.hi2 > node.hi2
                    || (iv2.hi2 == node.hi2
                        && (iv2.lo2 < node.lo2 || (iv2.lo2 == node.lo2 && mv < pm)));
                if better {
                    *slot = Node {
                        tag: c.epoch << 8 | u32::from(mv),
                        g: g2,
                        lo2: iv2.lo2,
                        hi2: iv2.hi2,
                    }
                    .raw();
                    self.faithful(c, id2);
                }
                return;
            }
        }
        *slot = Node { tag: c.epoch << 8 | u32::from(mv), g: g2, lo2: iv2.lo2, hi2: iv2.hi2 }.raw();
        let f2 = g2 + c.heur.eval(hx, lev as i32);
        self.queue.push(f2, g2, id2);
        self.faithful(c, id2);
    }

    fn faithful(&mut self, c: &Ctx, id: u32) {
        if c.q.speed_alg == SpeedAlgorithm::Faithful {
            let mut chain = SearchChain { s: self, lat: c.lat, table: &c.q.table, nlev: c.nlev };
            alg2(&mut chain, (id, false), c.q.table.limits.dy);
        }
    }

    fn reconstruct(&mut self, c: &Ctx, goal: u32, cost: u32) -> LegPath {
        self.stack.clear();
        let mut id = goal;
        loop {
            self.stack.push(id);
            let mv = (self.nodes[id as usize][0] & 0x0F) as u8;
            if mv == START_MOVE {
                break;
            }
            let s = State::from_id(id, c.nlev);
            let p = parent_state(c.lat, c.q.table.mode, s, mv)
                .expect("parent of a reached state is in the window");
            id = p.id(c.nlev);
        }
        let ids: Vec<u32> = self.stack.iter().rev().copied().collect();
        let node = |id: u32| Node::load(&self.nodes[id as usize]);
        LegPath {
            states: ids.iter().map(|&i| State::from_id(i, c.nlev)).collect(),
            moves: ids.iter().map(|&i| (node(i).tag & 0x0F) as u8).collect(),
            intervals: ids
                .iter()
                .map(|&i| Sq { lo2: node(i).lo2, hi2: node(i).hi2 }.to_iv())
                .collect(),
            cost,
            expansions: c.expansions,
        }
    }
}

struct Ctx<'a> {
    lat: &'a Lattice,
    q: &'a LegQuery,
    heur: GoalHeuristic,
    epoch: u32,
    nlev: usize,
    target: Option<Sq>,
    expansions: u32,
    speed_rejects: std::cell::Cell<u32>,
}

impl Ctx<'_> {
    #[inline]
    fn reject(&self) {
        self.speed_rejects.set(self.speed_rejects.get().wrapping_add(1));
    }

    #[inline]
    fn is_goal(&self, cell: usize, lev: usize, h: usize) -> bool {
        cell == self.q.goal.0 && lev == self.q.goal.1 && self.q.goal_heading.is_none_or(|g| g == h)
    }
}

/// The search nodes seen as a maneuver chain for Algorithm 2: `(id, false)` is the state after
/// its final Straight, `(id, true)` the Turn or Pitch node inside its macro move (its interval
/// is recomputed from the parent, which equals the clamped value Algorithm 2 would store).
struct SearchChain<'a> {
    s: &'a mut Searcher,
    lat: &'a Lattice,
    table: &'a MoveTable,
    nlev: usize,
}

impl SearchChain<'_> {
    fn mv(&self, id: u32) -> u8 {
        (self.s.nodes[id as usize][0] & 0x0F) as u8
    }
    fn parent(&self, id: u32) -> Option<u32> {
        let mv = self.mv(id);
        if mv == START_MOVE {
            return None;
        }
        let st = State::from_id(id, self.nlev);
        parent_state(self.lat, self.table.mode, st, mv).map(|p| p.id(self.nlev))
    }
    fn mid_step(&self, mv: u8) -> Step {
        let lim = self.table.limits;
        let (k, _) = MOVES[mv as usize];
        if k != 0 {
            let l = lim.turn[(k.unsigned_abs() - 1) as usize].unwrap_or(Interval::new(0.0, 0.0));
            Step { kind: StepKind::Turn, s_m: 0.0, lim: l }
        } else {
            Step { kind: StepKind::Pitch, s_m: 0.0, lim: lim.pitch }
        }
    }
}

impl SpeedChain for SearchChain<'_> {
    type Id = (u32, bool);
    fn interval(&self, (id, mid): (u32, bool)) -> Interval {
        if mid {
            let p = self.parent(id).map_or(Interval::new(0.0, 0.0), |p| self.interval((p, false)));
            alg1(p, &self.mid_step(self.mv(id)), self.table.limits.dy).unwrap_or(p)
        } else {
            let n = Node::load(&self.s.nodes[id as usize]);
            Sq { lo2: n.lo2, hi2: n.hi2 }.to_iv()
        }
    }
    fn set_interval(&mut self, (id, mid): (u32, bool), iv: Interval) {
        if !mid {
            let sq = Sq::from_iv(iv);
            let n = &mut self.s.nodes[id as usize];
            n[2] = sq.lo2.to_bits();
            n[3] = sq.hi2.to_bits();
        }
    }
    fn step(&self, (id, mid): (u32, bool)) -> Step {
        let mv = self.mv(id);
        if mid {
            return self.mid_step(mv);
        }
        if mv == START_MOVE {
            return Step {
                kind: StepKind::Start,
                s_m: 0.0,
                lim: Interval::new(0.0, f64::INFINITY),
            };
        }
        let h = State::from_id(id, self.nlev).heading;
        let s_m = super::hex::step_len_cells(h) * self.lat.cell_m;
        Step { kind: StepKind::Straight, s_m, lim: self.table.limits.straight }
    }
    fn pred(&self, (id, mid): (u32, bool)) -> Option<(u32, bool)> {
        let mv = self.mv(id);
        if !mid && mv != 0 && mv != START_MOVE {
            return Some((id, true));
        }
        self.parent(id).map(|p| (p, false))
    }
}
