//! Discretisation of the continuous model over a step `dt`: the transition matrix
//! `Phi = exp(F dt)` and the discrete process noise `Qd = integral_0^dt Phi(s) Qc Phi(s)^T ds`.

use nalgebra::{DMatrix, SMatrix};

/// Van Loan's method (Van Loan 1978; Farrell section 4.7.2): with
/// `M = [[-F, Qc], [0, F^T]] dt`, `exp(M) = [[., Phi^-1 Qd], [0, Phi^T]]`, so
/// `Phi = (exp(M)_22)^T` and `Qd = Phi exp(M)_12`. Exact for `F` and `Qc` constant over `dt`.
///
/// Allocates (a `2N x 2N` dynamic matrix); meant for analysis and tests, not the per-sample path.
pub fn discretize_van_loan<const N: usize>(
    f: &SMatrix<f64, N, N>,
    qc: &SMatrix<f64, N, N>,
    dt: f64,
) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>) {
    let mut m = DMatrix::<f64>::zeros(2 * N, 2 * N);
    m.view_mut((0, 0), (N, N)).copy_from(&(-f * dt));
    m.view_mut((0, N), (N, N)).copy_from(&(qc * dt));
    m.view_mut((N, N), (N, N)).copy_from(&(f.transpose() * dt));
    let e = m.exp();
    let phi = SMatrix::<f64, N, N>::from_fn(|i, j| e[(N + j, N + i)]);
    let b12 = SMatrix::<f64, N, N>::from_fn(|i, j| e[(i, N + j)]);
    let qd = phi * b12;
    (phi, 0.5 * (qd + qd.transpose()))
}

/// Second-order series: `Phi = I + F dt + (F dt)^2 / 2` and the trapezoidal
/// `Qd = (Phi Qc Phi^T + Qc) dt / 2`. Errors are of order `(|F| dt)^3` and `(|F| dt)^2 Qc dt`,
/// negligible at IMU rates where `|F| dt` is below 1e-3 for every mode but the bias coupling.
pub fn discretize_series<const N: usize>(
    f: &SMatrix<f64, N, N>,
    qc: &SMatrix<f64, N, N>,
    dt: f64,
) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>) {
    let fdt = f * dt;
    let phi = SMatrix::<f64, N, N>::identity() + fdt + 0.5 * fdt * fdt;
    let qd = 0.5 * (phi * qc * phi.transpose() + qc) * dt;
    (phi, qd)
}
