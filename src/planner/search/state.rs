//! A search state `(cell, level, heading)` and its dense id.
//!
//! State ids are dense, with a cell's levels adjacent:
//! `id = ((anchor · nlev) + level) · 16 + heading`, where the anchor is the cell the state's
//! final Straight started from (see [`State::id`]).

use crate::planner::config::VehicleMode;
use crate::planner::hex::{Hex, STEP, turned};
use crate::planner::lattice::Lattice;
use crate::planner::moves::MOVES;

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
        decode(lat, id).0
    }
}

/// The first id of the block of nodes anchored at `(lev, anchor)`.
#[inline]
pub(super) fn block_id(nlev: usize, lev: usize, anchor: usize) -> u32 {
    ((anchor * nlev + lev) as u32) << 4
}

/// The state of `id` and the hex of its cell.
#[inline]
pub(super) fn decode(lat: &Lattice, id: u32) -> (State, Hex) {
    let (anchor, lev) = lat.levs.div_rem(id >> 4);
    let (anchor, lev, heading) = (anchor as usize, lev as usize, (id & 15) as usize);
    let ha = lat.hex_of(anchor);
    let cell = lat.step_par(anchor, (ha.r & 1) as usize, heading);
    (State { cell, lev, heading }, offset(ha, heading, 1))
}

/// The predecessor of `s` reached by move `mv` (inverse of the successor rule).
pub(super) fn parent_state(lat: &Lattice, mode: VehicleMode, s: State, mv: u8) -> Option<State> {
    let (k, dl) = MOVES[mv as usize];
    let (dq, dr) = STEP[s.heading];
    let back = if mode == VehicleMode::Ctol && dl != 0 { 2 } else { 1 };
    let h = lat.hex_of(s.cell);
    let ph = Hex::new(h.q - back * dq, h.r - back * dr);
    let lev = s.lev as i32 - dl;
    (lev >= 0).then_some(())?;
    Some(State { cell: lat.cell_of(ph)?, lev: lev as usize, heading: turned(s.heading, -k) })
}

/// The hex `k` steps from `hex` along heading `h`.
#[inline]
pub(super) fn offset(hex: Hex, h: usize, k: i32) -> Hex {
    let (dq, dr) = STEP[h];
    Hex::new(hex.q + k * dq, hex.r + k * dr)
}
