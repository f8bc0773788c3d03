//! One chain of a run: start the middle process (navd or the forwarder) and wait until it is
//! ready, then the consumer (ready once it sees the middle's solution publisher), then the
//! producer (which starts once a subscriber is on its IMU service); wait for the producer to
//! finish, give the chain a moment to drain, stop the consumer (it reports), then the middle.
//! Any failure, timeout or stop request drops the remaining [`Proc`]s, which stops them.
//!
//! The helper processes are this program's own subcommands (`producer`, `forwarder`,
//! `consumer`), started from the same executable; `navd` is taken from the same directory.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use hdrhistogram::Histogram;

use super::hops::consumer::ConsumerReport;
use super::hops::forwarder::ForwarderReport;
use super::hops::producer::ProducerReport;
use super::hops::read_json;
use super::navd_config::{NavdCpus, NavdThreads, navd_config};
use super::process::Proc;
use super::summary::{decode_histogram, navd_own_work_from_log};
use super::{BenchError, ChainSummary, HopWait, run_settings};

/// The executables of a run.
#[derive(Debug, Clone)]
pub struct Programs {
    /// The benchmark itself (its subcommands are the helper processes).
    pub bench: PathBuf,
    /// The daemon.
    pub navd: PathBuf,
}

impl Programs {
    /// The running executable and `navd` next to it.
    pub fn beside_current_exe() -> Result<Self, BenchError> {
        let bench = std::env::current_exe().map_err(|e| BenchError::io("current_exe", e))?;
        let dir = bench.parent().unwrap_or(Path::new("."));
        Ok(Self {
            navd: dir.join("navd"),
            bench,
        })
    }
}

/// The parameters of a run (both chains).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// IMU samples per second.
    pub rate_hz: f64,
    /// How long the producer publishes (s).
    pub duration_s: f64,
    /// The first seconds left out of the histograms.
    pub warmup_s: f64,
    /// How every hop waits.
    pub wait: HopWait,
    /// The producer's pacing spin window (us).
    pub producer_spin_us: u64,
    /// CPU of the producer.
    pub cpu_producer: Option<usize>,
    /// CPU of navd's threads and of the forwarder.
    pub cpu_navd: Option<usize>,
    /// CPU of each of navd's threads, before `cpu_navd` ([`NavdCpus::resolve`]); the
    /// forwarder, without `cpu_navd`, takes the mechanization thread's (it publishes).
    pub cpu_navd_threads: NavdCpus,
    /// CPU of the consumer.
    pub cpu_consumer: Option<usize>,
    /// `SCHED_FIFO` priority of every process (navd: every thread).
    pub rt_priority: Option<i32>,
    /// Subscriber buffer of the IMU and solution services ([`super::run_settings`]).
    pub buffer: Option<usize>,
}

/// What stands between the producer and the consumer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Middle {
    /// The real daemon.
    Navd,
    /// The bare forwarder (the baseline).
    Forwarder,
}

impl Middle {
    /// `navd` or `baseline`.
    pub fn label(self) -> &'static str {
        match self {
            Middle::Navd => "navd",
            Middle::Forwarder => "baseline",
        }
    }

    /// IMU samples that give no solution by design: navd's first sample only starts the
    /// first increment interval; the forwarder forwards every one.
    pub fn samples_without_solution(self) -> u64 {
        match self {
            Middle::Navd => 1,
            Middle::Forwarder => 0,
        }
    }
}

/// What one chain measured.
#[derive(Debug, Clone)]
pub struct ChainResult {
    /// Which chain.
    pub middle: Middle,
    /// The summary.
    pub summary: ChainSummary,
    /// The recorded latencies.
    pub histogram: Histogram<u64>,
    /// The producer's report.
    pub producer: ProducerReport,
    /// The consumer's report.
    pub consumer: ConsumerReport,
}

/// How long navd or the forwarder may take to become ready.
const START_TIMEOUT: Duration = Duration::from_secs(30);
/// How long the chain may take to deliver the last solutions after the producer ended.
const DRAIN: Duration = Duration::from_millis(300);
/// How long a process may take to exit after SIGTERM.
const STOP_TIMEOUT: Duration = Duration::from_secs(5);

fn os(parts: &[&str]) -> Vec<OsString> {
    parts.iter().map(OsString::from).collect()
}

fn sched_args(args: &mut Vec<OsString>, cpu: Option<usize>, rt: Option<i32>) {
    if let Some(c) = cpu {
        args.extend(os(&["--cpu", &c.to_string()]));
    }
    if let Some(p) = rt {
        args.extend(os(&["--rt-priority", &p.to_string()]));
    }
}

fn wait_args(args: &mut Vec<OsString>, w: HopWait) {
    args.extend(os(&[
        "--wait",
        w.name(),
        "--spin-us",
        &w.spin_us.to_string(),
    ]));
}

/// Runs one chain with service prefix `prefix`, its files in `dir` (created).
pub fn run_chain(
    programs: &Programs,
    opts: &RunOptions,
    middle: Middle,
    prefix: &str,
    dir: &Path,
    stop: &AtomicBool,
) -> Result<ChainResult, BenchError> {
    std::fs::create_dir_all(dir).map_err(|e| BenchError::io(dir, e))?;
    let label = middle.label();
    let bench = &programs.bench;
    let mut prefix_args = os(&["--prefix", prefix]);
    if let Some(b) = opts.buffer {
        prefix_args.extend(os(&["--buffer", &b.to_string()]));
    }

    let mut mid = match middle {
        Middle::Navd => {
            let cfg = dir.join("navd.toml");
            let threads = NavdThreads {
                wait: opts.wait,
                cpus: opts.cpu_navd_threads.resolve(opts.cpu_navd),
                rt_priority: opts.rt_priority,
            };
            std::fs::write(
                &cfg,
                navd_config(&run_settings(prefix, opts.buffer), opts.rate_hz, &threads),
            )
            .map_err(|e| BenchError::io(&cfg, e))?;
            let args = vec![OsString::from("--config"), cfg.into_os_string()];
            let mut p = Proc::spawn(
                "navd",
                &programs.navd,
                &args,
                dir,
                &dir.join("navd.log"),
                &[("RUST_LOG", "info")],
            )?;
            p.wait_ready(START_TIMEOUT, stop, |p| {
                p.log_text().contains("navd running")
            })?;
            p
        }
        Middle::Forwarder => {
            let ready = dir.join("forwarder.ready");
            let mut args = os(&["forwarder"]);
            args.extend(prefix_args.iter().cloned());
            wait_args(&mut args, opts.wait);
            sched_args(
                &mut args,
                opts.cpu_navd.or(opts.cpu_navd_threads.mechanization),
                opts.rt_priority,
            );
            args.extend([OsString::from("--ready-file"), ready.clone().into()]);
            args.extend([
                OsString::from("--report"),
                dir.join("forwarder.json").into(),
            ]);
            let mut p = Proc::spawn(
                "forwarder",
                bench,
                &args,
                dir,
                &dir.join("forwarder.log"),
                &[],
            )?;
            p.wait_ready(START_TIMEOUT, stop, |_| ready.exists())?;
            p
        }
    };

    let consumer_ready = dir.join("consumer.ready");
    let consumer_report = dir.join("consumer.json");
    let mut args = os(&["consumer"]);
    args.extend(prefix_args.iter().cloned());
    wait_args(&mut args, opts.wait);
    sched_args(&mut args, opts.cpu_consumer, opts.rt_priority);
    args.extend(os(&["--warmup", &opts.warmup_s.to_string()]));
    args.extend([
        OsString::from("--ready-file"),
        consumer_ready.clone().into(),
    ]);
    args.extend([OsString::from("--report"), consumer_report.clone().into()]);
    let mut consumer = Proc::spawn(
        "consumer",
        bench,
        &args,
        dir,
        &dir.join("consumer.log"),
        &[],
    )?;
    consumer.wait_ready(START_TIMEOUT, stop, |_| consumer_ready.exists())?;

    let producer_report = dir.join("producer.json");
    let mut args = os(&["producer"]);
    args.extend(prefix_args.iter().cloned());
    args.extend(os(&[
        "--rate-hz",
        &opts.rate_hz.to_string(),
        "--duration",
        &opts.duration_s.to_string(),
        "--spin-us",
        &opts.producer_spin_us.to_string(),
    ]));
    sched_args(&mut args, opts.cpu_producer, opts.rt_priority);
    args.extend([OsString::from("--report"), producer_report.clone().into()]);
    tracing::info!(
        chain = label,
        "publishing {} Hz for {} s",
        opts.rate_hz,
        opts.duration_s
    );
    let mut producer = Proc::spawn(
        "producer",
        bench,
        &args,
        dir,
        &dir.join("producer.log"),
        &[],
    )?;
    producer.wait_success(Duration::from_secs_f64(opts.duration_s + 30.0), stop)?;
    std::thread::sleep(DRAIN);
    consumer.terminate(STOP_TIMEOUT)?;
    mid.terminate(STOP_TIMEOUT)?;

    let producer: ProducerReport = read_json(&producer_report)?;
    let consumer: ConsumerReport = read_json(&consumer_report)?;
    let histogram = decode_histogram(&consumer.histogram).map_err(|reason| BenchError::Report {
        path: consumer_report.clone(),
        reason,
    })?;
    let expected = producer
        .sent
        .saturating_sub(middle.samples_without_solution());
    let mut summary = ChainSummary::new(
        &histogram,
        producer.sent,
        expected,
        consumer.received,
        consumer.seq_missing,
    );
    summary.own_work = match middle {
        Middle::Navd => navd_own_work_from_log(&mid.log_text()),
        Middle::Forwarder => {
            let r: ForwarderReport = read_json(&dir.join("forwarder.json"))?;
            Some(r.own_work)
        }
    };
    Ok(ChainResult {
        middle,
        summary,
        histogram,
        producer,
        consumer,
    })
}
