//! Altitude aiding (barometer or a known height): `z = h`, and `h = h_hat - dr_D`, so `H_rD = -1`.

use nalgebra::{SMatrix, Vector1};

use super::{Innovation, Prior};
use crate::errstate::layout::POS;

/// An ellipsoidal height measurement `h_m` with one-sigma `sigma_m`.
pub fn altitude<const N: usize>(prior: &Prior, h_m: f64, sigma_m: f64) -> Innovation<1, N> {
    let mut h = SMatrix::<f64, 1, N>::zeros();
    h[(0, POS + 2)] = -1.0;
    Innovation {
        y: Vector1::new(h_m - prior.state.pos.h),
        h,
        r: SMatrix::<f64, 1, 1>::new(sigma_m * sigma_m),
    }
}
