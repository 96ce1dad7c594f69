//! Ground contact: the vehicle rests on flat ground at `ground_down_m` without bouncing or
//! sinking.
//!
//! Model (deliberately kinematic, not a spring–damper, so it never oscillates): while resting,
//! the vehicle stays put unless the net force points up; when an integrated step ends at or
//! below the ground moving down, the contact point is placed on the ground, all velocity and
//! body rates are removed (skid friction, no restitution) and the attitude is levelled keeping
//! the heading.

use super::state::RigidBodyState;
use nalgebra::{UnitQuaternion, Vector3};

/// Whether a vehicle resting on the ground stays there under total NED force `force_ned_n`.
#[inline]
pub fn stays_down(force_ned_n: &Vector3<f64>) -> bool {
    force_ned_n.z >= 0.0
}

/// Puts `state` at rest on the ground at `ground_down_m`, level, keeping position and heading.
pub fn rest_on_ground(state: &mut RigidBodyState, ground_down_m: f64) {
    let (_, _, yaw) = state.euler_rad();
    state.pos_ned_m.z = ground_down_m;
    state.vel_ned_mps = Vector3::zeros();
    state.rate_frd_radps = Vector3::zeros();
    state.att_frd_to_ned = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
}

/// After a free step: resolves ground penetration. Returns whether the vehicle touched down.
pub fn resolve(state: &mut RigidBodyState, ground_down_m: f64) -> bool {
    if state.pos_ned_m.z >= ground_down_m {
        rest_on_ground(state, ground_down_m);
        true
    } else {
        false
    }
}
