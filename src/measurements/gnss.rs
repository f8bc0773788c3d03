//! GNSS position and velocity of an antenna offset from the IMU by a lever arm.
//!
//! Antenna position `r_a = r + c_b_n l_b`; its Earth-relative velocity
//! `v_a = v_n + c_b_n (w_eb_b x l_b)` with `w_eb_b = w_ib_b - c_n_b w_ie_n` (the rotation of the
//! body relative to the Earth moves the antenna).
//!
//! Linearisation with `c_b_n = (I + [phi x]) c_b_n_hat` and `w_ib_b = w_hat - db_g`:
//! - position: `H = [I, 0, -[(c_b_n l) x], 0, ...]`;
//! - velocity: `H_v = I`, `H_phi = -[(c_b_n (w_eb x l)) x]`, `H_bg = c_b_n [l x]` (and, with scale
//!   factors, `H_sg = c_b_n [l x] diag(w_ib_b)`).

use nalgebra::{Matrix3, SMatrix, Vector3};

use super::{Innovation, Prior};
use crate::attitude::skew;
use crate::earth::{c_e_n, earth_rate_n, geodetic_to_ecef};
use crate::errstate::layout::{ATT, BG, POS, SG, VEL};
use crate::gnss::GnssFix;

/// The antenna position residual `z - h(x_hat)` resolved in NED at the estimate (m), and `H`.
pub fn position<const N: usize>(
    prior: &Prior,
    fix: &GnssFix,
    lever_b: &Vector3<f64>,
) -> Innovation<3, N> {
    let c = prior.c_b_n();
    let l_n = c * lever_b;
    let p = &prior.state.pos;
    let c_en = c_e_n(p.lat, p.lon);
    let ant_e = geodetic_to_ecef(p) + c_en.transpose() * l_n;
    let y = c_en * (geodetic_to_ecef(&fix.pos) - ant_e);
    let mut h = SMatrix::<f64, 3, N>::zeros();
    h.fixed_view_mut::<3, 3>(0, POS)
        .copy_from(&Matrix3::identity());
    h.fixed_view_mut::<3, 3>(0, ATT).copy_from(&(-skew(&l_n)));
    Innovation {
        y,
        h,
        r: Matrix3::from_diagonal(&fix.sigma_pos_n.component_mul(&fix.sigma_pos_n)),
    }
}

/// The antenna velocity residual (m/s) and `H`, or `None` when the fix has no velocity.
pub fn velocity<const N: usize>(
    prior: &Prior,
    fix: &GnssFix,
    lever_b: &Vector3<f64>,
) -> Option<Innovation<3, N>> {
    let vel = fix.vel?;
    let c = prior.c_b_n();
    let w_ie_n = earth_rate_n(prior.state.pos.lat);
    let w_eb_b = prior.w_ib_b - c.transpose() * w_ie_n;
    let rot_n = c * w_eb_b.cross(lever_b);
    let y = vel.v_n - (prior.state.v_n + rot_n);
    let mut h = SMatrix::<f64, 3, N>::zeros();
    h.fixed_view_mut::<3, 3>(0, VEL)
        .copy_from(&Matrix3::identity());
    h.fixed_view_mut::<3, 3>(0, ATT).copy_from(&(-skew(&rot_n)));
    let l_x = c * skew(lever_b);
    h.fixed_view_mut::<3, 3>(0, BG).copy_from(&l_x);
    if N >= 21 {
        h.fixed_view_mut::<3, 3>(0, SG)
            .copy_from(&(l_x * Matrix3::from_diagonal(&prior.w_ib_b)));
    }
    Some(Innovation {
        y,
        h,
        r: Matrix3::from_diagonal(&vel.sigma_v_n.component_mul(&vel.sigma_v_n)),
    })
}
