//! The honeycomb planner: A* over hexagonal cells stacked in flight levels, with 12 headings,
//! the paper's Straight/Turn/Pitch maneuvers and per-node speed intervals (Chrpa & Komenda,
//! "Smoothed Hex-Grid Trajectory Planning Using Helicopter Dynamics", ICAART 2011).
//!
//! Pure: no I/O, no clock. Entry points: [`plan_mission`] (leg by leg from a start state),
//! [`plan_to`] (one leg, for goto/Return) and [`plan_items`] (mission items as uploaded or read
//! from a file). The shell of `hexpilot plan` (files, wall clock, JSON and SVG) is the binary's
//! `cli::plan`. See `docs/planner.md`.

mod assemble;
pub mod config;
pub mod error;
mod expand;
pub mod fastdiv;
pub mod heuristic;
pub mod hex;
pub mod lattice;
pub mod mission;
pub mod moves;
pub mod nodes;
pub mod plan;
pub mod queue;
pub mod route;
pub mod search;
pub mod search_chain;
pub mod speed;
pub mod zones;

pub use config::{Heuristic, PlannerConfig, SpeedAlgorithm, VehicleMode};
pub use error::PlanError;
pub use mission::{StartState, Waypoint, plan_mission, plan_on_lattice, plan_to};
pub use plan::{Maneuver, Plan, PlanPoint};
pub use route::{Route, plan_items, route_from_items};
