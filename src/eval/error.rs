//! Why an evaluation failed.

use thiserror::Error;

use crate::analysis::plot::PlotError;
use crate::formats::ReadError;

/// An evaluation could not be done; every variant about a row names the file and the line.
#[derive(Debug, Error)]
pub enum EvalError {
    /// A file could not be read or has a malformed line.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// A file's times do not increase strictly.
    #[error(
        "{file}:{line}: time {t_s} s is not after the previous row's {prev_s} s (times must increase)"
    )]
    NotIncreasing {
        /// File name.
        file: String,
        /// 1-based line number.
        line: u64,
        /// Time of the row.
        t_s: f64,
        /// Time of the previous row.
        prev_s: f64,
    },
    /// A file has no data rows.
    #[error("{file}: no data rows")]
    NoRows {
        /// File name.
        file: String,
    },
    /// The two files have no time in common.
    #[error(
        "no common time: {truth_file} covers {truth_t0_s} .. {truth_t1_s} s, {nav_file} covers \
         {nav_t0_s} .. {nav_t1_s} s (are both in the same clock?)"
    )]
    NoOverlap {
        /// Truth file.
        truth_file: String,
        /// First truth time.
        truth_t0_s: f64,
        /// Last truth time.
        truth_t1_s: f64,
        /// Nav file.
        nav_file: String,
        /// First nav time.
        nav_t0_s: f64,
        /// Last nav time.
        nav_t1_s: f64,
    },
    /// A nav row inside the truth's time span has no truth sample within the tolerance, and
    /// the truth samples around it are too far apart to interpolate (or interpolation is off).
    #[error(
        "{file}:{line}: no truth at t = {t_s} s: no truth sample within {tolerance_s} s, and the \
         truth samples around it ({before_s} s and {after_s} s) {why}"
    )]
    NoTruth {
        /// Nav file.
        file: String,
        /// 1-based line number of the nav row.
        line: u64,
        /// Time of the nav row.
        t_s: f64,
        /// The time-matching tolerance.
        tolerance_s: f64,
        /// Truth time before.
        before_s: f64,
        /// Truth time after.
        after_s: f64,
        /// Why they cannot be interpolated.
        why: String,
    },
    /// A requested window is not an interval of finite times.
    #[error("window {t0_s} .. {t1_s} s: {reason}")]
    BadWindow {
        /// Start.
        t0_s: f64,
        /// End.
        t1_s: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// A requested window holds no evaluated epoch.
    #[error(
        "window {t0_s} .. {t1_s} s holds no evaluated epoch (the evaluated epochs span \
         {first_s} .. {last_s} s)"
    )]
    EmptyWindow {
        /// Start.
        t0_s: f64,
        /// End.
        t1_s: f64,
        /// First evaluated epoch.
        first_s: f64,
        /// Last evaluated epoch.
        last_s: f64,
    },
    /// Every matched epoch was skipped.
    #[error(
        "nothing to evaluate: {matched} epochs matched the truth and all {skipped} were skipped \
         before the filter was running"
    )]
    NothingLeft {
        /// Epochs matched to the truth.
        matched: u64,
        /// Of them skipped by the phase filter.
        skipped: u64,
    },
    /// Skipping by phase was asked for a file without a phase column.
    #[error(
        "{file}: skipping epochs before the filter runs needs the phase column of a filtered \
         file; this is a {format} file"
    )]
    NoPhase {
        /// Nav file.
        file: String,
        /// Its format.
        format: &'static str,
    },
    /// The options are inconsistent.
    #[error("{0}")]
    Options(&'static str),
    /// The plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// An output file could not be written.
    #[error("{file}: cannot write: {source}")]
    Write {
        /// File name.
        file: String,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
}
