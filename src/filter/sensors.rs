//! Estimated IMU errors and their removal from raw increments.
//!
//! With the instrument model `y = (1 + s) x + b` per axis (see [`crate::imu::error_model`]), the
//! corrected increment is `x_hat = (y - b_hat dt) / (1 + s_hat)`, componentwise. Misalignment is
//! not estimated.

use nalgebra::{SVector, Vector3};

use crate::errstate::layout::{BA, BG, SA, SG};
use crate::imu::ImuIncrement;

/// The sensor-error estimates the nominal navigator removes from every increment.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SensorEstimates {
    /// Accelerometer bias (m/s^2).
    pub b_a: Vector3<f64>,
    /// Gyro bias (rad/s).
    pub b_g: Vector3<f64>,
    /// Accelerometer scale-factor error (dimensionless).
    pub s_a: Vector3<f64>,
    /// Gyro scale-factor error (dimensionless).
    pub s_g: Vector3<f64>,
}

impl SensorEstimates {
    /// The raw increment with the estimated errors removed.
    #[inline]
    pub fn correct(&self, raw: &ImuIncrement) -> ImuIncrement {
        let dt = raw.dt;
        ImuIncrement {
            t: raw.t,
            dt,
            dtheta_b: (raw.dtheta_b - self.b_g * dt)
                .component_div(&(Vector3::repeat(1.0) + self.s_g)),
            dv_b: (raw.dv_b - self.b_a * dt).component_div(&(Vector3::repeat(1.0) + self.s_a)),
        }
    }

    /// Adds the sensor part of an error-state vector (truth minus estimate) to the estimates.
    pub fn add<const N: usize>(&mut self, dx: &SVector<f64, N>) {
        self.b_a += dx.fixed_rows::<3>(BA);
        self.b_g += dx.fixed_rows::<3>(BG);
        if N >= 21 {
            self.s_a += dx.fixed_rows::<3>(SA);
            self.s_g += dx.fixed_rows::<3>(SG);
        }
    }

    /// True when every estimate is finite.
    pub fn is_finite(&self) -> bool {
        [self.b_a, self.b_g, self.s_a, self.s_g]
            .iter()
            .all(|v| v.iter().all(|x| x.is_finite()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn correction_inverts_the_instrument_model() {
        let est = SensorEstimates {
            b_a: Vector3::new(0.02, -0.01, 0.03),
            b_g: Vector3::new(1e-4, 2e-4, -3e-4),
            s_a: Vector3::new(1e-3, -2e-3, 5e-4),
            s_g: Vector3::new(-1e-3, 3e-3, 2e-4),
        };
        let dt = 0.005;
        let truth = ImuIncrement {
            t: 1.0,
            dt,
            dtheta_b: Vector3::new(0.001, -0.002, 0.003),
            dv_b: Vector3::new(0.01, 0.02, -0.049),
        };
        let raw = ImuIncrement {
            dtheta_b: truth
                .dtheta_b
                .component_mul(&(Vector3::repeat(1.0) + est.s_g))
                + est.b_g * dt,
            dv_b: truth.dv_b.component_mul(&(Vector3::repeat(1.0) + est.s_a)) + est.b_a * dt,
            ..truth
        };
        let back = est.correct(&raw);
        assert!((back.dtheta_b - truth.dtheta_b).norm() < 1e-17);
        assert!((back.dv_b - truth.dv_b).norm() < 1e-16);
    }
}
