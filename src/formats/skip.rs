//! Lenient reading: malformed lines skipped and counted instead of ending the read.
//!
//! Every reader is strict by default: the first malformed line ends the iteration with a
//! [`ReadError::Line`] naming the file, the line and the reason. A reader switched to lenient
//! mode skips such a line instead, counts it in its [`SkippedLines`] and keeps the first
//! [`KEPT_MESSAGES`] errors for the report. Only line errors are skipped: a file that cannot be
//! opened or read, a wrong or missing header, or a format that cannot be told still stop the
//! reader, since no later line can be right.
//!
//! The check costs nothing on the strict path: it runs only once a line has failed.

use super::error::ReadError;

/// Number of skipped-line errors a [`SkippedLines`] keeps (the later ones are only counted).
pub const KEPT_MESSAGES: usize = 5;

/// The lines a lenient reader skipped: their count and the first few errors.
#[derive(Debug, Default)]
pub struct SkippedLines {
    count: u64,
    first: Vec<ReadError>,
}

impl SkippedLines {
    /// Nothing skipped yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records one skipped line; keeps its error if fewer than [`KEPT_MESSAGES`] are kept.
    pub fn record(&mut self, e: ReadError) {
        self.count += 1;
        if self.first.len() < KEPT_MESSAGES {
            tracing::warn!("skipping malformed line: {e}");
            self.first.push(e);
        } else if self.count == KEPT_MESSAGES as u64 + 1 {
            tracing::warn!("more malformed lines skipped; only counting them from now on");
        }
    }

    /// Number of lines skipped.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The errors of the first skipped lines (at most [`KEPT_MESSAGES`]), in file order.
    pub fn first(&self) -> &[ReadError] {
        &self.first
    }

    /// True when nothing was skipped.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }
}

/// What a reader does with an error met while iterating: in lenient mode a line error is
/// recorded in `skipped` and `None` is returned (go on with the next line); anything else is
/// handed back to end the iteration.
#[cold]
pub(crate) fn absorb(e: ReadError, lenient: bool, skipped: &mut SkippedLines) -> Option<ReadError> {
    if lenient && matches!(e, ReadError::Line { .. }) {
        skipped.record(e);
        None
    } else {
        Some(e)
    }
}
