//! The error of one epoch and its normalised estimation error squared (NEES).
//!
//! Errors are **truth minus estimate**, the crate's convention ([`NavState::error_to`]):
//! - position `dr_n`: the ECEF difference truth - estimate resolved in NED at the estimate
//!   (north, east, down, m);
//! - velocity `dv_n = v_truth - v_est` (NED, m/s);
//! - attitude `phi_n`: the rotation vector with `c_b_n_truth = exp([phi_n x]) c_b_n_est`
//!   (about north, east, down, rad), the attitude error the filter estimates;
//! - Euler-angle differences truth - estimate, wrapped to (-180, 180] deg (meaningless near
//!   pitch +-90 deg, where `phi_n` stays well defined).
//!
//! NEES of a block with covariance `P` (Bar-Shalom, Li and Kirubarajan, *Estimation with
//! Applications to Tracking and Navigation*, sec. 5.4.2): `eps = e^T P^-1 e`, computed as
//! `|L^-1 e|^2` with the Cholesky factor `P = L L^T`. For a consistent filter `eps` is
//! chi-square with 3 degrees of freedom. The 9-state NEES is the sum of the three blocks: the
//! file carries no cross-block covariance, so `P` is taken block-diagonal (its mean is still 9
//! for a consistent filter; its distribution is chi-square(9) only when the blocks are
//! uncorrelated).

use nalgebra::{Matrix3, Vector3};

use crate::attitude::wrap_pi;
use crate::filter::aiding::PhaseKind;
use crate::mech::{NavError, NavState};

use super::source::{NavCovariance, Sample};

/// The error of the estimate at one epoch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpochError {
    /// Time (s).
    pub t: f64,
    /// Line of the nav row.
    pub line: u64,
    /// The truth was interpolated to this time.
    pub interpolated: bool,
    /// Truth minus estimate: position (m, NED), velocity (m/s, NED), attitude `phi_n` (rad).
    pub err: NavError,
    /// Euler-angle differences truth minus estimate, roll, pitch, yaw (rad, wrapped).
    pub d_euler: [f64; 3],
    /// One-sigma of the nine errors from the nav file's covariance (m, m/s, rad; `NaN` when
    /// the file has none).
    pub sigma: [f64; 9],
    /// NEES of position, velocity, attitude (3 dof each) and of all nine (`NaN` when the
    /// covariance is missing or not positive definite).
    pub nees: [f64; 4],
    /// Filter phase (filtered files).
    pub phase: Option<PhaseKind>,
}

/// NEES `e^T P^-1 e` of one 3x3 block; `NaN` unless `P` is finite and positive definite.
pub fn nees3(e: &Vector3<f64>, p: &Matrix3<f64>) -> f64 {
    if !p.iter().all(|x| x.is_finite()) || !e.iter().all(|x| x.is_finite()) {
        return f64::NAN;
    }
    match p.cholesky() {
        Some(c) => match c.l().solve_lower_triangular(e) {
            Some(y) => y.norm_squared(),
            None => f64::NAN,
        },
        None => f64::NAN,
    }
}

impl EpochError {
    /// The error of `est` (a nav-file sample) against `truth` at the same time.
    pub fn new(truth: &NavState, est: &Sample, interpolated: bool) -> Self {
        let err = est.state.error_to(truth);
        let (et, ee) = (truth.euler(), est.state.euler());
        let d_euler = [
            wrap_pi(et.roll - ee.roll),
            wrap_pi(et.pitch - ee.pitch),
            wrap_pi(et.yaw - ee.yaw),
        ];
        let (sigma, nees) = match &est.cov {
            Some(cov) => Self::consistency(&err, cov),
            None => ([f64::NAN; 9], [f64::NAN; 4]),
        };
        Self {
            t: est.state.t,
            line: est.line,
            interpolated,
            err,
            d_euler,
            sigma,
            nees,
            phase: est.phase,
        }
    }

    fn consistency(err: &NavError, cov: &NavCovariance) -> ([f64; 9], [f64; 4]) {
        let blocks = [err.dr_n, err.dv_n, err.phi_n];
        let mut sigma = [f64::NAN; 9];
        let mut nees = [f64::NAN; 4];
        for (k, (e, p)) in blocks.iter().zip(cov).enumerate() {
            for i in 0..3 {
                let var = p[(i, i)];
                sigma[3 * k + i] = if var >= 0.0 { var.sqrt() } else { f64::NAN };
            }
            nees[k] = nees3(e, p);
        }
        nees[3] = nees[0] + nees[1] + nees[2];
        (sigma, nees)
    }

    /// The nine errors in [`Self::sigma`] order (m, m/s, rad).
    pub fn errors9(&self) -> [f64; 9] {
        let (p, v, a) = (self.err.dr_n, self.err.dv_n, self.err.phi_n);
        [p.x, p.y, p.z, v.x, v.y, v.z, a.x, a.y, a.z]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nees_of_a_diagonal_block_is_the_sum_of_squared_ratios() {
        let p = Matrix3::from_diagonal(&Vector3::new(4.0, 9.0, 0.25));
        let e = Vector3::new(2.0, -3.0, 1.0);
        assert!((nees3(&e, &p) - (1.0 + 1.0 + 4.0)).abs() < 1e-14);
        // A correlated block: e along an eigenvector with eigenvalue lambda gives |e|^2 / lambda.
        let p = Matrix3::new(2.0, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 1.0);
        let e = Vector3::new(1.0, 1.0, 0.0);
        assert!((nees3(&e, &p) - 2.0 / 3.0).abs() < 1e-14);
        // Singular, indefinite or NaN covariances give NaN.
        assert!(nees3(&e, &Matrix3::zeros()).is_nan());
        assert!(nees3(&e, &-Matrix3::identity()).is_nan());
        assert!(nees3(&e, &Matrix3::from_element(f64::NAN)).is_nan());
    }
}
