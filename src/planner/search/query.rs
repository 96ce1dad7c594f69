//! One leg's search problem and its outcomes.

use super::state::State;
use crate::planner::config::{Heuristic, SpeedAlgorithm};
use crate::planner::moves::MoveTable;
use crate::planner::speed::Interval;

/// One leg's search problem.
#[derive(Debug, Clone)]
pub struct LegQuery {
    /// Start state.
    pub start: State,
    /// Speed interval at the start, m/s.
    pub start_iv: Interval,
    /// Goal cell and level.
    pub goal: (usize, usize),
    /// Required arrival heading, if any.
    pub goal_heading: Option<usize>,
    /// Required speed interval at the goal, if any.
    pub target: Option<Interval>,
    /// Moves, costs and limits.
    pub table: MoveTable,
    /// Heuristic.
    pub heuristic: Heuristic,
    /// Speed algorithm.
    pub speed_alg: SpeedAlgorithm,
    /// Expansion budget.
    pub budget: u32,
}

/// A found path.
#[derive(Debug, Clone, PartialEq)]
pub struct LegPath {
    /// States from start to goal.
    pub states: Vec<State>,
    /// Move code that produced each state (`START_MOVE` for the start).
    pub moves: Vec<u8>,
    /// Stored interval of each state at the end of the search, m/s.
    pub intervals: Vec<Interval>,
    /// Path cost in cost units.
    pub cost: u32,
    /// Expanded states.
    pub expansions: u32,
}

/// Why a leg search failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchFailure {
    /// The open list ran empty.
    Unreachable {
        /// Expanded states.
        expansions: u32,
        /// Geometrically legal moves rejected by the speed limits.
        speed_rejects: u32,
    },
    /// The budget was exhausted.
    OverBudget {
        /// Expanded states.
        expansions: u32,
    },
}
