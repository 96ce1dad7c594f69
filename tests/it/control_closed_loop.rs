//! Closed-loop tests of the controllers against the real model (no disturbances): hover for
//! 60 s, and steps in height, velocity and yaw that settle without sustained oscillation within
//! the times documented in docs/dynamics.md §4.

use hexpilot::control::{CascadeController, Gains, Setpoint};
use hexpilot::dynamics::{Airframe, HeliModel, PhysicsConfig, RigidBodyState};
use hexpilot::guidance::Directive;
use hexpilot::time::{SimDuration, SimTime};
use hexpilot::vehicle::helicopter::{Helicopter, StepError};
use nalgebra::{Vector2, Vector3};

/// Flies `directive` for `duration` from the test's clock `t`, moving it on.
fn fly_for(
    heli: &mut Helicopter,
    directive: &Directive,
    t: &mut SimTime,
    duration: SimDuration,
) -> Result<(), StepError> {
    let to = *t + duration;
    let r = heli.advance(directive, *t, to);
    *t = to;
    r
}

const DT_S: f64 = 1.0 / 400.0;

fn airframes() -> [(&'static str, Airframe); 2] {
    [("skeldar", Airframe::default()), ("small", Airframe::small_5kg())]
}

/// Runs the controller on the model from hover at 50 m for `secs`, sampling every step.
fn run(af: Airframe, secs: f64, sp: impl Fn(f64) -> Setpoint) -> Vec<(f64, RigidBodyState)> {
    let mut m =
        HeliModel::new(af, RigidBodyState::at_rest(Vector3::new(0.0, 0.0, -50.0), 0.0), 0.0);
    m.set_rotor_speed(1.0);
    let mut c = CascadeController::new(af, Gains::default());
    let mut out = Vec::new();
    let steps = (secs / DT_S).round() as u32;
    for k in 0..steps {
        let t = f64::from(k) * DT_S;
        let act = c.update(&sp(t), m.state(), m.rotor_speed_frac(), m.on_ground(), DT_S);
        let act = act.expect("finite state");
        m.step(&act, &Vector3::zeros(), DT_S);
        out.push((t + DT_S, *m.state()));
    }
    out
}

fn hover_sp(alt: f64, vel: Vector2<f64>, yaw: f64) -> Setpoint {
    Setpoint { alt_ref_m: alt, climb_ref_mps: 0.0, vel_ref_ne_mps: vel, yaw_ref_rad: yaw }
}

/// Checks a step response `y(t)` towards `target`: settled within `band` from `settle_s` on,
/// overshoot below 5 % of the step and no sustained oscillation.
fn assert_settles(name: &str, y: &[(f64, f64)], start: f64, target: f64, band: f64, settle_s: f64) {
    let step = target - start;
    let overshoot = y.iter().map(|(_, v)| (v - target) * step.signum()).fold(0.0f64, f64::max);
    assert!(overshoot <= 0.05 * step.abs(), "{name}: overshoot {overshoot} of step {step}");
    for (t, v) in y.iter().filter(|(t, _)| *t >= settle_s) {
        assert!(
            (v - target).abs() <= band,
            "{name}: at {t:.2} s value {v} not within {band} of {target}"
        );
    }
    let tail: Vec<f64> =
        y.iter().filter(|(t, _)| *t >= settle_s).map(|(_, v)| v - target).collect();
    let crossings = tail
        .windows(2)
        .filter(|w| w[0].signum() != w[1].signum() && w[0].abs() > band / 10.0)
        .count();
    assert!(crossings <= 2, "{name}: {crossings} oscillation crossings after settling");
}

#[test]
fn hover_holds_altitude_and_position_for_60_s_on_both_airframes() {
    for (name, af) in airframes() {
        let sp = |_t| hover_sp(50.0, Vector2::zeros(), 0.0);
        let trace = run(af, 60.0, sp);
        for (t, s) in &trace {
            let alt_err = (-s.pos_ned_m.z - 50.0).abs();
            let pos_err = s.pos_ned_m.xy().norm();
            assert!(alt_err < 0.3, "{name}: altitude error {alt_err} m at {t:.2} s");
            assert!(pos_err < 0.5, "{name}: position error {pos_err} m at {t:.2} s");
        }
    }
}

#[test]
fn hover_in_closed_loop_holds_for_60_s_on_both_airframes() {
    for (name, af) in airframes() {
        let start = Vector3::new(10.0, -5.0, -30.0);
        let mut sim = Helicopter::new(af, Gains::default(), PhysicsConfig::calm(), 7, start);
        let mut t = SimTime::ZERO;
        let cmd = Directive::HoldPosition { pos_ned_m: start, yaw_rad: 0.0 };
        for _ in 0..600 {
            fly_for(&mut sim, &cmd, &mut t, SimDuration::from_millis(100)).expect("step");
            let s = sim.true_state();
            assert!((s.pos_ned_m.z - start.z).abs() < 0.3, "{name}: alt {}", s.pos_ned_m.z);
            assert!((s.pos_ned_m - start).xy().norm() < 0.5, "{name}: pos {:?}", s.pos_ned_m);
        }
    }
}

#[test]
fn height_step_settles_within_5_s() {
    for (name, af) in airframes() {
        let trace = run(af, 20.0, |_t| hover_sp(55.0, Vector2::zeros(), 0.0));
        let y: Vec<(f64, f64)> = trace.iter().map(|(t, s)| (*t, -s.pos_ned_m.z)).collect();
        assert_settles(name, &y, 50.0, 55.0, 0.1, 5.0);
    }
}

#[test]
fn large_climb_is_rate_limited() {
    let g = Gains::default();
    let trace = run(Airframe::default(), 20.0, |_t| hover_sp(100.0, Vector2::zeros(), 0.0));
    let max_climb = trace.iter().map(|(_, s)| -s.vel_ned_mps.z).fold(0.0f64, f64::max);
    assert!(max_climb <= g.climb_max_mps * 1.15, "climbed at {max_climb} m/s");
    assert!(max_climb >= g.climb_max_mps * 0.8, "climbed at only {max_climb} m/s");
}

#[test]
fn velocity_step_settles_within_4_5_s() {
    for (name, af) in airframes() {
        let trace = run(af, 20.0, |_t| hover_sp(50.0, Vector2::new(5.0, 0.0), 0.0));
        let y: Vec<(f64, f64)> = trace.iter().map(|(t, s)| (*t, s.vel_ned_mps.x)).collect();
        assert_settles(name, &y, 0.0, 5.0, 0.1, 4.5);
        let alt_dev = trace.iter().map(|(_, s)| (-s.pos_ned_m.z - 50.0).abs()).fold(0.0, f64::max);
        assert!(alt_dev < 0.5, "{name}: altitude deviated {alt_dev} m while accelerating");
    }
}

#[test]
fn yaw_step_settles_within_3_5_s() {
    for (name, af) in airframes() {
        let target = 90f64.to_radians();
        let trace = run(af, 15.0, |_t| hover_sp(50.0, Vector2::zeros(), target));
        let y: Vec<(f64, f64)> = trace.iter().map(|(t, s)| (*t, s.euler_rad().2)).collect();
        assert_settles(name, &y, 0.0, target, 0.02, 3.5);
    }
}
