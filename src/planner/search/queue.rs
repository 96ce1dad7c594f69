//! The open list: a monotone bucket queue over integer f-values (one bucket per cost unit, a
//! ring of `2^k` buckets with an occupancy bitmap), whose current bucket is drained into a small
//! binary heap so that ties in f are broken by smaller g, then smaller state id.
//!
//! In "deep" mode (used when speed labels cannot refuse a move, so any tie order gives the
//! same costs) the current bucket is a LIFO stack instead: the most recently generated, hence
//! deepest, entry first, at O(1) per operation.
//!
//! Ordering by `(f, g, id)` makes the search deterministic and, with a consistent heuristic and
//! positive edge costs, expands every optimal parent of a state before the state itself, so the
//! speed label a state keeps does not depend on the heuristic (A* and Dijkstra agree).
//! An inconsistent heuristic (the paper's Vancouver distance) breaks the monotonicity a bucket
//! ring needs, so [`HeapQueue`] is a plain binary heap ordered by `(f, larger g, id)` for it
//! instead. The search is generic over [`OpenList`], so neither pays for the other's checks. Should a bucket-mode push fall below the current bucket anyway, it joins
//! the current bucket.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// No entry.
const NIL: u32 = u32::MAX;
/// The label word of an entry whose list does not carry labels.
pub const NO_LABEL: u32 = u32::MAX;
/// The handle of an entry that cannot be updated in place.
pub const NO_ENTRY: u32 = u32::MAX;

/// One bucket-list entry: `g << 32 | id`, the caller's label word, the next entry.
#[derive(Debug, Clone, Copy)]
struct Entry {
    key: u64,
    label: u32,
    next: u32,
}

/// An A* open list of `(f, g, state id)` entries.
pub trait OpenList {
    /// Empties the list; `f0` is the start's f, `deep` asks for last-in first-out ties.
    fn reset(&mut self, f0: u32, deep: bool);
    /// Queues state `id` with cost so far `g` and priority `f`, and a label word the list may
    /// carry back; returns a handle for [`OpenList::set_label`] ([`NO_ENTRY`] if none).
    fn push(&mut self, f: u32, g: u32, id: u32, label: u32) -> u32;
    /// Replaces the label word of the queued entry `handle` (from [`OpenList::push`], while
    /// that entry is still queued).
    fn set_label(&mut self, handle: u32, label: u32);
    /// The label word of the queued entry `handle` ([`NO_LABEL`] if not carried).
    fn label(&self, handle: u32) -> u32;
    /// Whether popped entries carry the labels pushed with them.
    fn carries_labels(&self) -> bool;
    /// Removes the first entry; returns `(g, id, label)`, the label [`NO_LABEL`] when the list
    /// did not carry it.
    fn pop(&mut self) -> Option<(u32, u32, u32)>;
}

/// A binary heap ordered by `(f, larger g first, id)` (for inconsistent heuristics, and the
/// baseline the benchmark compares the bucket queue against).
#[derive(Debug, Clone, Default)]
pub struct HeapQueue {
    heap: BinaryHeap<Reverse<(u32, u32, u32)>>,
}

impl OpenList for HeapQueue {
    fn reset(&mut self, _f0: u32, _deep: bool) {
        self.heap.clear();
    }
    #[inline]
    fn push(&mut self, f: u32, g: u32, id: u32, _label: u32) -> u32 {
        self.heap.push(Reverse((f, u32::MAX - g, id)));
        NO_ENTRY
    }
    fn set_label(&mut self, _handle: u32, _label: u32) {}
    fn label(&self, _handle: u32) -> u32 {
        NO_LABEL
    }
    fn carries_labels(&self) -> bool {
        false
    }
    #[inline]
    fn pop(&mut self) -> Option<(u32, u32, u32)> {
        self.heap.pop().map(|Reverse((_, ng, id))| (u32::MAX - ng, id, NO_LABEL))
    }
}

/// Bucket queue keyed by `(f, g, id)`.
///
/// The buckets are singly linked lists (newest entry first) in one entry pool, with one `u32`
/// head per bucket, instead of one `Vec` per bucket: a push touches the head and one pool slot
/// (reused last-freed first, so usually cached) instead of a vector header and a separate
/// buffer per bucket. In deep mode the current bucket's list *is* the LIFO stack.
#[derive(Debug, Clone)]
pub struct BucketQueue {
    heads: Vec<u32>,
    /// Entry pool.
    pool: Vec<Entry>,
    /// First free pool slot (free slots are linked through their `next`).
    free: u32,
    bits: Vec<u64>,
    mask: u32,
    cur_f: u32,
    cur: BinaryHeap<Reverse<u64>>,
    /// Deep mode: the current bucket (newest first).
    cur_list: u32,
    /// Number of non-empty ring buckets.
    in_ring: usize,
    deep: bool,
}

impl BucketQueue {
    /// A queue whose pushed f-values never exceed the current minimum by `span` or more.
    pub fn new(span: u32) -> Self {
        let size = (span.max(64) as usize + 1).next_power_of_two();
        BucketQueue {
            heads: vec![NIL; size],
            pool: Vec::new(),
            free: NIL,
            bits: vec![0; size.div_ceil(64)],
            mask: (size - 1) as u32,
            cur_f: 0,
            cur: BinaryHeap::new(),
            cur_list: NIL,
            in_ring: 0,
            deep: false,
        }
    }

    #[inline]
    fn pack(&self, g: u32, id: u32) -> u64 {
        (u64::from(g) << 32) | u64::from(id)
    }

    /// A pool slot holding `entry`.
    #[inline]
    fn alloc(&mut self, entry: Entry) -> u32 {
        match self.pool.get_mut(self.free as usize) {
            Some(slot) => {
                let e = self.free;
                self.free = slot.next;
                *slot = entry;
                e
            }
            None => {
                self.pool.push(entry);
                (self.pool.len() - 1) as u32
            }
        }
    }

    /// Empties the queue and sets the current f to `f0` (the start's f). Ties in f go to the
    /// smaller g, then smaller id (`deep = false`, canonical), or last-in first-out
    /// (`deep = true`, fewer expansions when many paths share the optimal cost).
    pub fn reset(&mut self, f0: u32, deep: bool) {
        self.deep = deep;
        if self.in_ring > 0 {
            for (w, word) in self.bits.iter_mut().enumerate() {
                let mut b = *word;
                while b != 0 {
                    self.heads[w * 64 + b.trailing_zeros() as usize] = NIL;
                    b &= b - 1;
                }
                *word = 0;
            }
        }
        self.in_ring = 0;
        self.pool.clear();
        self.free = NIL;
        self.cur.clear();
        self.cur_list = NIL;
        self.cur_f = f0;
    }

    /// Whether nothing is queued (tests; the search stops when `pop` returns `None`).
    #[cfg(test)]
    pub fn is_empty(&self) -> bool {
        self.cur.is_empty() && self.cur_list == NIL && self.in_ring == 0
    }

    /// Queues state `id` with cost so far `g` and priority `f`. In deep mode the entry
    /// carries `label` back out of [`BucketQueue::pop`], and the returned handle lets
    /// [`BucketQueue::set_label`] change it; otherwise the handle is [`NO_ENTRY`] (entries
    /// move into the current bucket's heap).
    #[inline(always)]
    pub fn push(&mut self, f: u32, g: u32, id: u32, label: u32) -> u32 {
        let k = self.pack(g, id);
        if f <= self.cur_f {
            if self.deep {
                self.cur_list = self.alloc(Entry { key: k, label, next: self.cur_list });
                return self.cur_list;
            }
            self.cur.push(Reverse(k));
            return NO_ENTRY;
        }
        let f = f.min(self.cur_f + self.mask);
        let b = (f & self.mask) as usize;
        let head = self.heads[b];
        if head == NIL {
            self.bits[b >> 6] |= 1u64 << (b & 63);
            self.in_ring += 1;
        }
        let e = self.alloc(Entry { key: k, label, next: head });
        self.heads[b] = e;
        if self.deep { e } else { NO_ENTRY }
    }

    /// Replaces the label of the queued deep-mode entry `handle`.
    #[inline]
    pub fn set_label(&mut self, handle: u32, label: u32) {
        if let Some(e) = self.pool.get_mut(handle as usize) {
            e.label = label;
        }
    }

    /// Removes the entry with the smallest `(f, g, id)`; returns `(g, id, label)`, the label
    /// [`NO_LABEL`] outside deep mode.
    #[inline]
    pub fn pop(&mut self) -> Option<(u32, u32, u32)> {
        loop {
            let top = if self.deep {
                self.pop_list()
            } else {
                self.cur.pop().map(|Reverse(k)| (k, NO_LABEL))
            };
            if let Some((k, label)) = top {
                return Some(((k >> 32) as u32, k as u32, label));
            }
            if self.in_ring == 0 {
                return None;
            }
            self.advance();
        }
    }

    /// Deep mode: the key and label of the newest entry of the current bucket, its slot freed.
    #[inline]
    fn pop_list(&mut self) -> Option<(u64, u32)> {
        let e = self.cur_list;
        let slot = self.pool.get_mut(e as usize)?;
        let Entry { key, label, next } = *slot;
        slot.next = self.free;
        self.free = e;
        self.cur_list = next;
        Some((key, label))
    }

    /// Moves to the next non-empty bucket and makes it the current one.
    fn advance(&mut self) {
        let size = self.mask as usize + 1;
        let start = ((self.cur_f + 1) & self.mask) as usize;
        let mut off = 0usize;
        while off < size {
            let b = (start + off) & self.mask as usize;
            let word = self.bits[b >> 6] >> (b & 63);
            if word != 0 {
                off += word.trailing_zeros() as usize;
                break;
            }
            off += 64 - (b & 63);
        }
        let b = (start + off) & self.mask as usize;
        self.cur_f = self.cur_f.wrapping_add(1 + off as u32);
        self.bits[b >> 6] &= !(1u64 << (b & 63));
        self.in_ring -= 1;
        let head = std::mem::replace(&mut self.heads[b], NIL);
        if self.deep {
            self.cur_list = head;
        } else {
            self.cur_list = head;
            while let Some((k, _)) = self.pop_list() {
                self.cur.push(Reverse(k));
            }
        }
    }
}

impl OpenList for BucketQueue {
    fn reset(&mut self, f0: u32, deep: bool) {
        BucketQueue::reset(self, f0, deep);
    }
    #[inline(always)]
    fn push(&mut self, f: u32, g: u32, id: u32, label: u32) -> u32 {
        BucketQueue::push(self, f, g, id, label)
    }
    #[inline]
    fn set_label(&mut self, handle: u32, label: u32) {
        BucketQueue::set_label(self, handle, label);
    }
    #[inline]
    fn label(&self, handle: u32) -> u32 {
        self.pool.get(handle as usize).map_or(NO_LABEL, |e| e.label)
    }
    fn carries_labels(&self) -> bool {
        self.deep
    }
    #[inline]
    fn pop(&mut self) -> Option<(u32, u32, u32)> {
        BucketQueue::pop(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pops_in_f_then_g_then_id_order() {
        let mut q = BucketQueue::new(1000);
        q.reset(10, false);
        q.push(15, 5, 1, 1);
        q.push(12, 9, 2, 2);
        q.push(12, 3, 7, 7);
        q.push(12, 3, 4, 4);
        q.push(700, 1, 9, 9);
        q.push(8, 8, 3, 3); // below the current f: joins the current bucket
        let popped: Vec<(u32, u32)> =
            std::iter::from_fn(|| q.pop()).map(|(_, i, l)| (i, l)).collect();
        let order: Vec<u32> = popped.iter().map(|&(id, _)| id).collect();
        assert_eq!(order, vec![3, 4, 7, 2, 1, 9]);
        assert!(popped.iter().all(|&(_, l)| l == NO_LABEL), "labels are carried in deep mode only");
        assert!(q.is_empty());
    }

    #[test]
    fn deep_mode_is_last_in_first_out_on_ties() {
        let mut q = BucketQueue::new(1000);
        q.reset(10, true);
        q.push(12, 3, 7, 70);
        q.push(12, 9, 2, 20);
        q.push(11, 1, 5, 50);
        assert_eq!(q.pop(), Some((1, 5, 50)));
        q.push(12, 4, 8, 80); // bucket 12 now holds 7, 2, 8 in insertion order
        let order: Vec<(u32, u32, u32)> = std::iter::from_fn(|| q.pop()).collect();
        assert_eq!(order, vec![(4, 8, 80), (9, 2, 20), (3, 7, 70)]);
    }

    #[test]
    fn heap_mode_prefers_deeper_entries_on_ties() {
        let mut q = HeapQueue::default();
        q.reset(0, false);
        q.push(20, 5, 1, 1);
        q.push(20, 9, 2, 2);
        q.push(10, 1, 3, 3);
        let order: Vec<u32> = std::iter::from_fn(|| q.pop()).map(|(_, id, _)| id).collect();
        assert_eq!(order, vec![3, 2, 1]);
    }

    #[test]
    fn wraps_around_the_ring() {
        let mut q = BucketQueue::new(100);
        q.reset(0, false);
        let mut f = 0u32;
        for i in 0..1000u32 {
            q.push(f + 90, i, i, i);
            let (_, id, _) = q.pop().expect("one entry");
            assert_eq!(id, i);
            f += 90;
        }
        assert!(q.is_empty());
    }
}
