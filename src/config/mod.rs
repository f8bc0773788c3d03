//! The replay configuration file (`navd-replay --config FILE`), TOML.
//!
//! ```toml
//! [init]                      # initial navigation state at t_s
//! t_s = 0.0                   # s, in the IMU file's clock
//! lat_deg = 45.0              # geodetic latitude, deg
//! lon_deg = 7.0               # longitude, deg
//! h_m = 300.0                 # ellipsoidal height, m
//! v_n_mps = [0.0, 0.0, 0.0]   # velocity north, east, down, m/s
//! roll_deg = 0.0              # ZYX Euler angles of c_b_n, deg
//! pitch_deg = 0.0
//! yaw_deg = 90.0
//!
//! [mechanization]             # optional section
//! frame = "ned"               # "ned" (default) | "ecef" | "tangent" (origin at the initial position)
//! ```
//!
//! Unknown keys are rejected. A later issue adds the filter, GNSS and aiding sections to the
//! same file: [`ReplayConfig`] gets one optional field per section.

use std::path::Path;

use serde::Deserialize;
use thiserror::Error;

use crate::attitude::Euler;
use crate::earth::Geodetic;
use crate::mech::{MechKind, NavState};

pub mod aiding;
pub mod lines;

/// The whole replay configuration.
///
/// Without `[filter]` the replay is free-inertial and needs `[init]`. With `[filter]` it runs the
/// aided filter, configured by the other sections ([`aiding`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReplayConfig {
    /// Initial state (section `[init]`; required for free-inertial replay and for
    /// `[alignment] mode = "init"`).
    pub init: Option<InitConfig>,
    /// Mechanization (section `[mechanization]`, optional).
    #[serde(default)]
    pub mechanization: MechanizationConfig,
    /// `[filter]`: its presence turns the filter on.
    pub filter: Option<aiding::FilterSection>,
    /// `[imu]`.
    pub imu: Option<aiding::ImuSection>,
    /// `[vehicle]`.
    pub vehicle: Option<aiding::VehicleSection>,
    /// `[gnss]`.
    pub gnss: Option<aiding::GnssSection>,
    /// `[zupt]`.
    pub zupt: Option<aiding::ZuptSection>,
    /// `[nhc]`.
    pub nhc: Option<aiding::NhcSection>,
    /// `[alignment]`.
    pub alignment: Option<aiding::AlignmentSection>,
    /// `[altitude]`.
    pub altitude: Option<aiding::AltitudeSection>,
}

/// Section `[init]`: the initial navigation state, in file units.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitConfig {
    /// Time of the initial state (s).
    pub t_s: f64,
    /// Geodetic latitude (deg).
    pub lat_deg: f64,
    /// Longitude (deg).
    pub lon_deg: f64,
    /// Ellipsoidal height (m).
    pub h_m: f64,
    /// Velocity relative to the Earth, north-east-down (m/s).
    pub v_n_mps: [f64; 3],
    /// ZYX Euler roll (deg).
    pub roll_deg: f64,
    /// ZYX Euler pitch (deg).
    pub pitch_deg: f64,
    /// ZYX Euler yaw (deg).
    pub yaw_deg: f64,
}

/// Section `[mechanization]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MechanizationConfig {
    /// Frame of the mechanization: `"ned"` (default), `"ecef"` or `"tangent"`.
    #[serde(default)]
    pub frame: MechKind,
}

/// A configuration that cannot be used.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{file}: {source}")]
    Io {
        /// File name as given.
        file: String,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML or does not match the configuration schema (unknown key,
    /// missing key, wrong type); toml's message gives the line and column.
    #[error("{file}: {source}")]
    Toml {
        /// File name as given.
        file: String,
        /// toml's error, with line, column and the offending text.
        #[source]
        source: toml::de::Error,
    },
    /// A required key is missing.
    #[error("{file}: {key} is required")]
    Missing {
        /// File name as given.
        file: String,
        /// Dotted key.
        key: &'static str,
    },
    /// The IMU datasheet values are invalid.
    #[error("{file}: imu.{source}")]
    Imu {
        /// File name as given.
        file: String,
        /// The datasheet error.
        #[source]
        source: crate::imu::error_model::ErrorSpecError,
    },
    /// A value is out of its domain.
    #[error("{file}: {key} = {value}: {reason}")]
    Invalid {
        /// File name as given.
        file: String,
        /// Dotted key, e.g. `init.lat_deg`.
        key: &'static str,
        /// The value given.
        value: f64,
        /// The rule it breaks.
        reason: &'static str,
    },
}

impl ReplayConfig {
    /// Reads and checks the configuration file at `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ConfigError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            file: file.clone(),
            source,
        })?;
        Self::parse(&text, &file)
    }

    /// Parses and checks configuration text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, ConfigError> {
        let c: Self = toml::from_str(text).map_err(|source| ConfigError::Toml {
            file: file.to_owned(),
            source,
        })?;
        c.check(file)?;
        Ok(c)
    }

    /// The filter sections.
    pub fn aiding_sections(&self) -> aiding::AidingSections<'_> {
        aiding::AidingSections {
            filter: self.filter.as_ref(),
            imu: self.imu.as_ref(),
            vehicle: self.vehicle.as_ref(),
            gnss: self.gnss.as_ref(),
            zupt: self.zupt.as_ref(),
            nhc: self.nhc.as_ref(),
            alignment: self.alignment.as_ref(),
            altitude: self.altitude.as_ref(),
        }
    }

    /// The checked filter configuration, when `[filter]` is present.
    pub fn aiding(&self, file: &str) -> Result<Option<aiding::BuiltAiding>, ConfigError> {
        if self.filter.is_none() {
            return Ok(None);
        }
        let init = self.init.map(|i| i.nav_state());
        self.aiding_sections().build(init, file).map(Some)
    }

    fn check(&self, file: &str) -> Result<(), ConfigError> {
        if self.filter.is_some() {
            self.aiding(file)?;
        } else if self.init.is_none() {
            return Err(ConfigError::Missing {
                file: file.to_owned(),
                key: "init (free-inertial replay; add [filter] for the aided filter)",
            });
        }
        let Some(i) = &self.init else {
            return Ok(());
        };
        let invalid = |key, value, reason| ConfigError::Invalid {
            file: file.to_owned(),
            key,
            value,
            reason,
        };
        let finite: [(&'static str, f64); 10] = [
            ("init.t_s", i.t_s),
            ("init.lat_deg", i.lat_deg),
            ("init.lon_deg", i.lon_deg),
            ("init.h_m", i.h_m),
            ("init.v_n_mps[0]", i.v_n_mps[0]),
            ("init.v_n_mps[1]", i.v_n_mps[1]),
            ("init.v_n_mps[2]", i.v_n_mps[2]),
            ("init.roll_deg", i.roll_deg),
            ("init.pitch_deg", i.pitch_deg),
            ("init.yaw_deg", i.yaw_deg),
        ];
        for (key, value) in finite {
            if !value.is_finite() {
                return Err(invalid(key, value, "must be finite"));
            }
        }
        if i.lat_deg.abs() > 90.0 {
            return Err(invalid(
                "init.lat_deg",
                i.lat_deg,
                "must be within [-90, 90]",
            ));
        }
        if i.lat_deg.abs() == 90.0 && self.mechanization.frame == MechKind::Ned {
            return Err(invalid(
                "init.lat_deg",
                i.lat_deg,
                "the NED mechanization is undefined at the poles; use frame = \"ecef\"",
            ));
        }
        if i.pitch_deg.abs() > 90.0 {
            return Err(invalid(
                "init.pitch_deg",
                i.pitch_deg,
                "must be within [-90, 90]",
            ));
        }
        Ok(())
    }
}

impl InitConfig {
    /// The initial navigation state (SI, radians).
    pub fn nav_state(&self) -> NavState {
        NavState {
            t: self.t_s,
            pos: Geodetic::from_degrees(self.lat_deg, self.lon_deg, self.h_m),
            v_n: nalgebra::Vector3::from(self.v_n_mps),
            q_b_n: Euler::from_degrees(self.roll_deg, self.pitch_deg, self.yaw_deg).to_quat(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
        [init]
        t_s = 10.0
        lat_deg = 45.0
        lon_deg = 7.0
        h_m = 300.0
        v_n_mps = [1.0, 2.0, -0.5]
        roll_deg = 1.0
        pitch_deg = -2.0
        yaw_deg = 90.0
        [mechanization]
        frame = "tangent"
    "#;

    #[test]
    fn parses_and_converts_to_si() {
        let c = ReplayConfig::parse(GOOD, "good.toml").unwrap();
        assert_eq!(c.mechanization.frame, MechKind::Tangent);
        let s = c.init.unwrap().nav_state();
        assert_eq!(s.t, 10.0);
        assert!((s.pos.lat - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
        assert_eq!(s.v_n, nalgebra::Vector3::new(1.0, 2.0, -0.5));
        // Yaw 90 deg: the body forward axis points east.
        let e = s.q_b_n * nalgebra::Vector3::x();
        assert!(e.y > 0.99, "{e}");
    }

    #[test]
    fn mechanization_defaults_to_ned() {
        let text = GOOD.replace("[mechanization]\n        frame = \"tangent\"", "");
        let c = ReplayConfig::parse(&text, "x.toml").unwrap();
        assert_eq!(c.mechanization.frame, MechKind::Ned);
    }

    #[test]
    fn unknown_keys_are_rejected_with_file_and_line() {
        let text = GOOD.replace("yaw_deg = 90.0", "yaw_deg = 90.0\n        heading = 3.0");
        let e = ReplayConfig::parse(&text, "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bad.toml") && e.contains("heading") && e.contains("line 11"),
            "{e}"
        );
        let text = GOOD.replace("\"tangent\"", "\"enu\"");
        let e = ReplayConfig::parse(&text, "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("enu"), "{e}");
    }

    #[test]
    fn out_of_domain_values_name_the_key() {
        let text = GOOD.replace("lat_deg = 45.0", "lat_deg = 91.0");
        let e = ReplayConfig::parse(&text, "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("init.lat_deg"), "{e}");
        let text = GOOD
            .replace("lat_deg = 45.0", "lat_deg = 90.0")
            .replace("\"tangent\"", "\"ned\"");
        let e = ReplayConfig::parse(&text, "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("poles"), "{e}");
        let text = GOOD.replace("h_m = 300.0", "h_m = nan");
        let e = ReplayConfig::parse(&text, "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("init.h_m"), "{e}");
    }

    /// `config/replay_aided.toml` with one line replaced.
    fn aided_with(key_line: &str, new_line: &str) -> String {
        let text = include_str!("../../config/replay_aided.toml");
        let old = text
            .lines()
            .find(|l| l.starts_with(key_line))
            .expect("the key is in the example");
        text.replace(old, new_line)
    }

    #[test]
    fn filter_windows_beyond_the_bounds_are_rejected() {
        // Found by the replay_config fuzz target's inputs: each made `Aiding::new` overflow
        // its record count or allocate gigabytes.
        for (line, key) in [
            ("horizon_s = 1e300", "filter.horizon_s"),
            ("horizon_s = 1e5", "filter.horizon_s"),
            ("horizon_s = 10.5", "filter.horizon_s"),
            ("apply_delay_s = 1e300", "filter.apply_delay_s"),
            ("apply_delay_s = 1.5", "filter.apply_delay_s"),
        ] {
            let k = line.split(' ').next().unwrap();
            let e = ReplayConfig::parse(&aided_with(k, line), "w.toml")
                .unwrap_err()
                .to_string();
            assert!(e.contains(key) && e.contains("w.toml"), "{line}: {e}");
        }
        // 10 s + 1 s + 1 s at 100 kHz is 1.2 million records: too many; at 50 kHz it fits.
        let text = aided_with("horizon_s", "horizon_s = 10.0")
            .replace("apply_delay_s = 0.02", "apply_delay_s = 1.0");
        let fast = text.replace("rate_hz = 200.0", "rate_hz = 100000.0");
        let e = ReplayConfig::parse(&fast, "w.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("1048576 records"), "{e}");
        let ok = text.replace("rate_hz = 200.0", "rate_hz = 50000.0");
        let c = ReplayConfig::parse(&ok, "w.toml").unwrap();
        let b = c.aiding("w.toml").unwrap().unwrap();
        assert_eq!((b.cfg.horizon_s, b.cfg.apply_delay_s), (10.0, 1.0));
    }
}
