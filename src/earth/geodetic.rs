//! Geodetic coordinates on the WGS-84 ellipsoid, radii of curvature and ECEF conversions.

use nalgebra::Vector3;

use super::wgs84::{A, B, E2, EP2};
use crate::units::{deg_to_rad, rad_to_deg};

/// A geodetic position: latitude and longitude in radians, ellipsoidal height in metres.
///
/// Named fields rather than a tuple, so that the order cannot be confused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodetic {
    /// Geodetic latitude (rad), positive north.
    pub lat: f64,
    /// Longitude (rad), positive east.
    pub lon: f64,
    /// Height above the ellipsoid (m).
    pub h: f64,
}

impl Geodetic {
    /// Builds a position from degrees (the edge unit) and metres.
    pub fn from_degrees(lat_deg: f64, lon_deg: f64, h_m: f64) -> Self {
        Self {
            lat: deg_to_rad(lat_deg),
            lon: deg_to_rad(lon_deg),
            h: h_m,
        }
    }

    /// Latitude in degrees.
    pub fn lat_deg(&self) -> f64 {
        rad_to_deg(self.lat)
    }

    /// Longitude in degrees.
    pub fn lon_deg(&self) -> f64 {
        rad_to_deg(self.lon)
    }

    /// ECEF position of this point (m).
    pub fn to_ecef(&self) -> Vector3<f64> {
        geodetic_to_ecef(self)
    }

    /// True when latitude, longitude and height are finite and latitude is within +-90 deg.
    pub fn is_valid(&self) -> bool {
        self.lat.is_finite()
            && self.lon.is_finite()
            && self.h.is_finite()
            && self.lat.abs() <= std::f64::consts::FRAC_PI_2
    }
}

/// Principal radii of curvature of the ellipsoid at a latitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Radii {
    /// Meridian radius of curvature R_M (north-south), m.
    pub r_m: f64,
    /// Prime-vertical (transverse) radius of curvature R_N (east-west), m.
    pub r_n: f64,
}

/// Radii of curvature at geodetic latitude `lat` (rad):
/// `R_N = a / sqrt(1 - e^2 sin^2 lat)`, `R_M = a (1 - e^2) / (1 - e^2 sin^2 lat)^(3/2)`.
#[inline]
pub fn radii(lat: f64) -> Radii {
    radii_from_sin(lat.sin())
}

/// As [`radii`], from `sin(lat)` when the caller already has it (saves a sine on the hot path).
#[inline]
pub fn radii_from_sin(sin_lat: f64) -> Radii {
    let w2 = 1.0 - E2 * sin_lat * sin_lat;
    let w = w2.sqrt();
    let r_n = A / w;
    Radii {
        r_m: r_n * (1.0 - E2) / w2,
        r_n,
    }
}

/// Geodetic to ECEF (m):
/// `x = (R_N + h) cos lat cos lon`, `y = (R_N + h) cos lat sin lon`, `z = (R_N (1 - e^2) + h) sin lat`.
pub fn geodetic_to_ecef(p: &Geodetic) -> Vector3<f64> {
    let (sl, cl) = p.lat.sin_cos();
    let (so, co) = p.lon.sin_cos();
    let r_n = radii_from_sin(sl).r_n;
    Vector3::new(
        (r_n + p.h) * cl * co,
        (r_n + p.h) * cl * so,
        (r_n * (1.0 - E2) + p.h) * sl,
    )
}

/// ECEF (m) to geodetic, by Bowring's iteration on the parametric latitude (Bowring 1976).
///
/// Three iterations converge to the rounding of f64 coordinates (one unit in the last place of
/// an ECEF coordinate near the Earth's surface is 2^-30 m = 0.93 nm) for heights from -1 km to
/// beyond 100 km (checked over the globe in the tests). Height uses the formula
/// `h = p cos lat + z sin lat - a sqrt(1 - e^2 sin^2 lat)`, well conditioned at every latitude.
/// The ECEF origin itself has no defined latitude; it maps to latitude 0 and height -a.
pub fn ecef_to_geodetic(r_e: &Vector3<f64>) -> Geodetic {
    let (x, y, z) = (r_e.x, r_e.y, r_e.z);
    let p = x.hypot(y);
    let lon = y.atan2(x);
    // Parametric (reduced) latitude beta as the starting point.
    let mut beta = z.atan2((1.0 - super::wgs84::F) * p);
    let mut lat = 0.0;
    for _ in 0..3 {
        let (sb, cb) = beta.sin_cos();
        lat = (z + EP2 * B * sb * sb * sb).atan2(p - E2 * A * cb * cb * cb);
        beta = ((1.0 - super::wgs84::F) * lat.sin()).atan2(lat.cos());
    }
    let (sl, cl) = lat.sin_cos();
    let h = p * cl + z * sl - A * (1.0 - E2 * sl * sl).sqrt();
    Geodetic { lat, lon, h }
}
