//! File formats shared by `navd-sim`, `navd-replay` and `navd-eval`: readers and writers of
//! IMU files (our CSV and KF-GINS text) and navigation-solution files (nav CSV and KF-GINS nav
//! text).
//!
//! - [`imu`]: `imu.csv` (rates), `imu_increments.csv` and KF-GINS IMU text; streaming
//!   [`ImuReader`] with format detection, lossless [`ImuWriter`].
//! - [`nav`]: nav CSV (the `truth.csv` columns) and KF-GINS nav text; [`NavWriter`] with
//!   fixed decimals, [`NavReader`].
//! - [`error`]: [`ReadError`] (file, line and reason) and [`WriteError`].
//! - [`text`]: the line machinery under every reader; [`fixed`]: number formatting.
//!
//! Readers are iterators that read one line at a time into a reused buffer: memory use does not
//! depend on the file size and nothing is allocated per line. A malformed line ends the
//! iteration with an error naming the file, the line and what is wrong; in lenient mode
//! ([`skip`]) it is skipped and counted instead.

pub mod error;
pub mod fixed;
pub mod imu;
pub mod nav;
mod out;
pub mod skip;
pub mod text;

pub use error::{LineError, ReadError, WriteError};
pub use imu::{ImuFormat, ImuFormatChoice, ImuReader, ImuRecord, ImuWriter};
pub use nav::{NavFormat, NavReader, NavRecord, NavRow, NavWriter};
pub use skip::SkippedLines;
pub use text::NonFinitePolicy;
