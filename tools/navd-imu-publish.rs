//! `navd-imu-publish`: an IMU (and GNSS) driver for tests and latency measurements. It
//! publishes an IMU file, or a synthetic IMU at rest, as `ImuSampleMsg` on `<prefix>/imu`, and
//! optionally a GNSS file as `GnssFixMsg` on `<prefix>/gnss`, paced at real time times
//! `--speed`.
//!
//! ```text
//! navd-imu-publish --imu imu_increments.txt [--gnss gnss.csv] [--speed 1]
//! navd-imu-publish --rate-hz 1000 --duration 10 [--kind increments|rates] [--lat-deg 30 ...]
//! ```
//!
//! Times: at start `start = CLOCK_MONOTONIC`; a sample at file time `t` is due at
//! `start + (t - t_first) / speed` and stamped `t_meas_ns = start + (t - t_first)` (the file's
//! intervals are kept whatever the speed, so only `--speed 1` gives meaningful latencies);
//! `t_send_ns` is stamped just before the send. A GNSS fix is sent at its arrival time
//! (`t_arrival_s` of our CSV, else `t + --gnss-latency`), with `t_meas_ns` from its `t`.
//! `t_first` is the first IMU sample's time (0 for the synthetic IMU, whose samples are at
//! `k / rate`).
//!
//! Pacing (`--pacing`, [`navd::daemon::source::pace::Pacer`]): `sleep-spin` (default) sleeps
//! until `--spin-us` before the due time, then spins: sends within microseconds of the due
//! time, at the cost of a core for the spin; `sleep` is late by the timer slack and the
//! wake-up (tens of microseconds); `spin` keeps a core busy.
//!
//! SIGINT and SIGTERM stop it between two samples (a wait is cut into slices of at most
//! 100 ms so that a signal is seen promptly); it then prints its one-line summary to stderr
//! and exits with status 0.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::{Parser, ValueEnum};
use navd::attitude::Euler;
use navd::daemon::clock::{monotonic_ns, s_to_ns};
use navd::daemon::source::GpsTime;
use navd::daemon::source::pace::{DEFAULT_SPIN_WINDOW_US, Pacer};
use navd::earth::Geodetic;
use navd::formats::{
    GnssFormatChoice, GnssReadOptions, GnssReader, ImuFormatChoice, ImuReader, NonFinitePolicy,
};
use navd::gnss::GnssFix;
use navd::imu::stationary::stationary_rates;
use navd::imu::{ImuSample, SampleKind};
use navd::ipc::abi::{GnssFixMsg, ImuSampleMsg};
use navd::ipc::{GnssPublisher, ImuPublisher, IpcSettings, NavdNode};

#[derive(Clone, Copy, ValueEnum)]
enum Pacing {
    /// Sleep until --spin-us before the due time, then spin.
    SleepSpin,
    /// Sleep until the due time.
    Sleep,
    /// Spin until the due time.
    Spin,
}

#[derive(Clone, Copy, ValueEnum)]
enum Kind {
    /// Angle and velocity increments over (t_prev, t].
    Increments,
    /// Angular rate and specific force at t.
    Rates,
}

#[derive(Clone, Copy, ValueEnum)]
enum ImuFormatArg {
    Auto,
    Csv,
    Kfgins,
}

#[derive(Parser)]
#[command(
    version,
    about = "Publish an IMU (and GNSS) file or a synthetic IMU at rest over iceoryx2"
)]
struct Cli {
    /// IMU file: our CSV (rates or increments) or KF-GINS text.
    #[arg(long, required_unless_present = "rate_hz", conflicts_with = "rate_hz")]
    imu: Option<PathBuf>,
    /// Format of --imu.
    #[arg(long, value_enum, default_value = "auto")]
    imu_format: ImuFormatArg,
    /// GNSS file (gnss.csv, KF-GINS, RTKLIB .pos, NMEA), published on <prefix>/gnss.
    #[arg(long)]
    gnss: Option<PathBuf>,
    /// Format of --gnss: auto, csv, kfgins, rtklib, nmea.
    #[arg(long, default_value = "auto")]
    gnss_format: GnssFormatChoice,
    /// Receiver latency (s) for GNSS formats without an arrival time.
    #[arg(long, default_value_t = 0.0)]
    gnss_latency: f64,
    /// Synthetic IMU at rest at this rate (Hz) instead of a file.
    #[arg(long)]
    rate_hz: Option<f64>,
    /// Length of the synthetic run (s).
    #[arg(long, default_value_t = 10.0)]
    duration: f64,
    /// What the synthetic IMU outputs.
    #[arg(long, value_enum, default_value = "increments")]
    kind: Kind,
    /// Synthetic IMU position: latitude (deg).
    #[arg(long, default_value_t = 30.0)]
    lat_deg: f64,
    /// Longitude (deg).
    #[arg(long, default_value_t = 114.0)]
    lon_deg: f64,
    /// Height above the ellipsoid (m).
    #[arg(long, default_value_t = 20.0)]
    h_m: f64,
    /// Synthetic IMU attitude: roll (deg).
    #[arg(long, default_value_t = 0.0)]
    roll_deg: f64,
    /// Pitch (deg).
    #[arg(long, default_value_t = 0.0)]
    pitch_deg: f64,
    /// Yaw (deg).
    #[arg(long, default_value_t = 0.0)]
    yaw_deg: f64,
    /// Real time times this factor.
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// How to wait for each due time.
    #[arg(long, value_enum, default_value = "sleep-spin")]
    pacing: Pacing,
    /// Spin before the due time with --pacing sleep-spin (us).
    #[arg(long, default_value_t = DEFAULT_SPIN_WINDOW_US)]
    spin_us: u64,
    /// Wait until this many subscribers are on <prefix>/imu before starting.
    #[arg(long, default_value_t = 0)]
    wait_subscribers: usize,
    /// Give up waiting for subscribers after this long (s).
    #[arg(long, default_value_t = 10.0)]
    wait_timeout: f64,
    /// Service-name prefix.
    #[arg(long)]
    prefix: Option<String>,
    /// TOML file whose [ipc] table holds the service settings (as given to navd).
    #[arg(long)]
    ipc_config: Option<PathBuf>,
    /// Log iceoryx2's and this tool's debug messages.
    #[arg(long, short)]
    verbose: bool,
}

/// The IMU samples in time order (file or synthetic).
type ImuStream = Box<dyn Iterator<Item = Result<ImuSample>>>;

fn imu_stream(cli: &Cli) -> Result<(ImuStream, f64, String)> {
    if let Some(rate) = cli.rate_hz {
        let valid =
            rate > 0.0 && rate.is_finite() && cli.duration.is_finite() && cli.duration >= 0.0;
        if !valid {
            bail!("--rate-hz must be positive and --duration not negative");
        }
        let pos = Geodetic::from_degrees(cli.lat_deg, cli.lon_deg, cli.h_m);
        let q = Euler::from_degrees(cli.roll_deg, cli.pitch_deg, cli.yaw_deg).to_quat();
        let (w, f) = stationary_rates(&pos, &q);
        let dt = 1.0 / rate;
        let n = (cli.duration * rate).round() as u64;
        let (first, kind) = match cli.kind {
            // Increments cover (t_{k-1}, t_k]: the first one ends at dt.
            Kind::Increments => (1, SampleKind::Increments),
            // Rates are instantaneous: the first one is at 0.
            Kind::Rates => (0, SampleKind::Rates),
        };
        let stream = (first..=n).map(move |k| {
            let (gyro, accel) = match kind {
                SampleKind::Increments => (w * dt, f * dt),
                SampleKind::Rates => (w, f),
            };
            Ok(ImuSample {
                t: k as f64 / rate,
                gyro,
                accel,
                kind,
            })
        });
        let what = format!("synthetic IMU at rest, {rate} Hz, {} s", cli.duration);
        return Ok((Box::new(stream), 0.0, what));
    }
    let path = cli
        .imu
        .as_ref()
        .expect("clap requires --imu without --rate-hz");
    let choice = match cli.imu_format {
        ImuFormatArg::Auto => ImuFormatChoice::Auto,
        ImuFormatArg::Csv => ImuFormatChoice::Csv,
        ImuFormatArg::Kfgins => ImuFormatChoice::KfGins,
    };
    // Non-finite values are passed on: navd validates and counts them.
    let reader = ImuReader::open(path, choice, NonFinitePolicy::Pass)?;
    let mut stream = reader
        .map(|r| r.map(|rec| rec.sample).map_err(anyhow::Error::from))
        .peekable();
    let t_first = match stream.peek() {
        Some(Ok(s)) => s.t,
        Some(Err(_)) => return Err(stream.next().expect("peeked").unwrap_err()),
        None => bail!("{}: no IMU samples", path.display()),
    };
    Ok((Box::new(stream), t_first, path.display().to_string()))
}

fn gnss_stream(cli: &Cli) -> Result<Option<GnssReader<std::io::BufReader<std::fs::File>>>> {
    let Some(path) = &cli.gnss else {
        return Ok(None);
    };
    let opts = GnssReadOptions {
        format: cli.gnss_format,
        latency_s: cli.gnss_latency,
        ..GnssReadOptions::default()
    };
    Ok(Some(GnssReader::open(path, &opts)?))
}

/// Longest single wait, so that a signal stops the driver promptly.
const WAIT_SLICE: Duration = Duration::from_millis(100);

#[derive(Default)]
struct Stats {
    imu: u64,
    gnss: u64,
    unheard: u64,
    late_max_ns: i64,
    gnss_late_max_ns: i64,
    late_sum_ns: i64,
}

fn run(cli: &Cli) -> Result<()> {
    if !(cli.speed > 0.0 && cli.speed.is_finite()) {
        bail!("--speed must be positive");
    }
    let mut settings = match &cli.ipc_config {
        Some(f) => IpcSettings::from_toml_file(f)?,
        None => IpcSettings::default(),
    };
    if let Some(p) = &cli.prefix {
        settings.prefix = p.clone();
    }
    let (imu, t_first, what) = imu_stream(cli)?;
    let mut gnss = gnss_stream(cli)?;

    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop)).context("signal handler")?;
    }

    let node = NavdNode::new(&settings, "navd-imu-publish")?;
    let imu_pub = ImuPublisher::new(&node)?;
    let gnss_pub = match gnss {
        Some(_) => Some(GnssPublisher::new(&node)?),
        None => None,
    };
    if cli.wait_subscribers > 0 {
        let give_up = monotonic_ns() + s_to_ns(cli.wait_timeout);
        while imu_pub.subscriber_count() < cli.wait_subscribers {
            if monotonic_ns() > give_up || stop.load(Ordering::Relaxed) {
                bail!(
                    "{} subscriber(s) on {} after {} s, waiting for {}",
                    imu_pub.subscriber_count(),
                    imu_pub.service(),
                    cli.wait_timeout,
                    cli.wait_subscribers
                );
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    let pacer = Pacer::new(match cli.pacing {
        Pacing::SleepSpin => Duration::from_micros(cli.spin_us),
        Pacing::Sleep => Duration::ZERO,
        // A window longer than any wait: never sleeps.
        Pacing::Spin => Duration::MAX,
    });
    // Waits for `due_ns` in slices, so that a signal is seen within a slice; returns how late
    // the wait returned (ns), or None when stopped.
    let wait = |due_ns: i64| -> Option<i64> {
        while !pacer.wait_due(due_ns, WAIT_SLICE) {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
        }
        Some((monotonic_ns() - due_ns).max(0))
    };
    tracing::info!(
        "publishing {what} on {} at {}x real time",
        imu_pub.service(),
        cli.speed
    );

    let start = monotonic_ns();
    let due = |t: f64| start + s_to_ns((t - t_first) / cli.speed);
    let meas = |t: f64| start + s_to_ns(t - t_first);
    let mut imu = imu.peekable();
    let mut next_fix: Option<GnssFix> = next_gnss(&mut gnss)?;
    let mut st = Stats::default();
    let mut seq_imu = 0u64;
    let mut seq_gnss = 0u64;
    while !stop.load(Ordering::Relaxed) {
        let t_imu = match imu.peek() {
            Some(Ok(s)) => Some(s.t),
            Some(Err(_)) => return Err(imu.next().expect("peeked").unwrap_err()),
            None => None,
        };
        let fix_first = match (t_imu, &next_fix) {
            (None, None) => break,
            (None, Some(_)) => true,
            (Some(_), None) => false,
            (Some(t), Some(f)) => f.t_arrival < t,
        };
        if fix_first {
            let fix = next_fix.take().expect("a fix");
            let Some(late) = wait(due(fix.t_arrival)) else {
                break;
            };
            let msg = GnssFixMsg::from_fix(&fix, seq_gnss, meas(fix.t));
            let publisher = gnss_pub.as_ref().expect("a GNSS publisher with --gnss");
            if publisher.publish_stamped(&msg)? == 0 {
                st.unheard += 1;
            }
            seq_gnss += 1;
            st.gnss += 1;
            st.gnss_late_max_ns = st.gnss_late_max_ns.max(late);
            next_fix = next_gnss(&mut gnss)?;
        } else {
            let s = imu.next().expect("peeked")?;
            let Some(late) = wait(due(s.t)) else {
                break;
            };
            let msg = ImuSampleMsg::from_sample(&s, seq_imu, meas(s.t), GpsTime::UNKNOWN);
            if imu_pub.publish_stamped(&msg)? == 0 {
                st.unheard += 1;
            }
            seq_imu += 1;
            st.imu += 1;
            st.late_max_ns = st.late_max_ns.max(late);
            st.late_sum_ns += late;
        }
    }
    let mean_late_us = if st.imu > 0 {
        st.late_sum_ns as f64 / st.imu as f64 * 1e-3
    } else {
        0.0
    };
    // The summary: one line on stderr, whatever the log level.
    eprintln!(
        "navd-imu-publish: published {} IMU samples on {} and {} GNSS fixes ({} sends reached \
         no subscriber); IMU sends late by {:.1} us on average, worst {:.1} us (GNSS worst {:.1} us); {}",
        st.imu,
        imu_pub.service(),
        st.gnss,
        st.unheard,
        mean_late_us,
        st.late_max_ns as f64 * 1e-3,
        st.gnss_late_max_ns as f64 * 1e-3,
        if stop.load(Ordering::Relaxed) {
            "stopped by a signal"
        } else {
            "end of input"
        }
    );
    Ok(())
}

fn next_gnss(
    reader: &mut Option<GnssReader<std::io::BufReader<std::fs::File>>>,
) -> Result<Option<GnssFix>> {
    match reader.as_mut().and_then(|r| r.next()) {
        None => Ok(None),
        Some(r) => Ok(Some(r?.fix)),
    }
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    navd::ipc::tool_logging::init(cli.verbose, tracing::Level::INFO);
    match run(&cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
