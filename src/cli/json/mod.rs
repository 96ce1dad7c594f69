//! The JSON outputs of `hexpilot plan` (`plan.json`) and `hexpilot smooth` (`traj.json`): the
//! contract formats read by tools and tests.
pub mod plan;
pub mod traj;
