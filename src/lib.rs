//! hexpilot: a simulated helicopter autopilot that speaks MAVLink over UDP like PX4, plans
//! missions on a honeycomb of hexagonal cells and flies a 6-DOF helicopter model.
//!
//! # Layout
//! The core is pure (no tokio, no sockets, no clock): every function takes simulated time
//! [`time::SimTime`] and inputs and returns outputs. Data flows one way each tick:
//! link → [`protocol`] → [`mission`] → [`planner`] → [`guidance`] → [`control`] →
//! [`dynamics`] → [`telemetry`] → link. Only `sim::runner` and `link` (feature `runtime`) read
//! the wall clock and own sockets.
#![warn(missing_docs)]

pub mod control;
pub mod dynamics;
pub mod flight;
pub mod geo;
pub mod guidance;
pub mod link;
pub mod mav;
pub mod mission;
pub mod mission_file;
pub mod params;
pub mod persist;
pub mod planner;
pub mod protocol;
pub mod sim;
pub mod smoothing;
pub mod telemetry;
pub mod time;
pub mod vehicle;
