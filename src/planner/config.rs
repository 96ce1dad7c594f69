//! Planner configuration: the `HEX_*` parameters of `params/planner.toml`.
//!
//! `PlannerConfig::default()` equals the TOML defaults (checked by a test); `from_lookup` reads
//! each parameter by name and falls back to the default.

/// Which A* heuristic to use (`HEX_HEURISTIC`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Heuristic {
    /// h = 0: Dijkstra (for tests and reference costs). `HEX_HEURISTIC = 0`.
    Zero,
    /// Exact obstacle-free 12-direction distance plus the vertical part; admissible and
    /// consistent. `HEX_HEURISTIC = 1` (default).
    Dodecagonal,
    /// The paper's hex-step distance ("Vancouver") plus the vertical part; inadmissible once
    /// diagonals exist (up to 2/√3 too high). `HEX_HEURISTIC = 2`.
    Vancouver,
}

/// How speed intervals are propagated (`HEX_SPEED_ALG`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpeedAlgorithm {
    /// Forward intervals per search node (never mutated by other branches) plus an exact
    /// backward pass over the final path. `HEX_SPEED_ALG = 0` (default).
    Exact,
    /// The paper's Algorithm 1 and Algorithm 2 as printed, mutating stored ancestor intervals
    /// during the search; final speeds are the interval maxima. `HEX_SPEED_ALG = 1`.
    Faithful,
}

/// Vehicle type for the maneuver set (`HEX_CTOL`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VehicleMode {
    /// Turns and Pitches in place, minimum speed 0. `HEX_CTOL = 0` (default).
    Vtol,
    /// No turning in place, a minimum speed, climbs coupled with forward motion. `HEX_CTOL = 1`.
    Ctol,
}

/// Planner parameters. Units are in the field names.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerConfig {
    /// Centre spacing of neighbouring cells, m (`HEX_CELL_M`).
    pub cell_m: f64,
    /// Height between flight levels, m (`HEX_LEVEL_M`).
    pub level_m: f64,
    /// Lowest allowed altitude above home, m (`HEX_ALT_MIN_M`).
    pub alt_min_m: f64,
    /// Highest allowed altitude above home, m (`HEX_ALT_MAX_M`).
    pub alt_max_m: f64,
    /// Extra clearance around every zone, m (`HEX_MARGIN_M`).
    pub margin_m: f64,
    /// Search window margin around the mission's bounding box, m (`HEX_WINDOW_M`).
    pub window_m: f64,
    /// Heuristic (`HEX_HEURISTIC`).
    pub heuristic: Heuristic,
    /// Speed interval algorithm (`HEX_SPEED_ALG`).
    pub speed_alg: SpeedAlgorithm,
    /// VTOL or CTOL maneuver set (`HEX_CTOL`).
    pub mode: VehicleMode,
    /// Maximum speed on Straights, m/s (`HEX_VS_MAX`); a DO_CHANGE_SPEED lowers it per leg.
    pub straight_max_mps: f64,
    /// Cap on the speed during any Turn, m/s (`HEX_VT_MAX`).
    pub turn_max_mps: f64,
    /// Maximum speed during a Pitch, m/s (`HEX_VP_MAX`).
    pub pitch_max_mps: f64,
    /// Acceleration limit along the path, m/s² (`HEX_ACC`).
    pub accel_mps2: f64,
    /// Deceleration limit along the path, m/s² (`HEX_DEC`).
    pub decel_mps2: f64,
    /// Lateral acceleration limit in turns, m/s² (`HEX_LAT_ACC`).
    pub lat_accel_mps2: f64,
    /// Vertical speed for takeoff, landing and slow Pitches, m/s (`HEX_VZ`).
    pub vz_mps: f64,
    /// Largest climb rate while a VTOL changes level along a Straight, m/s (`HEX_VZ_UP`).
    pub climb_max_mps: f64,
    /// Largest descent rate while a VTOL changes level along a Straight, m/s (`HEX_VZ_DN`).
    pub descent_max_mps: f64,
    /// CTOL minimum speed, m/s (`HEX_CTOL_VMIN`).
    pub ctol_min_mps: f64,
    /// CTOL minimum turn radius, m (`HEX_CTOL_RMIN`).
    pub ctol_rmin_m: f64,
    /// Expansion budget per leg (`HEX_EXP_MAX`).
    pub max_expansions: u32,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            cell_m: 20.0,
            level_m: 5.0,
            alt_min_m: 5.0,
            alt_max_m: 150.0,
            margin_m: 5.0,
            window_m: 600.0,
            heuristic: Heuristic::Dodecagonal,
            speed_alg: SpeedAlgorithm::Exact,
            mode: VehicleMode::Vtol,
            straight_max_mps: 15.0,
            turn_max_mps: 8.0,
            pitch_max_mps: 15.0,
            accel_mps2: 2.0,
            decel_mps2: 2.5,
            lat_accel_mps2: 2.5,
            vz_mps: 2.5,
            climb_max_mps: 3.0,
            descent_max_mps: 1.5,
            ctol_min_mps: 8.0,
            ctol_rmin_m: 15.0,
            max_expansions: 5_000_000,
        }
    }
}

impl PlannerConfig {
    /// Reads every `HEX_*` parameter through `get`, falling back to the default; values outside
    /// the TOML ranges are clamped into them.
    pub fn from_lookup(get: &dyn Fn(&str) -> Option<f64>) -> Self {
        let d = PlannerConfig::default();
        let f = |name: &str, dflt: f64, lo: f64, hi: f64| {
            get(name).filter(|v| v.is_finite()).map_or(dflt, |v| v.clamp(lo, hi))
        };
        PlannerConfig {
            cell_m: f("HEX_CELL_M", d.cell_m, 1.0, 500.0),
            level_m: f("HEX_LEVEL_M", d.level_m, 1.0, 200.0),
            alt_min_m: f("HEX_ALT_MIN_M", d.alt_min_m, 0.0, 5000.0),
            alt_max_m: f("HEX_ALT_MAX_M", d.alt_max_m, 0.0, 5000.0),
            margin_m: f("HEX_MARGIN_M", d.margin_m, 0.0, 500.0),
            window_m: f("HEX_WINDOW_M", d.window_m, 0.0, 20000.0),
            heuristic: match f("HEX_HEURISTIC", 1.0, 0.0, 2.0) as i64 {
                0 => Heuristic::Zero,
                2 => Heuristic::Vancouver,
                _ => Heuristic::Dodecagonal,
            },
            speed_alg: if f("HEX_SPEED_ALG", 0.0, 0.0, 1.0) >= 0.5 {
                SpeedAlgorithm::Faithful
            } else {
                SpeedAlgorithm::Exact
            },
            mode: if f("HEX_CTOL", 0.0, 0.0, 1.0) >= 0.5 {
                VehicleMode::Ctol
            } else {
                VehicleMode::Vtol
            },
            straight_max_mps: f("HEX_VS_MAX", d.straight_max_mps, 0.5, 100.0),
            turn_max_mps: f("HEX_VT_MAX", d.turn_max_mps, 0.1, 100.0),
            pitch_max_mps: f("HEX_VP_MAX", d.pitch_max_mps, 0.1, 100.0),
            accel_mps2: f("HEX_ACC", d.accel_mps2, 0.05, 50.0),
            decel_mps2: f("HEX_DEC", d.decel_mps2, 0.05, 50.0),
            lat_accel_mps2: f("HEX_LAT_ACC", d.lat_accel_mps2, 0.05, 50.0),
            vz_mps: f("HEX_VZ", d.vz_mps, 0.1, 20.0),
            climb_max_mps: f("HEX_VZ_UP", d.climb_max_mps, 0.1, 20.0),
            descent_max_mps: f("HEX_VZ_DN", d.descent_max_mps, 0.1, 20.0),
            ctol_min_mps: f("HEX_CTOL_VMIN", d.ctol_min_mps, 0.0, 100.0),
            ctol_rmin_m: f("HEX_CTOL_RMIN", d.ctol_rmin_m, 0.0, 5000.0),
            max_expansions: f("HEX_EXP_MAX", f64::from(d.max_expansions), 1.0, 1.0e7) as u32,
        }
    }

    /// The lowest and highest flight level index (level k flies at k · level_m above home).
    pub fn level_range(&self) -> (i32, i32) {
        let lo = (self.alt_min_m / self.level_m - 1e-9).ceil() as i32;
        let hi = (self.alt_max_m / self.level_m + 1e-9).floor() as i32;
        (lo, hi)
    }
}
