//! The streaming reader: format detection, the per-format line parsers, the queue of finished
//! fixes, completion of times and the validity check, lenient skipping.

use std::collections::VecDeque;
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use nalgebra::Vector3;

use super::fix::{RawFix, TimeRules, check};
use super::nmea::{self, Assembler, Item};
use super::rows;
use super::rtklib::{self, Layout, Row, RowRules};
use super::time::WeekBase;
use super::{
    GNSS_CSV_COLUMNS, GnssFormat, GnssFormatChoice, GnssReadOptions, GnssRecord, GnssStats,
    READ_BUFFER,
};
use crate::formats::error::{LineError, ReadError};
use crate::formats::skip::{SkippedLines, absorb};
use crate::formats::text::{Lines, Separator, columns, expect_header, is_header, parse_f64};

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
            Ok(Some(fix)) => {
                let receipt = nmea::Receipt::UNKNOWN;
                self.queue.push_back(Item::Fix(line_no, fix, receipt));
            }
            Ok(None) => {}
            Err(e) => self.queue.push_back(Item::Bad(line_no, e)),
        }
    }

    /// The outcome of one queued item: a record, nothing (skipped), or an error.
    fn resolve(&mut self, item: Item) -> Result<Option<GnssRecord>, ReadError> {
        let (line, raw): (u64, RawFix) = match item {
            Item::Fix(line, raw, _) => (line, raw),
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
