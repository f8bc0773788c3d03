//! Time-stamp jitter of the IMU samples.
//!
//! The IMU samples on a regular grid `t_k = t0 + k / rate` (its own oscillator: the data, the
//! truth and the bias are at `t_k`), but the stamps it is delivered with come from a logger
//! that reads its clock late or early: the stamp is `t_k + e_k`, `e_k` independent normal of
//! RMS `sigma`, truncated at `+-c` with `c = 0.45 (dt - q)`, then rounded to the nearest
//! multiple of the logger's resolution `q` (0 = none). Validation keeps `sigma <= dt / 10` and
//! `q <= dt / 4`, so the truncation is at `3.4 sigma` or more (at `15 sigma` for 300 us at
//! 100 Hz: it never acts), and consecutive stamps differ by at least `dt - 2c >= q`: after
//! rounding they are strictly increasing. The RMS of `stamp - t_k` is `sqrt(sigma^2 + q^2 / 12)`
//! when the rounding error is uniform over one resolution step: for `sigma >= q / 2` up to a
//! relative `2 e^{-2 pi^2 sigma^2 / q^2}` (Sheppard's correction; 1 % at `sigma = q / 2`), or
//! when the grid is not commensurate with `q`. (A jitter well below a resolution that divides
//! `dt` rounds back to the grid: the stamps are then exact, as with a good logger.) The jitter telescopes: the stamp differences err by `e_k - e_{k-1}`,
//! and the error of the sum of the stamp intervals stays `e_K - e_0`, bounded.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// The stamp jitter of a scenario, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StampConfig {
    /// RMS of the stamp error before truncation and rounding, `sigma` (s).
    pub jitter_rms: f64,
    /// Resolution of the stamps, `q` (s); 0 = none.
    pub resolution: f64,
    /// Seed of the jitter draws (a stream of its own).
    pub seed: u64,
}

impl StampConfig {
    /// Truncation of the jitter, `0.45 (dt - q)` (s).
    pub fn clamp(&self, dt: f64) -> f64 {
        0.45 * (dt - self.resolution)
    }

    /// RMS of `stamp - t_k` when the truncation does not act and the rounding error is uniform
    /// (module documentation): `sqrt(sigma^2 + q^2 / 12)` (s).
    pub fn total_rms(&self) -> f64 {
        (self.jitter_rms.powi(2) + self.resolution.powi(2) / 12.0).sqrt()
    }
}

/// Draws the stamp of each epoch (see the module documentation).
#[derive(Debug, Clone)]
pub struct StampJitter {
    cfg: StampConfig,
    clamp: f64,
    rng: ChaCha8Rng,
}

impl StampJitter {
    /// A jitter generator for an IMU of interval `dt` (s).
    pub fn new(cfg: &StampConfig, dt: f64) -> Self {
        Self {
            cfg: *cfg,
            clamp: cfg.clamp(dt),
            rng: ChaCha8Rng::seed_from_u64(cfg.seed),
        }
    }

    /// The stamp of the sample truly taken at `t` (one draw per call, in epoch order).
    pub fn stamp(&mut self, t: f64) -> f64 {
        let z: f64 = self.rng.sample(StandardNormal);
        let s = t + (self.cfg.jitter_rms * z).clamp(-self.clamp, self.clamp);
        let q = self.cfg.resolution;
        if q > 0.0 { (s / q).round() * q } else { s }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Stamps strictly increasing; `stamp - t` has the RMS `sqrt(sigma^2 + q^2 / 12)` (normal
    /// jitter plus a rounding error uniform over one step, Sheppard's correction, which holds
    /// to 1 % in variance for `sigma >= q / 2`) and stays within `c + q / 2`.
    #[test]
    fn jitter_rms_and_order() {
        let dt = 0.01;
        for (sigma, q) in [(300e-6, 0.0), (1e-3, 1e-3), (1e-3, 2e-3)] {
            let cfg = StampConfig {
                jitter_rms: sigma,
                resolution: q,
                seed: 5,
            };
            let mut j = StampJitter::new(&cfg, dt);
            let n = 50_000;
            let (mut prev, mut ss) = (f64::NEG_INFINITY, 0.0);
            for k in 0..n {
                let t = k as f64 * dt;
                let s = j.stamp(t);
                assert!(s > prev, "stamps go backwards at {k}");
                assert!((s - t).abs() <= cfg.clamp(dt) + 0.5 * q + 1e-12);
                prev = s;
                ss += (s - t).powi(2);
            }
            let rms = (ss / n as f64).sqrt();
            let expect = (sigma * sigma + q * q / 12.0).sqrt();
            // sd of a sample RMS: at most sqrt(2 / n) / 2 relative for these distributions;
            // the truncation at 3.6 sigma (last case) lowers the variance by 0.5 %, and Sheppard's
            // correction is off by 1 % in variance at sigma = q / 2.
            assert!(
                (rms / expect - 1.0).abs() < 5.0 * (0.5 / n as f64).sqrt() + 0.01,
                "{rms}"
            );
        }
    }
}
