//! Coarse alignment.
//!
//! **Levelling.** At rest the accelerometers read `f_b = -c_n_b g_n`, with `g_n = [0, 0, g]`:
//! `f_x = g sin(pitch)`, `f_y = -g sin(roll) cos(pitch)`, `f_z = -g cos(roll) cos(pitch)`, so
//! `roll = atan2(-f_y, -f_z)` and `pitch = atan2(f_x, sqrt(f_y^2 + f_z^2))`.
//!
//! **Gyrocompassing.** At rest the gyros read the Earth rate, `w_b = c_n_b w_ie_n`. Resolved in
//! the levelled frame (yaw not yet applied) it is `R_z(yaw)^T w_ie_n`, whose horizontal part is
//! `[W cos(lat) cos(yaw), -W cos(lat) sin(yaw)]`, so `yaw = atan2(-w_y, w_x)`.
//!
//! **Uncertainty.** A horizontal accelerometer error `e_a` tilts the levelled frame by `e_a / g`;
//! a horizontal gyro error `e_w` perpendicular to the Earth-rate direction turns the heading by
//! `e_w / (W cos(lat))`. With a turn-on bias `b` and white noise of density `q` averaged over `T`,
//! `e = sqrt(b^2 + q^2 / T)`. A gyro bias of 5 deg/h at 45 deg latitude (horizontal Earth rate
//! 10.6 deg/h) leaves about 27 deg of heading error: such gyros cannot gyrocompass.

use nalgebra::{Matrix2, Vector2, Vector3};

use crate::attitude::Euler;
use crate::earth::wgs84::OMEGA_IE;
use crate::imu::SensorErrors;

/// Roll and pitch (rad) from the mean specific force at rest, `f_mean_b` (m/s^2).
pub fn level(f_mean_b: &Vector3<f64>) -> (f64, f64) {
    let roll = (-f_mean_b.y).atan2(-f_mean_b.z);
    let pitch = f_mean_b.x.atan2(f_mean_b.y.hypot(f_mean_b.z));
    (roll, pitch)
}

/// Yaw (rad) from the mean angular rate at rest `w_mean_b` (rad/s) and the levelled roll and
/// pitch.
pub fn gyrocompass(w_mean_b: &Vector3<f64>, roll: f64, pitch: f64) -> f64 {
    let levelled = Euler {
        roll,
        pitch,
        yaw: 0.0,
    }
    .to_quat()
        * w_mean_b;
    (-levelled.y).atan2(levelled.x)
}

/// One-sigma tilt error (rad) of levelling over `t_s` seconds with the accelerometer `accel`.
pub fn level_sigma(accel: &SensorErrors, g: f64, t_s: f64) -> f64 {
    let b2 = accel.bias.powi(2) + accel.gm_sigma.powi(2);
    (b2 + accel.white.powi(2) / t_s).sqrt() / g
}

/// One-sigma heading error (rad) of gyrocompassing over `t_s` seconds at latitude `lat` with
/// the gyro `gyro` (small-angle; above about 0.5 rad the estimate is meaningless).
pub fn gyrocompass_sigma(gyro: &SensorErrors, lat: f64, t_s: f64) -> f64 {
    let b2 = gyro.bias.powi(2) + gyro.gm_sigma.powi(2);
    (b2 + gyro.white.powi(2) / t_s).sqrt() / (OMEGA_IE * lat.cos())
}

/// Roll and pitch (rad) of a moving vehicle from the mean specific force `f_b`, the specific
/// force in NED `f_n = a_n - g_n` (acceleration from GNSS velocities) and a known yaw: the
/// roll and pitch that make `c_n_b f_n = f_b`, by Gauss-Newton from the levelled guess.
pub fn level_with_known_force_and_yaw(
    f_b: &Vector3<f64>,
    f_n: &Vector3<f64>,
    yaw: f64,
) -> (f64, f64) {
    let (mut roll, mut pitch) = level(f_b);
    let resid = |r: f64, p: f64| -> Vector3<f64> {
        let q = Euler {
            roll: r,
            pitch: p,
            yaw,
        }
        .to_quat();
        q.inverse() * f_n - f_b
    };
    for _ in 0..8 {
        let e = resid(roll, pitch);
        let h = 1e-6;
        let jr = (resid(roll + h, pitch) - e) / h;
        let jp = (resid(roll, pitch + h) - e) / h;
        let jtj = Matrix2::new(jr.dot(&jr), jr.dot(&jp), jp.dot(&jr), jp.dot(&jp));
        let jte = Vector2::new(jr.dot(&e), jp.dot(&e));
        let Some(step) = jtj.try_inverse().map(|m| m * jte) else {
            break;
        };
        roll -= step.x;
        pitch -= step.y;
        if step.norm() < 1e-12 {
            break;
        }
    }
    (crate::attitude::wrap_pi(roll), pitch)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::earth::Geodetic;
    use crate::imu::stationary::stationary_rates;

    #[test]
    fn levelling_and_gyrocompassing_recover_the_attitude_of_an_ideal_imu() {
        for &(r, p, y) in &[(3.0, -5.0, 40.0), (-20.0, 10.0, -135.0), (0.0, 0.0, 179.0)] {
            let e = Euler::from_degrees(r, p, y);
            let pos = Geodetic::from_degrees(45.0, 7.0, 0.0);
            let (w, f) = stationary_rates(&pos, &e.to_quat());
            let (roll, pitch) = level(&f);
            assert!((roll - e.roll).abs() < 1e-12 && (pitch - e.pitch).abs() < 1e-12);
            let yaw = gyrocompass(&w, roll, pitch);
            assert!(
                crate::attitude::wrap_pi(yaw - e.yaw).abs() < 1e-9,
                "{y}: {}",
                yaw.to_degrees()
            );
        }
    }

    #[test]
    fn a_gyro_bias_rotates_the_gyrocompass_heading_as_predicted() {
        // A bias along the level east-pointing axis (body y at yaw 0) of size e shifts the
        // heading by atan(e / (W cos lat)).
        let lat = 45f64.to_radians();
        let e = Euler::from_degrees(0.0, 0.0, 0.0);
        let pos = Geodetic {
            lat,
            lon: 0.0,
            h: 0.0,
        };
        let (w, _) = stationary_rates(&pos, &e.to_quat());
        let bias = 5f64.to_radians() / 3600.0;
        let yaw = gyrocompass(&(w + Vector3::new(0.0, bias, 0.0)), 0.0, 0.0);
        let expect = -(bias / (OMEGA_IE * lat.cos())).atan();
        assert!(
            (yaw - expect).abs() < 1e-9,
            "{} vs {}",
            yaw.to_degrees(),
            expect.to_degrees()
        );
        // and the linear one-sigma formula gives 5 / (15.041 cos 45) rad = 26.9 deg
        let gyro = SensorErrors {
            bias,
            ..Default::default()
        };
        let s = gyrocompass_sigma(&gyro, lat, 60.0).to_degrees();
        assert!((s - 26.94).abs() < 0.05, "{s}");
    }

    #[test]
    fn moving_levelling_with_known_yaw_removes_the_acceleration_tilt() {
        let e = Euler::from_degrees(2.0, -3.0, 60.0);
        let g_n = Vector3::new(0.0, 0.0, 9.8);
        let a_n = Vector3::new(1.0, 1.5, 0.0); // 1.8 m/s^2 forward-left
        let f_n = a_n - g_n;
        let f_b = e.to_quat().inverse() * f_n;
        let (r0, p0) = level(&f_b);
        assert!(
            (r0 - e.roll).abs() > 0.05 || (p0 - e.pitch).abs() > 0.05,
            "plain levelling is off"
        );
        let (r, p) = level_with_known_force_and_yaw(&f_b, &f_n, e.yaw);
        assert!((r - e.roll).abs() < 1e-9 && (p - e.pitch).abs() < 1e-9);
    }
}
