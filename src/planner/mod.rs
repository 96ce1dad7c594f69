//! The honeycomb planner: A* over hexagonal cells stacked in flight levels, with 12 headings,
//! the paper's Straight/Turn/Pitch maneuvers and per-node speed intervals (Chrpa & Komenda,
//! ICAART 2011). See `docs/planner.md` for the model and every deviation from the paper.

pub mod hex;
