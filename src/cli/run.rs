//! `hexpilot run`: one vehicle on two UDP links, paced by `--speedup`.

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use hexpilot::geo::GeoPoint;
use hexpilot::mission::persist;
use hexpilot::mission::store::MissionStore;
use hexpilot::params::ParamStore;
use hexpilot::protocol::MavId;
use hexpilot::runtime::clock::Pacing;
use hexpilot::runtime::runner::Runner;
use hexpilot::runtime::tlog::TlogWriter;
use hexpilot::runtime::udp::UdpLink;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::world::sink::DirSink;
use hexpilot::world::{World, WorldConfig};
use std::io::BufWriter;
use std::net::{IpAddr, SocketAddr};
use std::path::{Path, PathBuf};

/// Default home: Linköping, Sweden (58.3925° N, 15.5708° E, 90 m AMSL).
pub const DEFAULT_HOME: &str = "58.3925,15.5708,90";

/// Default `--params` file.
pub const DEFAULT_PARAMS: &str = "params/default.params";

/// Options of `hexpilot run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Vehicle instance N: system id 1+N; GCS link binds 18570+N, API link binds 14580+N and
    /// sends to 14540+N.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..254))]
    pub instance: u16,
    /// Address both links bind to.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// Where the GCS link sends before anyone speaks (QGroundControl listens on 14550).
    #[arg(long, value_name = "HOST:PORT", default_value = "127.0.0.1:14550")]
    pub gcs_remote: SocketAddr,
    /// Where the API link sends before anyone speaks [default: 127.0.0.1:14540+N].
    #[arg(long, value_name = "HOST:PORT")]
    pub api_remote: Option<SocketAddr>,
    /// Home position as LAT,LON,ALT_AMSL (degrees, degrees, metres).
    #[arg(long, value_name = "LAT,LON,ALT", default_value = DEFAULT_HOME, allow_hyphen_values = true)]
    pub home: String,
    /// Parameter file (QGroundControl .params format) with values over the built-in defaults.
    #[arg(long, value_name = "FILE", default_value = DEFAULT_PARAMS)]
    pub params: PathBuf,
    /// Where changed parameters and stored missions persist [default: state/N].
    #[arg(long, value_name = "DIR")]
    pub state_dir: Option<PathBuf>,
    /// Simulated time runs this many times faster than wall time.
    #[arg(long, default_value_t = 1.0)]
    pub speedup: f64,
    /// Record every MAVLink packet in and out to this .tlog file.
    #[arg(long, value_name = "FILE")]
    pub tlog: Option<PathBuf>,
    /// MAVLink 2 signing key file (mode 0600): one line, 64 hex characters or a passphrase
    /// (hashed with SHA-256, as MAVProxy and QGroundControl do). Stored in the state dir;
    /// replaces a stored key. Without it the stored key (if any) is used.
    #[arg(long, value_name = "FILE")]
    pub signing_key: Option<PathBuf>,
    /// A link that accepts unsigned frames while MAV_SIGN_CFG is 1 (repeatable), e.g.
    /// `--unsigned-link api` for MAVSDK, which cannot sign.
    #[arg(long, value_name = "LINK")]
    pub unsigned_link: Vec<super::signing::LinkName>,
}

/// Parses `LAT,LON,ALT_AMSL`.
pub fn parse_home(s: &str) -> Result<GeoPoint> {
    let parts: Vec<f64> =
        s.split(',').map(|p| p.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|_| {
            anyhow!("--home {s:?} is not LAT,LON,ALT_AMSL in numbers, e.g. --home {DEFAULT_HOME}")
        })?;
    let [lat_deg, lon_deg, alt_amsl_m] = parts[..] else {
        bail!("--home {s:?} needs three numbers LAT,LON,ALT_AMSL, e.g. --home {DEFAULT_HOME}");
    };
    let home = GeoPoint { lat_deg, lon_deg, alt_amsl_m };
    if !home.is_valid() {
        bail!("--home {s:?} is out of range (latitude ±90, longitude ±180)");
    }
    Ok(home)
}

async fn bind_link(
    name: &'static str,
    bind: SocketAddr,
    remote: SocketAddr,
    flag: &str,
) -> Result<UdpLink> {
    UdpLink::bind(name, bind, remote).await.map_err(|e| {
        if e.kind() == std::io::ErrorKind::AddrInUse {
            anyhow!("UDP port {} ({name} link) is already in use (another vehicle?); pick another {flag}", bind.port())
        } else {
            anyhow!("cannot bind UDP {bind} ({name} link): {e}; check {flag} and --bind")
        }
    })
}

/// Defaults, then the `--params` file (strict; the default path may be absent when run from
/// elsewhere: the defaults are built in), then the persisted overrides of the state dir.
pub fn load_params(file: &Path, state_dir: &Path) -> Result<ParamStore> {
    let mut params = ParamStore::from_embedded().context("built-in parameter metadata")?;
    let is_default = file == Path::new(DEFAULT_PARAMS);
    if file.exists() || !is_default {
        params.load_params_file(file).map_err(|e| anyhow!("{e}"))?;
    }
    params.commit_baseline();
    for warning in params.load_overrides(state_dir) {
        tracing::warn!("{warning}");
    }
    Ok(params)
}

/// The stored mission and fence; a corrupt or invalid file is set aside and the vehicle starts
/// with none (logged as an error), so a bad file never stops the vehicle.
pub fn load_missions(state_dir: &Path) -> MissionStore {
    match persist::load(state_dir) {
        Ok(store) => store,
        Err(e) => {
            let aside = persist::set_aside(state_dir).map(|p| p.display().to_string());
            tracing::error!("{e}; starting with no mission (bad file moved to {aside:?})");
            MissionStore::new()
        }
    }
}

/// Runs the vehicle until SIGINT or SIGTERM.
pub fn run(args: RunArgs) -> Result<()> {
    if !(args.speedup.is_finite() && args.speedup > 0.0) {
        bail!("--speedup {} must be a positive number", args.speedup);
    }
    let home = parse_home(&args.home)?;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("starting the runtime")?;
    rt.block_on(run_async(args, home))
}

async fn run_async(args: RunArgs, home: GeoPoint) -> Result<()> {
    let shutdown = shutdown_signal()?;
    let n = args.instance;
    let gcs_bind = SocketAddr::new(args.bind, 18570 + n);
    let api_bind = SocketAddr::new(args.bind, 14580 + n);
    let api_remote =
        args.api_remote.unwrap_or_else(|| SocketAddr::from(([127, 0, 0, 1], 14540 + n)));
    let gcs = bind_link("GCS", gcs_bind, args.gcs_remote, "--instance (or --bind)").await?;
    let api = bind_link("API", api_bind, api_remote, "--instance (or --bind)").await?;
    let own = MavId { system_id: (1 + n) as u8, component_id: 1 };
    let state_dir = args.state_dir.clone().unwrap_or_else(|| PathBuf::from(format!("state/{n}")));
    match hexpilot::persist::clean_stale_temp_files(&state_dir) {
        Ok(removed) => removed.iter().for_each(|p| tracing::info!("removed stale {}", p.display())),
        Err(e) => tracing::warn!("cleaning {} failed: {e}", state_dir.display()),
    }
    let params = load_params(&args.params, &state_dir)?;
    let signing =
        super::signing::setup(args.signing_key.as_deref(), &args.unsigned_link, &state_dir)?;
    let signing_on = signing.key.is_some();
    let world = World::new(WorldConfig {
        own,
        home,
        links: vec![LinkProfile::Normal, LinkProfile::Onboard],
        params,
        missions: load_missions(&state_dir),
    })
    .with_signing(signing)
    .with_sink(Box::new(DirSink::new(state_dir.clone())));
    let tlog = match &args.tlog {
        Some(p) => {
            let f = std::fs::File::create(p)
                .with_context(|| format!("creating --tlog {}", p.display()))?;
            Some(TlogWriter::new(BufWriter::new(f), unix_now_us()))
        }
        None => None,
    };
    tracing::info!(
        "hexpilot vehicle {} up: GCS {gcs_bind} -> {}, API {api_bind} -> {api_remote}, speedup {}",
        own.system_id,
        args.gcs_remote,
        args.speedup
    );
    if signing_on {
        let cfg = world.params().get_i32("MAV_SIGN_CFG").unwrap_or(1);
        tracing::info!(
            "MAVLink 2 signing on: MAV_SIGN_CFG {cfg}, unsigned links {:?}",
            args.unsigned_link
        );
    }
    let runner =
        Runner::new(world, vec![gcs, api], Pacing::RealTime { speedup: args.speedup }, tlog)
            .with_state_dir(state_dir);
    let stats = runner.run(shutdown).await;
    tracing::info!(?stats, "hexpilot stopped");
    Ok(())
}

#[expect(
    clippy::disallowed_methods,
    reason = "the tlog epoch is the one wall-clock date we record"
)]
fn unix_now_us() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_micros() as u64)
        .unwrap_or(0)
}

/// Installs SIGINT/SIGTERM handlers (before any socket is bound, so an early signal still
/// exits cleanly) and returns a future that resolves on either.
fn shutdown_signal() -> Result<impl std::future::Future<Output = ()>> {
    use tokio::signal::unix::{SignalKind, signal};
    let mut term = signal(SignalKind::terminate()).context("installing the SIGTERM handler")?;
    let mut int = signal(SignalKind::interrupt()).context("installing the SIGINT handler")?;
    Ok(async move {
        tokio::select! {
            _ = term.recv() => {}
            _ = int.recv() => {}
        }
    })
}
