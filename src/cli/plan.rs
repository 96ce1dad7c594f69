//! `hexpilot plan FILE [--params FILE] [--out plan.json] [--svg plan.svg]`: reads the mission
//! file, builds the route the vehicle would fly with these parameters (armed on the ground at
//! home, in Mission: `hexpilot::vehicle::script::route::home_route`, the vehicle's own
//! interpreter), measures the wall time, writes the route as one plan atomically and prints a
//! one-paragraph summary. The planner and the route touch neither files nor the clock.

use super::files::{FileJobArgs, params_from};
use super::json::plan::plan_json;
use super::svg::plan::plan_svg;
use anyhow::anyhow;
use hexpilot::geo::LocalFrame;
use hexpilot::mission::feasibility::Limits;
use hexpilot::mission_file::{MissionFile, MissionFileError};
use hexpilot::params::ParamStore;
use hexpilot::planner::Plan;
use hexpilot::planner::zones::ZoneNe;
use hexpilot::vehicle::config::VehicleConfig;
use hexpilot::vehicle::script::route::{RouteError, home_route};
use hexpilot::vehicle::script::route_plan::{NoLegs, route_plan};
use std::path::Path;
use thiserror::Error;

/// Why `hexpilot plan` failed (one readable line each; exit non-zero).
#[derive(Debug, Error)]
pub enum PlanCliError {
    /// The mission file could not be read.
    #[error("{0}")]
    File(#[from] MissionFileError),
    /// Interpreting or planning the mission failed.
    #[error("planning failed: {0}")]
    Plan(#[from] RouteError),
    /// The mission flies no leg.
    #[error("planning failed: {0}")]
    NoLegs(#[from] NoLegs),
    /// An output could not be written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The output path.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
}

/// `hexpilot plan`.
pub fn plan(args: FileJobArgs) -> anyhow::Result<()> {
    let params = params_from(&args.params)?;
    let (_, summary) = run_plan(&args.file, &params, args.out.as_deref(), args.svg.as_deref())
        .map_err(|e| anyhow!("{}: {e}", args.file.display()))?;
    println!("{summary}");
    Ok(())
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), PlanCliError> {
    hexpilot::persist::atomic_write(path, bytes)
        .map_err(|source| PlanCliError::Write { path: path.display().to_string(), source })
}

/// Plans the mission in `input` as the vehicle configured by `params` would fly it and writes
/// `out_json` / `out_svg` if given. Returns the plan and a one-paragraph summary of it.
///
/// # Errors
/// [`PlanCliError`] naming the file, the planning failure or the output path.
#[expect(
    clippy::disallowed_methods,
    reason = "the CLI reports its own wall time (stats contract key)"
)]
pub fn run_plan(
    input: &Path,
    params: &ParamStore,
    out_json: Option<&Path>,
    out_svg: Option<&Path>,
) -> Result<(Plan, String), PlanCliError> {
    let mission = MissionFile::load_checked(input, &Limits::from_params(params))?;
    super::files::note_home_alt(input, &mission);
    let vcfg = VehicleConfig::from_params(params);
    let cfg = &vcfg.planner;
    let frame = LocalFrame::new(mission.home);
    let t0 = std::time::Instant::now();
    let route = home_route(&vcfg, &mission.home, &mission.items, &mission.fence)?;
    let (plan, _) = route_plan(&route, &frame, cfg.vz_mps)?;
    let plan_ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut wrote = Vec::new();
    if let Some(p) = out_json {
        let text = serde_json::to_string_pretty(&plan_json(&plan, plan_ms))
            .map_err(|e| PlanCliError::Write { path: p.display().to_string(), source: e.into() })?;
        write(p, text.as_bytes())?;
        wrote.push(p.display().to_string());
    }
    if let Some(p) = out_svg {
        let zones = ZoneNe::from_fence(&mission.fence, &frame);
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
    Ok((plan, text))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name)
    }

    fn defaults() -> ParamStore {
        ParamStore::from_embedded().expect("built-in parameters")
    }

    #[test]
    fn writes_plan_json_with_the_contract_keys_and_an_svg() {
        let dir = tempfile::tempdir().expect("tempdir");
        let (json_path, svg_path) = (dir.path().join("plan.json"), dir.path().join("plan.svg"));
        let (plan, text) =
            run_plan(&example("nfz_detour.plan"), &defaults(), Some(&json_path), Some(&svg_path))
                .expect("plans");
        assert!(text.contains("legs") && text.contains("plan.svg"), "{}", text);
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json_path).expect("json"))
                .expect("valid");
        let keys = |o: &serde_json::Value| {
            let mut k: Vec<String> = o.as_object().expect("object").keys().cloned().collect();
            k.sort();
            k
        };
        assert_eq!(keys(&v), ["limits", "points", "stats"]);
        assert_eq!(keys(&v["limits"]), ["accel_mps2", "cell_m", "decel_mps2", "level_m"]);
        assert_eq!(keys(&v["stats"]), ["duration_s", "expansions", "length_m", "plan_ms"]);
        let pts = v["points"].as_array().expect("points");
        assert_eq!(pts.len(), plan.points.len());
        let mut expect = [
            "alt_m",
            "heading_deg",
            "lat",
            "level",
            "lon",
            "maneuver",
            "speed_max_mps",
            "speed_min_mps",
            "speed_mps",
            "t_s",
        ];
        expect.sort_unstable();
        for p in pts {
            assert_eq!(keys(p), expect);
        }
        assert_eq!(pts[0]["maneuver"], "start");
        assert_eq!(pts[0]["alt_m"], 0.0);
        assert_eq!(pts.last().expect("last")["maneuver"], "land");
        assert!(pts.iter().any(|p| p["maneuver"] == "turn"));
        assert_eq!(v["limits"]["cell_m"], 20.0);
        let svg = std::fs::read_to_string(&svg_path).expect("svg");
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("exclusion circle") && svg.contains("<line"), "zones and path drawn");
    }

    #[test]
    fn parameters_come_from_the_lookup() {
        let mut coarse = defaults();
        coarse.set("HEX_CELL_M", 40.0).expect("in range");
        let (plan, text) =
            run_plan(&example("short_hop.plan"), &coarse, None, None).expect("plans");
        assert_eq!(plan.cell_m, 40.0);
        assert!(text.contains("40 m cells"), "{text}");
    }

    #[test]
    fn failures_are_readable() {
        let dir = tempfile::tempdir().expect("tempdir");
        let text = std::fs::read_to_string(example("nfz_detour.plan")).expect("read");
        let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
        // Move the second waypoint into the middle of the first exclusion circle.
        let centre = v["geoFence"]["circles"][0]["circle"]["center"].clone();
        v["mission"]["items"][3]["params"][4] = centre[0].clone();
        v["mission"]["items"][3]["params"][5] = centre[1].clone();
        let bad = dir.path().join("bad.plan");
        std::fs::write(&bad, serde_json::to_string(&v).expect("json")).expect("write");
        let err = run_plan(&bad, &defaults(), None, None).expect_err("goal in zone");
        assert!(matches!(err, PlanCliError::Plan(_)), "{err}");
        let msg = err.to_string();
        assert!(msg.contains("leg 2") && msg.contains("exclusion circle (fence item"), "{msg}");
        let err =
            run_plan(&dir.path().join("nope.plan"), &defaults(), None, None).expect_err("missing");
        assert!(matches!(err, PlanCliError::File(_)), "{err}");
        let not_a_dir = dir.path().join("file.txt");
        std::fs::write(&not_a_dir, "x").expect("write");
        let out = not_a_dir.join("plan.json");
        let err =
            run_plan(&example("short_hop.plan"), &defaults(), Some(&out), None).expect_err("dir");
        assert!(matches!(err, PlanCliError::Write { .. }), "{err}");
    }
}
