//! Zero-velocity (ZUPT) and zero-angular-rate (ZARU) updates for a vehicle at rest.
//!
//! - ZUPT: the IMU's velocity is zero, `z = 0`, so `y = -v_hat_n` and `H_v = I`.
//! - ZARU: the body does not turn relative to the Earth, so the true rate is the Earth rate,
//!   `w_ib_b = c_n_b w_ie_n`. The corrected gyro output is `w_hat = w_ib_b + db_g + noise`, so
//!   `y = w_hat - c_n_b_hat w_ie_n` and `H_bg = I` (the attitude term, of order
//!   `w_ie |phi|`, is left out).

use nalgebra::{Matrix3, SMatrix, Vector3};

use super::{Innovation, Prior};
use crate::earth::earth_rate_n;
use crate::errstate::layout::{BG, VEL};

/// Zero-velocity update with one-sigma `sigma_mps` per axis.
pub fn zupt<const N: usize>(prior: &Prior, sigma_mps: f64) -> Innovation<3, N> {
    let mut h = SMatrix::<f64, 3, N>::zeros();
    h.fixed_view_mut::<3, 3>(0, VEL)
        .copy_from(&Matrix3::identity());
    Innovation {
        y: -prior.state.v_n,
        h,
        r: Matrix3::identity() * sigma_mps * sigma_mps,
    }
}

/// Zero-angular-rate update from the mean corrected rate `w_mean_b` over the stationary window,
/// with one-sigma `sigma_rps` per axis.
pub fn zaru<const N: usize>(
    prior: &Prior,
    w_mean_b: &Vector3<f64>,
    sigma_rps: f64,
) -> Innovation<3, N> {
    let earth_b = prior.c_b_n().transpose() * earth_rate_n(prior.state.pos.lat);
    let mut h = SMatrix::<f64, 3, N>::zeros();
    h.fixed_view_mut::<3, 3>(0, BG)
        .copy_from(&Matrix3::identity());
    Innovation {
        y: w_mean_b - earth_b,
        h,
        r: Matrix3::identity() * sigma_rps * sigma_rps,
    }
}
