//! Per-state search memory, reused across legs without clearing, in two flat arrays indexed by
//! the dense state id (`block · 16 + heading`, see `search::State::id`):
//!
//! * the **hot** array, one `u32` per state: bit 31 is the closed flag, bit 30 the
//!   relabelled flag (the label changed at equal g after the state was queued, so a label
//!   carried in its queue entry is stale), bits 0–29 hold `base + g` for states touched in the
//!   current leg. `base` grows by more than the largest g
//!   of each leg, so any older value is below it and reads as "untouched": this generation
//!   counter replaces clearing. A block of 16 slots (12 headings, 4 unused) is one aligned
//!   64-byte cache line, so the g values of all same-level successors of a state, which share
//!   one anchor block, are read with one cache miss.
//! * the **cold** array, 12 bytes per state (12 per block, no padding): the parent move code
//!   with the handle of the state's queue entry above it (so an equal-g relabel can update the
//!   label the entry carries), and the squared speed interval (f32 bits). It is written when a state is (re)labelled and
//!   read when it is expanded or tied.
//!
//! Both are allocated zeroed, so pages the search never touches are never mapped.

use super::moves::Sq;

const CLOSED: u32 = 1 << 31;
const RELABELLED: u32 = 1 << 30;
/// `base + g` stays below this (bits 30 and 31 are flags).
const BASE_LIMIT: u32 = 1 << 30;
/// A leg starting with `base` above this clears the array first, so every leg has at least
/// 2^29 cost units of g range (53 687 cell spacings).
const BASE_RESET: u32 = 1 << 29;
/// Queue-entry handles at or above this are not stored (28 bits above the move code).
const ENTRY_LIMIT: u32 = (1 << 28) - 1;
/// Slots per block in the id space (12 headings rounded up to a power of two).
pub const SLOTS: u32 = 16;
/// Hot slots per 64-byte cache line.
const LINE_SLOTS: usize = 64 / 4;

/// The node arrays.
#[derive(Debug)]
pub struct NodeStore {
    hot: Vec<u32>,
    /// Index of id 0 in `hot` (aligns blocks to cache lines).
    hot0: usize,
    cold: Vec<[u32; 3]>,
    base: u32,
    max_g: u32,
}

/// Index of `id` in the cold array (12 states per block).
#[inline]
fn cold_ix(id: u32) -> usize {
    (id >> 4) as usize * 12 + (id & 15) as usize
}

impl NodeStore {
    /// Arrays for ids `0..n` (`n` a multiple of [`SLOTS`]).
    pub fn new(n: usize) -> Self {
        let hot = vec![0u32; n + LINE_SLOTS];
        // Pointer-to-integer cast only to find the alignment; nothing is dereferenced.
        let misalign = (hot.as_ptr() as usize / 4) % LINE_SLOTS;
        let hot0 = (LINE_SLOTS - misalign) % LINE_SLOTS;
        let cold = vec![[0u32; 3]; n / SLOTS as usize * 12];
        NodeStore { hot, hot0, cold, base: 1, max_g: 0 }
    }

    /// Starts a new leg: every state becomes untouched.
    pub fn begin_leg(&mut self) {
        let next = u64::from(self.base) + u64::from(self.max_g) + 1;
        if next >= u64::from(BASE_RESET) {
            self.hot.fill(0);
            self.base = 1;
        } else {
            self.base = next as u32;
        }
        self.max_g = 0;
    }

    #[inline]
    fn hot(&self, id: u32) -> u32 {
        self.hot[self.hot0 + id as usize]
    }

    /// The g of `id` if touched in this leg.
    #[inline]
    pub fn g(&self, id: u32) -> Option<u32> {
        self.g_closed(id).map(|(g, _)| g)
    }

    /// The g of `id` and whether it is closed, if touched in this leg.
    #[inline]
    pub fn g_closed(&self, id: u32) -> Option<(u32, bool)> {
        self.unpack(self.hot(id))
    }

    /// The raw hot word of `id` (decode with [`NodeStore::unpack`]); lets a caller load
    /// several words before using any.
    #[inline]
    pub fn hot_word(&self, id: u32) -> u32 {
        self.hot(id)
    }

    /// The raw hot words of the 16 slots of the block starting at `block` (one cache line).
    #[inline]
    pub fn block_words(&self, block: u32) -> [u32; LINE_SLOTS] {
        let i = self.hot0 + block as usize;
        let mut line = [0u32; LINE_SLOTS];
        line.copy_from_slice(&self.hot[i..i + LINE_SLOTS]);
        line
    }

    /// Whether a state with hot word `v` is touched in this leg with a g below `g` (so
    /// reaching it at cost `g` is no improvement). Untouched words wrap to at least
    /// 2^32 − 2^29 > any g.
    #[inline(always)]
    pub fn worse(&self, v: u32, g: u32) -> bool {
        g > (v & !(CLOSED | RELABELLED)).wrapping_sub(self.base)
    }

    /// A hot word as `(g, closed)`, `None` when untouched in this leg.
    #[inline]
    pub fn unpack(&self, v: u32) -> Option<(u32, bool)> {
        let gb = v & !(CLOSED | RELABELLED);
        (gb >= self.base).then(|| (gb - self.base, v & CLOSED != 0))
    }

    /// Whether hot word `v` says the label changed after the state was queued.
    #[inline]
    pub fn relabelled(v: u32) -> bool {
        v & RELABELLED != 0
    }

    /// Sets the label of `id` at unchanged g, after it was queued: parent move and interval.
    /// Returns the handle of its queue entry, to update the label the entry carries; without
    /// one (`NO_ENTRY` at [`NodeStore::set`], or too large to store) the state is flagged
    /// relabelled instead.
    #[inline]
    pub fn relabel(&mut self, id: u32, g: u32, mv: u8, sq: Sq) -> Option<u32> {
        let entry = self.cold[cold_ix(id)][0] >> 4;
        self.set(id, g, mv, sq, entry);
        let i = self.hot0 + id as usize;
        if entry >= ENTRY_LIMIT {
            self.hot[i] |= RELABELLED;
            return None;
        }
        Some(entry)
    }

    /// Sets g, parent move, interval and queue-entry handle of `id` (and clears its flags).
    #[inline]
    pub fn set(&mut self, id: u32, g: u32, mv: u8, sq: Sq, entry: u32) {
        let hot = self.base + g.min(BASE_LIMIT - 1 - self.base);
        let i = self.hot0 + id as usize;
        self.hot[i] = hot;
        let word = (entry.min(ENTRY_LIMIT) << 4) | u32::from(mv & 0x0F);
        self.cold[cold_ix(id)] = [word, sq.lo2.to_bits(), sq.hi2.to_bits()];
        self.max_g = self.max_g.max(g);
    }

    /// Marks `id` closed.
    #[inline]
    pub fn close(&mut self, id: u32) {
        let i = self.hot0 + id as usize;
        self.hot[i] |= CLOSED;
    }

    /// Whether `id` (touched in this leg) is closed.
    #[inline]
    pub fn is_closed(&self, id: u32) -> bool {
        self.hot(id) & CLOSED != 0
    }

    /// Parent move code of `id`.
    #[inline]
    pub fn mv(&self, id: u32) -> u8 {
        (self.cold[cold_ix(id)][0] & 0x0F) as u8
    }

    /// Squared speed interval of `id`.
    #[inline]
    pub fn sq(&self, id: u32) -> Sq {
        let [_, lo, hi] = self.cold[cold_ix(id)];
        Sq { lo2: f32::from_bits(lo), hi2: f32::from_bits(hi) }
    }

    /// Overwrites the interval of `id` (Algorithm 2).
    #[inline]
    pub fn set_sq(&mut self, id: u32, sq: Sq) {
        let n = &mut self.cold[cold_ix(id)];
        n[1] = sq.lo2.to_bits();
        n[2] = sq.hi2.to_bits();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legs_forget_earlier_states() {
        let mut s = NodeStore::new(32);
        s.begin_leg();
        let sq = Sq { lo2: 0.0, hi2: 4.0 };
        s.set(3, 500, 2, sq, 0);
        s.close(3);
        assert_eq!((s.g(3), s.mv(3), s.is_closed(3), s.sq(3)), (Some(500), 2, true, sq));
        assert_eq!(s.g(4), None);
        s.begin_leg();
        assert_eq!(s.g(3), None);
        s.set(3, 7, 1, sq, 0);
        assert_eq!((s.g(3), s.is_closed(3)), (Some(7), false));
    }

    #[test]
    fn relabel_keeps_g_and_returns_the_entry_or_flags_the_state() {
        let mut s = NodeStore::new(32);
        s.begin_leg();
        s.set(5, 40, 0, Sq { lo2: 0.0, hi2: 4.0 }, 77);
        let better = Sq { lo2: 0.0, hi2: 9.0 };
        assert_eq!(s.relabel(5, 40, 3, better), Some(77));
        assert!(!NodeStore::relabelled(s.hot_word(5)));
        assert_eq!((s.g_closed(5), s.mv(5), s.sq(5)), (Some((40, false)), 3, better));
        // No entry handle (or one too large to store): the state is flagged instead.
        s.set(6, 40, 0, Sq { lo2: 0.0, hi2: 4.0 }, u32::MAX);
        assert_eq!(s.relabel(6, 40, 2, better), None);
        assert!(NodeStore::relabelled(s.hot_word(6)));
        assert_eq!((s.g(6), s.mv(6)), (Some(40), 2));
        s.set(6, 30, 1, better, 3);
        assert!(!NodeStore::relabelled(s.hot_word(6)));
        assert_eq!(s.g(6), Some(30));
    }
}
