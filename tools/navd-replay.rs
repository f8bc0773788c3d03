//! `navd-replay`: replays an IMU file (and GNSS files) through the navigation and writes the
//! solution at every IMU epoch: free-inertial when the configuration has no `[filter]`,
//! otherwise the aided filter (optionally smoothed).
//!
//! ```text
//! navd-replay --config FILE --imu FILE [--imu-format auto|csv|kfgins]
//!             [--gnss FILE] [--gnss-format auto|csv|kfgins|rtklib|nmea] [--lenient] [--smooth]
//!             --out FILE [--out-format csv|kfgins] [--threads 1|2|3] [-v|-q]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum OutFormatArg {
    /// Nav CSV with the truth.csv columns.
    Csv,
    /// KF-GINS nav text: week sow lat lon h vn ve vd roll pitch yaw.
    Kfgins,
    /// Aided replay only: the real-time solution of every epoch as the daemon publishes it
    /// (every NavSolution field, exact decimals; compare with `navd-echo --csv`).
    Solution,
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
    /// GNSS input file (aided replay; the configuration needs `[filter]`).
    #[arg(long)]
    gnss: Option<PathBuf>,
    /// GNSS input format: auto, csv, kfgins, rtklib or nmea.
    #[arg(long, default_value = "auto")]
    gnss_format: String,
    /// Altitude or heading measurements (CSV `t_s,h_m,sigma_m` or `t_s,yaw_deg,sigma_deg`);
    /// may be given more than once.
    #[arg(long)]
    aid: Vec<PathBuf>,
    /// Skip and count malformed input lines instead of stopping at the first.
    #[arg(long)]
    lenient: bool,
    /// Post-process with a Rauch-Tung-Striebel smoother (aided replay; keeps the run in memory).
    #[arg(long)]
    smooth: bool,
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
    let config_name = args.config.display().to_string();
    if let Some(built) = cfg.aiding(&config_name)? {
        return run_aided_replay(args, &cfg, built, started);
    }
    if args.gnss.is_some() || args.smooth {
        anyhow::bail!(
            "{config_name}: --gnss and --smooth need the aided filter: add a [filter] section"
        );
    }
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
    )?
    .with_lenient(args.lenient);
    let progress = (std::io::stderr().is_terminal() && !args.quiet && total_bytes > 0)
        .then(|| Progress::start(bytes_read, total_bytes));
    let out_format = match args.out_format {
        OutFormatArg::Csv => NavFormat::Csv,
        OutFormatArg::Kfgins => NavFormat::KfGins,
        OutFormatArg::Solution => {
            anyhow::bail!("--out-format solution needs the aided replay ([filter] and --gnss)")
        }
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

/// The aided replay: GNSS fixes read up front and handed to the filter at their arrival times,
/// the IMU streamed (on a reader thread), filtered epochs written (on a writer thread), or
/// collected, smoothed and then written with `--smooth`.
fn run_aided_replay(
    args: &Args,
    cfg: &ReplayConfig,
    built: navd::config::aiding::BuiltAiding,
    started: Instant,
) -> Result<()> {
    use navd::filter::aiding::FilteredEpoch;
    use navd::filter::navigator::AidedNavigator;
    use navd::filter::nominal::NominalConfig;
    use navd::formats::{FilteredWriter, GnssReadOptions, GnssReader};
    use navd::measurements::Aid;
    use navd::replay::Sink;
    use navd::replay::aided::{Collect, StateOnly, run_aided, run_aided_states, sort_by_arrival};

    let mut aids = Vec::new();
    if let Some(path) = &args.gnss {
        let g = cfg.gnss.unwrap_or_default();
        let defaults = GnssReadOptions::default();
        let opts = GnssReadOptions {
            format: args
                .gnss_format
                .parse()
                .map_err(|e| anyhow::anyhow!("--gnss-format: {e}"))?,
            latency_s: g.latency_s.unwrap_or(defaults.latency_s),
            time_offset_s: g.time_offset_s.unwrap_or(defaults.time_offset_s),
            leap_seconds: g.leap_seconds.unwrap_or(defaults.leap_seconds),
            lenient: args.lenient,
            ..defaults
        };
        let mut reader = GnssReader::open(path, &opts)?;
        for r in reader.by_ref() {
            aids.push(Aid::Gnss(r?.fix));
        }
        let skipped = reader.skipped().count();
        info!(gnss = %path.display(), format = ?reader.format(), fixes = aids.len(), skipped_lines = skipped, "GNSS input");
    }
    for path in &args.aid {
        let more = navd::formats::aiding::read_aids(path)?;
        info!(aid = %path.display(), measurements = more.len(), "aiding input");
        aids.extend(more);
    }
    sort_by_arrival(&mut aids);
    let choice = match args.imu_format {
        ImuFormatArg::Auto => ImuFormatChoice::Auto,
        ImuFormatArg::Csv => ImuFormatChoice::Csv,
        ImuFormatArg::Kfgins => ImuFormatChoice::KfGins,
    };
    let file = std::fs::File::open(&args.imu)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.imu.display()))?;
    let total_bytes = file.metadata().map(|m| m.len()).unwrap_or(0);
    let bytes_read = Arc::new(AtomicU64::new(0));
    let counted = Counting {
        inner: file,
        count: Arc::clone(&bytes_read),
    };
    let imu_name = args.imu.display().to_string();
    let imu = ImuReader::new(
        BufReader::with_capacity(READ_BUFFER, counted),
        imu_name.clone(),
        choice,
        NonFinitePolicy::Pass,
    )?
    .with_lenient(args.lenient);
    let progress = (std::io::stderr().is_terminal() && !args.quiet && total_bytes > 0)
        .then(|| Progress::start(bytes_read, total_bytes));
    let nominal = NominalConfig::for_filter(cfg.mechanization.frame, &built.cfg);
    let mut nav = AidedNavigator::new(built.cfg, built.states, nominal, true);
    if args.smooth {
        nav.enable_smoothing();
    }
    info!(
        imu = %args.imu.display(),
        format = ?imu.format(),
        states = built.states,
        mechanization = ?cfg.mechanization.frame,
        smooth = args.smooth,
        out = %args.out.display(),
        "aided replay"
    );
    let records: Box<dyn Iterator<Item = _>> = if args.threads >= 2 {
        Box::new(Threaded::spawn(imu)?)
    } else {
        Box::new(imu)
    };
    let open_out = |threaded: bool| -> Result<Box<dyn Sink<FilteredEpoch>>> {
        Ok(match args.out_format {
            OutFormatArg::Csv if threaded => {
                Box::new(ThreadedSink::spawn(FilteredWriter::create(&args.out)?)?)
            }
            OutFormatArg::Csv => Box::new(FilteredWriter::create(&args.out)?),
            OutFormatArg::Kfgins => {
                Box::new(StateOnly(NavWriter::create(&args.out, NavFormat::KfGins)?))
            }
            OutFormatArg::Solution => unreachable!("handled before"),
        })
    };
    let summary = if args.out_format == OutFormatArg::Solution {
        if args.smooth {
            anyhow::bail!("--smooth does not apply to the real-time solution output");
        }
        let mut out = navd::formats::solution::SolutionWriter::create(&args.out)?;
        navd::replay::aided::run_aided_solutions(
            &mut nav,
            records,
            &aids,
            built.limits,
            &imu_name,
            20,
            &mut out,
        )?
    } else if args.smooth {
        // Forward pass into memory, backward pass, then write.
        let mut collect = Collect::default();
        let summary = run_aided(
            &mut nav,
            records,
            &aids,
            built.limits,
            &imu_name,
            20,
            &mut collect,
        )?;
        let mut epochs = collect.0;
        nav.smooth(&mut epochs);
        let mut out = open_out(false)?;
        for e in &epochs {
            out.write(e)?;
        }
        out.finish()?;
        summary
    } else if args.out_format == OutFormatArg::Kfgins {
        // The states alone: no filtered epochs built.
        let writer = NavWriter::create(&args.out, NavFormat::KfGins)?;
        let mut out: Box<dyn Sink<navd::mech::NavState>> = if args.threads >= 3 {
            Box::new(ThreadedSink::spawn(writer)?)
        } else {
            Box::new(writer)
        };
        run_aided_states(
            &mut nav,
            records,
            &aids,
            built.limits,
            &imu_name,
            20,
            &mut out,
        )?
    } else {
        let mut out = open_out(args.threads >= 3)?;
        run_aided(
            &mut nav,
            records,
            &aids,
            built.limits,
            &imu_name,
            20,
            &mut out,
        )?
    };
    drop(progress);
    let wall = started.elapsed().as_secs_f64();
    let f = summary.filter;
    info!(
        epochs = summary.epochs,
        written = summary.written,
        phase = ?summary.phase,
        imu_rejected = summary.rejects.total(),
        "replay done"
    );
    info!(
        gnss_pos = format!(
            "{}/{}",
            f.gnss_pos.accepted,
            f.gnss_pos.accepted + f.gnss_pos.rejected
        ),
        gnss_pos_by_quality = f.gnss_pos_by_quality_text(),
        gnss_vel = format!(
            "{}/{}",
            f.gnss_vel.accepted,
            f.gnss_vel.accepted + f.gnss_vel.rejected
        ),
        zupt = f.zupt.accepted,
        zaru = f.zaru.accepted,
        nhc = f.nhc.accepted,
        too_old = f.too_old,
        invalid = f.invalid,
        reacquisitions = f.reacquisitions,
        resets = f.resets,
        "measurements accepted/total"
    );
    info!(
        gnss_pos_mean_nis = format!("{:.2}", f.gnss_pos.mean_nis()),
        gnss_vel_mean_nis = format!("{:.2}", f.gnss_vel.mean_nis()),
        "innovation consistency (3 expected)"
    );
    info!(
        gyro = format!("{:.2}", summary.noise.gyro),
        accel = format!("{:.2}", summary.noise.accel),
        gnss_pos = format!("{:.2}", summary.noise.gnss_pos),
        gnss_vel = format!("{:.2}", summary.noise.gnss_vel),
        "noise in use at the end / configured (sigma ratios)"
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
