//! Attitude representations on top of nalgebra: rotation matrices, unit quaternions, ZYX Euler
//! angles and rotation vectors.
//!
//! Convention: `c_b_n = Rz(yaw) * Ry(pitch) * Rx(roll)` maps body (forward-right-down) vectors
//! into NED. Roll is about the body forward axis, pitch about the body right axis (nose up
//! positive), yaw about down (east of north positive).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// ZYX Euler angles (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Euler {
    /// Rotation about the body x (forward) axis, rad.
    pub roll: f64,
    /// Rotation about the body y (right) axis, rad, in [-pi/2, pi/2].
    pub pitch: f64,
    /// Rotation about the z (down) axis, rad, in (-pi, pi].
    pub yaw: f64,
}

impl Euler {
    /// Euler angles from degrees (the edge unit).
    pub fn from_degrees(roll_deg: f64, pitch_deg: f64, yaw_deg: f64) -> Self {
        use crate::units::deg_to_rad;
        Self {
            roll: deg_to_rad(roll_deg),
            pitch: deg_to_rad(pitch_deg),
            yaw: deg_to_rad(yaw_deg),
        }
    }

    /// The body-to-NED rotation `c_b_n` these angles describe.
    pub fn to_quat(&self) -> UnitQuaternion<f64> {
        // nalgebra applies roll, then pitch, then yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
        UnitQuaternion::from_euler_angles(self.roll, self.pitch, self.yaw)
    }

    /// The Euler angles of a body-to-NED rotation.
    pub fn from_quat(q_b_n: &UnitQuaternion<f64>) -> Self {
        let (roll, pitch, yaw) = q_b_n.euler_angles();
        Self { roll, pitch, yaw }
    }

    /// The rotation matrix `c_b_n` written out element by element (Farrell eqn. 2.43 form);
    /// kept as an independent check of the quaternion path.
    pub fn to_dcm(&self) -> Matrix3<f64> {
        let (sr, cr) = self.roll.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let (sy, cy) = self.yaw.sin_cos();
        Matrix3::new(
            cp * cy,
            -cr * sy + sr * sp * cy,
            sr * sy + cr * sp * cy,
            cp * sy,
            cr * cy + sr * sp * sy,
            -sr * cy + cr * sp * sy,
            -sp,
            sr * cp,
            cr * cp,
        )
    }

    /// Matrix mapping Euler-angle rates `[roll_dot, pitch_dot, yaw_dot]` to the body rate of `b`
    /// relative to `n`, `w_nb_b`.
    pub fn rates_to_body(&self) -> Matrix3<f64> {
        let (sr, cr) = self.roll.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Matrix3::new(1.0, 0.0, -sp, 0.0, cr, sr * cp, 0.0, -sr, cr * cp)
    }
}

/// The skew-symmetric (cross-product) matrix `[v x]`, so that `skew(a) * b = a x b`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Unit quaternion of the rotation by `|v|` about `v / |v|` (the exponential map).
///
/// Uses the Taylor series below 1e-2 rad, where its truncation error is below 1e-17: IMU
/// increments are mostly that small, and the series is exact to the last bit there without a
/// division by a tiny norm.
#[inline]
pub fn rotvec_to_quat(v: &Vector3<f64>) -> UnitQuaternion<f64> {
    let t2 = v.norm_squared();
    let (w, k) = if t2 < 1e-4 {
        (
            1.0 - t2 / 8.0 + t2 * t2 / 384.0,
            0.5 - t2 / 48.0 + t2 * t2 / 3840.0,
        )
    } else {
        let t = t2.sqrt();
        let (s, c) = (0.5 * t).sin_cos();
        (c, s / t)
    };
    UnitQuaternion::new_unchecked(Quaternion::new(w, k * v.x, k * v.y, k * v.z))
}

/// Rotation vector (axis times angle, angle in [0, pi]) of a unit quaternion (the logarithm).
#[inline]
pub fn quat_to_rotvec(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    q.scaled_axis()
}

/// Rotation vector of the small rotation taking `est` into `truth`: `truth = exp(phi) * est`.
///
/// With `c_b_n = (I + [phi x]) c_b_n_hat`, this is the attitude error `phi_n` of the crate
/// convention (truth minus estimate).
pub fn attitude_error(truth: &UnitQuaternion<f64>, est: &UnitQuaternion<f64>) -> Vector3<f64> {
    quat_to_rotvec(&(truth * est.inverse()))
}

/// Wraps an angle to (-pi, pi].
#[inline]
pub fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::PI;
    let r = (a + PI).rem_euclid(2.0 * PI) - PI;
    if r == -PI { PI } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::deg_to_rad;

    #[test]
    fn quaternion_and_explicit_matrix_agree() {
        for &(r, p, y) in &[
            (10.0, 20.0, 30.0),
            (-170.0, 80.0, -100.0),
            (45.0, -45.0, 179.0),
        ] {
            let e = Euler::from_degrees(r, p, y);
            let d = e.to_quat().to_rotation_matrix().into_inner() - e.to_dcm();
            assert!(d.abs().max() < 1e-15, "{d}");
        }
    }

    #[test]
    fn euler_round_trip() {
        let e = Euler::from_degrees(-35.0, 62.0, -150.0);
        let back = Euler::from_quat(&e.to_quat());
        assert!((back.roll - e.roll).abs() < 1e-13);
        assert!((back.pitch - e.pitch).abs() < 1e-13);
        assert!((back.yaw - e.yaw).abs() < 1e-13);
    }

    #[test]
    fn yaw_rotates_forward_axis_toward_east() {
        // Yaw 90 deg: the body forward axis points east.
        let q = Euler::from_degrees(0.0, 0.0, 90.0).to_quat();
        let fwd_n = q * Vector3::x();
        assert!((fwd_n - Vector3::y()).norm() < 1e-15);
        // Pitch up 30 deg: the forward axis points up, i.e. negative down.
        let q = Euler::from_degrees(0.0, 30.0, 0.0).to_quat();
        assert!((q * Vector3::x()).z < -0.49);
    }

    #[test]
    fn rotvec_series_matches_closed_form() {
        for &t in &[1e-9, 1e-5, 3e-3, 9.9e-3, 1.01e-2, 0.5, 3.0] {
            let v = Vector3::new(0.3, -0.5, 0.8).normalize() * t;
            let a = rotvec_to_quat(&v);
            let b = UnitQuaternion::from_scaled_axis(v);
            assert!(a.angle_to(&b) < 1e-15, "t={t}");
            assert!((a.quaternion().norm() - 1.0).abs() < 1e-15);
            assert!((quat_to_rotvec(&a) - v).norm() < 1e-15 * (1.0 + t));
        }
    }

    #[test]
    fn euler_rates_give_body_rates() {
        // Finite-difference the attitude: w_nb_b from c_b_n(t)^T c_b_n(t+dt) must match.
        let e0 = Euler::from_degrees(12.0, -25.0, 70.0);
        let rates = Vector3::new(0.1, -0.2, 0.3);
        let dt = 1e-6;
        let e1 = Euler {
            roll: e0.roll + rates.x * dt,
            pitch: e0.pitch + rates.y * dt,
            yaw: e0.yaw + rates.z * dt,
        };
        let e_mid = Euler {
            roll: e0.roll + 0.5 * rates.x * dt,
            pitch: e0.pitch + 0.5 * rates.y * dt,
            yaw: e0.yaw + 0.5 * rates.z * dt,
        };
        let w_fd = quat_to_rotvec(&(e0.to_quat().inverse() * e1.to_quat())) / dt;
        let w = e_mid.rates_to_body() * rates;
        assert!((w - w_fd).norm() < 1e-9, "{w} vs {w_fd}");
    }

    #[test]
    fn skew_is_cross_product() {
        let a = Vector3::new(1.0, -2.0, 3.5);
        let b = Vector3::new(-0.3, 0.7, 2.0);
        assert!((skew(&a) * b - a.cross(&b)).norm() < 1e-15);
    }

    #[test]
    fn wrap_pi_range() {
        assert!((wrap_pi(deg_to_rad(190.0)) - deg_to_rad(-170.0)).abs() < 1e-12);
        assert!((wrap_pi(std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-15);
        assert!((wrap_pi(-std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-15);
    }
}
