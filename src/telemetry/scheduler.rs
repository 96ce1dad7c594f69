//! Per-link stream intervals in simulated time, with PX4's NORMAL (GCS link) and ONBOARD (API
//! link) defaults, SET_MESSAGE_INTERVAL and REQUEST_DATA_STREAM, inside the limits of
//! [`super::rates`]: HEARTBEAT fixed at 1 Hz, every interval at or above its floor, and at most
//! [`super::rates::BUDGET_PER_S`] messages per simulated second per link.

use super::rates::{Budget, HEARTBEAT_INTERVAL, IntervalError, min_interval};
use crate::time::{SimDuration, SimTime};

/// A message hexpilot can stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Stream {
    /// HEARTBEAT (0).
    Heartbeat,
    /// SYS_STATUS (1).
    SysStatus,
    /// GPS_RAW_INT (24).
    GpsRawInt,
    /// ATTITUDE (30).
    Attitude,
    /// ATTITUDE_QUATERNION (31).
    AttitudeQuaternion,
    /// LOCAL_POSITION_NED (32).
    LocalPositionNed,
    /// GLOBAL_POSITION_INT (33).
    GlobalPositionInt,
    /// MISSION_CURRENT (42).
    MissionCurrent,
    /// VFR_HUD (74).
    VfrHud,
    /// BATTERY_STATUS (147).
    BatteryStatus,
    /// HOME_POSITION (242).
    HomePosition,
    /// EXTENDED_SYS_STATE (245).
    ExtendedSysState,
    /// POSITION_TARGET_LOCAL_NED (85): the offboard target, sent only while in Offboard.
    PositionTargetLocalNed,
    /// POSITION_TARGET_GLOBAL_INT (87): the offboard target, sent only while in Offboard.
    PositionTargetGlobalInt,
}

/// Every stream, in a fixed order (the order due messages are emitted in).
pub const ALL_STREAMS: [Stream; 14] = [
    Stream::Heartbeat,
    Stream::SysStatus,
    Stream::ExtendedSysState,
    Stream::GpsRawInt,
    Stream::HomePosition,
    Stream::GlobalPositionInt,
    Stream::LocalPositionNed,
    Stream::Attitude,
    Stream::AttitudeQuaternion,
    Stream::VfrHud,
    Stream::BatteryStatus,
    Stream::MissionCurrent,
    Stream::PositionTargetLocalNed,
    Stream::PositionTargetGlobalInt,
];

impl Stream {
    /// The MAVLink message id.
    pub fn message_id(self) -> u32 {
        match self {
            Stream::Heartbeat => 0,
            Stream::SysStatus => 1,
            Stream::GpsRawInt => 24,
            Stream::Attitude => 30,
            Stream::AttitudeQuaternion => 31,
            Stream::LocalPositionNed => 32,
            Stream::GlobalPositionInt => 33,
            Stream::MissionCurrent => 42,
            Stream::VfrHud => 74,
            Stream::BatteryStatus => 147,
            Stream::HomePosition => 242,
            Stream::ExtendedSysState => 245,
            Stream::PositionTargetLocalNed => 85,
            Stream::PositionTargetGlobalInt => 87,
        }
    }

    /// The stream for a message id, if hexpilot streams it.
    pub fn from_message_id(id: u32) -> Option<Self> {
        ALL_STREAMS.iter().copied().find(|s| s.message_id() == id)
    }

    fn index(self) -> usize {
        ALL_STREAMS.iter().position(|s| *s == self).unwrap_or(0)
    }
}

/// Which default rate set a link uses (PX4's mavlink modes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkProfile {
    /// The GCS link (PX4 "normal").
    Normal,
    /// The API/offboard link (PX4 "onboard").
    Onboard,
}

/// Default rate in Hz for a stream on a profile (PX4's configure_streams_to_default).
pub fn default_rate_hz(profile: LinkProfile, s: Stream) -> f64 {
    use Stream::*;
    match (profile, s) {
        (_, Heartbeat) | (_, MissionCurrent) => 1.0,
        (_, HomePosition) | (_, BatteryStatus) => 0.5,
        (LinkProfile::Normal, SysStatus | ExtendedSysState | GpsRawInt) => 1.0,
        (LinkProfile::Normal, GlobalPositionInt | LocalPositionNed) => 5.0,
        (LinkProfile::Normal, Attitude) => 15.0,
        (LinkProfile::Normal, AttitudeQuaternion) => 10.0,
        (LinkProfile::Normal, VfrHud) => 4.0,
        (LinkProfile::Onboard, SysStatus | ExtendedSysState) => 5.0,
        (LinkProfile::Onboard, GpsRawInt | VfrHud) => 10.0,
        (LinkProfile::Onboard, GlobalPositionInt) => 50.0,
        (LinkProfile::Onboard, LocalPositionNed) => 30.0,
        (LinkProfile::Onboard, Attitude) => 100.0,
        (LinkProfile::Onboard, AttitudeQuaternion) => 50.0,
        (LinkProfile::Normal, PositionTargetLocalNed | PositionTargetGlobalInt) => 1.0,
        (LinkProfile::Onboard, PositionTargetLocalNed | PositionTargetGlobalInt) => 10.0,
    }
}

fn interval_for_hz(s: Stream, hz: f64) -> Option<SimDuration> {
    (hz > 0.0 && hz.is_finite()).then(|| SimDuration::from_secs_f64(1.0 / hz).max(min_interval(s)))
}

/// The stream table of one link.
#[derive(Debug, Clone)]
pub struct Scheduler {
    profile: LinkProfile,
    interval: [Option<SimDuration>; ALL_STREAMS.len()],
    next_due: [SimTime; ALL_STREAMS.len()],
    budget: Budget,
}

impl Scheduler {
    /// A table with the profile's default rates, everything due at once.
    pub fn new(profile: LinkProfile) -> Self {
        let mut s = Self {
            profile,
            interval: [None; ALL_STREAMS.len()],
            next_due: [SimTime::ZERO; ALL_STREAMS.len()],
            budget: Budget::new(),
        };
        for st in ALL_STREAMS {
            s.interval[st.index()] = interval_for_hz(st, default_rate_hz(profile, st));
        }
        s.interval[Stream::Heartbeat.index()] = Some(HEARTBEAT_INTERVAL);
        s
    }

    /// The streams due at `now`, in [`ALL_STREAMS`] order; each is rescheduled one interval
    /// later (or to `now + interval` if it fell behind by more than one interval).
    ///
    /// HEARTBEAT is always sent when due. Every other due stream takes a token of the link's
    /// budget; when the budget runs out, the streams that waited longest are sent and the rest
    /// are dropped for this interval (rescheduled as if sent).
    pub fn due(&mut self, now: SimTime) -> Vec<Stream> {
        self.due_where(now, |_| true)
    }

    /// As [`Scheduler::due`], for the streams that have something to say now (`active`): an
    /// inactive stream that falls due is skipped to its next interval without taking a token
    /// (POSITION_TARGET_* outside Offboard).
    pub fn due_where(&mut self, now: SimTime, active: impl Fn(Stream) -> bool) -> Vec<Stream> {
        self.budget.refill(now);
        let mut due: Vec<(SimTime, Stream)> = Vec::new();
        for st in ALL_STREAMS {
            let i = st.index();
            let Some(iv) = self.interval[i] else { continue };
            if self.next_due[i] <= now {
                let waited = self.next_due[i];
                let next = self.next_due[i] + iv;
                self.next_due[i] = if next <= now { now + iv } else { next };
                if active(st) {
                    due.push((waited, st));
                }
            }
        }
        // Longest-waiting first (stable: ties keep ALL_STREAMS order).
        due.sort_by_key(|(t, _)| *t);
        let mut sent = [false; ALL_STREAMS.len()];
        for (_, st) in &due {
            sent[st.index()] = *st == Stream::Heartbeat || self.budget.try_take();
        }
        ALL_STREAMS.into_iter().filter(|s| sent[s.index()]).collect()
    }

    /// Charges `n` messages that were sent on this link besides telemetry (replies, ACKs,
    /// STATUSTEXT) to its budget: they are never dropped, but telemetry yields to them.
    pub fn charge(&mut self, n: u64, now: SimTime) {
        self.budget.refill(now);
        self.budget.charge(n);
    }

    /// The earliest time any stream is due.
    pub fn next_deadline(&self) -> Option<SimTime> {
        ALL_STREAMS
            .iter()
            .filter(|s| self.interval[s.index()].is_some())
            .map(|s| self.next_due[s.index()])
            .min()
    }

    /// SET_MESSAGE_INTERVAL semantics: `interval_us` −1 disables, 0 restores the default, a
    /// positive value sets it, raised to the stream's floor ([`super::rates::min_interval`]).
    /// Returns the interval now in force (`None` = disabled).
    ///
    /// # Errors
    /// [`IntervalError::HeartbeatFixed`] for HEARTBEAT (any value), `UnknownMessage` for a
    /// message hexpilot does not stream, `BadInterval` for NaN, ±inf or a negative value other
    /// than −1. Nothing changes then.
    pub fn set_interval_us(
        &mut self,
        message_id: u32,
        interval_us: f32,
        now: SimTime,
    ) -> Result<Option<SimDuration>, IntervalError> {
        let st = Stream::from_message_id(message_id)
            .ok_or(IntervalError::UnknownMessage { message_id })?;
        if st == Stream::Heartbeat {
            return Err(IntervalError::HeartbeatFixed { interval_us });
        }
        if !interval_us.is_finite() || (interval_us < 0.0 && interval_us != -1.0) {
            return Err(IntervalError::BadInterval { message_id, interval_us });
        }
        let i = st.index();
        self.interval[i] = if interval_us < 0.0 {
            None
        } else if interval_us == 0.0 {
            interval_for_hz(st, default_rate_hz(self.profile, st))
        } else {
            // f32 → u64 saturates; 1e9 µs and more are simply slow.
            Some(SimDuration(interval_us as u64).max(min_interval(st)))
        };
        self.next_due[i] = now;
        Ok(self.interval[i])
    }

    /// The current interval of a stream in µs for MESSAGE_INTERVAL: −1 disabled, 0 unknown.
    pub fn interval_us(&self, message_id: u32) -> i32 {
        match Stream::from_message_id(message_id) {
            None => 0,
            Some(st) => match self.interval[st.index()] {
                None => -1,
                Some(d) => i32::try_from(d.as_micros()).unwrap_or(i32::MAX),
            },
        }
    }

    /// REQUEST_DATA_STREAM semantics (ArduPilot's stream groups; PX4 ignores the message).
    /// HEARTBEAT is never changed. `rate_hz` 0 with start restores defaults for the group;
    /// rates above a stream's floor are clamped to it (65535 Hz asks for 100 Hz at most).
    pub fn request_data_stream(&mut self, stream_id: u8, rate_hz: u16, start: bool, now: SimTime) {
        for st in data_stream_group(stream_id) {
            let i = st.index();
            self.interval[i] = if !start {
                None
            } else if rate_hz == 0 {
                interval_for_hz(*st, default_rate_hz(self.profile, *st))
            } else {
                interval_for_hz(*st, f64::from(rate_hz))
            };
            self.next_due[i] = now;
        }
    }
}

/// The streams in a MAV_DATA_STREAM group.
fn data_stream_group(stream_id: u8) -> &'static [Stream] {
    use Stream::*;
    match stream_id {
        0 => &[
            SysStatus,
            ExtendedSysState,
            GpsRawInt,
            GlobalPositionInt,
            LocalPositionNed,
            Attitude,
            AttitudeQuaternion,
            VfrHud,
            BatteryStatus,
            MissionCurrent,
        ],
        1 => &[GpsRawInt],
        2 => &[SysStatus, ExtendedSysState, MissionCurrent],
        6 => &[GlobalPositionInt, LocalPositionNed],
        10 => &[Attitude, AttitudeQuaternion],
        11 => &[VfrHud],
        12 => &[BatteryStatus],
        _ => &[],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(s: &mut Scheduler, st: Stream, secs: u64) -> usize {
        let mut n = 0;
        let mut t = SimTime::ZERO;
        while t < SimTime(secs * 1_000_000) {
            n += s.due(t).iter().filter(|x| **x == st).count();
            t += SimDuration::from_millis(1);
        }
        n
    }

    #[test]
    fn default_rates_hold_over_ten_seconds() {
        let mut s = Scheduler::new(LinkProfile::Normal);
        assert_eq!(count(&mut s, Stream::Heartbeat, 10), 10);
        let mut s = Scheduler::new(LinkProfile::Normal);
        assert_eq!(count(&mut s, Stream::GlobalPositionInt, 10), 50);
        let mut s = Scheduler::new(LinkProfile::Onboard);
        assert_eq!(count(&mut s, Stream::Attitude, 10), 1000);
    }

    #[test]
    fn set_interval_disable_default_and_unknown() {
        let mut s = Scheduler::new(LinkProfile::Normal);
        let t0 = SimTime::ZERO;
        assert_eq!(s.set_interval_us(245, 200_000.0, t0), Ok(Some(SimDuration(200_000))));
        assert_eq!(s.interval_us(245), 200_000);
        assert_eq!(s.set_interval_us(245, -1.0, t0), Ok(None));
        assert_eq!(s.interval_us(245), -1);
        assert_eq!(count(&mut s, Stream::ExtendedSysState, 3), 0);
        assert!(s.set_interval_us(245, 0.0, t0).is_ok());
        assert_eq!(s.interval_us(245), 1_000_000);
        assert_eq!(
            s.set_interval_us(9999, 1000.0, t0),
            Err(IntervalError::UnknownMessage { message_id: 9999 })
        );
        assert!(matches!(
            s.set_interval_us(33, f32::NAN, t0),
            Err(IntervalError::BadInterval { .. })
        ));
        assert!(matches!(s.set_interval_us(33, -2.0, t0), Err(IntervalError::BadInterval { .. })));
        assert_eq!(s.set_interval_us(33, 1.0, t0), Ok(Some(super::super::rates::FAST_FLOOR)));
        assert_eq!(s.interval_us(33), 10_000, "a 1 us interval is raised to the floor");
        s.request_data_stream(0, 0, false, SimTime::ZERO);
        assert_eq!(s.interval_us(33), -1);
        assert_eq!(s.interval_us(0), 1_000_000, "heartbeat is never switched off");
    }
}
