//! Telemetry: which messages are due on each link ([`scheduler`], within the rate floors and
//! per-link budget of [`rates`]), the bounded queue in front of a link ([`outbox`]) and how the
//! vehicle state becomes MAVLink messages ([`encode`]). All pure.
pub mod encode;
pub mod modes;
pub mod outbox;
pub mod rates;
pub mod scheduler;
