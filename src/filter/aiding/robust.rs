//! Robust weighting of the GNSS measurements: good fixes are never rejected, degraded ones are
//! down-weighted, a wild one is rejected.
//!
//! The IGG-III scheme (Yang, Song and Xu, "Adaptively robust filtering for kinematic geodetic
//! positioning", Journal of Geodesy 75, 2001; Yang et al. 2002) weighs a measurement by its
//! standardised residual `d`: full weight below `k0`, a weight falling smoothly to zero
//! between `k0` and `k1`, and zero (rejection) above `k1`. Here `d = sqrt(NIS)`, the
//! Mahalanobis length of the whole innovation, and the weight acts as a factor on the
//! measurement covariance, `R' = R / w` with
//!
//! `1 / w = (d / k0) ((k1 - k0) / (k1 - d))^2` for `k0 < d <= k1`.
//!
//! `k0` is the chi-square quantile at 95 % (a consistent filter's innovation is above it one
//! time in twenty, and is then barely touched), `k1` three times the configured gate
//! (`gnss.gate_probability`): a float fix five times worse than its reported sigma is kept,
//! with its weight cut, where a plain gate at 99.99 % rejected it and, a few fixes later, had
//! to inflate the covariance to re-acquire. A fix beyond `k1` (a 50 m outlier on a 1.5 m
//! sigma is at `d` of about 30) is rejected as before.

use super::kf::KfState;
use crate::filter::update::{Innovation, chi2_gate};

/// IGG-III thresholds for 3-dimensional GNSS measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Robust {
    k0: f64,
    k1: f64,
}

impl Robust {
    /// Thresholds for `dof` degrees of freedom and the gate probability `gate_prob`.
    pub fn new(dof: usize, gate_prob: f64) -> Self {
        let k0 = chi2_gate(dof, 0.95).sqrt();
        let k1 = (3.0 * chi2_gate(dof, gate_prob).sqrt()).max(2.0 * k0);
        Self { k0, k1 }
    }

    /// The square of the rejection threshold (the largest NIS kept).
    pub fn k1_squared(&self) -> f64 {
        self.k1 * self.k1
    }

    /// The factor on `R` for a standardised residual `d` (1: full weight; infinite: reject).
    pub fn factor(&self, d: f64) -> f64 {
        if !d.is_finite() || d > self.k1 {
            f64::INFINITY
        } else if d <= self.k0 {
            1.0
        } else {
            (d / self.k0) * ((self.k1 - self.k0) / (self.k1 - d)).powi(2)
        }
    }

    /// Weighs `inn` against the filter's prediction: scales its `R` by the factor and
    /// returns the factor on the sigma (its square root; infinite: reject).
    pub fn weigh<const M: usize, const N: usize>(
        &self,
        kf: &KfState<N>,
        inn: &mut Innovation<M, N>,
    ) -> f64 {
        let Some(nis) = kf.nis(inn) else {
            return f64::INFINITY;
        };
        let f = self.factor(nis.sqrt());
        if f.is_finite() {
            inn.r *= f;
        }
        f.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn igg3_weights_are_continuous_and_monotone() {
        let r = Robust::new(3, 0.9999);
        // chi-square(3) at 95 %: 7.8147.
        assert!((r.k0 - 7.8147f64.sqrt()).abs() < 1e-3);
        assert_eq!(r.factor(0.0), 1.0);
        assert_eq!(r.factor(r.k0), 1.0);
        // Continuous at k0, growing without bound towards k1, rejecting beyond.
        assert!((r.factor(r.k0 + 1e-9) - 1.0).abs() < 1e-6);
        let mut last = 1.0;
        for k in 1..100 {
            let d = r.k0 + (r.k1 - r.k0) * k as f64 / 100.0;
            let f = r.factor(d);
            assert!(f > last, "{d}: {f}");
            last = f;
        }
        assert!(r.factor(r.k1 * 0.999999) > 1e6);
        assert!(r.factor(r.k1 * 1.01).is_infinite());
        assert!(r.factor(f64::NAN).is_infinite());
        // A 50 m outlier on a 1.5 m sigma is rejected.
        assert!(r.factor(50.0 / 1.5).is_infinite());
    }
}
