//! The scenario TOML schema: the file as written, before validation ([`super::validate`]).
//!
//! ```toml
//! name = "drive"                  # optional label (default: the file stem)
//! [start]                         # initial state
//! t_s = 0.0                       # time of the first epoch (s), default 0
//! lat_deg = 30.5                  # latitude (deg), |lat| <= 89
//! lon_deg = 114.3                 # longitude (deg), [-180, 180]
//! h_m = 20.0                      # ellipsoidal height (m)
//! roll_deg = 0.0                  # roll offset (deg), default 0
//! pitch_deg = 0.0                 # initial slope (deg), default 0
//! yaw_deg = 45.0                  # initial heading (deg), default 0
//! speed_mps = 0.0                 # initial speed (m/s), default 0
//! [motion]                        # optional
//! ramp_s = 2.0                    # default ramp of every pulse (s), default 2
//! roll_per_lateral_accel_deg_per_mps2 = 0.0   # bank model gain, default 0 (no roll)
//! [[segment]]                     # one table per segment, in order
//! kind = "turn"                   # static | accelerate | turn | climb | hold
//! duration_s = 10.0               # (s) > 0
//! angle_deg = 90.0                # turn: heading change, or yaw_rate_deg_s = plateau rate
//! # speed_mps (accelerate), slope_deg (climb), ramp_s (any pulse) as applicable
//! [imu]
//! rate_hz = 200.0                 # output rate (Hz)
//! substeps = 8                    # quadrature substeps per interval (even, 2..=64), default 8
//! errors_enabled = true           # default true
//! seed = 1                        # default 1
//! [imu.errors.gyro]               # navd::imu::ImuErrorSpec (datasheet units)
//! [imu.errors.accel]
//! [imu.turn_on_bias]              # optional: exact turn-on biases replacing the drawn ones
//! gyro_deg_per_h = [80.0, -250.0, -620.0]   # optional (drawn): per axis (deg/h)
//! accel_mg = [3.0, -2.0, 4.0]     # optional (drawn): per axis (mg)
//! [imu.vibration]                 # optional: no table, no vibration (super::super::vibration)
//! engine_freq_hz = 27.0           # engine line at rest (Hz), [0.1, 1e4]
//! engine_freq_per_speed_hz_per_mps = 0.0  # its change with speed (Hz per m/s), default 0
//! engine_freq_wander_hz = 0.3     # RMS wander of the engine speed (Hz), default 0
//! engine_freq_wander_time_s = 2.0 # its correlation time (s), > 0 when there is a wander
//! engine_gyro_rms_deg_s = [0.4, 2.4, 0.1]   # per-axis RMS of the line (deg/s), default 0
//! engine_accel_rms_mps2 = [0.07, 0.1, 0.6]  # per-axis RMS of the line (m/s^2), default 0
//! road_gyro_rms_deg_s = [0.2, 0.4, 0.2]     # per-axis RMS of road noise at the reference speed
//! road_accel_rms_mps2 = [0.2, 0.2, 0.6]     #   (deg/s, m/s^2), default 0; scales with speed
//! road_ref_speed_mps = 20.0       # reference speed (m/s) > 0, default 20
//! road_bandwidth_hz = 30.0        # corner of the road noise's first-order spectrum, default 30
//! seed = 3                        # default 3
//! [imu.timestamps]                # optional: no table, exact stamps (super::super::stamps)
//! jitter_rms_us = 300.0           # RMS stamp jitter (us), at most dt / 10, default 0
//! resolution_us = 0.0             # stamp resolution (us), at most dt / 4, default 0 = none
//! seed = 4                        # default 4
//! [gnss]                          # optional: no table, no GNSS
//! rate_hz = 1.0                   # (Hz) <= IMU rate
//! offset_s = 0.0                  # measurement times t0 + offset + j / rate, [0, 1/rate)
//! sigma_h_m = 1.5                 # north/east position sigma (m) > 0
//! sigma_v_m = 2.0                 # down position sigma (m) > 0
//! sigma_vel_mps = 0.05            # velocity sigma per axis (m/s) > 0
//! lever_arm_b_m = [0.0, 0.0, 0.0] # antenna in the body frame (m), default 0
//! latency_s = 0.0                 # delivery delay (s) >= 0, default 0
//! noise_enabled = true            # default true
//! seed = 2                        # default 2
//! [[gnss.outage]]                 # optional, any number
//! start_s = 300.0                 # no fix with start_s <= t <= end_s
//! end_s = 360.0
//! ```

use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

use crate::imu::ImuErrorSpec;

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileSpec {
    pub(super) name: Option<String>,
    pub(super) start: Spanned<StartSpec>,
    pub(super) motion: Option<Spanned<MotionSpec>>,
    pub(super) segment: Vec<Spanned<SegmentSpec>>,
    pub(super) imu: Spanned<ImuSpec>,
    pub(super) gnss: Option<Spanned<GnssSpec>>,
}

/// `[start]`: the initial state.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StartSpec {
    #[serde(default)]
    pub(super) t_s: f64,
    pub(super) lat_deg: f64,
    pub(super) lon_deg: f64,
    pub(super) h_m: f64,
    #[serde(default)]
    pub(super) roll_deg: f64,
    #[serde(default)]
    pub(super) pitch_deg: f64,
    #[serde(default)]
    pub(super) yaw_deg: f64,
    #[serde(default)]
    pub(super) speed_mps: f64,
}

pub(super) fn default_ramp() -> f64 {
    2.0
}

/// `[motion]`: ramp time and bank model.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MotionSpec {
    #[serde(default = "default_ramp")]
    pub(super) ramp_s: f64,
    #[serde(default)]
    pub(super) roll_per_lateral_accel_deg_per_mps2: f64,
}

/// `kind` of a segment.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub(super) enum Kind {
    Static,
    Accelerate,
    Turn,
    Climb,
    Hold,
}

/// One `[[segment]]`; which optional keys apply depends on `kind`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SegmentSpec {
    pub(super) kind: Kind,
    pub(super) duration_s: f64,
    pub(super) speed_mps: Option<f64>,
    pub(super) angle_deg: Option<f64>,
    pub(super) yaw_rate_deg_s: Option<f64>,
    pub(super) slope_deg: Option<f64>,
    pub(super) ramp_s: Option<f64>,
}

pub(super) fn default_substeps() -> usize {
    8
}
pub(super) fn default_true() -> bool {
    true
}
pub(super) fn default_imu_seed() -> u64 {
    1
}
pub(super) fn default_gnss_seed() -> u64 {
    2
}

/// `[imu]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ImuSpec {
    pub(super) rate_hz: f64,
    #[serde(default = "default_substeps")]
    pub(super) substeps: usize,
    #[serde(default = "default_true")]
    pub(super) errors_enabled: bool,
    #[serde(default = "default_imu_seed")]
    pub(super) seed: u64,
    #[serde(default)]
    pub(super) errors: ImuErrorSpec,
    pub(super) turn_on_bias: Option<TurnOnBiasSpec>,
    pub(super) vibration: Option<VibrationSpec>,
    pub(super) timestamps: Option<TimestampSpec>,
}

/// `[imu.turn_on_bias]`: exact turn-on biases per axis.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TurnOnBiasSpec {
    pub(super) gyro_deg_per_h: Option<[f64; 3]>,
    pub(super) accel_mg: Option<[f64; 3]>,
}

pub(super) fn default_road_ref_speed() -> f64 {
    20.0
}
pub(super) fn default_road_bandwidth() -> f64 {
    30.0
}
pub(super) fn default_vibration_seed() -> u64 {
    3
}
pub(super) fn default_stamp_seed() -> u64 {
    4
}

/// `[imu.vibration]`: engine line and road noise (datasheet-style units).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct VibrationSpec {
    pub(super) engine_freq_hz: f64,
    #[serde(default)]
    pub(super) engine_freq_per_speed_hz_per_mps: f64,
    #[serde(default)]
    pub(super) engine_freq_wander_hz: f64,
    #[serde(default)]
    pub(super) engine_freq_wander_time_s: f64,
    #[serde(default)]
    pub(super) engine_gyro_rms_deg_s: [f64; 3],
    #[serde(default)]
    pub(super) engine_accel_rms_mps2: [f64; 3],
    #[serde(default)]
    pub(super) road_gyro_rms_deg_s: [f64; 3],
    #[serde(default)]
    pub(super) road_accel_rms_mps2: [f64; 3],
    #[serde(default = "default_road_ref_speed")]
    pub(super) road_ref_speed_mps: f64,
    #[serde(default = "default_road_bandwidth")]
    pub(super) road_bandwidth_hz: f64,
    #[serde(default = "default_vibration_seed")]
    pub(super) seed: u64,
}

/// `[imu.timestamps]`: jitter and resolution of the IMU stamps.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TimestampSpec {
    #[serde(default)]
    pub(super) jitter_rms_us: f64,
    #[serde(default)]
    pub(super) resolution_us: f64,
    #[serde(default = "default_stamp_seed")]
    pub(super) seed: u64,
}

impl ImuSpec {
    /// Span of the `[imu.errors.<triad>]` header when the file has one, else of `[imu]`.
    pub(super) fn errors_span(&self, triad: &str, imu: &Range<usize>, text: &str) -> Range<usize> {
        table_span(&format!("errors.{triad}"), imu, text)
    }
}

/// Span of the `[imu.<table>]` header when the file has one, else `imu` (the `[imu]` span).
pub(super) fn table_span(table: &str, imu: &Range<usize>, text: &str) -> Range<usize> {
    let header = format!("[imu.{table}]");
    match text.find(&header) {
        Some(i) => i..i + header.len(),
        None => imu.clone(),
    }
}

/// One `[[gnss.outage]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct OutageSpec {
    pub(super) start_s: f64,
    pub(super) end_s: f64,
}

/// `[gnss]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct GnssSpec {
    pub(super) rate_hz: f64,
    #[serde(default)]
    pub(super) offset_s: f64,
    pub(super) sigma_h_m: f64,
    pub(super) sigma_v_m: f64,
    pub(super) sigma_vel_mps: f64,
    #[serde(default)]
    pub(super) lever_arm_b_m: [f64; 3],
    #[serde(default)]
    pub(super) latency_s: f64,
    #[serde(default = "default_true")]
    pub(super) noise_enabled: bool,
    #[serde(default = "default_gnss_seed")]
    pub(super) seed: u64,
    #[serde(default)]
    pub(super) outage: Vec<Spanned<OutageSpec>>,
}
