//! Control: a discretised PID, two attitude stabilisers (roll, pitch) and four movement PIDs
//! (height → collective, vx and vy → cyclic, yaw → tail rotor), paper §3.1–3.2.
//!
//! Every loop takes an explicit `dt` and returns its terms. Stabiliser and velocity loops are
//! combined in cascade on the cyclic (see [`cascade`]); the [`mixer`] inverts the airframe model
//! to turn commanded accelerations into actuator fractions.

pub mod cascade;
pub mod gains;
pub mod mixer;
pub mod pid;

pub use cascade::{AttitudeSetpoint, CascadeController, ControlTerms, Setpoint, wrap_angle_rad};
pub use gains::{Gains, GuidanceGains};
pub use pid::{Pid, PidGains, PidOutput};

/// Why a control step was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ControlError {
    /// The sensed state contains NaN or infinity.
    #[error(
        "control step refused: the sensed state is not finite (NaN or infinite); reset the vehicle state"
    )]
    NonFiniteState,
    /// The setpoint contains NaN or infinity.
    #[error(
        "control step refused: the setpoint is not finite (NaN or infinite); check the guidance input"
    )]
    NonFiniteSetpoint,
}
