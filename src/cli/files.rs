//! What `hexpilot plan`, `smooth` and `fly` share: the mission-file options, the parameters
//! and the zone outlines drawn in their SVGs.

use super::run::DEFAULT_PARAMS;
use anyhow::{Context, Result, anyhow};
use clap::Args;
use hexpilot::mission::feasibility::Limits;
use hexpilot::mission_file::MissionFile;
use hexpilot::params::ParamStore;
use hexpilot::planner::zones::{ShapeNe, ZoneNe};
use hexpilot::smoothing::geometry::circle_polygon;
use std::path::{Path, PathBuf};

/// Options of `hexpilot plan` and `hexpilot smooth`.
#[derive(Debug, Args)]
pub struct FileJobArgs {
    /// A QGroundControl `.plan` (mission and geoFence) or `QGC WPL 110` `.waypoints` file.
    pub file: PathBuf,
    /// Parameter file (QGroundControl .params format) over the built-in defaults.
    #[arg(long, value_name = "FILE", default_value = DEFAULT_PARAMS)]
    pub params: PathBuf,
    /// Write the result as JSON here (plan: points, limits, stats; smooth: samples, stats).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Draw it over the zones here (plan: honeycomb and path coloured by speed; smooth: plan
    /// and smoothed trajectory).
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
}

/// Built-in defaults, then the parameter file (the default path may be absent).
pub fn params_from(file: &Path) -> Result<ParamStore> {
    let mut p = ParamStore::from_embedded().context("built-in parameter metadata")?;
    if file.exists() || file != Path::new(DEFAULT_PARAMS) {
        p.load_params_file(file).map_err(|e| anyhow!("{e}"))?;
    }
    Ok(p)
}

/// Reads a mission file for `plan`, `smooth` and `fly` alike: parsed, then checked as an
/// upload of its lists would be (same refusals, same words), with the parameters in `lookup`.
/// A file without a home altitude is read with home at 0 m AMSL, and says so on stderr.
///
/// # Errors
/// The file's problem, as one line naming the file.
pub fn load_mission(path: &Path, lookup: &dyn Fn(&str) -> Option<f64>) -> Result<MissionFile> {
    let limits = Limits::from_lookup(lookup);
    let file =
        MissionFile::load_checked(path, &limits).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    note_home_alt(path, &file);
    Ok(file)
}

/// Says on stderr when the file gave no home altitude (read as 0 m AMSL).
pub fn note_home_alt(path: &Path, file: &MissionFile) {
    if !file.home_alt_given {
        eprintln!(
            "{}: plannedHomePosition has no altitude (null); home is taken at 0 m AMSL, so frame-0 (AMSL) altitudes count from sea level",
            path.display()
        );
    }
}

/// Zone outlines as closed (north, east) polylines for SVGs.
pub fn zone_outlines(zones: &[ZoneNe]) -> Vec<Vec<(f64, f64)>> {
    zones
        .iter()
        .map(|z| match &z.shape {
            ShapeNe::Polygon(v) => v.clone(),
            ShapeNe::Circle { centre, radius_m } => {
                circle_polygon(centre.0, centre.1, *radius_m, 48)
            }
        })
        .collect()
}
