//! Where a plan starts and the waypoints it goes to, in metres from home (re-exported by
//! `mission`).

/// Where a plan starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartState {
    /// North of home, m.
    pub north_m: f64,
    /// East of home, m.
    pub east_m: f64,
    /// Altitude above home, m.
    pub alt_rel_m: f64,
    /// Course, degrees clockwise from north (rounded to 30°).
    pub heading_deg: f64,
    /// Current speed along the path, m/s.
    pub speed_mps: f64,
}

/// A waypoint to plan to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// North of home, m.
    pub north_m: f64,
    /// East of home, m.
    pub east_m: f64,
    /// Altitude above home, m.
    pub alt_rel_m: f64,
    /// Required arrival course, degrees (rounded to 30°), if the mission gives a yaw.
    pub heading_deg: Option<f64>,
    /// Straight speed limit on this leg, m/s (`None` = `HEX_VS_MAX`).
    pub speed_max_mps: Option<f64>,
    /// The mission item this waypoint comes from.
    pub item_seq: Option<u16>,
}
