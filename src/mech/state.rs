//! The navigation state in geodetic form, and the error between two states.

use nalgebra::{UnitQuaternion, Vector3};

use crate::attitude::{Euler, attitude_error, rotvec_to_quat};
use crate::earth::{Geodetic, c_e_n, geodetic_to_ecef, radii};

/// Position, velocity and attitude at a time, in the form every mechanization can report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavState {
    /// Time (s).
    pub t: f64,
    /// Geodetic position.
    pub pos: Geodetic,
    /// Velocity relative to the Earth, resolved in NED (m/s).
    pub v_n: Vector3<f64>,
    /// Attitude: rotation from body to NED.
    pub q_b_n: UnitQuaternion<f64>,
}

/// An error in the navigation state, *truth minus estimate*:
/// - `dr_n`: position error resolved in NED at the estimate (m);
/// - `dv_n`: velocity error (m/s);
/// - `phi_n`: attitude error, `c_b_n = (I + [phi_n x]) c_b_n_hat` (rad).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NavError {
    /// Position error, north-east-down (m).
    pub dr_n: Vector3<f64>,
    /// Velocity error, NED (m/s).
    pub dv_n: Vector3<f64>,
    /// Attitude error rotation vector, NED (rad).
    pub phi_n: Vector3<f64>,
}

impl NavState {
    /// Euler angles of the attitude.
    pub fn euler(&self) -> Euler {
        Euler::from_quat(&self.q_b_n)
    }

    /// This state with an error estimate added (the estimate moved toward the truth):
    /// `lat += dr_N / (R_M + h)`, `lon += dr_E / ((R_N + h) cos lat)`, `h -= dr_D`,
    /// `v_n += dv_n`, `c_b_n = exp([phi_n x]) c_b_n`.
    pub fn corrected(&self, e: &NavError) -> NavState {
        let r = radii(self.pos.lat);
        let h = self.pos.h;
        NavState {
            t: self.t,
            pos: Geodetic {
                lat: self.pos.lat + e.dr_n.x / (r.r_m + h),
                lon: self.pos.lon + e.dr_n.y / ((r.r_n + h) * self.pos.lat.cos()),
                h: h - e.dr_n.z,
            },
            v_n: self.v_n + e.dv_n,
            q_b_n: rotvec_to_quat(&e.phi_n) * self.q_b_n,
        }
    }

    /// The error of this state (the estimate) with respect to `truth`, truth minus estimate.
    ///
    /// The position error is the exact ECEF difference resolved in NED at the estimate.
    pub fn error_to(&self, truth: &NavState) -> NavError {
        let dr_e = geodetic_to_ecef(&truth.pos) - geodetic_to_ecef(&self.pos);
        NavError {
            dr_n: c_e_n(self.pos.lat, self.pos.lon) * dr_e,
            dv_n: truth.v_n - self.v_n,
            phi_n: attitude_error(&truth.q_b_n, &self.q_b_n),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corrected_then_error_gives_back_the_correction() {
        let s = NavState {
            t: 0.0,
            pos: Geodetic::from_degrees(45.0, 7.0, 300.0),
            v_n: Vector3::new(10.0, -3.0, 0.5),
            q_b_n: Euler::from_degrees(2.0, -3.0, 120.0).to_quat(),
        };
        let e = NavError {
            dr_n: Vector3::new(1.5, -2.0, 0.7),
            dv_n: Vector3::new(0.1, 0.2, -0.05),
            phi_n: Vector3::new(1e-3, -2e-3, 5e-3),
        };
        let back = s.error_to(&s.corrected(&e));
        // The curvilinear step and the ECEF chord agree to (dr / R)^2 relative.
        assert!((back.dr_n - e.dr_n).norm() < 1e-6, "{}", back.dr_n - e.dr_n);
        assert!((back.dv_n - e.dv_n).norm() < 1e-15);
        assert!((back.phi_n - e.phi_n).norm() < 1e-15);
    }
}
