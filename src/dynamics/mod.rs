//! 6-DOF helicopter dynamics: the paper's lift model (§3) on a rigid body with an inertia tensor.
//!
//! Frames and units (everywhere in this module):
//! * world frame **NED** (north, east, down) relative to home, metres, m/s, m/s²;
//! * body frame **FRD** (forward, right, down), body rates in rad/s;
//! * attitude: unit quaternion rotating FRD vectors into NED (`v_ned = q * v_frd`);
//! * the tracked point `pos_ned_m` is the landing-gear contact point (0 m above ground when
//!   resting); rotation is about that point (the CG offset is neglected, see docs/dynamics.md).
//!
//! Pipeline of one [`HeliModel::step`]: actuators → rotor spool → wrench (lift, cyclic, tail,
//! torque reaction, drag, gravity) → semi-implicit Euler → quaternion renormalisation → ground
//! contact. Disturbances (wind, sensor noise, actuator bias/delay) live in [`disturbance`] and are
//! applied by the closed-loop helicopter (`crate::vehicle::helicopter`) around the model, never
//! inside it.

pub mod aero;
pub mod airframe;
pub mod disturbance;
pub mod forces;
pub mod ground;
pub mod integrator;
pub mod model;
pub(crate) mod param_lookup;
pub mod physics_config;
pub mod power;
pub mod rng;
pub mod state;

pub use airframe::{Airframe, RotorCoefficients};
pub use disturbance::{Disturbances, GpsFault, GpsReading};
pub use model::HeliModel;
pub use physics_config::PhysicsConfig;
pub use state::{Actuators, RigidBodyState};

/// Standard gravity, m/s² (ISO 80000-3 / CGPM 1901 conventional value).
pub const GRAVITY_MPS2: f64 = 9.80665;
