//! Gravitation `G` and gravity `g` (seed section 11.1).
//!
//! Gravitation is the mass attraction alone; gravity adds the centrifugal term of the rotating
//! Earth, `g = G - Omega_ie Omega_ie p` (eqn. 11.14). A plumb bob hangs along `g`, an accelerometer
//! at rest on the Earth reads `-g` (eqn. 11.13).
//!
//! The navigation code uses WGS-84 *normal gravity* (Somigliana's closed form on the ellipsoid and
//! its height expansion), which is gravity by construction. The central and J2 gravitation models
//! are here for eqns. 11.15-11.22 and as an independent cross-check of the normal gravity formula.

use nalgebra::{Matrix3, Vector3};

use super::frames::c_n_e;
use super::geodetic::ecef_to_geodetic;
use super::rates::earth_rate_e;
use super::wgs84::{A, E2, F, GAMMA_E, GM, J2, M, SOMIGLIANA_K};

/// Coefficient of the north component of normal gravity above the ellipsoid (m/s^2 per m):
/// `g_N = -8.08e-9 h sin(2 lat)` (Groves, *Principles of GNSS, inertial and multisensor
/// integrated navigation*, 2nd ed., eqn. 2.140). The plumb line curves with height.
const NORTH_GRAVITY_PER_M: f64 = -8.08e-9;

/// Magnitude of normal gravity (m/s^2) at geodetic latitude `lat` (rad) and height `h` (m).
///
/// Somigliana: `gamma_0 = gamma_e (1 + k sin^2 lat) / sqrt(1 - e^2 sin^2 lat)`; height terms
/// (TR8350.2 eqn. 4-3): `gamma_h = gamma_0 [1 - 2/a (1 + f + m - 2 f sin^2 lat) h + 3 h^2 / a^2]`.
#[inline]
pub fn normal_gravity(lat: f64, h: f64) -> f64 {
    let s = lat.sin();
    normal_gravity_sin(s * s, h)
}

#[inline]
fn normal_gravity_sin(s2: f64, h: f64) -> f64 {
    let g0 = GAMMA_E * (1.0 + SOMIGLIANA_K * s2) / (1.0 - E2 * s2).sqrt();
    g0 * (1.0 - 2.0 / A * (1.0 + F + M - 2.0 * F * s2) * h + 3.0 * h * h / (A * A))
}

/// Normal gravity resolved in NED at (`lat`, `h`): `[-8.08e-9 h sin 2lat, 0, gamma_h]` (m/s^2).
#[inline]
pub fn gravity_n(lat: f64, h: f64) -> Vector3<f64> {
    let (s, c) = lat.sin_cos();
    gravity_n_sc(s, c, h)
}

/// As [`gravity_n`], from the sine and cosine of latitude.
#[inline]
pub fn gravity_n_sc(sin_lat: f64, cos_lat: f64, h: f64) -> Vector3<f64> {
    Vector3::new(
        NORTH_GRAVITY_PER_M * h * 2.0 * sin_lat * cos_lat,
        0.0,
        normal_gravity_sin(sin_lat * sin_lat, h),
    )
}

/// Derivative of the normal gravity magnitude with height, `d gamma / dh` (1/s^2, negative):
/// the free-air gradient, about `-2 g / R`, behind the unstable vertical channel (eqn. 11.21).
#[inline]
pub fn normal_gravity_height_gradient(lat: f64, h: f64) -> f64 {
    let s2 = lat.sin().powi(2);
    let g0 = GAMMA_E * (1.0 + SOMIGLIANA_K * s2) / (1.0 - E2 * s2).sqrt();
    g0 * (-2.0 / A * (1.0 + F + M - 2.0 * F * s2) + 6.0 * h / (A * A))
}

/// Derivative of the NED normal gravity vector with respect to the NED position error, holding
/// the frame: only height changes it, `d g_n / d r_n` with `r_D = -h` (1/s^2).
///
/// Column D is `-d g_n / dh`; in particular `[2, 2]` is about `+2 g / R` (eqn. 11.21).
pub fn gravity_n_position_jacobian(lat: f64, h: f64) -> Matrix3<f64> {
    let mut j = Matrix3::zeros();
    j[(0, 2)] = -NORTH_GRAVITY_PER_M * (2.0 * lat).sin();
    j[(2, 2)] = -normal_gravity_height_gradient(lat, h);
    j
}

/// Normal gravity resolved in ECEF at an ECEF position (m/s^2).
pub fn gravity_e(r_e: &Vector3<f64>) -> Vector3<f64> {
    let p = ecef_to_geodetic(r_e);
    c_n_e(p.lat, p.lon) * gravity_n(p.lat, p.h)
}

/// Central-force gravitation `G = -GM p / |p|^3` (seed section 11.1.1), any frame centred on
/// the Earth's mass.
pub fn gravitation_central(r: &Vector3<f64>) -> Vector3<f64> {
    let r2 = r.norm_squared();
    -GM / (r2 * r2.sqrt()) * r
}

/// Gravitation with the J2 (Earth oblateness) term, resolved in ECEF (m/s^2).
///
/// `G = -GM / r^3 { r + 1.5 J2 (a/r)^2 [(1 - 5 z^2/r^2) x, (1 - 5 z^2/r^2) y, (3 - 5 z^2/r^2) z] }`.
pub fn gravitation_j2(r_e: &Vector3<f64>) -> Vector3<f64> {
    let r2 = r_e.norm_squared();
    let r = r2.sqrt();
    let zr2 = r_e.z * r_e.z / r2;
    let k = 1.5 * J2 * A * A / r2;
    -GM / (r2 * r)
        * Vector3::new(
            r_e.x * (1.0 + k * (1.0 - 5.0 * zr2)),
            r_e.y * (1.0 + k * (1.0 - 5.0 * zr2)),
            r_e.z * (1.0 + k * (3.0 - 5.0 * zr2)),
        )
}

/// Gravity from gravitation at ECEF position `r_e`: `g = G - Omega_ie Omega_ie r` (eqn. 11.14).
pub fn gravity_from_gravitation(g_e: &Vector3<f64>, r_e: &Vector3<f64>) -> Vector3<f64> {
    let w = earth_rate_e();
    g_e - w.cross(&w.cross(r_e))
}

/// Gradient of the central gravitation, `dG/dp = -GM / |p|^5 [(p^T p) I - 3 p p^T]`
/// (eqns. 11.16-11.17), in the frame `r` is resolved in.
pub fn gravitation_gradient_central(r: &Vector3<f64>) -> Matrix3<f64> {
    let r2 = r.norm_squared();
    let r5 = r2 * r2 * r2.sqrt();
    -GM / r5 * (Matrix3::identity() * r2 - 3.0 * r * r.transpose())
}
