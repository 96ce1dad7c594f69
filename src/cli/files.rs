//! `hexpilot plan FILE` and `hexpilot smooth FILE`: plan (and smooth) a `.plan` or
//! `.waypoints` mission without a vehicle, writing the contract JSON and an SVG.

use super::run::DEFAULT_PARAMS;
use anyhow::{Context, Result, anyhow};
use clap::Args;
use hexpilot::geo::LocalFrame;
use hexpilot::mission_file::MissionFile;
use hexpilot::params::ParamStore;
use hexpilot::planner::cli::run_plan;
use hexpilot::planner::route::{plan_items, route_from_items};
use hexpilot::planner::zones::{ShapeNe, ZoneNe};
use hexpilot::smoothing::cli::{SmoothJob, write_outputs};
use hexpilot::smoothing::geometry::circle_polygon;
use hexpilot::vehicle::config::VehicleConfig;
use hexpilot::vehicle::script::path::{LegEnd, ref_path};
use nalgebra::Vector3;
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

/// `hexpilot plan`.
pub fn plan(args: FileJobArgs) -> Result<()> {
    let params = params_from(&args.params)?;
    let summary =
        run_plan(&args.file, &|n| params.get_f64(n), args.out.as_deref(), args.svg.as_deref())
            .map_err(|e| anyhow!("{}: {e}", args.file.display()))?;
    println!("{}", summary.text);
    Ok(())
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

/// `hexpilot smooth`.
pub fn smooth(args: FileJobArgs) -> Result<()> {
    let params = params_from(&args.params)?;
    let cfg = VehicleConfig::from_params(&params);
    let file = MissionFile::load(&args.file).map_err(|e| anyhow!("{e}"))?;
    let fail = |e: &dyn std::fmt::Display| anyhow!("{}: {e}", args.file.display());
    let route = route_from_items(&file.items, &file.home).map_err(|e| fail(&e))?;
    let plan =
        plan_items(&cfg.planner, &file.home, &file.items, &file.fence).map_err(|e| fail(&e))?;
    let ends: Vec<LegEnd> = route
        .goals
        .iter()
        .map(|g| LegEnd {
            pos_ned_m: Vector3::new(g.north_m, g.east_m, -g.alt_rel_m),
            acceptance_m: cfg.acceptance_m,
        })
        .collect();
    let first = plan.points.first().ok_or_else(|| fail(&"empty plan"))?;
    let start = Vector3::new(first.ned_m[0], first.ned_m[1], first.ned_m[2]);
    let (path, _) = ref_path(&plan, start, &ends).map_err(|e| fail(&e))?;
    let frame = LocalFrame::new(file.home);
    let zones = zone_outlines(&ZoneNe::from_fence(&file.fence, &frame));
    let job = SmoothJob {
        airframe: &cfg.airframe,
        gains: &cfg.gains,
        step_s: params.get_f64("HSIM_SMOOTH_DT").unwrap_or(0.05),
        frame: &frame,
        zones_ne: &zones,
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
