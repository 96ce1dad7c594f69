//! The one vehicle-state struct every telemetry message is encoded from.
//!
//! The simulation owns one `VehicleState` per vehicle and updates it each tick from the
//! dynamics model and the mode logic; telemetry encoders only read it. Frames: NED (north, east,
//! down) relative to home, body FRD (forward, right, down).

use crate::geo::GeoPoint;
use nalgebra::{UnitQuaternion, Vector3};

/// PX4 flight modes hexpilot reports (main mode 4 = AUTO, with these sub modes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FlightMode {
    /// AUTO.READY: on the ground, disarmed, nothing to do.
    Ready,
    /// AUTO.TAKEOFF: climb to the takeoff altitude, then Hold.
    Takeoff,
    /// AUTO.LOITER: hover in place.
    Hold,
    /// AUTO.MISSION: fly the stored mission.
    Mission,
    /// AUTO.RTL: climb, return home, land.
    Return,
    /// AUTO.LAND: descend and land in place.
    Land,
}

impl FlightMode {
    /// PX4 main mode (AUTO).
    pub const PX4_MAIN_AUTO: u8 = 4;

    /// PX4 sub mode of AUTO.
    pub fn px4_sub_mode(self) -> u8 {
        match self {
            FlightMode::Ready => 1,
            FlightMode::Takeoff => 2,
            FlightMode::Hold => 3,
            FlightMode::Mission => 4,
            FlightMode::Return => 5,
            FlightMode::Land => 6,
        }
    }

    /// The HEARTBEAT `custom_mode` value: `(main << 16) | (sub << 24)`.
    pub fn px4_custom_mode(self) -> u32 {
        (u32::from(Self::PX4_MAIN_AUTO) << 16) | (u32::from(self.px4_sub_mode()) << 24)
    }

    /// The mode for a PX4 (main, sub) pair, if hexpilot supports it.
    pub fn from_px4(main: u8, sub: u8) -> Option<Self> {
        if main != Self::PX4_MAIN_AUTO {
            return None;
        }
        match sub {
            1 => Some(FlightMode::Ready),
            2 => Some(FlightMode::Takeoff),
            3 => Some(FlightMode::Hold),
            4 => Some(FlightMode::Mission),
            5 => Some(FlightMode::Return),
            6 => Some(FlightMode::Land),
            _ => None,
        }
    }

    /// The mode for a HEARTBEAT/SET_MODE `custom_mode` value.
    pub fn from_px4_custom_mode(custom_mode: u32) -> Option<Self> {
        Self::from_px4(((custom_mode >> 16) & 0xFF) as u8, ((custom_mode >> 24) & 0xFF) as u8)
    }

    /// A short readable name (as MAVSDK/QGroundControl show it).
    pub fn name(self) -> &'static str {
        match self {
            FlightMode::Ready => "Ready",
            FlightMode::Takeoff => "Takeoff",
            FlightMode::Hold => "Hold",
            FlightMode::Mission => "Mission",
            FlightMode::Return => "Return",
            FlightMode::Land => "Land",
        }
    }
}

/// MAV_LANDED_STATE as hexpilot reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LandedState {
    /// On the ground.
    OnGround,
    /// Taking off.
    TakingOff,
    /// Flying.
    InAir,
    /// Landing.
    Landing,
}

/// MISSION_CURRENT's `mission_state`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MissionState {
    /// No mission stored.
    NoMission,
    /// Stored, not started.
    NotStarted,
    /// Being flown.
    Active,
    /// Paused (Hold during a mission).
    Paused,
    /// Finished.
    Complete,
}

/// Everything the link reports about the vehicle, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleState {
    /// Home position (origin of the NED frame).
    pub home: GeoPoint,
    /// Position relative to home, NED, m.
    pub pos_ned_m: Vector3<f64>,
    /// Velocity, NED, m/s.
    pub vel_ned_mps: Vector3<f64>,
    /// Attitude: rotation from body FRD to NED.
    pub att_frd_to_ned: UnitQuaternion<f64>,
    /// Body rates, FRD, rad/s.
    pub rate_frd_radps: Vector3<f64>,
    /// Main-rotor collective as a throttle fraction, 0..1.
    pub throttle_frac: f64,
    /// Whether the motors are armed.
    pub armed: bool,
    /// Current flight mode.
    pub mode: FlightMode,
    /// Landed state.
    pub landed: LandedState,
    /// Battery voltage, V.
    pub battery_voltage_v: f64,
    /// Battery current, A.
    pub battery_current_a: f64,
    /// Battery charge remaining, 0..1.
    pub battery_remaining_frac: f64,
    /// Charge consumed, mAh.
    pub battery_consumed_mah: f64,
    /// The current mission item seq.
    pub mission_seq: u16,
    /// Number of mission items stored.
    pub mission_total: u16,
    /// Mission execution state.
    pub mission_state: MissionState,
}

impl VehicleState {
    /// A vehicle standing disarmed on the ground at `home`, battery full.
    pub fn on_ground_at(home: GeoPoint) -> Self {
        Self {
            home,
            pos_ned_m: Vector3::zeros(),
            vel_ned_mps: Vector3::zeros(),
            att_frd_to_ned: UnitQuaternion::identity(),
            rate_frd_radps: Vector3::zeros(),
            throttle_frac: 0.0,
            armed: false,
            mode: FlightMode::Hold,
            landed: LandedState::OnGround,
            battery_voltage_v: 25.2,
            battery_current_a: 0.0,
            battery_remaining_frac: 1.0,
            battery_consumed_mah: 0.0,
            mission_seq: 0,
            mission_total: 0,
            mission_state: MissionState::NoMission,
        }
    }

    /// Altitude above home, m (positive up).
    pub fn alt_rel_m(&self) -> f64 {
        -self.pos_ned_m.z
    }

    /// Heading (yaw) in radians, −π..π, from the attitude.
    pub fn yaw_rad(&self) -> f64 {
        self.att_frd_to_ned.euler_angles().2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn px4_custom_modes_match_the_spec_table() {
        assert_eq!(FlightMode::Hold.px4_custom_mode(), 50_593_792);
        assert_eq!(FlightMode::Mission.px4_custom_mode(), 67_371_008);
        assert_eq!(FlightMode::Return.px4_custom_mode(), 84_148_224);
        assert_eq!(FlightMode::Land.px4_custom_mode(), 100_925_440);
        assert_eq!(FlightMode::Takeoff.px4_custom_mode(), 33_816_576);
        for m in [FlightMode::Ready, FlightMode::Takeoff, FlightMode::Hold, FlightMode::Mission] {
            assert_eq!(FlightMode::from_px4_custom_mode(m.px4_custom_mode()), Some(m));
        }
        assert_eq!(FlightMode::from_px4(3, 0), None);
    }
}
