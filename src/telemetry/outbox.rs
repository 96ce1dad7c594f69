//! A bounded queue of messages waiting to leave one link, for a runtime whose socket cannot
//! keep up. Telemetry is droppable, replies and HEARTBEAT are not:
//!
//! * at most [`Outbox::capacity`] telemetry messages wait; a new one beyond that drops the
//!   oldest waiting telemetry message (the newest state is the useful one);
//! * replies (ACKs, PARAM_VALUE, MISSION_*, STATUSTEXT) and HEARTBEAT are never dropped to make
//!   room; they are bounded separately by [`Outbox::hard_limit`], past which a new one is
//!   refused (the caller logs it: that many unsent replies means the peer is not reading).
//!
//! Pure and generic over the message type, so it is tested without sockets.

use std::collections::VecDeque;

/// How a queued message may be treated under pressure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    /// A stream message: dropped first, oldest first.
    Telemetry,
    /// An answer to a peer (or a STATUSTEXT): never dropped to make room.
    Reply,
    /// HEARTBEAT: never dropped to make room.
    Heartbeat,
}

/// What [`Outbox::push`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pushed {
    /// Queued, nothing dropped.
    Queued,
    /// Queued; the oldest waiting telemetry message was dropped to make room.
    DroppedOldestTelemetry,
    /// Not queued: the queue already holds `hard_limit` messages that cannot be dropped.
    Refused,
}

/// The queue of one link.
#[derive(Debug, Clone)]
pub struct Outbox<T> {
    queue: VecDeque<(Class, T)>,
    telemetry: usize,
    capacity: usize,
    hard_limit: usize,
    dropped: u64,
}

impl<T> Outbox<T> {
    /// A queue holding at most `capacity` telemetry messages and `hard_limit` in all.
    pub fn new(capacity: usize, hard_limit: usize) -> Self {
        Self {
            queue: VecDeque::new(),
            telemetry: 0,
            capacity: capacity.max(1),
            hard_limit: hard_limit.max(capacity.max(1)),
            dropped: 0,
        }
    }

    /// Most telemetry messages that wait at once.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Most messages of any class that wait at once.
    pub fn hard_limit(&self) -> usize {
        self.hard_limit
    }

    /// Messages waiting.
    pub fn len(&self) -> usize {
        self.queue.len()
    }

    /// Whether nothing waits.
    pub fn is_empty(&self) -> bool {
        self.queue.is_empty()
    }

    /// Telemetry messages dropped so far (or refused for lack of room).
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Queues `msg`, dropping the oldest telemetry if the class's room is used up.
    pub fn push(&mut self, class: Class, msg: T) -> Pushed {
        let mut outcome = Pushed::Queued;
        let full = self.queue.len() >= self.hard_limit;
        if (class == Class::Telemetry && self.telemetry >= self.capacity) || full {
            if self.drop_oldest_telemetry() {
                outcome = Pushed::DroppedOldestTelemetry;
            } else if full || class == Class::Telemetry {
                self.dropped += 1;
                return Pushed::Refused;
            }
        }
        if class == Class::Telemetry {
            self.telemetry += 1;
        }
        self.queue.push_back((class, msg));
        outcome
    }

    /// The next message to send, in queue order.
    pub fn pop(&mut self) -> Option<(Class, T)> {
        let (c, m) = self.queue.pop_front()?;
        if c == Class::Telemetry {
            self.telemetry -= 1;
        }
        Some((c, m))
    }

    fn drop_oldest_telemetry(&mut self) -> bool {
        match self.queue.iter().position(|(c, _)| *c == Class::Telemetry) {
            Some(i) => {
                self.queue.remove(i);
                self.telemetry -= 1;
                self.dropped += 1;
                true
            }
            None => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn telemetry_drops_oldest_first_and_replies_are_kept() {
        let mut q = Outbox::new(3, 6);
        for i in 0..5 {
            q.push(Class::Telemetry, i);
        }
        assert_eq!(q.len(), 3);
        assert_eq!(q.dropped(), 2);
        assert_eq!(q.push(Class::Reply, 100), Pushed::Queued);
        assert_eq!(q.push(Class::Heartbeat, 200), Pushed::Queued);
        assert_eq!(q.push(Class::Reply, 101), Pushed::Queued);
        // Full: a reply makes room by dropping the oldest telemetry, never another reply.
        assert_eq!(q.push(Class::Reply, 102), Pushed::DroppedOldestTelemetry);
        let order: Vec<i32> = std::iter::from_fn(|| q.pop().map(|(_, m)| m)).collect();
        assert_eq!(order, vec![3, 4, 100, 200, 101, 102]);
    }

    #[test]
    fn a_queue_of_replies_refuses_past_the_hard_limit() {
        let mut q = Outbox::new(2, 3);
        for i in 0..3 {
            assert_eq!(q.push(Class::Reply, i), Pushed::Queued);
        }
        assert_eq!(q.push(Class::Reply, 9), Pushed::Refused);
        assert_eq!(q.push(Class::Telemetry, 9), Pushed::Refused);
        assert_eq!(q.len(), 3);
    }
}
