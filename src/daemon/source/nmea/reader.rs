//! The NMEA reader thread: blocking reads of the input (with `poll` timeouts so that it sees
//! shutdown and quiet periods), lines stamped on receipt with `CLOCK_MONOTONIC`, parsed by
//! [`NmeaStream`], fixes sent through a bounded channel to the aiding thread.

use std::fs::File;
use std::io::Read;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use crossbeam_channel::{Sender, TrySendError};

use super::device::{self, DeviceKind, Ready};
use crate::daemon::clock::{monotonic_ns, ns_to_s};
use crate::daemon::source::GpsTime;
use crate::formats::LineError;
use crate::formats::gnss::fix::check;
use crate::formats::gnss::nmea::stream::{NmeaStream, StreamEvent};
use crate::measurements::Aid;

/// Longest line kept (bytes); NMEA sentences are at most 82 characters. A longer line is
/// malformed.
pub const MAX_LINE: usize = 1024;

/// Longest wait in one `poll` (ms): how quickly the thread sees a shutdown request.
const POLL_MS: i32 = 100;

/// Wait before reopening a serial device that went away (ms).
const REOPEN_MS: u64 = 1000;

/// Malformed sentences logged: the first this many, then every [`LOG_EVERY`]th.
const LOG_FIRST: u64 = 10;
const LOG_EVERY: u64 = 1000;

/// A live fix and the receiver's GPS time of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveFix {
    /// The fix, times on `CLOCK_MONOTONIC`.
    pub aid: Aid,
    /// The receiver's GPS time of the fix (unknown before the first date).
    pub gps: GpsTime,
}

/// Counters and state shared between the reader thread and the source.
#[derive(Debug, Default)]
pub struct Shared {
    /// Ask the thread to stop.
    pub stop: AtomicBool,
    /// Lines received.
    pub lines: AtomicU64,
    /// Fixes sent to the aiding thread.
    pub fixes: AtomicU64,
    /// Malformed lines (framing, checksum, parse errors, fixes failing the validity check).
    pub malformed: AtomicU64,
    /// Fixes dropped because the channel was full.
    pub dropped: AtomicU64,
    /// Epochs the receiver marks as unusable.
    pub no_solution: AtomicU64,
    /// Sentences not used (other types, duplicates, late sentences of a closed epoch).
    pub ignored: AtomicU64,
    /// Why the thread gave up, if it did.
    pub failure: Mutex<Option<String>>,
}

/// What the thread needs besides the input.
#[derive(Debug)]
pub struct Context {
    /// For messages.
    pub name: String,
    /// The input path (to reopen a serial device).
    pub path: PathBuf,
    /// termios speed constant.
    pub speed: libc::speed_t,
    /// Subtracted from the first sentence's receipt time (s).
    pub latency_s: f64,
    /// Quiet time after which an open epoch is handed out (ns).
    pub gap_ns: i64,
    /// The parser.
    pub stream: NmeaStream,
    /// To the aiding thread.
    pub tx: Sender<LiveFix>,
    /// Shared counters.
    pub shared: Arc<Shared>,
}

impl Context {
    fn malformed(&self, line: u64, reason: &LineError) {
        let n = self.shared.malformed.fetch_add(1, Ordering::Relaxed) + 1;
        if n <= LOG_FIRST || n % LOG_EVERY == 0 {
            tracing::warn!(
                "{}: line {line}: malformed NMEA ({n} so far): {reason}",
                self.name
            );
        }
    }

    /// Sends every finished fix and reports every malformed line.
    fn drain(&mut self) {
        while let Some(ev) = self.stream.next_event() {
            match ev {
                StreamEvent::Bad { line, reason } => self.malformed(line, &reason),
                StreamEvent::Fix(f) => {
                    let fix = f.to_fix(f.receipt.first_s - self.latency_s, f.receipt.last_s);
                    if let Err(why) = check(&fix) {
                        self.malformed(f.line, &LineError::InvalidFix(why));
                        continue;
                    }
                    let gps = f.gps.map_or(GpsTime::UNKNOWN, |g| GpsTime {
                        week: i32::try_from(g.week).unwrap_or(-1),
                        tow_s: g.sow,
                    });
                    let msg = LiveFix {
                        aid: Aid::Gnss(fix),
                        gps,
                    };
                    match self.tx.try_send(msg) {
                        Ok(()) => {
                            self.shared.fixes.fetch_add(1, Ordering::Relaxed);
                        }
                        Err(TrySendError::Full(_)) => {
                            self.shared.dropped.fetch_add(1, Ordering::Relaxed);
                        }
                        Err(TrySendError::Disconnected(_)) => {}
                    }
                }
            }
        }
        let s = self.stream.stats();
        self.shared
            .no_solution
            .store(s.no_solution + s.without_position, Ordering::Relaxed);
        self.shared
            .ignored
            .store(s.ignored_sentences, Ordering::Relaxed);
    }

    fn stopping(&self) -> bool {
        self.shared.stop.load(Ordering::Relaxed)
    }

    fn fail(&self, message: String) {
        tracing::error!("{}: {message}", self.name);
        if let Ok(mut f) = self.shared.failure.lock() {
            *f = Some(message);
        }
    }

    /// Reopens a serial device that went away, until it is back or the thread is stopped.
    fn reopen(&self) -> Option<File> {
        loop {
            if self.stopping() {
                return None;
            }
            std::thread::sleep(std::time::Duration::from_millis(REOPEN_MS));
            match device::open(&self.path, self.speed) {
                Ok((f, _)) => {
                    tracing::info!("{}: reopened", self.name);
                    return Some(f);
                }
                Err(e) => tracing::debug!("{}: cannot reopen yet: {e}", self.name),
            }
        }
    }
}

/// Splits received bytes into lines and feeds them to the parser.
#[derive(Debug)]
struct LineBuf {
    line: Vec<u8>,
    /// The current line is too long and is being discarded up to its end.
    overflow: bool,
}

impl LineBuf {
    fn feed(&mut self, bytes: &[u8], rx_s: f64, cx: &mut Context) {
        for chunk in bytes.split_inclusive(|&b| b == b'\n') {
            let complete = chunk.last() == Some(&b'\n');
            if !self.overflow {
                if self.line.len() + chunk.len() > MAX_LINE {
                    self.overflow = true;
                    self.line.clear();
                } else {
                    self.line.extend_from_slice(chunk);
                }
            }
            if complete {
                cx.shared.lines.fetch_add(1, Ordering::Relaxed);
                if self.overflow {
                    // Counted as a line of the stream so that line numbers stay right.
                    cx.stream.push_line(b"", rx_s);
                    let n = cx.stream.lines();
                    cx.malformed(
                        n,
                        &LineError::Nmea(format!("line longer than {MAX_LINE} bytes")),
                    );
                    self.overflow = false;
                } else {
                    cx.stream.push_line(&self.line, rx_s);
                }
                self.line.clear();
            }
        }
    }
}

/// Why reading stopped.
enum Gone {
    /// End of file, or the writer of a pipe closed it.
    End,
    /// An error.
    Failed(String),
}

/// The thread's body: reads `input` of `kind` until stopped, the end of the input, or an
/// error on an input that cannot be reopened.
pub fn run(mut input: File, kind: DeviceKind, mut cx: Context) {
    let mut buf = [0u8; 4096];
    let mut lines = LineBuf {
        line: Vec::with_capacity(MAX_LINE),
        overflow: false,
    };
    let mut last_line_ns = monotonic_ns();
    loop {
        if cx.stopping() {
            return;
        }
        let timeout_ms = if cx.stream.has_open_epoch() {
            let left = last_line_ns + cx.gap_ns - monotonic_ns();
            (left.max(0) / 1_000_000 + 1).min(i64::from(POLL_MS)) as i32
        } else {
            POLL_MS
        };
        let gone = match device::wait_readable(&input, timeout_ms) {
            Ok(Ready::Timeout) => None,
            Ok(Ready::HangUp) => Some(Gone::End),
            Ok(Ready::Readable) => match input.read(&mut buf) {
                Ok(0) => Some(Gone::End),
                Ok(n) => {
                    let rx = monotonic_ns();
                    lines.feed(&buf[..n], ns_to_s(rx), &mut cx);
                    last_line_ns = rx;
                    cx.drain();
                    None
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::Interrupted
                    ) =>
                {
                    None
                }
                Err(e) => Some(Gone::Failed(format!("read failed: {e}"))),
            },
            Err(e) => Some(Gone::Failed(format!("poll failed: {e}"))),
        };
        if cx.stream.has_open_epoch() && monotonic_ns() - last_line_ns >= cx.gap_ns {
            cx.stream.close_epoch();
            cx.drain();
        }
        let Some(gone) = gone else { continue };
        if kind.reopens() {
            let why = match gone {
                Gone::End => "the device hung up".to_owned(),
                Gone::Failed(m) => m,
            };
            tracing::warn!("{}: {why}; reopening", cx.name);
            cx.stream.close_epoch();
            cx.drain();
            match cx.reopen() {
                Some(f) => input = f,
                None => return,
            }
        } else if let Gone::Failed(why) = gone {
            cx.fail(why);
            return;
        } else {
            // The end of a file or of a pipe's writer: hand out the last epoch and end.
            if !lines.line.is_empty() && !lines.overflow {
                let rx_s = ns_to_s(monotonic_ns());
                cx.stream.push_line(&lines.line, rx_s);
            }
            cx.stream.finish();
            cx.drain();
            tracing::info!("{}: end of input", cx.name);
            return;
        }
    }
}
