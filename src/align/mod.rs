//! Initialisation (Farrell section 11.6): coarse alignment of the attitude from the IMU alone
//! (levelling, gyrocompassing), heading from the GNSS course, and the initial uncertainty each
//! method leaves, which becomes the filter's initial covariance.

pub mod coarse;

pub use coarse::{
    gyrocompass, gyrocompass_sigma, level, level_sigma, level_with_known_force_and_yaw,
};
