//! The I/O shell (feature `runtime`): the tokio loop that paces simulated time by the wall
//! clock and drives the [`crate::world::World`], the pacing arithmetic, UDP sockets with their
//! peer tables, and the tlog recorder. The only code that reads the wall clock or owns sockets
//! (with `cli` and `main.rs`).
pub mod clock;
pub mod planner_worker;
pub mod runner;
pub mod signing_store;
pub mod tlog;
pub mod udp;
