//! Shaft power the main rotor draws, W: what the battery pays for (src/vehicle/battery.rs).
//!
//! The torque reaction in [`super::forces`] uses the hover inflow `v_i = √(T/2ρA)`; power uses
//! the same thrust, disk and profile constants but the forward-flight inflow, so that a
//! helicopter in cruise pays less than in hover (translational lift):
//! * induced: `κ·T·v_i` with Glauert's inflow `v_i = v_h² / √(V_h² + (V_c + v_i)²)`, `v_h` the
//!   hover inflow, `V_h` the in-plane and `V_c` the axial air speed through the disk (body
//!   axes: the disk tilted into forward flight meets the air from above);
//! * axial: `T·V_c`: climbing, and in level flight the tilt's share `T·V·sin α`, which in
//!   steady flight is the work against the drag the model applies (body drag, H-force); induced
//!   plus axial never below zero (a descending rotor still pays its profile power, it never
//!   charges the pack);
//! * profile: `P₀·(1 + 4.65·μ²)`, `μ = V_h/(ΩR)` the advance ratio.
//!
//! At zero air speed this equals `Q(T)·Ω` of the torque reaction. The tail rotor's power is
//! neglected (a few per cent of the main rotor's). See docs/dynamics.md.

use super::airframe::Airframe;
use super::state::RigidBodyState;
use nalgebra::Vector3;

/// Fixed-point iterations of Glauert's inflow (converges to < 0.1 % in a few).
const INFLOW_ITERATIONS: usize = 8;

/// Main-rotor shaft power, W, at thrust `thrust_n` and rotor speed fraction `speed_frac` for
/// the body state `state` in wind `wind_ned_mps`.
pub fn main_rotor_power_w(
    af: &Airframe,
    state: &RigidBodyState,
    thrust_n: f64,
    speed_frac: f64,
    wind_ned_mps: &Vector3<f64>,
) -> f64 {
    if speed_frac <= 1e-3 {
        return 0.0;
    }
    let air_ned = state.vel_ned_mps - wind_ned_mps;
    let air_frd = state.att_frd_to_ned.inverse_transform_vector(&air_ned);
    let in_plane_mps = air_frd.xy().norm();
    // Body-z air speed is positive when air flows up through the disk (descending).
    let climb_mps = -air_frd.z;
    let t = thrust_n.max(0.0);
    let v_i = induced_velocity_mps(af.induced_velocity_mps(t), in_plane_mps, climb_mps);
    let induced_w = (af.induced_factor * t * v_i + t * climb_mps).max(0.0);
    let tip = af.main_tip_speed_mps * speed_frac;
    let mu = in_plane_mps / tip;
    let area = af.main_disk_area_m2();
    let profile_w =
        af.air_density_kgpm3 * area * tip.powi(3) * af.main_solidity * af.profile_drag_cd0 / 8.0
            * (1.0 + 4.65 * mu * mu);
    induced_w + profile_w
}

/// Glauert's inflow for hover inflow `v_h`, in-plane speed `v_h_plane` and climb speed `v_c`,
/// m/s; bounded to 2·v_h near the vortex ring (descent at about the hover inflow).
fn induced_velocity_mps(v_h: f64, in_plane_mps: f64, climb_mps: f64) -> f64 {
    if v_h <= 0.0 {
        return 0.0;
    }
    let mut v_i = v_h;
    for _ in 0..INFLOW_ITERATIONS {
        let axial = climb_mps + v_i;
        let through = (in_plane_mps * in_plane_mps + axial * axial).sqrt().max(0.5 * v_h);
        v_i = 0.5 * (v_i + v_h * v_h / through);
    }
    v_i
}

#[cfg(test)]
mod tests {
    use super::*;

    fn level(vel_ned_mps: Vector3<f64>) -> RigidBodyState {
        let mut s = RigidBodyState::at_rest(Vector3::new(0.0, 0.0, -30.0), 0.0);
        s.vel_ned_mps = vel_ned_mps;
        s
    }

    #[test]
    fn hover_equals_the_torque_reaction_power() {
        let af = Airframe::default();
        let w = af.weight_n();
        let p = main_rotor_power_w(&af, &level(Vector3::zeros()), w, 1.0, &Vector3::zeros());
        let q = af.main_torque_nm(w, 1.0) * af.main_omega_radps();
        assert!((p - q).abs() / q < 1e-3, "hover {p:.0} W vs Q*Omega {q:.0} W");
    }

    #[test]
    fn cruise_costs_less_than_hover_and_climb_more() {
        let af = Airframe::default();
        let w = af.weight_n();
        let calm = Vector3::zeros();
        let hover = main_rotor_power_w(&af, &level(calm), w, 1.0, &calm);
        let cruise = main_rotor_power_w(&af, &level(Vector3::new(10.0, 0.0, 0.0)), w, 1.0, &calm);
        let climb = main_rotor_power_w(&af, &level(Vector3::new(0.0, 0.0, -3.0)), w, 1.0, &calm);
        assert!(cruise < 0.95 * hover, "cruise {cruise:.0} W, hover {hover:.0} W");
        assert!(climb > hover, "climb {climb:.0} W, hover {hover:.0} W");
        let stopped = main_rotor_power_w(&af, &level(calm), w, 0.0, &calm);
        assert_eq!(stopped, 0.0);
    }
}
