//! `navd-replay`: replays an IMU file through the navigation (free-inertial for now) and writes
//! the navigation solution at every IMU epoch.
//!
//! ```text
//! navd-replay --config FILE --imu FILE [--imu-format auto|csv|kfgins] --out FILE
//!             [--out-format csv|kfgins] [--threads 1|2|3] [-v|-q]
//! ```
//! Logs and the final summary go to stderr.

use std::io::{BufReader, IsTerminal, Read, Write};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use anyhow::Result;
use clap::{Parser, ValueEnum};
use navd::config::ReplayConfig;
use navd::formats::imu::READ_BUFFER;
use navd::formats::{ImuFormatChoice, ImuReader, NavFormat, NavWriter, NonFinitePolicy};
use navd::replay::{FreeInertial, InputEvent, Replay, ReplayOptions, Threaded, ThreadedSink};
use tracing::info;

/// IMU input format.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum ImuFormatArg {
    /// Detect from the first line.
    Auto,
    /// navd CSV (imu.csv rates or imu_increments.csv, told apart by the header).
    Csv,
    /// KF-GINS IMU text (t dtheta_xyz dv_xyz, whitespace separated).
    Kfgins,
}

/// Output format.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum OutFormatArg {
    /// Nav CSV with the truth.csv columns.
    Csv,
    /// KF-GINS nav text: week sow lat lon h vn ve vd roll pitch yaw.
    Kfgins,
}

/// Replays an IMU file through the strapdown navigation and writes the solution at every epoch.
#[derive(Debug, Parser)]
#[command(name = "navd-replay", version)]
struct Args {
    /// Replay configuration (TOML with `[init]` and `[mechanization]` sections).
    #[arg(long)]
    config: PathBuf,
    /// IMU input file.
    #[arg(long)]
    imu: PathBuf,
    /// IMU input format.
    #[arg(long, value_enum, default_value_t = ImuFormatArg::Auto)]
    imu_format: ImuFormatArg,
    /// Navigation output file.
    #[arg(long)]
    out: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = OutFormatArg::Csv)]
    out_format: OutFormatArg,
    /// Threads: 1 does everything on one thread; 2 adds a reader thread (reading and
    /// parsing); 3 also moves formatting and writing to a writer thread.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(1..=3))]
    threads: u8,
    /// More log output (debug level; every rejected sample).
    #[arg(short, long)]
    verbose: bool,
    /// Less log output (warnings and errors only).
    #[arg(short, long, conflicts_with = "verbose")]
    quiet: bool,
}

fn main() -> Result<()> {
    let args = Args::parse();
    let level = if args.verbose {
        tracing::Level::DEBUG
    } else if args.quiet {
        tracing::Level::WARN
    } else {
        tracing::Level::INFO
    };
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_max_level(level)
        .with_target(false)
        .init();
    if let Err(e) = run(&args) {
        tracing::error!("{e:#}");
        std::process::exit(1);
    }
    Ok(())
}

fn run(args: &Args) -> Result<()> {
    let started = Instant::now();
    let cfg = ReplayConfig::load(&args.config)?;
    let Some(init) = cfg.init.map(|i| i.nav_state()) else {
        anyhow::bail!(
            "{}: [init] is required for free-inertial replay",
            args.config.display()
        );
    };
    let choice = match args.imu_format {
        ImuFormatArg::Auto => ImuFormatChoice::Auto,
        ImuFormatArg::Csv => ImuFormatChoice::Csv,
        ImuFormatArg::Kfgins => ImuFormatChoice::KfGins,
    };
    // Non-finite values pass to the sample validation, which rejects and counts them.
    let file = std::fs::File::open(&args.imu)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.imu.display()))?;
    let total_bytes = file.metadata().map(|m| m.len()).unwrap_or(0);
    let bytes_read = Arc::new(AtomicU64::new(0));
    let counted = Counting {
        inner: file,
        count: Arc::clone(&bytes_read),
    };
    let reader = ImuReader::new(
        BufReader::with_capacity(READ_BUFFER, counted),
        args.imu.display().to_string(),
        choice,
        NonFinitePolicy::Pass,
    )?;
    let progress = (std::io::stderr().is_terminal() && !args.quiet && total_bytes > 0)
        .then(|| Progress::start(bytes_read, total_bytes));
    let out_format = match args.out_format {
        OutFormatArg::Csv => NavFormat::Csv,
        OutFormatArg::Kfgins => NavFormat::KfGins,
    };
    let writer = NavWriter::create(&args.out, out_format)?;
    info!(
        imu = %args.imu.display(),
        format = ?reader.format(),
        mechanization = ?cfg.mechanization.frame,
        t_s = init.t,
        out = %args.out.display(),
        "free-inertial replay"
    );
    let opts = ReplayOptions {
        source_name: args.imu.display().to_string(),
        ..ReplayOptions::default()
    };
    let nav = FreeInertial::new(cfg.mechanization.frame, &init);
    let events = reader.map(|r| r.map(InputEvent::from));
    let summary = match args.threads {
        1 => Replay::new(nav, writer, opts).run(events)?,
        2 => Replay::new(nav, writer, opts).run(Threaded::spawn(events)?)?,
        _ => Replay::new(nav, ThreadedSink::spawn(writer)?, opts).run(Threaded::spawn(events)?)?,
    };
    drop(progress);
    let wall = started.elapsed().as_secs_f64();
    let r = summary.rejects;
    info!(
        epochs = summary.epochs,
        skipped_before_start = summary.skipped_before_start,
        last_t_s = summary.last_t,
        "replay done"
    );
    info!(
        total = r.total(),
        non_finite = r.non_finite,
        time_not_increasing = r.time_not_increasing,
        gap_too_long = r.gap_too_long,
        out_of_range = r.out_of_range,
        "rejected IMU samples"
    );
    info!(
        wall_s = format!("{wall:.3}"),
        epochs_per_s = format!("{:.0}", summary.epochs as f64 / wall),
        "throughput"
    );
    Ok(())
}

/// A reader that counts the bytes it delivers (one atomic add per buffer refill).
struct Counting<R> {
    inner: R,
    count: Arc<AtomicU64>,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.count.fetch_add(n as u64, Ordering::Relaxed);
        Ok(n)
    }
}

/// A progress line on stderr (only started when stderr is a terminal), cleared on drop.
struct Progress {
    stop: Arc<AtomicBool>,
    handle: Option<std::thread::JoinHandle<()>>,
}

impl Progress {
    fn start(read: Arc<AtomicU64>, total: u64) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let handle = std::thread::spawn(move || {
            let mut err = std::io::stderr();
            while !flag.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(200));
                let pct = 100.0 * read.load(Ordering::Relaxed) as f64 / total as f64;
                let width = 40;
                let filled = ((pct / 100.0) * width as f64) as usize;
                let _ = write!(
                    err,
                    "\r[{}{}] {pct:5.1}%",
                    "#".repeat(filled.min(width)),
                    " ".repeat(width - filled.min(width))
                );
                let _ = err.flush();
            }
            let _ = write!(err, "\r\x1b[K");
        });
        Self {
            stop,
            handle: Some(handle),
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}
