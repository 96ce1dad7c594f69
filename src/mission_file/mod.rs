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

mod plan_json;
mod wpl;

use crate::geo::GeoPoint;
use crate::mission::fence::{Fence, FenceError};
use crate::mission::item::MissionItem;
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
    /// Home position (AMSL altitude).
    pub home: GeoPoint,
    /// The format the file was in.
    pub format: MissionFormat,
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
    /// A complex item (survey, corridor scan, structure scan) which hexpilot does not expand.
    #[error(
        "mission item {index} is a complex item ({kind}); hexpilot reads only simple items: convert it to waypoints in QGroundControl first"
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
