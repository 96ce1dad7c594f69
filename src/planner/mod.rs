//! The honeycomb planner: A* over hexagonal cells stacked in flight levels, with 12 headings,
//! the paper's Straight/Turn/Pitch maneuvers and per-node speed intervals (Chrpa & Komenda,
//! "Smoothed Hex-Grid Trajectory Planning Using Helicopter Dynamics", ICAART 2011).
//!
//! Pure: no I/O, no clock. Entry points: [`plan_mission`] (leg by leg from a start state) and
//! [`plan_to`] (one leg, for goto/Return). The planner knows waypoints, not mission items:
//! mission items are interpreted once, by `mission::nav::steps` and the vehicle's route
//! (`vehicle::script::route`), which calls [`plan_mission`] for every travel; `hexpilot plan`
//! (the binary's `cli::plan`) shows that same route. See `docs/planner.md`.
//!
//! # Public surface
//! Planning ([`plan_mission`], [`plan_to`]), its
//! configuration ([`config`]), its result ([`plan`]) and error ([`PlanError`]), and the
//! geometry the rest of the crate draws or checks with: the hex grid ([`hex`]) and the fence
//! zones in local metres ([`zones`]).
//!
//! # Internals (private)
//! `mission` → `legs` (one search per leg on a built `lattice`) → `search` (A*: `state` ids,
//! `query`, `expand`, `nodes`, `queue`, `heuristic`, and `chain` for Algorithm 2) → `assemble`
//! (maneuver chain, speed profile, time stamps); `moves` (macro moves, costs, limits) and
//! `speed` (intervals, Algorithms 1 and 2) underneath.
//! The property tests and `benches/planner.rs` reach the search through [`internals`], which is
//! hidden from the docs and not part of the API.

mod assemble;
pub mod config;
mod error;
pub mod hex;
mod lattice;
mod legs;
pub mod levels;
pub mod mission;
mod moves;
pub mod plan;
mod search;
mod speed;
mod waypoint;
pub mod zones;

pub use config::{Heuristic, PlannerConfig, SpeedAlgorithm, VehicleMode};
pub use error::PlanError;
pub use mission::{StartState, Waypoint, plan_mission, plan_to};
pub use plan::{LegInfo, Maneuver, Plan, PlanPoint};
pub use speed::Dynamics;

/// Not an API: the search internals that `tests/it/planner_props.rs`, `tests/it/planner_unit.rs` and
/// `benches/planner.rs` drive directly (a lattice built by hand, one leg's A*, the speed
/// algorithms on synthetic chains). Hidden from the docs; nothing else may use it.
#[doc(hidden)]
pub mod internals {
    pub use super::lattice::{Lattice, Window};
    pub use super::legs::{plan_on_lattice, queue_span};
    pub use super::levels::LevelGrid;
    pub use super::moves::{Limits, MoveTable};
    pub use super::search::heuristic::GoalHeuristic;
    pub use super::search::{LegPath, LegQuery, SearchFailure, Searcher, State};
    pub use super::speed::{Interval, Step, StepKind, check_profile, exact_chain, faithful_chain};
}
