//! What telemetry reports about the vehicle, read from the owner at the moment of encoding:
//! a borrowed view, nothing copied or kept in step. Frames: NED (north, east, down) relative to
//! home, body FRD (forward, right, down); SI units.

use super::battery::BatteryLevel;
use super::failsafe::FailsafeCause;
use super::{FlightMode, LandedState, MissionState, Vehicle};
use crate::geo::GeoPoint;
use crate::mission::item::MissionKind;
use crate::mission::store::MissionStore;
use nalgebra::{UnitQuaternion, Vector3};

/// The vehicle and its stored mission, as telemetry sees them.
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a> {
    vehicle: &'a Vehicle,
    missions: &'a MissionStore,
}

impl<'a> Snapshot<'a> {
    /// The view of `vehicle` flying from `missions`.
    pub fn new(vehicle: &'a Vehicle, missions: &'a MissionStore) -> Self {
        Self { vehicle, missions }
    }

    /// Home position (origin of the NED frame).
    pub fn home(&self) -> GeoPoint {
        self.vehicle.home()
    }

    /// Sensed position relative to home, NED, m.
    pub fn pos_ned_m(&self) -> Vector3<f64> {
        self.vehicle.pos_ned_m()
    }

    /// Sensed velocity, NED, m/s.
    pub fn vel_ned_mps(&self) -> Vector3<f64> {
        self.vehicle.helicopter().sensed_state().vel_ned_mps
    }

    /// Sensed attitude: rotation from body FRD to NED.
    pub fn att_frd_to_ned(&self) -> UnitQuaternion<f64> {
        self.vehicle.helicopter().sensed_state().att_frd_to_ned
    }

    /// Sensed body rates, FRD, rad/s.
    pub fn rate_frd_radps(&self) -> Vector3<f64> {
        self.vehicle.helicopter().sensed_state().rate_frd_radps
    }

    /// Main-rotor collective as a throttle fraction, 0..1 (0 while disarmed).
    pub fn throttle_frac(&self) -> f64 {
        if self.armed() { self.vehicle.helicopter().collective().clamp(0.0, 1.0) } else { 0.0 }
    }

    /// Whether the motors are armed.
    pub fn armed(&self) -> bool {
        self.vehicle.armed()
    }

    /// Current flight mode.
    pub fn mode(&self) -> FlightMode {
        self.vehicle.mode()
    }

    /// Landed state.
    pub fn landed(&self) -> LandedState {
        self.vehicle.landed_state()
    }

    /// Battery voltage, V.
    pub fn battery_voltage_v(&self) -> f64 {
        self.vehicle.battery().voltage_v(&self.vehicle.config().battery)
    }

    /// Battery current, A.
    pub fn battery_current_a(&self) -> f64 {
        self.vehicle.battery().current_a()
    }

    /// Battery charge remaining, 0..1.
    pub fn battery_remaining_frac(&self) -> f64 {
        self.vehicle.battery().remaining_frac(&self.vehicle.config().battery)
    }

    /// Charge consumed, mAh.
    pub fn battery_consumed_mah(&self) -> f64 {
        self.vehicle.battery().consumed_mah()
    }

    /// Flight time left at the current draw, s (None when nearly nothing is drawn).
    pub fn battery_time_remaining_s(&self) -> Option<f64> {
        self.vehicle.battery().time_remaining_s(&self.vehicle.config().battery)
    }

    /// The battery warning level (BAT_LOW_THR, BAT_CRIT_THR, BAT_EMERGEN_THR).
    pub fn battery_level(&self) -> BatteryLevel {
        self.vehicle.monitored_battery_level()
    }

    /// Whether a geofence breach is active (a zone or GF_MAX_* limit is passed).
    pub fn geofence_breached(&self) -> bool {
        self.vehicle.failsafe_active(FailsafeCause::GeofenceBreach)
    }

    /// The current mission item seq.
    pub fn mission_seq(&self) -> u16 {
        self.missions.current_seq()
    }

    /// Whether a fence with at least one zone is stored.
    pub fn fence_stored(&self) -> bool {
        !self.missions.fence().zones.is_empty()
    }

    /// Number of mission items stored.
    pub fn mission_total(&self) -> u16 {
        self.missions.count(MissionKind::Mission)
    }

    /// Mission execution state.
    pub fn mission_state(&self) -> MissionState {
        if self.mission_total() == 0 {
            MissionState::NoMission
        } else {
            self.vehicle.mission_state()
        }
    }

    /// Altitude above home, m (positive up).
    pub fn alt_rel_m(&self) -> f64 {
        -self.pos_ned_m().z
    }

    /// The orbit being flown: its signed radius (m, negative counter-clockwise) and its centre
    /// at the orbit's altitude.
    pub fn orbit(&self) -> Option<(f64, GeoPoint)> {
        let o = self.vehicle.current_orbit()?;
        Some((o.signed_radius_m(), self.vehicle.orbit_centre()?))
    }

    /// The position/velocity target flown in Offboard (None in other modes and for an
    /// attitude target).
    pub fn offboard_track(&self) -> Option<crate::guidance::TrackTarget> {
        match self.vehicle.offboard_target() {
            Some(super::offboard::OffboardTarget::Track(t)) => Some(t),
            _ => None,
        }
    }

    /// Heading (yaw) in radians, −π..π, from the attitude.
    pub fn yaw_rad(&self) -> f64 {
        self.att_frd_to_ned().euler_angles().2
    }

    /// The failures injected now.
    pub fn failures(&self) -> &super::failures::Failures {
        self.vehicle.failures()
    }

    /// What the GPS receiver reports (differs from the estimate under a GPS fault).
    pub fn gps_reading(&self) -> &crate::dynamics::GpsReading {
        self.vehicle.helicopter().gps_reading()
    }

    /// The wind the vehicle flies in (last physics step), NED, m/s, and the gust standard
    /// deviation, m/s.
    pub fn wind(&self) -> (Vector3<f64>, f64) {
        self.vehicle.helicopter().wind()
    }
}
