//! File formats shared by `navd-sim`, `navd-replay` and `navd-eval`: readers and writers of
//! IMU files (our CSV and KF-GINS text) and navigation-solution files (nav CSV and KF-GINS nav
//! text).
//!
//! - [`imu`]: `imu.csv` (rates), `imu_increments.csv` and KF-GINS IMU text; streaming
//!   [`ImuReader`] with format detection, lossless [`ImuWriter`].
//! - [`filtered`]: the aided replay's filtered CSV (state, covariance as sigmas and
//!   correlations, sensor-error estimates, status); [`FilteredWriter`], [`FilteredReader`].
//! - [`nav`]: nav CSV (the `truth.csv` columns) and KF-GINS nav text; [`NavWriter`] with
//!   fixed decimals, [`NavReader`].
//! - [`error`]: [`ReadError`] (file, line and reason) and [`WriteError`].
//! - [`text`]: the line machinery under every reader; [`fixed`]: number formatting.
//!
//! Readers are iterators that read one line at a time into a reused buffer: memory use does not
//! depend on the file size and nothing is allocated per line. A malformed line ends the
//! iteration with an error naming the file, the line and what is wrong.

pub mod error;
pub mod filtered;
pub mod fixed;
pub mod imu;
pub mod nav;
mod out;
pub mod text;

pub use error::{LineError, ReadError, WriteError};
pub use filtered::{FilteredReader, FilteredRecord, FilteredRow, FilteredWriter, NavBlock};
pub use imu::{ImuFormat, ImuFormatChoice, ImuReader, ImuRecord, ImuWriter};
pub use nav::{NavFormat, NavReader, NavRecord, NavRow, NavWriter};
pub use text::NonFinitePolicy;
