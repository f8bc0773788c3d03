//! The filtered CSV reader.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use super::{
    Check, FILTERED_COLUMNS, FILTERED_COLUMNS_V1, FILTERED_NCOLS, FILTERED_NCOLS_V1, FilteredRow,
    col,
};
use crate::formats::error::{LineError, ReadError};
use crate::formats::text::{Lines, NonFinitePolicy, Separator, columns, expect_header, parse_row};

/// True when `line` is a filtered CSV header, of the current version or version 1 (columns
/// compared after trimming).
pub fn is_filtered_header(line: &[u8]) -> bool {
    crate::formats::text::is_header(line, &FILTERED_COLUMNS)
        || crate::formats::text::is_header(line, &FILTERED_COLUMNS_V1)
}

/// One filtered row and the line it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilteredRecord {
    /// 1-based line number in the file.
    pub line: u64,
    /// The row.
    pub row: FilteredRow,
}

/// Streaming reader of the filtered CSV: an iterator of [`FilteredRecord`]s that stops after
/// the first error (which names the file, the line and the reason).
///
/// Blank and `#` lines are skipped (and counted in line numbers); the header must match
/// [`FILTERED_COLUMNS`] (84 columns) or, for a version 1 file, [`FILTERED_COLUMNS_V1`] (78
/// columns) exactly (after trimming columns); rows must have the header's column count.
#[derive(Debug)]
pub struct FilteredReader<R> {
    lines: Lines<R>,
    done: bool,
    /// A version 1 file.
    v1: bool,
}

impl FilteredReader<BufReader<File>> {
    /// Opens `path` and checks its header.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, ReadError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let f = File::open(path).map_err(|source| ReadError::Io {
            file: name.clone(),
            source,
        })?;
        Self::new(BufReader::with_capacity(1 << 16, f), name)
    }
}

impl<R: BufRead> FilteredReader<R> {
    /// A reader of `reader`, named `file` in errors; reads and checks the header.
    pub fn new(reader: R, file: impl Into<String>) -> Result<Self, ReadError> {
        let mut lines = Lines::new(reader, file);
        let v1 = expect_header(&mut lines, &[&FILTERED_COLUMNS, &FILTERED_COLUMNS_V1])? == 1;
        Ok(Self {
            lines,
            done: false,
            v1,
        })
    }

    fn parse_current(&self) -> Result<FilteredRecord, ReadError> {
        let line = self.lines.line();
        let (v, ncols) = if self.v1 {
            let (v1, _) = parse_row::<{ FILTERED_NCOLS_V1 - 1 }>(
                line,
                Separator::Comma,
                FILTERED_COLUMNS_V1[..FILTERED_NCOLS_V1 - 1]
                    .try_into()
                    .expect("77 names"),
                Some(FILTERED_NCOLS_V1),
                NonFinitePolicy::Pass,
            )
            .map_err(|e| self.lines.error(e))?;
            (FilteredRow::values_from_v1(&v1), FILTERED_NCOLS_V1)
        } else {
            let (v, _) = parse_row::<{ FILTERED_NCOLS - 1 }>(
                line,
                Separator::Comma,
                FILTERED_COLUMNS[..FILTERED_NCOLS - 1]
                    .try_into()
                    .expect("83 names"),
                Some(FILTERED_NCOLS),
                NonFinitePolicy::Pass,
            )
            .map_err(|e| self.lines.error(e))?;
            (v, FILTERED_NCOLS)
        };
        // The column count is checked: the last column follows the last comma.
        let last = line
            .rsplit(|&b| b == b',')
            .next()
            .unwrap_or_default()
            .trim_ascii();
        let column_text = |i: usize| {
            let t = columns(line, Separator::Comma).nth(i).unwrap_or_default();
            String::from_utf8_lossy(t).into_owned()
        };
        let rejected = parse_count(last).ok_or_else(|| {
            self.lines.error(LineError::OutOfRange {
                column: ncols,
                name: FILTERED_COLUMNS[col::REJECTED],
                text: column_text(ncols - 1),
                expected: "a count (an integer >= 0)",
            })
        })?;
        let row = FilteredRow::from_values(&v, rejected).map_err(|(i, expected)| {
            let (column, name, text) = (i + 1, FILTERED_COLUMNS[i], column_text(i));
            self.lines.error(if Check::of(i) == Check::Finite {
                LineError::NonFinite { column, name, text }
            } else {
                LineError::OutOfRange {
                    column,
                    name,
                    text,
                    expected,
                }
            })
        })?;
        Ok(FilteredRecord {
            line: self.lines.line_no(),
            row,
        })
    }
}

/// A decimal integer of at most 20 digits that fits a `u64` (an optional leading `+` aside,
/// digits only).
fn parse_count(text: &[u8]) -> Option<u64> {
    let digits = text.strip_prefix(b"+").unwrap_or(text);
    if digits.is_empty() || digits.len() > 20 || !digits.iter().all(u8::is_ascii_digit) {
        return None;
    }
    digits.iter().try_fold(0u64, |n, d| {
        n.checked_mul(10)?.checked_add(u64::from(d - b'0'))
    })
}

impl<R: BufRead> Iterator for FilteredReader<R> {
    type Item = Result<FilteredRecord, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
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
        let r = self.parse_current();
        self.done = r.is_err();
        Some(r)
    }
}

impl<R: BufRead> std::iter::FusedIterator for FilteredReader<R> {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_exact_integers() {
        assert_eq!(parse_count(b"18446744073709551615"), Some(u64::MAX));
        assert_eq!(parse_count(b"18446744073709551616"), None);
        assert_eq!(parse_count(b"+7"), Some(7));
        for bad in [&b""[..], b"-1", b"1.0", b"1e3", b"x"] {
            assert_eq!(parse_count(bad), None);
        }
    }
}
