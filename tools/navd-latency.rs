//! `navd-latency`: end-to-end latency of the daemon, measured with real processes.
//!
//! ```text
//! navd-latency [--rate-hz 1000] [--duration 10] [--warmup 1] [--wait block|spin|hybrid]
//!              [--spin-us 50] [--cpu-producer N] [--cpu-navd N] [--cpu-consumer N]
//!              [--cpu-navd-threads ingest=N,mech=N,aiding=N]
//!              [--rt-priority N] [--only navd|baseline|both] [--json FILE] [--plot FILE.png]
//! ```
//!
//! Runs the chain producer -> navd -> consumer, then the baseline producer -> forwarder ->
//! consumer (a bare forwarder in navd's place), each process separate and each chain on its
//! own service prefix, and reports the latency IMU send -> solution received of both, their
//! difference and ratio ([`navd::latency_bench`]). The helper processes are this program's
//! subcommands `producer`, `forwarder` and `consumer`; `navd` is taken from this program's
//! directory.
//!
//! SIGINT/SIGTERM stop the run: every child is stopped (SIGTERM, then SIGKILL) before exit.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand, ValueEnum};
use navd::daemon::clock::s_to_ns;
use navd::daemon::source::pace::DEFAULT_SPIN_WINDOW_US;
use navd::daemon::wait::WaitKind;
use navd::latency_bench::chain::{ChainResult, Middle, Programs, RunOptions, run_chain};
use navd::latency_bench::hops::producer::ProducerOptions;
use navd::latency_bench::hops::{self, write_json};
use navd::latency_bench::navd_config::NavdCpus;
use navd::latency_bench::plot::plot_cdf;
use navd::latency_bench::report::{Document, Parameters};
use navd::latency_bench::{BenchError, HopWait, run_settings, sched};

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum WaitArg {
    /// Sleep on the event service / park until woken.
    Block,
    /// Busy-poll (a core per waiting hop).
    Spin,
    /// Spin --spin-us, then block.
    Hybrid,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Only {
    /// The navd chain, then the baseline.
    Both,
    /// The navd chain only.
    Navd,
    /// The baseline only.
    Baseline,
}

impl Only {
    fn name(self) -> &'static str {
        match self {
            Only::Both => "both",
            Only::Navd => "navd",
            Only::Baseline => "baseline",
        }
    }
}

#[derive(Args, Clone, Copy)]
struct WaitArgs {
    /// How every hop waits for its input.
    #[arg(long, value_enum, default_value = "block")]
    wait: WaitArg,
    /// How long "hybrid" spins before it blocks (us).
    #[arg(long, default_value_t = 50)]
    spin_us: u64,
}

impl WaitArgs {
    fn hop_wait(&self) -> HopWait {
        HopWait {
            kind: match self.wait {
                WaitArg::Block => WaitKind::Block,
                WaitArg::Spin => WaitKind::Spin,
                WaitArg::Hybrid => WaitKind::Hybrid,
            },
            spin_us: self.spin_us,
        }
    }
}

#[derive(Args, Clone, Copy)]
struct SchedArgs {
    /// Pin the process to this CPU.
    #[arg(long)]
    cpu: Option<usize>,
    /// SCHED_FIFO priority (1..=99); refused: a warning.
    #[arg(long)]
    rt_priority: Option<i32>,
}

#[derive(Args)]
struct RunArgs {
    /// IMU samples per second.
    #[arg(long, default_value_t = 1000.0)]
    rate_hz: f64,
    /// How long each chain runs (s).
    #[arg(long, default_value_t = 10.0)]
    duration: f64,
    /// The first seconds of each chain left out of its histogram.
    #[arg(long, default_value_t = 1.0)]
    warmup: f64,
    #[command(flatten)]
    wait: WaitArgs,
    /// The producer's pacing: sleep until this long before each due time, then spin (us).
    #[arg(long, default_value_t = DEFAULT_SPIN_WINDOW_US)]
    producer_spin_us: u64,
    /// Pin the producer to this CPU.
    #[arg(long)]
    cpu_producer: Option<usize>,
    /// Pin navd's threads (and the forwarder) to this CPU.
    #[arg(long)]
    cpu_navd: Option<usize>,
    /// Pin each of navd's threads to a CPU of its own: NAME=CPU,... with the names ingest,
    /// mech and aiding (navd's [threads.ingest|mechanization|aiding] cpu); a thread not named
    /// follows --cpu-navd. The forwarder takes --cpu-navd, else the mech CPU.
    #[arg(long, value_name = "ingest=N,mech=N,aiding=N")]
    cpu_navd_threads: Option<NavdCpus>,
    /// Pin the consumer to this CPU.
    #[arg(long)]
    cpu_consumer: Option<usize>,
    /// SCHED_FIFO priority of the producer, navd's threads, the forwarder and the consumer.
    #[arg(long)]
    rt_priority: Option<i32>,
    /// Subscriber buffer of the IMU and solution services (default: theirs, 256 and 64).
    #[arg(long)]
    buffer: Option<usize>,
    /// Which chains to run.
    #[arg(long, value_enum, default_value = "both")]
    only: Only,
    /// Write the results as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Draw the latency CDFs (PNG).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Run even where --wait spin with --rt-priority leaves a spinning SCHED_FIFO thread
    /// without a CPU of its own (it then starves the threads it waits for).
    #[arg(long)]
    force: bool,
    /// Keep the run's directory (configuration, logs, reports) and print its path.
    #[arg(long)]
    keep: bool,
}

#[derive(Subcommand)]
enum Cmd {
    /// (helper) Publish an IMU at rest on <prefix>/imu.
    Producer {
        #[arg(long)]
        prefix: String,
        /// Subscriber buffer of the IMU and solution services.
        #[arg(long)]
        buffer: Option<usize>,
        #[arg(long)]
        rate_hz: f64,
        #[arg(long)]
        duration: f64,
        /// Pacing spin window (us).
        #[arg(long, default_value_t = DEFAULT_SPIN_WINDOW_US)]
        spin_us: u64,
        #[command(flatten)]
        sched: SchedArgs,
        /// Write the producer's report (JSON) here.
        #[arg(long)]
        report: PathBuf,
    },
    /// (helper) Forward <prefix>/imu to <prefix>/solution as NavSolution, no navigation.
    Forwarder {
        #[arg(long)]
        prefix: String,
        /// Subscriber buffer of the IMU and solution services.
        #[arg(long)]
        buffer: Option<usize>,
        #[command(flatten)]
        wait: WaitArgs,
        #[command(flatten)]
        sched: SchedArgs,
        /// Create this file once ready.
        #[arg(long)]
        ready_file: Option<PathBuf>,
        /// Write the forwarder's report (JSON) here.
        #[arg(long)]
        report: PathBuf,
    },
    /// (helper) Receive <prefix>/solution and record the latencies.
    Consumer {
        #[arg(long)]
        prefix: String,
        /// Subscriber buffer of the IMU and solution services.
        #[arg(long)]
        buffer: Option<usize>,
        #[command(flatten)]
        wait: WaitArgs,
        #[command(flatten)]
        sched: SchedArgs,
        /// Left out at the start (s of the producer's schedule).
        #[arg(long, default_value_t = 1.0)]
        warmup: f64,
        /// Create this file once a publisher is connected.
        #[arg(long)]
        ready_file: Option<PathBuf>,
        /// Write the consumer's report (JSON) here.
        #[arg(long)]
        report: PathBuf,
    },
}

#[derive(Parser)]
#[command(
    version,
    about = "End-to-end latency of navd (producer -> navd -> consumer) against a bare forwarder",
    args_conflicts_with_subcommands = true
)]
struct Cli {
    #[command(subcommand)]
    cmd: Option<Cmd>,
    #[command(flatten)]
    run: RunArgs,
    /// Debug logs.
    #[arg(long, short, global = true)]
    verbose: bool,
}

fn stop_flag() -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop)).context("signal handler")?;
    }
    Ok(stop)
}

fn helper(cmd: &Cmd) -> Result<()> {
    let stop = stop_flag()?;
    match cmd {
        Cmd::Producer {
            prefix,
            buffer,
            rate_hz,
            duration,
            spin_us,
            sched: s,
            report,
        } => {
            sched::apply("producer", s.cpu, s.rt_priority);
            let opts = ProducerOptions {
                rate_hz: *rate_hz,
                duration_s: *duration,
                spin_us: *spin_us,
                subscriber_timeout_s: 10.0,
            };
            let r = hops::producer::run(&run_settings(prefix, *buffer), &opts, &stop)?;
            write_json(report, &r)?;
            eprintln!(
                "producer: sent {} samples ({} unheard), late by {:.1} us on average, worst {:.1} us",
                r.sent,
                r.unheard,
                r.late_mean_ns * 1e-3,
                r.late_max_ns as f64 * 1e-3
            );
        }
        Cmd::Forwarder {
            prefix,
            buffer,
            wait,
            sched: s,
            ready_file,
            report,
        } => {
            sched::apply("forwarder", s.cpu, s.rt_priority);
            let r = hops::forwarder::run(
                &run_settings(prefix, *buffer),
                wait.hop_wait(),
                ready_file.as_deref(),
                &stop,
            )?;
            write_json(report, &r)?;
            eprintln!("forwarder: forwarded {} samples", r.forwarded);
        }
        Cmd::Consumer {
            prefix,
            buffer,
            wait,
            sched: s,
            warmup,
            ready_file,
            report,
        } => {
            sched::apply("consumer", s.cpu, s.rt_priority);
            if !(warmup.is_finite() && *warmup >= 0.0) {
                bail!("--warmup must be a non-negative number of seconds");
            }
            let r = hops::consumer::run(
                &run_settings(prefix, *buffer),
                wait.hop_wait(),
                s_to_ns(*warmup),
                ready_file.as_deref(),
                &stop,
            )?;
            write_json(report, &r)?;
            eprintln!(
                "consumer: received {} solutions ({} in the warm-up, {} missing sequence numbers)",
                r.received, r.in_warmup, r.seq_missing
            );
        }
    }
    Ok(())
}

fn check(a: &RunArgs) -> Result<()> {
    if !(a.rate_hz.is_finite() && a.rate_hz > 0.0) {
        bail!("--rate-hz must be positive");
    }
    if !(a.duration.is_finite() && a.duration > 0.0) {
        bail!("--duration must be positive");
    }
    if !(a.warmup.is_finite() && a.warmup >= 0.0 && a.warmup < a.duration) {
        bail!("--warmup must be at least 0 and shorter than --duration");
    }
    if a.buffer.is_some_and(|b| !(2..=1_048_576).contains(&b)) {
        bail!("--buffer must be in 2..=1048576");
    }
    if let Some(p) = a.rt_priority
        && !(1..=99).contains(&p)
    {
        bail!("--rt-priority must be in 1..=99");
    }
    // Every CPU named must be one this process may run on (navd and the helpers would only
    // warn in their logs and run unpinned).
    let allowed = navd::daemon::rt::allowed_cpus();
    let threads = a.cpu_navd_threads.unwrap_or_default().resolve(None);
    let named = [
        ("--cpu-producer", a.cpu_producer),
        ("--cpu-navd", a.cpu_navd),
        ("--cpu-consumer", a.cpu_consumer),
        ("--cpu-navd-threads ingest", threads[0]),
        ("--cpu-navd-threads mech", threads[1]),
        ("--cpu-navd-threads aiding", threads[2]),
    ];
    for (flag, cpu) in named {
        if let Some(c) = cpu
            && !allowed.is_empty()
            && !allowed.contains(&c)
        {
            bail!("{flag}: CPU {c} is not one this process may run on (allowed: {allowed:?})");
        }
    }
    // Busy-polling threads: navd's ingest and mechanization threads and the consumer (the
    // baseline: the forwarder and the consumer); the producer needs a CPU to send.
    let spinners = if a.only == Only::Baseline { 2 } else { 3 };
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    if a.wait.wait == WaitArg::Spin && a.rt_priority.is_some() && cpus < spinners + 1 && !a.force {
        bail!(
            "--wait spin with --rt-priority needs {} CPUs here ({spinners} SCHED_FIFO threads \
             spinning and the producer), this machine has {cpus}: a spinning SCHED_FIFO thread \
             is never preempted by one of the same priority, so the threads it waits for \
             starve (measured on 2 CPUs: the consumer never ran). Use block or hybrid, or \
             --force",
            spinners + 1
        );
    }
    Ok(())
}

fn run(a: &RunArgs) -> Result<()> {
    check(a)?;
    let stop = stop_flag()?;
    let programs = Programs::beside_current_exe()?;
    if a.only != Only::Baseline && !programs.navd.exists() {
        bail!(
            "{} not found (build it: cargo build --release --bin navd)",
            programs.navd.display()
        );
    }
    let opts = RunOptions {
        rate_hz: a.rate_hz,
        duration_s: a.duration,
        warmup_s: a.warmup,
        wait: a.wait.hop_wait(),
        producer_spin_us: a.producer_spin_us,
        cpu_producer: a.cpu_producer,
        cpu_navd: a.cpu_navd,
        cpu_navd_threads: a.cpu_navd_threads.unwrap_or_default(),
        cpu_consumer: a.cpu_consumer,
        rt_priority: a.rt_priority,
        buffer: a.buffer,
    };
    let stamp = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis());
    let tag = format!("navd-latency-{}-{stamp}", std::process::id());
    let dir = std::env::temp_dir().join(&tag);
    let chains: &[Middle] = match a.only {
        Only::Both => &[Middle::Navd, Middle::Forwarder],
        Only::Navd => &[Middle::Navd],
        Only::Baseline => &[Middle::Forwarder],
    };
    let mut results: Vec<ChainResult> = Vec::new();
    let mut failure = None;
    for m in chains {
        let label = m.label();
        let prefix = format!("{tag}/{label}");
        match run_chain(&programs, &opts, *m, &prefix, &dir.join(label), &stop) {
            Ok(r) => results.push(r),
            Err(e) => {
                failure = Some(e);
                break;
            }
        }
    }
    if let Some(e) = failure {
        // Every child has been stopped (dropped). The logs stay for a look after a failure,
        // not after a stop request.
        if matches!(e, BenchError::Interrupted) && !a.keep {
            remove_run_dir(&dir);
        } else {
            eprintln!("navd-latency: the run's files are in {}", dir.display());
        }
        return Err(e.into());
    }
    let find = |m: Middle| results.iter().find(|r| r.middle == m);
    let doc = Document::new(
        Parameters::new(&opts, a.only.name()),
        find(Middle::Navd).map(|r| r.summary.clone()),
        find(Middle::Forwarder).map(|r| r.summary.clone()),
    );
    println!(
        "navd-latency: {} Hz for {} s (first {} s left out), wait {}{}, rt priority {}, buffers {}",
        a.rate_hz,
        a.duration,
        a.warmup,
        opts.wait.name(),
        if a.wait.wait == WaitArg::Hybrid {
            format!(" ({} us)", a.wait.spin_us)
        } else {
            String::new()
        },
        a.rt_priority.map_or("none".to_owned(), |p| p.to_string()),
        a.buffer
            .map_or("default (256, 64)".to_owned(), |b| b.to_string())
    );
    print!("{}", doc.table());
    for r in &results {
        let s = &r.summary;
        println!(
            "{}: sent {}, expected {}, received {}, seq gaps {}; producer late {:.1} us mean, {:.1} us worst",
            r.middle.label(),
            s.sent,
            s.expected,
            s.received,
            s.seq_gaps,
            r.producer.late_mean_ns * 1e-3,
            r.producer.late_max_ns as f64 * 1e-3
        );
    }
    if let Some(path) = &a.json {
        let text = serde_json::to_string_pretty(&doc)?;
        std::fs::write(path, text + "\n").with_context(|| path.display().to_string())?;
    }
    if let Some(path) = &a.plot {
        let title = format!(
            "navd-latency: {} Hz, wait {}, rt {}",
            a.rate_hz,
            opts.wait.name(),
            a.rt_priority.map_or("none".to_owned(), |p| p.to_string())
        );
        let chains: Vec<(&str, &hdrhistogram::Histogram<u64>)> = results
            .iter()
            .map(|r| (r.middle.label(), &r.histogram))
            .collect();
        plot_cdf(path, &title, &chains)?;
    }
    if a.keep {
        println!("run files: {}", dir.display());
    } else {
        remove_run_dir(&dir);
    }
    Ok(())
}

fn remove_run_dir(dir: &Path) {
    if let Err(e) = std::fs::remove_dir_all(dir) {
        tracing::warn!("cannot remove {}: {e}", dir.display());
    }
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    navd::ipc::tool_logging::init(cli.verbose, tracing::Level::INFO);
    let result = match &cli.cmd {
        Some(cmd) => helper(cmd),
        None => run(&cli.run),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
