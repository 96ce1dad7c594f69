//! Guidance: turns a [`Directive`] (hold, climb, follow a time-parameterised path, land) into
//! controller setpoints. The closed-loop helicopter that flies directives is
//! `crate::vehicle::helicopter::Helicopter`.

pub mod directive;
pub mod follower;
pub mod path;
pub mod profile;
pub mod target;

pub use directive::Directive;
pub use follower::{PathFollower, PathStatus};
pub use path::{RefPath, RefPoint};
pub use profile::{ProfileSpec, trapezoid_path};
pub use target::{AttitudeTarget, TrackTarget};

/// Why a reference path was rejected.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum GuidanceError {
    /// No points.
    #[error("reference path rejected: it has no points; give at least one point")]
    EmptyPath,
    /// A point has a non-finite field or a negative speed.
    #[error("reference path rejected: point {index} has a non-finite value or a negative speed")]
    BadPoint {
        /// Index of the point.
        index: usize,
    },
    /// Time stamps decrease.
    #[error(
        "reference path rejected: point {index} has time {t_s} s, earlier than the point before it; time stamps must not decrease"
    )]
    TimeGoesBack {
        /// Index of the point.
        index: usize,
        /// Its time stamp, s.
        t_s: f64,
    },
}
