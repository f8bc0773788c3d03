//! Earth rate and transport rate.

use nalgebra::Vector3;

use super::geodetic::Radii;
use super::wgs84::OMEGA_IE;

/// Earth rate resolved in ECEF, `w_ie_e = [0, 0, omega_ie]`.
#[inline]
pub fn earth_rate_e() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, OMEGA_IE)
}

/// Earth rate resolved in NED at latitude `lat`: `w_ie_n = omega_ie [cos lat, 0, -sin lat]`.
#[inline]
pub fn earth_rate_n(lat: f64) -> Vector3<f64> {
    let (s, c) = lat.sin_cos();
    earth_rate_n_sc(s, c)
}

/// As [`earth_rate_n`], from the sine and cosine of latitude.
#[inline]
pub fn earth_rate_n_sc(sin_lat: f64, cos_lat: f64) -> Vector3<f64> {
    Vector3::new(OMEGA_IE * cos_lat, 0.0, -OMEGA_IE * sin_lat)
}

/// Transport rate, the rotation of `n` relative to `e` caused by moving over the curved Earth:
/// `w_en_n = [v_E / (R_N + h), -v_N / (R_M + h), -v_E tan(lat) / (R_N + h)]`.
#[inline]
pub fn transport_rate_n(radii: &Radii, tan_lat: f64, h: f64, v_n: &Vector3<f64>) -> Vector3<f64> {
    let rn_h = radii.r_n + h;
    Vector3::new(
        v_n.y / rn_h,
        -v_n.x / (radii.r_m + h),
        -v_n.y * tan_lat / rn_h,
    )
}
