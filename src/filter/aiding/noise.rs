//! The IMU noise the filter actually faces, measured at rest.
//!
//! The configured (datasheet) white-noise densities are a floor, not the truth: in a car with
//! its engine running the per-sample noise is tens of times the datasheet's. Yet what drives
//! the error growth between two aiding updates is not the per-sample noise but the noise of the
//! rate and specific force **averaged over the update interval**: a 27 Hz engine line, averaged
//! over half a second, nearly cancels, while white noise of density `N` leaves `N^2 / tau`.
//!
//! So the density is measured as the Allan variance at the filter's time scale `tau`
//! (IEEE Std 952-1997, Annex C; El-Sheimy, Hou and Niu, "Analysis and modeling of inertial
//! sensors using Allan variance", IEEE TIM 2008): over consecutive, contiguous chunks of
//! length `tau` while stationary, `sigma_A^2(tau) = (1/2) <(y_{k+1} - y_k)^2>` of the chunk
//! means `y_k`, and for white noise `N^2 = tau sigma_A^2(tau)`. The Allan variance is blind to
//! a constant bias and to slow drift, and white noise gives the same `N` at every `tau`, so
//! an IMU as quiet as its datasheet leaves the filter's noise unchanged.
//!
//! The estimate forgets with a memory of [`MEMORY_CHUNKS`] chunks, so it follows a vehicle
//! whose engine is switched off or on between stops.

use nalgebra::Vector3;

use crate::imu::ImuIncrement;

/// Chunks of memory of the exponentially weighted Allan sums.
pub(super) const MEMORY_CHUNKS: f64 = 400.0;
/// Chunks needed before the estimate is used.
pub(super) const MIN_CHUNKS: f64 = 10.0;

/// Allan variance at one `tau` of both triads, accumulated while stationary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RestAllan {
    tau: f64,
    /// The chunk being filled: sum of increments and its length.
    dth: Vector3<f64>,
    dv: Vector3<f64>,
    len: f64,
    /// The previous complete chunk's means (contiguous with the current one).
    prev: Option<(Vector3<f64>, Vector3<f64>)>,
    /// Weighted sums of `(1/2)(y_{k+1} - y_k)^2` per axis and their weight.
    sum_w: Vector3<f64>,
    sum_f: Vector3<f64>,
    weight: f64,
}

impl RestAllan {
    /// An empty accumulator at averaging time `tau` (s).
    pub fn new(tau: f64) -> Self {
        Self {
            tau,
            dth: Vector3::zeros(),
            dv: Vector3::zeros(),
            len: 0.0,
            prev: None,
            sum_w: Vector3::zeros(),
            sum_f: Vector3::zeros(),
            weight: 0.0,
        }
    }

    /// Adds one increment; `stationary` false breaks the chain of contiguous chunks.
    pub fn add(&mut self, inc: &ImuIncrement, stationary: bool) {
        if !stationary || inc.dt.is_nan() || inc.dt <= 0.0 {
            self.dth = Vector3::zeros();
            self.dv = Vector3::zeros();
            self.len = 0.0;
            self.prev = None;
            return;
        }
        self.dth += inc.dtheta_b;
        self.dv += inc.dv_b;
        self.len += inc.dt;
        if self.len < self.tau {
            return;
        }
        let y = (self.dth / self.len, self.dv / self.len);
        if let Some((pw, pf)) = self.prev {
            let keep = 1.0 - 1.0 / MEMORY_CHUNKS;
            let dw = (y.0 - pw).map(|x| 0.5 * x * x);
            let df = (y.1 - pf).map(|x| 0.5 * x * x);
            if dw.iter().chain(df.iter()).all(|v| v.is_finite()) {
                self.sum_w = self.sum_w * keep + dw;
                self.sum_f = self.sum_f * keep + df;
                self.weight = self.weight * keep + 1.0;
            }
        }
        self.prev = Some(y);
        self.dth = Vector3::zeros();
        self.dv = Vector3::zeros();
        self.len = 0.0;
    }

    /// Per-axis white-noise densities `N = sqrt(tau sigma_A^2)` of the gyro (rad/sqrt(s)) and
    /// the accelerometer ((m/s)/sqrt(s)), once [`MIN_CHUNKS`] chunk pairs are in.
    pub fn densities(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        (self.weight >= MIN_CHUNKS).then(|| {
            let k = self.tau / self.weight;
            (
                (self.sum_w * k).map(f64::sqrt),
                (self.sum_f * k).map(f64::sqrt),
            )
        })
    }
}

/// The white-noise density to use for one triad: the root mean square over the axes of the
/// larger of the configured floor and the measured density (the filter's model is isotropic).
pub(super) fn density_in_use(floor: f64, measured: &Vector3<f64>) -> f64 {
    let ms = measured.iter().map(|m| m.max(floor).powi(2)).sum::<f64>() / 3.0;
    if ms.is_finite() && ms > 0.0 {
        ms.sqrt()
    } else {
        floor
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_distr::StandardNormal;

    fn run(n: usize, dt: f64, rate: impl Fn(usize) -> Vector3<f64>) -> RestAllan {
        let mut a = RestAllan::new(0.5);
        for k in 0..n {
            let w = rate(k);
            a.add(
                &ImuIncrement {
                    t: (k + 1) as f64 * dt,
                    dt,
                    dtheta_b: w * dt,
                    dv_b: Vector3::new(0.0, 0.0, -9.8) * dt,
                },
                true,
            );
        }
        a
    }

    #[test]
    fn white_noise_gives_its_density_and_a_bias_is_ignored() {
        // Rate samples with per-sample sigma s at 100 Hz: density N = s sqrt(dt).
        let (dt, s) = (0.01, 0.02);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let z: Vec<Vector3<f64>> = (0..100_000)
            .map(|_| {
                Vector3::new(
                    rng.sample(StandardNormal),
                    rng.sample(StandardNormal),
                    rng.sample(StandardNormal),
                )
            })
            .collect();
        let a = run(z.len(), dt, |k| Vector3::new(0.01, -0.3, 0.2) + z[k] * s);
        let (n_w, _) = a.densities().unwrap();
        // About 2000 chunk pairs, forgetting over 400: relative sigma of the variance about
        // 1/sqrt(400 / 2) = 7 %, of the density 3.5 %; allow 4 sigma.
        for i in 0..3 {
            let rel = n_w[i] / (s * dt.sqrt()) - 1.0;
            assert!(rel.abs() < 0.14, "axis {i}: {rel}");
        }
    }

    #[test]
    fn an_engine_line_averages_out_at_the_filter_time_scale() {
        // A 27 Hz line of 2.4 deg/s RMS sampled at 100 Hz: per sample far above a datasheet
        // density of 0.0038 deg/s/sqrt(Hz) (0.038 deg/s per sample), but the mean of n = 50
        // samples of a sinusoid of amplitude A is at most A / (n sin(pi f dt)) (the sum of a
        // geometric series of phasors), so two consecutive means differ by at most twice that.
        let (dt, f) = (0.01, 27.0);
        let amp = 2.4f64.to_radians() * 2f64.sqrt();
        let a = run(20_000, dt, |k| {
            let t = k as f64 * dt;
            Vector3::new(0.0, amp * (2.0 * std::f64::consts::PI * f * t).sin(), 0.0)
        });
        let (n_w, _) = a.densities().unwrap();
        let mean_max = amp / (50.0 * (std::f64::consts::PI * f * dt).sin());
        let bound = (0.5f64 * 0.5).sqrt() * 2.0 * mean_max;
        assert!(n_w[1] <= bound, "{} > {}", n_w[1], bound);
        // ... which, even in this worst case (13.5 cycles per chunk, so consecutive means
        // alternate in sign), is less than 0.4 of what the per-sample variance would claim as
        // white noise, s sqrt(dt).
        assert!(n_w[1] < 0.4 * (amp / 2f64.sqrt()) * dt.sqrt());
    }

    #[test]
    fn motion_breaks_the_chain_and_the_floor_holds() {
        let mut a = RestAllan::new(0.5);
        let inc = ImuIncrement {
            t: 0.01,
            dt: 0.01,
            dtheta_b: Vector3::zeros(),
            dv_b: Vector3::zeros(),
        };
        for _ in 0..1000 {
            a.add(&inc, false);
        }
        assert!(a.densities().is_none());
        assert_eq!(density_in_use(1e-3, &Vector3::zeros()), 1e-3);
        let d = density_in_use(1e-3, &Vector3::new(2e-3, 0.0, 0.0));
        assert!((d - (6e-6f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(density_in_use(1e-3, &Vector3::repeat(f64::NAN)), 1e-3);
    }
}

/// Largest factor [`InnovationScale`] puts on the noise variance.
pub(super) const MAX_Q_FACTOR: f64 = 1e4;
/// Gain of the log-variance integrator per GNSS innovation (position and velocity each): about
/// 100 innovations to move by e, 25 s at 4 Hz, long enough for the statistics of a window
/// (Mehra 1972) and short against the changes of a vehicle's vibration.
const Q_GAIN: f64 = 0.01;
/// The first innovations move the integrator faster, with the decreasing gains
/// `1 / (k + Q_START)` of a stochastic approximation (Robbins and Monro, 1951: the running
/// mean of the log-ratio) until they fall to [`Q_GAIN`], after `1 / Q_GAIN - Q_START`
/// innovations (about 11 s of 4 Hz positions and velocities): a vehicle whose noise is ten
/// times its datasheet's is matched within seconds of the start, not after half a minute of
/// inconsistent innovations that the robust weighting then cuts.
const Q_START: f64 = 10.0;

/// Online noise adaptation from the GNSS position innovations (covariance matching: Mehra,
/// "Approaches to adaptive filtering", IEEE TAC 1972; Mohamed and Schwarz, "Adaptive Kalman
/// filtering for INS/GPS", Journal of Geodesy 73, 1999): a consistent filter's normalised
/// innovation squared has the mean `m` (the measurement dimension). When the innovations are
/// larger than the filter predicts, the prediction (the IMU noise driving it) is too small.
/// Rather than solving for `Q` from the sample covariance (which can go negative and needs a
/// long window), the factor `q` on the IMU noise variance follows the log-ratio,
/// `log q += g (log(NIS / m) - E[log(chi2_m / m)])`, clamped to `[1, MAX_Q_FACTOR]`: it settles where the mean
/// log-NIS matches that of the chi-square, never below the measured or datasheet noise, and it
/// is always finite and positive. Only fixes the robust weighting keeps take part (an outlier
/// says nothing of `Q`), each with its NIS capped at the robust threshold.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct InnovationScale {
    log_q: f64,
    /// Innovations taken so far.
    count: f64,
}

impl InnovationScale {
    /// Takes one innovation of dimension `m` with normalised square `nis`.
    pub fn update(&mut self, nis: f64, m: usize) {
        if !nis.is_finite() || nis < 0.0 || m == 0 {
            return;
        }
        // E[log(chi2_m / m)] is below 0 (Jensen): for m = 3 it is -0.3634 (psi(3/2) - log(3/2)),
        // so a consistent filter leaves the integrator where it is.
        let expected = log_chi2_mean_over_m(m);
        let gain = (1.0 / (self.count + Q_START)).max(Q_GAIN);
        self.count += 1.0;
        let step = gain * ((nis.max(1e-6) / m as f64).ln() - expected);
        self.log_q = (self.log_q + step).clamp(0.0, MAX_Q_FACTOR.ln());
    }

    /// The factor on the IMU white-noise variance (1 to [`MAX_Q_FACTOR`]).
    pub fn factor(&self) -> f64 {
        self.log_q.exp().clamp(1.0, MAX_Q_FACTOR)
    }
}

/// `E[log(X / m)]` for `X` chi-square with `m` degrees of freedom: `psi(m/2) + log(2/m)`.
fn log_chi2_mean_over_m(m: usize) -> f64 {
    // psi(k/2) by recurrence from psi(1/2) = -gamma - 2 ln 2 and psi(1) = -gamma.
    const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;
    let mut psi = if m % 2 == 0 {
        -EULER_GAMMA
    } else {
        -EULER_GAMMA - 2.0 * std::f64::consts::LN_2
    };
    let mut x = if m % 2 == 0 { 1.0 } else { 0.5 };
    while x < m as f64 / 2.0 - 1e-9 {
        psi += 1.0 / x;
        x += 1.0;
    }
    psi + (2.0 / m as f64).ln()
}

#[cfg(test)]
mod innovation_tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_distr::StandardNormal;

    #[test]
    fn digamma_recurrence_matches_published_values() {
        // psi(3/2) = 2 - gamma - 2 ln 2 = 0.03649; E[log(chi2_3 / 3)] = psi(3/2) + ln(2/3).
        assert!(
            (log_chi2_mean_over_m(3) - (0.036_489_973_978_576_5 + (2f64 / 3.0).ln())).abs() < 1e-12
        );
        // m = 2: chi2_2 / 2 is a unit exponential, E[log] = -gamma.
        assert!((log_chi2_mean_over_m(2) + 0.577_215_664_901_532_9).abs() < 1e-12);
    }

    fn run(scale2: f64, n: usize) -> f64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut a = InnovationScale::default();
        for _ in 0..n {
            let nis: f64 = (0..3)
                .map(|_| rng.sample::<f64, _>(StandardNormal).powi(2) * scale2)
                .sum();
            a.update(nis, 3);
        }
        a.factor()
    }

    #[test]
    fn consistent_innovations_leave_the_noise_alone_and_large_ones_raise_it() {
        // Consistent: the factor stays near 1 (its floor).
        assert!(run(1.0, 5000) < 1.5);
        // Innovations 4x the predicted variance: the factor rises (the integrator has no
        // feedback here, so it runs to its cap: in the filter the growing Q brings NIS back).
        assert!(run(4.0, 200) > 10.0);
    }

    #[test]
    fn the_first_innovations_move_the_factor_as_a_running_mean() {
        // Innovations whose log-ratio is a constant L above a consistent filter's: after k of
        // them the integrator holds L times the sum of its gains, the harmonic numbers
        // H(k + 9) - H(9) while the gains 1 / (j + 10) exceed 0.01, then 0.01 each.
        let l = 0.5;
        let nis = 3.0 * (log_chi2_mean_over_m(3) + l).exp();
        let mut a = InnovationScale::default();
        let mut sum = 0.0;
        for k in 0..300 {
            a.update(nis, 3);
            sum += if k + 10 <= 100 {
                1.0 / (k + 10) as f64
            } else {
                0.01
            };
            let want = (l * sum).exp();
            assert!(
                (a.factor() / want - 1.0).abs() < 1e-9,
                "{k}: {} vs {want}",
                a.factor()
            );
        }
        // Ten innovations (about 1 s of 4 Hz positions and velocities) already raise the
        // factor by exp(L (H(19) - H(9))) = exp(0.5 * 0.6688): 40 %.
    }

    #[test]
    fn adversarial_innovations_never_give_a_bad_factor() {
        let mut a = InnovationScale::default();
        for nis in [
            f64::NAN,
            f64::INFINITY,
            -1.0,
            0.0,
            1e300,
            1e-300,
            f64::MIN_POSITIVE,
        ] {
            for _ in 0..1000 {
                a.update(nis, 3);
                let f = a.factor();
                assert!(
                    f.is_finite() && (1.0..=MAX_Q_FACTOR).contains(&f),
                    "{nis}: {f}"
                );
            }
        }
    }
}

#[cfg(test)]
mod property_tests {
    use super::*;
    use proptest::prelude::*;

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            proptest::num::f64::ANY,
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(-0.0),
            0.0..1e3f64,
            1e-300..1e-200f64,
        ]
    }

    proptest! {
        // Failures are kept beside this file (src/filter/aiding/noise.proptest-regressions), not
        // in a folder at the repository's top.
        #![proptest_config(ProptestConfig {
            failure_persistence: Some(Box::new(
                proptest::test_runner::FileFailurePersistence::WithSource("proptest-regressions"),
            )),
            ..ProptestConfig::default()
        })]

        /// Whatever the innovations, the factor on the noise is finite and in [1, cap]: the
        /// adaptation never drives a variance to zero, negative or non-finite.
        #[test]
        fn innovation_scale_stays_finite_and_bounded(
            seq in proptest::collection::vec((any_f64(), 0usize..6), 0..400)
        ) {
            let mut a = InnovationScale::default();
            for (nis, m) in seq {
                a.update(nis, m);
                let f = a.factor();
                prop_assert!(f.is_finite() && (1.0..=MAX_Q_FACTOR).contains(&f), "{}", f);
            }
        }

        /// Adversarial IMU increments at rest never give a non-finite or negative density, and
        /// the density in use never falls below the floor.
        #[test]
        fn rest_allan_densities_stay_finite_and_above_the_floor(
            seq in proptest::collection::vec((any_f64(), any_f64(), any_f64(), any::<bool>()), 0..600),
            floor in 1e-9..1e-1f64,
        ) {
            let mut a = RestAllan::new(0.05);
            for (w, f, dt, still) in seq {
                a.add(
                    &ImuIncrement {
                        t: 0.0,
                        dt: dt.abs().min(0.02),
                        dtheta_b: Vector3::repeat(w),
                        dv_b: Vector3::repeat(f),
                    },
                    still,
                );
                if let Some((n_w, n_f)) = a.densities() {
                    for n in n_w.iter().chain(n_f.iter()) {
                        prop_assert!(n.is_finite() && *n >= 0.0, "{}", n);
                    }
                    let g = density_in_use(floor, &n_w);
                    let h = density_in_use(floor, &n_f);
                    prop_assert!(g.is_finite() && g >= floor, "{}", g);
                    prop_assert!(h.is_finite() && h >= floor, "{}", h);
                }
            }
        }
    }
}
