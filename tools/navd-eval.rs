//! `navd-eval`: evaluates a navigation solution against the truth.
//!
//! ```text
//! navd-eval --truth FILE --nav FILE [--window T0 T1 ...] [--json FILE] [--plot FILE.png]
//!           [--skip-phase-before-running] [--time-tol S] [--max-gap S | --exact]
//! ```
//! The report (tables of RMS, maxima and NEES per window) goes to stdout; logs to stderr.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Parser;
use navd::eval::{DEFAULT_MAX_GAP_S, DEFAULT_TIME_TOLERANCE_S, EvalOptions, evaluate_files};

/// Evaluates a navigation solution (filtered CSV, nav CSV or KF-GINS nav text) against the
/// truth: errors are truth minus estimate.
#[derive(Debug, Parser)]
#[command(name = "navd-eval", version)]
struct Args {
    /// Truth: truth.csv of navd-sim (or any nav CSV / KF-GINS nav text).
    #[arg(long)]
    truth: PathBuf,
    /// Solution to evaluate: the filtered CSV of navd-replay (with covariance: NEES), a nav
    /// CSV or KF-GINS nav text (no covariance: no NEES).
    #[arg(long)]
    nav: PathBuf,
    /// A time window [T0, T1] in the files' clock (s, ends included); repeatable. Default:
    /// the whole overlap.
    #[arg(long, num_args = 2, value_names = ["T0", "T1"], allow_negative_numbers = true,
          action = clap::ArgAction::Append)]
    window: Vec<f64>,
    /// Write every number as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Draw the errors with +-3-sigma bounds into this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Leave out every epoch where the filter is not running (levelling, awaiting heading,
    /// resetting); needs a filtered nav file.
    #[arg(long)]
    skip_phase_before_running: bool,
    /// A truth sample within this of a nav time is used as it is (s).
    #[arg(long, value_name = "S", default_value_t = DEFAULT_TIME_TOLERANCE_S)]
    time_tol: f64,
    /// Longest truth gap interpolated across when the truth is at another rate (s).
    #[arg(long, value_name = "S", default_value_t = DEFAULT_MAX_GAP_S)]
    max_gap: f64,
    /// Never interpolate: every nav row inside the truth's span needs a truth sample within
    /// the tolerance.
    #[arg(long, conflicts_with = "max_gap")]
    exact: bool,
}

fn main() -> Result<()> {
    let args = Args::parse();
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_target(false)
        .init();
    let opts = EvalOptions {
        windows: args.window.chunks(2).map(|w| (w[0], w[1])).collect(),
        time_tolerance_s: args.time_tol,
        max_gap_s: (!args.exact).then_some(args.max_gap),
        skip_phase_before_running: args.skip_phase_before_running,
        keep_series: args.plot.is_some(),
    };
    let ev = evaluate_files(&args.truth, &args.nav, &opts)?;
    print!("{}", ev.report.to_text());
    if let Some(path) = &args.json {
        ev.report.write_json(path)?;
        tracing::info!(json = %path.display(), "report written");
    }
    if let (Some(path), Some(series)) = (&args.plot, &ev.series) {
        let bounds = if ev.report.windows.iter().any(|w| w.nees.is_some()) {
            ", +-3 sigma"
        } else {
            ""
        };
        let title = format!(
            "{} vs {}: truth - estimate{bounds}",
            args.nav.display(),
            args.truth.display()
        );
        series
            .plot(path, &title)
            .with_context(|| format!("plotting {}", path.display()))?;
        tracing::info!(png = %path.display(), "plot written");
    }
    Ok(())
}
