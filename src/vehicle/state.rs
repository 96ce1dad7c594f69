//! The vehicle's state vocabulary: flight modes (PX4's AUTO sub modes), landed state and
//! mission progress.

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
