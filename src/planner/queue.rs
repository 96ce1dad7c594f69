//! The open list: a monotone bucket queue over integer f-values (one bucket per cost unit, a
//! ring of `2^k` buckets with an occupancy bitmap), whose current bucket is drained into a small
//! binary heap so that ties in f are broken by smaller g, then smaller state id.
//!
//! Ordering by `(f, g, id)` makes the search deterministic and, with a consistent heuristic and
//! positive edge costs, expands every optimal parent of a state before the state itself, so the
//! speed label a state keeps does not depend on the heuristic (A* and Dijkstra agree).
//! Entries pushed with `f` below the current bucket (possible only with an inconsistent
//! heuristic) join the current bucket.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Bucket queue keyed by `(f, g, id)`.
#[derive(Debug, Clone)]
pub struct BucketQueue {
    ring: Vec<Vec<u64>>,
    bits: Vec<u64>,
    mask: u32,
    cur_f: u32,
    cur: BinaryHeap<Reverse<u64>>,
    in_ring: usize,
}

fn pack(g: u32, id: u32) -> u64 {
    (u64::from(g) << 32) | u64::from(id)
}

impl BucketQueue {
    /// A queue whose pushed f-values never exceed the current minimum by `span` or more.
    pub fn new(span: u32) -> Self {
        let size = (span.max(64) as usize + 1).next_power_of_two();
        BucketQueue {
            ring: vec![Vec::new(); size],
            bits: vec![0; size.div_ceil(64)],
            mask: (size - 1) as u32,
            cur_f: 0,
            cur: BinaryHeap::new(),
            in_ring: 0,
        }
    }

    /// Empties the queue and sets the current f to `f0` (the start's f).
    pub fn reset(&mut self, f0: u32) {
        if self.in_ring > 0 {
            for (w, word) in self.bits.iter_mut().enumerate() {
                let mut b = *word;
                while b != 0 {
                    self.ring[w * 64 + b.trailing_zeros() as usize].clear();
                    b &= b - 1;
                }
                *word = 0;
            }
        }
        self.in_ring = 0;
        self.cur.clear();
        self.cur_f = f0;
    }

    /// Whether nothing is queued.
    pub fn is_empty(&self) -> bool {
        self.cur.is_empty() && self.in_ring == 0
    }

    /// Queues state `id` with cost so far `g` and priority `f`.
    #[inline]
    pub fn push(&mut self, f: u32, g: u32, id: u32) {
        if f <= self.cur_f {
            self.cur.push(Reverse(pack(g, id)));
            return;
        }
        let f = f.min(self.cur_f + self.mask);
        let b = (f & self.mask) as usize;
        if self.ring[b].is_empty() {
            self.bits[b >> 6] |= 1u64 << (b & 63);
        }
        self.ring[b].push(pack(g, id));
        self.in_ring += 1;
    }

    /// Removes the entry with the smallest `(f, g, id)`; returns `(g, id)`.
    #[inline]
    pub fn pop(&mut self) -> Option<(u32, u32)> {
        loop {
            if let Some(Reverse(k)) = self.cur.pop() {
                return Some(((k >> 32) as u32, k as u32));
            }
            if self.in_ring == 0 {
                return None;
            }
            self.advance();
        }
    }

    /// Moves to the next non-empty bucket and drains it into the current heap.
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
        let bucket = &mut self.ring[b];
        self.in_ring -= bucket.len();
        self.cur.extend(bucket.drain(..).map(Reverse));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pops_in_f_then_g_then_id_order() {
        let mut q = BucketQueue::new(1000);
        q.reset(10);
        q.push(15, 5, 1);
        q.push(12, 9, 2);
        q.push(12, 3, 7);
        q.push(12, 3, 4);
        q.push(700, 1, 9);
        q.push(8, 8, 3); // below the current f: joins the current bucket
        let order: Vec<u32> = std::iter::from_fn(|| q.pop()).map(|(_, id)| id).collect();
        assert_eq!(order, vec![3, 4, 7, 2, 1, 9]);
        assert!(q.is_empty());
    }

    #[test]
    fn wraps_around_the_ring() {
        let mut q = BucketQueue::new(100);
        q.reset(0);
        let mut f = 0u32;
        for i in 0..1000u32 {
            q.push(f + 90, i, i);
            let (_, id) = q.pop().expect("one entry");
            assert_eq!(id, i);
            f += 90;
        }
        assert!(q.is_empty());
    }
}
