//! Fixed-step semi-implicit (symplectic) Euler, in ArduPilot SITL's order, with quaternion
//! renormalisation.
//!
//! Order of one step of length `dt`:
//! 1. `ω̇ = I⁻¹(M − ω × Iω)` (Euler's rigid-body equation, body frame), `ω ← ω + ω̇·dt`;
//! 2. `q ← q ⊗ exp(½ ω̃ dt)` with the new body rates, then `q ← q/‖q‖`;
//! 3. `v ← v + (F/m)·dt`;
//! 4. `p ← p + v·dt` with the new velocity.
//!
//! The method is first order: the global error after a fixed time halves when `dt` halves.

use super::forces::Wrench;
use super::state::RigidBodyState;
use nalgebra::{UnitQuaternion, Vector3};

/// Advances `state` by `dt_s` under `wrench` for a body of `mass_kg` and principal inertia
/// `inertia_kgm2` (FRD axes).
#[inline]
pub fn step(
    state: &mut RigidBodyState,
    wrench: &Wrench,
    mass_kg: f64,
    inertia_kgm2: &[f64; 3],
    dt_s: f64,
) {
    let w = state.rate_frd_radps;
    let iw = Vector3::new(inertia_kgm2[0] * w.x, inertia_kgm2[1] * w.y, inertia_kgm2[2] * w.z);
    let net = wrench.moment_frd_nm - w.cross(&iw);
    let alpha =
        Vector3::new(net.x / inertia_kgm2[0], net.y / inertia_kgm2[1], net.z / inertia_kgm2[2]);
    state.rate_frd_radps += alpha * dt_s;
    let delta = UnitQuaternion::from_scaled_axis(state.rate_frd_radps * dt_s);
    state.att_frd_to_ned = renormalised(state.att_frd_to_ned * delta);
    state.vel_ned_mps += wrench.force_ned_n * (dt_s / mass_kg);
    state.pos_ned_m += state.vel_ned_mps * dt_s;
}

/// `q` scaled back to unit norm (removes the rounding drift of repeated products).
#[inline]
pub fn renormalised(q: UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(q.into_inner())
}
