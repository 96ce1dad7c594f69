//! `hexpilot fly FILE`: fly a whole `.plan` / `.waypoints` mission headless, from takeoff to
//! landing, through the same vehicle a ground station talks to (commands go in as MAVLink,
//! telemetry is encoded as it would be on a link). Exits 0 only if the mission completed
//! without the vehicle entering a no-flight zone (of the fence stored at the time) or the
//! cylinder of a scripted ADS-B target. `--events FILE` scripts parameter changes, fence
//! uploads and ADS-B targets during the run ([`super::scenario`]); every failsafe and failure
//! event is printed, written to the `--report` and marked on the `--svg`.

use super::files::{params_from, zone_outlines};
use super::fly_report::{IncidentLine, ItemReached, Report};
use super::run::DEFAULT_PARAMS;
use super::scenario::{Driver, Scenario};
use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use hexpilot::geo::LocalFrame;
use hexpilot::mission::fence::Fence;
use hexpilot::mission::item::MissionKind;
use hexpilot::mission::store::MissionStore;
use hexpilot::mission_file::MissionFile;
use hexpilot::planner::zones::ZoneNe;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::{Decoded, Encoder};
use hexpilot::protocol::command::command_long;
use hexpilot::runtime::tlog::TlogWriter;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::{SimDuration, SimTime};
use hexpilot::vehicle::MissionState;
use hexpilot::vehicle::traffic::{TrafficConfig, separated};
use hexpilot::vehicle::zones::{FenceZones, zone_containing_in};
use hexpilot::world::outbound::{LinkId, Outbound, Payload};
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::{MavCmd, MavMessage, MavResult};
use nalgebra::Vector3;
use std::io::BufWriter;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The pseudo ground station the headless run commands from.
pub(super) const GCS: MavId = MavId { system_id: 255, component_id: 190 };
/// Simulated time per loop iteration.
const CHUNK: SimDuration = SimDuration::from_millis(20);

/// Options of `hexpilot fly`.
#[derive(Debug, Args)]
pub struct FlyArgs {
    /// A QGroundControl `.plan` or `QGC WPL 110` `.waypoints` mission.
    pub file: PathBuf,
    /// `max` (as fast as the CPU allows) or a factor over real time.
    #[arg(long, default_value = "max")]
    pub speedup: String,
    /// Parameter file (QGroundControl .params format) over the built-in defaults.
    #[arg(long, value_name = "FILE", default_value = DEFAULT_PARAMS)]
    pub params: PathBuf,
    /// Write a JSON report: items reached, incidents (failsafes, failures, traffic replans with
    /// time, place and action), distance, cross-track, wall time, speedup.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Scripted events: timed PARAM_SETs, fence uploads and ADS-B targets (TOML).
    #[arg(long, value_name = "FILE")]
    pub events: Option<PathBuf>,
    /// Record the telemetry stream as a .tlog (readable by pymavlink's mavlogdump.py).
    #[arg(long, value_name = "FILE")]
    pub tlog: Option<PathBuf>,
    /// Draw the mission, the flown track and the zones.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Give up after this much simulated time, s.
    #[arg(long, default_value_t = 7200.0)]
    pub max_sim_s: f64,
    /// Mean wind `SPEED,DIR`: m/s, and degrees it comes from (0 = from north); sets
    /// SIM_WIND_SPD and SIM_WIND_DIR over the parameter file.
    #[arg(long, value_name = "SPD,DIR", value_parser = parse_wind)]
    pub wind: Option<(f64, f64)>,
}

/// `SPEED,DIR` of `--wind`: two finite numbers, speed ≥ 0.
fn parse_wind(s: &str) -> Result<(f64, f64), String> {
    let bad = || format!("--wind {s:?} must be SPEED,DIR: m/s and degrees from (e.g. 8,270)");
    let (spd, dir) = s.split_once(',').ok_or_else(bad)?;
    let spd: f64 = spd.trim().parse().map_err(|_| bad())?;
    let dir: f64 = dir.trim().parse().map_err(|_| bad())?;
    if !(spd.is_finite() && dir.is_finite() && spd >= 0.0) {
        return Err(bad());
    }
    Ok((spd, dir.rem_euclid(360.0)))
}

fn command(cmd: MavCmd, p: [f32; 7]) -> Decoded {
    let vehicle = MavId { system_id: 1, component_id: 1 };
    Decoded::Message { from: GCS, msg: Box::new(command_long(cmd, vehicle, p)) }
}

/// The world for a mission file: its home, items and fence, one link for telemetry.
fn world_for(file: &MissionFile, params: hexpilot::params::ParamStore) -> Result<World> {
    let mut missions = MissionStore::new();
    missions
        .replace(MissionKind::Fence, file.fence_items.clone())
        .map_err(|e| anyhow!("fence: {e}"))?;
    missions
        .replace(MissionKind::Mission, file.items.clone())
        .map_err(|e| anyhow!("mission: {e}"))?;
    Ok(World::new(WorldConfig {
        own: MavId { system_id: 1, component_id: 1 },
        home: file.home,
        links: vec![LinkProfile::Normal],
        params,
        missions,
    }))
}

/// `hexpilot fly`.
pub fn fly(args: FlyArgs) -> Result<()> {
    let pace = match args.speedup.as_str() {
        "max" => None,
        s => match s.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => Some(x),
            _ => bail!("--speedup {s:?} must be `max` or a positive number"),
        },
    };
    let mut params = params_from(&args.params)?;
    if let Some((spd, dir)) = args.wind {
        params.set("SIM_WIND_SPD", spd).map_err(|e| anyhow!("--wind speed {spd}: {e}"))?;
        params.set("SIM_WIND_DIR", dir).map_err(|e| anyhow!("--wind direction {dir}: {e}"))?;
    }
    let file = super::files::load_mission(&args.file, &|n| params.get_f64(n))?;
    let scenario = match &args.events {
        Some(p) => Some(Scenario::load(p)?),
        None => None,
    };
    let world = world_for(&file, params)?;
    let mut run = FlyRun::new(world, &file, &args)?;
    run.driver = scenario.map(|s| Driver::new(s, file.home));
    run.poll_events()?;
    run.start()?;
    let report = run.fly(pace, args.max_sim_s)?;
    run.finish(report, &args)
}

/// One headless run: the world, what it is checked against, and what it reported.
struct FlyRun {
    world: World,
    frame: LocalFrame,
    /// The stored fence in the local frame.
    zones: FenceZones,
    encoder: Encoder,
    tlog: Option<TlogWriter<BufWriter<std::fs::File>>>,
    out: Vec<Outbound>,
    report: Report,
    track_ne: Vec<(f64, f64)>,
    waypoints_ne: Vec<(f64, f64)>,
    /// The scripted events, if any.
    driver: Option<Driver>,
    /// Every fence the run had (the file's, then each upload), for the picture.
    fences: Vec<Fence>,
}

impl FlyRun {
    fn new(world: World, file: &MissionFile, args: &FlyArgs) -> Result<Self> {
        let frame = LocalFrame::new(file.home);
        let tlog = match &args.tlog {
            Some(p) => Some(TlogWriter::new(
                BufWriter::new(
                    std::fs::File::create(p)
                        .with_context(|| format!("creating --tlog {}", p.display()))?,
                ),
                1_767_225_600_000_000, // 2026-01-01T00:00:00Z: a fixed epoch keeps logs reproducible
            )),
            None => None,
        };
        Ok(Self {
            frame,
            zones: FenceZones::default(),
            world,
            encoder: Encoder::new(MavId { system_id: 1, component_id: 1 }),
            tlog,
            out: Vec::new(),
            report: Report {
                mission: args.file.display().to_string(),
                events_file: args.events.as_ref().map(|p| p.display().to_string()),
                ..Report::default()
            },
            track_ne: Vec::new(),
            waypoints_ne: Vec::new(),
            driver: None,
            fences: vec![file.fence.clone()],
        })
    }

    /// Arms, then switches to Mission (MAVSDK's order); a refusal is the error.
    fn start(&mut self) -> Result<()> {
        let nan = f32::NAN;
        for cmd in [
            command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, nan, nan, nan, nan, nan]),
            command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 4.0, 4.0, nan, nan, nan, nan]),
        ] {
            self.world.handle(LinkId(0), cmd, self.world.now(), &mut self.out);
            let refused = self.out.iter().any(|o| {
                matches!(&o.payload, Payload::Msg(MavMessage::COMMAND_ACK(a)) if a.result != MavResult::MAV_RESULT_ACCEPTED)
            });
            let texts = self.drain();
            if refused {
                bail!("mission refused: {}", texts.join("; "));
            }
        }
        // The drawn waypoints are the ends of the legs the vehicle planned (its interpreter's
        // reading of the mission), from where it stands.
        let v = self.world.vehicle();
        let start = v.pos_ned_m();
        let ends = v.planned_travels().iter().flat_map(|t| t.ends.iter());
        self.waypoints_ne = std::iter::once((start.x, start.y))
            .chain(ends.map(|e| (e.pos_ned_m.x, e.pos_ned_m.y)))
            .collect();
        Ok(())
    }

    /// Sends the scripted events due now; a refused one ends the run.
    fn poll_events(&mut self) -> Result<()> {
        let Some(d) = self.driver.as_mut() else { return Ok(()) };
        let done = d.poll(&mut self.world, &mut self.out)?;
        if done.iter().any(|l| l.contains("fence uploaded")) {
            self.fences.push(self.world.missions().fence().clone());
        }
        for line in &done {
            tracing::info!(target: "hexpilot::fly", "{line}");
        }
        self.report.scenario.extend(done);
        self.drain();
        Ok(())
    }

    /// Encodes and records what the world sent; returns its STATUSTEXTs.
    fn drain(&mut self) -> Vec<String> {
        let now = self.world.now();
        let mut texts = Vec::new();
        for o in std::mem::take(&mut self.out) {
            let frame = match &o.payload {
                Payload::Msg(m) => {
                    match m {
                        MavMessage::MISSION_ITEM_REACHED(r) => self
                            .report
                            .items
                            .push(ItemReached { seq: r.seq, t_s: now.as_secs_f64() }),
                        MavMessage::STATUSTEXT(t) => {
                            texts.push(t.text.to_str().unwrap_or("").to_string())
                        }
                        _ => {}
                    }
                    self.encoder.encode(m)
                }
                Payload::RawCommandAck { command, result, to } => {
                    self.encoder.encode_command_ack(*command, *result, *to)
                }
            };
            self.report.messages_encoded += 1;
            if let Some(t) = self.tlog.as_mut()
                && let Err(e) = t.record(now.as_micros(), &frame)
            {
                tracing::warn!("tlog write failed: {e}");
                self.tlog = None;
            }
        }
        // The world already logged each STATUSTEXT once, whole (before chunking).
        texts
    }

    #[expect(
        clippy::disallowed_methods,
        reason = "the headless runner paces and reports wall time"
    )]
    fn fly(&mut self, pace: Option<f64>, max_sim_s: f64) -> Result<Report> {
        let wall0 = Instant::now();
        let limit = SimTime::ZERO + SimDuration::from_secs_f64(max_sim_s);
        let mut last = self.world.vehicle().true_pos_ned_m();
        let mut returning = false;
        while self.world.now() < limit {
            let next = self.world.now() + CHUNK;
            self.world.advance(next, &mut self.out);
            self.drain();
            self.poll_events()?;
            let p = self.world.vehicle().true_pos_ned_m();
            self.observe(p, &mut last);
            let st = self.world.snapshot();
            let complete = st.mission_state() == MissionState::Complete;
            if complete && !st.armed() {
                self.report.completed = true;
                break;
            }
            if complete && !returning {
                // The mission ended in the air: return and land, as the MAVSDK example does.
                returning = true;
                let nan = f32::NAN;
                let rtl = command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 4.0, 5.0, nan, nan, nan, nan]);
                self.world.handle(LinkId(0), rtl, next, &mut self.out);
            }
            if let Some(x) = pace {
                let due = Duration::from_secs_f64(self.world.now().as_secs_f64() / x);
                if let Some(wait) = due.checked_sub(wall0.elapsed()) {
                    std::thread::sleep(wait);
                }
            }
        }
        let wall_s = wall0.elapsed().as_secs_f64();
        let sim_s = self.world.now().as_secs_f64();
        let incidents = self.world.vehicle().incidents().map(IncidentLine::from_incident).collect();
        Ok(Report {
            max_cross_track_m: self.world.vehicle().max_cross_track_m(),
            incidents,
            sim_s,
            wall_s,
            speedup: sim_s / wall_s.max(1e-9),
            ..std::mem::take(&mut self.report)
        })
    }

    fn observe(&mut self, p: Vector3<f64>, last: &mut Vector3<f64>) {
        self.report.distance_m += (p - *last).norm();
        *last = p;
        let zones = self.zones.get(self.world.missions(), &self.frame);
        if zone_containing_in(zones, p).is_some() {
            self.report.zone_violations += 1;
        }
        self.observe_traffic(p);
        if self.track_ne.last().is_none_or(|q| (q.0 - p.x).hypot(q.1 - p.y) > 2.0) {
            self.track_ne.push((p.x, p.y));
        }
    }

    /// Checks the true position `p` against every scripted ADS-B target's true position.
    fn observe_traffic(&mut self, p: Vector3<f64>) {
        let Some(d) = &self.driver else { return };
        let cfg = TrafficConfig::from_lookup(&|n| self.world.params().get_f64(n));
        let t_s = self.world.now().as_secs_f64();
        for a in d.tracks().iter().filter(|a| a.active(t_s)) {
            let q = a.pos_ned_m(t_s);
            if !separated(&cfg, p, q, true) {
                self.report.traffic_violations += 1;
            }
            if (p.z - q.z).abs() < cfg.ver_m {
                let h = (p.x - q.x).hypot(p.y - q.y);
                let c = self.report.traffic_closest_m.get_or_insert(h);
                *c = c.min(h);
            }
        }
    }

    /// Each scripted ADS-B target's track while it was reported, (north, east) m.
    fn traffic_tracks(&self) -> Vec<Vec<(f64, f64)>> {
        let Some(d) = &self.driver else { return Vec::new() };
        d.tracks()
            .iter()
            .map(|a| {
                [a.from_s, a.until_s.min(self.world.now().as_secs_f64())]
                    .iter()
                    .map(|&t| {
                        let q = a.pos_ned_m(t);
                        (q.x, q.y)
                    })
                    .collect()
            })
            .collect()
    }

    /// The picture: the no-flight zones of every fence the run had, the mission, the flown
    /// track, the ADS-B tracks and the incidents numbered as listed.
    fn write_svg(&self, report: &Report, p: &std::path::Path) -> Result<()> {
        let mut zones: Vec<ZoneNe> =
            self.fences.iter().flat_map(|f| ZoneNe::from_fence(f, &self.frame)).collect();
        zones.retain(|z| !z.inclusion); // the picture fills no-flight zones only
        let zones = zone_outlines(&zones);
        let marks = report.incidents.iter().map(|i| (i.north_m, i.east_m)).collect::<Vec<_>>();
        let tracks = self.traffic_tracks();
        let svg = super::svg::traj::svg_with_marks(
            &super::svg::traj::Layers {
                plan_ne: &self.waypoints_ne,
                traj_ne: &self.track_ne,
                zones: &zones,
                tracks_ne: &tracks,
                marks_ne: &marks,
            },
            "mission waypoints (blue, dashed), flown track (black), ADS-B tracks (orange), incidents (numbered)",
        );
        hexpilot::persist::atomic_write(p, svg.as_bytes())
            .with_context(|| format!("writing {}", p.display()))?;
        Ok(())
    }

    fn finish(mut self, report: Report, args: &FlyArgs) -> Result<()> {
        if let Some(t) = self.tlog.as_mut() {
            t.flush().context("flushing the tlog")?;
        }
        if let Some(p) = &args.report {
            let text = serde_json::to_string_pretty(&report).context("encoding the report")?;
            hexpilot::persist::atomic_write(p, text.as_bytes())
                .with_context(|| format!("writing {}", p.display()))?;
        }
        if let Some(p) = &args.svg {
            self.write_svg(&report, p)?;
        }
        for (n, i) in report.incidents.iter().enumerate() {
            if n == 0 {
                println!("incidents ({}):", report.incidents.len());
            }
            println!("{}", i.line(n + 1));
        }
        println!(
            "{}: {} items reached, {:.0} m flown in {:.0} s simulated ({:.2} s wall, {:.0}x), max cross-track {:.1} m, {} zone violations",
            report.mission,
            report.items.len(),
            report.distance_m,
            report.sim_s,
            report.wall_s,
            report.speedup,
            report.max_cross_track_m,
            report.zone_violations
        );
        if report.traffic_violations > 0 {
            bail!(
                "the vehicle came inside an ADS-B target's NAV_TRAFF_A_HOR/VER cylinder ({} samples)",
                report.traffic_violations
            );
        }
        if report.zone_violations > 0 {
            bail!("the vehicle entered a no-flight zone ({} samples)", report.zone_violations);
        }
        if !report.completed {
            bail!("mission did not complete within --max-sim-s {} s", args.max_sim_s);
        }
        Ok(())
    }
}
