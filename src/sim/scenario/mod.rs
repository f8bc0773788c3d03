//! A validated simulation scenario in SI units, and how to load one from TOML.
//!
//! The TOML schema (every key, its unit and default) is [`schema`]; the examples under
//! `config/sim/` comment every key. Loading ([`validate`]) checks every value and reports the
//! first problem as a [`ScenarioError`] naming the file, the line and the key.

pub mod schema;
pub mod validate;

use std::path::Path;

use nalgebra::Vector3;

use super::profile::{MotionStart, SegmentCommand};
use super::stamps::StampConfig;
use super::vibration::VibrationConfig;
use crate::attitude::Euler;
use crate::earth::Geodetic;
use crate::imu::{ImuErrorSpec, ImuErrors};

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read the scenario: {error}")]
    Io {
        /// File name.
        file: String,
        /// The underlying error (in the message, so not also reported as the source).
        error: std::io::Error,
    },
    /// The TOML is malformed or has an unknown key, a missing key or a value of the wrong type;
    /// toml's message carries the line and column.
    #[error("{file}: {message}")]
    Toml {
        /// File name.
        file: String,
        /// toml's error message (with line, column and the offending text).
        message: String,
    },
    /// A value is out of its valid range or inconsistent with the others.
    #[error("{file}:{line}: {key}: {reason}")]
    Invalid {
        /// File name.
        file: String,
        /// 1-based line of the table holding the key.
        line: usize,
        /// The key (with its table path).
        key: String,
        /// What is wrong.
        reason: String,
    },
}

/// Initial state of the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartState {
    /// Time of the first epoch (s).
    pub t0: f64,
    /// Position of the IMU.
    pub pos: Geodetic,
    /// Attitude (pitch is the initial slope, yaw the initial heading; roll a constant offset).
    pub euler: Euler,
    /// Initial speed along the body forward axis (m/s).
    pub speed: f64,
}

/// The IMU: rate, quadrature substeps, error model, vibration and stamp jitter.
#[derive(Debug, Clone, PartialEq)]
pub struct ImuConfig {
    /// Output rate (Hz).
    pub rate_hz: f64,
    /// Integration substeps per IMU interval (even, for Simpson's rule).
    pub substeps: usize,
    /// When false the IMU outputs the exact truth (no errors at all).
    pub errors_enabled: bool,
    /// The datasheet error model as written.
    pub spec: ImuErrorSpec,
    /// The same in SI units.
    pub errors: ImuErrors,
    /// Seed of the error draws.
    pub seed: u64,
    /// Exact gyro turn-on bias replacing the drawn one (rad/s), from `[imu.turn_on_bias]`.
    pub turn_on_bias_gyro: Option<Vector3<f64>>,
    /// Exact accelerometer turn-on bias replacing the drawn one (m/s^2).
    pub turn_on_bias_accel: Option<Vector3<f64>>,
    /// Vibration added to the sensor input, from `[imu.vibration]` (none when absent).
    pub vibration: Option<VibrationConfig>,
    /// Jitter of the reported stamps, from `[imu.timestamps]` (exact stamps when absent).
    pub stamps: Option<StampConfig>,
}

impl ImuConfig {
    /// The IMU interval (s).
    pub fn dt(&self) -> f64 {
        1.0 / self.rate_hz
    }
}

/// A time interval without GNSS fixes, `[start, end]` (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outage {
    /// First time without fixes (s).
    pub start: f64,
    /// Last time without fixes (s).
    pub end: f64,
}

impl Outage {
    /// True when `t` lies inside the outage (ends included).
    pub fn contains(&self, t: f64) -> bool {
        t >= self.start && t <= self.end
    }
}

/// The GNSS receiver.
#[derive(Debug, Clone, PartialEq)]
pub struct GnssConfig {
    /// Fix rate (Hz).
    pub rate_hz: f64,
    /// Offset of the measurement times: fixes at `t0 + offset + j / rate` (s).
    pub offset_s: f64,
    /// Horizontal (north and east) position sigma (m).
    pub sigma_h_m: f64,
    /// Vertical position sigma (m).
    pub sigma_v_m: f64,
    /// Velocity sigma per NED axis (m/s).
    pub sigma_vel_mps: f64,
    /// Antenna position in the body frame relative to the IMU (m).
    pub lever_arm_b: Vector3<f64>,
    /// Delivery delay after the measurement time (s).
    pub latency_s: f64,
    /// When false the fixes are exact (the sigmas are still written).
    pub noise_enabled: bool,
    /// Seed of the noise draws.
    pub seed: u64,
    /// Intervals without fixes.
    pub outages: Vec<Outage>,
}

/// A complete validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Label (defaults to the file stem).
    pub name: String,
    /// Initial state.
    pub start: StartState,
    /// Bank-model gain: roll per lateral acceleration (rad per m/s^2).
    pub roll_gain: f64,
    /// The motion segments in order.
    pub segments: Vec<SegmentCommand>,
    /// The IMU.
    pub imu: ImuConfig,
    /// The GNSS receiver, if any.
    pub gnss: Option<GnssConfig>,
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|error| ScenarioError::Io {
            file: file.clone(),
            error,
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Self::from_toml(&text, &file, &stem)
    }

    /// Validates a scenario from TOML text; `file` names it in errors, `default_name` is the
    /// label when the text has no `name`.
    pub fn from_toml(text: &str, file: &str, default_name: &str) -> Result<Self, ScenarioError> {
        validate::parse(text, file, default_name)
    }

    /// Total duration of the segments (s).
    pub fn duration(&self) -> f64 {
        self.segments.iter().map(|s| s.duration()).sum()
    }

    /// The initial conditions of the commanded motion.
    pub fn motion_start(&self) -> MotionStart {
        MotionStart {
            t0: self.start.t0,
            speed: self.start.speed,
            yaw: self.start.euler.yaw,
            slope: self.start.euler.pitch,
            roll: self.start.euler.roll,
            roll_gain: self.roll_gain,
        }
    }
}
