//! GNSS input files read as a stream of [`GnssFix`]es: our `gnss.csv`, the KF-GINS GNSS text,
//! RTKLIB `.pos` solutions and NMEA 0183 logs.
//!
//! | format | recognised by | columns (units) | time |
//! | --- | --- | --- | --- |
//! | [`GnssFormat::Csv`] | the header `t_s,t_arrival_s,lat_deg,...` | [`GNSS_CSV_COLUMNS`]: s, s, deg, deg, m (ellipsoidal), m (N, E, D sigmas), m/s (NED velocity), m/s (its sigmas); NaN velocity = no velocity | `t_s` and `t_arrival_s` in the IMU clock |
//! | [`GnssFormat::KfGins`] | a row of 7 or 13 numbers, no header | [`KFGINS_GNSS_COLUMNS`]: `t lat lon h sigma_n sigma_e sigma_d [vn ve vd sigma_vn sigma_ve sigma_vd]`, same units | `t`, GPS seconds of week in KF-GINS data sets |
//! | [`GnssFormat::Rtklib`] | a first line starting with `%` | named by the last `%` header line (see [`rtklib`]) | GPST, UTC or JST calendar time, or GPS week + seconds of week |
//! | [`GnssFormat::Nmea`] | a first line starting with `$` | GGA, RMC, GST, VTG sentences (see [`nmea`]) | UTC time of day, date from RMC |
//!
//! **Time conventions** ([`GnssReadOptions`]):
//! - `t = t_file + time_offset_s`, where `t_file` is the file's time for our CSV and KF-GINS
//!   text, and, for RTKLIB and NMEA, the GPS time as seconds since the start of the reference
//!   GPS week (the GPS seconds of week, continuing past 604800 after a week rollover; see
//!   [`time`]): UTC times (NMEA, RTKLIB `UTC`) become GPS time by adding `leap_seconds`.
//! - `t_arrival = t_arrival_s + time_offset_s` for our CSV (which has an arrival column), else
//!   `t + latency_s`.
//!
//! **Rows.** As for the other readers, blank lines and lines starting with `#` are skipped and
//! counted in line numbers. CSV rows have exactly 14 columns; KF-GINS rows 7 or 13, the first
//! row fixing the count for the file. RTKLIB `%` lines after the first row are comments, except
//! a new column header, which replaces the layout (concatenated files).
//!
//! **Validity.** Every fix returned passes [`crate::gnss::GnssFix::is_valid`] (and has a height
//! below 1e7 m in magnitude, as [`crate::measurements::Aid::is_valid`] requires); a line whose
//! values do not make such a fix is malformed ([`LineError::InvalidFix`]). Solutions a file marks
//! as unusable (RTKLIB quality 0, NMEA invalid fixes) are not errors: they are skipped and counted
//! in [`GnssStats`].
//!
//! **Malformed lines** end the iteration with an error naming the file, the line and the reason;
//! with `lenient` they are skipped and counted instead ([`GnssReader::skipped`]).
//!
//! **Default sigmas** fill in what a file lacks: RTKLIB files without `sdn sde sdu` (or with a 0
//! written for "not estimated"), NMEA epochs without GST and HDOP. Our CSV and KF-GINS text
//! always carry sigmas and are never changed.

pub mod fix;
pub mod nmea;
pub mod rows;
pub mod rtklib;
pub mod time;

use std::collections::VecDeque;
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use nalgebra::Vector3;

pub use self::nmea::NmeaOptions;
pub use self::rows::{GNSS_CSV_COLUMNS, KFGINS_GNSS_COLUMNS};
pub use self::time::{DEFAULT_LEAP_SECONDS, GpsTime};
pub use chrono::NaiveDate;

use self::fix::{RawFix, TimeRules, check};
use self::nmea::{Assembler, Item};
use self::rtklib::{Layout, Row, RowRules};
use self::time::WeekBase;
use super::error::{LineError, ReadError};
use super::skip::{SkippedLines, absorb};
use super::text::{Lines, Separator, columns, expect_header, is_header, parse_f64};
use crate::gnss::GnssFix;

/// Read buffer size of [`GnssReader::open`] (bytes).
pub const READ_BUFFER: usize = 1 << 16;

/// A GNSS file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GnssFormat {
    /// Our `gnss.csv`.
    Csv,
    /// KF-GINS GNSS text (7 or 13 whitespace-separated columns).
    KfGins,
    /// RTKLIB solution (`.pos`).
    Rtklib,
    /// NMEA 0183 log.
    Nmea,
}

/// How the reader decides the format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GnssFormatChoice {
    /// From the first content line (see the module documentation).
    #[default]
    Auto,
    /// This format.
    Format(GnssFormat),
}

impl std::str::FromStr for GnssFormatChoice {
    type Err = String;

    /// `auto`, `csv`, `kfgins`, `rtklib` or `nmea` (the `--gnss-format` values), any case.
    fn from_str(s: &str) -> Result<Self, String> {
        let f = match s.to_ascii_lowercase().as_str() {
            "auto" => return Ok(Self::Auto),
            "csv" => GnssFormat::Csv,
            "kfgins" => GnssFormat::KfGins,
            "rtklib" => GnssFormat::Rtklib,
            "nmea" => GnssFormat::Nmea,
            _ => {
                return Err(format!(
                    "unknown GNSS format `{s}`: expected auto, csv, kfgins, rtklib or nmea"
                ));
            }
        };
        Ok(Self::Format(f))
    }
}

/// Options of [`GnssReader`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssReadOptions {
    /// The format, or auto-detection.
    pub format: GnssFormatChoice,
    /// Receiver latency (s): `t_arrival = t + latency_s` for formats without an arrival time.
    pub latency_s: f64,
    /// Added to every time, measurement and arrival (s): brings the receiver clock to the IMU
    /// clock.
    pub time_offset_s: f64,
    /// GPS minus UTC (s), for UTC-stamped formats (NMEA, RTKLIB with `UTC`/`JST` times).
    pub leap_seconds: i32,
    /// GPS week that `t` counts from (RTKLIB, NMEA); `None`: the week of the first fix.
    pub reference_week: Option<i64>,
    /// One-sigma N, E, D position uncertainty for fixes whose file gives none (m).
    pub default_sigma_pos_n_m: [f64; 3],
    /// One-sigma N, E, D velocity uncertainty for velocities whose file gives none (m/s).
    pub default_sigma_v_n_mps: [f64; 3],
    /// NMEA settings (UERE, vertical factors, date).
    pub nmea: NmeaOptions,
    /// Skip and count malformed lines instead of stopping at the first.
    pub lenient: bool,
}

impl Default for GnssReadOptions {
    /// Auto-detection, no latency or offset, 18 leap seconds, week of the first fix, default
    /// sigmas 2.5/2.5/5 m and 0.1/0.1/0.2 m/s, [`NmeaOptions::default`], strict.
    fn default() -> Self {
        Self {
            format: GnssFormatChoice::Auto,
            latency_s: 0.0,
            time_offset_s: 0.0,
            leap_seconds: DEFAULT_LEAP_SECONDS,
            reference_week: None,
            default_sigma_pos_n_m: [2.5, 2.5, 5.0],
            default_sigma_v_n_mps: [0.1, 0.1, 0.2],
            nmea: NmeaOptions::default(),
            lenient: false,
        }
    }
}

/// One fix and the line it came from (for NMEA, the line of the epoch's GGA).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssRecord {
    /// 1-based line number in the file.
    pub line: u64,
    /// The fix, with the time conventions applied.
    pub fix: GnssFix,
}

/// What a reader has seen besides fixes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GnssStats {
    /// Fixes returned.
    pub fixes: u64,
    /// Solutions the file marks as unusable, skipped: RTKLIB quality 0 (none) or 7 (dead
    /// reckoning), NMEA epochs with GGA quality 0/6/7/8 or RMC status `V`.
    pub no_solution: u64,
    /// NMEA epochs without a GGA sentence (no position).
    pub without_position: u64,
    /// NMEA sentences not read (other types, duplicates within an epoch, GST without a time).
    pub ignored_sentences: u64,
}

#[derive(Debug)]
enum Parser {
    /// An empty file.
    Nothing,
    Csv,
    KfGins {
        columns: Option<usize>,
    },
    Rtklib {
        layout: Box<Layout>,
        rules: RowRules,
    },
    Nmea(Box<Assembler>),
}

/// Streaming GNSS file reader: an iterator of [`GnssRecord`]s that stops after the first error
/// (or, in lenient mode, after the first error that is not about one line).
///
/// It keeps one line buffer and a small queue (NMEA epochs); it allocates nothing per line
/// except to build an error.
#[derive(Debug)]
pub struct GnssReader<R> {
    lines: Lines<R>,
    format: GnssFormat,
    parser: Parser,
    times: TimeRules,
    lenient: bool,
    /// The current line is a data line not yet processed.
    pending: bool,
    /// No more lines to read.
    eof: bool,
    done: bool,
    queue: VecDeque<Item>,
    stats: GnssStats,
    skipped: SkippedLines,
}

impl GnssReader<BufReader<File>> {
    /// Opens `path` and reads up to its first data line to tell and check the format.
    pub fn open(path: impl AsRef<Path>, opts: &GnssReadOptions) -> Result<Self, ReadError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let f = File::open(path).map_err(|source| ReadError::Io {
            file: name.clone(),
            source,
        })?;
        Self::new(BufReader::with_capacity(READ_BUFFER, f), name, opts)
    }
}

/// The format of a file whose first content line is `line`, if it is recognisable.
fn detect(line: &[u8]) -> Option<GnssFormat> {
    let s = line.trim_ascii_start();
    match s.first() {
        Some(b'%') => return Some(GnssFormat::Rtklib),
        Some(b'$' | b'!') => return Some(GnssFormat::Nmea),
        _ => {}
    }
    if line.contains(&b',') {
        // Our CSV; a wrong header is reported as a header mismatch.
        return Some(GnssFormat::Csv);
    }
    let mut cols = columns(line, Separator::Whitespace);
    let first_is_number = cols.next().and_then(parse_f64).is_some();
    let n = 1 + cols.count();
    (first_is_number && (n == 7 || n == 13)).then_some(GnssFormat::KfGins)
}

impl<R: BufRead> GnssReader<R> {
    /// A reader of `reader`, named `file` in errors. Reads up to the first data line to tell
    /// and check the format (for RTKLIB, every header line before it).
    pub fn new(
        reader: R,
        file: impl Into<String>,
        opts: &GnssReadOptions,
    ) -> Result<Self, ReadError> {
        let mut lines = Lines::new(reader, file);
        let format = match opts.format {
            GnssFormatChoice::Format(GnssFormat::Csv) => {
                expect_header(&mut lines, &[&GNSS_CSV_COLUMNS])?;
                GnssFormat::Csv
            }
            GnssFormatChoice::Format(f) => {
                if !lines.advance()? {
                    // An empty file of a headerless format holds no fixes.
                    return Ok(Self::build(lines, f, Parser::Nothing, opts, false));
                }
                f
            }
            GnssFormatChoice::Auto => {
                if !lines.advance()? {
                    return Err(ReadError::Empty {
                        file: lines.file().to_owned(),
                        what: "header or data line",
                    });
                }
                let Some(f) = detect(lines.line()) else {
                    return Err(ReadError::UnknownGnssFormat {
                        file: lines.file().to_owned(),
                        line: lines.line_no(),
                    });
                };
                if f == GnssFormat::Csv && !is_header(lines.line(), &GNSS_CSV_COLUMNS) {
                    return Err(lines.error(LineError::Header {
                        expected: GNSS_CSV_COLUMNS.join(","),
                        found: String::from_utf8_lossy(lines.line()).into_owned(),
                    }));
                }
                f
            }
        };
        // The current line is the CSV header (consumed), or else the first content line.
        let (parser, pending) = match format {
            GnssFormat::Csv => (Parser::Csv, false),
            GnssFormat::KfGins => (Parser::KfGins { columns: None }, true),
            GnssFormat::Nmea => {
                let rules = nmea::Rules {
                    nmea: opts.nmea,
                    leap_seconds: i64::from(opts.leap_seconds),
                    default_sigma_pos_n: Vector3::from(opts.default_sigma_pos_n_m),
                    default_sigma_v_n: Vector3::from(opts.default_sigma_v_n_mps),
                };
                (Parser::Nmea(Box::new(Assembler::new(rules))), true)
            }
            GnssFormat::Rtklib => {
                let (layout, has_row) = read_rtklib_header(&mut lines)?;
                let rules = RowRules {
                    leap_seconds: i64::from(opts.leap_seconds),
                    default_sigma_pos_n: Vector3::from(opts.default_sigma_pos_n_m),
                    default_sigma_v_n: Vector3::from(opts.default_sigma_v_n_mps),
                };
                (
                    Parser::Rtklib {
                        layout: Box::new(layout),
                        rules,
                    },
                    has_row,
                )
            }
        };
        let mut r = Self::build(lines, format, parser, opts, pending);
        // Without a pending row after an RTKLIB header, the file has ended.
        r.eof = format == GnssFormat::Rtklib && !pending;
        Ok(r)
    }

    fn build(
        lines: Lines<R>,
        format: GnssFormat,
        parser: Parser,
        opts: &GnssReadOptions,
        pending: bool,
    ) -> Self {
        let eof = matches!(parser, Parser::Nothing);
        Self {
            lines,
            format,
            parser,
            times: TimeRules {
                offset_s: opts.time_offset_s,
                latency_s: opts.latency_s,
                weeks: WeekBase {
                    reference_week: opts.reference_week,
                },
            },
            lenient: opts.lenient,
            pending,
            eof,
            done: false,
            queue: VecDeque::new(),
            stats: GnssStats::default(),
            skipped: SkippedLines::new(),
        }
    }

    /// The format being read.
    pub fn format(&self) -> GnssFormat {
        self.format
    }

    /// The file name given at construction.
    pub fn file(&self) -> &str {
        self.lines.file()
    }

    /// Counts of what was read besides fixes.
    pub fn stats(&self) -> &GnssStats {
        &self.stats
    }

    /// The lines skipped so far in lenient mode.
    pub fn skipped(&self) -> &SkippedLines {
        &self.skipped
    }

    /// The GPS week that times count from (RTKLIB, NMEA), once known.
    pub fn reference_week(&self) -> Option<i64> {
        self.times.weeks.reference_week
    }

    fn line_error(&self, line: u64, reason: LineError) -> ReadError {
        ReadError::Line {
            file: self.lines.file().to_owned(),
            line,
            reason,
        }
    }

    /// Processes the current line; what it yields goes to the queue.
    fn process_line(&mut self) {
        let line_no = self.lines.line_no();
        let line = self.lines.line();
        let r = match &mut self.parser {
            Parser::Nothing => Ok(None),
            Parser::Csv => rows::csv_row(line).map(Some),
            Parser::KfGins { columns } => {
                let n = match columns {
                    Some(n) => Ok(*n),
                    None => rows::kfgins_columns(line),
                };
                n.and_then(|n| {
                    let fix = rows::kfgins_row(line, n)?;
                    *columns = Some(n);
                    Ok(Some(fix))
                })
            }
            Parser::Rtklib { layout, rules } => {
                if line.trim_ascii_start().starts_with(b"%") {
                    // A new column header replaces the layout; other `%` lines are comments.
                    if let Some(Ok(l)) = Layout::from_header(line) {
                        **layout = l;
                    }
                    Ok(None)
                } else {
                    match layout.row(line, rules) {
                        Ok(Row::Fix(f)) => Ok(Some(f)),
                        Ok(Row::NoSolution) => {
                            self.stats.no_solution += 1;
                            Ok(None)
                        }
                        Err(e) => Err(e),
                    }
                }
            }
            Parser::Nmea(a) => a
                .line(line_no, line, &mut self.stats, &mut self.queue)
                .map(|()| None),
        };
        match r {
            Ok(Some(fix)) => self.queue.push_back(Item::Fix(line_no, fix)),
            Ok(None) => {}
            Err(e) => self.queue.push_back(Item::Bad(line_no, e)),
        }
    }

    /// The outcome of one queued item: a record, nothing (skipped), or an error.
    fn resolve(&mut self, item: Item) -> Result<Option<GnssRecord>, ReadError> {
        let (line, raw): (u64, RawFix) = match item {
            Item::Fix(line, raw) => (line, raw),
            Item::Bad(line, reason) => return Err(self.line_error(line, reason)),
            Item::NoDate { line, epochs } => {
                return Err(ReadError::NoDate {
                    file: self.lines.file().to_owned(),
                    line,
                    epochs,
                });
            }
        };
        let fix = self.times.complete(&raw);
        check(&fix).map_err(|why| self.line_error(line, LineError::InvalidFix(why)))?;
        self.stats.fixes += 1;
        Ok(Some(GnssRecord { line, fix }))
    }
}

/// Reads the `%` header of an RTKLIB file, the current line being its first content line.
/// Returns the layout of the last column header and whether a data row follows (it is then the
/// current line).
fn read_rtklib_header<R: BufRead>(lines: &mut Lines<R>) -> Result<(Layout, bool), ReadError> {
    let mut layout = None;
    let mut refused = None;
    let has_row = loop {
        let line = lines.line();
        if !line.trim_ascii_start().starts_with(b"%") {
            break true;
        }
        rtklib::check_datum_line(line).map_err(|e| lines.error(e))?;
        match Layout::from_header(line) {
            Some(Ok(l)) => layout = Some(l),
            Some(Err(e)) => refused = Some(lines.error(e)),
            None => {}
        }
        if !lines.advance()? {
            break false;
        }
    };
    match (layout, refused) {
        (Some(l), _) => Ok((l, has_row)),
        (None, Some(e)) => Err(e),
        (None, None) if has_row => Err(lines.error(LineError::UnsupportedHeader(
            "no `%` line before the first row names the columns \
             (`%  GPST  latitude(deg) longitude(deg) height(m) Q ...`)"
                .to_owned(),
        ))),
        (None, None) => Err(ReadError::Empty {
            file: lines.file().to_owned(),
            what: "RTKLIB column header",
        }),
    }
}

impl<R: BufRead> Iterator for GnssReader<R> {
    type Item = Result<GnssRecord, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(item) = self.queue.pop_front() {
                match self.resolve(item) {
                    Ok(Some(rec)) => return Some(Ok(rec)),
                    Ok(None) => continue,
                    Err(e) => match absorb(e, self.lenient, &mut self.skipped) {
                        None => continue,
                        Some(e) => {
                            self.done = true;
                            self.queue.clear();
                            return Some(Err(e));
                        }
                    },
                }
            }
            if self.done {
                return None;
            }
            if self.eof {
                if let Parser::Nmea(a) = &mut self.parser {
                    a.finish(&mut self.stats, &mut self.queue);
                }
                self.done = true;
                continue;
            }
            if !self.pending {
                match self.lines.advance() {
                    Ok(true) => {}
                    Ok(false) => {
                        self.eof = true;
                        continue;
                    }
                    Err(e) => {
                        self.done = true;
                        self.queue.clear();
                        return Some(Err(e));
                    }
                }
            }
            self.pending = false;
            self.process_line();
        }
    }
}

impl<R: BufRead> std::iter::FusedIterator for GnssReader<R> {}
