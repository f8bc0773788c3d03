//! The output of an error-free IMU at rest on the Earth.
//!
//! At rest the body turns with the Earth and the accelerometers feel the support force against
//! gravity (eqn. 11.13): `w_ib_b = c_n_b w_ie_n`, `f_b = -c_n_b g_n`. Both are constant in the
//! body frame, so the increments over any interval are exactly these rates times its length.

use nalgebra::{UnitQuaternion, Vector3};

use super::sample::ImuIncrement;
use crate::earth::{Geodetic, earth_rate_n, gravity_n};

/// Angular rate `w_ib_b` and specific force `f_b` of an IMU at rest at `pos` with attitude
/// `q_b_n`.
pub fn stationary_rates(
    pos: &Geodetic,
    q_b_n: &UnitQuaternion<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let q_n_b = q_b_n.inverse();
    (
        q_n_b * earth_rate_n(pos.lat),
        -(q_n_b * gravity_n(pos.lat, pos.h)),
    )
}

/// The increment over `(t - dt, t]` of an error-free IMU at rest.
pub fn stationary_increment(
    pos: &Geodetic,
    q_b_n: &UnitQuaternion<f64>,
    t: f64,
    dt: f64,
) -> ImuIncrement {
    let (w, f) = stationary_rates(pos, q_b_n);
    ImuIncrement {
        t,
        dt,
        dtheta_b: w * dt,
        dv_b: f * dt,
    }
}
