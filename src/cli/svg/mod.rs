//! The SVG pictures: a plan over its honeycomb (`hexpilot plan --svg`), and two tracks over the
//! zones (`hexpilot smooth --svg`, `hexpilot fly --svg`).
pub mod plan;
pub mod traj;
