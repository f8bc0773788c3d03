//! The filter's best estimate at one epoch, as the aiding filter hands it to the replay, the
//! daemon and the smoother (a plain value: it sits below the filter and the smoother).

use nalgebra::SMatrix;

use super::sensors::SensorEstimates;
use super::status::{AligningEstimate, Status};
use crate::mech::NavState;

/// The filter's best estimate at one (delayed) epoch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilteredEpoch {
    /// Epoch time (s).
    pub t: f64,
    /// Estimated state (nominal plus every known correction).
    pub state: NavState,
    /// Estimated sensor errors.
    pub sensors: SensorEstimates,
    /// Covariance of the position, velocity and attitude errors (NED; m, m/s, rad).
    pub p_nav: SMatrix<f64, 9, 9>,
    /// One-sigma of the sensor-error states: accelerometer bias, gyro bias, accelerometer and
    /// gyro scale factors (zero when not estimated).
    pub sigma_sensors: [f64; 12],
    /// Degree of observability of each error state over the last window, 0..1, in state
    /// order (`NaN` before the first window and for states not estimated); see
    /// [`crate::filter::config::AidingConfig::observability_window_s`].
    pub observability: [f64; 21],
    /// Status.
    pub status: Status,
    /// The nominal navigator had a state at this epoch (`state` holds it; false while the
    /// filter levels before its first start, when only `aligning` says what is known).
    pub nav_valid: bool,
    /// What is known while aligning (`AligningEstimate::NONE` once the filter runs).
    pub aligning: AligningEstimate,
}
