//! The per-link stream limits of `telemetry::rates`, in simulated time: a peer asking for tiny
//! intervals (SET_MESSAGE_INTERVAL 1 µs, REQUEST_DATA_STREAM 65535 Hz) gets at most the floor
//! rate per message and the budget per link; HEARTBEAT stays at 1 Hz whatever is asked.

use hexpilot::telemetry::rates::{
    BUDGET_BURST, BUDGET_PER_S, FAST_FLOOR, IntervalError, min_interval,
};
use hexpilot::telemetry::scheduler::{ALL_STREAMS, LinkProfile, Scheduler, Stream};
use hexpilot::time::{SimDuration, SimTime};

/// Polls `s` every `step_us` for `secs` simulated seconds; returns per-second counts of all
/// messages and of HEARTBEAT, and the most of any one stream in a second.
fn run(s: &mut Scheduler, secs: u64, step_us: u64) -> (Vec<u64>, Vec<u64>, u64) {
    let mut all = vec![0u64; secs as usize];
    let mut hb = vec![0u64; secs as usize];
    let mut per_stream = vec![[0u64; ALL_STREAMS.len()]; secs as usize];
    let mut t = 0;
    while t < secs * 1_000_000 {
        let sec = (t / 1_000_000) as usize;
        for st in s.due(SimTime(t)) {
            all[sec] += 1;
            hb[sec] += u64::from(st == Stream::Heartbeat);
            let i = ALL_STREAMS.iter().position(|x| *x == st).expect("known stream");
            per_stream[sec][i] += 1;
        }
        t += step_us;
    }
    let max_one = per_stream.iter().flat_map(|a| a.iter().copied()).max().unwrap_or(0);
    (all, hb, max_one)
}

fn assert_within_budget(all: &[u64], hb: &[u64]) {
    for (sec, (n, h)) in all.iter().zip(hb).enumerate() {
        assert_eq!(*h, 1, "second {sec}: {h} heartbeats");
        assert!(*n <= BUDGET_PER_S + BUDGET_BURST + 1, "second {sec}: {n} messages");
    }
    let steady: u64 = all[1..].iter().sum::<u64>() / (all.len() as u64 - 1);
    assert!(steady <= BUDGET_PER_S + 1, "steady rate {steady}/s over budget {BUDGET_PER_S}");
}

#[test]
fn one_microsecond_intervals_stay_within_floor_and_budget() {
    for profile in [LinkProfile::Normal, LinkProfile::Onboard] {
        let mut s = Scheduler::new(profile);
        for st in ALL_STREAMS.into_iter().filter(|s| *s != Stream::Heartbeat) {
            let applied = s.set_interval_us(st.message_id(), 1.0, SimTime::ZERO);
            assert_eq!(applied, Ok(Some(min_interval(st))), "{st:?}");
            assert_eq!(s.interval_us(st.message_id()) as u64, min_interval(st).as_micros());
        }
        // Polling every 1 µs would emit a message per poll without the floor.
        let (all, hb, max_one) = run(&mut s, 5, 1);
        assert_within_budget(&all, &hb);
        let floor_rate = 1_000_000 / FAST_FLOOR.as_micros();
        assert!(max_one <= floor_rate, "one stream sent {max_one} in a second");
        // The budget, not the floors, is what binds here: 6 streams at 100 Hz + 5 at 10 Hz.
        assert!(all[1..].iter().all(|n| *n >= BUDGET_PER_S - 10), "{all:?}");
    }
}

#[test]
fn request_data_stream_at_65535_hz_is_clamped_the_same_way() {
    let mut s = Scheduler::new(LinkProfile::Normal);
    s.request_data_stream(0, u16::MAX, true, SimTime::ZERO);
    assert_eq!(s.interval_us(30), FAST_FLOOR.as_micros() as i32, "ATTITUDE at its floor");
    assert_eq!(s.interval_us(0), 1_000_000, "HEARTBEAT untouched");
    let (all, hb, max_one) = run(&mut s, 5, 7);
    assert_within_budget(&all, &hb);
    assert!(max_one <= 100, "one stream sent {max_one} in a second");
}

#[test]
fn heartbeat_cannot_be_changed_or_switched_off() {
    let mut s = Scheduler::new(LinkProfile::Normal);
    for us in [0.0, -1.0, 1e9, 1.0, 1_000_000.0, f32::NAN] {
        let r = s.set_interval_us(0, us, SimTime::ZERO);
        assert!(matches!(r, Err(IntervalError::HeartbeatFixed { .. })), "{us}: {r:?}");
    }
    s.request_data_stream(0, 0, false, SimTime::ZERO);
    s.request_data_stream(255, 0, false, SimTime::ZERO);
    assert_eq!(s.interval_us(0), 1_000_000);
    let (_, hb, _) = run(&mut s, 10, 1000);
    assert!(hb.iter().all(|h| *h == 1), "{hb:?}");
}

#[test]
fn replies_are_charged_and_telemetry_yields_to_them() {
    let mut s = Scheduler::new(LinkProfile::Onboard);
    let (before, _, _) = run(&mut s, 2, 1000);
    // Replies at twice the budget: telemetry yields to them, HEARTBEAT does not.
    let mut s = Scheduler::new(LinkProfile::Onboard);
    let mut t = 0;
    let mut telemetry = 0;
    let mut heartbeats = 0;
    while t < 2_000_000 {
        if t % 100_000 == 0 {
            s.charge(BUDGET_PER_S / 5, SimTime(t));
        }
        for st in s.due(SimTime(t)) {
            if st == Stream::Heartbeat {
                heartbeats += 1;
            } else {
                telemetry += 1;
            }
        }
        t += 1000;
    }
    assert_eq!(heartbeats, 2);
    let unthrottled: u64 = before.iter().sum::<u64>() - 2;
    assert!(telemetry < unthrottled / 4, "{telemetry} telemetry vs {unthrottled} without replies");
}

#[test]
fn slow_and_disabled_intervals_still_work() {
    let mut s = Scheduler::new(LinkProfile::Normal);
    assert_eq!(s.set_interval_us(33, 1e9, SimTime::ZERO), Ok(Some(SimDuration(1_000_000_000))));
    assert_eq!(s.set_interval_us(30, -1.0, SimTime::ZERO), Ok(None));
    let mut gpi = 0;
    let mut att = 0;
    let mut t = 0;
    while t < 10_000_000 {
        for st in s.due(SimTime(t)) {
            gpi += u32::from(st == Stream::GlobalPositionInt);
            att += u32::from(st == Stream::Attitude);
        }
        t += 10_000;
    }
    assert_eq!((gpi, att), (1, 0));
}
