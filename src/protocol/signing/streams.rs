//! The replay table: the last accepted timestamp of each signed stream, bounded.
//!
//! A stream is (system id, component id, link id) of the sender, as the spec defines it. Only
//! frames whose signature verified are recorded, so a peer without the key cannot add entries;
//! the bound protects against a key holder (or a bug) inventing streams. When full, the stream
//! accepted least recently is forgotten first ("oldest" = smallest acceptance sequence number,
//! a counter this table owns, so the choice is deterministic and independent of peers' clocks).
//! A forgotten stream that comes back is a new stream again (accepted only within one minute of
//! the vehicle's own timestamp).

use super::timestamp::SignTimestamp;
use std::collections::BTreeMap;

/// Streams remembered by default (legitimate setups use a handful).
pub const DEFAULT_STREAM_CAPACITY: usize = 256;

/// One signed stream: the sender's (system id, component id, link id).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct StreamKey {
    /// Sender system id.
    pub system_id: u8,
    /// Sender component id.
    pub component_id: u8,
    /// Link id in the sender's signature.
    pub link_id: u8,
}

/// What the table says about a timestamp on a stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StreamCheck {
    /// A known stream and a newer timestamp.
    Newer,
    /// A known stream and a timestamp not newer than its last accepted one.
    Replay,
    /// A stream the table does not know.
    New,
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    last: SignTimestamp,
    seq: u64,
}

/// Last accepted timestamp per stream, at most `capacity` streams.
#[derive(Debug, Clone)]
pub struct StreamTable {
    capacity: usize,
    by_key: BTreeMap<StreamKey, Entry>,
    by_age: BTreeMap<u64, StreamKey>,
    next_seq: u64,
}

impl Default for StreamTable {
    fn default() -> Self {
        Self::with_capacity(DEFAULT_STREAM_CAPACITY)
    }
}

impl StreamTable {
    /// A table remembering at most `capacity` streams (at least 1).
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            capacity: capacity.max(1),
            by_key: BTreeMap::new(),
            by_age: BTreeMap::new(),
            next_seq: 0,
        }
    }

    /// How `timestamp` compares with `stream`'s last accepted one.
    pub fn check(&self, stream: StreamKey, timestamp: SignTimestamp) -> StreamCheck {
        match self.by_key.get(&stream) {
            None => StreamCheck::New,
            Some(e) if timestamp > e.last => StreamCheck::Newer,
            Some(_) => StreamCheck::Replay,
        }
    }

    /// Records an accepted frame; forgets the least recently accepted stream when full.
    pub fn accept(&mut self, stream: StreamKey, timestamp: SignTimestamp) {
        let seq = self.next_seq;
        self.next_seq += 1;
        if let Some(e) = self.by_key.get_mut(&stream) {
            self.by_age.remove(&e.seq);
            e.last = e.last.max(timestamp);
            e.seq = seq;
        } else {
            if self.by_key.len() >= self.capacity
                && let Some((_, oldest)) = self.by_age.pop_first()
            {
                self.by_key.remove(&oldest);
            }
            self.by_key.insert(stream, Entry { last: timestamp, seq });
        }
        self.by_age.insert(seq, stream);
    }

    /// Streams remembered now (never more than [`StreamTable::capacity`]).
    pub fn len(&self) -> usize {
        self.by_key.len()
    }

    /// Whether no stream is remembered.
    pub fn is_empty(&self) -> bool {
        self.by_key.is_empty()
    }

    /// The bound.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Every remembered stream with its last accepted timestamp, least recently accepted
    /// first: what the shell persists so a restart does not forget the replay rule.
    pub fn entries(&self) -> Vec<(StreamKey, SignTimestamp)> {
        self.by_age.values().filter_map(|k| self.by_key.get(k).map(|e| (*k, e.last))).collect()
    }

    /// A table of `capacity` holding `entries` (as [`StreamTable::entries`] lists them; when
    /// there are more than `capacity`, the first ones are forgotten).
    pub fn restore(capacity: usize, entries: &[(StreamKey, SignTimestamp)]) -> Self {
        let mut t = Self::with_capacity(capacity);
        for (k, ts) in entries {
            t.accept(*k, *ts);
        }
        t
    }

    /// The last accepted timestamp of `stream`, if remembered.
    pub fn last(&self, stream: StreamKey) -> Option<SignTimestamp> {
        self.by_key.get(&stream).map(|e| e.last)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(n: u8) -> StreamKey {
        StreamKey { system_id: n, component_id: 1, link_id: 0 }
    }

    #[test]
    fn replay_rule_and_least_recently_accepted_eviction() {
        let mut t = StreamTable::with_capacity(2);
        let ts = SignTimestamp::new;
        assert_eq!(t.check(key(1), ts(5)), StreamCheck::New);
        t.accept(key(1), ts(5));
        assert_eq!(t.check(key(1), ts(5)), StreamCheck::Replay);
        assert_eq!(t.check(key(1), ts(6)), StreamCheck::Newer);
        t.accept(key(2), ts(9));
        t.accept(key(1), ts(6)); // stream 1 is now the most recent
        t.accept(key(3), ts(1)); // evicts stream 2
        assert_eq!(t.len(), 2);
        assert_eq!(t.last(key(2)), None);
        assert_eq!(t.last(key(1)), Some(ts(6)));
        assert_eq!(t.last(key(3)), Some(ts(1)));
    }
}
