//! File formats shared by `navd-sim`, `navd-replay` and `navd-eval`: readers and writers of
//! IMU files (our CSV and KF-GINS text) and navigation-solution files (nav CSV and KF-GINS nav
//! text), and readers of GNSS solutions.
//!
//! - [`imu`]: `imu.csv` (rates), `imu_increments.csv` and KF-GINS IMU text; streaming
//!   [`ImuReader`] with format detection, lossless [`ImuWriter`].
//! - [`filtered`]: the aided replay's filtered CSV (state, covariance as sigmas and
//!   correlations, sensor-error estimates, status); [`FilteredWriter`], [`FilteredReader`].
//! - [`nav`]: nav CSV (the `truth.csv` columns) and KF-GINS nav text; [`NavWriter`] with
//!   fixed decimals, [`NavReader`].
//! - [`gnss`]: GNSS fixes from our `gnss.csv`, KF-GINS GNSS text, RTKLIB `.pos` and NMEA 0183
//!   logs; streaming [`GnssReader`] with format detection and [`GnssReadOptions`].
//! - [`rtklib_imu`]: an IMU logged by RTKLIB (CSV in g and deg/s with a millisecond counter,
//!   plus its `.tag` time-tag file) in GPS time and body axes (`navd-convert rtklib-imu`).
//! - [`skip`]: lenient mode shared by the readers (malformed lines skipped and counted).
//! - [`error`]: [`ReadError`] (file, line and reason) and [`WriteError`].
//! - [`text`]: the line machinery under every reader; [`fixed`]: number formatting.
//!
//! Readers are iterators that read one line at a time into a reused buffer: memory use does not
//! depend on the file size and nothing is allocated per line. A malformed line ends the
//! iteration with an error naming the file, the line and what is wrong; in lenient mode
//! ([`skip`]) it is skipped and counted instead.

pub mod aiding;
pub mod comma2k19;
pub mod error;
pub mod filtered;
pub mod fixed;
pub mod gnss;
pub mod imu;
pub mod nav;
mod out;
pub mod rtklib_imu;
pub mod skip;
pub mod solution;
pub mod text;

pub use error::{LineError, ReadError, WriteError};
pub use filtered::{FilteredReader, FilteredRecord, FilteredRow, FilteredWriter, NavBlock};
pub use gnss::{
    GnssFormat, GnssFormatChoice, GnssReadOptions, GnssReader, GnssRecord, GnssStats,
    GnssWriteFormat, GnssWriter, NmeaOptions,
};
pub use imu::{ImuFormat, ImuFormatChoice, ImuReader, ImuRecord, ImuWriter};
pub use nav::{NavFormat, NavReader, NavRecord, NavRow, NavWriter};
pub use skip::SkippedLines;
pub use text::NonFinitePolicy;
