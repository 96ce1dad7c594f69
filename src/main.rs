//! The `hexpilot` command line: `run` starts a vehicle on UDP; `plan`, `smooth` and `fly` work
//! on mission files without a client.

mod cli;

use clap::{Parser, Subcommand};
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
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    cli::init_tracing();
    let result = match cli.cmd {
        Command::Run(args) => cli::run::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("hexpilot: {e:#}");
            ExitCode::FAILURE
        }
    }
}
