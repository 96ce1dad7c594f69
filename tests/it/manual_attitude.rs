//! Altitude, Stabilized and Manual mode from sticks, in simulated time: the throttle takes off
//! and holds the altitude in Altitude mode, the pitch and roll sticks tilt the vehicle and it
//! accelerates that way, the yaw stick turns the heading, and in Stabilized the throttle is the
//! thrust (centred hovers, up climbs).

use super::manual::Sim;
use hexpilot::dynamics::PhysicsConfig;
use hexpilot::vehicle::manual::Sticks;
use hexpilot::vehicle::{FlightMode, LandedState};

fn calm() -> Sim {
    Sim::new(|c| c.physics = PhysicsConfig::calm())
}

fn euler(sim: &Sim) -> (f64, f64, f64) {
    sim.v.helicopter().true_state().euler_rad()
}

#[test]
fn altitude_mode_takes_off_on_the_throttle_holds_altitude_and_tilts_with_the_sticks() {
    let mut sim = calm();
    sim.run(0.2, Some(Sticks::CENTRED));
    sim.v.set_mode(FlightMode::Altitude, &sim.missions, sim.t).expect("Altitude");
    sim.v.arm(false, &sim.missions, sim.t).expect("arm in Altitude with sticks");
    sim.run(1.0, Some(Sticks::CENTRED));
    assert!(sim.v.helicopter().on_ground(), "centred throttle idles on the ground");
    let up = Sticks::new(0.0, 0.0, 1.0, 0.0);
    assert!(sim.run_until(40.0, up, |v| -v.true_pos_ned_m().z > 10.0), "climbed on the throttle");
    sim.run(5.0, Some(Sticks::CENTRED));
    let alt0 = -sim.v.true_pos_ned_m().z;
    sim.run(20.0, Some(Sticks::CENTRED));
    let alt1 = -sim.v.true_pos_ned_m().z;
    assert!((alt1 - alt0).abs() < 1.0, "altitude held: {alt0:.2} -> {alt1:.2}");
    // Forward stick: nose down, accelerates north (heading north), altitude still held.
    sim.run(4.0, Some(Sticks::new(0.6, 0.0, 0.5, 0.0)));
    let (_, pitch, _) = euler(&sim);
    let vel = sim.v.helicopter().true_state().vel_ned_mps;
    assert!(pitch < -0.1, "pitched nose down: {pitch:.3} rad");
    assert!(vel.x > 2.0 && vel.y.abs() < 1.0, "accelerates north: {vel:?}");
    assert!((-sim.v.true_pos_ned_m().z - alt0).abs() < 2.0, "altitude held while tilting");
    // Right stick: right side down.
    sim.run(2.0, Some(Sticks::new(0.0, 0.6, 0.5, 0.0)));
    let (roll, _, _) = euler(&sim);
    assert!(roll > 0.1, "rolled right: {roll:.3} rad");
    // Yaw stick right: the heading turns clockwise; centred it stays.
    let (_, _, yaw0) = euler(&sim);
    sim.run(1.0, Some(Sticks::new(0.0, 0.0, 0.5, 0.5)));
    let (_, _, yaw1) = euler(&sim);
    let turned = (yaw1 - yaw0 + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
        - std::f64::consts::PI;
    assert!(turned > 0.2, "turned {turned:.2} rad clockwise");
    sim.run(3.0, Some(Sticks::CENTRED));
    let (_, _, yaw2) = euler(&sim);
    sim.run(3.0, Some(Sticks::CENTRED));
    let (_, _, yaw3) = euler(&sim);
    assert!((yaw3 - yaw2).abs() < 0.05, "heading held with the yaw stick centred");
    // Throttle down: lands and disarms.
    let down = Sticks::new(0.0, 0.0, 0.0, 0.0);
    assert!(sim.run_until(60.0, down, |v| v.landed_state() == LandedState::OnGround), "landed");
    assert!(sim.run_until(10.0, down, |v| !v.armed()), "disarmed after landing");
}

#[test]
fn stabilized_and_manual_fly_the_throttle_as_thrust() {
    for mode in [FlightMode::Stabilized, FlightMode::Manual] {
        let mut sim = calm();
        sim.take_off_in_position(15.0);
        sim.v.set_mode(mode, &sim.missions, sim.t).expect("stick mode");
        sim.run(3.0, Some(Sticks::CENTRED));
        let v0 = sim.v.helicopter().true_state().vel_ned_mps;
        assert!(v0.z.abs() < 1.0, "{mode:?}: centred throttle about hovers: {v0:?}");
        sim.run(3.0, Some(Sticks::new(0.0, 0.0, 0.7, 0.0)));
        let climb = -sim.v.helicopter().true_state().vel_ned_mps.z;
        assert!(climb > 1.0, "{mode:?}: throttle up climbs ({climb:.2} m/s)");
        sim.run(3.0, Some(Sticks::new(-0.6, 0.0, 0.5, 0.0)));
        let (_, pitch, _) = euler(&sim);
        assert!(pitch > 0.1, "{mode:?}: back stick pitches nose up: {pitch:.3}");
        assert_eq!(sim.v.mode(), mode);
        assert!(sim.v.armed());
    }
}
