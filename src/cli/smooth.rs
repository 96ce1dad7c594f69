//! `hexpilot smooth FILE [--params FILE] [--out traj.json] [--svg traj.svg]`: build the route the
//! vehicle would fly (the same route `hexpilot plan` shows), smooth its reference path through
//! the helicopter model and write the outputs.
//!
//! This is the one place of smoothing that reads the wall clock (to report `stats.smooth_ms`)
//! and writes files; the core (`hexpilot::smoothing::smooth`) does neither.

use super::files::{FileJobArgs, load_mission, params_from, zone_outlines};
use super::json::traj::{decimate, traj_json};
use super::svg::traj::svg;
use anyhow::anyhow;
use hexpilot::control::Gains;
use hexpilot::dynamics::Airframe;
use hexpilot::geo::LocalFrame;
use hexpilot::guidance::RefPath;
use hexpilot::planner::zones::ZoneNe;
use hexpilot::smoothing::{SmoothError, SmoothResult, SmoothWind, smooth_in_wind};
use hexpilot::vehicle::config::VehicleConfig;
use hexpilot::vehicle::script::path::ref_path;
use hexpilot::vehicle::script::route::home_route;
use hexpilot::vehicle::script::route_plan::route_plan;
use std::path::Path;
use thiserror::Error;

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
    /// The wind (`SIM_WIND_*`; calm with HSIM_DIST_ON 0).
    pub wind: SmoothWind,
}

/// Why [`write_outputs`] failed.
#[derive(Debug, Error)]
pub enum SmoothCliError {
    /// Smoothing itself failed.
    #[error(transparent)]
    Smooth(#[from] SmoothError),
    /// Writing an output failed.
    #[error("could not write {path}: {reason}; check the directory exists and is writable")]
    Write {
        /// The file.
        path: String,
        /// The I/O error.
        reason: String,
    },
}

/// `hexpilot smooth`.
pub fn smooth(args: FileJobArgs) -> anyhow::Result<()> {
    let params = params_from(&args.params)?;
    let cfg = VehicleConfig::from_params(&params);
    let file = load_mission(&args.file, &|n| params.get_f64(n))?;
    let fail = |e: &dyn std::fmt::Display| anyhow!("{}: {e}", args.file.display());
    let frame = LocalFrame::new(file.home);
    let route = home_route(&cfg, &file.home, &file.items, &file.fence).map_err(|e| fail(&e))?;
    let (plan, ends) = route_plan(&route, &frame, cfg.planner.vz_mps).map_err(|e| fail(&e))?;
    let (path, _) = ref_path(&plan, route.start_ned_m, &ends).map_err(|e| fail(&e))?;
    let zones = zone_outlines(&ZoneNe::from_fence(&file.fence, &frame));
    let job = SmoothJob {
        airframe: &cfg.airframe,
        gains: &cfg.gains,
        step_s: params.get_f64("HSIM_SMOOTH_DT").unwrap_or(0.05),
        frame: &frame,
        zones_ne: &zones,
        wind: SmoothWind::of(&cfg.physics),
    };
    let (result, smooth_ms) = write_outputs(&path, &job, args.out.as_deref(), args.svg.as_deref())
        .map_err(|e| fail(&e))?;
    println!(
        "smoothed {} samples over {:.1} s in {smooth_ms:.1} ms; max cross-track {:.2} m",
        result.samples.len(),
        result.duration_s,
        result.max_cross_track_m
    );
    Ok(())
}

/// Smooths `path`, then writes `traj.json` to `out_json` and the SVG to `out_svg` (each if
/// given, atomically). Returns the result and the measured smoothing time in ms.
///
/// # Errors
/// [`SmoothCliError`]: the smoothing failure or the output that could not be written.
#[expect(
    clippy::disallowed_methods,
    reason = "the CLI reports its own wall time (stats contract key)"
)]
pub fn write_outputs(
    path: &RefPath,
    job: &SmoothJob,
    out_json: Option<&Path>,
    out_svg: Option<&Path>,
) -> Result<(SmoothResult, f64), SmoothCliError> {
    let t0 = std::time::Instant::now();
    let result = smooth_in_wind(path, job.airframe, job.gains, job.step_s, &job.wind)?;
    let smooth_ms = t0.elapsed().as_secs_f64() * 1e3;
    if let Some(p) = out_json {
        let text = traj_json(&result, job.frame, smooth_ms, JSON_SAMPLE_DT_S);
        write(p, text.as_bytes())?;
    }
    if let Some(p) = out_svg {
        let plan: Vec<(f64, f64)> =
            path.points().iter().map(|q| (q.pos_ned_m.x, q.pos_ned_m.y)).collect();
        let traj: Vec<(f64, f64)> = decimate(&result.samples, JSON_SAMPLE_DT_S)
            .iter()
            .map(|s| (s.pos_ned_m.x, s.pos_ned_m.y))
            .collect();
        write(p, svg(&plan, &traj, job.zones_ne).as_bytes())?;
    }
    Ok((result, smooth_ms))
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), SmoothCliError> {
    hexpilot::persist::atomic_write(path, bytes).map_err(|e| SmoothCliError::Write {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::test_paths::{home, small_path};

    #[test]
    fn cli_support_writes_both_files() {
        let dir = tempfile::tempdir().expect("temp dir");
        let json = dir.path().join("traj.json");
        let svg_path = dir.path().join("traj.svg");
        let frame = home();
        let zones = vec![vec![(40.0, 20.0), (80.0, 20.0), (80.0, 40.0), (40.0, 40.0)]];
        let job = SmoothJob {
            airframe: &Airframe::small_5kg(),
            gains: &Gains::default(),
            step_s: 0.04,
            frame: &frame,
            zones_ne: &zones,
            wind: SmoothWind::default(),
        };
        let (r, ms) =
            write_outputs(&small_path(), &job, Some(&json), Some(&svg_path)).expect("written");
        assert!(r.finished && ms >= 0.0);
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).expect("json")).expect("parse");
        assert_eq!(v["stats"]["duration_s"].as_f64(), Some(r.duration_s));
        assert!(std::fs::read_to_string(&svg_path).expect("svg").contains("<polygon"));
        // A path below a regular file cannot be written.
        let bad = json.join("traj.json");
        let err = write_outputs(&small_path(), &job, Some(&bad), None)
            .map(|_| ())
            .expect_err("below a file");
        assert!(err.to_string().contains("could not write"), "{err}");
    }
}
