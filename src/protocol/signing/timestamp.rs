//! Signing timestamps: 48-bit counts of 10 µs since 2015-01-01 00:00 UTC, and the vehicle's own
//! timestamp, which never goes backwards (not across restarts either).
//!
//! The core never reads a clock: the shell converts the wall clock with
//! [`SignTimestamp::from_unix_us`] and passes it in.

/// Seconds from the Unix epoch to 2015-01-01 00:00 UTC, the signing epoch.
pub const SIGNING_EPOCH_UNIX_S: u64 = 1_420_070_400;
/// The largest timestamp 48 bits hold (year 2104).
pub const MAX_TIMESTAMP: u64 = (1 << 48) - 1;
/// One minute in timestamp units (10 µs): how far behind the vehicle's own timestamp a new
/// stream may start.
pub const ONE_MINUTE: u64 = 6_000_000;

/// A signing timestamp in 10 µs units since 2015-01-01 00:00 UTC (48 bits used).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct SignTimestamp(u64);

impl SignTimestamp {
    /// The timestamp `units_10us` (saturated to 48 bits).
    pub const fn new(units_10us: u64) -> Self {
        Self(if units_10us > MAX_TIMESTAMP { MAX_TIMESTAMP } else { units_10us })
    }

    /// From microseconds since the Unix epoch; 0 before 2015.
    pub fn from_unix_us(unix_us: u64) -> Self {
        Self::new(unix_us.saturating_sub(SIGNING_EPOCH_UNIX_S * 1_000_000) / 10)
    }

    /// The count of 10 µs units.
    pub fn units_10us(self) -> u64 {
        self.0
    }

    /// The 6 little-endian bytes of the signature trailer.
    pub fn to_le_bytes(self) -> [u8; 6] {
        let b = self.0.to_le_bytes();
        [b[0], b[1], b[2], b[3], b[4], b[5]]
    }

    /// Reads the 6 little-endian bytes of a signature trailer.
    pub fn from_le_bytes(b: [u8; 6]) -> Self {
        Self(u64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], 0, 0]))
    }
}

/// The vehicle's own signing timestamp: every frame it signs carries a larger one than the last,
/// whatever the wall clock does. It also moves up to the timestamp of each correctly signed frame
/// it accepts (the spec's rule), so a peer whose clock is ahead never sees it go backwards.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OwnTimestamp {
    last: u64,
}

impl OwnTimestamp {
    /// A vehicle that never signed anything (first boot).
    pub fn new() -> Self {
        Self::default()
    }

    /// Continues from a value saved by [`OwnTimestamp::to_persisted`] (restart).
    pub fn from_persisted(saved: u64) -> Self {
        Self { last: saved.min(MAX_TIMESTAMP) }
    }

    /// What the shell stores (e.g. every 10 s and at exit; the spec asks for at least once a
    /// minute). After a restart the next timestamp is `max(wall clock, stored + 1)`.
    pub fn to_persisted(&self) -> u64 {
        self.last
    }

    /// The timestamp of the next signed frame: `max(wall, last + 1)`.
    pub fn next(&mut self, wall: SignTimestamp) -> SignTimestamp {
        self.last = wall.0.max(self.last.saturating_add(1)).min(MAX_TIMESTAMP);
        SignTimestamp(self.last)
    }

    /// The vehicle's current timestamp for the new-stream rule: `max(wall, last)`.
    pub fn current(&self, wall: SignTimestamp) -> SignTimestamp {
        SignTimestamp(wall.0.max(self.last))
    }

    /// Moves up to `seen` (a correctly signed frame's timestamp, or SETUP_SIGNING's initial one).
    pub fn observe(&mut self, seen: SignTimestamp) {
        self.last = self.last.max(seen.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unix_conversion_and_bytes() {
        assert_eq!(
            SignTimestamp::from_unix_us(SIGNING_EPOCH_UNIX_S * 1_000_000 + 25).units_10us(),
            2
        );
        assert_eq!(SignTimestamp::from_unix_us(5).units_10us(), 0);
        let t = SignTimestamp::new(0x0102_0304_0506);
        assert_eq!(t.to_le_bytes(), [6, 5, 4, 3, 2, 1]);
        assert_eq!(SignTimestamp::from_le_bytes(t.to_le_bytes()), t);
        assert_eq!(SignTimestamp::new(u64::MAX).units_10us(), MAX_TIMESTAMP);
    }

    #[test]
    fn next_is_strictly_increasing_even_when_the_wall_clock_stalls_or_jumps_back() {
        let mut own = OwnTimestamp::new();
        let a = own.next(SignTimestamp::new(1_000));
        let b = own.next(SignTimestamp::new(1_000));
        let c = own.next(SignTimestamp::new(10));
        assert!(a < b && b < c, "{a:?} {b:?} {c:?}");
        own.observe(SignTimestamp::new(5_000));
        assert_eq!(own.next(SignTimestamp::new(10)).units_10us(), 5_001);
    }
}
