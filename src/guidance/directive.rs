//! What the vehicle asks of the closed-loop helicopter each physics step.

use super::path::RefPath;
use super::target::{AttitudeTarget, TrackTarget};
use crate::time::SimTime;
use nalgebra::Vector3;

/// A guidance directive, re-sent by the caller every step (the helicopter keeps the memory).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Directive<'a> {
    /// Disarmed: engine off, rotor spools down, all controls neutral.
    MotorsOff,
    /// Armed on the ground: rotor at nominal speed, collective at zero lift (η = 0).
    Idle,
    /// Hold a position (NED, m; the altitude is part of it) and heading (rad).
    HoldPosition {
        /// Position to hold, NED relative to home, m.
        pos_ned_m: Vector3<f64>,
        /// Heading, rad (0 = north, positive east).
        yaw_rad: f64,
    },
    /// Climb (or descend) to a position at the bounded climb rate, keeping the heading; takes
    /// off when on the ground.
    ClimbTo {
        /// Target position, NED relative to home, m.
        pos_ned_m: Vector3<f64>,
    },
    /// Follow a reference path whose time 0 (the first point's `t_s`) is simulated time `start`.
    FollowPath {
        /// The path.
        path: &'a RefPath,
        /// Simulated time at which the path's first time stamp applies.
        start: SimTime,
    },
    /// Track a target set from outside (offboard setpoint, sticks, orbit), re-sent every step.
    Track(TrackTarget),
    /// Fly an attitude and thrust set from outside (offboard attitude setpoint, sticks),
    /// re-sent every step: the stabilisers and the collective, no position or velocity loop.
    Attitude(AttitudeTarget),
    /// Descend at a bounded rate over (north, east) until ground contact, then idle.
    Land {
        /// North of the landing point, m.
        north_m: f64,
        /// East of the landing point, m.
        east_m: f64,
    },
}

impl Directive<'_> {
    /// A key that changes whenever the follower's memory must restart.
    pub(crate) fn mode_key(&self) -> (u8, u64, usize) {
        match self {
            Directive::MotorsOff => (0, 0, 0),
            Directive::Idle => (1, 0, 0),
            Directive::HoldPosition { .. } => (2, 0, 0),
            Directive::ClimbTo { .. } => (3, 0, 0),
            Directive::FollowPath { path, start } => (4, start.as_micros(), path.len()),
            Directive::Land { .. } => (5, 0, 0),
            Directive::Track(_) => (6, 0, 0),
            Directive::Attitude(_) => (7, 0, 0),
        }
    }
}
