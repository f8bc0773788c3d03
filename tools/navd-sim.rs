//! `navd-sim`: simulates an IMU and a GNSS receiver along the trajectory of a scenario file and
//! writes the truth, the sensor data and a navd-replay configuration into a directory.
//!
//! ```text
//! navd-sim --scenario config/sim/drive15.toml --out /tmp/drive15
//! ```

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Parser;
use navd::sim::{Scenario, run_to_dir};

/// Simulates IMU and GNSS data along a known trajectory.
#[derive(Debug, Parser)]
#[command(name = "navd-sim", version, about)]
struct Args {
    /// Scenario file (TOML; examples under config/sim/).
    #[arg(long, value_name = "FILE")]
    scenario: PathBuf,
    /// Output directory (created if missing; existing files are overwritten).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Switch the IMU errors off, whatever the scenario says (for consistency checks).
    #[arg(long)]
    no_imu_errors: bool,
    /// Log level on stderr (error, warn, info, debug, trace).
    #[arg(long, default_value = "info")]
    log: tracing::Level,
}

fn main() -> ExitCode {
    let args = Args::parse();
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_max_level(args.log)
        .init();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // The whole chain on one line: file, line, key and reason.
            eprintln!("navd-sim: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<()> {
    let mut scenario = Scenario::from_file(&args.scenario)?;
    if args.no_imu_errors {
        scenario.imu.errors_enabled = false;
    }
    tracing::info!(
        scenario = %scenario.name,
        duration_s = scenario.duration(),
        imu_rate_hz = scenario.imu.rate_hz,
        imu_errors = scenario.imu.errors_enabled,
        gnss = scenario.gnss.is_some(),
        "simulating"
    );
    let started = Instant::now();
    let summary = run_to_dir(&scenario, &args.out).with_context(|| {
        format!(
            "simulating {} into {}",
            args.scenario.display(),
            args.out.display()
        )
    })?;
    tracing::info!(
        epochs = summary.epochs,
        gnss_fixes = summary.fixes,
        simulated_s = summary.duration_s,
        elapsed_s = started.elapsed().as_secs_f64(),
        out = %args.out.display(),
        "done"
    );
    Ok(())
}
