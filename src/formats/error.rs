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
    /// A line is malformed; reading stops there.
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
