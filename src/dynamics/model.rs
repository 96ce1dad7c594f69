//! The helicopter model: rigid body + rotor state + ground, stepped with a fixed `dt`.

use super::airframe::{Airframe, RotorCoefficients};
use super::forces::{self, Wrench};
use super::ground;
use super::integrator;
use super::power;
use super::state::{Actuators, RigidBodyState};
use nalgebra::Vector3;

/// One helicopter: airframe, kinematic state, rotor speed and ground contact.
#[derive(Debug, Clone)]
pub struct HeliModel {
    airframe: Airframe,
    coeffs: RotorCoefficients,
    state: RigidBodyState,
    rotor_speed_frac: f64,
    on_ground: bool,
    ground_down_m: f64,
    last_thrust_n: f64,
    last_power_w: f64,
}

impl HeliModel {
    /// A model at `state` over flat ground at NED down `ground_down_m`. If the contact point is
    /// at or below the ground the vehicle starts resting on it. The rotor starts stopped.
    pub fn new(airframe: Airframe, state: RigidBodyState, ground_down_m: f64) -> Self {
        let mut m = Self {
            coeffs: airframe.coefficients(),
            airframe,
            state,
            rotor_speed_frac: 0.0,
            on_ground: false,
            ground_down_m,
            last_thrust_n: 0.0,
            last_power_w: 0.0,
        };
        if m.state.pos_ned_m.z >= ground_down_m {
            ground::rest_on_ground(&mut m.state, ground_down_m);
            m.on_ground = true;
        }
        m
    }

    /// Sets the rotor speed fraction (0..1 of nominal), e.g. to start already spinning.
    pub fn set_rotor_speed(&mut self, frac: f64) {
        self.rotor_speed_frac = frac.clamp(0.0, 1.0);
    }

    /// Advances the model by `dt_s` under actuators `act` in wind `wind_ned_mps`.
    /// Returns the wrench that acted during the step.
    #[inline]
    pub fn step(&mut self, act: &Actuators, wind_ned_mps: &Vector3<f64>, dt_s: f64) -> Wrench {
        let act = act.clamped();
        let target = if act.rotor_on { 1.0 } else { 0.0 };
        let k = (dt_s / self.airframe.spool_s.max(1e-3)).min(1.0);
        self.rotor_speed_frac += (target - self.rotor_speed_frac) * k;
        let af = &self.airframe;
        let w = forces::wrench(
            af,
            &self.coeffs,
            &self.state,
            &act,
            self.rotor_speed_frac,
            wind_ned_mps,
        );
        self.last_thrust_n = w.thrust_n;
        self.last_power_w = power::main_rotor_power_w(
            af,
            &self.state,
            w.thrust_n,
            self.rotor_speed_frac,
            wind_ned_mps,
        );
        if self.on_ground && ground::stays_down(&w.force_ned_n) {
            ground::rest_on_ground(&mut self.state, self.ground_down_m);
            return w;
        }
        let rc = &self.coeffs;
        integrator::step(
            &mut self.state,
            &w,
            rc.inv_mass_per_kg,
            &af.inertia_kgm2,
            &rc.inv_inertia,
            dt_s,
        );
        self.on_ground = ground::resolve(&mut self.state, self.ground_down_m);
        w
    }

    /// The true kinematic state.
    pub fn state(&self) -> &RigidBodyState {
        &self.state
    }

    /// Replaces the kinematic state (tests, resets).
    pub fn set_state(&mut self, state: RigidBodyState) {
        self.state = state;
        self.on_ground = false;
    }

    /// The airframe.
    pub fn airframe(&self) -> &Airframe {
        &self.airframe
    }

    /// Rotor speed fraction 0..1 of nominal.
    pub fn rotor_speed_frac(&self) -> f64 {
        self.rotor_speed_frac
    }

    /// Whether the vehicle rests on the ground.
    pub fn on_ground(&self) -> bool {
        self.on_ground
    }

    /// NED down of the ground, m.
    pub fn ground_down_m(&self) -> f64 {
        self.ground_down_m
    }

    /// Main-rotor thrust during the last step, N.
    pub fn last_thrust_n(&self) -> f64 {
        self.last_thrust_n
    }

    /// Main-rotor shaft power during the last step, W ([`power::main_rotor_power_w`]).
    pub fn last_power_w(&self) -> f64 {
        self.last_power_w
    }
}
