//! Control allocation: turns commanded accelerations into actuator fractions by inverting the
//! model's lift and moment equations for the known airframe (dynamic inversion).
//!
//! * collective: `T = m(g + a_up)/(cosφ·cosθ)` → `C_L = T/(½ρ(sv)²S)` → η on the rising branch,
//!   plus the inflow angle `(v_i(T) − w)/(s·v)` (induced velocity and the *reference* climb
//!   rate as `w`);
//! * cyclic: `M = I·α + s·I·ω/τ_d + (ω × Iω)` → `σ = M/(k_a·½ρ(sv)²S·r/2)`;
//! * tail: `M_z = I_z·α_z + s·I_z·r/τ_d − Q(T)` → `τ = M_z/(k_a·½ρ(sv_t)²S_t·l)`.

use crate::dynamics::{Airframe, GRAVITY_MPS2, RotorCoefficients};
use nalgebra::Vector3;

/// Smallest cos(roll)·cos(pitch) used to tilt-compensate the thrust.
const MIN_TILT_COS: f64 = 0.5;
/// Smallest rotor speed fraction used in the inversions (avoids dividing by zero at spool-up).
const MIN_SPEED_FRAC: f64 = 0.05;

/// Collective fraction (unclamped) for vertical acceleration `accel_up_mps2` at the attitude
/// with `tilt_cos` = cos φ·cos θ, rotor speed fraction `speed_frac` and body-z air speed
/// `body_w_mps` (expected body-z air speed, positive when air flows up through the disk, i.e.
/// descending). Also returns the commanded thrust, N.
#[inline]
pub fn collective(
    af: &Airframe,
    rc: &RotorCoefficients,
    accel_up_mps2: f64,
    tilt_cos: f64,
    speed_frac: f64,
    body_w_mps: f64,
) -> (f64, f64) {
    let s = speed_frac.max(MIN_SPEED_FRAC);
    let thrust_n =
        (af.mass_kg * (GRAVITY_MPS2 + accel_up_mps2) / tilt_cos.max(MIN_TILT_COS)).max(0.0);
    let cl = thrust_n / (rc.main_lift_per_cl_n * s * s);
    let inflow =
        (body_w_mps - rc.induced_per_root_n * thrust_n.sqrt()) / (rc.main_blade_speed_mps * s);
    let eta = af.lift_curve.angle_for(cl) - inflow;
    (af.collective_for_angle(eta), thrust_n)
}

/// Cyclic (roll, pitch) and tail fractions (unclamped) for body angular acceleration
/// `alpha_frd` at body rates `rate_frd`, rotor speed `speed_frac` and thrust `thrust_n`.
#[inline]
pub fn moments(
    af: &Airframe,
    rc: &RotorCoefficients,
    alpha_frd: &Vector3<f64>,
    rate_frd: &Vector3<f64>,
    speed_frac: f64,
    thrust_n: f64,
) -> (f64, f64, f64) {
    let s = speed_frac.max(MIN_SPEED_FRAC);
    let i = &af.inertia_kgm2;
    let damp = speed_frac * rc.rate_damping_per_s;
    let w = rate_frd;
    let iw = Vector3::new(i[0] * w.x, i[1] * w.y, i[2] * w.z);
    let gyro = w.cross(&iw);
    let mx = i[0] * alpha_frd.x + damp * i[0] * w.x + gyro.x;
    let my = i[1] * alpha_frd.y + damp * i[1] * w.y + gyro.y;
    let mz =
        i[2] * alpha_frd.z + damp * i[2] * w.z + gyro.z - rc.main_torque_nm(thrust_n, speed_frac);
    let curve = &af.lift_curve;
    let cyc = rc.cyclic_moment_per_cl_nm * s * s;
    let tail = rc.tail_moment_per_cl_nm * s * s;
    (
        curve.angle_for(mx / cyc) / af.cyclic_max_rad,
        curve.angle_for(my / cyc) / af.cyclic_max_rad,
        curve.angle_for(mz / tail) / af.tail_max_rad,
    )
}
