//! The shell of `hexpilot plan FILE [--params FILE] [--out plan.json] [--svg plan.svg]`: reads
//! the mission file, plans with the parameters from `lookup`, measures the wall time, writes
//! the outputs atomically and returns a one-paragraph summary. The only planner code that
//! touches files or the clock.

use super::PlanError;
use super::config::PlannerConfig;
use super::json::plan_json;
use super::plan::Plan;
use super::route::plan_items;
use super::svg::plan_svg;
use super::zones::ZoneNe;
use crate::geo::LocalFrame;
use crate::mission_file::{MissionFile, MissionFileError};
use std::path::Path;
use thiserror::Error;

/// What `hexpilot plan` prints and keeps.
#[derive(Debug, Clone)]
pub struct PlanSummary {
    /// The plan.
    pub plan: Plan,
    /// Wall time of planning, ms.
    pub plan_ms: f64,
    /// One readable paragraph.
    pub text: String,
}

/// Why `hexpilot plan` failed (one readable line each; exit non-zero).
#[derive(Debug, Error)]
pub enum PlanCliError {
    /// The mission file could not be read.
    #[error("{0}")]
    File(#[from] MissionFileError),
    /// Planning failed.
    #[error("planning failed: {0}")]
    Plan(#[from] PlanError),
    /// An output could not be written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The output path.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), PlanCliError> {
    crate::persist::atomic_write(path, bytes)
        .map_err(|source| PlanCliError::Write { path: path.display().to_string(), source })
}

/// Plans the mission in `input` and writes `out_json` / `out_svg` if given.
///
/// # Errors
/// [`PlanCliError`] naming the file, the planning failure or the output path.
#[expect(
    clippy::disallowed_methods,
    reason = "the CLI reports its own wall time (stats contract key)"
)]
pub fn run_plan(
    input: &Path,
    lookup: &dyn Fn(&str) -> Option<f64>,
    out_json: Option<&Path>,
    out_svg: Option<&Path>,
) -> Result<PlanSummary, PlanCliError> {
    let mission = MissionFile::load(input)?;
    let cfg = PlannerConfig::from_lookup(lookup);
    let t0 = std::time::Instant::now();
    let plan = plan_items(&cfg, &mission.home, &mission.items, &mission.fence)?;
    let plan_ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut wrote = Vec::new();
    if let Some(p) = out_json {
        let text = serde_json::to_string_pretty(&plan_json(&plan, plan_ms))
            .map_err(|e| PlanCliError::Write { path: p.display().to_string(), source: e.into() })?;
        write(p, text.as_bytes())?;
        wrote.push(p.display().to_string());
    }
    if let Some(p) = out_svg {
        let zones = ZoneNe::from_fence(&mission.fence, &LocalFrame::new(mission.home));
        write(p, plan_svg(&plan, &zones).as_bytes())?;
        wrote.push(p.display().to_string());
    }
    let vmax = plan.points.iter().map(|p| p.speed_mps).fold(0.0, f64::max);
    let mut text = format!(
        "planned {} legs ({} points) from {}: {:.2} km, {:.0} s, top speed {:.1} m/s, {} expansions in {:.1} ms ({} zones, {:.0} m cells, {:.0} m levels)",
        plan.legs.len(),
        plan.points.len(),
        input.display(),
        plan.length_m / 1e3,
        plan.duration_s,
        vmax,
        plan.expansions,
        plan_ms,
        mission.fence.zones.len(),
        cfg.cell_m,
        cfg.level_m
    );
    if !wrote.is_empty() {
        text.push_str(&format!("; wrote {}", wrote.join(", ")));
    }
    Ok(PlanSummary { plan, plan_ms, text })
}
