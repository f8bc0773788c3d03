//! Live GNSS from NMEA 0183 on a serial device, a FIFO, standard input or a file.
//!
//! A small dedicated thread does the blocking reads (see [`reader`]); it stamps each line on
//! receipt with `CLOCK_MONOTONIC`, parses it with the line-by-line
//! [`NmeaStream`](crate::formats::gnss::nmea::stream::NmeaStream) (the file reader's framing,
//! checksum, epoch grouping, sigma and date rules) and sends each fix through a bounded
//! channel; [`NmeaSource::poll`] only drains that channel, so it never blocks the aiding
//! thread. A full channel drops the fix and counts it.
//!
//! **Times** (`CLOCK_MONOTONIC` seconds, the daemon's live clock domain):
//! - measurement time `t` = receipt of the epoch's first sentence minus `latency_s` (the
//!   receiver's computation and transmission delay before that sentence's end: set it for
//!   your receiver and baud rate; the default 0 stamps the fix late by that delay);
//! - arrival time `t_arrival` = receipt of the epoch's last sentence.
//!
//! An epoch is complete when a sentence of the next epoch arrives, or when the input has
//! been quiet for `epoch_gap_ms` (default 150 ms: longer than one 82-character sentence
//! takes at 9600 baud, shorter than the pause between 1 Hz bursts). The receiver's GPS time
//! of each fix (UTC + leap seconds, from the RMC date) is kept beside it
//! ([`NmeaSource::last_gps`]); the measurement time does not depend on it.
//!
//! **Inputs.** `device` is a path or `-` (standard input):
//! - a terminal (serial port, USB receiver): raw mode, 8N1, no flow control, `baud` (default
//!   9600); if it fails (unplugged) it is reopened every second;
//! - a FIFO: opened read-write, so a producer may close and reopen it;
//! - standard input or a regular file: read to the end; the source then ends.
//!
//! Malformed sentences never stop the source: they are counted and logged (the first 10, then
//! every 1000th). Fixes failing the file reader's validity check are counted the same way.

mod device;
pub mod reader;

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::thread::JoinHandle;

use crossbeam_channel::{Receiver, TryRecvError, bounded};
use serde::Deserialize;

use self::reader::{Context, LiveFix, Shared};
use super::{AidSource, GpsTime, MAX_QUEUE_CAPACITY, SourceError};
use crate::formats::gnss::nmea::stream::NmeaStream;
use crate::formats::gnss::{DEFAULT_LEAP_SECONDS, NaiveDate};
use crate::formats::{GnssReadOptions, NmeaOptions};
use crate::measurements::Aid;

pub use self::device::DeviceKind;

/// NMEA conventions (`[gnss.nmea]`), shared by the live source and NMEA replays. Every key is
/// optional.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NmeaSettings {
    /// User equivalent range error (m, one sigma), scaled by HDOP without GST. Default 3.
    pub uere_m: f64,
    /// Assumed VDOP / HDOP for the down sigma without GST. Default 1.5.
    pub vertical_dop_ratio: f64,
    /// Sigma of the `v_D = 0` that goes with an RMC/VTG velocity (m/s). Default 100.
    pub sigma_vd_mps: f64,
    /// UTC date (`YYYY-MM-DD`) of the first epoch for logs without RMC. Default none.
    pub date: Option<String>,
}

impl Default for NmeaSettings {
    fn default() -> Self {
        let d = NmeaOptions::default();
        Self {
            uere_m: d.uere_m,
            vertical_dop_ratio: d.vertical_dop_ratio,
            sigma_vd_mps: d.sigma_vd_mps,
            date: None,
        }
    }
}

impl NmeaSettings {
    /// The reader's options; an error names the bad key.
    pub fn options(&self) -> Result<NmeaOptions, String> {
        let date = match &self.date {
            None => None,
            Some(s) => Some(
                NaiveDate::parse_from_str(s, "%Y-%m-%d")
                    .map_err(|e| format!("nmea.date `{s}`: {e} (expected YYYY-MM-DD)"))?,
            ),
        };
        for (k, v) in [
            ("uere_m", self.uere_m),
            ("vertical_dop_ratio", self.vertical_dop_ratio),
            ("sigma_vd_mps", self.sigma_vd_mps),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("nmea.{k} = {v} must be > 0"));
            }
        }
        Ok(NmeaOptions {
            uere_m: self.uere_m,
            vertical_dop_ratio: self.vertical_dop_ratio,
            sigma_vd_mps: self.sigma_vd_mps,
            date,
        })
    }
}

/// Default baud rate.
pub const DEFAULT_BAUD: u32 = 9600;
/// Default quiet time that completes an epoch (ms).
pub const DEFAULT_EPOCH_GAP_MS: u64 = 150;
/// Default capacity of the channel from the reader thread (fixes).
pub const DEFAULT_NMEA_QUEUE: usize = 16;

fn default_baud() -> u32 {
    DEFAULT_BAUD
}
fn default_gap() -> u64 {
    DEFAULT_EPOCH_GAP_MS
}
fn default_queue() -> usize {
    DEFAULT_NMEA_QUEUE
}
fn default_leap() -> i32 {
    DEFAULT_LEAP_SECONDS
}
fn default_sigma_pos() -> [f64; 3] {
    GnssReadOptions::default().default_sigma_pos_n_m
}
fn default_sigma_vel() -> [f64; 3] {
    GnssReadOptions::default().default_sigma_v_n_mps
}

/// `[gnss]` with `source = "nmea"`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NmeaSourceConfig {
    /// Serial device, FIFO or file path, or `-` for standard input (required).
    pub device: PathBuf,
    /// Baud rate of a serial device (standard rates 1200 to 921600). Default 9600.
    #[serde(default = "default_baud")]
    pub baud: u32,
    /// Subtracted from the receipt of an epoch's first sentence (s), >= 0. Default 0.
    #[serde(default)]
    pub latency_s: f64,
    /// Quiet time after which an open epoch is complete (ms). Default 150.
    #[serde(default = "default_gap")]
    pub epoch_gap_ms: u64,
    /// Capacity of the channel from the reader thread (fixes), at most
    /// [`MAX_QUEUE_CAPACITY`] (0 counts as 1). Default 16.
    #[serde(default = "default_queue")]
    pub queue_capacity: usize,
    /// GPS minus UTC (s), for the GPS time beside each fix. Default 18.
    #[serde(default = "default_leap")]
    pub leap_seconds: i32,
    /// N, E, D position sigmas without GST or HDOP (m). Default [2.5, 2.5, 5].
    #[serde(default = "default_sigma_pos")]
    pub default_sigma_pos_n_m: [f64; 3],
    /// N, E velocity sigmas (the D one is `nmea.sigma_vd_mps`) (m/s). Default [0.1, 0.1, 0.2].
    #[serde(default = "default_sigma_vel")]
    pub default_sigma_v_n_mps: [f64; 3],
    /// NMEA conventions (`[gnss.nmea]`).
    #[serde(default)]
    pub nmea: NmeaSettings,
}

impl NmeaSourceConfig {
    /// A configuration reading `device` with every default.
    pub fn new(device: impl Into<PathBuf>) -> Self {
        Self {
            device: device.into(),
            baud: DEFAULT_BAUD,
            latency_s: 0.0,
            epoch_gap_ms: DEFAULT_EPOCH_GAP_MS,
            queue_capacity: DEFAULT_NMEA_QUEUE,
            leap_seconds: DEFAULT_LEAP_SECONDS,
            default_sigma_pos_n_m: default_sigma_pos(),
            default_sigma_v_n_mps: default_sigma_vel(),
            nmea: NmeaSettings::default(),
        }
    }

    /// The source (call in the aiding thread): opens the input and starts the reader thread.
    pub fn build(&self) -> Result<Box<dyn AidSource>, SourceError> {
        Ok(Box::new(NmeaSource::new(self)?))
    }

    /// Checks every value without opening the input (what [`NmeaSource::new`] checks first)
    /// and returns the parser's options; the error names the bad key.
    pub fn check(&self) -> Result<GnssReadOptions, String> {
        self.checked().map(|(_, opts)| opts)
    }

    fn checked(&self) -> Result<(libc::speed_t, GnssReadOptions), String> {
        let speed = device::speed_of(self.baud)
            .ok_or_else(|| format!("baud {} is not a standard rate", self.baud))?;
        if !(self.latency_s.is_finite() && self.latency_s >= 0.0) {
            return Err("latency_s must be >= 0".into());
        }
        if self.queue_capacity > MAX_QUEUE_CAPACITY {
            return Err(format!(
                "queue_capacity {} exceeds {MAX_QUEUE_CAPACITY}",
                self.queue_capacity
            ));
        }
        let opts = GnssReadOptions {
            leap_seconds: self.leap_seconds,
            default_sigma_pos_n_m: self.default_sigma_pos_n_m,
            default_sigma_v_n_mps: self.default_sigma_v_n_mps,
            nmea: self.nmea.options()?,
            ..GnssReadOptions::default()
        };
        Ok((speed, opts))
    }
}

/// Counters of an [`NmeaSource`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NmeaStats {
    /// Lines received.
    pub lines: u64,
    /// Fixes sent by the reader thread.
    pub fixes: u64,
    /// Malformed lines and invalid fixes.
    pub malformed: u64,
    /// Fixes dropped because the channel was full.
    pub dropped: u64,
    /// Epochs without a usable solution (marked invalid, or without GGA).
    pub no_solution: u64,
    /// Sentences not used.
    pub ignored_sentences: u64,
}

/// The live NMEA source; see the module documentation.
#[derive(Debug)]
pub struct NmeaSource {
    rx: Receiver<LiveFix>,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    name: String,
    kind: DeviceKind,
    disconnected: bool,
    /// Measurement time and GPS time of the last fix handed out.
    last_gps: Option<(f64, GpsTime)>,
}

fn io_err(name: &str, message: String) -> SourceError {
    SourceError::Io {
        source_name: name.to_owned(),
        message,
    }
}

impl NmeaSource {
    /// Opens the input of `cfg` and starts its reader thread.
    pub fn new(cfg: &NmeaSourceConfig) -> Result<Self, SourceError> {
        let name = format!("gnss nmea {}", cfg.device.display());
        let (speed, opts) = cfg.checked().map_err(|m| io_err(&name, m))?;
        let (input, kind) =
            device::open(&cfg.device, speed).map_err(|e| io_err(&name, format!("open: {e}")))?;
        let (tx, rx) = bounded(cfg.queue_capacity.max(1));
        let shared = Arc::new(Shared::default());
        let cx = Context {
            name: name.clone(),
            path: cfg.device.clone(),
            speed,
            latency_s: cfg.latency_s,
            gap_ns: i64::try_from(cfg.epoch_gap_ms.saturating_mul(1_000_000)).unwrap_or(i64::MAX),
            stream: NmeaStream::new(&opts),
            tx,
            shared: Arc::clone(&shared),
        };
        let thread = std::thread::Builder::new()
            .name("navd-nmea".into())
            .spawn(move || reader::run(input, kind, cx))
            .map_err(|e| io_err(&name, format!("cannot start the reader thread: {e}")))?;
        tracing::info!(source = %name, ?kind, baud = cfg.baud, "NMEA input open");
        Ok(Self {
            rx,
            shared,
            thread: Some(thread),
            name,
            kind,
            disconnected: false,
            last_gps: None,
        })
    }

    /// What the input is.
    pub fn kind(&self) -> DeviceKind {
        self.kind
    }

    /// Counters.
    pub fn stats(&self) -> NmeaStats {
        let s = &self.shared;
        let l = |a: &std::sync::atomic::AtomicU64| a.load(Ordering::Relaxed);
        NmeaStats {
            lines: l(&s.lines),
            fixes: l(&s.fixes),
            malformed: l(&s.malformed),
            dropped: l(&s.dropped),
            no_solution: l(&s.no_solution),
            ignored_sentences: l(&s.ignored),
        }
    }

    /// The measurement time (s, `CLOCK_MONOTONIC`) and the receiver's GPS time of the last
    /// fix handed out: the pair relates the two clocks.
    pub fn last_gps(&self) -> Option<(f64, GpsTime)> {
        self.last_gps
    }
}

impl AidSource for NmeaSource {
    fn poll(&mut self, _t: f64, out: &mut Vec<Aid>) -> Result<(), SourceError> {
        loop {
            match self.rx.try_recv() {
                Ok(f) => {
                    self.last_gps = Some((f.aid.t(), f.gps));
                    out.push(f.aid);
                }
                Err(TryRecvError::Empty) => return Ok(()),
                Err(TryRecvError::Disconnected) => {
                    self.disconnected = true;
                    let failure = self.shared.failure.lock().ok().and_then(|mut f| f.take());
                    return match failure {
                        Some(m) => Err(io_err(&self.name, m)),
                        None => Ok(()),
                    };
                }
            }
        }
    }

    fn describe(&self) -> String {
        self.name.clone()
    }

    fn ended(&self) -> bool {
        self.disconnected
    }
}

impl Drop for NmeaSource {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            // The thread polls with a short timeout; a blocked reopen sleep ends within 1 s.
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_refuses_bad_values_without_opening_and_new_refuses_a_huge_queue() {
        let c: NmeaSourceConfig = toml::from_str("device = \"/nonexistent\"").unwrap();
        assert!(c.check().is_ok());
        for (text, key) in [
            ("baud = 12345", "baud"),
            ("latency_s = -1.0", "latency_s"),
            ("queue_capacity = 1000000000000000000", "queue_capacity"),
        ] {
            let c: NmeaSourceConfig =
                toml::from_str(&format!("device = \"/nonexistent\"\n{text}")).unwrap();
            let e = c.check().unwrap_err();
            assert!(e.contains(key), "{text}: {e}");
        }
        // The source_configs fuzz input: with an input that opens, `bounded(10^18)` was a
        // capacity-overflow panic; the source is now refused before the input is opened.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("log.nmea");
        std::fs::write(&path, b"").unwrap();
        let mut c = NmeaSourceConfig::new(&path);
        c.queue_capacity = 1 << 60;
        let Err(e) = NmeaSource::new(&c) else {
            panic!("a huge queue was accepted");
        };
        let e = e.to_string();
        assert!(e.contains("queue_capacity"), "{e}");
    }
}
