//! `navd-bridge`: navd's solution and status for other computers, over Zenoh.
//!
//! ```text
//! navd-bridge [--config FILE]        run (default config/navd-bridge.toml)
//! navd-bridge --check-config FILE    validate a configuration and exit (0 valid, 1 not)
//! ```
//!
//! See `navd::bridge` and the README ("Consumers on other computers"). Logs go to stderr
//! through `tracing`; the level is `[bridge] log`, overridden by `RUST_LOG`. SIGINT/SIGTERM
//! stop it. Exit status: 0 after a signal, 1 on a configuration or start-up error (an endpoint
//! that cannot be opened, say) or a failure while running.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result};
use clap::Parser;
use navd::bridge::BridgeConfig;
use tracing_subscriber::EnvFilter;
use tracing_subscriber::prelude::*;

#[derive(Parser)]
#[command(version, about = "navd's solution and status over Zenoh")]
struct Args {
    /// Configuration file.
    #[arg(long, default_value = "config/navd-bridge.toml")]
    config: PathBuf,
    /// Validate this configuration file (and that the files it names exist), then exit.
    #[arg(long, value_name = "FILE", conflicts_with = "config")]
    check_config: Option<PathBuf>,
}

fn init_logging(configured: &str) -> Result<()> {
    let filter = match std::env::var("RUST_LOG") {
        Ok(v) if !v.is_empty() => {
            EnvFilter::try_new(&v).with_context(|| format!("RUST_LOG = {v:?}"))?
        }
        _ => EnvFilter::try_new(configured)
            .with_context(|| format!("bridge.log = {configured:?} is not a log filter"))?,
    };
    tracing_subscriber::registry()
        .with(filter)
        .with(
            tracing_subscriber::fmt::layer()
                .with_writer(std::io::stderr)
                .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr())),
        )
        .init();
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Warn);
    Ok(())
}

fn check_config(path: &PathBuf) -> Result<()> {
    let cfg = BridgeConfig::load(path)?;
    for (key, p) in cfg.paths() {
        anyhow::ensure!(
            p.exists(),
            "{}: {key}: {} does not exist",
            path.display(),
            p.display()
        );
    }
    cfg.ipc
        .iceoryx2_config()
        .with_context(|| format!("{}: ipc.iceoryx2_config", path.display()))?;
    EnvFilter::try_new(&cfg.bridge.log)
        .with_context(|| format!("{}: bridge.log is not a log filter", path.display()))?;
    if cfg.ros2.enabled && cfg.ros2.odom.enabled {
        // An anchor file of an earlier run must be readable (the bridge would not start).
        navd::bridge::ros2_out::OdomAnchor::load(&cfg.ros2)
            .with_context(|| format!("{}: ros2.anchor_file", path.display()))?;
    }
    println!("{}: valid\n{}", path.display(), cfg.summary());
    Ok(())
}

fn bridge(args: &Args) -> Result<()> {
    // Logging is not set up yet: configuration errors go to stderr through anyhow.
    let cfg = BridgeConfig::load(&args.config)?;
    init_logging(&cfg.bridge.log)?;
    tracing::info!(
        config = %args.config.display(),
        version = env!("CARGO_PKG_VERSION"),
        "navd-bridge starting"
    );
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop)).context("signal handler")?;
    }
    navd::bridge::run::run(&cfg, &stop)?;
    Ok(())
}

fn main() -> ExitCode {
    let args = Args::parse();
    if let Some(path) = &args.check_config {
        return match check_config(path) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("navd-bridge: {e:#}");
                ExitCode::FAILURE
            }
        };
    }
    match bridge(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if tracing::dispatcher::has_been_set() {
                tracing::error!("{e:#}");
            } else {
                eprintln!("navd-bridge: {e:#}");
            }
            ExitCode::FAILURE
        }
    }
}
