//! `navd`: the real-time aided inertial navigation daemon.
//!
//! ```text
//! navd [--config FILE] [--prefix NAME]      run (default config/navd.toml: the simulator)
//! navd [--prefix NAME] --check-config FILE  validate a configuration, exit (0 valid, 1 not)
//! ```
//!
//! `--prefix NAME` overrides the configuration's `[ipc] prefix` (the services become
//! `NAME/imu`, `NAME/gnss`, `NAME/solution`, `NAME/status`), as `--prefix` does for the other
//! navd programs (`navd-echo`, `navd-imu-publish`, the `navd-latency` helpers); it holds
//! across SIGHUP reloads.
//!
//! Logs go to stderr through `tracing` (journald picks them up under systemd); the level is
//! `[daemon] log`, overridden by `RUST_LOG`. SIGINT/SIGTERM stop it, SIGHUP re-reads the
//! configuration (see `navd::daemon::supervisor`). Exit status: 0 after a signal or the end of
//! a replayed input, 1 on a configuration or start-up error or a failed thread.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;
use navd::daemon::config::{DEFAULT_CONFIG, DaemonConfig};
use navd::daemon::launch::{apply_reload, run};
use navd::daemon::supervisor::Exit;
use tracing_subscriber::EnvFilter;
use tracing_subscriber::prelude::*;
use tracing_subscriber::reload;

#[derive(Parser)]
#[command(version, about = "Real-time aided inertial navigation daemon")]
struct Args {
    /// Configuration file.
    #[arg(long, default_value = DEFAULT_CONFIG)]
    config: PathBuf,
    /// Validate this configuration file (and that the files it names exist), then exit.
    #[arg(long, value_name = "FILE", conflicts_with = "config")]
    check_config: Option<PathBuf>,
    /// Service-name prefix: overrides `[ipc] prefix` of the configuration (services
    /// NAME/imu, NAME/gnss, NAME/solution, NAME/status), also after a SIGHUP reload.
    #[arg(long, value_name = "NAME")]
    prefix: Option<String>,
}

/// Reads the configuration at `path`, with `prefix` (from `--prefix`) in place of its
/// `[ipc] prefix`.
fn load(path: &PathBuf, prefix: Option<&str>) -> Result<DaemonConfig> {
    let mut cfg = DaemonConfig::load(path)?;
    if let Some(p) = prefix {
        cfg.override_prefix(p)
            .map_err(|e| anyhow::anyhow!("--prefix {p:?}: {e}"))?;
    }
    Ok(cfg)
}

type FilterHandle = reload::Handle<EnvFilter, tracing_subscriber::Registry>;

/// The log filter: `RUST_LOG` when set, else the configuration's.
fn env_filter(configured: &str) -> Result<EnvFilter> {
    match std::env::var("RUST_LOG") {
        Ok(v) if !v.is_empty() => {
            EnvFilter::try_new(&v).with_context(|| format!("RUST_LOG = {v:?}"))
        }
        _ => EnvFilter::try_new(configured)
            .with_context(|| format!("daemon.log = {configured:?} is not a log filter")),
    }
}

fn init_logging(level: &str) -> Result<FilterHandle> {
    let (filter, handle) = reload::Layer::new(env_filter(level)?);
    tracing_subscriber::registry()
        .with(filter)
        .with(
            tracing_subscriber::fmt::layer()
                .with_writer(std::io::stderr)
                .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr())),
        )
        .init();
    Ok(handle)
}

fn check_config(path: &PathBuf, prefix: Option<&str>) -> Result<()> {
    let cfg = load(path, prefix)?;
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
    println!("{}: valid\n{}", path.display(), cfg.summary());
    for w in cfg.timing_warnings() {
        println!("warning: {}: {w}", path.display());
    }
    Ok(())
}

fn daemon(args: &Args) -> Result<Exit> {
    let path = &args.config;
    let prefix = args.prefix.as_deref();
    // Logging is not set up yet: configuration errors go to stderr through anyhow.
    let cfg = load(path, prefix)?;
    let handle = init_logging(&cfg.daemon.log)?;
    tracing::info!(config = %path.display(), version = env!("CARGO_PKG_VERSION"), "navd starting");
    for w in cfg.timing_warnings() {
        tracing::warn!(config = %path.display(), "{w}");
    }
    let mut current = cfg.clone();
    let reload = |pipeline: &navd::daemon::pipeline::Pipeline| {
        let new = match load(path, prefix) {
            Ok(c) => c,
            Err(e) => {
                tracing::error!("reload: {e:#}; keeping the running configuration");
                return;
            }
        };
        match env_filter(&new.daemon.log) {
            Ok(f) => {
                if let Err(e) = handle.reload(f) {
                    tracing::error!("reload: log filter: {e}");
                }
            }
            Err(e) => tracing::error!("reload: {e:#}"),
        }
        let restart = apply_reload(pipeline, &current, &new);
        tracing::info!(
            solution_every = new.daemon.solution_every,
            log = %new.daemon.log,
            "configuration reloaded"
        );
        if !restart.is_empty() {
            tracing::warn!(
                "reload: changes to {} take effect after a restart",
                restart.join(", ")
            );
        }
        current.daemon.solution_every = new.daemon.solution_every;
        current.daemon.log = new.daemon.log;
    };
    Ok(run(&cfg, reload)?)
}

fn main() -> ExitCode {
    let args = Args::parse();
    if let Some(path) = &args.check_config {
        return match check_config(path, args.prefix.as_deref()) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("navd: {e:#}");
                ExitCode::FAILURE
            }
        };
    }
    match daemon(&args) {
        Ok(Exit::Signal | Exit::InputEnded) => ExitCode::SUCCESS,
        Ok(Exit::Failed(why)) => {
            tracing::error!("navd failed: {why}");
            ExitCode::FAILURE
        }
        Err(e) => {
            if tracing::dispatcher::has_been_set() {
                tracing::error!("{e:#}");
            } else {
                eprintln!("navd: {e:#}");
            }
            ExitCode::FAILURE
        }
    }
}
