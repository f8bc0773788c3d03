//! Navigation-solution files: the nav CSV (the `truth.csv` columns) and the KF-GINS nav text.
//!
//! | format | header | columns (units) |
//! | --- | --- | --- |
//! | [`NavFormat::Csv`] | `t_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg` | s, deg, deg, m, m/s (NED), deg (ZYX Euler) |
//! | [`NavFormat::KfGins`] | none | `week sow lat lon h vn ve vd roll pitch yaw`, whitespace separated, same units, GPS week and seconds of week |
//!
//! The writers use fixed-point decimals chosen to be lossless where it matters
//! ([`DECIMALS`]): time 9 (1 ns), latitude and longitude 12 (1e-12 deg, 0.1 um on the Earth),
//! height 6 (1 um), velocity 6 (1 um/s), Euler angles 9 (1e-9 deg, 1.7e-11 rad). The week is an
//! integer. Euler angles are those of [`crate::attitude::Euler::from_quat`]: roll and yaw in
//! (-180, 180], pitch in [-90, 90].
//!
//! The writers do not know the GPS week: they write week 0 and the time `t_s` unchanged as the
//! seconds of week (so a `sow` beyond 604800 is possible). The KF-GINS reader gives
//! `t_s = week * 604800 + sow`, which is `sow` for week 0.
//!
//! Reading follows the IMU readers: blank and `#` lines are skipped, the nav CSV header must
//! match exactly (after trimming columns) and rows must have exactly 10 (CSV) or 11 (KF-GINS)
//! columns.

use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::path::Path;

use nalgebra::Vector3;

use super::error::{ReadError, WriteError};
use super::fixed::push_fixed;
use super::out::BufferedOut;
use super::skip::{SkippedLines, absorb};
use super::text::{
    Lines, NonFinitePolicy, Separator, columns, expect_header, is_header, parse_row,
};
use crate::attitude::Euler;
use crate::earth::Geodetic;
use crate::mech::NavState;
use crate::units::rad_to_deg;

/// Columns of the nav CSV, the same as `truth.csv`.
pub const NAV_CSV_COLUMNS: [&str; 10] = [
    "t_s",
    "lat_deg",
    "lon_deg",
    "h_m",
    "vn_mps",
    "ve_mps",
    "vd_mps",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
];

/// Columns of the KF-GINS nav text (no header in the file; used in messages).
pub const KFGINS_NAV_COLUMNS: [&str; 11] = [
    "week",
    "sow",
    "lat_deg",
    "lon_deg",
    "h_m",
    "vn_mps",
    "ve_mps",
    "vd_mps",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
];

/// Decimals written for each column of [`NAV_CSV_COLUMNS`] (the KF-GINS writer uses the same
/// for the same quantities, and 0 for the week).
pub const DECIMALS: [usize; 10] = [9, 12, 12, 6, 6, 6, 6, 9, 9, 9];

/// Seconds in a GPS week.
pub const SECONDS_PER_WEEK: f64 = 604_800.0;

/// A nav file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NavFormat {
    /// Nav CSV (`truth.csv` columns).
    #[default]
    Csv,
    /// KF-GINS nav text.
    KfGins,
}

/// One navigation solution in file units (degrees), the row of a nav file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavRow {
    /// Time (s).
    pub t_s: f64,
    /// Geodetic latitude (deg).
    pub lat_deg: f64,
    /// Longitude (deg).
    pub lon_deg: f64,
    /// Ellipsoidal height (m).
    pub h_m: f64,
    /// Velocity north, east, down (m/s).
    pub v_n_mps: [f64; 3],
    /// ZYX Euler roll (deg).
    pub roll_deg: f64,
    /// ZYX Euler pitch (deg).
    pub pitch_deg: f64,
    /// ZYX Euler yaw (deg).
    pub yaw_deg: f64,
}

impl NavRow {
    /// The row of a navigation state.
    pub fn from_state(s: &NavState) -> Self {
        let e = s.euler();
        Self {
            t_s: s.t,
            lat_deg: s.pos.lat_deg(),
            lon_deg: s.pos.lon_deg(),
            h_m: s.pos.h,
            v_n_mps: [s.v_n.x, s.v_n.y, s.v_n.z],
            roll_deg: rad_to_deg(e.roll),
            pitch_deg: rad_to_deg(e.pitch),
            yaw_deg: rad_to_deg(e.yaw),
        }
    }

    /// The navigation state of this row (SI, radians).
    pub fn to_state(&self) -> NavState {
        NavState {
            t: self.t_s,
            pos: Geodetic::from_degrees(self.lat_deg, self.lon_deg, self.h_m),
            v_n: Vector3::from(self.v_n_mps),
            q_b_n: Euler::from_degrees(self.roll_deg, self.pitch_deg, self.yaw_deg).to_quat(),
        }
    }

    /// The ten values in [`NAV_CSV_COLUMNS`] order.
    pub fn values(&self) -> [f64; 10] {
        let [vn, ve, vd] = self.v_n_mps;
        [
            self.t_s,
            self.lat_deg,
            self.lon_deg,
            self.h_m,
            vn,
            ve,
            vd,
            self.roll_deg,
            self.pitch_deg,
            self.yaw_deg,
        ]
    }

    fn from_values(v: &[f64; 10]) -> Self {
        Self {
            t_s: v[0],
            lat_deg: v[1],
            lon_deg: v[2],
            h_m: v[3],
            v_n_mps: [v[4], v[5], v[6]],
            roll_deg: v[7],
            pitch_deg: v[8],
            yaw_deg: v[9],
        }
    }
}

/// Writes navigation solutions as nav CSV or KF-GINS nav text.
#[derive(Debug)]
pub struct NavWriter<W: Write> {
    out: BufferedOut<W>,
    format: NavFormat,
}

impl NavWriter<File> {
    /// Creates (or truncates) `path` and writes the header if the format has one.
    pub fn create(path: impl AsRef<Path>, format: NavFormat) -> Result<Self, WriteError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let f = File::create(path).map_err(|source| WriteError {
            file: name.clone(),
            source,
        })?;
        Ok(Self::new(f, name, format))
    }
}

impl<W: Write> NavWriter<W> {
    /// A writer to `inner`, named `file` in errors; writes the header if the format has one.
    pub fn new(inner: W, file: impl Into<String>, format: NavFormat) -> Self {
        let mut out = BufferedOut::new(inner, file);
        if format == NavFormat::Csv {
            out.buf()
                .extend_from_slice(NAV_CSV_COLUMNS.join(",").as_bytes());
            out.buf().push(b'\n');
        }
        Self { out, format }
    }

    /// The format written.
    pub fn format(&self) -> NavFormat {
        self.format
    }

    /// Writes one row.
    #[inline]
    pub fn write_row(&mut self, r: &NavRow) -> Result<(), WriteError> {
        let v = r.values();
        let buf = self.out.buf();
        let sep = match self.format {
            NavFormat::Csv => b',',
            NavFormat::KfGins => {
                buf.extend_from_slice(b"0 ");
                b' '
            }
        };
        push_fixed(buf, v[0], DECIMALS[0]);
        for (x, d) in v[1..].iter().zip(&DECIMALS[1..]) {
            buf.push(sep);
            push_fixed(buf, *x, *d);
        }
        buf.push(b'\n');
        self.out.row_done()
    }

    /// Writes the row of one navigation state.
    #[inline]
    pub fn write_state(&mut self, s: &NavState) -> Result<(), WriteError> {
        self.write_row(&NavRow::from_state(s))
    }

    /// Writes out everything buffered and flushes.
    pub fn flush(&mut self) -> Result<(), WriteError> {
        self.out.flush()
    }

    /// Flushes and returns the underlying writer.
    pub fn into_inner(self) -> Result<W, WriteError> {
        self.out.into_inner()
    }
}

/// One nav row and the line it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavRecord {
    /// 1-based line number in the file.
    pub line: u64,
    /// The GPS week (KF-GINS text; `None` for the CSV, which has no week).
    pub week: Option<f64>,
    /// The row; for KF-GINS text `t_s = week * 604800 + sow`.
    pub row: NavRow,
}

/// Streaming nav file reader (nav CSV, `truth.csv`, or KF-GINS nav text): an iterator of
/// [`NavRecord`]s that stops after the first error.
#[derive(Debug)]
pub struct NavReader<R> {
    lines: Lines<R>,
    format: NavFormat,
    non_finite: NonFinitePolicy,
    pending: bool,
    done: bool,
    /// Skip malformed lines instead of stopping ([`NavReader::with_lenient`]).
    lenient: bool,
    skipped: SkippedLines,
}

impl NavReader<BufReader<File>> {
    /// Opens `path`; `format` `None` detects it (a CSV header, or else KF-GINS text).
    pub fn open(path: impl AsRef<Path>, format: Option<NavFormat>) -> Result<Self, ReadError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let f = File::open(path).map_err(|source| ReadError::Io {
            file: name.clone(),
            source,
        })?;
        Self::new(BufReader::with_capacity(1 << 16, f), name, format)
    }
}

impl<R: BufRead> NavReader<R> {
    /// A reader of `reader`, named `file` in errors; `format` `None` detects it from the first
    /// content line (a line with a comma must be the nav CSV header; else KF-GINS text).
    /// Non-finite values are errors.
    pub fn new(
        reader: R,
        file: impl Into<String>,
        format: Option<NavFormat>,
    ) -> Result<Self, ReadError> {
        let mut lines = Lines::new(reader, file);
        let (format, pending) = match format {
            Some(NavFormat::Csv) => {
                expect_header(&mut lines, &[&NAV_CSV_COLUMNS])?;
                (NavFormat::Csv, false)
            }
            Some(NavFormat::KfGins) => (NavFormat::KfGins, lines.advance()?),
            None => {
                if !lines.advance()? {
                    return Err(ReadError::Empty {
                        file: lines.file().to_owned(),
                        what: "header or data line",
                    });
                }
                let line = lines.line();
                if is_header(line, &NAV_CSV_COLUMNS) {
                    (NavFormat::Csv, false)
                } else if line.contains(&b',') {
                    return Err(lines.error(super::error::LineError::Header {
                        expected: NAV_CSV_COLUMNS.join(","),
                        found: String::from_utf8_lossy(line).into_owned(),
                    }));
                } else if columns(line, Separator::Whitespace).count() == 11 {
                    (NavFormat::KfGins, true)
                } else {
                    return Err(ReadError::UnknownFormat {
                        file: lines.file().to_owned(),
                        line: lines.line_no(),
                        min_columns: 11,
                    });
                }
            }
        };
        Ok(Self {
            lines,
            format,
            non_finite: NonFinitePolicy::Error,
            pending,
            done: false,
            lenient: false,
            skipped: SkippedLines::new(),
        })
    }

    /// Lenient mode (see [`super::skip`]): with `true`, a malformed row is skipped and counted
    /// in [`NavReader::skipped`] instead of ending the iteration. The default is strict. Errors
    /// of the header or of format detection (met by the constructor) are not affected.
    pub fn with_lenient(mut self, lenient: bool) -> Self {
        self.lenient = lenient;
        self
    }

    /// The lines skipped so far in lenient mode.
    pub fn skipped(&self) -> &SkippedLines {
        &self.skipped
    }

    /// The format being read.
    pub fn format(&self) -> NavFormat {
        self.format
    }

    fn parse_current(&self) -> Result<NavRecord, ReadError> {
        let line = self.lines.line();
        let rec = match self.format {
            NavFormat::Csv => {
                let (v, _) = parse_row(
                    line,
                    Separator::Comma,
                    &NAV_CSV_COLUMNS,
                    Some(10),
                    self.non_finite,
                )
                .map_err(|e| self.lines.error(e))?;
                NavRecord {
                    line: self.lines.line_no(),
                    week: None,
                    row: NavRow::from_values(&v),
                }
            }
            NavFormat::KfGins => {
                let (v, _) = parse_row(
                    line,
                    Separator::Whitespace,
                    &KFGINS_NAV_COLUMNS,
                    Some(11),
                    self.non_finite,
                )
                .map_err(|e| self.lines.error(e))?;
                let mut t = [0.0; 10];
                t.copy_from_slice(&v[1..]);
                t[0] += v[0] * SECONDS_PER_WEEK;
                NavRecord {
                    line: self.lines.line_no(),
                    week: Some(v[0]),
                    row: NavRow::from_values(&t),
                }
            }
        };
        Ok(rec)
    }
}

impl<R: BufRead> Iterator for NavReader<R> {
    type Item = Result<NavRecord, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        if !self.pending {
            match self.lines.advance() {
                Ok(true) => {}
                Ok(false) => {
                    self.done = true;
                    return None;
                }
                Err(e) => {
                    self.done = true;
                    return Some(Err(e));
                }
            }
        }
        self.pending = false;
        match self.parse_current() {
            Ok(rec) => Some(Ok(rec)),
            Err(e) => self.failed(e),
        }
    }
}

impl<R: BufRead> NavReader<R> {
    /// After a line failed: in lenient mode skip it and go on, else stop with its error.
    #[cold]
    fn failed(&mut self, e: ReadError) -> Option<Result<NavRecord, ReadError>> {
        let mut e = e;
        loop {
            if let Some(e) = absorb(e, self.lenient, &mut self.skipped) {
                self.done = true;
                return Some(Err(e));
            }
            match self.lines.advance() {
                Ok(true) => {}
                Ok(false) => {
                    self.done = true;
                    return None;
                }
                Err(io) => {
                    e = io;
                    continue;
                }
            }
            match self.parse_current() {
                Ok(rec) => return Some(Ok(rec)),
                Err(next) => e = next,
            }
        }
    }
}

impl<R: BufRead> std::iter::FusedIterator for NavReader<R> {}
