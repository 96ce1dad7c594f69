//! Per-state search memory, reused across legs without clearing, indexed by the dense state
//! id (`block · 16 + heading`, see `search::State::id`; a block holds the 12 heading states of
//! one anchor cell and level):
//!
//! * the **hot** array, one aligned 64-byte line per block, one `u32` per heading: bit 31 is
//!   the closed flag, bit 30 the relabelled flag (the label changed at equal g after the state
//!   was queued and the queue entry could not be updated), bits 0–29 hold `base + g` for states
//!   touched in the current leg. `base` grows by more than the largest g of each leg, so any
//!   older value is below it and reads as "untouched": this generation counter replaces
//!   clearing. The g values of all same-level successors of a state, which share one anchor
//!   block, are read with one miss. Words 12–14 hold the 12 parent move codes, a byte each.
//! * the **entry** array, 12 `u32` per block: the handle of each state's queue entry, so an
//!   equal-g relabel can update the label the entry carries.
//! * the **interval** array, 12 `u64` per block: the squared speed intervals (f32 bits), used
//!   only by legs whose queue entries do not carry the labels ([`NodeStore::begin_leg`] with
//!   `track`). In the deep search the entry carries a label's maximum (its minimum is 0), and
//!   the path's intervals are replayed from its moves.
//!
//! All arrays are allocated zeroed, so pages the search never touches are never mapped: a
//! deep leg touches 112 bytes per block it reaches, a tracking leg 208.

use crate::planner::hex::HEADINGS;
use crate::planner::moves::Sq;

const CLOSED: u32 = 1 << 31;
const RELABELLED: u32 = 1 << 30;
/// `base + g` stays below this (bits 30 and 31 are flags).
const BASE_LIMIT: u32 = 1 << 30;
/// A leg starting with `base` above this clears the array first, so every leg has at least
/// 2^29 cost units of g range (53 687 cell spacings).
const BASE_RESET: u32 = 1 << 29;
/// Slots per block in the id space (12 headings rounded up to a power of two).
pub const SLOTS: u32 = 16;
/// Words per 64-byte cache line: the hot words of one block.
pub const LINE_SLOTS: usize = 64 / 4;

/// Index of `id` (a heading slot, 0–11) in the entry and interval arrays: 12 per block, no
/// gaps.
#[inline]
fn sq_ix(id: u32) -> usize {
    (id >> 4) as usize * HEADINGS + (id & 15) as usize
}

/// The node arrays.
#[derive(Debug)]
pub struct NodeStore {
    /// The hot lines, block 0 at `words[start]`.
    words: Vec<u32>,
    /// Index of block 0 in `words` (aligns blocks to cache lines).
    start: usize,
    /// Squared intervals ([`Sq::to_word`]), 12 per block (see [`sq_ix`]), used by tracking
    /// legs only.
    sqs: Vec<u64>,
    /// Queue-entry handles, 12 per block (see [`sq_ix`]).
    entries: Vec<u32>,
    track: bool,
    base: u32,
    max_g: u32,
}

impl NodeStore {
    /// Arrays for ids `0..n` (`n` a multiple of [`SLOTS`]).
    pub fn new(n: usize) -> Self {
        let words = vec![0u32; n / SLOTS as usize * LINE_SLOTS + LINE_SLOTS];
        // Pointer-to-integer cast only to find the alignment; nothing is dereferenced.
        let misalign = (words.as_ptr() as usize / 4) % LINE_SLOTS;
        let start = (LINE_SLOTS - misalign) % LINE_SLOTS;
        let sqs = vec![0; n / SLOTS as usize * HEADINGS];
        let entries = vec![0; n / SLOTS as usize * HEADINGS];
        NodeStore { words, start, sqs, entries, track: true, base: 1, max_g: 0 }
    }

    /// Starts a new leg: every state becomes untouched. With `track`, the leg stores every
    /// state's interval ([`NodeStore::sq`]); without, only g, moves and entry handles.
    pub fn begin_leg(&mut self, track: bool) {
        let next = u64::from(self.base) + u64::from(self.max_g) + 1;
        if next >= u64::from(BASE_RESET) {
            self.words.fill(0);
            self.base = 1;
        } else {
            self.base = next as u32;
        }
        self.max_g = 0;
        self.track = track;
    }

    /// Whether this leg stores intervals.
    #[inline]
    pub fn tracks_intervals(&self) -> bool {
        self.track
    }

    /// Index of the hot word of `id` (a block's 16 slots are one line).
    #[inline]
    fn ix(&self, id: u32) -> usize {
        self.start + id as usize
    }

    /// The g of `id` if touched in this leg (tests; the search unpacks hot words itself).
    #[cfg(test)]
    pub fn g(&self, id: u32) -> Option<u32> {
        self.g_closed(id).map(|(g, _)| g)
    }

    /// The g of `id` and whether it is closed, if touched in this leg (tests).
    #[cfg(test)]
    pub fn g_closed(&self, id: u32) -> Option<(u32, bool)> {
        self.unpack(self.hot_word(id))
    }

    /// The raw hot word of `id` (decode with [`NodeStore::unpack`]); lets a caller load
    /// several words before using any.
    #[inline]
    pub fn hot_word(&self, id: u32) -> u32 {
        self.words[self.ix(id)]
    }

    /// The raw hot words of the block starting at id `block` (one cache line; words 12–14
    /// hold move codes, not states).
    #[inline]
    pub fn block_words(&self, block: u32) -> [u32; LINE_SLOTS] {
        let i = self.ix(block);
        let mut line = [0u32; LINE_SLOTS];
        line.copy_from_slice(&self.words[i..i + LINE_SLOTS]);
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

    /// The queue-entry handle stored for `id`.
    #[inline]
    pub fn entry(&self, id: u32) -> u32 {
        self.entries[sq_ix(id)]
    }

    /// Index of the word holding the move code of `id` (a heading slot, 0–11), and the
    /// code's shift in it.
    #[inline]
    fn mv_ix(&self, id: u32) -> (usize, u32) {
        let h = (id & 15) as usize;
        (self.ix(id) - h + 12 + h / 4, (h % 4) as u32 * 8)
    }

    /// Sets the label of `id` at unchanged g, after it was queued: parent move and interval.
    /// Returns the handle of its queue entry, to update the label the entry carries; without
    /// one (`NO_ENTRY` at [`NodeStore::set`]) the state is flagged relabelled instead.
    #[inline]
    pub fn relabel(&mut self, id: u32, g: u32, mv: u8, sq: Sq) -> Option<u32> {
        let entry = self.entry(id);
        self.set(id, g, mv, sq, entry);
        if entry == u32::MAX {
            let i = self.ix(id);
            self.words[i] |= RELABELLED;
            return None;
        }
        Some(entry)
    }

    /// Sets g, parent move, interval (when tracked) and queue-entry handle of `id`, and
    /// clears its flags.
    #[inline]
    pub fn set(&mut self, id: u32, g: u32, mv: u8, sq: Sq, entry: u32) {
        let i = self.ix(id);
        self.words[i] = self.base + g.min(BASE_LIMIT - 1 - self.base);
        self.entries[sq_ix(id)] = entry;
        let (m, shift) = self.mv_ix(id);
        let w = &mut self.words[m];
        *w = (*w & !(0xFF << shift)) | (u32::from(mv) << shift);
        if self.track {
            self.set_sq(id, sq);
        }
        self.max_g = self.max_g.max(g);
    }

    /// Marks `id` closed.
    #[inline]
    pub fn close(&mut self, id: u32) {
        let i = self.ix(id);
        self.words[i] |= CLOSED;
    }

    /// Whether `id` (touched in this leg) is closed (tests).
    #[cfg(test)]
    pub fn is_closed(&self, id: u32) -> bool {
        self.hot_word(id) & CLOSED != 0
    }

    /// Parent move code of `id`.
    #[inline]
    pub fn mv(&self, id: u32) -> u8 {
        let (m, shift) = self.mv_ix(id);
        (self.words[m] >> shift) as u8
    }

    /// Squared speed interval of `id` (tracking legs only).
    #[inline]
    pub fn sq(&self, id: u32) -> Sq {
        debug_assert!(self.track, "intervals are stored in tracking legs only");
        Sq::from_word(self.sqs.get(sq_ix(id)).copied().unwrap_or(0))
    }

    /// Overwrites the interval of `id` (tracking legs; Algorithm 2).
    #[inline]
    pub fn set_sq(&mut self, id: u32, sq: Sq) {
        if let Some(w) = self.sqs.get_mut(sq_ix(id)) {
            *w = sq.to_word();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legs_forget_earlier_states() {
        let mut s = NodeStore::new(32);
        s.begin_leg(true);
        let sq = Sq { lo2: 0.0, hi2: 4.0 };
        s.set(3, 500, 2, sq, 0);
        s.close(3);
        assert_eq!((s.g(3), s.mv(3), s.is_closed(3), s.sq(3)), (Some(500), 2, true, sq));
        assert_eq!(s.g(4), None);
        s.begin_leg(true);
        assert_eq!(s.g(3), None);
        s.set(3, 7, 1, sq, 0);
        assert_eq!((s.g(3), s.is_closed(3)), (Some(7), false));
    }

    #[test]
    fn untracked_legs_keep_g_moves_and_entries() {
        let mut s = NodeStore::new(64);
        s.begin_leg(false);
        assert!(!s.tracks_intervals());
        for (id, mv) in [(16u32, 1u8), (17, 8), (26, 6), (27, 15)] {
            s.set(id, 100 + id, mv, Sq { lo2: 0.0, hi2: 1.0 }, 1000 + id);
        }
        for (id, mv) in [(16u32, 1u8), (17, 8), (26, 6), (27, 15)] {
            assert_eq!((s.g(id), s.mv(id), s.entry(id)), (Some(100 + id), mv, 1000 + id));
        }
        assert_eq!(s.relabel(17, 117, 2, Sq { lo2: 0.0, hi2: 2.0 }), Some(1017));
        assert_eq!((s.mv(17), s.mv(16), s.mv(27)), (2, 1, 15), "move codes share words");
    }

    #[test]
    fn relabel_keeps_g_and_returns_the_entry_or_flags_the_state() {
        let mut s = NodeStore::new(32);
        s.begin_leg(true);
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
