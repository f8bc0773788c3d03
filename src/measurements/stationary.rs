//! Stationary detection from IMU statistics.
//!
//! Over a window of `W` increments the detector computes the normalised sample variances of the
//! specific force and the angular rate about their window means,
//! `T = (1/2) [ mean |f_k - f_bar|^2 / (3 sigma_f^2) + mean |w_k - w_bar|^2 / (3 sigma_w^2) ]`,
//! which is about 1 for a sensor at rest whose per-sample noise is `sigma_f`, `sigma_w` (the
//! variance form of the detectors compared by Skog et al., "Zero-velocity detection: an algorithm
//! evaluation", IEEE TBME 2010). It is insensitive to biases and to gravity. A vehicle cruising
//! without vibration also has a small variance, so the navigator combines this test with the
//! estimated speed and, when available, the GNSS speed.

use nalgebra::Vector3;

use crate::imu::ImuIncrement;

/// Detector settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorConfig {
    /// Per-sample specific-force noise (m/s^2), one sigma.
    pub sigma_f: f64,
    /// Per-sample angular-rate noise (rad/s), one sigma.
    pub sigma_w: f64,
    /// Largest normalised statistic still called stationary.
    pub threshold: f64,
}

/// Outcome of the test over one window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowStats {
    /// The normalised statistic `T`.
    pub statistic: f64,
    /// Mean specific force over the window (m/s^2).
    pub f_mean: Vector3<f64>,
    /// Mean angular rate over the window (rad/s).
    pub w_mean: Vector3<f64>,
    /// Number of increments in the window.
    pub n: usize,
}

impl WindowStats {
    /// Whether the window looks stationary under `cfg`.
    pub fn is_stationary(&self, cfg: &DetectorConfig) -> bool {
        self.n >= 2 && self.statistic <= cfg.threshold
    }
}

/// Computes the window statistics of `incs` (mean rates of each increment).
pub fn window_stats<'a>(
    incs: impl Iterator<Item = &'a ImuIncrement> + Clone,
    cfg: &DetectorConfig,
) -> WindowStats {
    let mut n = 0usize;
    let (mut sf, mut sw) = (Vector3::zeros(), Vector3::zeros());
    for i in incs.clone() {
        sf += i.f_b();
        sw += i.w_ib_b();
        n += 1;
    }
    if n < 2 {
        return WindowStats {
            statistic: f64::INFINITY,
            f_mean: sf,
            w_mean: sw,
            n,
        };
    }
    let (f_mean, w_mean) = (sf / n as f64, sw / n as f64);
    let (mut vf, mut vw) = (0.0, 0.0);
    for i in incs {
        vf += (i.f_b() - f_mean).norm_squared();
        vw += (i.w_ib_b() - w_mean).norm_squared();
    }
    // Sample variances with n - 1, per axis, normalised by the expected noise.
    let k = 1.0 / (3.0 * (n as f64 - 1.0));
    let statistic = 0.5 * (vf * k / cfg.sigma_f.powi(2) + vw * k / cfg.sigma_w.powi(2));
    WindowStats {
        statistic,
        f_mean,
        w_mean,
        n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_distr::StandardNormal;

    fn inc(f: Vector3<f64>, w: Vector3<f64>) -> ImuIncrement {
        ImuIncrement {
            t: 0.0,
            dt: 0.01,
            dtheta_b: w * 0.01,
            dv_b: f * 0.01,
        }
    }

    #[test]
    fn white_noise_at_rest_gives_a_statistic_near_one_and_motion_a_large_one() {
        let cfg = DetectorConfig {
            sigma_f: 0.02,
            sigma_w: 0.002,
            threshold: 2.0,
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut noise = |s: f64| {
            Vector3::new(
                rng.sample::<f64, _>(StandardNormal) * s,
                rng.sample::<f64, _>(StandardNormal) * s,
                rng.sample::<f64, _>(StandardNormal) * s,
            )
        };
        let g = Vector3::new(0.1, -0.2, -9.8);
        let rest: Vec<_> = (0..400)
            .map(|_| inc(g + noise(0.02), Vector3::new(1e-4, 0.0, 0.0) + noise(0.002)))
            .collect();
        let s = window_stats(rest.iter(), &cfg);
        // E[T] = 1; with 400 samples its standard deviation is about 0.05.
        assert!((s.statistic - 1.0).abs() < 0.25, "{}", s.statistic);
        assert!(s.is_stationary(&cfg));
        // A 0.5 m/s^2 oscillation (a car pulling away) is far above the threshold.
        let moving: Vec<_> = (0..400)
            .map(|k| {
                inc(
                    g + Vector3::new(0.5 * (k as f64 * 0.05).sin(), 0.0, 0.0) + noise(0.02),
                    noise(0.002),
                )
            })
            .collect();
        assert!(!window_stats(moving.iter(), &cfg).is_stationary(&cfg));
    }
}
