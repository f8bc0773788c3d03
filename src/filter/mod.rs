//! The aided-navigation error-state Kalman filter (Farrell section 11.7, INS aiding), split in
//! the two halves the daemon runs in two threads and the replay runs in lock-step:
//!
//! - [`nominal::Nominal`]: per IMU sample, removes the estimated sensor errors, integrates the
//!   mechanization and applies due corrections (no covariance work);
//! - [`aiding::Aiding`]: follows the nominal's [`records::EpochRecord`]s a fixed horizon behind,
//!   propagates the error covariance, fuses every measurement at its own time and answers with
//!   [`records::Correction`]s (closed-loop feedback of the estimated errors).

pub mod aiding;
pub mod config;
pub mod epoch;
pub mod navigator;
pub mod nominal;
pub mod records;
pub mod sensors;
pub mod smoother;
pub mod status;
pub mod update;
