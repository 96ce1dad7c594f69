//! The limits on what one link streams, after PX4 (which caps every link by a data-rate budget
//! and streams each message at most at its configured rate):
//!
//! * **HEARTBEAT** is sent at exactly 1 Hz on every link. SET_MESSAGE_INTERVAL for it is
//!   refused ([`IntervalError::HeartbeatFixed`], the command answers DENIED), whatever the
//!   interval (0, −1, 1 s or 10⁹ µs); REQUEST_DATA_STREAM never touches it.
//! * **Per-message floor** ([`min_interval`]): a requested interval shorter than the floor is
//!   raised to it (the request is still ACCEPTED, and MESSAGE_INTERVAL reports the interval in
//!   force). State streams (ATTITUDE, ATTITUDE_QUATERNION, GLOBAL_POSITION_INT,
//!   LOCAL_POSITION_NED, GPS_RAW_INT, VFR_HUD, POSITION_TARGET_*) have a floor of [`FAST_FLOOR`] = 10 ms (100 Hz,
//!   PX4's ONBOARD ATTITUDE rate); status streams (SYS_STATUS, EXTENDED_SYS_STATE,
//!   MISSION_CURRENT, HOME_POSITION, BATTERY_STATUS) [`STATUS_FLOOR`] = 100 ms (10 Hz). So a
//!   SET_MESSAGE_INTERVAL of 1 µs or a REQUEST_DATA_STREAM at 65535 Hz asks for at most 100 Hz.
//! * **Per-link budget** ([`Budget`]): at most [`BUDGET_PER_S`] = 500 messages per simulated
//!   second leave one link, with bursts of up to [`BUDGET_BURST`] = 50 (a token bucket refilled
//!   at 500/s that holds at most 50), so any one simulated second carries at most 550 messages
//!   (the ONBOARD defaults need 263/s, 283/s in Offboard; NORMAL 45/s, 47/s in Offboard). Replies (ACKs, PARAM_VALUE, MISSION_*,
//!   STATUSTEXT) are charged to the budget but never dropped; HEARTBEAT is neither charged nor
//!   dropped. When the bucket is empty, due telemetry is dropped, the longest-waiting stream
//!   first served, the others skipped to their next interval.
//!
//! Pure: no clock, simulated time only.

use super::scheduler::Stream;
use crate::time::{SimDuration, SimTime};
use thiserror::Error;

/// HEARTBEAT's interval on every link, fixed.
pub const HEARTBEAT_INTERVAL: SimDuration = SimDuration::from_secs(1);

/// The floor of the state streams: 10 ms (100 Hz).
pub const FAST_FLOOR: SimDuration = SimDuration::from_millis(10);

/// The floor of the status streams: 100 ms (10 Hz).
pub const STATUS_FLOOR: SimDuration = SimDuration::from_millis(100);

/// Messages per simulated second one link may carry on average (HEARTBEAT not counted).
pub const BUDGET_PER_S: u64 = 500;

/// Messages one link may carry at once above the average rate (the bucket's size).
pub const BUDGET_BURST: u64 = 50;

/// The shortest interval a stream can be set to.
pub fn min_interval(s: Stream) -> SimDuration {
    use Stream::*;
    match s {
        Heartbeat => HEARTBEAT_INTERVAL,
        Attitude
        | AttitudeQuaternion
        | GlobalPositionInt
        | LocalPositionNed
        | GpsRawInt
        | VfrHud
        | PositionTargetLocalNed
        | PositionTargetGlobalInt => FAST_FLOOR,
        SysStatus | ExtendedSysState | MissionCurrent | HomePosition | BatteryStatus => {
            STATUS_FLOOR
        }
    }
}

/// Why a SET_MESSAGE_INTERVAL request is refused. The text is one line for a STATUSTEXT.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum IntervalError {
    /// HEARTBEAT always runs at 1 Hz (the command answers DENIED).
    #[error("HEARTBEAT interval is fixed at 1 s on every link; request {interval_us} us refused")]
    HeartbeatFixed {
        /// The interval asked for, µs.
        interval_us: f32,
    },
    /// A message hexpilot does not stream (the command answers UNSUPPORTED).
    #[error(
        "message id {message_id} is not streamed by hexpilot; see docs/protocol.md for the streams"
    )]
    UnknownMessage {
        /// The id asked for.
        message_id: u32,
    },
    /// NaN, infinite, or negative other than −1 (the command answers DENIED).
    #[error(
        "message interval {interval_us} us for message {message_id} is invalid; send -1 (off), 0 (default) or an interval in us"
    )]
    BadInterval {
        /// The message id.
        message_id: u32,
        /// The value sent.
        interval_us: f32,
    },
}

/// A token bucket counting one link's messages in simulated time ([`BUDGET_PER_S`],
/// [`BUDGET_BURST`]). Tokens are held in millionths of a message so refill is exact in µs.
#[derive(Debug, Clone)]
pub struct Budget {
    /// Millionths of a message available; negative after replies overdrew it.
    micro_tokens: i64,
    /// When the bucket was last refilled.
    last: SimTime,
}

const MICRO: i64 = 1_000_000;

impl Default for Budget {
    fn default() -> Self {
        Self::new()
    }
}

impl Budget {
    /// A full bucket at time zero.
    pub fn new() -> Self {
        Self { micro_tokens: BUDGET_BURST as i64 * MICRO, last: SimTime::ZERO }
    }

    /// Adds the tokens earned since the last refill (time never runs backwards here).
    pub fn refill(&mut self, now: SimTime) {
        let dt_us = now.saturating_since(self.last).as_micros();
        self.last = self.last.max(now);
        let earned = i64::try_from(dt_us.saturating_mul(BUDGET_PER_S)).unwrap_or(i64::MAX);
        self.micro_tokens =
            self.micro_tokens.saturating_add(earned).min(BUDGET_BURST as i64 * MICRO);
    }

    /// Takes one message's token if there is one (telemetry: dropped otherwise).
    pub fn try_take(&mut self) -> bool {
        if self.micro_tokens >= MICRO {
            self.micro_tokens -= MICRO;
            true
        } else {
            false
        }
    }

    /// Charges `n` messages that are sent regardless (replies); may overdraw the bucket, so
    /// telemetry yields until it refills. The debt is capped at one second of budget.
    pub fn charge(&mut self, n: u64) {
        let cost = i64::try_from(n).unwrap_or(i64::MAX).saturating_mul(MICRO);
        self.micro_tokens =
            self.micro_tokens.saturating_sub(cost).max(-(BUDGET_PER_S as i64) * MICRO);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bucket_refills_at_the_budget_rate_and_caps_at_the_burst() {
        let mut b = Budget::new();
        let taken = (0..1000).filter(|_| b.try_take()).count();
        assert_eq!(taken as u64, BUDGET_BURST);
        b.refill(SimTime(10_000)); // 10 ms earns 5 messages
        assert_eq!((0..100).filter(|_| b.try_take()).count(), 5);
        b.refill(SimTime(100_000_000));
        assert_eq!((0..1000).filter(|_| b.try_take()).count() as u64, BUDGET_BURST);
        b.charge(10_000);
        b.refill(SimTime(101_000_000)); // one second repays the capped debt, no more
        assert!(!b.try_take());
    }

    #[test]
    fn floors_cover_every_stream() {
        for s in super::super::scheduler::ALL_STREAMS {
            assert!(min_interval(s) >= FAST_FLOOR, "{s:?}");
        }
    }
}
