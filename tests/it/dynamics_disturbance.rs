//! Disturbances and determinism: same seed → bitwise-identical flights; different seeds
//! differ; each disturbance does what its parameter says; the vehicle still hovers and follows
//! a path in wind, gusts, sensor noise, actuator bias and delay.

use hexpilot::control::Gains;
use hexpilot::dynamics::{Actuators, Airframe, Disturbances, PhysicsConfig, RigidBodyState};
use hexpilot::guidance::{Directive, ProfileSpec, trapezoid_path};
use hexpilot::time::{SimDuration, SimTime};
use hexpilot::vehicle::helicopter::{Helicopter, StepError};
use nalgebra::Vector3;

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

fn bits(s: &RigidBodyState) -> Vec<u64> {
    let q = s.att_frd_to_ned.coords;
    s.pos_ned_m
        .iter()
        .chain(s.vel_ned_mps.iter())
        .chain(q.iter())
        .chain(s.rate_frd_radps.iter())
        .map(|v| v.to_bits())
        .collect()
}

/// Takes off and flies a short two-leg path with every disturbance on; records bits each 0.1 s.
fn disturbed_flight(seed: u64) -> Vec<Vec<u64>> {
    let corners = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(0.0, 0.0, -20.0),
        Vector3::new(120.0, 0.0, -20.0),
        Vector3::new(120.0, 80.0, -25.0),
    ];
    let spec = ProfileSpec {
        cruise_mps: 10.0,
        vertical_mps: 2.0,
        accel_mps2: 1.0,
        spacing_m: 20.0,
        acceptance_m: 4.0,
    };
    let path = trapezoid_path(&corners, &[0.0, 0.0, 3.0, 0.0], &spec).expect("path");
    let cfg = PhysicsConfig { glitch_per_h: 120.0, ..PhysicsConfig::default() };
    let mut sim =
        Helicopter::new(Airframe::default(), Gains::default(), cfg, seed, Vector3::zeros());
    let mut t = SimTime::ZERO;
    let cmd = Directive::FollowPath { path: &path, start: SimTime::ZERO };
    let mut out = Vec::new();
    for _ in 0..600 {
        fly_for(&mut sim, &cmd, &mut t, SimDuration::from_millis(100)).expect("step");
        let mut b = bits(sim.true_state());
        b.extend(bits(sim.sensed_state()));
        out.push(b);
    }
    out
}

#[test]
fn same_seed_gives_bitwise_identical_runs_and_other_seeds_differ() {
    let a = disturbed_flight(42);
    let b = disturbed_flight(42);
    assert_eq!(a, b);
    let c = disturbed_flight(43);
    assert_ne!(a, c);
}

#[test]
fn hover_in_wind_gusts_noise_bias_and_delay_stays_close() {
    for seed in [9, 33, 101] {
        for af in [Airframe::default(), Airframe::small_5kg()] {
            let cfg = PhysicsConfig { glitch_per_h: 0.0, ..PhysicsConfig::default() };
            let start = Vector3::new(0.0, 0.0, -30.0);
            let mut sim = Helicopter::new(af, Gains::default(), cfg, seed, start);
            let mut t = SimTime::ZERO;
            let cmd = Directive::HoldPosition { pos_ned_m: start, yaw_rad: 0.5 };
            fly_for(&mut sim, &cmd, &mut t, SimDuration::from_secs(20)).expect("settle");
            // The controllers follow the GPS, whose error (σ 0.3 m horizontal, 0.45 m vertical,
            // correlated over 5 s) dominates; add the gust response (measured over 8 seeds: at
            // most 1.7 m vertical, 1.0 m horizontal).
            for _ in 0..600 {
                fly_for(&mut sim, &cmd, &mut t, SimDuration::from_millis(100)).expect("step");
                let e = sim.true_state().pos_ned_m - start;
                let (z, xy) = (e.z.abs(), e.xy().norm());
                assert!(z < 2.1, "seed {seed} mass {}: altitude error {z} m", af.mass_kg);
                assert!(xy < 1.5, "seed {seed} mass {}: position error {xy} m", af.mass_kg);
            }
        }
    }
}

#[test]
fn calm_config_senses_the_truth_and_adds_no_wind() {
    let mut d = Disturbances::new(&PhysicsConfig::calm(), 5, 0.0025);
    let s = RigidBodyState::at_rest(Vector3::new(1.0, 2.0, -3.0), 0.3);
    assert_eq!(d.sense(&s), s);
    assert_eq!(d.wind_ned_mps(), Vector3::zeros());
    let a = Actuators { collective: 0.4, rotor_on: true, ..Default::default() };
    assert_eq!(d.actuate(&a), a);
}

#[test]
fn mean_wind_blows_from_the_configured_direction() {
    let cfg = PhysicsConfig {
        wind_speed_mps: 5.0,
        wind_from_rad: 270f64.to_radians(),
        ..PhysicsConfig::default()
    };
    let mut d = Disturbances::new(&cfg, 11, 0.0025);
    let n = 400 * 600;
    let mean = (0..n).map(|_| d.wind_ned_mps()).sum::<Vector3<f64>>() / n as f64;
    // From the west: blows towards the east.
    assert!((mean.y - 5.0).abs() < 0.5 && mean.x.abs() < 0.5, "{mean:?}");
}

#[test]
fn actuator_delay_is_whole_steps_and_bias_is_bounded() {
    let cfg =
        PhysicsConfig { actuator_delay_s: 0.01, actuator_bias: 0.02, ..PhysicsConfig::default() };
    let mut d = Disturbances::new(&cfg, 3, 0.0025);
    let zero = Actuators { rotor_on: true, ..Default::default() };
    let one = Actuators { collective: 0.5, ..zero };
    d.actuate(&zero);
    let seen: Vec<f64> = (0..6).map(|_| d.actuate(&one).collective).collect();
    let bias = d.actuator_bias();
    assert!(bias.iter().all(|b| b.abs() <= 0.02) && bias.iter().any(|b| *b != 0.0));
    // 0.01 s at 400 Hz is 4 steps: the new value appears on the 5th call.
    assert!(seen[..4].iter().all(|c| (c - bias[0]).abs() < 1e-12), "{seen:?}");
    assert!((seen[4] - (0.5 + bias[0])).abs() < 1e-12, "{seen:?}");
}

#[test]
fn gps_glitch_offsets_the_sensed_position_only() {
    let cfg = PhysicsConfig {
        glitch_per_h: 3600.0 * 400.0,
        glitch_offset_m: 7.0,
        gps_pos_std_m: 0.0,
        gps_vel_std_mps: 0.0,
        ..PhysicsConfig::default()
    };
    let mut d = Disturbances::new(&cfg, 1, 0.0025);
    let s = RigidBodyState::at_rest(Vector3::new(0.0, 0.0, -10.0), 0.0);
    let sensed = d.sense(&s);
    assert!(d.glitch_active());
    assert!(((sensed.pos_ned_m - s.pos_ned_m).xy().norm() - 7.0).abs() < 1e-9);
}

#[test]
fn multi_leg_path_is_flown_in_wind_and_sensor_noise_on_both_airframes() {
    let corners = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(0.0, 0.0, -25.0),
        Vector3::new(200.0, 0.0, -25.0),
        Vector3::new(300.0, 173.2, -30.0),
        Vector3::new(100.0, 250.0, -25.0),
    ];
    let spec = ProfileSpec {
        cruise_mps: 12.0,
        vertical_mps: 2.0,
        accel_mps2: 1.0,
        spacing_m: 20.0,
        acceptance_m: 4.0,
    };
    let path = trapezoid_path(&corners, &[0.0, 0.0, 4.0, 2.0, 0.0], &spec).expect("path");
    let cfg = PhysicsConfig { glitch_per_h: 0.0, ..PhysicsConfig::default() };
    for af in [Airframe::default(), Airframe::small_5kg()] {
        let mut sim = Helicopter::new(af, Gains::default(), cfg, 21, Vector3::zeros());
        let mut t = SimTime::ZERO;
        let cmd = Directive::FollowPath { path: &path, start: SimTime::ZERO };
        let mut closest = vec![f64::MAX; path.len()];
        for _ in 0..3000 {
            fly_for(&mut sim, &cmd, &mut t, SimDuration::from_millis(100)).expect("step");
            let p = sim.true_state().pos_ned_m;
            for (c, q) in closest.iter_mut().zip(path.points()) {
                *c = c.min((q.pos_ned_m - p).norm());
            }
            if sim.progress().path.finished {
                break;
            }
        }
        assert!(sim.progress().path.finished, "mass {}: did not finish", af.mass_kg);
        // Switching uses the sensed position, so the true pass distance may exceed the radius
        // by the GPS error (σ 0.3 m horizontal, 0.45 m vertical).
        let worst = closest.iter().cloned().fold(0.0, f64::max);
        assert!(worst < 4.0 + 2.0, "mass {}: a point was passed {worst:.2} m away", af.mass_kg);
    }
}
