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
    /// Per-axis sample variance of the specific force ((m/s^2)^2).
    pub var_f: Vector3<f64>,
    /// Per-axis sample variance of the angular rate ((rad/s)^2).
    pub var_w: Vector3<f64>,
}

impl WindowStats {
    /// Whether the window looks stationary under `cfg`.
    pub fn is_stationary(&self, cfg: &DetectorConfig) -> bool {
        self.n >= 2 && self.statistic <= cfg.threshold
    }
}

/// Computes the window statistics of the increments' mean specific forces and rates
/// (`(f_b, w_ib_b)` of each, [`crate::imu::ImuIncrement::f_b`] and
/// [`crate::imu::ImuIncrement::w_ib_b`]).
pub fn window_stats(
    rates: impl Iterator<Item = (Vector3<f64>, Vector3<f64>)> + Clone,
    cfg: &DetectorConfig,
) -> WindowStats {
    let mut n = 0usize;
    let (mut sf, mut sw) = (Vector3::zeros(), Vector3::zeros());
    for (f_b, w_b) in rates.clone() {
        sf += f_b;
        sw += w_b;
        n += 1;
    }
    if n < 2 {
        return WindowStats {
            statistic: f64::INFINITY,
            f_mean: sf,
            w_mean: sw,
            n,
            var_f: Vector3::repeat(f64::INFINITY),
            var_w: Vector3::repeat(f64::INFINITY),
        };
    }
    let (f_mean, w_mean) = (sf / n as f64, sw / n as f64);
    let (mut vf, mut vw) = (Vector3::zeros(), Vector3::zeros());
    for (f_b, w_b) in rates {
        vf += (f_b - f_mean).map(|x| x * x);
        vw += (w_b - w_mean).map(|x| x * x);
    }
    // Sample variances with n - 1, per axis, normalised by the expected noise.
    let (var_f, var_w) = (vf / (n as f64 - 1.0), vw / (n as f64 - 1.0));
    let statistic = 0.5
        * (var_f.sum() / (3.0 * cfg.sigma_f.powi(2)) + var_w.sum() / (3.0 * cfg.sigma_w.powi(2)));
    WindowStats {
        statistic,
        f_mean,
        w_mean,
        n,
        var_f,
        var_w,
    }
}

/// Windows a [`RestLevel`] keeps.
const REST_WINDOWS: usize = 31;

/// What the vehicle's IMU is seen to do at rest: the per-axis variances of the windows in
/// which the vehicle was known to stand still (from GNSS, independently of the IMU), kept over
/// the last [`REST_WINDOWS`] such windows. Their median is the rest level: an engine idling
/// shakes a car far above the datasheet noise, and a detector normalised by the datasheet
/// alone would never call it stationary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestLevel {
    f: [Vector3<f64>; REST_WINDOWS],
    w: [Vector3<f64>; REST_WINDOWS],
    len: usize,
    next: usize,
    /// The medians, computed when a window is learnt (the detector reads them far more often).
    level: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl Default for RestLevel {
    fn default() -> Self {
        Self {
            f: [Vector3::zeros(); REST_WINDOWS],
            w: [Vector3::zeros(); REST_WINDOWS],
            len: 0,
            next: 0,
            level: None,
        }
    }
}

/// Per-axis median of the first `len` vectors.
fn median3(v: &[Vector3<f64>]) -> Vector3<f64> {
    let mut out = Vector3::zeros();
    let mut buf = [0.0; REST_WINDOWS];
    for axis in 0..3 {
        let b = &mut buf[..v.len()];
        for (x, s) in b.iter_mut().zip(v) {
            *x = s[axis];
        }
        b.sort_unstable_by(f64::total_cmp);
        out[axis] = b[b.len() / 2];
    }
    out
}

impl RestLevel {
    /// Windows needed before the level is used.
    pub const MIN_WINDOWS: usize = 3;

    /// Adds a window known to be at rest (non-finite variances are ignored).
    pub fn learn(&mut self, s: &WindowStats) {
        if !(s.var_f.iter().chain(s.var_w.iter())).all(|v| v.is_finite() && *v >= 0.0) {
            return;
        }
        self.f[self.next] = s.var_f;
        self.w[self.next] = s.var_w;
        self.next = (self.next + 1) % REST_WINDOWS;
        self.len = (self.len + 1).min(REST_WINDOWS);
        self.level = (self.len >= Self::MIN_WINDOWS)
            .then(|| (median3(&self.f[..self.len]), median3(&self.w[..self.len])));
    }

    /// Windows learnt so far (at most [`REST_WINDOWS`]).
    pub fn windows(&self) -> usize {
        self.len
    }

    /// The per-axis rest variances of specific force and rate, once enough windows are known.
    pub fn level(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        self.level
    }

    /// The statistic of `s` normalised per axis by the rest level where it exceeds the
    /// detector's datasheet noise, `T = (1/2) [mean_i var_f,i / ref_f,i + mean_i var_w,i /
    /// ref_w,i]` (about 1 at rest, as [`window_stats`]'s statistic for a datasheet-quiet IMU).
    pub fn statistic(&self, s: &WindowStats, cfg: &DetectorConfig) -> f64 {
        let (rf, rw) = self.level().unwrap_or((Vector3::zeros(), Vector3::zeros()));
        let (df, dw) = (cfg.sigma_f.powi(2), cfg.sigma_w.powi(2));
        let mut t = 0.0;
        for i in 0..3 {
            t += s.var_f[i] / rf[i].max(df) + s.var_w[i] / rw[i].max(dw);
        }
        t / 6.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::imu::ImuIncrement;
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
        let s = window_stats(rest.iter().map(|i| (i.f_b(), i.w_ib_b())), &cfg);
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
        assert!(
            !window_stats(moving.iter().map(|i| (i.f_b(), i.w_ib_b())), &cfg).is_stationary(&cfg)
        );
    }
}
