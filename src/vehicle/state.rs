//! The vehicle's state vocabulary: flight modes (PX4's main and AUTO sub modes), landed state and
//! mission progress.

/// PX4 flight modes hexpilot knows: the AUTO sub modes it flies itself, and the modes flown
/// from outside (sticks, offboard setpoints, orbit).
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
    /// MANUAL: sticks drive attitude and collective directly.
    Manual,
    /// STABILIZED: sticks command tilt and heading rate, the collective from the throttle stick.
    Stabilized,
    /// ALTCTL: sticks command tilt and climb rate; centred throttle holds the altitude.
    Altitude,
    /// POSCTL: sticks command velocity; centred sticks hold the position.
    Position,
    /// POSCTL.ORBIT: circle a centre (DO_ORBIT).
    Orbit,
    /// OFFBOARD: follow setpoints streamed by a companion or ground station.
    Offboard,
}

/// PX4 main modes (`custom_mode >> 16 & 0xFF`).
mod main_mode {
    pub const MANUAL: u8 = 1;
    pub const ALTCTL: u8 = 2;
    pub const POSCTL: u8 = 3;
    pub const AUTO: u8 = 4;
    pub const OFFBOARD: u8 = 6;
    pub const STABILIZED: u8 = 7;
}

impl FlightMode {
    /// PX4 main mode (AUTO).
    pub const PX4_MAIN_AUTO: u8 = main_mode::AUTO;

    /// Every mode, in PX4's numbering order.
    pub const ALL: [FlightMode; 12] = [
        FlightMode::Manual,
        FlightMode::Altitude,
        FlightMode::Position,
        FlightMode::Orbit,
        FlightMode::Ready,
        FlightMode::Takeoff,
        FlightMode::Hold,
        FlightMode::Mission,
        FlightMode::Return,
        FlightMode::Land,
        FlightMode::Offboard,
        FlightMode::Stabilized,
    ];

    /// The PX4 (main, sub) mode pair.
    pub fn px4_modes(self) -> (u8, u8) {
        use main_mode::*;
        match self {
            FlightMode::Ready => (AUTO, 1),
            FlightMode::Takeoff => (AUTO, 2),
            FlightMode::Hold => (AUTO, 3),
            FlightMode::Mission => (AUTO, 4),
            FlightMode::Return => (AUTO, 5),
            FlightMode::Land => (AUTO, 6),
            FlightMode::Manual => (MANUAL, 0),
            FlightMode::Altitude => (ALTCTL, 0),
            FlightMode::Position => (POSCTL, 0),
            FlightMode::Orbit => (POSCTL, 1),
            FlightMode::Offboard => (OFFBOARD, 0),
            FlightMode::Stabilized => (STABILIZED, 0),
        }
    }

    /// PX4 sub mode (0 for main modes without sub modes).
    pub fn px4_sub_mode(self) -> u8 {
        self.px4_modes().1
    }

    /// The HEARTBEAT `custom_mode` value: `(main << 16) | (sub << 24)`.
    pub fn px4_custom_mode(self) -> u32 {
        let (main, sub) = self.px4_modes();
        (u32::from(main) << 16) | (u32::from(sub) << 24)
    }

    /// The mode for a PX4 (main, sub) pair, if hexpilot knows it. A main mode without sub
    /// modes ignores the sub mode, as PX4 does.
    pub fn from_px4(main: u8, sub: u8) -> Option<Self> {
        let sub = match main {
            main_mode::AUTO | main_mode::POSCTL => sub,
            _ => 0,
        };
        Self::ALL.into_iter().find(|m| m.px4_modes() == (main, sub))
    }

    /// The mode for a HEARTBEAT/SET_MODE `custom_mode` value.
    pub fn from_px4_custom_mode(custom_mode: u32) -> Option<Self> {
        Self::from_px4(((custom_mode >> 16) & 0xFF) as u8, ((custom_mode >> 24) & 0xFF) as u8)
    }

    /// Whether the mode is flown from outside (sticks, setpoints, orbit) rather than by a
    /// script the vehicle planned.
    pub fn is_external(self) -> bool {
        matches!(
            self,
            FlightMode::Manual
                | FlightMode::Stabilized
                | FlightMode::Altitude
                | FlightMode::Position
                | FlightMode::Orbit
                | FlightMode::Offboard
        )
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
            FlightMode::Manual => "Manual",
            FlightMode::Stabilized => "Stabilized",
            FlightMode::Altitude => "Altitude",
            FlightMode::Position => "Position",
            FlightMode::Orbit => "Orbit",
            FlightMode::Offboard => "Offboard",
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
        assert_eq!(FlightMode::from_px4(3, 0), Some(FlightMode::Position));
        assert_eq!(FlightMode::from_px4(3, 1), Some(FlightMode::Orbit));
        assert_eq!(FlightMode::from_px4(6, 0), Some(FlightMode::Offboard));
        assert_eq!(FlightMode::Offboard.px4_custom_mode(), 6 << 16);
        assert_eq!(FlightMode::from_px4(5, 0), None);
        assert_eq!(FlightMode::from_px4(4, 7), None);
        for m in FlightMode::ALL {
            assert_eq!(FlightMode::from_px4_custom_mode(m.px4_custom_mode()), Some(m));
        }
    }
}
