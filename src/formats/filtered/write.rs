//! The filtered CSV writer.

use std::fs::File;
use std::io::Write;
use std::path::Path;

use super::{DECIMALS, FILTERED_COLUMNS, FilteredRow, col};
use crate::filter::aiding::FilteredEpoch;
use crate::formats::error::WriteError;
use crate::formats::fixed::{push_fixed, push_u64};
use crate::formats::out::BufferedOut;

/// Writes filtered rows as the filtered CSV (header first), with the fixed decimals of
/// [`DECIMALS`].
#[derive(Debug)]
pub struct FilteredWriter<W: Write> {
    out: BufferedOut<W>,
}

impl FilteredWriter<File> {
    /// Creates (or truncates) `path` and writes the header.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, WriteError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let f = File::create(path).map_err(|source| WriteError {
            file: name.clone(),
            source,
        })?;
        Ok(Self::new(f, name))
    }
}

impl<W: Write> FilteredWriter<W> {
    /// A writer to `inner`, named `file` in errors; writes the header.
    pub fn new(inner: W, file: impl Into<String>) -> Self {
        let mut out = BufferedOut::new(inner, file);
        out.buf()
            .extend_from_slice(FILTERED_COLUMNS.join(",").as_bytes());
        out.buf().push(b'\n');
        Self { out }
    }

    /// Writes one row.
    #[inline]
    pub fn write_row(&mut self, r: &FilteredRow) -> Result<(), WriteError> {
        let v = r.values();
        let buf = self.out.buf();
        push_fixed(buf, v[0], DECIMALS[0]);
        for (x, d) in v[1..].iter().zip(&DECIMALS[1..col::REJECTED]) {
            buf.push(b',');
            push_fixed(buf, *x, *d);
        }
        buf.push(b',');
        push_u64(buf, r.rejected);
        buf.push(b'\n');
        self.out.row_done()
    }

    /// Writes the row of one filtered epoch.
    #[inline]
    pub fn write_epoch(&mut self, e: &FilteredEpoch) -> Result<(), WriteError> {
        self.write_row(&FilteredRow::from_epoch(e))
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
