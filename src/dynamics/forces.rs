//! Forces and moments on the airframe for given actuators, rotor speed and wind.
//!
//! Implemented equations (see docs/dynamics.md §2 for derivations and deviations):
//! * main-rotor lift `T = ½ρ(s·v)²S·C_L(η + (w − v_i)/(s·v))` along body −z, with `s` the
//!   rotor speed fraction, `v` the r.m.s. blade speed, `w` the body-z air speed and `v_i` the
//!   momentum-theory induced velocity (see [`main_thrust_n`]);
//! * cyclic moments `M_x = 2·L_r(σx)·r/2`, `M_y = 2·L_r(σy)·r/2`, `L_r` on half the blade area;
//! * tail moment `M_z = L_t(τ)·l` and the main-rotor torque reaction `+Q(T)` on body z;
//! * rotor rate damping `−s·I·ω/τ_d`; body-axis quadratic drag and a linear H-force term;
//! * gravity `m·g` along NED down.

use super::GRAVITY_MPS2;
use super::airframe::{Airframe, RotorCoefficients};
use super::state::{Actuators, RigidBodyState};
use nalgebra::Vector3;

/// Largest inflow angle correction, rad (keeps the small-angle inflow model bounded).
const MAX_INFLOW_RAD: f64 = 0.3;

/// The total load on the airframe at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench {
    /// Total force including gravity, NED, N.
    pub force_ned_n: Vector3<f64>,
    /// Total moment about the body axes, FRD, N·m.
    pub moment_frd_nm: Vector3<f64>,
    /// Main-rotor thrust magnitude (positive lifts), N.
    pub thrust_n: f64,
}

/// Main-rotor thrust for blade angle `eta_rad`, body-z air speed `body_w_mps` (positive when
/// air flows up through the disk, i.e. descending) and rotor speed fraction `speed_frac`, N.
///
/// The attack angle is reduced by the inflow angle `(v_i − w)/(s·v)`, where the induced
/// velocity `v_i = c·√T` (`c = 1/√(2ρA)`) depends on the thrust itself. With the rising branch
/// `T = K·(η₀ − c√T/V)` (`K = ½ρ(sv)²S·k_a`, `V = s·v`, `η₀ = η + w/V`) this is a quadratic in
/// `√T`, solved in closed form; the piecewise C_L (stall) is then applied at that attack angle.
#[inline]
pub fn main_thrust_n(
    af: &Airframe,
    rc: &RotorCoefficients,
    eta_rad: f64,
    body_w_mps: f64,
    speed_frac: f64,
) -> f64 {
    let q = rc.main_lift_per_cl_n * speed_frac * speed_frac;
    let blade_speed = (rc.main_blade_speed_mps * speed_frac).max(1e-6);
    let eta0 = eta_rad + (body_w_mps / blade_speed).clamp(-MAX_INFLOW_RAD, MAX_INFLOW_RAD);
    let k = q * af.lift_curve.slope_per_rad;
    if eta0 <= 0.0 || k <= 0.0 {
        return q * af.lift_curve.coefficient(eta0);
    }
    let b = k * rc.induced_per_root_n / blade_speed;
    let root_t = 0.5 * (-b + (b * b + 4.0 * k * eta0).sqrt());
    let eta = eta0 - rc.induced_per_root_n * root_t / blade_speed;
    q * af.lift_curve.coefficient(eta)
}

/// Computes the [`Wrench`] for `state` under actuators `act` (already clamped), rotor speed
/// fraction `speed_frac` (0..1 of nominal) and wind `wind_ned_mps`.
#[inline]
pub fn wrench(
    af: &Airframe,
    rc: &RotorCoefficients,
    state: &RigidBodyState,
    act: &Actuators,
    speed_frac: f64,
    wind_ned_mps: &Vector3<f64>,
) -> Wrench {
    let q = &state.att_frd_to_ned;
    let air_ned = state.vel_ned_mps - wind_ned_mps;
    let air_frd = q.inverse_transform_vector(&air_ned);
    let s2 = speed_frac * speed_frac;
    let curve = &af.lift_curve;

    let thrust_n =
        main_thrust_n(af, rc, af.collective_angle_rad(act.collective), air_frd.z, speed_frac);

    let cyc = rc.cyclic_moment_per_cl_nm * s2;
    let sigma_x = act.cyclic_roll * af.cyclic_max_rad;
    let sigma_y = act.cyclic_pitch * af.cyclic_max_rad;
    let tail_nm = rc.tail_moment_per_cl_nm * s2 * curve.coefficient(act.tail * af.tail_max_rad);
    let reaction_nm = rc.main_torque_nm(thrust_n, speed_frac);
    let i = &af.inertia_kgm2;
    let w = &state.rate_frd_radps;
    let damp = speed_frac * rc.rate_damping_per_s;
    let moment_frd_nm = Vector3::new(
        cyc * curve.coefficient(sigma_x) - damp * i[0] * w.x,
        cyc * curve.coefficient(sigma_y) - damp * i[1] * w.y,
        tail_nm + reaction_nm - damp * i[2] * w.z,
    );

    let half_rho = 0.5 * af.air_density_kgpm3;
    let a = &af.drag_area_m2;
    let drag_frd = Vector3::new(
        -half_rho * a[0] * air_frd.x.abs() * air_frd.x,
        -half_rho * a[1] * air_frd.y.abs() * air_frd.y,
        -half_rho * a[2] * air_frd.z.abs() * air_frd.z,
    );
    let body_force = drag_frd + Vector3::new(0.0, 0.0, -thrust_n);
    let force_ned_n = q.transform_vector(&body_force)
        - air_ned * (af.mass_kg * af.linear_drag_per_s)
        + Vector3::new(0.0, 0.0, af.mass_kg * GRAVITY_MPS2);
    Wrench { force_ned_n, moment_frd_nm, thrust_n }
}
