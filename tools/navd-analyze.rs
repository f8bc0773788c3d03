//! `navd-analyze`: offline analyses of the error model.
//!
//! `navd-analyze covariance --config FILE [--out FILE.csv] [--plot FILE.png]` propagates the
//! error covariance without measurements and writes the one-sigma error of every state over time.
//! `navd-analyze observability --run FILE [--threshold X] [--plot FILE.png]` summarises the
//! degrees of observability an aided `navd-replay` run wrote (its filtered CSV).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use navd::analysis::covariance::CovarianceConfig;

#[derive(Parser)]
#[command(version, about = "Offline analyses of the navd error model")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Unaided covariance analysis (linear error model, no measurements).
    Covariance {
        /// Analysis configuration (TOML; see config/analysis/).
        #[arg(long)]
        config: PathBuf,
        /// Output CSV of one-sigma errors (default: next to the config, `<name>.csv`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Output PNG plot (default: the CSV path with `.png`).
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Which error states were observable, over a run of the aided filter.
    Observability {
        /// Filtered CSV written by the aided `navd-replay`.
        #[arg(long)]
        run: PathBuf,
        /// A state counts as observable over a window when its degree is at least this.
        #[arg(long, default_value_t = 0.1)]
        threshold: f64,
        /// Optional PNG of the degrees over time.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
}

fn main() -> Result<()> {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_target(false)
        .init();
    match Cli::parse().cmd {
        Cmd::Observability {
            run,
            threshold,
            plot,
        } => {
            let o = navd::analysis::observability::ObservabilityRun::from_file(&run)?;
            // The report is the tool's output (stdout); logs go to stderr.
            print!("{}", o.report(threshold));
            if let Some(p) = plot {
                o.plot(&p, &format!("Degree of observability: {}", run.display()))?;
                tracing::info!(png = %p.display(), "plot written");
            }
        }
        Cmd::Covariance { config, out, plot } => {
            let cfg = CovarianceConfig::from_file(&config)?;
            let series = cfg.run()?;
            let out = out.unwrap_or_else(|| config.with_extension("csv"));
            let plot = plot.unwrap_or_else(|| out.with_extension("png"));
            series.write_csv(&out)?;
            let title = format!(
                "Unaided {}-state covariance: {}",
                series.states,
                config
                    .file_name()
                    .map(|s| s.to_string_lossy())
                    .unwrap_or_default()
            );
            series
                .plot(&plot, &title)
                .with_context(|| format!("plotting {}", plot.display()))?;
            let last = series.sigma.last().context("empty analysis")?;
            tracing::info!(
                csv = %out.display(),
                png = %plot.display(),
                "after {:.0} s: horizontal position sigma {:.2} m, height sigma {:.2} m, yaw sigma {:.4} deg",
                series.t.last().copied().unwrap_or(0.0),
                last[0].hypot(last[1]),
                last[2],
                last[8].to_degrees()
            );
        }
    }
    Ok(())
}
