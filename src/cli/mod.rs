//! Subcommand implementations (the binary's thin shell over the library): the command line,
//! the wall clock and every file output. The library's core stays pure.
pub mod files;
pub mod fly;
pub mod fly_report;
pub mod json;
pub mod plan;
pub mod run;
pub mod scenario;
pub mod signing;
pub mod smooth;
pub mod svg;
#[cfg(test)]
mod test_paths;

/// Logs to stderr; `RUST_LOG` overrides the default `info` level.
pub fn init_tracing() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(ansi)
        .with_writer(std::io::stderr)
        .init();
}
