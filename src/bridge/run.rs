//! The bridge process: the Zenoh session, the iceoryx2 subscribers, the outputs, the inbound
//! GNSS thread, the bridge's own status and systemd's notifications.
//!
//! The main thread waits on the event services of `<prefix>/solution` and `<prefix>/status`
//! (an iceoryx2 WaitSet, at most 100 ms at a time so that it looks at its stop flag and its
//! timers), takes every message that has arrived and hands each to the outputs of its
//! topic, which put the decimated ones on Zenoh at once: the native outputs and, with `[ros2]
//! enabled`, the ROS 2 topics ([`super::ros2_out`]), whose node and publishers are announced
//! by liveliness tokens declared at start and undeclared at the stop. The inbound GNSS path,
//! when enabled, is a thread of its own ([`super::gnss_in`]).
//!
//! Every status period (`[bridge] status_period_s`) the bridge's counters go out as JSON on
//! `<key_prefix>/bridge/status` ([`BridgeStatus`]) and as systemd's `STATUS=` line; every
//! `log_period_s` they are logged. Losses are logged when they happen, at a limited rate.
//! systemd (`Type=notify`): `READY=1` once the session, the subscribers and the publishers
//! exist; `WATCHDOG=1` at half the watchdog period while the main loop turns (and the inbound
//! thread lives); `STOPPING=1` on SIGINT/SIGTERM.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use iceoryx2::prelude::{CallbackProgression, SignalHandlingMode, WaitSetBuilder, ipc};
use sd_notify::NotifyState;
use serde::Serialize;
use zenoh::Wait;

use super::BridgeError;
use super::config::{BridgeConfig, InboundEncoding};
use super::gnss_in::{self, GnssInCounters, GnssInParams, GnssInSnapshot, GpsAnchor};
use super::outbound::{InputTracker, NativeEncoder, Output, OutputCounters};
use super::ros2_out::{DiagnosticsEncoder, OdomAnchor, Ros2Graph, SolutionEncoder, SolutionTopic};
use crate::daemon::clock::monotonic_ns;
use crate::daemon::ratelog::LogLimiter;
use crate::ipc::abi::{NavSolution, NavStatus};
use crate::ipc::{NavdNode, SolutionSubscriber, StatusSubscriber};
use crate::ros2::msg::{DiagnosticArray, Imu, NavSatFix, Odometry};

/// The longest single wait of the main loop.
const WAIT_SLICE: Duration = Duration::from_millis(100);

/// The bridge's status (`<key_prefix>/bridge/status`, JSON).
#[derive(Debug, Serialize)]
pub struct BridgeStatus<'a> {
    /// `"navd-bridge-status/1"`.
    pub format: &'static str,
    /// Status messages before this one.
    pub seq: u64,
    /// Seconds since the bridge started.
    pub uptime_s: f64,
    /// The solutions from iceoryx2 (`null` when not subscribed).
    pub solution_in: Option<&'a InputTracker>,
    /// The status messages from iceoryx2 (`null` when not subscribed).
    pub status_in: Option<&'a InputTracker>,
    /// Every output.
    pub outputs: Vec<&'a OutputCounters>,
    /// Inbound GNSS (`null` when off).
    pub gnss_in: Option<GnssInSnapshot>,
    /// Puts of this status that failed.
    pub status_put_errors: u64,
}

fn zenoh_err(what: impl Into<String>) -> impl FnOnce(zenoh::Error) -> BridgeError {
    let what = what.into();
    move |e| BridgeError::Zenoh {
        what,
        message: e.to_string(),
    }
}

/// Sends a notification to systemd if it is listening.
fn notify(states: &[NotifyState]) {
    if std::env::var_os("NOTIFY_SOCKET").is_none() {
        return;
    }
    if let Err(e) = sd_notify::notify(states) {
        tracing::debug!("sd_notify: {e}");
    }
}

/// Opens the Zenoh session the configuration describes.
pub fn open_session(cfg: &BridgeConfig) -> Result<zenoh::Session, BridgeError> {
    let zc = cfg.zenoh_config().map_err(|(key, m)| BridgeError::Zenoh {
        what: key.to_owned(),
        message: m,
    })?;
    zenoh::open(zc).wait().map_err(zenoh_err(format!(
        "cannot open the session (mode {}, listen {:?}, connect {:?})",
        cfg.zenoh.mode.as_str(),
        cfg.listen(),
        cfg.zenoh.connect
    )))
}

/// The inbound GNSS thread with its stop flag.
struct Inbound {
    handle: std::thread::JoinHandle<Result<(), BridgeError>>,
    stop: Arc<AtomicBool>,
    counters: Arc<GnssInCounters>,
    key: String,
}

fn start_inbound(
    cfg: &BridgeConfig,
    session: &zenoh::Session,
    anchor: &Arc<Mutex<Option<GpsAnchor>>>,
) -> Result<Inbound, BridgeError> {
    let stop = Arc::new(AtomicBool::new(false));
    let ready = Arc::new(AtomicBool::new(false));
    let counters = Arc::new(GnssInCounters::default());
    let params = GnssInParams {
        key: cfg.gnss_in_key(),
        encoding: cfg.gnss_in.encoding,
        leap_seconds: cfg.ros2.leap_seconds,
        clock: cfg.gnss_in.clock,
        latency_s: cfg.gnss_in.latency_s,
        max_offset_s: cfg.gnss_in.max_offset_s,
    };
    let key = params.key.clone();
    let (ipc, session, anchor) = (cfg.ipc.clone(), session.clone(), Arc::clone(anchor));
    let (st, rd, ct) = (Arc::clone(&stop), Arc::clone(&ready), Arc::clone(&counters));
    let handle = std::thread::Builder::new()
        .name("gnss-in".into())
        .spawn(move || gnss_in::run(&ipc, &session, &params, &anchor, &ct, &st, &rd))
        .map_err(|e| BridgeError::Thread(format!("cannot start the inbound GNSS thread: {e}")))?;
    let start = Instant::now();
    while !ready.load(Ordering::Acquire) {
        if handle.is_finished() {
            return Err(match handle.join() {
                Ok(Err(e)) => e,
                Ok(Ok(())) => BridgeError::Thread("the inbound GNSS thread ended".into()),
                Err(_) => BridgeError::Thread("the inbound GNSS thread panicked".into()),
            });
        }
        if start.elapsed() > Duration::from_secs(10) {
            return Err(BridgeError::Thread(
                "the inbound GNSS thread did not start within 10 s".into(),
            ));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(Inbound {
        handle,
        stop,
        counters,
        key,
    })
}

/// Runs the bridge until `stop` is set (SIGINT/SIGTERM). `Err` when it cannot start, or when
/// iceoryx2 or the inbound thread fails while running.
pub fn run(cfg: &BridgeConfig, stop: &AtomicBool) -> Result<(), BridgeError> {
    let started = Instant::now();
    let session = open_session(cfg)?;
    tracing::info!(
        zid = %session.zid(),
        "Zenoh session open: {}",
        cfg.summary()
    );
    let kp = cfg.key_prefix().to_owned();
    let anchor: Arc<Mutex<Option<GpsAnchor>>> = Arc::default();
    let r = &cfg.ros2;
    let ros2_solution = r.enabled && (r.fix.enabled || r.odom.enabled || r.imu.enabled);
    let ros2_status = r.enabled && r.diagnostics.enabled;
    // gps_time stamping reads the solutions' GPS time.
    let need_solutions = cfg.solution.enabled
        || ros2_solution
        || (cfg.gnss_in.enabled && cfg.gnss_in.clock == super::config::InboundClock::GpsTime);
    let inbound_ros2 = cfg.gnss_in.enabled && cfg.gnss_in.encoding == InboundEncoding::Ros2;
    // The odometry's anchor first: a broken anchor file stops the start.
    let odom_anchor = (r.enabled && r.odom.enabled)
        .then(|| OdomAnchor::load(r))
        .transpose()?;

    let node = NavdNode::new(&cfg.ipc, "navd-bridge")?;
    let sol_sub = need_solutions
        .then(|| SolutionSubscriber::new(&node))
        .transpose()?;
    let status_sub = (cfg.status.enabled || ros2_status)
        .then(|| StatusSubscriber::new(&node))
        .transpose()?;

    let mut sol_out: Vec<Output<NavSolution>> = Vec::new();
    let mut status_out: Vec<Output<NavStatus>> = Vec::new();
    if cfg.solution.enabled {
        let key = format!("{kp}/solution");
        sol_out.push(
            Output::new(
                &session,
                Box::new(NativeEncoder::new(&key)),
                cfg.solution.every,
            )
            .map_err(zenoh_err(format!("cannot declare a publisher on `{key}`")))?,
        );
    }
    if cfg.status.enabled {
        let key = format!("{kp}/status");
        status_out.push(
            Output::new(
                &session,
                Box::new(NativeEncoder::new(&key)),
                cfg.status.every,
            )
            .map_err(zenoh_err(format!("cannot declare a publisher on `{key}`")))?,
        );
    }
    let mut graph = if r.enabled || inbound_ros2 {
        Some(Ros2Graph::new(&session, r)?)
    } else {
        None
    };
    if let Some(g) = graph.as_mut().filter(|_| r.enabled) {
        let frames = r.frames();
        let mut odom_anchor = odom_anchor;
        for (name, t, _) in r.topics() {
            if !t.enabled {
                continue;
            }
            let (token, key) = if name == "diagnostics" {
                let e = g.publisher::<DiagnosticArray>(t.topic())?;
                let (token, key) = (e.liveliness_token.clone(), e.key_expr.clone());
                let enc = DiagnosticsEncoder::new(e, r.hardware_id.clone());
                status_out.push(
                    Output::new(&session, Box::new(enc), t.every)
                        .map_err(zenoh_err(format!("cannot declare a publisher on `{key}`")))?,
                );
                (token, key)
            } else {
                let (e, topic) = match name {
                    "fix" => (g.publisher::<NavSatFix>(t.topic())?, SolutionTopic::Fix),
                    "imu" => (g.publisher::<Imu>(t.topic())?, SolutionTopic::Imu),
                    _ => (
                        g.publisher::<Odometry>(t.topic())?,
                        SolutionTopic::Odom(odom_anchor.take().ok_or_else(|| {
                            BridgeError::Thread("ROS 2: no odometry anchor".into())
                        })?),
                    ),
                };
                let (token, key) = (e.liveliness_token.clone(), e.key_expr.clone());
                let enc = SolutionEncoder::new(topic, e, frames.clone(), r.leap_seconds);
                sol_out.push(
                    Output::new(&session, Box::new(enc), t.every)
                        .map_err(zenoh_err(format!("cannot declare a publisher on `{key}`")))?,
                );
                (token, key)
            };
            tracing::info!(
                "ROS 2: {} every {} on `{key}`",
                r.fq_topic(t.topic()),
                t.every
            );
            g.declare(&session, token)?;
        }
    }
    if let Some(g) = graph.as_mut().filter(|_| inbound_ros2) {
        let (token, key) = g.subscription::<NavSatFix>(&cfg.gnss_in.topic)?;
        debug_assert_eq!(key, cfg.gnss_in_key());
        g.declare(&session, token)?;
    }
    if let Some(g) = &graph {
        tracing::info!(
            "ROS 2: node {} (domain {}, Zenoh id {}) announced by {} liveliness token(s)",
            g.node().fully_qualified_name(),
            r.domain_id,
            session.zid(),
            g.tokens().len()
        );
    }
    let status_key = format!("{kp}/bridge/status");
    let status_pub = if cfg.bridge.publish_status {
        Some(
            session
                .declare_publisher(status_key.clone())
                .congestion_control(zenoh::qos::CongestionControl::Drop)
                .encoding(zenoh::bytes::Encoding::APPLICATION_JSON)
                .wait()
                .map_err(zenoh_err(format!(
                    "cannot declare a publisher on `{status_key}`"
                )))?,
        )
    } else {
        None
    };
    let inbound = if cfg.gnss_in.enabled {
        Some(start_inbound(cfg, &session, &anchor)?)
    } else {
        None
    };

    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| BridgeError::Thread(format!("iceoryx2 WaitSet: {e:?}")))?;
    let mut guards = Vec::new();
    for l in [
        sol_sub.as_ref().and_then(|s| s.listener()),
        status_sub.as_ref().and_then(|s| s.listener()),
    ]
    .into_iter()
    .flatten()
    {
        guards.push(
            waitset
                .attach_notification(l)
                .map_err(|e| BridgeError::Thread(format!("iceoryx2 WaitSet: {e:?}")))?,
        );
    }

    let mut sol_in = InputTracker::default();
    let mut status_in = InputTracker::default();
    let mut gap_log = LogLimiter::new(3, 10.0);
    let mut status_log = LogLimiter::new(3, 10.0);
    let mut status_seq = 0u64;
    let mut status_put_errors = 0u64;
    let status_period = Duration::from_secs_f64(cfg.bridge.status_period_s);
    let log_period =
        (cfg.bridge.log_period_s > 0.0).then(|| Duration::from_secs_f64(cfg.bridge.log_period_s));
    let mut next_status = Instant::now();
    let mut next_log = log_period.map(|p| Instant::now() + p);
    let watchdog = sd_notify::watchdog_enabled().map(|w| w / 2);
    let mut last_wd = Instant::now();

    notify(&[NotifyState::Ready, NotifyState::Status("running")]);
    tracing::info!("navd-bridge running");
    let result = loop {
        if let Some(s) = &sol_sub {
            s.drain_notifications()?;
            while let Some(m) = s.try_receive()? {
                let now = monotonic_ns();
                let gap = sol_in.observe(m.seq);
                if gap > 0
                    && let Some(suppressed) = gap_log.allow(now)
                {
                    tracing::warn!(
                        suppressed,
                        "missed {gap} solution(s) before seq {} (the bridge fell behind: \
                         iceoryx2 dropped the oldest)",
                        m.seq
                    );
                }
                if let Some(a) = GpsAnchor::of(&m, now) {
                    *anchor.lock().unwrap_or_else(|p| p.into_inner()) = Some(a);
                }
                for o in &mut sol_out {
                    o.offer(&m, m.seq, now);
                }
            }
        }
        if let Some(s) = &status_sub {
            s.drain_notifications()?;
            while let Some(m) = s.try_receive()? {
                let now = monotonic_ns();
                let gap = status_in.observe(m.seq);
                if gap > 0
                    && let Some(suppressed) = gap_log.allow(now)
                {
                    tracing::warn!(
                        suppressed,
                        "missed {gap} status message(s) before seq {}",
                        m.seq
                    );
                }
                for o in &mut status_out {
                    o.offer(&m, m.seq, now);
                }
            }
        }
        if stop.load(Ordering::Relaxed) {
            break Ok(());
        }
        if let Some(i) = &inbound
            && i.handle.is_finished()
        {
            break Err(BridgeError::Thread(
                "the inbound GNSS thread stopped".into(),
            ));
        }
        let now = Instant::now();
        if now >= next_status {
            next_status = now + status_period;
            let gnss = inbound.as_ref().map(|i| i.counters.snapshot(&i.key));
            let st = BridgeStatus {
                format: "navd-bridge-status/1",
                seq: status_seq,
                uptime_s: started.elapsed().as_secs_f64(),
                solution_in: sol_sub.as_ref().map(|_| &sol_in),
                status_in: status_sub.as_ref().map(|_| &status_in),
                outputs: sol_out
                    .iter()
                    .map(|o| o.counters())
                    .chain(status_out.iter().map(|o| o.counters()))
                    .collect(),
                gnss_in: gnss,
                status_put_errors,
            };
            status_seq += 1;
            if let Some(p) = &status_pub {
                let json = serde_json::to_vec(&st).unwrap_or_default();
                if let Err(e) = p.put(json).wait() {
                    status_put_errors += 1;
                    if let Some(suppressed) = status_log.allow(monotonic_ns()) {
                        tracing::warn!(suppressed, "Zenoh put of `{status_key}` failed: {e}");
                    }
                }
            }
            let line = status_line(&st);
            notify(&[NotifyState::Status(&line)]);
            if let Some(t) = next_log
                && now >= t
            {
                next_log = log_period.map(|p| now + p);
                tracing::info!("{line}");
            }
        }
        if let Some(p) = watchdog
            && now.duration_since(last_wd) >= p
        {
            notify(&[NotifyState::Watchdog]);
            last_wd = now;
        }
        // Interrupted by a signal: the loop looks at the flag.
        if guards.is_empty() {
            std::thread::sleep(WAIT_SLICE);
        } else if let Err(e) = waitset
            .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, WAIT_SLICE)
        {
            break Err(BridgeError::Thread(format!("iceoryx2 WaitSet: {e:?}")));
        }
    };
    notify(&[NotifyState::Stopping]);
    drop(guards);
    if let Some(i) = inbound {
        i.stop.store(true, Ordering::Relaxed);
        match i.handle.join() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => tracing::error!("inbound GNSS: {e}"),
            Err(_) => tracing::error!("the inbound GNSS thread panicked"),
        }
    }
    let outs: Vec<String> = sol_out
        .iter()
        .map(|o| o.counters())
        .chain(status_out.iter().map(|o| o.counters()))
        .map(|c| {
            format!(
                "{} {} published {} put errors{}{}",
                output_name(c),
                c.published,
                c.put_errors,
                if c.not_encoded > 0 {
                    format!(" {} not encoded", c.not_encoded)
                } else {
                    String::new()
                },
                if c.stamped_by_bridge > 0 {
                    format!(" {} stamped by the bridge", c.stamped_by_bridge)
                } else {
                    String::new()
                }
            )
        })
        .collect();
    if let Some(g) = graph {
        g.undeclare();
    }
    tracing::info!(
        "navd-bridge stopping: solutions received {} missed {}, status received {} missed {}; {}",
        sol_in.received,
        sol_in.missed,
        status_in.received,
        status_in.missed,
        outs.join(", ")
    );
    if let Err(e) = session.close().wait() {
        tracing::debug!("Zenoh session close: {e}");
    }
    result
}

/// An output in the log: its key, or `ROS 2 <topic>`.
fn output_name(c: &OutputCounters) -> String {
    match &c.ros2_topic {
        Some(t) => format!("ROS 2 {t}"),
        None => c.key.clone(),
    }
}

/// The counters in one line (log, systemd `STATUS=`).
fn status_line(s: &BridgeStatus) -> String {
    let input = |name: &str, t: Option<&InputTracker>| match t {
        Some(t) => format!(
            "{name} in {} missed {} restarts {}",
            t.received, t.missed, t.restarts
        ),
        None => format!("{name} off"),
    };
    let mut line = format!(
        "{}; {}",
        input("solutions", s.solution_in),
        input("status", s.status_in)
    );
    for o in &s.outputs {
        line += &format!(
            "; {} published {} put errors {}",
            output_name(o),
            o.published,
            o.put_errors
        );
        if o.not_encoded > 0 {
            line += &format!(" not encoded {}", o.not_encoded);
        }
    }
    if let Some(g) = &s.gnss_in {
        line += &format!(
            "; gnss in {} forwarded {} rejected {} (at arrival {})",
            g.received, g.forwarded, g.rejected, g.stamped_at_arrival
        );
    }
    line
}
