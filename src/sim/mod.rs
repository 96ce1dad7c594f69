//! The simulated vehicle as one pure state machine ([`world::SimWorld`]): MAVLink in, MAVLink
//! out, stepped in simulated time. The runtime (feature `runtime`) drives it from UDP sockets
//! and the wall clock.
pub mod clock;
pub mod commander;
pub mod commands;
pub mod flying;
pub mod outbound;
#[cfg(feature = "runtime")]
pub mod runner;
pub mod upload_check;
pub mod world;
