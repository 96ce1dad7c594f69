//! The `hexpilot` command line: `run` starts a vehicle on UDP; `plan`, `smooth` and `fly` work
//! on mission files without a client.

mod cli;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::process::ExitCode;

/// A simulated PX4-flavoured helicopter autopilot speaking MAVLink over UDP.
#[derive(Debug, Parser)]
#[command(name = "hexpilot", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    cmd: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Start a vehicle: MAVLink on UDP like PX4 SITL (GCS link 18570+N → 14550, API link
    /// 14580+N → 14540+N).
    Run(cli::run::RunArgs),
    /// Plan a `.plan` / `.waypoints` mission on the honeycomb (JSON and SVG out).
    Plan(cli::files::FileJobArgs),
    /// Plan and smooth a mission through the helicopter model (trajectory JSON and SVG out).
    Smooth(cli::files::FileJobArgs),
    /// Fly a whole mission headless, takeoff to landing; exit 0 only if it completed outside
    /// every no-flight zone.
    Fly(cli::fly::FlyArgs),
}

/// Parses the command line; `hexpilot --help` also shows every `run` option (the command users
/// start with), rendered from the same definitions as `hexpilot run --help`.
fn parse_cli() -> Cli {
    let mut cmd = Cli::command();
    let run_help =
        cmd.find_subcommand_mut("run").map(|c| c.render_help().to_string()).unwrap_or_default();
    let cmd = cmd.after_help(format!("`hexpilot run` (start a vehicle):\n{run_help}"));
    let matches = cmd.get_matches();
    Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit())
}

fn main() -> ExitCode {
    let cli = parse_cli();
    cli::init_tracing();
    let result = match cli.cmd {
        Command::Run(args) => cli::run::run(args),
        Command::Plan(args) => cli::plan::plan(args),
        Command::Smooth(args) => cli::smooth::smooth(args),
        Command::Fly(args) => cli::fly::fly(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("hexpilot: {e:#}");
            ExitCode::FAILURE
        }
    }
}
