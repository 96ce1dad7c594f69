//! Position mode from MANUAL_CONTROL sticks, in simulated time without sockets: centred sticks
//! hold position in wind, sticks fly the commanded velocity, the throttle lands and the vehicle
//! disarms after COM_DISARM_LAND, manual control loss takes NAV_RCL_ACT, and a stick mode needs
//! stick input to be armed in or entered.

use hexpilot::geo::GeoPoint;
use hexpilot::mission::store::MissionStore;
use hexpilot::params::ParamStore;
use hexpilot::time::{SimDuration, SimTime};
use hexpilot::vehicle::config::VehicleConfig;
use hexpilot::vehicle::manual::Sticks;
use hexpilot::vehicle::{FlightMode, LOGIC_TICK, LandedState, Vehicle, VehicleEvent};
use nalgebra::Vector3;

const HOME: GeoPoint = GeoPoint { lat_deg: 47.397742, lon_deg: 8.545594, alt_amsl_m: 488.0 };
/// How often the simulated joystick sends MANUAL_CONTROL (QGroundControl's virtual joystick
/// and MAVSDK's examples send at 10..25 Hz).
const STICK_PERIOD: SimDuration = SimDuration::from_millis(50);

pub struct Sim {
    pub v: Vehicle,
    pub missions: MissionStore,
    pub t: SimTime,
    pub events: Vec<VehicleEvent>,
    last_stick: Option<SimTime>,
}

impl Sim {
    pub fn new(edit: impl FnOnce(&mut VehicleConfig)) -> Self {
        let params = ParamStore::from_embedded().expect("embedded parameters");
        let mut cfg = VehicleConfig::from_params(&params);
        edit(&mut cfg);
        Self {
            v: Vehicle::new(cfg, HOME),
            missions: MissionStore::new(),
            t: SimTime::ZERO,
            events: Vec::new(),
            last_stick: None,
        }
    }

    /// Runs `secs` of simulated time, sending `sticks` at [`STICK_PERIOD`] (None: silence).
    pub fn run(&mut self, secs: f64, sticks: Option<Sticks>) {
        let end = self.t + SimDuration::from_secs_f64(secs);
        while self.t < end {
            if let Some(s) = sticks
                && self.last_stick.is_none_or(|l| self.t.saturating_since(l) >= STICK_PERIOD)
            {
                self.last_stick = Some(self.t);
                let ev = self.v.manual_input(s, self.t);
                self.events.extend(ev);
            }
            self.t += LOGIC_TICK;
            let ev = self.v.tick(self.t, &self.missions);
            self.events.extend(ev);
        }
    }

    /// Runs until `done` or `secs` pass; returns whether `done` became true.
    pub fn run_until(
        &mut self,
        secs: f64,
        sticks: Sticks,
        done: impl Fn(&Vehicle) -> bool,
    ) -> bool {
        let end = self.t + SimDuration::from_secs_f64(secs);
        while self.t < end {
            if done(&self.v) {
                return true;
            }
            self.run(0.1, Some(sticks));
        }
        done(&self.v)
    }

    pub fn said(&self, text: &str) -> bool {
        self.events.iter().any(|e| matches!(e, VehicleEvent::Said(_, s) if s.contains(text)))
    }

    /// Sticks on, Position mode, armed, climbed with the throttle to about `alt_m`, centred.
    pub fn take_off_in_position(&mut self, alt_m: f64) {
        self.run(0.2, Some(Sticks::CENTRED));
        self.v.set_mode(FlightMode::Position, &self.missions, self.t).expect("Position");
        self.v.arm(false, &self.missions, self.t).expect("arm in Position with sticks");
        let up = Sticks::new(0.0, 0.0, 1.0, 0.0);
        assert!(self.run_until(60.0, up, |v| -v.true_pos_ned_m().z >= alt_m), "climbed");
        self.run(5.0, Some(Sticks::CENTRED));
        assert!(self.v.armed() && self.v.landed_state() == LandedState::InAir);
    }
}

fn windy(cfg: &mut VehicleConfig) {
    cfg.physics.disturbances_on = true;
    cfg.physics.wind_speed_mps = 5.0;
    cfg.physics.wind_from_rad = 250f64.to_radians();
    cfg.physics.glitch_per_h = 0.0;
    // The 1 m criterion is about the controllers against the wind: a GPS with 0.1 m error
    // (the default 0.3 m error alone moves the vehicle by about 1 m over a minute).
    cfg.physics.gps_pos_std_m = 0.1;
}

#[test]
fn centred_sticks_hold_position_within_1m_for_60s_in_5mps_wind() {
    let mut sim = Sim::new(windy);
    sim.take_off_in_position(15.0);
    sim.run(15.0, Some(Sticks::CENTRED));
    let start = sim.v.true_pos_ned_m();
    let mut worst = 0.0f64;
    for _ in 0..600 {
        sim.run(0.1, Some(Sticks::CENTRED));
        let d = sim.v.true_pos_ned_m() - start;
        worst = worst.max(d.xy().norm());
    }
    assert_eq!(sim.v.mode(), FlightMode::Position);
    assert!(worst < 1.0, "drifted {worst:.2} m horizontally in 60 s of 5 m/s wind");
}

#[test]
fn sticks_fly_the_commanded_velocity_and_centred_sticks_stop() {
    let mut sim = Sim::new(|c| {
        c.physics = hexpilot::dynamics::PhysicsConfig::calm();
        c.manual.expo_xy = 0.0;
    });
    sim.take_off_in_position(10.0);
    // Heading north: x forward is north. Half-way between deadzone and full: half speed.
    let vmax = sim.v.config().manual.vel_xy_mps;
    let fwd = Sticks::new(0.55, 0.0, 0.5, 0.0);
    sim.run(10.0, Some(fwd));
    let mut vn = Vec::new();
    for _ in 0..50 {
        sim.run(0.1, Some(fwd));
        vn.push(sim.v.helicopter().true_state().vel_ned_mps);
    }
    let mean: Vector3<f64> = vn.iter().sum::<Vector3<f64>>() / vn.len() as f64;
    assert!((mean.x - 0.5 * vmax).abs() < 0.3, "north {:.2} m/s, want {}", mean.x, 0.5 * vmax);
    assert!(mean.y.abs() < 0.3 && mean.z.abs() < 0.3, "drift {mean:?}");
    // Right stick: east.
    let right = Sticks::new(0.0, 1.0, 0.5, 0.0);
    sim.run(10.0, Some(right));
    let ve = sim.v.helicopter().true_state().vel_ned_mps;
    assert!((ve.y - vmax).abs() < 0.5 && ve.x.abs() < 0.5, "right stick flies {ve:?}");
    // Let go: brakes and holds where it stopped.
    sim.run(15.0, Some(Sticks::CENTRED));
    let stop = sim.v.true_pos_ned_m();
    sim.run(10.0, Some(Sticks::CENTRED));
    assert!((sim.v.true_pos_ned_m() - stop).norm() < 0.5, "holds after braking");
}

#[test]
fn throttle_climbs_and_descends_at_the_stick_rates_and_lands() {
    let mut sim = Sim::new(|c| c.physics = hexpilot::dynamics::PhysicsConfig::calm());
    sim.take_off_in_position(10.0);
    let cfg = sim.v.config().manual;
    sim.run(3.0, Some(Sticks::new(0.0, 0.0, 1.0, 0.0)));
    let climb = -sim.v.helicopter().true_state().vel_ned_mps.z;
    assert!((climb - cfg.vel_up_mps).abs() < 0.3, "climbs at {climb:.2} m/s");
    let down = Sticks::new(0.0, 0.0, 0.0, 0.0);
    sim.run(3.0, Some(down));
    let descent = sim.v.helicopter().true_state().vel_ned_mps.z;
    assert!((descent - cfg.vel_down_mps).abs() < 0.3, "descends at {descent:.2} m/s");
    assert!(sim.run_until(60.0, down, |v| v.landed_state() == LandedState::OnGround), "landed");
    assert!(sim.run_until(10.0, down, |v| !v.armed()), "disarmed after COM_DISARM_LAND");
    assert!(sim.said("COM_DISARM_LAND"), "{:?}", sim.events);
    assert_eq!(sim.v.mode(), FlightMode::Position);
}

#[test]
fn climbing_sticks_on_the_ground_are_a_takeoff_not_a_preflight_disarm() {
    let mut sim = Sim::new(|c| {
        c.physics = hexpilot::dynamics::PhysicsConfig::calm();
        c.disarm_preflight_s = 1.0;
    });
    sim.run(0.2, Some(Sticks::CENTRED));
    sim.v.set_mode(FlightMode::Position, &sim.missions, sim.t).expect("Position");
    sim.v.arm(false, &sim.missions, sim.t).expect("arm");
    sim.run(0.5, Some(Sticks::CENTRED));
    assert!(sim.v.armed() && sim.v.helicopter().on_ground(), "centred throttle idles");
    sim.run(5.0, Some(Sticks::new(0.0, 0.0, 0.8, 0.0)));
    assert!(sim.v.armed(), "a climb from the ground is a takeoff");
    assert!(-sim.v.true_pos_ned_m().z > 1.0, "took off");
}

#[test]
fn manual_control_loss_takes_nav_rcl_act_after_com_rc_loss_t() {
    let mut sim = Sim::new(|c| c.physics = hexpilot::dynamics::PhysicsConfig::calm());
    sim.take_off_in_position(10.0);
    let loss_s = sim.v.config().failsafe.rc_loss_s;
    sim.run(loss_s * 0.8, None);
    assert_eq!(sim.v.mode(), FlightMode::Position, "no failsafe before COM_RC_LOSS_T");
    sim.run(loss_s * 0.4 + 0.05, None);
    assert_eq!(sim.v.mode(), FlightMode::Return, "NAV_RCL_ACT 2 (default) is Return");
    assert!(sim.said("Manual control lost"), "{:?}", sim.events);
    sim.run(1.0, Some(Sticks::CENTRED));
    assert!(sim.said("Manual control regained"));
    assert_eq!(sim.v.mode(), FlightMode::Return, "the failsafe's mode stays");
}

#[test]
fn manual_control_loss_with_hold_action_holds() {
    let mut sim = Sim::new(|c| {
        c.physics = hexpilot::dynamics::PhysicsConfig::calm();
        c.failsafe.nav_rcl_act = 1;
    });
    sim.take_off_in_position(10.0);
    sim.run(2.0, None);
    assert_eq!(sim.v.mode(), FlightMode::Hold);
    assert!(sim.v.armed());
}

#[test]
fn stick_modes_need_stick_input() {
    let mut sim = Sim::new(|c| c.physics = hexpilot::dynamics::PhysicsConfig::calm());
    let err = sim.v.set_mode(FlightMode::Position, &sim.missions, sim.t).expect_err("no sticks");
    assert!(err.0.contains("no manual control input"), "{err}");
    sim.run(0.2, Some(Sticks::CENTRED));
    sim.v.set_mode(FlightMode::Position, &sim.missions, sim.t).expect("Position with sticks");
    sim.run(2.0, None);
    let err = sim.v.arm(false, &sim.missions, sim.t).expect_err("sticks gone");
    assert!(err.0.starts_with("Arming denied: no manual control input"), "{err}");
    assert!(!sim.v.armed());
    // COM_RC_IN_MODE 4: MANUAL_CONTROL is ignored.
    let mut off = Sim::new(|c| c.manual.input_mode = 4);
    off.run(0.5, Some(Sticks::CENTRED));
    let err = off.v.set_mode(FlightMode::Position, &off.missions, off.t).expect_err("disabled");
    assert!(err.0.contains("COM_RC_IN_MODE 4"), "{err}");
}
