//! Rauch-Tung-Striebel smoothing of the closed-loop error-state filter (post-processing,
//! `navd-replay --smooth`).
//!
//! The forward pass logs a grid point at every time the filter applies measurements: the
//! transition matrix `Phi_j` from the previous grid point, the covariance before (`P_j-`) and
//! after (`P_j+`) the updates, and the update itself `D_j` (the error-state change they
//! caused). The filtered trajectory between grid points evolves without updates, so the RTS
//! recursion can be written in error form relative to it. With `e_j` the smoothed correction
//! of the filtered state just after the updates at `j` (`e_J = 0` at the end):
//!
//! ```text
//! C_j-1   = P_j-1+ Phi_j^T (P_j-)^-1
//! e_j-1   = C_j-1 (e_j + D_j)                  (the smoothed state relative to x_j-1+)
//! Ps_j-1  = P_j-1+ + C_j-1 (Ps_j - P_j-) C_j-1^T
//! ```
//!
//! At an epoch between grid points `j-1` and `j` the correction is interpolated linearly from
//! `e_j-1` (just after `j-1`) to `e_j + D_j` (just before `j`), and the covariance from `Ps_j-1`
//! to `Ps_j`. Memory: three `N x N` matrices per grid point (about 5 kB for 15 states; a 15-min
//! drive with 10 Hz constraints holds some 9,000 points).

use nalgebra::{SMatrix, SVector};

use super::epoch::FilteredEpoch;
use super::records::split_error;

/// One grid point of the forward pass.
#[derive(Debug, Clone)]
pub struct GridPoint<const N: usize> {
    /// Time of the updates.
    pub t: f64,
    /// Transition from the previous grid point.
    pub phi: SMatrix<f64, N, N>,
    /// Covariance before the updates.
    pub p_prior: SMatrix<f64, N, N>,
    /// Covariance after the updates.
    pub p_post: SMatrix<f64, N, N>,
    /// Error-state change made by the updates.
    pub delta: SVector<f64, N>,
}

/// The forward-pass log.
#[derive(Debug, Clone)]
pub struct SmootherLog<const N: usize> {
    phi_acc: SMatrix<f64, N, N>,
    /// Grid points in time order.
    pub grid: Vec<GridPoint<N>>,
}

impl<const N: usize> SmootherLog<N> {
    /// A log starting at time `t` with covariance `p0`.
    pub fn new(t: f64, p0: SMatrix<f64, N, N>) -> Self {
        Self {
            phi_acc: SMatrix::identity(),
            grid: vec![GridPoint {
                t,
                phi: SMatrix::identity(),
                p_prior: p0,
                p_post: p0,
                delta: SVector::zeros(),
            }],
        }
    }

    /// Records a covariance propagation step with transition `phi`.
    #[inline]
    pub fn propagated(&mut self, phi: &SMatrix<f64, N, N>) {
        self.phi_acc = phi * self.phi_acc;
    }

    /// Records an accepted update at `t`: covariance before and after, error-state change.
    pub fn updated(
        &mut self,
        t: f64,
        p_before: &SMatrix<f64, N, N>,
        p_after: &SMatrix<f64, N, N>,
        delta: &SVector<f64, N>,
    ) {
        if let Some(last) = self.grid.last_mut() {
            if last.t == t {
                last.p_post = *p_after;
                last.delta += delta;
                return;
            }
        }
        self.grid.push(GridPoint {
            t,
            phi: self.phi_acc,
            p_prior: *p_before,
            p_post: *p_after,
            delta: *delta,
        });
        self.phi_acc = SMatrix::identity();
    }

    /// The backward pass: the smoothed correction `e_j` and covariance `Ps_j` at every grid
    /// point. A singular prior covariance leaves that step unsmoothed.
    pub fn backward(&self) -> Vec<(SVector<f64, N>, SMatrix<f64, N, N>)> {
        let n = self.grid.len();
        let mut out = vec![(SVector::zeros(), SMatrix::zeros()); n];
        let Some(last) = self.grid.last() else {
            return out;
        };
        out[n - 1] = (SVector::zeros(), last.p_post);
        for j in (1..n).rev() {
            let g = &self.grid[j];
            let prev = &self.grid[j - 1];
            let (e_j, ps_j) = out[j];
            let Some(inv) = g.p_prior.try_inverse() else {
                out[j - 1] = (SVector::zeros(), prev.p_post);
                continue;
            };
            let c = prev.p_post * g.phi.transpose() * inv;
            let e = c * (e_j + g.delta);
            let ps = prev.p_post + c * (ps_j - g.p_prior) * c.transpose();
            out[j - 1] = (e, 0.5 * (ps + ps.transpose()));
        }
        out
    }

    /// Smooths `epochs` (the forward pass's filtered epochs, in time order) in place: each
    /// epoch inside the grid gets the interpolated smoothed correction and covariance.
    pub fn smooth(&self, epochs: &mut [FilteredEpoch]) {
        let back = self.backward();
        let n = self.grid.len();
        if n < 2 {
            return;
        }
        let mut j = 1;
        for ep in epochs.iter_mut() {
            if ep.t < self.grid[0].t || ep.t > self.grid[n - 1].t {
                continue;
            }
            while j < n - 1 && self.grid[j].t < ep.t {
                j += 1;
            }
            let (a, b) = (&self.grid[j - 1], &self.grid[j]);
            let span = b.t - a.t;
            let f = if span > 0.0 {
                ((ep.t - a.t) / span).clamp(0.0, 1.0)
            } else {
                1.0
            };
            let (e0, p0) = back[j - 1];
            let (e1, p1) = back[j];
            // Just before the updates at b the smoothed correction is e1 + delta; exactly at
            // b (after them) it is e1.
            let end = if ep.t >= b.t { e1 } else { e1 + b.delta };
            let e = e0 + (end - e0) * f;
            let p = p0 + (p1 - p0) * f;
            let (nav, sensors) = split_error(&e);
            ep.state = ep.state.corrected(&nav);
            ep.sensors.b_a += sensors.b_a;
            ep.sensors.b_g += sensors.b_g;
            ep.sensors.s_a += sensors.s_a;
            ep.sensors.s_g += sensors.s_g;
            ep.p_nav = p.fixed_view::<9, 9>(0, 0).into();
            for (k, s) in ep.sigma_sensors.iter_mut().enumerate().take(N - 9) {
                *s = p[(9 + k, 9 + k)].max(0.0).sqrt();
            }
        }
    }
}
