//! What `hexpilot fly` reports: the JSON written by `--report FILE`, and the incident list
//! (every failsafe and failure event with its simulated time, place and action) that is also
//! printed after the run.

use hexpilot::vehicle::failsafe::Incident;

/// What the flight did.
#[derive(Debug, Default, serde::Serialize)]
pub struct Report {
    /// The mission file.
    pub mission: String,
    /// The `--events` file, if any.
    pub events_file: Option<String>,
    /// Whether the mission was flown to its end and the vehicle disarmed.
    pub completed: bool,
    /// Samples (every 20 ms) inside a no-flight zone of the fence stored at the time.
    pub zone_violations: u64,
    /// Samples inside the NAV_TRAFF_A_HOR / NAV_TRAFF_A_VER cylinder of a scripted ADS-B target
    /// (true positions).
    pub traffic_violations: u64,
    /// Closest horizontal approach to a scripted ADS-B target while within its vertical
    /// distance, m (None: never within it).
    pub traffic_closest_m: Option<f64>,
    /// Items reached.
    pub items: Vec<ItemReached>,
    /// Every failsafe and failure event, oldest first.
    pub incidents: Vec<IncidentLine>,
    /// What the `--events` file did, one line each.
    pub scenario: Vec<String>,
    /// Distance flown, m.
    pub distance_m: f64,
    /// Largest path cross-track error, m.
    pub max_cross_track_m: f64,
    /// Simulated time, s.
    pub sim_s: f64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Simulated over wall time.
    pub speedup: f64,
    /// Messages encoded.
    pub messages_encoded: u64,
}

/// A mission item reached.
#[derive(Debug, serde::Serialize)]
pub struct ItemReached {
    /// The item.
    pub seq: u16,
    /// When, simulated s.
    pub t_s: f64,
}

/// One incident as reported.
#[derive(Debug, Clone, serde::Serialize)]
pub struct IncidentLine {
    /// When, simulated s.
    pub t_s: f64,
    /// Where, m north of home.
    pub north_m: f64,
    /// Where, m east of home.
    pub east_m: f64,
    /// Where, m above home.
    pub alt_m: f64,
    /// What happened (the STATUSTEXT).
    pub text: String,
    /// The failsafe's cause, if it was one.
    pub cause: Option<String>,
    /// The action taken ("none" when the event took none).
    pub action: String,
}

impl IncidentLine {
    /// The reported form of `i`.
    pub fn from_incident(i: &Incident) -> Self {
        Self {
            t_s: i.at.as_secs_f64(),
            north_m: i.pos_ned_m.x,
            east_m: i.pos_ned_m.y,
            alt_m: -i.pos_ned_m.z,
            text: i.text.clone(),
            cause: i.cause.map(|c| c.name().to_string()),
            action: i.action.map_or("none", |a| a.name()).to_string(),
        }
    }

    /// One printed line: `#n  t s  (N, E, alt)  action: text`.
    pub fn line(&self, n: usize) -> String {
        format!(
            "  #{n} {:>7.1} s at ({:.0} N, {:.0} E, {:.0} m) [{}] {}",
            self.t_s, self.north_m, self.east_m, self.alt_m, self.action, self.text
        )
    }
}
