//! Settings of the aiding filter, in SI units (the TOML layer in [`crate::config`] fills them).

use nalgebra::{Matrix3, Vector3};

use crate::imu::ImuErrors;
use crate::measurements::stationary::DetectorConfig;
use crate::mech::NavState;

/// How the heading is found at start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeadingSource {
    /// Gyrocompass when the gyros can (predicted sigma below the limit), otherwise the GNSS
    /// course once moving.
    Auto,
    /// Always gyrocompass.
    Gyrocompass,
    /// Always wait for the GNSS course.
    GnssCourse,
    /// A fixed yaw (rad), e.g. typed in or from a heading sensor at start.
    Fixed(f64),
}

/// Initialisation settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignConfig {
    /// A full initial state instead of automatic alignment (with its one-sigma uncertainty:
    /// position m, velocity m/s, attitude rad).
    pub given: Option<(NavState, [f64; 3])>,
    /// Stationary time used for levelling (s).
    pub level_time_s: f64,
    /// Heading source.
    pub heading: HeadingSource,
    /// Largest predicted gyrocompass sigma accepted by [`HeadingSource::Auto`] (rad).
    pub max_gyrocompass_sigma: f64,
    /// GNSS horizontal speed above which the course gives the heading (m/s).
    pub min_course_speed_mps: f64,
    /// Heading uncertainty added to the course's own (sideslip, rad).
    pub course_extra_sigma: f64,
}

/// GNSS aiding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssConfig {
    /// Use GNSS positions.
    pub position: bool,
    /// Use GNSS velocities.
    pub velocity: bool,
    /// Antenna position in the body frame (m).
    pub lever_arm_b: Vector3<f64>,
    /// Multiplies the sigmas of every fix.
    pub sigma_scale: f64,
    /// Smallest position sigma used (m); smaller reported sigmas are raised to it.
    pub min_sigma_pos_m: f64,
    /// Smallest velocity sigma used (m/s).
    pub min_sigma_vel_mps: f64,
    /// NIS gate probability (chi-square, 3 degrees of freedom).
    pub gate_prob: f64,
    /// Consecutive rejected positions after which the covariance is inflated to re-acquire.
    pub reacquire_after: u32,
}

/// Zero-velocity and zero-rate updates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZuptConfig {
    /// ZUPT on.
    pub enabled: bool,
    /// ZARU on.
    pub zaru: bool,
    /// ZUPT velocity sigma (m/s).
    pub sigma_mps: f64,
    /// ZARU rate sigma (rad/s).
    pub zaru_sigma_rps: f64,
    /// Time between updates while stationary (s).
    pub interval_s: f64,
    /// Detector window (s).
    pub window_s: f64,
    /// Detector settings.
    pub detector: DetectorConfig,
    /// No ZUPT when the estimated speed is above this (m/s).
    pub max_speed_mps: f64,
    /// No ZUPT when the latest GNSS speed is above this (m/s).
    pub max_gnss_speed_mps: f64,
}

/// Non-holonomic constraints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NhcConfig {
    /// On.
    pub enabled: bool,
    /// Lateral and vertical velocity sigma (m/s).
    pub sigma_mps: f64,
    /// Time between updates (s).
    pub interval_s: f64,
    /// Only above this speed (m/s).
    pub min_speed_mps: f64,
}

/// Known-height aiding: the vehicle stays at one ellipsoidal height (a ship, a flat site).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnownHeight {
    /// The height (m).
    pub h_m: f64,
    /// One sigma (m).
    pub sigma_m: f64,
    /// Time between updates (s).
    pub interval_s: f64,
}

/// Everything the aiding filter needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AidingConfig {
    /// IMU error model (noise and bias model of the filter).
    pub imu: ImuErrors,
    /// Nominal IMU sample interval (s).
    pub imu_dt: f64,
    /// Delayed-fusion horizon (s): the filter runs this far behind the newest IMU epoch, and a
    /// measurement older than this when it arrives is rejected.
    pub horizon_s: f64,
    /// A correction takes effect this long after the newest IMU epoch when it is issued (s).
    pub apply_delay_s: f64,
    /// Covariance propagated every this many IMU epochs (default 8: at 200 Hz, 25 Hz, which
    /// changes no estimate or NEES by 1 % against every epoch; `tests/aided_drive.rs`).
    pub cov_decimation: usize,
    /// Rotation from the IMU body frame to the vehicle frame.
    pub c_b_v: Matrix3<f64>,
    /// Initialisation.
    pub align: AlignConfig,
    /// GNSS.
    pub gnss: GnssConfig,
    /// ZUPT and ZARU.
    pub zupt: ZuptConfig,
    /// NHC.
    pub nhc: NhcConfig,
    /// NIS gate probability of altitude and heading updates (1 degree of freedom).
    pub scalar_gate_prob: f64,
    /// Length of the windows over which the degree of observability of each state is
    /// measured (s); 0 turns the measurement off.
    pub observability_window_s: f64,
    /// Adapt the IMU noise (rest statistics, GNSS innovations); the datasheet is the floor.
    pub adaptive_noise: bool,
    /// Known-height aiding, when on.
    pub known_height: Option<KnownHeight>,
}

impl AidingConfig {
    /// Defaults for an IMU with error model `imu` sampled every `imu_dt` seconds: GNSS position
    /// and velocity, ZUPT and ZARU on, NHC off, automatic alignment. Every value is documented
    /// with its TOML key in `config/navd.toml`.
    pub fn defaults(imu: ImuErrors, imu_dt: f64) -> Self {
        let per_sample = |density: f64, floor: f64| (density / imu_dt.sqrt()).max(floor);
        let interval_s: f64 = 0.1;
        Self {
            imu,
            imu_dt,
            horizon_s: 0.5,
            apply_delay_s: 0.02,
            cov_decimation: 8,
            c_b_v: Matrix3::identity(),
            align: AlignConfig {
                given: None,
                level_time_s: 10.0,
                heading: HeadingSource::Auto,
                max_gyrocompass_sigma: 3f64.to_radians(),
                min_course_speed_mps: 1.0,
                course_extra_sigma: 0.5f64.to_radians(),
            },
            gnss: GnssConfig {
                position: true,
                velocity: true,
                lever_arm_b: Vector3::zeros(),
                sigma_scale: 1.0,
                min_sigma_pos_m: 0.02,
                min_sigma_vel_mps: 0.005,
                gate_prob: 0.9999,
                reacquire_after: 5,
            },
            zupt: ZuptConfig {
                enabled: true,
                zaru: true,
                sigma_mps: 0.01,
                zaru_sigma_rps: (imu.gyro.white / interval_s.sqrt()).max(1e-5),
                interval_s,
                window_s: 1.0,
                detector: DetectorConfig {
                    sigma_f: per_sample(imu.accel.white, 1e-3),
                    sigma_w: per_sample(imu.gyro.white, 1e-4),
                    threshold: 3.0,
                },
                max_speed_mps: 0.5,
                max_gnss_speed_mps: 0.3,
            },
            nhc: NhcConfig {
                enabled: false,
                sigma_mps: 0.1,
                interval_s,
                min_speed_mps: 1.0,
            },
            scalar_gate_prob: 0.9999,
            observability_window_s: 10.0,
            adaptive_noise: true,
            known_height: None,
        }
    }
}
