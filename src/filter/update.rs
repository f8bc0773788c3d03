//! The Kalman measurement update, in Joseph form, with chi-square gating of the innovation.
//!
//! With the error state `dx` (truth minus estimate) and a linearised measurement
//! `y = z - h(x_hat) = H dx + v`, `v ~ N(0, R)`:
//! - residual `r = y - H dx_hat` (the current error estimate may be non-zero between resets),
//! - innovation covariance `S = H P H^T + R`,
//! - normalised innovation squared `NIS = r^T S^-1 r`, chi-square with `M` degrees of freedom
//!   when the filter is consistent; a measurement with `NIS` above the gate is rejected,
//! - gain `K = P H^T S^-1`, `dx_hat += K r`,
//! - Joseph form `P = (I - K H) P (I - K H)^T + K R K^T`, which keeps `P` symmetric and positive
//!   definite in floating point for any gain (Bucy and Joseph 1968), then explicitly symmetrised.

use nalgebra::{SMatrix, SVector};
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// A linearised measurement of dimension `M` on an `N`-state error vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Innovation<const M: usize, const N: usize> {
    /// `z - h(x_hat)`, the measurement minus its prediction from the estimate.
    pub y: SVector<f64, M>,
    /// Measurement matrix `dh/dx`.
    pub h: SMatrix<f64, M, N>,
    /// Measurement noise covariance.
    pub r: SMatrix<f64, M, M>,
}

/// What an update did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UpdateOutcome {
    /// Applied; the normalised innovation squared.
    Accepted {
        /// NIS of the residual.
        nis: f64,
    },
    /// Rejected by the gate; the state and covariance are unchanged.
    Rejected {
        /// NIS of the residual.
        nis: f64,
    },
    /// `S` was not invertible or a value was not finite; nothing changed.
    Invalid,
}

impl UpdateOutcome {
    /// The NIS when the update got as far as computing it.
    pub fn nis(&self) -> Option<f64> {
        match self {
            Self::Accepted { nis } | Self::Rejected { nis } => Some(*nis),
            Self::Invalid => None,
        }
    }
}

/// The chi-square quantile with `dof` degrees of freedom at probability `p`: the gate that a
/// consistent filter's NIS exceeds with probability `1 - p`.
pub fn chi2_gate(dof: usize, p: f64) -> f64 {
    ChiSquared::new(dof as f64)
        .map(|d| d.inverse_cdf(p))
        .unwrap_or(f64::INFINITY)
}

/// Applies `inn` to (`p`, `dx`). `gate` is the NIS threshold (`f64::INFINITY` accepts all).
///
/// `p` must be symmetric (the filter keeps it so): `H P` is taken as `(P H^T)^T`. The products
/// with `H` run over its non-zero columns only (a GNSS position, a ZUPT or the NHC touch 3 to 9
/// of the 15 or 21 states).
pub fn kalman_update<const M: usize, const N: usize>(
    p: &mut SMatrix<f64, N, N>,
    dx: &mut SVector<f64, N>,
    inn: &Innovation<M, N>,
    gate: f64,
) -> UpdateOutcome {
    let finite = inn.y.iter().all(|v| v.is_finite())
        && inn.h.iter().all(|v| v.is_finite())
        && inn.r.iter().all(|v| v.is_finite());
    if !finite {
        return UpdateOutcome::Invalid;
    }
    let mut cols = [0usize; N];
    let mut n_cols = 0;
    for j in 0..N {
        if inn.h.column(j).iter().any(|&v| v != 0.0) {
            cols[n_cols] = j;
            n_cols += 1;
        }
    }
    let cols = &cols[..n_cols];
    // `P H^T` (N x M) and `H X` for an N-row `X`, over the non-zero columns of `H`.
    let mut ph_t = SMatrix::<f64, N, M>::zeros();
    for &j in cols {
        for m in 0..M {
            let h = inn.h[(m, j)];
            if h != 0.0 {
                ph_t.column_mut(m).axpy(h, &p.column(j), 1.0);
            }
        }
    }
    let h_times = |x: &SMatrix<f64, N, M>| -> SMatrix<f64, M, M> {
        let mut out = SMatrix::<f64, M, M>::zeros();
        for &j in cols {
            for m in 0..M {
                let h = inn.h[(m, j)];
                if h != 0.0 {
                    for c in 0..M {
                        out[(m, c)] += h * x[(j, c)];
                    }
                }
            }
        }
        out
    };
    let s = h_times(&ph_t) + inn.r;
    let Some(s_inv) = s.try_inverse() else {
        return UpdateOutcome::Invalid;
    };
    let mut h_dx = SVector::<f64, M>::zeros();
    for &j in cols {
        h_dx.axpy(dx[j], &inn.h.column(j), 1.0);
    }
    let res = inn.y - h_dx;
    let nis = (res.transpose() * s_inv * res)[(0, 0)];
    if !nis.is_finite() || nis < 0.0 {
        return UpdateOutcome::Invalid;
    }
    if nis > gate {
        return UpdateOutcome::Rejected { nis };
    }
    let k = ph_t * s_inv;
    let new_dx = *dx + k * res;
    // Joseph form, `(I - K H) P (I - K H)^T + K R K^T`, evaluated as
    // `A = P - K (H P)`, then `A - (A H^T - K R) K^T`: the same expression (valid for any
    // gain) in rank-M updates, O(N^2 M), where forming `I - K H` and multiplying it on both
    // sides of `P` is O(N^3). `H P = (P H^T)^T` for the symmetric `P`.
    let mut a = *p;
    for m in 0..M {
        a.ger(-1.0, &k.column(m), &ph_t.column(m), 1.0);
    }
    let mut a_ht = SMatrix::<f64, N, M>::zeros();
    for &j in cols {
        for m in 0..M {
            let h = inn.h[(m, j)];
            if h != 0.0 {
                a_ht.column_mut(m).axpy(h, &a.column(j), 1.0);
            }
        }
    }
    let u = a_ht - k * inn.r;
    let mut new_p = a;
    for m in 0..M {
        new_p.ger(-1.0, &u.column(m), &k.column(m), 1.0);
    }
    for i in 0..N {
        for j in i + 1..N {
            let v = 0.5 * (new_p[(i, j)] + new_p[(j, i)]);
            new_p[(i, j)] = v;
            new_p[(j, i)] = v;
        }
    }
    if !new_p.iter().all(|v| v.is_finite()) || !new_dx.iter().all(|v| v.is_finite()) {
        return UpdateOutcome::Invalid;
    }
    *p = new_p;
    *dx = new_dx;
    UpdateOutcome::Accepted { nis }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_update_matches_the_textbook_formula() {
        // Prior N(0, 4), measurement 1.0 with variance 1: posterior mean 0.8, variance 0.8.
        let mut p = SMatrix::<f64, 1, 1>::new(4.0);
        let mut dx = SVector::<f64, 1>::zeros();
        let inn = Innovation {
            y: SVector::<f64, 1>::new(1.0),
            h: SMatrix::<f64, 1, 1>::new(1.0),
            r: SMatrix::<f64, 1, 1>::new(1.0),
        };
        let out = kalman_update(&mut p, &mut dx, &inn, f64::INFINITY);
        assert!((dx[0] - 0.8).abs() < 1e-15);
        assert!((p[(0, 0)] - 0.8).abs() < 1e-15);
        // NIS = y^2 / S = 1 / 5.
        assert!((out.nis().unwrap() - 0.2).abs() < 1e-15);
    }

    #[test]
    fn chi_square_gates_match_tables() {
        // Published quantiles: chi2(1, 0.95) = 3.841, chi2(2, 0.99) = 9.210, chi2(3, 0.999) = 16.266.
        assert!((chi2_gate(1, 0.95) - 3.841).abs() < 1e-3);
        assert!((chi2_gate(2, 0.99) - 9.210).abs() < 1e-3);
        assert!((chi2_gate(3, 0.999) - 16.266).abs() < 1e-3);
    }

    #[test]
    fn gated_measurement_changes_nothing() {
        let mut p = SMatrix::<f64, 2, 2>::identity();
        let mut dx = SVector::<f64, 2>::zeros();
        let inn = Innovation {
            y: SVector::<f64, 1>::new(100.0),
            h: SMatrix::<f64, 1, 2>::new(1.0, 0.0),
            r: SMatrix::<f64, 1, 1>::new(1.0),
        };
        let out = kalman_update(&mut p, &mut dx, &inn, chi2_gate(1, 0.999));
        assert!(matches!(out, UpdateOutcome::Rejected { .. }));
        assert_eq!(p, SMatrix::<f64, 2, 2>::identity());
        assert_eq!(dx, SVector::<f64, 2>::zeros());
        let nan = Innovation {
            y: SVector::<f64, 1>::new(f64::NAN),
            ..inn
        };
        assert_eq!(
            kalman_update(&mut p, &mut dx, &nan, f64::INFINITY),
            UpdateOutcome::Invalid
        );
    }

    #[test]
    fn the_update_matches_the_textbook_joseph_form_and_the_information_form() {
        // A 15-state prior (SPD: L L^T + I from a fixed pseudo-random L) and a 3-row
        // measurement. The posterior covariance must equal (1) the Joseph form with I - K H
        // formed explicitly and (2) the information form (P^-1 + H^T R^-1 H)^-1, and the
        // posterior mean the information form's P+ H^T R^-1 y (prior mean zero).
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let l = SMatrix::<f64, 15, 15>::from_fn(|_, _| rnd());
        let p0 = l * l.transpose() + SMatrix::<f64, 15, 15>::identity();
        let h = SMatrix::<f64, 3, 15>::from_fn(|_, _| rnd());
        let r = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::<f64, 3>::new(0.5, 1.0, 2.0));
        let y = SVector::<f64, 3>::new(0.3, -1.2, 0.7);
        let mut p = p0;
        let mut dx = SVector::<f64, 15>::zeros();
        let out = kalman_update(&mut p, &mut dx, &Innovation { y, h, r }, f64::INFINITY);
        assert!(matches!(out, UpdateOutcome::Accepted { .. }));
        let s = h * p0 * h.transpose() + r;
        let k = p0 * h.transpose() * s.try_inverse().unwrap();
        let i_kh = SMatrix::<f64, 15, 15>::identity() - k * h;
        let joseph = i_kh * p0 * i_kh.transpose() + k * r * k.transpose();
        let r_inv = r.try_inverse().unwrap();
        let info = (p0.try_inverse().unwrap() + h.transpose() * r_inv * h)
            .try_inverse()
            .unwrap();
        let scale = p0.norm();
        assert!(
            (p - joseph).norm() < 1e-12 * scale,
            "{}",
            (p - joseph).norm()
        );
        assert!((p - info).norm() < 1e-10 * scale, "{}", (p - info).norm());
        let mean = info * h.transpose() * r_inv * y;
        assert!(
            (dx - mean).norm() < 1e-10 * mean.norm(),
            "{}",
            (dx - mean).norm()
        );
    }

    #[test]
    fn an_update_with_zero_columns_in_h_matches_the_textbook_joseph_form() {
        // A 2-row measurement of states 3..6 only (as a velocity constraint is): the
        // products over H's non-zero columns must give the full formula's result.
        let l = SMatrix::<f64, 15, 15>::from_fn(|i, j| ((i * 7 + j * 3) % 11) as f64 * 0.1 - 0.5);
        let p0 = l * l.transpose() + SMatrix::<f64, 15, 15>::identity();
        let p0 = 0.5 * (p0 + p0.transpose());
        let mut h = SMatrix::<f64, 2, 15>::zeros();
        h[(0, 3)] = 0.8;
        h[(0, 4)] = -0.6;
        h[(1, 5)] = 1.0;
        h[(1, 4)] = 0.25;
        let r = SMatrix::<f64, 2, 2>::new(0.04, 0.01, 0.01, 0.09);
        let y = SVector::<f64, 2>::new(0.5, -0.2);
        let mut p = p0;
        let mut dx = SVector::<f64, 15>::from_fn(|i, _| 0.01 * i as f64);
        let dx0 = dx;
        let out = kalman_update(&mut p, &mut dx, &Innovation { y, h, r }, f64::INFINITY);
        let s = h * p0 * h.transpose() + r;
        let s_inv = s.try_inverse().unwrap();
        let k = p0 * h.transpose() * s_inv;
        let res = y - h * dx0;
        let i_kh = SMatrix::<f64, 15, 15>::identity() - k * h;
        let joseph = i_kh * p0 * i_kh.transpose() + k * r * k.transpose();
        let nis = (res.transpose() * s_inv * res)[(0, 0)];
        assert!((out.nis().unwrap() - nis).abs() < 1e-12 * nis);
        assert!(
            (p - joseph).norm() < 1e-12 * p0.norm(),
            "{}",
            (p - joseph).norm()
        );
        assert!(
            (dx - (dx0 + k * res)).norm() < 1e-14,
            "{}",
            dx - (dx0 + k * res)
        );
        assert_eq!(p, p.transpose());
    }

    #[test]
    fn joseph_form_keeps_the_covariance_symmetric_and_non_negative_with_a_tiny_r() {
        let mut p = SMatrix::<f64, 3, 3>::new(1e6, 5e2, 0.0, 5e2, 1.0, 0.0, 0.0, 0.0, 1e-6);
        let mut dx = SVector::<f64, 3>::zeros();
        for _ in 0..50 {
            let inn = Innovation {
                y: SVector::<f64, 1>::new(0.1),
                h: SMatrix::<f64, 1, 3>::new(1.0, 1.0, 0.0),
                r: SMatrix::<f64, 1, 1>::new(1e-12),
            };
            kalman_update(&mut p, &mut dx, &inn, f64::INFINITY);
        }
        // The measured direction is now known to about 1e-7; P stays symmetric and its
        // eigenvalues non-negative to rounding.
        assert_eq!(p, p.transpose());
        let min_eig = p.symmetric_eigenvalues().min();
        assert!(min_eig > -1e-12 * p.norm(), "{min_eig} {p}");
        assert!(
            p[(0, 0)] > 0.5 && p[(1, 1)] > 0.5,
            "the unmeasured direction x0 - x1 keeps its variance"
        );
        assert!(
            p[(2, 2)] == 1e-6,
            "an unobserved, uncorrelated state is untouched"
        );
    }
}
