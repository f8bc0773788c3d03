//! The rotation from an IMU's sensor axes to navd's body axes (forward-right-down).
//!
//! [`SensorAxes`] holds the matrix `c_s_b` with `v_b = c_s_b * v_s` for every measured vector
//! (specific force and angular rate alike). It is given in one of two ways:
//!
//! - **roll, pitch, yaw in degrees** (`--rpy-deg ROLL,PITCH,YAW`, `rpy_deg = [r, p, y]`): ZYX
//!   Euler angles, `c_s_b = Rz(yaw) * Ry(pitch) * Rx(roll)`, the convention of
//!   [`crate::attitude::Euler`] with the sensor frame in the place of the body and the body in
//!   the place of NED: the angles are the sensor's orientation in the body frame. Each `R` is
//!   the right-handed (active) rotation of a vector about the axis; for example yaw 90 alone maps
//!   the sensor's x axis onto body y (right), roll 180 alone maps sensor z onto body -z (up).
//! - **the matrix** (`--axes`, `matrix = [[..], [..], [..]]`): the nine elements of `c_s_b`
//!   row by row, so that row `i` holds the sensor components of body axis `i`.
//!
//! A matrix must be a rotation: `c^T c = I` within [`ORTHONORMAL_TOLERANCE`] in every element,
//! and determinant +1 (a determinant of -1 is a reflection, a left-handed axes set). It is used
//! as given, not re-orthonormalised.
//!
//! The converter's TOML file (`navd-convert rtklib-imu --config FILE`) holds the rotation:
//!
//! ```toml
//! [axes]
//! rpy_deg = [180.0, 0.0, -90.0]   # or: matrix = [[0, -1, 0], [-1, 0, 0], [0, 0, -1]]
//! ```
//!
//! Unknown keys are refused; errors name the file, the line and the reason
//! ([`ConfigFileError`], as for the daemon's configuration).

use std::path::Path;
use std::str::FromStr;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use thiserror::Error;

use crate::attitude::Euler;
use crate::daemon::config::ConfigFileError;
use crate::units::rad_to_deg;

/// Largest accepted deviation of an element of `c^T c` from the identity.
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-6;

/// Why an axes rotation is refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AxesError {
    /// The text is not the expected list of numbers.
    #[error("`{text}`: expected {expected} numbers separated by commas")]
    List {
        /// The text given.
        text: String,
        /// How many numbers were expected.
        expected: usize,
    },
    /// An angle or element is NaN or infinite.
    #[error("not finite: {0:?}")]
    NonFinite(Vec<f64>),
    /// `c^T c` differs from the identity.
    #[error(
        "not a rotation: the rows are not orthonormal (c^T c differs from the identity by {deviation:.3e} > {ORTHONORMAL_TOLERANCE:e})"
    )]
    NotOrthonormal {
        /// Largest element of `|c^T c - I|`.
        deviation: f64,
    },
    /// The determinant is -1.
    #[error("not a rotation: determinant {det:.6} (a reflection, a left-handed axes set)")]
    Reflection {
        /// The determinant.
        det: f64,
    },
}

/// The sensor-to-body rotation `c_s_b` (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorAxes {
    c_s_b: Matrix3<f64>,
}

impl SensorAxes {
    /// Sensor axes that are the body axes.
    pub fn identity() -> Self {
        Self {
            c_s_b: Matrix3::identity(),
        }
    }

    /// `c_s_b = Rz(yaw) Ry(pitch) Rx(roll)` from angles in degrees.
    pub fn from_rpy_deg(rpy_deg: [f64; 3]) -> Result<Self, AxesError> {
        if !rpy_deg.iter().all(|x| x.is_finite()) {
            return Err(AxesError::NonFinite(rpy_deg.to_vec()));
        }
        let q = Euler::from_degrees(rpy_deg[0], rpy_deg[1], rpy_deg[2]).to_quat();
        Ok(Self {
            c_s_b: q.to_rotation_matrix().into_inner(),
        })
    }

    /// `c_s_b` given element by element; refused unless it is a rotation.
    pub fn from_matrix(c_s_b: Matrix3<f64>) -> Result<Self, AxesError> {
        if !c_s_b.iter().all(|x| x.is_finite()) {
            return Err(AxesError::NonFinite(
                c_s_b.transpose().iter().copied().collect(),
            ));
        }
        let deviation = (c_s_b.transpose() * c_s_b - Matrix3::identity()).amax();
        if deviation > ORTHONORMAL_TOLERANCE {
            return Err(AxesError::NotOrthonormal { deviation });
        }
        let det = c_s_b.determinant();
        if det < 0.0 {
            return Err(AxesError::Reflection { det });
        }
        Ok(Self { c_s_b })
    }

    /// `c_s_b` from its rows.
    pub fn from_rows(rows: [[f64; 3]; 3]) -> Result<Self, AxesError> {
        Self::from_matrix(Matrix3::from_fn(|i, j| rows[i][j]))
    }

    /// The matrix `c_s_b`.
    pub fn matrix(&self) -> &Matrix3<f64> {
        &self.c_s_b
    }

    /// The ZYX angles of `c_s_b` in degrees, roll and yaw in (-180, 180], pitch in [-90, 90].
    pub fn rpy_deg(&self) -> [f64; 3] {
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.c_s_b));
        let e = Euler::from_quat(&q);
        [rad_to_deg(e.roll), rad_to_deg(e.pitch), rad_to_deg(e.yaw)]
    }

    /// A sensor-frame vector in body axes.
    #[inline]
    pub fn to_body(&self, v_s: &Vector3<f64>) -> Vector3<f64> {
        self.c_s_b * v_s
    }
}

/// Numbers separated by commas, semicolons or blanks.
fn numbers<const N: usize>(text: &str) -> Result<[f64; N], AxesError> {
    let bad = || AxesError::List {
        text: text.to_owned(),
        expected: N,
    };
    let v: Vec<f64> = text
        .split(|c: char| c == ',' || c == ';' || c.is_ascii_whitespace())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<f64>().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    v.try_into().map_err(|_| bad())
}

/// `--rpy-deg ROLL,PITCH,YAW` (degrees).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RpyDeg(pub SensorAxes);

impl FromStr for RpyDeg {
    type Err = AxesError;

    fn from_str(s: &str) -> Result<Self, AxesError> {
        SensorAxes::from_rpy_deg(numbers::<3>(s)?).map(Self)
    }
}

/// `--axes C11,C12,C13,C21,...,C33` (`c_s_b` row by row; `;` may separate the rows).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxesMatrix(pub SensorAxes);

impl FromStr for AxesMatrix {
    type Err = AxesError;

    fn from_str(s: &str) -> Result<Self, AxesError> {
        let v = numbers::<9>(s)?;
        SensorAxes::from_matrix(Matrix3::from_row_slice(&v)).map(Self)
    }
}

/// The converter's configuration file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvertConfig {
    /// `[axes]`.
    pub axes: AxesSection,
}

/// `[axes]`: exactly one of the two keys.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxesSection {
    /// ZYX angles of the sensor in the body frame (deg).
    pub rpy_deg: Option<[f64; 3]>,
    /// `c_s_b` row by row.
    pub matrix: Option<[[f64; 3]; 3]>,
}

impl ConvertConfig {
    /// Reads the file at `path` and returns its rotation.
    pub fn load_axes(path: impl AsRef<Path>) -> Result<SensorAxes, ConfigFileError> {
        let (text, file) = crate::daemon::config::read_config_text(path.as_ref())?;
        Self::parse_axes(&text, &file)
    }

    /// The rotation that configuration text gives; `file` names it in errors.
    pub fn parse_axes(text: &str, file: &str) -> Result<SensorAxes, ConfigFileError> {
        let c: Self =
            toml::from_str(text).map_err(|e: toml::de::Error| ConfigFileError::Syntax {
                file: file.to_owned(),
                message: e.to_string().trim().to_owned(),
            })?;
        match (c.axes.rpy_deg, c.axes.matrix) {
            (Some(rpy), None) => SensorAxes::from_rpy_deg(rpy)
                .map_err(|e| ConfigFileError::at(text, file, "axes.rpy_deg", e.to_string())),
            (None, Some(m)) => SensorAxes::from_rows(m)
                .map_err(|e| ConfigFileError::at(text, file, "axes.matrix", e.to_string())),
            _ => Err(ConfigFileError::at(
                text,
                file,
                "axes",
                "give exactly one of rpy_deg and matrix",
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Matrix3<f64>, b: &Matrix3<f64>, tol: f64) -> bool {
        (a - b).amax() <= tol
    }

    #[test]
    fn elementary_rotations_follow_the_documented_convention() {
        let x = Vector3::x();
        let z = Vector3::z();
        // Yaw 90: sensor x onto body y (right).
        let y90 = SensorAxes::from_rpy_deg([0.0, 0.0, 90.0]).unwrap();
        assert!((y90.to_body(&x) - Vector3::y()).amax() < 1e-15);
        // Pitch 90: sensor x onto body -z (up): nose up.
        let p90 = SensorAxes::from_rpy_deg([0.0, 90.0, 0.0]).unwrap();
        assert!((p90.to_body(&x) + z).amax() < 1e-15);
        // Roll 90: sensor y onto body z.
        let r90 = SensorAxes::from_rpy_deg([90.0, 0.0, 0.0]).unwrap();
        assert!((r90.to_body(&Vector3::y()) - z).amax() < 1e-15);
        // The order is ZYX: c = Rz Ry Rx, written out.
        let (r, p, y) = (30f64.to_radians(), -20f64.to_radians(), 110f64.to_radians());
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, r.cos(), -r.sin(), 0.0, r.sin(), r.cos());
        let ry = Matrix3::new(p.cos(), 0.0, p.sin(), 0.0, 1.0, 0.0, -p.sin(), 0.0, p.cos());
        let rz = Matrix3::new(y.cos(), -y.sin(), 0.0, y.sin(), y.cos(), 0.0, 0.0, 0.0, 1.0);
        let c = SensorAxes::from_rpy_deg([30.0, -20.0, 110.0]).unwrap();
        assert!(close(c.matrix(), &(rz * ry * rx), 1e-15));
    }

    #[test]
    fn the_walk_mounting_is_a_known_permutation() {
        // Roll 180, yaw -90: body x = -sensor y, body y = -sensor x, body z = -sensor z.
        let c = SensorAxes::from_rpy_deg([180.0, 0.0, -90.0]).unwrap();
        let m = Matrix3::new(0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
        assert!(close(c.matrix(), &m, 1e-15));
        let parsed: AxesMatrix = "0,-1,0; -1,0,0; 0,0,-1".parse().unwrap();
        assert_eq!(parsed.0.matrix(), &m);
    }

    #[test]
    fn rpy_round_trips() {
        for rpy in [
            [10.0, 20.0, 30.0],
            [-170.0, 89.0, 179.0],
            [45.0, -60.0, -135.0],
            [0.0, 0.0, 0.0],
        ] {
            let c = SensorAxes::from_rpy_deg(rpy).unwrap();
            let back = c.rpy_deg();
            for k in 0..3 {
                assert!((back[k] - rpy[k]).abs() < 1e-9, "{rpy:?} -> {back:?}");
            }
            // Matrix -> angles -> matrix, and the matrix accepted as a matrix.
            let again = SensorAxes::from_rpy_deg(back).unwrap();
            assert!(close(c.matrix(), again.matrix(), 1e-14));
            assert_eq!(SensorAxes::from_matrix(*c.matrix()).unwrap(), c);
        }
        // Roll 180 comes back as +-180 with the same matrix.
        let c = SensorAxes::from_rpy_deg([180.0, 0.0, -90.0]).unwrap();
        let back = SensorAxes::from_rpy_deg(c.rpy_deg()).unwrap();
        assert!(close(c.matrix(), back.matrix(), 1e-14));
    }

    #[test]
    fn non_rotations_are_refused() {
        let e = "1,0,0,0,1,0,0,0,-1".parse::<AxesMatrix>().unwrap_err();
        assert!(matches!(e, AxesError::Reflection { .. }), "{e}");
        assert!(e.to_string().contains("reflection"));
        let e = "1,0,0,0,1,0,0,0,2".parse::<AxesMatrix>().unwrap_err();
        assert!(matches!(e, AxesError::NotOrthonormal { .. }), "{e}");
        // Within the tolerance: accepted; beyond it: refused.
        assert!("1,0,0,0,1,0,0,0,1.0000004".parse::<AxesMatrix>().is_ok());
        assert!("1,0,0,0,1,0,0,0,1.000001".parse::<AxesMatrix>().is_err());
        let e = "1,0,0,0,1,0,0,0".parse::<AxesMatrix>().unwrap_err();
        assert!(e.to_string().contains("expected 9"), "{e}");
        let e = "180,zero,0".parse::<RpyDeg>().unwrap_err();
        assert!(e.to_string().contains("expected 3"), "{e}");
        assert!("nan,0,0".parse::<RpyDeg>().is_err());
    }

    #[test]
    fn config_file_gives_the_rotation_or_names_file_and_line() {
        let c =
            ConvertConfig::parse_axes("[axes]\nrpy_deg = [180.0, 0.0, -90.0]\n", "a.toml").unwrap();
        assert_eq!(c, SensorAxes::from_rpy_deg([180.0, 0.0, -90.0]).unwrap());
        let text = "# mounting\n[axes]\nmatrix = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]\n";
        let e = ConvertConfig::parse_axes(text, "m.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.toml:3") && e.contains("reflection"), "{e}");
        let e = ConvertConfig::parse_axes("[axes]\nrpy = [0, 0, 0]\n", "u.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("u.toml") && e.contains("line 2") && e.contains("rpy"),
            "{e}"
        );
        let text = "[axes]\nrpy_deg = [0, 0, 0]\nmatrix = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n";
        let e = ConvertConfig::parse_axes(text, "b.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("b.toml:1") && e.contains("exactly one"), "{e}");
    }
}
