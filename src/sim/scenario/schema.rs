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
}

impl ImuSpec {
    /// Span of the `[imu.errors.<triad>]` header when the file has one, else of `[imu]`.
    pub(super) fn errors_span(&self, triad: &str, imu: &Range<usize>, text: &str) -> Range<usize> {
        let header = format!("[imu.errors.{triad}]");
        match text.find(&header) {
            Some(i) => i..i + header.len(),
            None => imu.clone(),
        }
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
