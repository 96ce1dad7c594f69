//! The I/O shell's link pieces: UDP sockets with their peer tables, and the tlog recorder.
pub mod tlog;
#[cfg(feature = "runtime")]
pub mod udp;
