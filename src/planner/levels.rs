//! Where the flight levels of one plan lie: a uniform grid `base + k · step` chosen per mission
//! so that the waypoints' own altitudes are levels, between the floor `HEX_ALT_MIN_M` and the
//! ceiling `HEX_ALT_MAX_M`.
//!
//! The grid is anchored at the lowest waypoint altitude; the spacing is the largest value in
//! `[HEX_LEVEL_M / 2, HEX_LEVEL_M]` (steps of 0.1 m) that puts every waypoint on a level, or,
//! when none does, the one whose farthest waypoint is nearest a level. Ties go to the spacing
//! that also puts the start on a level, then to the larger spacing (fewer levels). Everything is
//! integer arithmetic in 0.1 m quanta, so the choice is deterministic.

use super::config::PlannerConfig;

/// Altitude quantum of the choice, m: altitudes closer than this are the same level.
pub const QUANTUM_M: f64 = 0.1;

/// The flight levels of one plan: level `k` flies at `base_m + k · step_m` above home.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelGrid {
    /// Altitude above home of level 0, m.
    pub base_m: f64,
    /// Height between neighbouring levels, m.
    pub step_m: f64,
}

fn quanta(alt_m: f64) -> i64 {
    (alt_m / QUANTUM_M).round() as i64
}

impl LevelGrid {
    /// The fixed grid of `cfg`: levels at multiples of `HEX_LEVEL_M` (no mission to fit).
    pub fn fixed(cfg: &PlannerConfig) -> LevelGrid {
        LevelGrid { base_m: 0.0, step_m: cfg.level_m }
    }

    /// The grid for a mission whose goals fly at `goal_alts_m` and which starts at
    /// `start_alt_m` (all above home, finite).
    pub fn choose(cfg: &PlannerConfig, start_alt_m: f64, goal_alts_m: &[f64]) -> LevelGrid {
        let mut alts: Vec<i64> = goal_alts_m.iter().map(|&a| quanta(a)).collect();
        alts.sort_unstable();
        alts.dedup();
        let Some(&base) = alts.first() else { return LevelGrid::fixed(cfg) };
        let start = quanta(start_alt_m);
        let hi = quanta(cfg.level_m).max(1);
        let lo = (hi / 2).max(1);
        let err = |d: i64, s: i64| {
            let r = d.rem_euclid(s);
            r.min(s - r)
        };
        // (worst goal error, start error, −spacing): smallest wins.
        let best = (lo..=hi)
            .map(|s| {
                let worst = alts.iter().map(|&a| err(a - base, s)).max().unwrap_or(0);
                (worst, err(start - base, s), -s)
            })
            .min()
            .map_or(hi, |(_, _, s)| -s);
        LevelGrid { base_m: base as f64 * QUANTUM_M, step_m: best as f64 * QUANTUM_M }
    }

    /// The lowest and highest level index between `cfg`'s floor and ceiling (empty when
    /// `lo > hi`).
    pub fn range(&self, cfg: &PlannerConfig) -> (i32, i32) {
        let lo = ((cfg.alt_min_m - self.base_m) / self.step_m - 1e-9).ceil();
        let hi = ((cfg.alt_max_m - self.base_m) / self.step_m + 1e-9).floor();
        (lo.clamp(-1e6, 1e6) as i32, hi.clamp(-1e6, 1e6) as i32)
    }

    /// Altitude above home of level `k`, m.
    pub fn alt_m(&self, k: i32) -> f64 {
        self.base_m + f64::from(k) * self.step_m
    }

    /// The level nearest `alt_m`.
    pub fn nearest(&self, alt_m: f64) -> i32 {
        ((alt_m - self.base_m) / self.step_m).round().clamp(-1e9, 1e9) as i32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> PlannerConfig {
        PlannerConfig { level_m: 5.0, alt_min_m: 5.0, alt_max_m: 150.0, ..Default::default() }
    }

    #[test]
    fn one_altitude_is_a_level_at_the_largest_spacing() {
        let g = LevelGrid::choose(&cfg(), 15.0, &[15.0, 15.0]);
        assert_eq!(g, LevelGrid { base_m: 15.0, step_m: 5.0 });
        assert_eq!(g.alt_m(g.nearest(15.0)), 15.0);
        assert_eq!(g.range(&cfg()), (-2, 27));
    }

    #[test]
    fn every_waypoint_altitude_is_a_level_when_a_spacing_fits() {
        for alts in [&[10.0, 20.0, 15.0][..], &[12.0, 18.0, 30.0], &[17.5, 25.0, 40.0]] {
            let g = LevelGrid::choose(&cfg(), alts[0], alts);
            for &a in alts {
                assert!((g.alt_m(g.nearest(a)) - a).abs() < 1e-9, "{alts:?}: {a} in {g:?}");
            }
            assert!(g.step_m >= 2.5 && g.step_m <= 5.0, "{g:?}");
        }
    }

    #[test]
    fn without_an_exact_fit_the_worst_error_is_smallest() {
        let alts = [15.0, 16.3, 23.7];
        let g = LevelGrid::choose(&cfg(), 15.0, &alts);
        let worst = |g: LevelGrid| {
            alts.iter().map(|&a| (g.alt_m(g.nearest(a)) - a).abs()).fold(0.0, f64::max)
        };
        for s in 25..=50 {
            let other = LevelGrid { base_m: 15.0, step_m: f64::from(s) * QUANTUM_M };
            assert!(worst(g) <= worst(other) + 1e-9, "{g:?} worse than {other:?}");
        }
    }

    #[test]
    fn no_goal_gives_the_fixed_grid() {
        assert_eq!(LevelGrid::choose(&cfg(), 7.0, &[]), LevelGrid::fixed(&cfg()));
    }
}
