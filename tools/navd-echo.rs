//! `navd-echo`: prints navd's solutions (and status) as they arrive.
//!
//! ```text
//! navd-echo [--status] [--prefix navd] [--ipc-config navd.toml]
//! navd-echo --csv solutions.csv --count 1000 --timeout 5
//! navd-echo --csv - | head            # the CSV on stdout (no human-readable lines)
//! ```
//!
//! By default it prints one compact line per solution, at most `--max-rate` (10) lines per
//! second (the newest solution at that moment, with how many arrived and how many were missed
//! since the previous line), and one line per status with `--status`. `--csv FILE` (or `-` for
//! stdout) writes **every** solution received in the solution CSV format
//! ([`navd::formats::solution`], the format of `navd-replay --out-format solution`).
//!
//! It only subscribes: navd's publishers never wait for it (a full buffer loses the oldest
//! solutions, which shows as missed sequence numbers; notifications are non-blocking sends).
//! It exits after `--count` solutions, on SIGINT/SIGTERM (after taking what is already in its
//! buffers and flushing the CSV), or with status 1 when nothing arrived for `--timeout`
//! seconds. A summary goes to stderr.

use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use clap::{Parser, ValueEnum};
use iceoryx2::prelude::{CallbackProgression, SignalHandlingMode, WaitSetBuilder, ipc};
use navd::daemon::clock::monotonic_ns;
use navd::filter::status::align_wait;
use navd::formats::solution::SolutionWriter;
use navd::ipc::abi::{NavSolution, NavStatus};
use navd::ipc::describe::{FlagWords, percentiles_us, phase_name};
use navd::ipc::{IpcSettings, NavdNode, SolutionSubscriber, StatusSubscriber};
use navd::units::rad_to_deg;

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Wait {
    /// Sleep on the services' event listeners (a WaitSet) until a publisher notifies.
    Block,
    /// Poll the subscribers in a loop (lowest latency, one core busy).
    Spin,
    /// Poll for --spin-us after each message, then block.
    Hybrid,
}

#[derive(Parser)]
#[command(version, about = "Print navd's solutions and status from iceoryx2")]
struct Cli {
    /// Also subscribe to <prefix>/status and print each status.
    #[arg(long)]
    status: bool,
    /// Write every solution received as the solution CSV to FILE (`-` or no value: stdout,
    /// and then no human-readable lines).
    #[arg(long, value_name = "FILE|-", num_args = 0..=1, default_missing_value = "-")]
    csv: Option<String>,
    /// Exit after this many solutions.
    #[arg(long)]
    count: Option<u64>,
    /// Exit with status 1 when nothing arrives for this long (s).
    #[arg(long)]
    timeout: Option<f64>,
    /// How to wait for the next message.
    #[arg(long, value_enum, default_value = "block")]
    wait: Wait,
    /// Polling time after each message with --wait hybrid (us).
    #[arg(long, default_value_t = 200)]
    spin_us: u64,
    /// Human-readable solution lines per second, at most.
    #[arg(long, default_value_t = 10.0)]
    max_rate: f64,
    /// No human-readable lines (only the CSV and the summary).
    #[arg(long, short)]
    quiet: bool,
    /// Service-name prefix.
    #[arg(long)]
    prefix: Option<String>,
    /// TOML file whose [ipc] table holds the service settings (as given to navd).
    #[arg(long)]
    ipc_config: Option<PathBuf>,
    /// Log iceoryx2's debug messages.
    #[arg(long, short)]
    verbose: bool,
}

/// Longest single wait: the stop flag and the timeout are looked at least this often.
const WAIT_SLICE: Duration = Duration::from_millis(100);

/// What was received, and the human-readable output.
struct Echo {
    csv: Option<SolutionWriter<Box<dyn Write>>>,
    human: Option<std::io::Stdout>,
    min_line_interval: Duration,
    last_line: Option<Instant>,
    /// The newest solution not yet printed, with its receive time.
    pending: Option<(NavSolution, i64)>,
    solutions: u64,
    statuses: u64,
    /// Solutions missing between received sequence numbers.
    missed: u64,
    last_seq: Option<u64>,
    since_line: u64,
    missed_since_line: u64,
}

impl Echo {
    fn solution(&mut self, s: NavSolution, t_recv_ns: i64) -> Result<()> {
        if let Some(prev) = self.last_seq {
            let gap = s.seq.wrapping_sub(prev).wrapping_sub(1);
            // A restarted publisher starts again at 0: not a loss.
            if s.seq > prev {
                self.missed += gap;
                self.missed_since_line += gap;
            }
        }
        self.last_seq = Some(s.seq);
        self.solutions += 1;
        self.since_line += 1;
        if let Some(w) = &mut self.csv {
            w.write(&s)?;
        }
        if self.human.is_some() {
            self.pending = Some((s, t_recv_ns));
        }
        Ok(())
    }

    fn status(&mut self, s: &NavStatus) -> Result<()> {
        self.statuses += 1;
        if let Some(out) = &self.human {
            writeln!(out.lock(), "{}", status_line(s))?;
        }
        Ok(())
    }

    /// Prints the pending solution if the last line is old enough (or `force`).
    fn print_pending(&mut self, force: bool) -> Result<()> {
        let Some(out) = &self.human else {
            return Ok(());
        };
        let due = self
            .last_line
            .is_none_or(|t| t.elapsed() >= self.min_line_interval);
        if let Some((s, t_recv)) = self.pending.filter(|_| due || force) {
            writeln!(
                out.lock(),
                "{} [{} new, {} missed]",
                solution_line(&s, t_recv),
                self.since_line,
                self.missed_since_line
            )?;
            self.pending = None;
            self.last_line = Some(Instant::now());
            self.since_line = 0;
            self.missed_since_line = 0;
        }
        Ok(())
    }
}

fn deg(x: f64) -> f64 {
    rad_to_deg(x)
}

/// One compact line: time, position (deg, m), velocity, attitude (deg), sigmas, flags, latencies.
fn solution_line(s: &NavSolution, t_recv_ns: i64) -> String {
    let us = |ns: i64| ns as f64 * 1e-3;
    let latency = |from: i64, to: i64| {
        if from > 0 && to > 0 {
            format!("{:.1}", us(to - from))
        } else {
            "?".to_owned()
        }
    };
    let [r, p, y] = s.euler_rad.map(deg);
    let [sr, sp, sy] = s.sigma_att_n_rad.map(deg);
    format!(
        "#{} t {:.6} s  lat {:.8} lon {:.8} deg h {:.3} m  v_n {:.3} {:.3} {:.3} m/s  \
         rpy {:.3} {:.3} {:.3} deg  sigma pos {:.2} {:.2} {:.2} m vel {:.3} {:.3} {:.3} m/s \
         att {:.3} {:.3} {:.3} deg  {} {} valid {}  arrival->publish {} us publish->receive {} us",
        s.seq,
        s.t_imu_ns as f64 * 1e-9,
        deg(s.lat_rad),
        deg(s.lon_rad),
        s.h_m,
        s.v_n_mps[0],
        s.v_n_mps[1],
        s.v_n_mps[2],
        r,
        p,
        y,
        s.sigma_pos_n_m[0],
        s.sigma_pos_n_m[1],
        s.sigma_pos_n_m[2],
        s.sigma_vel_n_mps[0],
        s.sigma_vel_n_mps[1],
        s.sigma_vel_n_mps[2],
        sr,
        sp,
        sy,
        FlagWords::solution(s.flags),
        phase_name(s.phase),
        FlagWords::valid(s.valid),
        latency(s.t_arrival_ns, s.t_publish_ns),
        latency(s.t_publish_ns, t_recv_ns),
    )
}

/// One status line: health in words, rates, totals and drops, latency percentiles.
fn status_line(s: &NavStatus) -> String {
    let [nf, range, order, gap] = s.imu_rejected;
    format!(
        "status #{} up {:.1} s  health {}  {} ({} states)  rates imu {:.1} gnss {:.2} solution \
         {:.1} Hz  imu {} received, rejected {nf} non-finite {range} range {order} order {gap} \
         gap, lost before navd {}, queue full {} (high {} of {})  records full {} (high {})  solutions {} failed {}  \
         gnss {} invalid {}  corrections {} late {}  too old {}  reacquisitions {}  nis pos \
         {:.2} vel {:.2}  silence {:.3} s  arrival->publish {}  mech {}  align waiting for \
         {} known {}  noise gyro {:.2} accel {:.2} gnss pos {:.2} vel {:.2}",
        s.seq,
        s.uptime_s,
        FlagWords::health(s.health),
        phase_name(s.phase),
        s.states,
        s.imu_rate_hz,
        s.gnss_rate_hz,
        s.solution_rate_hz,
        s.imu_received,
        s.imu_lost_samples,
        s.imu_queue_full,
        s.imu_queue_high_water,
        s.imu_queue_capacity,
        s.record_queue_full,
        s.record_queue_high_water,
        s.solutions_published,
        s.solutions_failed,
        s.gnss_received,
        s.gnss_invalid,
        s.corrections_applied,
        s.corrections_late,
        s.measurements_too_old,
        s.reacquisitions,
        s.gnss_pos_mean_nis,
        s.gnss_vel_mean_nis,
        s.imu_silence_s,
        percentiles_us(&s.arrival_to_publish),
        percentiles_us(&s.mech_latency),
        align_wait::describe(s.align_waiting_for),
        FlagWords::valid(s.align_known),
        s.noise_scale[0],
        s.noise_scale[1],
        s.noise_scale[2],
        s.noise_scale[3],
    )
}

fn settings(cli: &Cli) -> Result<IpcSettings> {
    let mut s = match &cli.ipc_config {
        Some(f) => IpcSettings::from_toml_file(f)?,
        None => IpcSettings::default(),
    };
    if let Some(p) = &cli.prefix {
        s.prefix = p.clone();
    }
    Ok(s)
}

/// Why the loop ended.
#[derive(PartialEq)]
enum End {
    Count,
    Signal,
    Timeout,
}

fn run(cli: &Cli) -> Result<bool> {
    if !cli.max_rate.is_finite() || cli.max_rate <= 0.0 {
        bail!("--max-rate must be positive");
    }
    let timeout = match cli.timeout {
        Some(t) if t.is_finite() && t > 0.0 => Some(Duration::from_secs_f64(t)),
        Some(_) => bail!("--timeout must be a positive number of seconds"),
        None => None,
    };
    let settings = settings(cli)?;
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop)).context("signal handler")?;
    }

    let csv_to_stdout = cli.csv.as_deref() == Some("-");
    let csv = match cli.csv.as_deref() {
        None => None,
        Some("-") => {
            let out: Box<dyn Write> = Box::new(std::io::BufWriter::new(std::io::stdout()));
            Some(SolutionWriter::new(out, "stdout".to_owned())?)
        }
        Some(path) => {
            let f =
                std::fs::File::create(path).with_context(|| format!("{path}: cannot create"))?;
            let out: Box<dyn Write> = Box::new(std::io::BufWriter::with_capacity(1 << 16, f));
            Some(SolutionWriter::new(out, path.to_owned())?)
        }
    };
    let mut echo = Echo {
        csv,
        human: (!cli.quiet && !csv_to_stdout).then(std::io::stdout),
        min_line_interval: Duration::from_secs_f64(1.0 / cli.max_rate),
        last_line: None,
        pending: None,
        solutions: 0,
        statuses: 0,
        missed: 0,
        last_seq: None,
        since_line: 0,
        missed_since_line: 0,
    };

    let node = NavdNode::new(&settings, "navd-echo")?;
    // Polling needs no listener (nothing to drain, no notification to consume).
    let (sol, status) = if cli.wait == Wait::Spin {
        let st = cli.status.then(|| StatusSubscriber::new_polling(&node));
        (SolutionSubscriber::new_polling(&node)?, st.transpose()?)
    } else {
        let st = cli.status.then(|| StatusSubscriber::new(&node));
        (SolutionSubscriber::new(&node)?, st.transpose()?)
    };
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| anyhow!("iceoryx2 WaitSet: {e:?}"))?;
    let mut guards = Vec::new();
    for l in [sol.listener(), status.as_ref().and_then(|s| s.listener())]
        .into_iter()
        .flatten()
    {
        guards.push(
            waitset
                .attach_notification(l)
                .map_err(|e| anyhow!("iceoryx2 WaitSet: {e:?}"))?,
        );
    }
    tracing::debug!("subscribed to {}", sol.service());

    let spin = Duration::from_micros(cli.spin_us);
    let mut last_message = Instant::now();
    let end = loop {
        // Notifications first: one that comes after this is for a sample not yet taken.
        sol.drain_notifications()?;
        if let Some(st) = &status {
            st.drain_notifications()?;
        }
        let mut got = false;
        let count_reached = |e: &Echo| cli.count.is_some_and(|n| e.solutions >= n);
        while !count_reached(&echo) {
            let Some(s) = sol.try_receive()? else {
                break;
            };
            got = true;
            echo.solution(s, monotonic_ns())?;
        }
        if let Some(st) = &status {
            while let Some(s) = st.try_receive()? {
                got = true;
                echo.status(&s)?;
            }
        }
        if got {
            last_message = Instant::now();
        }
        if count_reached(&echo) {
            break End::Count;
        }
        if stop.load(Ordering::Relaxed) {
            // What is already in the buffers was received before the signal: keep it.
            while !count_reached(&echo) {
                let Some(s) = sol.try_receive()? else {
                    break;
                };
                echo.solution(s, monotonic_ns())?;
            }
            break End::Signal;
        }
        let idle = last_message.elapsed();
        if timeout.is_some_and(|t| idle >= t) {
            break End::Timeout;
        }
        echo.print_pending(false)?;
        let poll = match cli.wait {
            Wait::Spin => true,
            Wait::Hybrid => idle < spin,
            Wait::Block => false,
        };
        if poll {
            std::hint::spin_loop();
            continue;
        }
        let mut slice = WAIT_SLICE;
        if let Some(t) = timeout {
            slice = slice.min(t.saturating_sub(idle));
        }
        if echo.pending.is_some() {
            slice = slice.min(echo.min_line_interval);
        }
        // Interrupted by a signal: the loop looks at the flag.
        waitset
            .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, slice)
            .map_err(|e| anyhow!("iceoryx2 WaitSet: {e:?}"))?;
    };
    drop(guards);
    echo.print_pending(true)?;
    if let Some(w) = &mut echo.csv {
        w.flush()?;
    }
    let why = match end {
        End::Count => "count reached",
        End::Signal => "stopped by a signal",
        End::Timeout => "timed out",
    };
    eprintln!(
        "navd-echo: {} solutions ({} missed) and {} status messages from {}; {why}",
        echo.solutions,
        echo.missed,
        echo.statuses,
        sol.service()
    );
    if end == End::Timeout {
        eprintln!(
            "navd-echo: nothing arrived for {} s (is navd running with prefix `{}`?)",
            cli.timeout.unwrap_or_default(),
            settings.prefix
        );
    }
    Ok(end != End::Timeout)
}

/// True when the error comes from writing to a closed pipe.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    navd::ipc::tool_logging::init(cli.verbose, tracing::Level::WARN);
    match run(&cli) {
        Ok(true) => std::process::ExitCode::SUCCESS,
        Ok(false) => std::process::ExitCode::FAILURE,
        // The reader of stdout went away (`navd-echo --csv - | head`): a normal end.
        Err(e) if is_broken_pipe(&e) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
