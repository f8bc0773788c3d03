//! Instrument error models (Farrell section 11.5 "instrument error models").
//!
//! For each sensor triad the output is modelled, per axis, as
//! `y = (1 + s) x + M x + b(t) + w`, with
//! - `w`: white noise, the angle or velocity random walk of the integrated output (ARW, VRW);
//! - `b(t) = b_0 + b_gm(t) + b_rw(t)`: a random constant (turn-on bias), a first-order
//!   Gauss-Markov process with correlation time `tau` (bias instability) and a random walk;
//! - `s`: scale-factor error (random constant);
//! - `M`: misalignment / non-orthogonality (random constant, off-diagonal).
//!
//! [`ImuErrorSpec`] ([`GyroErrorSpec`], [`AccelErrorSpec`]) holds the datasheet values as written in TOML (deg/h, deg/sqrt(h), mg,
//! m/s/sqrt(h), ppm, mrad, s); [`ImuErrors`] is the same model in SI, used by the simulator, the
//! error-state model and the covariance analysis. All values are one-sigma per axis.

use serde::{Deserialize, Serialize};

use crate::units;

/// Datasheet description of the gyro triad (all fields optional, default 0 = absent).
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GyroErrorSpec {
    /// Turn-on bias, random constant (deg/h).
    #[serde(default)]
    pub bias_deg_per_h: f64,
    /// Angle random walk (deg/sqrt(h)).
    #[serde(default)]
    pub arw_deg_per_sqrt_h: f64,
    /// Bias instability, Gauss-Markov steady-state sigma (deg/h).
    #[serde(default)]
    pub bias_instability_deg_per_h: f64,
    /// Rate random walk ((deg/h)/sqrt(h)).
    #[serde(default)]
    pub rate_random_walk_deg_per_h_per_sqrt_h: f64,
    /// Correlation time of the bias instability (s); 0 means "not given" and is only allowed
    /// when there is no bias instability.
    #[serde(default)]
    pub bias_correlation_time_s: f64,
    /// Scale-factor error (ppm).
    #[serde(default)]
    pub scale_factor_ppm: f64,
    /// Axis misalignment / non-orthogonality (mrad).
    #[serde(default)]
    pub misalignment_mrad: f64,
}

/// Datasheet description of the accelerometer triad (all fields optional, default 0 = absent).
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AccelErrorSpec {
    /// Turn-on bias, random constant (mg).
    #[serde(default)]
    pub bias_mg: f64,
    /// Velocity random walk ((m/s)/sqrt(h)).
    #[serde(default)]
    pub vrw_m_per_s_per_sqrt_h: f64,
    /// Bias instability, Gauss-Markov steady-state sigma (mg).
    #[serde(default)]
    pub bias_instability_mg: f64,
    /// Acceleration random walk (mg/sqrt(h)).
    #[serde(default)]
    pub accel_random_walk_mg_per_sqrt_h: f64,
    /// Correlation time of the bias instability (s); 0 means "not given" and is only allowed
    /// when there is no bias instability.
    #[serde(default)]
    pub bias_correlation_time_s: f64,
    /// Scale-factor error (ppm).
    #[serde(default)]
    pub scale_factor_ppm: f64,
    /// Axis misalignment / non-orthogonality (mrad).
    #[serde(default)]
    pub misalignment_mrad: f64,
}

/// Datasheet description of an IMU: one spec per triad, `[gyro]` and `[accel]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ImuErrorSpec {
    /// Gyro triad.
    #[serde(default)]
    pub gyro: GyroErrorSpec,
    /// Accelerometer triad.
    #[serde(default)]
    pub accel: AccelErrorSpec,
}

/// One sensor triad's error model in SI units (gyro: rad, s; accelerometer: m, s).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SensorErrors {
    /// Turn-on bias sigma (rad/s or m/s^2).
    pub bias: f64,
    /// White-noise density: ARW (rad/sqrt(s)) or VRW ((m/s)/sqrt(s)).
    pub white: f64,
    /// Gauss-Markov bias sigma (rad/s or m/s^2).
    pub gm_sigma: f64,
    /// Gauss-Markov correlation time (s), `f64::INFINITY` when there is none.
    pub gm_tau: f64,
    /// Bias random-walk density ((rad/s)/sqrt(s) or (m/s^2)/sqrt(s)).
    pub random_walk: f64,
    /// Scale-factor sigma (dimensionless).
    pub scale: f64,
    /// Misalignment sigma (rad).
    pub misalignment: f64,
}

impl SensorErrors {
    /// Power spectral density of the Gauss-Markov driving noise, `2 sigma^2 / tau`, so that the
    /// process `db/dt = -b / tau + w` has steady-state variance `sigma^2`.
    pub fn gm_psd(&self) -> f64 {
        if self.gm_tau.is_finite() && self.gm_tau > 0.0 {
            2.0 * self.gm_sigma * self.gm_sigma / self.gm_tau
        } else {
            0.0
        }
    }

    /// PSD driving the bias state of an error-state filter that lumps the Gauss-Markov and
    /// random-walk parts into one process.
    pub fn bias_psd(&self) -> f64 {
        self.gm_psd() + self.random_walk * self.random_walk
    }

    /// Initial variance of that lumped bias state: turn-on bias plus the Gauss-Markov part.
    pub fn bias_var0(&self) -> f64 {
        self.bias * self.bias + self.gm_sigma * self.gm_sigma
    }
}

/// The IMU error model in SI units.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ImuErrors {
    /// Gyro triad (rad, s).
    pub gyro: SensorErrors,
    /// Accelerometer triad (m, s).
    pub accel: SensorErrors,
}

/// A datasheet value that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ErrorSpecError {
    /// A value is negative or not finite.
    #[error("{triad}.{key} = {value} must be finite and not negative")]
    Invalid {
        /// "gyro" or "accel".
        triad: &'static str,
        /// The TOML key.
        key: &'static str,
        /// The value given.
        value: f64,
    },
    /// Bias instability was given without a correlation time.
    #[error("{triad}.bias_instability needs {triad}.bias_correlation_time_s > 0")]
    MissingCorrelationTime {
        /// "gyro" or "accel".
        triad: &'static str,
    },
}

/// Checks that each `(key, value)` is finite and not negative, and that a bias instability
/// comes with its correlation time.
fn check_values(
    triad: &'static str,
    fields: &[(&'static str, f64)],
    has_gm: bool,
    tau: f64,
) -> Result<(), ErrorSpecError> {
    for &(key, value) in fields {
        if !value.is_finite() || value < 0.0 {
            return Err(ErrorSpecError::Invalid { triad, key, value });
        }
    }
    if has_gm && tau <= 0.0 {
        return Err(ErrorSpecError::MissingCorrelationTime { triad });
    }
    Ok(())
}

/// The parts common to both triads: correlation time, scale factor, misalignment.
fn common(tau_s: f64, scale_factor_ppm: f64, misalignment_mrad: f64) -> SensorErrors {
    SensorErrors {
        gm_tau: if tau_s > 0.0 { tau_s } else { f64::INFINITY },
        scale: units::ppm_to_ratio(scale_factor_ppm),
        misalignment: misalignment_mrad * 1e-3,
        ..SensorErrors::default()
    }
}

impl GyroErrorSpec {
    fn to_si(self) -> Result<SensorErrors, ErrorSpecError> {
        check_values(
            "gyro",
            &[
                ("bias_deg_per_h", self.bias_deg_per_h),
                ("arw_deg_per_sqrt_h", self.arw_deg_per_sqrt_h),
                (
                    "bias_instability_deg_per_h",
                    self.bias_instability_deg_per_h,
                ),
                (
                    "rate_random_walk_deg_per_h_per_sqrt_h",
                    self.rate_random_walk_deg_per_h_per_sqrt_h,
                ),
                ("bias_correlation_time_s", self.bias_correlation_time_s),
                ("scale_factor_ppm", self.scale_factor_ppm),
                ("misalignment_mrad", self.misalignment_mrad),
            ],
            self.bias_instability_deg_per_h > 0.0,
            self.bias_correlation_time_s,
        )?;
        Ok(SensorErrors {
            bias: units::deg_per_h_to_rad_per_s(self.bias_deg_per_h),
            white: units::deg_per_sqrt_h_to_rad_per_sqrt_s(self.arw_deg_per_sqrt_h),
            gm_sigma: units::deg_per_h_to_rad_per_s(self.bias_instability_deg_per_h),
            random_walk: units::deg_per_h_per_sqrt_h_to_rad_per_s_per_sqrt_s(
                self.rate_random_walk_deg_per_h_per_sqrt_h,
            ),
            ..common(
                self.bias_correlation_time_s,
                self.scale_factor_ppm,
                self.misalignment_mrad,
            )
        })
    }
}

impl AccelErrorSpec {
    fn to_si(self) -> Result<SensorErrors, ErrorSpecError> {
        check_values(
            "accel",
            &[
                ("bias_mg", self.bias_mg),
                ("vrw_m_per_s_per_sqrt_h", self.vrw_m_per_s_per_sqrt_h),
                ("bias_instability_mg", self.bias_instability_mg),
                (
                    "accel_random_walk_mg_per_sqrt_h",
                    self.accel_random_walk_mg_per_sqrt_h,
                ),
                ("bias_correlation_time_s", self.bias_correlation_time_s),
                ("scale_factor_ppm", self.scale_factor_ppm),
                ("misalignment_mrad", self.misalignment_mrad),
            ],
            self.bias_instability_mg > 0.0,
            self.bias_correlation_time_s,
        )?;
        Ok(SensorErrors {
            bias: units::mg_to_m_per_s2(self.bias_mg),
            white: units::m_per_s_per_sqrt_h_to_m_per_s_per_sqrt_s(self.vrw_m_per_s_per_sqrt_h),
            gm_sigma: units::mg_to_m_per_s2(self.bias_instability_mg),
            random_walk: units::mg_per_sqrt_h_to_m_per_s2_per_sqrt_s(
                self.accel_random_walk_mg_per_sqrt_h,
            ),
            ..common(
                self.bias_correlation_time_s,
                self.scale_factor_ppm,
                self.misalignment_mrad,
            )
        })
    }
}

impl ImuErrorSpec {
    /// Checks every value and converts to SI.
    pub fn to_si(&self) -> Result<ImuErrors, ErrorSpecError> {
        Ok(ImuErrors {
            gyro: self.gyro.to_si()?,
            accel: self.accel.to_si()?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn datasheet_units_convert_to_si() {
        let spec: ImuErrorSpec = toml::from_str(
            r#"
            [gyro]
            bias_deg_per_h = 5.0
            arw_deg_per_sqrt_h = 0.25
            bias_instability_deg_per_h = 3.5
            bias_correlation_time_s = 100.0
            [accel]
            bias_mg = 2.0
            vrw_m_per_s_per_sqrt_h = 0.03
            scale_factor_ppm = 300
            "#,
        )
        .unwrap();
        let e = spec.to_si().unwrap();
        assert!((e.gyro.bias - 5.0 * std::f64::consts::PI / 180.0 / 3600.0).abs() < 1e-18);
        assert!((e.gyro.white - 0.25 * std::f64::consts::PI / 180.0 / 60.0).abs() < 1e-18);
        assert!((e.accel.bias - 2e-3 * 9.80665).abs() < 1e-15);
        assert!((e.accel.white - 0.03 / 60.0).abs() < 1e-15);
        assert!((e.accel.scale - 3e-4).abs() < 1e-18);
        assert_eq!(e.accel.gm_tau, f64::INFINITY);
        // GM PSD gives back the steady-state variance: q tau / 2 = sigma^2.
        assert!((e.gyro.gm_psd() * 100.0 / 2.0 - e.gyro.gm_sigma.powi(2)).abs() < 1e-25);
    }

    #[test]
    fn bad_values_name_the_key() {
        let spec: ImuErrorSpec = toml::from_str("[gyro]\nbias_deg_per_h = -1.0\n").unwrap();
        let err = spec.to_si().unwrap_err().to_string();
        assert!(err.contains("gyro.bias_deg_per_h"), "{err}");
        let spec: ImuErrorSpec = toml::from_str("[accel]\nbias_instability_mg = 0.1\n").unwrap();
        assert!(spec.to_si().unwrap_err().to_string().contains("accel"));
        let e = toml::from_str::<ImuErrorSpec>("[gyro]\nbias_deg_per_hr = 1.0\n").unwrap_err();
        assert!(e.to_string().contains("bias_deg_per_hr"), "{e}");
        // A key of the other triad is an unknown key, not silently dropped.
        let e = toml::from_str::<ImuErrorSpec>("[accel]\nbias_deg_per_h = 1.0\n").unwrap_err();
        assert!(e.to_string().contains("bias_deg_per_h"), "{e}");
    }
}
