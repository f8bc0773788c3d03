//! Non-holonomic constraints of a ground vehicle: it moves neither sideways nor vertically in
//! its own frame.
//!
//! With `c_b_v` the rotation from the IMU body frame to the vehicle frame (mounting, from the
//! configuration), the vehicle-frame velocity is `v_v = c_b_v c_n_b v_n`; the constraint is
//! `v_v,y = v_v,z = 0`. From `c_n_b = c_n_b_hat (I - [phi x])`:
//! `d v_v = c_b_v c_n_b_hat (dv + [v_hat x] phi)`, so `H_v = (c_b_v c_n_b)_yz` and
//! `H_phi = (c_b_v c_n_b [v x])_yz`.

use nalgebra::{Matrix2, Matrix3, SMatrix, Vector2};

use super::{Innovation, Prior};
use crate::attitude::skew;
use crate::errstate::layout::{ATT, VEL};

/// The lateral and vertical vehicle-frame velocity constraint, one-sigma `sigma_mps` each.
pub fn nhc<const N: usize>(
    prior: &Prior,
    c_b_v: &Matrix3<f64>,
    sigma_mps: f64,
) -> Innovation<2, N> {
    let c_n_v = c_b_v * prior.c_b_n().transpose();
    let v_v = c_n_v * prior.state.v_n;
    let h_v = c_n_v;
    let h_phi = c_n_v * skew(&prior.state.v_n);
    let mut h = SMatrix::<f64, 2, N>::zeros();
    h.fixed_view_mut::<2, 3>(0, VEL)
        .copy_from(&h_v.fixed_rows::<2>(1));
    h.fixed_view_mut::<2, 3>(0, ATT)
        .copy_from(&h_phi.fixed_rows::<2>(1));
    Innovation {
        y: Vector2::new(-v_v.y, -v_v.z),
        h,
        r: Matrix2::identity() * sigma_mps * sigma_mps,
    }
}
