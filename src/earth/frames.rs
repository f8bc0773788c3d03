//! Rotations between the ECEF (`e`), geographic NED (`n`) and tangent-plane (`t`) frames.

use nalgebra::{Matrix3, Vector3};

use super::geodetic::{Geodetic, geodetic_to_ecef};

/// Rotation from the NED frame at (`lat`, `lon`) to ECEF, `c_n_e`.
///
/// Its columns are the north, east and down unit vectors resolved in ECEF.
#[inline]
pub fn c_n_e(lat: f64, lon: f64) -> Matrix3<f64> {
    let (sl, cl) = lat.sin_cos();
    let (so, co) = lon.sin_cos();
    Matrix3::new(
        -sl * co,
        -so,
        -cl * co,
        -sl * so,
        co,
        -cl * so,
        cl,
        0.0,
        -sl,
    )
}

/// Rotation from ECEF to the NED frame at (`lat`, `lon`), `c_e_n = c_n_e^T`.
#[inline]
pub fn c_e_n(lat: f64, lon: f64) -> Matrix3<f64> {
    c_n_e(lat, lon).transpose()
}

/// A tangent-plane frame (Farrell's local fixed frame): NED axes at an origin, fixed to the Earth.
///
/// Unlike the geographic frame it does not move with the vehicle, so far from the origin its
/// "down" axis is no longer the local vertical.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TangentFrame {
    /// Geodetic origin of the frame.
    pub origin: Geodetic,
    /// The origin in ECEF (m).
    pub origin_e: Vector3<f64>,
    /// Rotation from ECEF to the tangent frame.
    pub c_e_t: Matrix3<f64>,
}

impl TangentFrame {
    /// The tangent frame with its origin at `origin`.
    pub fn new(origin: Geodetic) -> Self {
        Self {
            origin,
            origin_e: geodetic_to_ecef(&origin),
            c_e_t: c_e_n(origin.lat, origin.lon),
        }
    }

    /// ECEF position (m) to tangent-frame coordinates (m).
    pub fn from_ecef(&self, r_e: &Vector3<f64>) -> Vector3<f64> {
        self.c_e_t * (r_e - self.origin_e)
    }

    /// Tangent-frame coordinates (m) to ECEF position (m).
    pub fn to_ecef(&self, r_t: &Vector3<f64>) -> Vector3<f64> {
        self.origin_e + self.c_e_t.transpose() * r_t
    }
}
