//! Mission files: QGroundControl `.plan` JSON and `QGC WPL 110` `.waypoints` text, read into
//! mission items, a fence and a home position.
//!
//! The items are [`MissionItem`]s in MISSION_ITEM_INT shape (x/y in degE7 for global frames), so
//! they can be uploaded, planned (`hexpilot plan`), smoothed or flown unchanged. Fence geometry
//! from a `.plan` file is converted into fence-list items (5001–5004) and parsed with
//! [`Fence::from_items`], so file fences and uploaded fences take one path.
//!
//! `.waypoints` files follow ArduPilot's convention: **line 0 (the first item after the header)
//! is the home position**, not a mission item; items from line 1 on become mission items with
//! `seq` renumbered from 0. Such files carry no fence.
//!
//! [`MissionFile::load_checked`] is how `hexpilot plan`, `smooth` and `fly` read a file: after
//! parsing it runs the checks an upload of the same lists gets
//! ([`crate::mission::validate::validate_list`] then
//! [`crate::mission::feasibility::check_feasibility`], fence first, then mission, then
//! rally), so a file is accepted or refused exactly as a MAVLink upload of its items, with the
//! same words.

mod plan_json;
mod wpl;

use crate::geo::GeoPoint;
use crate::mission::feasibility::{self, Limits};
use crate::mission::fence::{Fence, FenceError};
use crate::mission::item::{MissionItem, MissionKind};
use crate::mission::validate::{ValidationError, validate_list};
use std::path::Path;
use thiserror::Error;

/// Which format a mission file was read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MissionFormat {
    /// QGroundControl `.plan` JSON.
    QgcPlan,
    /// `QGC WPL 110` text (`.waypoints`).
    Wpl110,
}

/// A mission read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionFile {
    /// Mission items (kind Mission), seq from 0.
    pub items: Vec<MissionItem>,
    /// Fence-list items (kind Fence) built from the file's geoFence, seq from 0.
    pub fence_items: Vec<MissionItem>,
    /// The fence parsed from `fence_items`.
    pub fence: Fence,
    /// Rally points (kind Rally, MAV_CMD_NAV_RALLY_POINT, frame 3) from a `.plan`'s
    /// `rallyPoints`, seq from 0.
    pub rally_items: Vec<MissionItem>,
    /// Home position (AMSL altitude; 0 m when the file gave none, see `home_alt_given`).
    pub home: GeoPoint,
    /// Whether the file gave the home altitude (a `.plan` may carry `null`).
    pub home_alt_given: bool,
    /// For each mission item (by seq), where in the file it came from.
    pub origins: Vec<Origin>,
    /// The format the file was in.
    pub format: MissionFormat,
}

/// Where a mission item came from in its file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Origin {
    /// `.plan`: index in `mission.items`; `.waypoints`: 1-based line number.
    pub file_index: usize,
    /// The complex item type (`survey`, `CorridorScan`) if it was stored inside one.
    pub complex: Option<String>,
}

/// Why a mission file could not be read.
#[derive(Debug, Error)]
pub enum MissionFileError {
    /// The file could not be read.
    #[error("cannot read mission file {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Neither a `.plan` JSON nor a `QGC WPL 110` file.
    #[error(
        "unknown mission file format (first line {first_line:?}); expected QGroundControl .plan JSON or a 'QGC WPL 110' .waypoints file"
    )]
    UnknownFormat {
        /// The first line seen, truncated.
        first_line: String,
    },
    /// The JSON is malformed.
    #[error("invalid .plan JSON: {0}")]
    Json(String),
    /// A required field is missing or has the wrong type.
    #[error(".plan field {field} is missing or invalid: {why}")]
    Field {
        /// Dotted path of the field.
        field: String,
        /// What was wrong.
        why: String,
    },
    /// A complex item without the items QGroundControl stores for it (a StructureScan, or a
    /// Survey / CorridorScan without `TransectStyleComplexItem.Items`).
    #[error(
        "mission.items[{index}] is a {kind} complex item without stored items (TransectStyleComplexItem.Items); hexpilot flies the items QGroundControl stores for a Survey or CorridorScan: open and save the plan in QGroundControl 4.x, or convert the item to waypoints"
    )]
    ComplexItem {
        /// Index in the file's item list.
        index: usize,
        /// `complexItemType`.
        kind: String,
    },
    /// A `.waypoints` line is malformed.
    #[error(".waypoints line {line}: {why}")]
    WplLine {
        /// 1-based line number in the file.
        line: usize,
        /// What was wrong.
        why: String,
    },
    /// The file has no home position (a `.waypoints` file without line 0).
    #[error("mission file has no home position (for .waypoints, line 0 must be home)")]
    NoHome,
    /// A home position out of range.
    #[error("home position ({lat}, {lon}, {alt} m) is not a valid WGS84 position")]
    BadHome {
        /// Latitude, degrees.
        lat: f64,
        /// Longitude, degrees.
        lon: f64,
        /// Altitude AMSL, m.
        alt: f64,
    },
    /// The fence in the file is inconsistent.
    #[error("geoFence: {0}")]
    Fence(#[from] FenceError),
    /// The items would be refused by an upload: the upload's own reason.
    #[error("{error}{at}")]
    Refused {
        /// The upload's reason.
        error: ValidationError,
        /// Where the item is in the file when that is not obvious from its seq
        /// (`" (mission.items[2], a survey)"`), else empty.
        at: String,
    },
}

impl MissionFile {
    /// Reads and parses the file at `path` (format detected from the content).
    ///
    /// # Errors
    /// I/O failures and any [`MissionFileError`] from parsing.
    pub fn load(path: &Path) -> Result<MissionFile, MissionFileError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| MissionFileError::Io { path: path.display().to_string(), source })?;
        MissionFile::parse(&text)
    }

    /// Reads the file at `path` and checks its lists as an upload would (see the module doc);
    /// `limits` come from the parameters the vehicle would fly with.
    ///
    /// # Errors
    /// Everything [`MissionFile::load`] refuses, and [`MissionFileError::Refused`] with the
    /// upload's reason.
    pub fn load_checked(path: &Path, limits: &Limits) -> Result<MissionFile, MissionFileError> {
        let file = MissionFile::load(path)?;
        file.check(limits)?;
        Ok(file)
    }

    /// Runs the upload checks on the file's fence, mission and rally lists (in that order, as
    /// a ground station uploads them), against the file's home.
    ///
    /// # Errors
    /// [`MissionFileError::Refused`] with the first refusal.
    pub fn check(&self, limits: &Limits) -> Result<(), MissionFileError> {
        let no_fence = Fence::default();
        let env = |fence| feasibility::Env { home: self.home, fence, limits: *limits };
        let lists = [
            (MissionKind::Fence, &self.fence_items, env(&no_fence)),
            (MissionKind::Mission, &self.items, env(&self.fence)),
            (MissionKind::Rally, &self.rally_items, env(&self.fence)),
        ];
        for (kind, items, env) in lists {
            validate_list(kind, items)
                .and_then(|()| feasibility::check_feasibility(kind, items, &env))
                .map_err(|error| self.refused(kind, error))?;
        }
        Ok(())
    }

    fn refused(&self, kind: MissionKind, error: ValidationError) -> MissionFileError {
        let seq = error.seq();
        let origin = (kind == MissionKind::Mission)
            .then(|| seq.and_then(|s| self.origins.get(usize::from(s))))
            .flatten();
        let at = match (origin, self.format) {
            (Some(Origin { file_index, complex: Some(kind) }), _) => {
                format!(" (in mission.items[{file_index}], a {kind})")
            }
            (Some(Origin { file_index, complex: None }), MissionFormat::Wpl110) => {
                format!(" (line {file_index} of the file)")
            }
            _ => String::new(),
        };
        MissionFileError::Refused { error, at }
    }

    /// Parses file content: JSON (starts with `{`) as `.plan`, `QGC WPL 110` as `.waypoints`.
    ///
    /// # Errors
    /// [`MissionFileError::UnknownFormat`] or a format-specific error.
    pub fn parse(text: &str) -> Result<MissionFile, MissionFileError> {
        let trimmed = text.trim_start_matches('\u{feff}').trim_start();
        if trimmed.starts_with('{') {
            return plan_json::parse(trimmed);
        }
        let first = trimmed.lines().next().unwrap_or("").trim();
        if first.starts_with("QGC WPL 110") {
            return wpl::parse(trimmed);
        }
        Err(MissionFileError::UnknownFormat { first_line: first.chars().take(40).collect() })
    }
}

fn check_home(home: GeoPoint) -> Result<GeoPoint, MissionFileError> {
    if home.is_valid() {
        Ok(home)
    } else {
        Err(MissionFileError::BadHome {
            lat: home.lat_deg,
            lon: home.lon_deg,
            alt: home.alt_amsl_m,
        })
    }
}

/// Degrees to degE7, saturating (out-of-range values are caught by the fence/home checks).
fn deg_e7(deg: f64) -> i32 {
    (deg * 1e7).round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
}
