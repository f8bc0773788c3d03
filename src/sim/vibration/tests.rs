//! Unit tests of the vibration processes against closed forms derived independently of the
//! code (stationary autocorrelations, the integral of a sinusoid). Statistical bounds are `K`
//! standard deviations of the estimator: the sample variance of `n` independent normal draws
//! has a relative standard deviation of `sqrt(2 / n)`.

use super::*;

const K: f64 = 5.0;

fn line_only(freq: f64, wander: f64) -> VibrationConfig {
    VibrationConfig {
        engine_freq_hz: freq,
        engine_freq_per_speed: 0.0,
        engine_freq_wander_hz: wander,
        engine_freq_wander_time_s: 2.0,
        engine_gyro_rms: Vector3::new(1.0, 2.0, 0.5),
        engine_accel_rms: Vector3::new(0.1, 0.2, 0.6),
        road_gyro_rms: Vector3::zeros(),
        road_accel_rms: Vector3::zeros(),
        road_ref_speed: 20.0,
        road_bandwidth_hz: 30.0,
        seed: 7,
    }
}

/// Stationary unit Gauss-Markov process, autocorrelation `e^{-|s|/tau}`: over one step `h`,
/// `var(u) = 1`, `cov(u_k, J_k) = integral_0^h e^{-s/tau} ds = tau (1 - e^{-h/tau})` and
/// `var(J) = 2 integral_0^h (h - s) e^{-s/tau} ds = 2 tau [h - tau (1 - e^{-h/tau})]`.
#[test]
fn gauss_markov_step_has_the_stationary_moments() {
    let (tau, h) = (0.0053, 0.01);
    let step = GaussMarkovStep::new(tau, h);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let n = 40_000;
    let (mut su, mut sj, mut suj, mut su0u) = (0.0, 0.0, 0.0, 0.0);
    for _ in 0..n {
        let u0: f64 = rng.sample(StandardNormal);
        let (z1, z2) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
        let (u, j) = step.apply(u0, z1, z2);
        su += u * u;
        sj += j * j;
        suj += u * j;
        su0u += u0 * u;
    }
    let n_f = n as f64;
    let e = (-h / tau).exp();
    let var_j = 2.0 * tau * (h - tau * (1.0 - e));
    let cov = tau * (1.0 - e);
    let tol = K * (2.0 / n_f).sqrt();
    assert!((su / n_f - 1.0).abs() < tol, "var u {}", su / n_f);
    assert!(
        (sj / n_f / var_j - 1.0).abs() < tol,
        "var J {} {var_j}",
        sj / n_f
    );
    // The correlation of (u, J) is high; its estimator's sd is below 1/sqrt(n) for both.
    let corr = cov / var_j.sqrt();
    assert!(
        (suj / n_f / var_j.sqrt() - corr).abs() < K / n_f.sqrt(),
        "cov"
    );
    assert!(
        (su0u / n_f - e).abs() < K / n_f.sqrt(),
        "lag-one correlation"
    );
}

/// A pure line: the point samples have the RMS `a`, the increments `a h |sinc(pi f h)|`
/// (the integral of `sqrt(2) a cos(w t)` over `h` has amplitude `sqrt(2) a h sinc(w h / 2)`).
#[test]
fn pure_line_rms_of_rates_and_increments() {
    let h = 0.01;
    for f in [27.0, 130.0] {
        let cfg = line_only(f, 0.0);
        let mut g = VibrationGenerator::new(&cfg, 0.0);
        let n = 20_000;
        let (mut sr, mut si) = (Vector3::zeros(), Vector3::zeros());
        for _ in 0..n {
            let s = g.step(h, 0.0);
            sr += s.gyro_rate.component_mul(&s.gyro_rate);
            si += s.dtheta.component_mul(&s.dtheta);
        }
        let att = ((PI * f * h).sin() / (PI * f * h)).abs();
        for i in 0..3 {
            let a = cfg.engine_gyro_rms[i];
            let rms_r = (sr[i] / n as f64).sqrt();
            let rms_i = (si[i] / n as f64).sqrt();
            assert!(
                (rms_r / a - 1.0).abs() < 1e-3,
                "f {f}: rate rms {rms_r} vs {a}"
            );
            assert!(
                (rms_i / (a * h * att) - 1.0).abs() < 1e-3,
                "f {f}: inc rms {rms_i}"
            );
        }
    }
}

/// The engine line with a wandering frequency adds no random walk: the integrated angle stays
/// within `2 sqrt(2) a / w` (the integral of `sqrt(2) a cos(Theta)` is
/// `sqrt(2) a [sin Theta] / Theta'` plus a small term), whereas white noise of the per-sample
/// equivalent density would grow as `sqrt(T)`.
#[test]
fn wandering_line_integrates_to_a_bounded_angle() {
    let h = 0.01;
    let cfg = line_only(27.0, 0.3);
    let mut g = VibrationGenerator::new(&cfg, 0.0);
    let mut sum = Vector3::zeros();
    let mut worst = 0.0f64;
    let n = 60_000; // 600 s
    for _ in 0..n {
        sum += g.step(h, 0.0).dtheta;
        worst = worst.max(sum.y.abs());
    }
    let a = cfg.engine_gyro_rms.y;
    let w_min = TAU * (27.0 - 5.0 * 0.3);
    let bound = 2.0 * std::f64::consts::SQRT_2 * a / w_min;
    assert!(worst < 1.5 * bound, "max |angle| {worst} vs bound {bound}");
    let (var_inc, _) = cfg.increment_variance(h, 0.0);
    let white_like = (var_inc.y * n as f64).sqrt();
    assert!(white_like > 100.0 * bound, "the comparison is meaningful");
    assert_eq!(cfg.low_frequency_psd(0.0).0, Vector3::zeros());
}

/// Road noise: none at rest; at speed `V` the rates have RMS `r V / V_ref` and the increments
/// the stationary variance of the integral, `s^2 2 tau [h - tau (1 - e^{-h/tau})]`.
#[test]
fn road_noise_scales_with_speed() {
    let h = 0.01;
    let mut cfg = line_only(27.0, 0.0);
    cfg.engine_gyro_rms = Vector3::zeros();
    cfg.engine_accel_rms = Vector3::zeros();
    cfg.road_gyro_rms = Vector3::new(0.01, 0.02, 0.005);
    cfg.road_accel_rms = Vector3::new(0.3, 0.3, 0.8);
    let mut g = VibrationGenerator::new(&cfg, 0.0);
    for _ in 0..100 {
        let s = g.step(h, 0.0);
        assert_eq!(s.gyro_rate, Vector3::zeros());
        assert_eq!(s.dv, Vector3::zeros());
    }
    let v = 10.0;
    let n = 100_000;
    let (mut sr, mut si) = (Vector3::zeros(), Vector3::zeros());
    for _ in 0..n {
        let s = g.step(h, v);
        sr += s.accel_rate.component_mul(&s.accel_rate);
        si += s.dv.component_mul(&s.dv);
    }
    let tau = 1.0 / (TAU * 30.0);
    let var_j = 2.0 * tau * (h - tau * (1.0 - (-h / tau).exp()));
    // Consecutive samples are correlated (e^{-h/tau} = 0.15): allow twice the iid spread.
    let tol = K * (2.0 * 2.0 / n as f64).sqrt();
    for i in 0..3 {
        let s = cfg.road_accel_rms[i] * v / 20.0;
        assert!(
            (sr[i] / n as f64 / (s * s) - 1.0).abs() < tol,
            "rate axis {i}"
        );
        assert!(
            (si[i] / n as f64 / (s * s * var_j) - 1.0).abs() < tol,
            "inc axis {i}"
        );
    }
}

/// The equivalent densities: a white noise of density `N` adds `N^2 h` to an increment, so a
/// pure line of RMS `a` has the per-sample equivalent `a sqrt(h) |sinc(pi f h)|`, added in
/// quadrature to the datasheet density; at rest its low-frequency equivalent is the datasheet's.
#[test]
fn equivalent_noise_of_a_line() {
    let h = 0.01;
    let cfg = line_only(27.0, 0.3);
    let (ng, na) = (1e-4, 1e-3);
    let e = EquivalentNoise::new(&cfg, (ng, na), h, [0.0]);
    let att = (PI * 27.0 * h).sin() / (PI * 27.0 * h);
    for i in 0..3 {
        let a = cfg.engine_gyro_rms[i];
        let expect = (ng * ng + a * a * h * att * att).sqrt();
        assert!((e.per_sample.0[i] / expect - 1.0).abs() < 1e-12);
        assert!((e.low_frequency.0[i] - ng).abs() < 1e-18);
        let rate = (ng * ng / h + a * a).sqrt();
        assert!((e.rate_rms.0[i] / rate - 1.0).abs() < 1e-12);
    }
    assert!((e.low_frequency.1.x - na).abs() < 1e-18);
}
