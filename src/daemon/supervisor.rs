//! The main thread's work while the pipeline runs: signals, the 1 Hz status, systemd's
//! notifications and watchdog.
//!
//! - `SIGINT`/`SIGTERM`: stop. This thread wakes at the signal (a self-pipe ends its 20 ms
//!   sleep), and [`Pipeline::stop`](super::pipeline::Pipeline::stop) wakes the mechanization
//!   and aiding threads (parked until their next input, up to 100 ms while the IMU is lost);
//!   the ingest thread's source waits at most 20 ms. No output is left half-written (a
//!   solution is published whole or not at all).
//! - `SIGHUP`: reload what can change at run time (the caller's `reload` closure: the
//!   publishing decimation and the log level); everything else needs a restart, and the
//!   reload says which keys differ.
//! - systemd (`Type=notify`): `READY=1` once the pipeline runs (the services exist and every
//!   thread has started), `STATUS=` once per status period, `WATCHDOG=1` at half the watchdog
//!   interval but only while the mechanization thread is making progress and the IMU is not
//!   lost (a stalled pipeline or a silent IMU lets systemd's watchdog fire), `STOPPING=1` on
//!   shutdown. Without `NOTIFY_SOCKET` these are no-ops.

use std::io::Read;
use std::os::fd::AsRawFd;
use std::os::unix::net::UnixStream;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use sd_notify::NotifyState;

use crate::ipc::abi::NavStatus;

use super::pipeline::Pipeline;
use super::status::{StatusBuilder, status_line};
use crate::ipc::describe::percentiles_us;

/// Where the status goes (the iceoryx2 publisher; a collector in tests).
pub trait StatusSink {
    /// Publishes one status; false if it could not be sent.
    fn publish(&mut self, s: &NavStatus) -> bool;
}

/// Why the supervisor returned.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Exit {
    /// A signal asked to stop.
    Signal,
    /// The IMU source ended and everything was processed.
    InputEnded,
    /// A thread failed (the message says how).
    Failed(String),
}

/// Signal flags registered with the OS, and a self-pipe that wakes the main thread.
#[derive(Debug)]
pub struct Signals {
    term: Arc<AtomicBool>,
    hup: Arc<AtomicBool>,
    /// The read end of a socket pair the signal handler writes a byte to (after setting the
    /// flag), so that [`Signals::sleep`] ends at the signal rather than at its timeout.
    wake: UnixStream,
}

impl Signals {
    /// Registers SIGINT, SIGTERM and SIGHUP.
    pub fn register() -> std::io::Result<Self> {
        let term = Arc::new(AtomicBool::new(false));
        let hup = Arc::new(AtomicBool::new(false));
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(sig, term.clone())?;
        }
        signal_hook::flag::register(signal_hook::consts::SIGHUP, hup.clone())?;
        // Registered after the flags: a handler runs its actions in registration order, so
        // the flag is set when the sleeper wakes.
        let (wake, write) = UnixStream::pair()?;
        wake.set_nonblocking(true)?;
        for sig in [
            signal_hook::consts::SIGINT,
            signal_hook::consts::SIGTERM,
            signal_hook::consts::SIGHUP,
        ] {
            signal_hook::low_level::pipe::register(sig, write.try_clone()?)?;
        }
        Ok(Self { term, hup, wake })
    }

    /// Sleeps until one of the signals arrives or `timeout` passes (`poll` on the self-pipe:
    /// no busy waiting); consumes what the handler wrote.
    pub fn sleep(&self, timeout: Duration) {
        let mut fd = libc::pollfd {
            fd: self.wake.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        };
        let ms = timeout.as_millis().min(i32::MAX as u128) as i32;
        // SAFETY: `fd` is one valid pollfd for the duration of the call. EINTR or an error
        // only shortens the sleep (the caller loops).
        let ready = unsafe { libc::poll(&mut fd, 1, ms) };
        if ready > 0 {
            let mut buf = [0u8; 64];
            while matches!((&self.wake).read(&mut buf), Ok(n) if n > 0) {}
        }
    }
}

/// Sends a notification to systemd if it is listening; failures are logged once.
fn notify(states: &[NotifyState]) {
    if std::env::var_os("NOTIFY_SOCKET").is_none() {
        return;
    }
    if let Err(e) = sd_notify::notify(states) {
        tracing::debug!("sd_notify: {e}");
    }
}

/// What precedes the run's own-work percentiles (pop to publish,
/// [`percentiles_us`]) in the line navd logs when it stops; `navd-latency` reads them there.
pub const RUN_OWN_WORK_TAG: &str = "over the run: own work (pop to publish) ";

/// Runs until a signal, the end of the input or a failure; then stops the pipeline.
///
/// `reload` is called on SIGHUP. `period` is the status period.
pub fn supervise(
    pipeline: &mut Pipeline,
    status_sink: &mut dyn StatusSink,
    signals: &Signals,
    period: Duration,
    mut reload: impl FnMut(&Pipeline),
) -> Exit {
    let mut builder = StatusBuilder::new(pipeline.shared.imu_queue.capacity());
    notify(&[NotifyState::Ready, NotifyState::Status("running")]);
    tracing::info!("navd running");
    let watchdog = sd_notify::watchdog_enabled();
    let wd_period = watchdog.map(|w| w / 2);
    let mut last_wd = Instant::now();
    let mut wd_epochs = pipeline.shared.mech.epochs.get();
    let mut next_status = Instant::now() + period;
    let exit = loop {
        signals.sleep(Duration::from_millis(20));
        if signals.term.load(Ordering::Relaxed) {
            break Exit::Signal;
        }
        if signals.hup.swap(false, Ordering::Relaxed) {
            notify(&[
                NotifyState::Reloading,
                NotifyState::monotonic_usec_now().unwrap_or(NotifyState::Status("reloading")),
            ]);
            reload(pipeline);
            notify(&[NotifyState::Ready]);
        }
        if let Some((thread, message)) = pipeline.failure() {
            break Exit::Failed(format!("{thread}: {message}"));
        }
        if pipeline.finished() {
            break Exit::InputEnded;
        }
        if let Some(p) = wd_period
            && last_wd.elapsed() >= p
        {
            let epochs = pipeline.shared.mech.epochs.get();
            let lost = pipeline.shared.imu_lost.load(Ordering::Relaxed);
            if epochs > wd_epochs && !lost {
                notify(&[NotifyState::Watchdog]);
            } else {
                tracing::warn!(
                    lost,
                    "no progress in the mechanization thread: watchdog not fed"
                );
            }
            wd_epochs = epochs;
            last_wd = Instant::now();
        }
        if Instant::now() >= next_status {
            next_status += period;
            let s = builder.build(pipeline);
            if !status_sink.publish(&s) {
                tracing::debug!("status not published");
            }
            let line = status_line(&s);
            notify(&[NotifyState::Status(&line)]);
            tracing::debug!("{line}");
        }
    };
    notify(&[NotifyState::Stopping]);
    tracing::info!(?exit, "stopping");
    let t = Instant::now();
    pipeline.stop();
    // The last status, with the final counters and the last whole period's rates (the
    // period the stop cut short is too short to count a 1 Hz receiver in).
    let s = builder.build_final(pipeline);
    status_sink.publish(&s);
    tracing::info!(
        stop_ms = t.elapsed().as_secs_f64() * 1e3,
        "stopped: {}",
        status_line(&s)
    );
    tracing::info!(
        "{RUN_OWN_WORK_TAG}{}; IMU arrival to publish {}",
        percentiles_us(&pipeline.mech_latency.run_total()),
        percentiles_us(&pipeline.arrival_latency.run_total())
    );
    exit
}
