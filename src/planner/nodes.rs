//! Per-state search memory in one flat array indexed by the dense state id, reused across legs
//! without clearing. Each node is 16 bytes (4 per cache line, a cell's 12 headings in 3 lines):
//!
//! * word 0: `base + g` for states touched in the current leg. `base` grows by more than the
//!   largest g of each leg, so any older value is below it and reads as "untouched": this is
//!   the generation counter that replaces clearing.
//! * word 1: parent move code (low 4 bits) and the closed flag (bit 7).
//! * words 2–3: the squared speed interval (f32 bits).
//!
//! One array of structs measured faster than separate hot/cold arrays: a successful
//! relaxation or an expansion touches one cache line instead of three. The array is allocated
//! zeroed, so pages the search never touches are never mapped.

use super::moves::Sq;

const CLOSED: u8 = 0x80;
/// Values above this trigger a clear before the next leg.
const BASE_LIMIT: u32 = 1 << 31;

/// The node arrays.
#[derive(Debug)]
pub struct NodeStore {
    nodes: Vec<[u32; 4]>,
    base: u32,
    max_g: u32,
}

impl NodeStore {
    /// Arrays for `n` states.
    pub fn new(n: usize) -> Self {
        NodeStore { nodes: vec![[0; 4]; n], base: 1, max_g: 0 }
    }

    /// Starts a new leg: every state becomes untouched.
    pub fn begin_leg(&mut self) {
        let next = u64::from(self.base) + u64::from(self.max_g) + 1;
        if next >= u64::from(BASE_LIMIT) {
            self.nodes.fill([0; 4]);
            self.base = 1;
        } else {
            self.base = next as u32;
        }
        self.max_g = 0;
    }

    /// The g of `id` if touched in this leg.
    #[inline]
    pub fn g(&self, id: u32) -> Option<u32> {
        let v = self.nodes[id as usize][0];
        (v >= self.base).then(|| v - self.base)
    }

    /// Sets g, parent move and interval of `id` (and clears its closed flag).
    #[inline]
    pub fn set(&mut self, id: u32, g: u32, mv: u8, sq: Sq) {
        let i = id as usize;
        let hot = self.base + g.min(BASE_LIMIT - 1);
        self.nodes[i] = [hot, u32::from(mv & 0x0F), sq.lo2.to_bits(), sq.hi2.to_bits()];
        self.max_g = self.max_g.max(g);
    }

    /// Marks `id` closed.
    #[inline]
    pub fn close(&mut self, id: u32) {
        self.nodes[id as usize][1] |= u32::from(CLOSED);
    }

    /// Whether `id` (touched in this leg) is closed.
    #[inline]
    pub fn is_closed(&self, id: u32) -> bool {
        self.nodes[id as usize][1] & u32::from(CLOSED) != 0
    }

    /// Parent move code of `id`.
    #[inline]
    pub fn mv(&self, id: u32) -> u8 {
        (self.nodes[id as usize][1] & 0x0F) as u8
    }

    /// Squared speed interval of `id`.
    #[inline]
    pub fn sq(&self, id: u32) -> Sq {
        let [_, _, lo, hi] = self.nodes[id as usize];
        Sq { lo2: f32::from_bits(lo), hi2: f32::from_bits(hi) }
    }

    /// Overwrites the interval of `id` (Algorithm 2).
    #[inline]
    pub fn set_sq(&mut self, id: u32, sq: Sq) {
        let n = &mut self.nodes[id as usize];
        n[2] = sq.lo2.to_bits();
        n[3] = sq.hi2.to_bits();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legs_forget_earlier_states() {
        let mut s = NodeStore::new(8);
        s.begin_leg();
        let sq = Sq { lo2: 0.0, hi2: 4.0 };
        s.set(3, 500, 2, sq);
        s.close(3);
        assert_eq!((s.g(3), s.mv(3), s.is_closed(3), s.sq(3)), (Some(500), 2, true, sq));
        assert_eq!(s.g(4), None);
        s.begin_leg();
        assert_eq!(s.g(3), None);
        s.set(3, 7, 1, sq);
        assert_eq!((s.g(3), s.is_closed(3)), (Some(7), false));
    }
}
