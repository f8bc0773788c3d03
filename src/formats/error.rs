//! Errors of the file readers and writers.
//!
//! Every read error names the file; every error about a line also names the line number
//! (1-based, counting every physical line of the file, including headers, comments and blank
//! lines) and says what is wrong with it.

use thiserror::Error;

/// What is wrong with one line of a file.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LineError {
    /// The line has the wrong number of columns.
    #[error("expected {expected} columns, found {found}")]
    ColumnCount {
        /// Number of columns the format (or, for KF-GINS text, the first data row) requires.
        expected: usize,
        /// Number of columns on the line.
        found: usize,
    },
    /// A column is not a number.
    #[error("column {column} ({name}): `{text}` is not a number")]
    BadNumber {
        /// 1-based column index.
        column: usize,
        /// Name of the column in the format description.
        name: &'static str,
        /// The text of the column (lossily decoded if it is not UTF-8).
        text: String,
    },
    /// A column holds NaN or an infinity (written as such, or overflowing f64), and the reader
    /// was asked to reject non-finite values ([`super::NonFinitePolicy::Error`]).
    #[error("column {column} ({name}): non-finite value `{text}`")]
    NonFinite {
        /// 1-based column index.
        column: usize,
        /// Name of the column in the format description.
        name: &'static str,
        /// The text of the column.
        text: String,
    },
    /// A column is a number, but not one the format allows there (a negative standard
    /// deviation, a correlation beyond one, a flag other than 0 or 1, ...).
    #[error("column {column} ({name}): `{text}` is not {expected}")]
    OutOfRange {
        /// 1-based column index.
        column: usize,
        /// Name of the column in the format description.
        name: &'static str,
        /// The text of the column.
        text: String,
        /// What the column must hold.
        expected: &'static str,
    },
    /// The header line is not the one the format requires.
    #[error("header mismatch: expected `{expected}`, found `{found}`")]
    Header {
        /// The required header (or the accepted headers, separated by " or ").
        expected: String,
        /// The header found in the file.
        found: String,
    },
    /// A column holds text that is not a valid value of its kind (a date, a time, a quality
    /// code, a sign convention).
    #[error("column {column} ({name}): `{text}` {reason}")]
    BadField {
        /// 1-based column index (whitespace-separated token of the line).
        column: usize,
        /// Name of the column.
        name: &'static str,
        /// The text of the column.
        text: String,
        /// What is wrong with it ("is not a date YYYY/MM/DD", ...).
        reason: &'static str,
    },
    /// The numbers of a line parse but do not make a usable GNSS fix (a sigma that is not
    /// positive, a latitude beyond 90 degrees, an arrival before the measurement, ...).
    #[error("invalid fix: {0}")]
    InvalidFix(String),
    /// A header is understood but describes data this reader does not support (an ENU baseline
    /// or geoid heights in an RTKLIB file, ...), or does not name the columns.
    #[error("unsupported header: {0}")]
    UnsupportedHeader(String),
    /// An NMEA 0183 line is not a well-formed sentence (no `$`, no `*hh` checksum, non-ASCII
    /// bytes), or the `nmea` crate cannot parse it.
    #[error("NMEA: {0}")]
    Nmea(String),
    /// A sample's time does not follow the previous sample's: it repeats it, runs backwards or
    /// jumps far ahead (an IMU log's tick counter; the message gives the ticks and lines).
    #[error("IMU interval: {0}")]
    Interval(String),
    /// The checksum of an NMEA sentence (XOR of the bytes between `$` and `*`) is not the one
    /// written after the `*`.
    #[error("NMEA checksum mismatch: computed {computed:02X}, sentence says {found:02X}")]
    Checksum {
        /// XOR of the sentence body.
        computed: u8,
        /// The two hex digits after `*`.
        found: u8,
    },
}

/// A file could not be read, or its content is not of the expected format.
#[derive(Debug, Error)]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("{file}: {source}")]
    Io {
        /// File name as given.
        file: String,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// A line is malformed; reading stops there (a lenient reader skips and counts it instead,
    /// see [`super::skip`]).
    #[error("{file}:{line}: {reason}")]
    Line {
        /// File name as given.
        file: String,
        /// 1-based line number.
        line: u64,
        /// What is wrong with the line.
        reason: LineError,
    },
    /// The file ends before the header (CSV formats), or before the first data line when the
    /// format has to be detected from it.
    #[error("{file}: no {what} before the end of the file")]
    Empty {
        /// File name as given.
        file: String,
        /// What was missing ("header", "data line").
        what: &'static str,
    },
    /// Format auto-detection found neither a known CSV header nor a KF-GINS data row.
    #[error(
        "{file}:{line}: cannot tell the format: the first line is neither a navd CSV header \
         nor a row of at least {min_columns} whitespace-separated numbers (KF-GINS text)"
    )]
    UnknownFormat {
        /// File name as given.
        file: String,
        /// 1-based line number of the first content line.
        line: u64,
        /// Minimum column count of a KF-GINS row of this kind.
        min_columns: usize,
    },
    /// GNSS format auto-detection did not recognise the first content line.
    #[error(
        "{file}:{line}: cannot tell the GNSS format: the first line is neither the gnss.csv \
         header, a KF-GINS GNSS row (7 or 13 numbers), an RTKLIB `%` header line nor an NMEA \
         sentence (`$`)"
    )]
    UnknownGnssFormat {
        /// File name as given.
        file: String,
        /// 1-based line number of the first content line.
        line: u64,
    },
    /// NMEA epochs cannot be dated: no RMC sentence gave the date and no date was configured.
    #[error(
        "{file}:{line}: NMEA epochs from this line on have no date: no RMC sentence gave one \
         (within {epochs} epochs or before the end of the file); configure the date of the log"
    )]
    NoDate {
        /// File name as given.
        file: String,
        /// 1-based line of the first undated epoch.
        line: u64,
        /// Number of undated epochs held when reading gave up.
        epochs: usize,
    },
}

/// A file could not be written.
#[derive(Debug, Error)]
#[error("{file}: cannot write: {source}")]
pub struct WriteError {
    /// File name as given.
    pub file: String,
    /// The operating-system error.
    #[source]
    pub source: std::io::Error,
}
