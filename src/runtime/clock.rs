//! Pacing arithmetic between wall time and simulated time (pure: the runner reads the clock
//! and passes elapsed wall time in).

use crate::time::SimTime;
use std::time::Duration;

/// How simulated time relates to wall time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pacing {
    /// Simulated time runs `speedup` times faster than wall time (1 = real time).
    RealTime {
        /// Factor, > 0.
        speedup: f64,
    },
    /// As fast as the CPU allows (headless runs only).
    Max,
}

impl Pacing {
    /// The simulated time that corresponds to `wall_elapsed` since start.
    pub fn sim_at(&self, wall_elapsed: Duration) -> Option<SimTime> {
        match self {
            Pacing::RealTime { speedup } => {
                Some(SimTime((wall_elapsed.as_secs_f64() * speedup * 1e6) as u64))
            }
            Pacing::Max => None,
        }
    }

    /// The wall time since start at which simulated time `t` is due.
    pub fn wall_at(&self, t: SimTime) -> Duration {
        match self {
            Pacing::RealTime { speedup } => Duration::from_secs_f64(t.as_secs_f64() / speedup),
            Pacing::Max => Duration::ZERO,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speedup_maps_both_ways() {
        let p = Pacing::RealTime { speedup: 10.0 };
        assert_eq!(p.sim_at(Duration::from_millis(100)), Some(SimTime(1_000_000)));
        assert_eq!(p.wall_at(SimTime(1_000_000)), Duration::from_millis(100));
        assert_eq!(Pacing::Max.sim_at(Duration::from_secs(1)), None);
    }
}
