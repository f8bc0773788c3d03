//! Why a replay stops.

use thiserror::Error;

use crate::formats::{ReadError, WriteError};
use crate::imu::SampleError;

/// Why a replay stopped.
#[derive(Debug, Error)]
pub enum ReplayError {
    /// The input could not be read or is malformed.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The output could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// Increments: the last row before the start is not at `t_s`, so the first increment
    /// after it straddles the initial time.
    #[error(
        "{file}:{line}: the initial time t_s = {t_s} s is not an IMU epoch: the increment \
         ending at {first_t} s starts at {prev_t} s"
    )]
    StartNotOnEpoch {
        /// IMU file.
        file: String,
        /// Line of the first increment after `t_s`.
        line: u64,
        /// Initial time (s).
        t_s: f64,
        /// Time of the last row before the start (s).
        prev_t: f64,
        /// Time of the first row after the start (s).
        first_t: f64,
    },
    /// Increments: the file starts after `t_s` and its first row would cover more than the
    /// longest accepted interval.
    #[error(
        "{file}:{line}: the first IMU increment ends at {first_t} s, {gap} s after the initial \
         time t_s = {t_s} s (more than the {max_dt} s limit)"
    )]
    StartGap {
        /// IMU file.
        file: String,
        /// Line of the first row.
        line: u64,
        /// Initial time (s).
        t_s: f64,
        /// Time of the first row (s).
        first_t: f64,
        /// `first_t - t_s` (s).
        gap: f64,
        /// [`crate::imu::ImuLimits::max_dt`] (s).
        max_dt: f64,
    },
    /// Rates: there is no sample at `t_s` to start the first interval from.
    #[error(
        "{file}:{line}: rates need a sample at the initial time t_s = {t_s} s; the file has \
         none (last sample before: {prev_t:?} s, first after: {first_t} s)"
    )]
    NoRateAtStart {
        /// IMU file.
        file: String,
        /// Line of the first row after the start.
        line: u64,
        /// Initial time (s).
        t_s: f64,
        /// Time of the last row before the start, if any (s).
        prev_t: Option<f64>,
        /// Time of the first row after the start (s).
        first_t: f64,
    },
    /// Rates: the sample at `t_s` is invalid.
    #[error("{file}:{line}: the IMU sample at the initial time is rejected: {reason}")]
    StartSampleRejected {
        /// IMU file.
        file: String,
        /// Line of the sample.
        line: u64,
        /// Why it was rejected.
        reason: SampleError,
    },
    /// No record lies after the initial time.
    #[error("{file}: no IMU sample after the initial time t_s = {t_s} s ({skipped} before it)")]
    NoDataAfterStart {
        /// IMU file.
        file: String,
        /// Initial time (s).
        t_s: f64,
        /// Records at or before `t_s`.
        skipped: u64,
    },
    /// The navigation solution became non-finite.
    #[error("{file}:{line}: the navigation solution became non-finite at t = {t} s")]
    Diverged {
        /// IMU file.
        file: String,
        /// Line of the increment that produced it.
        line: u64,
        /// Time of the increment (s).
        t: f64,
    },
}
