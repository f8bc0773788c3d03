//! Unit conversions between datasheet units (used only at the edges) and SI.
//!
//! Every conversion in the crate goes through these functions, so that each factor is written
//! once. Names say the unit on each side.

use std::f64::consts::PI;

/// Standard gravity used by datasheets to define `g` and `mg` (m/s^2, CGPM 1901).
pub const STANDARD_GRAVITY: f64 = 9.806_65;

/// Seconds per hour.
const S_PER_H: f64 = 3600.0;

/// Degrees to radians.
#[inline]
pub fn deg_to_rad(deg: f64) -> f64 {
    deg * (PI / 180.0)
}

/// Radians to degrees.
#[inline]
pub fn rad_to_deg(rad: f64) -> f64 {
    rad * (180.0 / PI)
}

/// Gyro bias in deg/h to rad/s.
#[inline]
pub fn deg_per_h_to_rad_per_s(x: f64) -> f64 {
    deg_to_rad(x) / S_PER_H
}

/// Gyro bias in rad/s to deg/h.
#[inline]
pub fn rad_per_s_to_deg_per_h(x: f64) -> f64 {
    rad_to_deg(x) * S_PER_H
}

/// Angle random walk in deg/sqrt(h) to rad/sqrt(s).
#[inline]
pub fn deg_per_sqrt_h_to_rad_per_sqrt_s(x: f64) -> f64 {
    deg_to_rad(x) / S_PER_H.sqrt()
}

/// Velocity random walk in (m/s)/sqrt(h) to (m/s)/sqrt(s).
#[inline]
pub fn m_per_s_per_sqrt_h_to_m_per_s_per_sqrt_s(x: f64) -> f64 {
    x / S_PER_H.sqrt()
}

/// Rate random walk in (deg/h)/sqrt(h) to (rad/s)/sqrt(s).
#[inline]
pub fn deg_per_h_per_sqrt_h_to_rad_per_s_per_sqrt_s(x: f64) -> f64 {
    deg_per_h_to_rad_per_s(x) / S_PER_H.sqrt()
}

/// Acceleration random walk in (mg)/sqrt(h) to (m/s^2)/sqrt(s).
#[inline]
pub fn mg_per_sqrt_h_to_m_per_s2_per_sqrt_s(x: f64) -> f64 {
    mg_to_m_per_s2(x) / S_PER_H.sqrt()
}

/// Acceleration in milli-g to m/s^2.
#[inline]
pub fn mg_to_m_per_s2(x: f64) -> f64 {
    x * 1e-3 * STANDARD_GRAVITY
}

/// Acceleration in m/s^2 to milli-g.
#[inline]
pub fn m_per_s2_to_mg(x: f64) -> f64 {
    x / (1e-3 * STANDARD_GRAVITY)
}

/// Parts per million to a dimensionless ratio.
#[inline]
pub fn ppm_to_ratio(x: f64) -> f64 {
    x * 1e-6
}

/// Dimensionless ratio to parts per million.
#[inline]
pub fn ratio_to_ppm(x: f64) -> f64 {
    x * 1e6
}

/// Metres in one international nautical mile (exact, by definition).
pub const METRES_PER_NAUTICAL_MILE: f64 = 1852.0;

/// Speed in knots (nautical miles per hour, the NMEA 0183 unit) to m/s.
#[inline]
pub fn knots_to_m_per_s(x: f64) -> f64 {
    x * METRES_PER_NAUTICAL_MILE / 3600.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_deg_per_hour_is_earth_rate_scale() {
        // 15.041 deg/h is the sidereal Earth rate 7.2921e-5 rad/s.
        assert!((deg_per_h_to_rad_per_s(15.041_067) - 7.292_115e-5).abs() < 1e-10);
    }

    #[test]
    fn arw_conversion_matches_definition() {
        // 1 deg/sqrt(h) = (pi/180) rad / 60 sqrt(s).
        let x = deg_per_sqrt_h_to_rad_per_sqrt_s(1.0);
        assert!((x - PI / 180.0 / 60.0).abs() < 1e-15);
    }

    #[test]
    fn conversions_round_trip() {
        assert!((rad_to_deg(deg_to_rad(123.456)) - 123.456).abs() < 1e-12);
        assert!((m_per_s2_to_mg(mg_to_m_per_s2(2.0)) - 2.0).abs() < 1e-12);
        assert!((rad_per_s_to_deg_per_h(deg_per_h_to_rad_per_s(5.0)) - 5.0).abs() < 1e-12);
        assert!((ratio_to_ppm(ppm_to_ratio(300.0)) - 300.0).abs() < 1e-9);
    }

    #[test]
    fn knot_is_a_nautical_mile_per_hour() {
        // 3600 knots cover 1852 m each second; 1 knot is about 0.514444 m/s.
        assert_eq!(knots_to_m_per_s(3600.0), 1852.0);
        assert!((knots_to_m_per_s(1.0) - 0.514_444).abs() < 1e-6);
    }
}
