//! The replayed aiding files: GNSS (any format [`GnssReader`] reads) and `--aid` CSV files,
//! handed out by arrival time, not paced.
//!
//! **Order.** `navd-replay` concatenates the GNSS fixes (file order) and then each aiding file
//! (in the order given), sorts them with the stable [`sort_by_arrival`], and hands each to
//! the filter before the first IMU epoch at or after its arrival. This source yields the same
//! sequence by merging the streams: each stream is in arrival order (the GNSS file is checked
//! once when the source is built and streamed with one record read ahead when it is in order,
//! else read whole and sorted; aiding files are small and read whole), and the merge takes the
//! earliest arrival, ties going to the earlier stream. A stable sort of the concatenation
//! orders by (arrival, stream, position in the stream), which is exactly that merge.
//!
//! The check when building also reports a malformed GNSS line up front (file, line, reason),
//! as `navd-replay` does; with `lenient` such lines are skipped and counted.

use std::fs::File;
use std::io::BufReader;
use std::path::PathBuf;

use serde::Deserialize;

use super::super::nmea::NmeaSettings;
use super::super::{AidSource, SourceError};
use crate::formats::aiding::read_aids;
use crate::formats::gnss::DEFAULT_LEAP_SECONDS;
use crate::formats::{GnssFormatChoice, GnssReadOptions, GnssReader};
use crate::measurements::Aid;
use crate::replay::aided::sort_by_arrival;

/// `[gnss]` with `source = "replay"`: a GNSS file and/or `--aid` files. Every key is optional.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReplayAidConfig {
    /// GNSS file (`gnss.csv`, KF-GINS text, RTKLIB `.pos`, NMEA log); default none.
    pub file: Option<PathBuf>,
    /// `"auto"` (default), `"csv"`, `"kfgins"`, `"rtklib"` or `"nmea"`.
    pub format: String,
    /// Receiver latency for formats without an arrival time (s): `t_arrival = t + latency_s`.
    /// Default 0.
    pub latency_s: f64,
    /// Added to every GNSS time (s), receiver clock to IMU clock. Default 0.
    pub time_offset_s: f64,
    /// GPS minus UTC (s) for UTC-stamped formats. Default 18.
    pub leap_seconds: i32,
    /// GPS week that RTKLIB/NMEA times count from; default the week of the first fix.
    pub reference_week: Option<i64>,
    /// N, E, D position sigmas for fixes whose file gives none (m). Default [2.5, 2.5, 5].
    pub default_sigma_pos_n_m: [f64; 3],
    /// N, E, D velocity sigmas for velocities whose file gives none (m/s). Default
    /// [0.1, 0.1, 0.2].
    pub default_sigma_v_n_mps: [f64; 3],
    /// NMEA settings (`[gnss.nmea]`).
    pub nmea: NmeaSettings,
    /// Altitude and heading CSV files (`navd-replay --aid`), in order. Default none.
    pub aid_files: Vec<PathBuf>,
    /// Skip and count malformed GNSS lines instead of stopping (default false; aiding files
    /// are always strict, as in `navd-replay`).
    pub lenient: bool,
}

impl Default for ReplayAidConfig {
    fn default() -> Self {
        let d = GnssReadOptions::default();
        Self {
            file: None,
            format: "auto".to_owned(),
            latency_s: d.latency_s,
            time_offset_s: d.time_offset_s,
            leap_seconds: DEFAULT_LEAP_SECONDS,
            reference_week: d.reference_week,
            default_sigma_pos_n_m: d.default_sigma_pos_n_m,
            default_sigma_v_n_mps: d.default_sigma_v_n_mps,
            nmea: NmeaSettings::default(),
            aid_files: Vec::new(),
            lenient: false,
        }
    }
}

impl ReplayAidConfig {
    /// The GNSS reader options.
    pub fn read_options(&self) -> Result<GnssReadOptions, String> {
        let format: GnssFormatChoice = self.format.parse()?;
        Ok(GnssReadOptions {
            format,
            latency_s: self.latency_s,
            time_offset_s: self.time_offset_s,
            leap_seconds: self.leap_seconds,
            reference_week: self.reference_week,
            default_sigma_pos_n_m: self.default_sigma_pos_n_m,
            default_sigma_v_n_mps: self.default_sigma_v_n_mps,
            nmea: self.nmea.options()?,
            lenient: self.lenient,
        })
    }

    /// The source (call in the aiding thread). Reads the aiding files and checks the GNSS file.
    pub fn build(&self) -> Result<Box<dyn AidSource>, SourceError> {
        Ok(Box::new(ReplayAidSource::new(self)?))
    }
}

#[derive(Debug)]
enum Rest {
    Reader(Box<GnssReader<BufReader<File>>>),
    Sorted(std::vec::IntoIter<Aid>),
    Done,
}

/// One input in arrival order with its next measurement read ahead.
#[derive(Debug)]
struct Stream {
    head: Option<Aid>,
    rest: Rest,
}

impl Stream {
    fn sorted(aids: Vec<Aid>) -> Self {
        let mut s = Self {
            head: None,
            rest: Rest::Sorted(aids.into_iter()),
        };
        s.advance().expect("a vector cannot fail");
        s
    }

    fn advance(&mut self) -> Result<(), SourceError> {
        self.head = match &mut self.rest {
            Rest::Reader(r) => match r.next() {
                Some(Ok(rec)) => Some(Aid::Gnss(rec.fix)),
                Some(Err(e)) => {
                    self.rest = Rest::Done;
                    return Err(e.into());
                }
                None => None,
            },
            Rest::Sorted(it) => it.next(),
            Rest::Done => None,
        };
        if self.head.is_none() {
            self.rest = Rest::Done;
        }
        Ok(())
    }
}

/// The replayed aiding measurements; see the module documentation.
#[derive(Debug)]
pub struct ReplayAidSource {
    streams: Vec<Stream>,
    name: String,
    delivered: u64,
    gnss_skipped_lines: u64,
}

fn io_err(name: &str, message: String) -> SourceError {
    SourceError::Io {
        source_name: name.to_owned(),
        message,
    }
}

impl ReplayAidSource {
    /// The source for `cfg`.
    pub fn new(cfg: &ReplayAidConfig) -> Result<Self, SourceError> {
        let mut parts = Vec::new();
        let mut streams = Vec::new();
        let mut gnss_skipped_lines = 0;
        if let Some(path) = &cfg.file {
            let name = format!("gnss replay {}", path.display());
            let opts = cfg.read_options().map_err(|m| io_err(&name, m))?;
            // First pass: every line checked, the arrival order verified.
            let mut reader = GnssReader::open(path, &opts)?;
            let mut in_order = true;
            let mut last = f64::NEG_INFINITY;
            for rec in reader.by_ref() {
                let a = rec?.fix.t_arrival;
                in_order &= a.total_cmp(&last).is_ge();
                last = a;
            }
            gnss_skipped_lines = reader.skipped().count();
            let stream = if in_order {
                let mut s = Stream {
                    head: None,
                    rest: Rest::Reader(Box::new(GnssReader::open(path, &opts)?)),
                };
                s.advance()?;
                s
            } else {
                tracing::info!(
                    file = %path.display(),
                    "GNSS fixes are not in arrival order: read whole and sorted"
                );
                let mut aids = Vec::new();
                for rec in GnssReader::open(path, &opts)? {
                    aids.push(Aid::Gnss(rec?.fix));
                }
                sort_by_arrival(&mut aids);
                Stream::sorted(aids)
            };
            streams.push(stream);
            parts.push(path.display().to_string());
        }
        for path in &cfg.aid_files {
            let mut aids = read_aids(path)?;
            sort_by_arrival(&mut aids);
            streams.push(Stream::sorted(aids));
            parts.push(path.display().to_string());
        }
        Ok(Self {
            streams,
            name: format!("aid replay {}", parts.join(" + ")),
            delivered: 0,
            gnss_skipped_lines,
        })
    }

    /// Measurements handed out.
    pub fn delivered(&self) -> u64 {
        self.delivered
    }

    /// Malformed GNSS lines skipped (lenient mode).
    pub fn gnss_skipped_lines(&self) -> u64 {
        self.gnss_skipped_lines
    }
}

impl AidSource for ReplayAidSource {
    fn poll(&mut self, t: f64, out: &mut Vec<Aid>) -> Result<(), SourceError> {
        loop {
            // The earliest head due by `t`; ties to the earlier stream.
            let mut best: Option<(usize, f64)> = None;
            for (i, s) in self.streams.iter().enumerate() {
                let Some(h) = &s.head else { continue };
                let a = h.t_arrival();
                if a <= t && best.is_none_or(|(_, b)| a.total_cmp(&b).is_lt()) {
                    best = Some((i, a));
                }
            }
            let Some((i, _)) = best else {
                return Ok(());
            };
            let s = &mut self.streams[i];
            out.extend(s.head.take());
            self.delivered += 1;
            s.advance()?;
        }
    }

    fn describe(&self) -> String {
        self.name.clone()
    }

    fn ended(&self) -> bool {
        self.streams.iter().all(|s| s.head.is_none())
    }
}
