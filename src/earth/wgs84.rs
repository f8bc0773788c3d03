//! WGS-84 defining and derived constants (NIMA TR8350.2, 3rd edition, tables 3.1-3.3).

/// Semi-major axis a (m), defining.
pub const A: f64 = 6_378_137.0;
/// Flattening f = 1/298.257223563, defining.
pub const F: f64 = 1.0 / 298.257_223_563;
/// Earth's gravitational constant GM including the atmosphere (m^3/s^2), defining.
pub const GM: f64 = 3.986_004_418e14;
/// Earth rotation rate relative to the inertial frame (rad/s), defining.
pub const OMEGA_IE: f64 = 7.292_115e-5;
/// Semi-minor axis b = a (1 - f) (m).
pub const B: f64 = A * (1.0 - F);
/// First eccentricity squared e^2 = f (2 - f).
pub const E2: f64 = F * (2.0 - F);
/// Second eccentricity squared e'^2 = e^2 / (1 - e^2).
pub const EP2: f64 = E2 / (1.0 - E2);
/// Normal gravity at the equator (m/s^2).
pub const GAMMA_E: f64 = 9.780_325_335_9;
/// Normal gravity at the poles (m/s^2).
pub const GAMMA_P: f64 = 9.832_184_937_8;
/// Somigliana's constant k = b gamma_p / (a gamma_e) - 1.
pub const SOMIGLIANA_K: f64 = B * GAMMA_P / (A * GAMMA_E) - 1.0;
/// m = omega^2 a^2 b / GM, the ratio of centrifugal to gravitational acceleration at the equator.
pub const M: f64 = OMEGA_IE * OMEGA_IE * A * A * B / GM;
/// Second zonal harmonic J2 = -sqrt(5) * C(2,0), with C(2,0) = -4.84166774985e-4 (normalised).
pub const J2: f64 = 1.082_629_821_313_3e-3;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_constants_match_published_values() {
        // TR8350.2 table 3.3.
        assert!((B - 6_356_752.314_2).abs() < 1e-4);
        assert!((E2 - 6.694_379_990_14e-3).abs() < 1e-14);
        assert!((EP2 - 6.739_496_742_28e-3).abs() < 1e-14);
        // k is derived from gamma_e and gamma_p, published to 1e-10 m/s^2: their rounding
        // (5e-11 / 9.8 relative each) leaves up to 1e-11 in k.
        assert!((SOMIGLIANA_K - 1.931_852_652_41e-3).abs() < 1.1e-11);
        assert!((M - 3.449_786_506_84e-3).abs() < 1e-13);
    }
}
