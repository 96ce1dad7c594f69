//! The maneuver set as search moves, their integer costs and speed limits for one leg.
//!
//! Because every Turn must be followed by a Straight and every Pitch must lie between two
//! Straights (paper §2), a search move is a *macro* ending in a Straight: `S`, `T(k)+S`
//! (k = ±1, ±2, ±3 steps of 30°) or `P(±1)+S`. A state is then `(cell, level, heading)`, the
//! last maneuver is always a Straight, and every move has a positive cost. For a CTOL the Pitch
//! is a climbing Straight to the next cell (constant speed) and Turns need a radius of at least
//! `HEX_CTOL_RMIN` inside one cell.
//!
//! Costs are integers: `COST_UNIT` per cell spacing (edge `10000`, diagonal `17321`), Pitch
//! `round(COST_UNIT · level/cell)`, CTOL climb `⌈√(s² + P²)⌉`.

use super::config::{PlannerConfig, VehicleMode};
use super::hex::{SQRT3, step_len_cells};
use super::speed::{Dynamics, Interval};

/// Cost units per cell spacing.
pub const COST_UNIT: f64 = 10_000.0;
/// Move code of the start node (no parent).
pub const START_MOVE: u8 = 15;
/// Number of macro moves per state.
pub const NMOVES: usize = 9;
/// `(turn steps, level change)` of each move code 0..9.
pub const MOVES: [(i32, i32); NMOVES] =
    [(0, 0), (-3, 0), (-2, 0), (-1, 0), (1, 0), (2, 0), (3, 0), (0, 1), (0, -1)];

/// The larger of two finite values: one `maxss`, without `f32::max`'s NaN handling (the
/// search never produces NaN: limits are finite and squares of finite speeds).
#[inline]
fn fmax(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

/// The smaller of two finite values (see [`fmax`]).
#[inline]
fn fmin(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

/// Squared-speed interval used inside the search (m²/s², f32 for compact nodes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sq {
    /// Minimum speed squared.
    pub lo2: f32,
    /// Maximum speed squared.
    pub hi2: f32,
}

impl Sq {
    /// From a speed interval.
    pub fn from_iv(iv: Interval) -> Sq {
        Sq { lo2: (iv.lo * iv.lo) as f32, hi2: (iv.hi * iv.hi) as f32 }
    }
    /// Back to speeds.
    pub fn to_iv(self) -> Interval {
        Interval::new(f64::from(self.lo2.max(0.0)).sqrt(), f64::from(self.hi2.max(0.0)).sqrt())
    }
    /// Both bounds as one word (`lo2` bits low, `hi2` bits high).
    #[inline]
    pub fn to_word(self) -> u64 {
        u64::from(self.lo2.to_bits()) | (u64::from(self.hi2.to_bits()) << 32)
    }
    /// Inverse of [`Sq::to_word`].
    #[inline]
    pub fn from_word(w: u64) -> Sq {
        Sq { lo2: f32::from_bits(w as u32), hi2: f32::from_bits((w >> 32) as u32) }
    }
    /// Intersection (constant-speed maneuver), `None` when empty.
    #[inline]
    pub fn meet(self, o: Sq) -> Option<Sq> {
        let r = Sq { lo2: fmax(self.lo2, o.lo2), hi2: fmin(self.hi2, o.hi2) };
        (r.lo2 <= r.hi2).then_some(r)
    }
}

/// Everything a leg's search needs about moves: costs, limits, accelerations.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveTable {
    /// VTOL or CTOL.
    pub mode: VehicleMode,
    /// Straight cost by heading parity (edge, diagonal).
    pub cost_s: [u32; 2],
    /// Pitch cost (VTOL) or climb-segment cost by parity (CTOL).
    pub cost_p: [u32; 2],
    /// Vertical cost of one level, `round(COST_UNIT · level/cell)` (for the heuristic).
    pub cost_vert: u32,
    /// Straight limits (squared).
    pub lim_s: Sq,
    /// Turn limits by |k| − 1 (30°, 60°, 90°); `None` = not allowed.
    pub lim_t: [Option<Sq>; 3],
    /// Pitch limits (squared) by direction (0 up, 1 down) and heading parity.
    pub lim_p: [[Sq; 2]; 2],
    /// 2·accel·s by parity, m²/s².
    pub acc2s: [f32; 2],
    /// 2·decel·s by parity, m²/s².
    pub dec2s: [f32; 2],
    /// The same limits as intervals (for the f64 chain).
    pub limits: Limits,
}

/// Maneuver limits as speed intervals (m/s) and the dynamics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Straight limits.
    pub straight: Interval,
    /// Turn limits by |k| − 1; `None` = not allowed.
    pub turn: [Option<Interval>; 3],
    /// Pitch limits by direction (0 up, 1 down) and heading parity (of the Straight the level
    /// change is flown along); see [`Limits::pitch_for`].
    pub pitch: [[Interval; 2]; 2],
    /// Acceleration limits.
    pub dy: Dynamics,
}

/// Turn speed limit inside one cell: an arc turning by `theta` fits a cell of spacing `d` when
/// `r ≤ d / (2 tan(θ/2))`; lateral acceleration `a_lat` gives `v ≤ √(a_lat · r)`.
pub fn turn_radius_m(cell_m: f64, theta_rad: f64) -> f64 {
    cell_m / (2.0 * (0.5 * theta_rad).tan())
}

impl Limits {
    /// Limits for a leg whose Straights may go up to `straight_max_mps`.
    pub fn for_leg(cfg: &PlannerConfig, straight_max_mps: f64) -> Limits {
        let ctol = cfg.mode == VehicleMode::Ctol;
        let lo = if ctol { cfg.ctol_min_mps } else { 0.0 };
        let hi = straight_max_mps.min(cfg.straight_max_mps).max(lo);
        let turn = std::array::from_fn(|i| {
            let r = turn_radius_m(cfg.cell_m, (30.0 * (i + 1) as f64).to_radians());
            let v = (cfg.lat_accel_mps2 * r).sqrt().min(cfg.turn_max_mps).min(hi);
            let fits = !ctol || r >= cfg.ctol_rmin_m;
            (fits && v >= lo).then_some(Interval::new(lo, v))
        });
        // A VTOL changes level along the Straight that follows the Pitch: at ground speed v
        // over a Straight of length s it climbs `level · v / s` m/s, within HEX_VZ_UP/DN.
        let pitch = std::array::from_fn(|dir| {
            let vz = if dir == 0 { cfg.climb_max_mps } else { cfg.descent_max_mps };
            std::array::from_fn(|par| {
                if ctol {
                    Interval::new(lo, hi)
                } else {
                    let s_m = step_len_cells(par) * cfg.cell_m;
                    let v = (vz * s_m / cfg.level_m).min(cfg.pitch_max_mps).min(hi);
                    Interval::new(0.0, v)
                }
            })
        });
        let dy = Dynamics { accel_mps2: cfg.accel_mps2, decel_mps2: cfg.decel_mps2 };
        Limits { straight: Interval::new(lo, hi), turn, pitch, dy }
    }

    /// The limit of a Pitch by `dl` (+1 up, −1 down) followed by a Straight of parity `par`;
    /// the speed stays inside it on that Straight too (the level change is flown along it).
    #[inline]
    pub fn pitch_for(&self, dl: i32, par: usize) -> Interval {
        self.pitch[usize::from(dl < 0)][par & 1]
    }

    /// The limit of the Straight a Pitch by `dl` is flown along (parity `par`): the Straight's
    /// and the Pitch's together.
    pub fn straight_after_pitch(&self, dl: i32, par: usize) -> Interval {
        let p = self.pitch_for(dl, par);
        Interval::new(self.straight.lo.max(p.lo), self.straight.hi.min(p.hi))
    }
}

impl MoveTable {
    /// The table for `limits` with the lattice geometry of `cfg`.
    pub fn new(cfg: &PlannerConfig, limits: Limits) -> MoveTable {
        let e = COST_UNIT.round() as u32;
        let d = (COST_UNIT * SQRT3).round() as u32;
        let p = (COST_UNIT * cfg.level_m / cfg.cell_m).round().max(1.0);
        let cost_p = match cfg.mode {
            VehicleMode::Vtol => [p as u32; 2],
            VehicleMode::Ctol => {
                let c = |s: u32| (f64::from(s).powi(2) + p * p).sqrt().ceil() as u32;
                [c(e), c(d)]
            }
        };
        let two_s = |par: usize, a: f64| (2.0 * a * step_len_cells(par) * cfg.cell_m) as f32;
        MoveTable {
            mode: cfg.mode,
            cost_s: [e, d],
            cost_p,
            cost_vert: p as u32,
            lim_s: Sq::from_iv(limits.straight),
            lim_t: limits.turn.map(|t| t.map(Sq::from_iv)),
            lim_p: limits.pitch.map(|d| d.map(Sq::from_iv)),
            acc2s: [two_s(0, limits.dy.accel_mps2), two_s(1, limits.dy.accel_mps2)],
            dec2s: [two_s(0, limits.dy.decel_mps2), two_s(1, limits.dy.decel_mps2)],
            limits,
        }
    }

    /// Algorithm 1 for a Straight of parity `par`, in squared speeds.
    #[inline]
    pub fn straight(&self, iv: Sq, par: usize) -> Option<Sq> {
        let r = Sq {
            lo2: fmax(self.lim_s.lo2, iv.lo2 - self.dec2s[par]),
            hi2: fmin(self.lim_s.hi2, iv.hi2 + self.acc2s[par]),
        };
        (r.lo2 <= r.hi2).then_some(r)
    }

    /// A Pitch by move `mv` (7 up, 8 down) and its Straight of parity `par` from `iv`: the
    /// speed is inside the Pitch limit at both ends of the Straight.
    #[inline]
    pub fn pitch_straight(&self, iv: Sq, mv: u8, par: usize) -> Option<Sq> {
        let lim = self.lim_p[usize::from(mv == 8)][par];
        iv.meet(lim).and_then(|it| self.straight(it, par)).and_then(|it| it.meet(lim))
    }

    /// The largest cost of one move.
    pub fn max_move_cost(&self) -> u32 {
        self.cost_s[1] + self.cost_p[1].max(self.cost_p[0])
    }
}
