//! Physics checks of the open-loop helicopter model: free fall, quaternion norm, integrator
//! order, ground contact, torque-free rotation and hover trim.

use hexpilot::dynamics::{Actuators, Airframe, GRAVITY_MPS2, HeliModel, RigidBodyState};
use nalgebra::{UnitQuaternion, Vector3};

const DT_S: f64 = 1.0 / 400.0;

fn airborne(af: Airframe, alt_m: f64) -> HeliModel {
    HeliModel::new(af, RigidBodyState::at_rest(Vector3::new(0.0, 0.0, -alt_m), 0.0), 0.0)
}

fn no_drag(mut af: Airframe) -> Airframe {
    af.drag_area_m2 = [0.0; 3];
    af.linear_drag_per_s = 0.0;
    af
}

/// Open-loop actuators giving thrust = weight and zero net yaw moment at nominal rpm in hover.
fn hover_trim(af: &Airframe) -> Actuators {
    let cl = af.weight_n() / af.main_lift_per_cl_n();
    let eta = af.lift_curve.angle_for(cl)
        + af.induced_velocity_mps(af.weight_n()) / af.main_blade_speed_mps();
    let q_nm = af.main_torque_nm(af.weight_n(), 1.0);
    let tail_cl = -q_nm / af.tail_moment_per_cl_nm();
    Actuators {
        collective: af.collective_for_angle(eta),
        cyclic_roll: 0.0,
        cyclic_pitch: 0.0,
        tail: af.lift_curve.angle_for(tail_cl) / af.tail_max_rad,
        rotor_on: true,
    }
}

#[test]
fn rotor_off_free_fall_matches_half_g_t_squared() {
    let mut m = airborne(no_drag(Airframe::default()), 500.0);
    let off = Actuators::default();
    let steps = 1200; // 3 s
    for _ in 0..steps {
        m.step(&off, &Vector3::zeros(), DT_S);
    }
    let t = steps as f64 * DT_S;
    let fallen = m.state().pos_ned_m.z + 500.0;
    let exact = 0.5 * GRAVITY_MPS2 * t * t;
    // Semi-implicit Euler overshoots by exactly g·dt·t/2 for constant acceleration.
    let bound = GRAVITY_MPS2 * DT_S * t;
    assert!((fallen - exact).abs() <= bound, "fell {fallen} m, ½gt² = {exact} m, bound {bound}");
    assert!((m.state().vel_ned_mps.z - GRAVITY_MPS2 * t).abs() < 1e-9);
    assert!(m.state().pos_ned_m.xy().norm() < 1e-12);

    // With drag the fall is shorter, but the flat-plate area of the fuselage and disk from below (HELI_DRAG_Z) takes at most a quarter.
    let mut d = airborne(Airframe::default(), 500.0);
    for _ in 0..steps {
        d.step(&off, &Vector3::zeros(), DT_S);
    }
    let fallen_drag = d.state().pos_ned_m.z + 500.0;
    assert!(fallen_drag < fallen && fallen_drag > 0.75 * exact, "{fallen_drag}");
}

#[test]
fn quaternion_norm_stays_one_over_a_million_steps() {
    let af = Airframe::default();
    let mut m = airborne(af, 1.0e6);
    m.set_rotor_speed(1.0);
    let mut act = hover_trim(&af);
    let mut worst = 0.0f64;
    for k in 0..1_000_000u32 {
        let t = f64::from(k) * DT_S;
        act.cyclic_roll = 0.3 * (0.7 * t).sin();
        act.cyclic_pitch = 0.2 * (1.3 * t).cos();
        act.tail = 0.1 * (0.4 * t).sin();
        m.step(&act, &Vector3::zeros(), DT_S);
        worst = worst.max((m.state().att_frd_to_ned.coords.norm() - 1.0).abs());
    }
    assert!(worst < 1e-9, "worst quaternion norm error {worst}");
    assert!(m.state().rate_frd_radps.norm() > 0.01, "the test must actually rotate");
}

/// Final position after 10 s of a smooth open-loop manoeuvre with step `dt_s`.
fn manoeuvre_end(dt_s: f64) -> Vector3<f64> {
    let af = Airframe::default();
    let mut m = airborne(af, 300.0);
    m.set_rotor_speed(1.0);
    let trim = hover_trim(&af);
    let steps = (10.0 / dt_s).round() as u32;
    for k in 0..steps {
        let t = f64::from(k) * dt_s;
        let act = Actuators {
            collective: trim.collective + 0.05 * (0.5 * t).sin(),
            cyclic_roll: trim.cyclic_roll + 0.004 * (0.8 * t).sin(),
            cyclic_pitch: -0.003 * (0.6 * t).sin(),
            ..trim
        };
        m.step(&act, &Vector3::zeros(), dt_s);
    }
    m.state().pos_ned_m
}

#[test]
fn halving_dt_changes_a_ten_second_flight_as_first_order_predicts() {
    let a = manoeuvre_end(1.0 / 100.0);
    let b = manoeuvre_end(1.0 / 200.0);
    let c = manoeuvre_end(1.0 / 400.0);
    let e1 = (a - b).norm();
    let e2 = (b - c).norm();
    let ratio = e1 / e2;
    // First order: halving dt halves the error, so successive differences shrink 2×.
    assert!((1.6..2.5).contains(&ratio), "e1 {e1} e2 {e2} ratio {ratio}");
    assert!(e2 < 0.5, "400 Hz vs 200 Hz differ by {e2} m over 10 s");
    assert!((a - c).norm() > 1e-6, "the manoeuvre must move");
}

#[test]
fn resting_vehicle_neither_sinks_nor_bounces() {
    let af = Airframe::default();
    let mut m = HeliModel::new(af, RigidBodyState::at_rest(Vector3::new(5.0, 6.0, 0.0), 1.0), 0.0);
    assert!(m.on_ground());
    let idle = Actuators {
        collective: af.collective_for_angle(0.0),
        rotor_on: true,
        ..Default::default()
    };
    for _ in 0..4000 {
        m.step(&idle, &Vector3::zeros(), DT_S);
        assert_eq!(m.state().pos_ned_m.z, 0.0);
        assert!(m.on_ground());
    }
    assert_eq!(m.state().pos_ned_m.x, 5.0);
    assert!((m.state().euler_rad().2 - 1.0).abs() < 1e-12);
}

#[test]
fn dropped_vehicle_lands_without_bounce_and_stays() {
    let mut m = airborne(Airframe::default(), 2.0);
    let mut touched = false;
    for _ in 0..2000 {
        m.step(&Actuators::default(), &Vector3::zeros(), DT_S);
        let z = m.state().pos_ned_m.z;
        assert!(z <= 0.0, "sank to {z}");
        if touched {
            assert_eq!(z, 0.0, "bounced");
            assert_eq!(m.state().vel_ned_mps.norm(), 0.0);
        }
        touched |= m.on_ground();
    }
    assert!(touched);
}

#[test]
fn full_collective_lifts_off_from_the_ground() {
    let af = Airframe::default();
    let mut m = HeliModel::new(af, RigidBodyState::at_rest(Vector3::zeros(), 0.0), 0.0);
    m.set_rotor_speed(1.0);
    let act = Actuators { collective: 0.9, ..hover_trim(&af) };
    for _ in 0..400 {
        m.step(&act, &Vector3::zeros(), DT_S);
    }
    assert!(!m.on_ground());
    assert!(m.state().pos_ned_m.z < -1.0, "{}", m.state().pos_ned_m.z);
}

#[test]
fn torque_free_rotation_conserves_angular_momentum() {
    let af = Airframe { rate_damping_s: 1e12, ..no_drag(Airframe::default()) };
    let mut m = airborne(af, 1.0e6);
    let mut s = *m.state();
    s.rate_frd_radps = Vector3::new(0.3, 1.0, 0.2);
    m.set_state(s);
    let i = af.inertia_kgm2;
    let momentum = |st: &RigidBodyState| {
        let w = st.rate_frd_radps;
        st.att_frd_to_ned.transform_vector(&Vector3::new(i[0] * w.x, i[1] * w.y, i[2] * w.z))
    };
    let l0 = momentum(m.state());
    for _ in 0..4000 {
        m.step(&Actuators::default(), &Vector3::zeros(), 1.0 / 4000.0);
    }
    let l1 = momentum(m.state());
    assert!((l1 - l0).norm() / l0.norm() < 5e-3, "L0 {l0:?} L1 {l1:?}");
}

#[test]
fn trimmed_hover_holds_for_30_s_open_loop_on_both_airframes() {
    for af in [Airframe::default(), Airframe::small_5kg()] {
        let mut m = airborne(af, 100.0);
        m.set_rotor_speed(1.0);
        let trim = hover_trim(&af);
        for _ in 0..12_000 {
            let w = m.step(&trim, &Vector3::zeros(), DT_S);
            assert!(w.force_ned_n.norm() / af.mass_kg < 1e-6, "{:?}", w.force_ned_n);
            assert!(w.moment_frd_nm.norm() < 1e-6, "{:?}", w.moment_frd_nm);
        }
        let drift = (m.state().pos_ned_m - Vector3::new(0.0, 0.0, -100.0)).norm();
        assert!(drift < 1e-3, "mass {}: drifted {drift} m in 30 s", af.mass_kg);
    }
}

#[test]
fn yaw_shortcut_equals_the_euler_yaw() {
    for (r, p, y) in [(0.1, -0.2, 2.5), (-0.4, 0.3, -3.0), (0.0, 0.0, 0.7)] {
        let s = RigidBodyState {
            att_frd_to_ned: UnitQuaternion::from_euler_angles(r, p, y),
            ..RigidBodyState::at_rest(Vector3::zeros(), 0.0)
        };
        assert!((s.yaw_rad() - s.euler_rad().2).abs() < 1e-12);
    }
}

#[test]
fn quaternion_euler_and_heading_match_nalgebra() {
    for (r, p, y) in [(0.1, -0.2, 2.5), (-0.4, 0.3, -3.0), (0.0, 0.0, 0.7), (1.2, 1.3, -1.0)] {
        let q = UnitQuaternion::from_euler_angles(r, p, y);
        let s =
            RigidBodyState { att_frd_to_ned: q, ..RigidBodyState::at_rest(Vector3::zeros(), 0.0) };
        let (a, b, c) = s.euler_rad();
        let (ra, rb, rc) = q.euler_angles();
        assert!((a - ra).abs() < 1e-12 && (b - rb).abs() < 1e-12 && (c - rc).abs() < 1e-12);
        let (hc, hs) = s.heading_cos_sin();
        assert!((hc - y.cos()).abs() < 1e-12 && (hs - y.sin()).abs() < 1e-12);
    }
}

#[test]
fn rotation_exp_matches_axis_angle_for_small_and_large_angles() {
    use hexpilot::dynamics::integrator::rotation_exp;
    for v in [
        Vector3::new(1e-4, -2e-4, 3e-4),
        Vector3::new(0.05, 0.1, -0.12),
        Vector3::new(0.3, -1.0, 2.0),
    ] {
        let a = rotation_exp(&v);
        let b = UnitQuaternion::from_scaled_axis(v);
        assert!((a.coords - b.coords).norm() < 1e-12, "{v:?}");
    }
}
