//! Command-line support for `hexpilot smooth FILE [--params FILE] [--out traj.json]
//! [--svg traj.svg]`: smooth an already-built reference path and write the outputs.
//!
//! This is the one place in the smoothing module that reads the wall clock (to report
//! `stats.smooth_ms`) and writes files; the core ([`smooth`](super::smooth())) does neither.

use super::{SmoothError, SmoothResult, smooth, svg, traj_json};
use crate::control::Gains;
use crate::dynamics::Airframe;
use crate::geo::LocalFrame;
use crate::guidance::RefPath;
use std::path::Path;

/// Spacing of the samples written to `traj.json`, s (the run itself uses the smoothing step).
pub const JSON_SAMPLE_DT_S: f64 = 0.1;

/// What [`write_outputs`] needs besides the path.
#[derive(Debug, Clone, Copy)]
pub struct SmoothJob<'a> {
    /// The airframe.
    pub airframe: &'a Airframe,
    /// Controller gains.
    pub gains: &'a Gains,
    /// Smoothing time step, s (`HSIM_SMOOTH_DT`).
    pub step_s: f64,
    /// Home frame for lat/lon.
    pub frame: &'a LocalFrame,
    /// Zones as closed (north, east) polylines in m, for the SVG.
    pub zones_ne: &'a [Vec<(f64, f64)>],
}

/// Smooths `path`, then writes `traj.json` to `out_json` and the SVG to `out_svg` (each if
/// given, atomically). Returns the result and the measured smoothing time in ms.
#[expect(
    clippy::disallowed_methods,
    reason = "the CLI reports its own wall time (stats contract key)"
)]
pub fn write_outputs(
    path: &RefPath,
    job: &SmoothJob,
    out_json: Option<&Path>,
    out_svg: Option<&Path>,
) -> Result<(SmoothResult, f64), SmoothError> {
    let t0 = std::time::Instant::now();
    let result = smooth(path, job.airframe, job.gains, job.step_s)?;
    let smooth_ms = t0.elapsed().as_secs_f64() * 1e3;
    if let Some(p) = out_json {
        let text = traj_json::traj_json(&result, job.frame, smooth_ms, JSON_SAMPLE_DT_S);
        write(p, text.as_bytes())?;
    }
    if let Some(p) = out_svg {
        let plan: Vec<(f64, f64)> =
            path.points().iter().map(|q| (q.pos_ned_m.x, q.pos_ned_m.y)).collect();
        let traj: Vec<(f64, f64)> = traj_json::decimate(&result.samples, JSON_SAMPLE_DT_S)
            .iter()
            .map(|s| (s.pos_ned_m.x, s.pos_ned_m.y))
            .collect();
        write(p, svg::svg(&plan, &traj, job.zones_ne).as_bytes())?;
    }
    Ok((result, smooth_ms))
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), SmoothError> {
    crate::persist::atomic_write(path, bytes)
        .map_err(|e| SmoothError::Write { path: path.display().to_string(), reason: e.to_string() })
}
