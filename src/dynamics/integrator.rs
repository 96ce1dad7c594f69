//! Fixed-step semi-implicit (symplectic) Euler, in ArduPilot SITL's order, with quaternion
//! renormalisation.
//!
//! Order of one step of length `dt`:
//! 1. `ω̇ = I⁻¹(M − ω × Iω)` (Euler's rigid-body equation, body frame), `ω ← ω + ω̇·dt`;
//! 2. `q ← q ⊗ exp(½ ω̃ dt)` with the new body rates ([`rotation_exp`]), then `q ← q/‖q‖`;
//! 3. `v ← v + (F/m)·dt`;
//! 4. `p ← p + v·dt` with the new velocity.
//!
//! The method is first order: the global error after a fixed time halves when `dt` halves.

use super::forces::Wrench;
use super::state::RigidBodyState;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Advances `state` by `dt_s` under `wrench` for a body of inverse mass `inv_mass_per_kg` and
/// principal inertia `inertia_kgm2` (FRD axes; `inv_inertia` its reciprocals).
#[inline]
pub fn step(
    state: &mut RigidBodyState,
    wrench: &Wrench,
    inv_mass_per_kg: f64,
    inertia_kgm2: &[f64; 3],
    inv_inertia: &[f64; 3],
    dt_s: f64,
) {
    let w = state.rate_frd_radps;
    let iw = Vector3::new(inertia_kgm2[0] * w.x, inertia_kgm2[1] * w.y, inertia_kgm2[2] * w.z);
    let net = wrench.moment_frd_nm - w.cross(&iw);
    let alpha =
        Vector3::new(net.x * inv_inertia[0], net.y * inv_inertia[1], net.z * inv_inertia[2]);
    state.rate_frd_radps += alpha * dt_s;
    let delta = rotation_exp(&(state.rate_frd_radps * dt_s));
    state.att_frd_to_ned = renormalised(state.att_frd_to_ned * delta);
    state.vel_ned_mps += wrench.force_ned_n * (dt_s * inv_mass_per_kg);
    state.pos_ned_m += state.vel_ned_mps * dt_s;
}

/// Half-angle below which [`rotation_exp`] uses its Taylor series (error < 3e-13).
const TAYLOR_HALF_ANGLE_RAD: f64 = 0.1;

/// `exp(½ θ̃)`: the unit quaternion of the rotation vector `theta` (axis × angle, rad). For
/// small angles a Taylor series replaces sin/cos (the hot loop's common case).
#[inline]
pub fn rotation_exp(theta: &Vector3<f64>) -> UnitQuaternion<f64> {
    let half = theta * 0.5;
    let a2 = half.norm_squared();
    let (w, k) = if a2 < TAYLOR_HALF_ANGLE_RAD * TAYLOR_HALF_ANGLE_RAD {
        // cos a = 1 − a²/2 + a⁴/24 − a⁶/720; sin a / a = 1 − a²/6 + a⁴/120 − a⁶/5040.
        let w = 1.0 - a2 / 2.0 * (1.0 - a2 / 12.0 * (1.0 - a2 / 30.0));
        let k = 1.0 - a2 / 6.0 * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0));
        (w, k)
    } else {
        let a = a2.sqrt();
        let (s, c) = a.sin_cos();
        (c, s / a)
    };
    UnitQuaternion::new_unchecked(Quaternion::new(w, half.x * k, half.y * k, half.z * k))
}

/// `q` scaled back to unit norm (removes the rounding drift of repeated products).
#[inline]
pub fn renormalised(q: UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(q.into_inner())
}
