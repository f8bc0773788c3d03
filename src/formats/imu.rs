//! IMU files: our CSV (rates `imu.csv`, increments `imu_increments.csv`) and the KF-GINS IMU
//! text format, read as a stream of [`ImuRecord`]s and written losslessly.
//!
//! | format | header | columns (units) |
//! | --- | --- | --- |
//! | [`ImuFormat::CsvRates`] | `t_s,gyro_x_rps,gyro_y_rps,gyro_z_rps,accel_x_mps2,accel_y_mps2,accel_z_mps2` | time (s), `w_ib_b` (rad/s), `f_b` (m/s^2) at `t` |
//! | [`ImuFormat::CsvIncrements`] | `t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps` | end of the interval (s), `dtheta_b` (rad), `dv_b` (m/s) over `(t_prev, t]` |
//! | [`ImuFormat::KfGins`] | none | `t dtheta_x dtheta_y dtheta_z dv_x dv_y dv_z`, as the increments CSV, separated by whitespace |
//!
//! Body axes are forward-right-down in every format. In every format, lines that are blank or
//! whose first non-blank character is `#` are skipped (and counted in line numbers); columns may
//! be surrounded by blanks. CSV rows must have exactly 7 columns. KF-GINS rows must have at
//! least 7: some KF-GINS data sets carry extra trailing columns, which are **ignored** (not
//! parsed); the first data row fixes the column count and every later row must have the same
//! count, so that a truncated or merged row is still caught.
//!
//! [`ImuFormatChoice::Auto`] tells the format from the first content line: one of the two CSV
//! headers, or a KF-GINS data row (no comma, at least 7 whitespace-separated columns, the first
//! a number). A line with a comma that is not a known header is a header mismatch.
//!
//! Writing uses the shortest decimal that reads back to the same `f64` (ryu), so a written file
//! reads back bit for bit: IMU increments are not rounded on their way through a file (rounding
//! every 5 ms velocity increment to 1e-9 m/s would be an accelerometer bias of up to 1e-7 m/s^2).

use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::path::Path;

use nalgebra::Vector3;

use super::error::{ReadError, WriteError};
use super::fixed::push_shortest;
use super::out::BufferedOut;
use super::skip::{SkippedLines, absorb};
use super::text::{Lines, NonFinitePolicy, Separator, columns, is_header, parse_f64, parse_row};
use crate::imu::{ImuSample, SampleKind};

/// Column names of `imu.csv` (rates).
pub const CSV_RATES_COLUMNS: [&str; 7] = [
    "t_s",
    "gyro_x_rps",
    "gyro_y_rps",
    "gyro_z_rps",
    "accel_x_mps2",
    "accel_y_mps2",
    "accel_z_mps2",
];

/// Column names of `imu_increments.csv` (increments).
pub const CSV_INCREMENTS_COLUMNS: [&str; 7] = [
    "t_s",
    "dtheta_x_rad",
    "dtheta_y_rad",
    "dtheta_z_rad",
    "dv_x_mps",
    "dv_y_mps",
    "dv_z_mps",
];

/// Column names of the KF-GINS IMU text format (no header in the file; used in messages).
pub const KFGINS_IMU_COLUMNS: [&str; 7] = [
    "t", "dtheta_x", "dtheta_y", "dtheta_z", "dv_x", "dv_y", "dv_z",
];

/// Read buffer size of [`ImuReader::open`] (bytes).
pub const READ_BUFFER: usize = 1 << 20;

/// An IMU file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImuFormat {
    /// `imu.csv`: angular rates and specific forces.
    CsvRates,
    /// `imu_increments.csv`: angle and velocity increments.
    CsvIncrements,
    /// KF-GINS IMU text: increments, whitespace separated, no header.
    KfGins,
}

impl ImuFormat {
    /// What the samples of this format hold.
    pub fn kind(self) -> SampleKind {
        match self {
            Self::CsvRates => SampleKind::Rates,
            Self::CsvIncrements | Self::KfGins => SampleKind::Increments,
        }
    }

    /// Column names, in file order.
    pub fn columns(self) -> &'static [&'static str; 7] {
        match self {
            Self::CsvRates => &CSV_RATES_COLUMNS,
            Self::CsvIncrements => &CSV_INCREMENTS_COLUMNS,
            Self::KfGins => &KFGINS_IMU_COLUMNS,
        }
    }

    fn separator(self) -> Separator {
        match self {
            Self::CsvRates | Self::CsvIncrements => Separator::Comma,
            Self::KfGins => Separator::Whitespace,
        }
    }
}

/// How the reader decides the format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ImuFormatChoice {
    /// From the first content line (see the module documentation).
    #[default]
    Auto,
    /// Our CSV; the header says rates or increments.
    Csv,
    /// KF-GINS IMU text.
    KfGins,
}

/// One IMU sample and the line it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuRecord {
    /// 1-based line number in the file.
    pub line: u64,
    /// The sample, in SI units.
    pub sample: ImuSample,
}

/// Streaming IMU file reader: an iterator of [`ImuRecord`]s that stops after the first error.
///
/// It keeps one line buffer and allocates nothing per line.
#[derive(Debug)]
pub struct ImuReader<R> {
    lines: Lines<R>,
    format: ImuFormat,
    non_finite: NonFinitePolicy,
    /// Column count of KF-GINS rows, fixed by the first data row.
    kfgins_columns: Option<usize>,
    /// The current line is a data line not yet returned (after format detection).
    pending: bool,
    done: bool,
    /// Skip malformed lines instead of stopping ([`ImuReader::with_lenient`]).
    lenient: bool,
    skipped: SkippedLines,
}

impl ImuReader<BufReader<File>> {
    /// Opens `path` and reads its header (or, for KF-GINS text, looks at its first line).
    pub fn open(
        path: impl AsRef<Path>,
        choice: ImuFormatChoice,
        non_finite: NonFinitePolicy,
    ) -> Result<Self, ReadError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let f = File::open(path).map_err(|source| ReadError::Io {
            file: name.clone(),
            source,
        })?;
        Self::new(
            BufReader::with_capacity(READ_BUFFER, f),
            name,
            choice,
            non_finite,
        )
    }
}

impl<R: BufRead> ImuReader<R> {
    /// A reader of `reader`, named `file` in errors. Reads up to the first content line to find
    /// and check the format.
    pub fn new(
        reader: R,
        file: impl Into<String>,
        choice: ImuFormatChoice,
        non_finite: NonFinitePolicy,
    ) -> Result<Self, ReadError> {
        let mut lines = Lines::new(reader, file);
        let (format, pending) = match choice {
            ImuFormatChoice::Csv => {
                let i = super::text::expect_header(
                    &mut lines,
                    &[&CSV_RATES_COLUMNS, &CSV_INCREMENTS_COLUMNS],
                )?;
                let f = [ImuFormat::CsvRates, ImuFormat::CsvIncrements][i];
                (f, false)
            }
            ImuFormatChoice::KfGins => (ImuFormat::KfGins, lines.advance()?),
            ImuFormatChoice::Auto => {
                if !lines.advance()? {
                    return Err(ReadError::Empty {
                        file: lines.file().to_owned(),
                        what: "header or data line",
                    });
                }
                let f = detect(&lines)?;
                (f, f == ImuFormat::KfGins)
            }
        };
        Ok(Self {
            lines,
            format,
            non_finite,
            kfgins_columns: None,
            pending,
            done: false,
            lenient: false,
            skipped: SkippedLines::new(),
        })
    }

    /// Lenient mode (see [`super::skip`]): with `true`, a malformed data line is skipped and
    /// counted in [`ImuReader::skipped`] instead of ending the iteration. The default is strict.
    /// Errors of the header or of format detection (met by the constructor) are not affected.
    pub fn with_lenient(mut self, lenient: bool) -> Self {
        self.lenient = lenient;
        self
    }

    /// The lines skipped so far in lenient mode.
    pub fn skipped(&self) -> &SkippedLines {
        &self.skipped
    }

    /// The format being read.
    pub fn format(&self) -> ImuFormat {
        self.format
    }

    /// The file name given at construction.
    pub fn file(&self) -> &str {
        self.lines.file()
    }

    fn parse_current(&mut self) -> Result<ImuRecord, ReadError> {
        let expected = match self.format {
            ImuFormat::KfGins => self.kfgins_columns,
            _ => Some(7),
        };
        let (v, found) = parse_row(
            self.lines.line(),
            self.format.separator(),
            self.format.columns(),
            expected,
            self.non_finite,
        )
        .map_err(|e| self.lines.error(e))?;
        if self.kfgins_columns.is_none() && self.format == ImuFormat::KfGins {
            if found > 7 {
                tracing::info!(
                    file = self.lines.file(),
                    columns = found,
                    "KF-GINS IMU rows have {found} columns; columns 8 and later are ignored"
                );
            }
            self.kfgins_columns = Some(found);
        }
        Ok(ImuRecord {
            line: self.lines.line_no(),
            sample: ImuSample {
                t: v[0],
                gyro: Vector3::new(v[1], v[2], v[3]),
                accel: Vector3::new(v[4], v[5], v[6]),
                kind: self.format.kind(),
            },
        })
    }
}

/// The format of a file whose first content line is the current line of `lines`.
fn detect<R: BufRead>(lines: &Lines<R>) -> Result<ImuFormat, ReadError> {
    let line = lines.line();
    if is_header(line, &CSV_RATES_COLUMNS) {
        return Ok(ImuFormat::CsvRates);
    }
    if is_header(line, &CSV_INCREMENTS_COLUMNS) {
        return Ok(ImuFormat::CsvIncrements);
    }
    if line.contains(&b',') {
        return Err(lines.error(super::error::LineError::Header {
            expected: format!(
                "{} or {}",
                CSV_RATES_COLUMNS.join(","),
                CSV_INCREMENTS_COLUMNS.join(",")
            ),
            found: String::from_utf8_lossy(line).into_owned(),
        }));
    }
    let mut cols = columns(line, Separator::Whitespace);
    let first_is_number = cols.next().and_then(parse_f64).is_some();
    if first_is_number && 1 + cols.count() >= 7 {
        Ok(ImuFormat::KfGins)
    } else {
        Err(ReadError::UnknownFormat {
            file: lines.file().to_owned(),
            line: lines.line_no(),
            min_columns: 7,
        })
    }
}

impl<R: BufRead> Iterator for ImuReader<R> {
    type Item = Result<ImuRecord, ReadError>;

    #[inline]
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

impl<R: BufRead> ImuReader<R> {
    /// After a line failed: in lenient mode skip it and go on, else stop with its error.
    #[cold]
    fn failed(&mut self, e: ReadError) -> Option<Result<ImuRecord, ReadError>> {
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

impl<R: BufRead> std::iter::FusedIterator for ImuReader<R> {}

/// Writes IMU samples in one of the [`ImuFormat`]s, each value as the shortest decimal that
/// reads back to the same `f64`.
#[derive(Debug)]
pub struct ImuWriter<W: Write> {
    out: BufferedOut<W>,
    format: ImuFormat,
}

impl ImuWriter<File> {
    /// Creates (or truncates) `path` and writes the header if the format has one.
    pub fn create(path: impl AsRef<Path>, format: ImuFormat) -> Result<Self, WriteError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let f = File::create(path).map_err(|source| WriteError {
            file: name.clone(),
            source,
        })?;
        Self::new(f, name, format)
    }
}

impl<W: Write> ImuWriter<W> {
    /// A writer to `inner`, named `file` in errors; writes the header if the format has one.
    pub fn new(inner: W, file: impl Into<String>, format: ImuFormat) -> Result<Self, WriteError> {
        let mut out = BufferedOut::new(inner, file);
        if format != ImuFormat::KfGins {
            out.buf()
                .extend_from_slice(format.columns().join(",").as_bytes());
            out.buf().push(b'\n');
        }
        Ok(Self { out, format })
    }

    /// Writes one sample. A sample whose kind is not the format's (rates into an increments
    /// file or the reverse) is refused with an `InvalidInput` error.
    pub fn write(&mut self, s: &ImuSample) -> Result<(), WriteError> {
        if s.kind != self.format.kind() {
            return Err(self.out.error(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("{:?} sample in a {:?} file", s.kind, self.format),
            )));
        }
        let sep = match self.format {
            ImuFormat::KfGins => b' ',
            _ => b',',
        };
        let buf = self.out.buf();
        push_shortest(buf, s.t);
        for x in s.gyro.iter().chain(s.accel.iter()) {
            buf.push(sep);
            push_shortest(buf, *x);
        }
        buf.push(b'\n');
        self.out.row_done()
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
