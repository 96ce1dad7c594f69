//! hexpilot: a simulated helicopter autopilot that speaks MAVLink over UDP like PX4, plans
//! missions on a honeycomb of hexagonal cells and flies a 6-DOF helicopter model.
//!
//! # Layout
//! The core is pure (no tokio, no sockets, no clock): every function takes simulated time
//! [`time::SimTime`] and inputs and returns outputs. Data flows one way each tick:
//! link → [`protocol`] → [`mission`] → [`planner`] → [`guidance`] → [`control`] →
//! [`dynamics`] → [`telemetry`] → link. [`vehicle`] owns the one vehicle and [`world`] joins
//! it to its links' protocol services and telemetry. Only `runtime` (feature `runtime`) reads
//! the wall clock and owns sockets.
#![warn(missing_docs)]

pub mod control;
pub mod dynamics;
pub mod geo;
pub mod guidance;
pub mod mav;
pub mod mission;
pub mod mission_file;
pub mod params;
pub mod persist;
pub mod planner;
pub mod protocol;
#[cfg(feature = "runtime")]
pub mod runtime;
pub mod smoothing;
pub mod telemetry;
pub mod time;
pub mod vehicle;
pub mod world;
