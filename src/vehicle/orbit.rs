//! Orbit mode (DO_ORBIT, PX4's POSCTL.ORBIT): circle a centre at a radius, a tangential speed
//! and an altitude, with one of PX4's heading behaviours. Each tick the target is the point of
//! the circle closest to the vehicle with the tangential velocity as feed-forward, flown as
//! [`Directive::Track`]; far from the circle (more than [`APPROACH_M`]) the vehicle first flies
//! straight to it. Limits as PX4: radius 1 m..MC_ORBIT_RAD_MAX, speed below 10 m/s and
//! v²/r below the lateral acceleration the guidance allows at a corner (HCTL_CORNER_A).

use super::{FlightMode, Outcome, Refusal, Vehicle};
use crate::control::cascade::wrap_angle_rad;
use crate::geo::GeoPoint;
use crate::guidance::{Directive, TrackTarget};
use nalgebra::{Vector2, Vector3};

/// The smallest orbit radius, m (PX4).
pub const RADIUS_MIN_M: f64 = 1.0;
/// The tangential speed an orbit is flown at below, m/s (PX4).
pub const SPEED_MAX_MPS: f64 = 10.0;
/// The speed of a first orbit that gives none, m/s (PX4).
pub const SPEED_DEFAULT_MPS: f64 = 1.0;
/// ORBIT_YAW_BEHAVIOUR_UNCHANGED: keep the heading behaviour in force.
pub const YAW_UNCHANGED: i32 = 5;
/// Radial distance from the circle beyond which the vehicle approaches it first, m.
pub const APPROACH_M: f64 = 5.0;

/// ORBIT_YAW_BEHAVIOUR.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrbitYaw {
    /// 0: front to the centre.
    FrontToCentre,
    /// 1: the heading when the orbit was commanded.
    InitialHeading,
    /// 2: uncontrolled (the heading is kept).
    Uncontrolled,
    /// 3: front tangent to the circle.
    FrontTangent,
    /// 4: the yaw stick (without sticks: kept).
    Stick,
}

impl OrbitYaw {
    /// The behaviour for an ORBIT_YAW_BEHAVIOUR number.
    pub fn from_number(n: i32) -> Option<Self> {
        Some(match n {
            0 => OrbitYaw::FrontToCentre,
            1 => OrbitYaw::InitialHeading,
            2 => OrbitYaw::Uncontrolled,
            3 => OrbitYaw::FrontTangent,
            4 => OrbitYaw::Stick,
            _ => return None,
        })
    }
}

/// A DO_ORBIT request; `None` keeps the current orbit's value (or the default).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OrbitRequest {
    /// Radius, m; its sign is the direction (positive clockwise seen from above).
    pub radius_m: Option<f64>,
    /// Tangential speed, m/s.
    pub speed_mps: Option<f64>,
    /// Heading behaviour (ORBIT_YAW_BEHAVIOUR number).
    pub yaw: Option<i32>,
    /// Centre latitude/longitude, degrees (None: here, or the current centre).
    pub centre_lat_lon_deg: Option<(f64, f64)>,
    /// Altitude, m AMSL (None: the current one).
    pub alt_amsl_m: Option<f64>,
}

/// The orbit being flown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    /// Centre, north/east of home, m.
    pub centre_ne_m: Vector2<f64>,
    /// Radius, m (positive).
    pub radius_m: f64,
    /// Tangential speed, m/s; positive clockwise.
    pub speed_mps: f64,
    /// Altitude, NED down, m.
    pub down_m: f64,
    /// Heading behaviour.
    pub yaw: OrbitYaw,
    /// Heading when the orbit was commanded, rad.
    pub initial_yaw_rad: f64,
}

impl Orbit {
    /// The signed radius ORBIT_EXECUTION_STATUS reports (negative counter-clockwise).
    pub fn signed_radius_m(&self) -> f64 {
        if self.speed_mps < 0.0 { -self.radius_m } else { self.radius_m }
    }

    /// The target for a vehicle at `pos` with heading `yaw_rad`.
    pub fn target(&self, pos: &Vector3<f64>, yaw_rad: f64) -> TrackTarget {
        let rel = pos.xy() - self.centre_ne_m;
        let dist = rel.norm();
        let out = if dist > 0.1 { rel / dist } else { Vector2::new(yaw_rad.cos(), yaw_rad.sin()) };
        let on_circle = self.centre_ne_m + out * self.radius_m;
        let tangent = Vector2::new(-out.y, out.x) * self.speed_mps;
        let approaching = (dist - self.radius_m).abs() > APPROACH_M;
        let omega = self.speed_mps / self.radius_m;
        let vel = if approaching { Vector2::zeros() } else { tangent };
        let (yaw, rate) = match self.yaw {
            _ if approaching => (None, None),
            OrbitYaw::FrontToCentre => (Some((-out.y).atan2(-out.x)), Some(omega)),
            OrbitYaw::FrontTangent => (Some(tangent.y.atan2(tangent.x)), Some(omega)),
            OrbitYaw::InitialHeading => (Some(self.initial_yaw_rad), None),
            OrbitYaw::Uncontrolled | OrbitYaw::Stick => (None, None),
        };
        TrackTarget {
            pos_ned_m: Some(Vector3::new(on_circle.x, on_circle.y, self.down_m)),
            vel_ned_mps: Some(Vector3::new(vel.x, vel.y, 0.0)),
            acc_ned_mps2: (!approaching).then(|| {
                let a = -out * (self.speed_mps * self.speed_mps / self.radius_m);
                Vector3::new(a.x, a.y, 0.0)
            }),
            yaw_rad: yaw.map(wrap_angle_rad),
            yaw_rate_radps: rate,
        }
    }
}

impl Vehicle {
    /// DO_ORBIT: starts (or changes) an orbit and switches to Orbit mode.
    ///
    /// # Errors
    /// Not flying, or a radius or speed out of range (nothing changes).
    pub fn orbit(&mut self, req: &OrbitRequest) -> Outcome {
        if !self.armed || self.heli.on_ground() {
            return Err(Refusal("Orbit refused: not flying; take off first".into()));
        }
        let orbit = self.orbit_for(req).map_err(|why| Refusal(format!("Orbit refused: {why}")))?;
        if self.mode == FlightMode::Mission {
            self.pause_mission();
        }
        self.script = super::script::ops::Script::default();
        self.orbit = Some(orbit);
        self.mode = FlightMode::Orbit;
        Ok(Vec::new())
    }

    fn orbit_for(&self, req: &OrbitRequest) -> Result<Orbit, String> {
        let current = self.orbit.filter(|_| self.mode == FlightMode::Orbit);
        let here = self.pos_ned_m();
        let yaw_now = self.heli.sensed_state().yaw_rad();
        let max_r = self.cfg.manual.orbit_radius_max_m;
        let (radius_m, clockwise) = match req.radius_m {
            Some(r) if !(RADIUS_MIN_M..=max_r).contains(&r.abs()) => {
                return Err(format!(
                    "radius {r} m outside {RADIUS_MIN_M}..{max_r} m (MC_ORBIT_RAD_MAX)"
                ));
            }
            Some(r) => (r.abs(), r > 0.0),
            None => current.map_or((RADIUS_MIN_M, true), |o| (o.radius_m, o.speed_mps >= 0.0)),
        };
        let speed = req
            .speed_mps
            .map(f64::abs)
            .or(current.map(|o| o.speed_mps.abs()))
            .unwrap_or(SPEED_DEFAULT_MPS);
        let a_max = self.cfg.gains.guidance.corner_mps2;
        if speed >= SPEED_MAX_MPS || speed * speed >= a_max * radius_m {
            let limit = (a_max * radius_m).sqrt().min(SPEED_MAX_MPS);
            return Err(format!(
                "speed {speed} m/s too fast for radius {radius_m} m; below {limit:.1} m/s (HCTL_CORNER_A {a_max} m/s^2, at most {SPEED_MAX_MPS} m/s)"
            ));
        }
        // ORBIT_YAW_BEHAVIOUR_UNCHANGED (5, newer PX4) keeps it as NaN does.
        let asked = req.yaw.filter(|n| *n != YAW_UNCHANGED);
        let yaw_n = asked.unwrap_or(self.cfg.manual.orbit_yaw_mode);
        let yaw = match (asked, current) {
            (None, Some(o)) => o.yaw,
            _ => OrbitYaw::from_number(yaw_n)
                .ok_or_else(|| format!("yaw behaviour {yaw_n} unknown; use 0..4"))?,
        };
        let centre_ne_m = match (req.centre_lat_lon_deg, current) {
            (Some((lat, lon)), _) => {
                let (n, e) = self.frame.to_ne_m(lat, lon);
                Vector2::new(n, e)
            }
            (None, Some(o)) => o.centre_ne_m,
            (None, None) => here.xy(),
        };
        let down_m = match (req.alt_amsl_m, current) {
            (Some(amsl), _) => self.home().alt_amsl_m - amsl,
            (None, Some(o)) => o.down_m,
            (None, None) => here.z,
        };
        let speed_mps = if clockwise { speed } else { -speed };
        Ok(Orbit { centre_ne_m, radius_m, speed_mps, down_m, yaw, initial_yaw_rad: yaw_now })
    }

    /// The orbit being flown (in Orbit mode).
    pub fn current_orbit(&self) -> Option<&Orbit> {
        self.orbit.as_ref().filter(|_| self.mode == FlightMode::Orbit)
    }

    /// The orbit's centre as a geographic point at the orbit's altitude (AMSL).
    pub fn orbit_centre(&self) -> Option<GeoPoint> {
        self.current_orbit()
            .map(|o| self.frame.to_geo(Vector3::new(o.centre_ne_m.x, o.centre_ne_m.y, o.down_m)))
    }

    /// The directive of Orbit mode (None outside it).
    pub(super) fn orbit_directive(&self) -> Option<Directive<'static>> {
        let o = self.current_orbit()?;
        let s = self.heli.sensed_state();
        Some(Directive::Track(o.target(&s.pos_ned_m, s.yaw_rad())))
    }
}
