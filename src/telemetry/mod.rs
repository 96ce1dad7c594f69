//! Telemetry: which messages are due on each link ([`scheduler`]) and how the vehicle state
//! becomes MAVLink messages ([`encode`]). Both pure.
pub mod encode;
pub mod scheduler;
