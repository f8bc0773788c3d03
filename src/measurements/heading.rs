//! Heading aiding (dual-antenna GNSS along the body x axis, or a magnetometer already corrected
//! for declination): `z = yaw`.
//!
//! From `c_b_n = (I + [phi x]) c_b_n_hat` and `yaw = atan2(c_10, c_00)`, to first order
//! `d yaw = phi_D + tan(pitch) (cos(yaw) phi_N + sin(yaw) phi_E)`.

use nalgebra::{SMatrix, Vector1};

use super::{Innovation, Prior};
use crate::attitude::wrap_pi;
use crate::errstate::layout::ATT;

/// A yaw measurement `yaw_rad` with one-sigma `sigma_rad`; the residual is wrapped to (-pi, pi].
pub fn heading<const N: usize>(prior: &Prior, yaw_rad: f64, sigma_rad: f64) -> Innovation<1, N> {
    let e = prior.state.euler();
    let tp = e.pitch.tan();
    let mut h = SMatrix::<f64, 1, N>::zeros();
    h[(0, ATT)] = tp * e.yaw.cos();
    h[(0, ATT + 1)] = tp * e.yaw.sin();
    h[(0, ATT + 2)] = 1.0;
    Innovation {
        y: Vector1::new(wrap_pi(yaw_rad - e.yaw)),
        h,
        r: SMatrix::<f64, 1, 1>::new(sigma_rad * sigma_rad),
    }
}
