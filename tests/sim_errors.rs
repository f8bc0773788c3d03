//! Statistics of the simulated IMU errors against the datasheet model they were drawn from.
//!
//! Each bound is a multiple of the sampling standard deviation of the estimator, computed from
//! the number of samples: for `n` independent normal samples the sample standard deviation has
//! a relative standard deviation of `1 / sqrt(2 n)`; a sample autocorrelation of a first-order
//! Gauss-Markov series of length `T` at lag `tau` has a standard deviation of
//! `sqrt((1 - 3 e^-2) tau / T)` (Bartlett's formula for an AR(1) process).

mod sim_common;

use nalgebra::{Matrix3, Vector3};
use navd::imu::{ImuErrorSpec, ImuErrors};
use navd::sim::{ImuErrorGenerator, Simulator};
use sim_common::*;

/// Sampling tolerance factor (in standard deviations of the estimator).
const K: f64 = 5.0;

fn spec(text: &str) -> ImuErrors {
    toml::from_str::<ImuErrorSpec>(text)
        .unwrap()
        .to_si()
        .unwrap()
}

fn std_dev(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
}

fn autocorr(x: &[f64], lag: usize) -> f64 {
    let n = x.len();
    let m = x.iter().sum::<f64>() / n as f64;
    let var: f64 = x.iter().map(|v| (v - m).powi(2)).sum();
    let cov: f64 = (0..n - lag).map(|i| (x[i] - m) * (x[i + lag] - m)).sum();
    cov / var
}

/// ARW and VRW through the whole simulator: a stationary run with white noise only; the
/// measured-minus-true increments and rates are the noise itself.
#[test]
fn white_noise_matches_arw_and_vrw() {
    let mut s = scenario("static.toml");
    s.segments = vec![navd::sim::SegmentCommand::Static { duration: 3600.0 }];
    s.imu.rate_hz = 100.0;
    s.imu.substeps = 2;
    s.imu.errors =
        spec("[gyro]\narw_deg_per_sqrt_h = 0.25\n[accel]\nvrw_m_per_s_per_sqrt_h = 0.03\n");
    let dt = 0.01;
    let arw = 0.25f64.to_radians() / 60.0;
    let vrw = 0.03 / 60.0;
    let mut inc = [
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
    ];
    let mut rate_ratio_err = 0.0f64;
    for e in Simulator::new(&s).unwrap() {
        let (Some(m), Some(t)) = (e.increment, e.true_increment) else {
            continue;
        };
        let dg = m.gyro - t.dtheta_b;
        let da = m.accel - t.dv_b;
        for i in 0..3 {
            inc[i].push(dg[i]);
            inc[3 + i].push(da[i]);
        }
        // The rate sample carries the same draw scaled to density / sqrt(dt).
        let rg = e.rates.gyro - e.truth.w_ib_b;
        rate_ratio_err = rate_ratio_err.max((rg * dt - dg).amax() / (arw * dt.sqrt()));
    }
    let n = inc[0].len() as f64;
    assert_eq!(n, 360_000.0);
    let tol = K / (2.0 * n).sqrt();
    for (i, x) in inc.iter().enumerate() {
        let expect = if i < 3 { arw } else { vrw } * dt.sqrt();
        let r = std_dev(x) / expect;
        assert!(
            (r - 1.0).abs() < tol,
            "axis {i}: std / expected = {r}, tol {tol}"
        );
        // White: no correlation between successive samples (sd of r_1 is 1 / sqrt(n)).
        let r1 = autocorr(x, 1);
        assert!(r1.abs() < K / n.sqrt(), "axis {i}: lag-1 correlation {r1}");
    }
    assert!(rate_ratio_err < 1e-9, "{rate_ratio_err}");
}

/// Gauss-Markov bias instability: stationary variance sigma^2 and autocorrelation e^-1 at
/// lag tau, from the exact discrete update.
#[test]
fn gauss_markov_bias_has_its_variance_and_correlation_time() {
    let e = spec(
        "[gyro]\nbias_instability_deg_per_h = 3.5\nbias_correlation_time_s = 100.0\n\
         [accel]\nbias_instability_mg = 0.05\nbias_correlation_time_s = 100.0\n",
    );
    let dt = 1.0;
    let n = 1_000_000;
    let mut g = ImuErrorGenerator::new(&e, 7, dt);
    let mut series: Vec<Vec<f64>> = (0..6).map(|_| Vec::with_capacity(n)).collect();
    for _ in 0..n {
        let (gy, ac) = g.gauss_markov();
        for i in 0..3 {
            series[i].push(gy[i]);
            series[3 + i].push(ac[i]);
        }
        g.advance();
    }
    let t_over_tau = n as f64 * dt / 100.0;
    // Autocorrelation at lag tau, averaged over the six independent series.
    let r_tau: f64 = series.iter().map(|x| autocorr(x, 100)).sum::<f64>() / 6.0;
    let sd = ((1.0 - 3.0 * (-2.0f64).exp()) / t_over_tau / 6.0).sqrt();
    assert!(
        (r_tau - (-1.0f64).exp()).abs() < K * sd,
        "r(tau) = {r_tau}, sd {sd}"
    );
    // And at lag 2 tau, e^-2 (looser: the same order of sampling error).
    let r_2tau: f64 = series.iter().map(|x| autocorr(x, 200)).sum::<f64>() / 6.0;
    assert!(
        (r_2tau - (-2.0f64).exp()).abs() < K * sd,
        "r(2 tau) = {r_2tau}"
    );
    // Variance: for AR(1) with phi = e^-dt/tau the sample variance has relative variance
    // (2 / n) (1 + phi^2) / (1 - phi^2).
    let phi = (-dt / 100.0f64).exp();
    let rel_sd = (2.0 / n as f64 * (1.0 + phi * phi) / (1.0 - phi * phi)).sqrt();
    for (i, x) in series.iter().enumerate() {
        let sigma = if i < 3 {
            e.gyro.gm_sigma
        } else {
            e.accel.gm_sigma
        };
        let r = std_dev(x).powi(2) / sigma.powi(2);
        assert!(
            (r - 1.0).abs() < K * rel_sd,
            "axis {i}: var ratio {r}, sd {rel_sd}"
        );
    }
}

/// Random walks: each step is an independent N(0, q^2 dt).
#[test]
fn bias_random_walk_steps_have_density_q() {
    let e = spec(
        "[gyro]\nrate_random_walk_deg_per_h_per_sqrt_h = 0.5\n\
         [accel]\naccel_random_walk_mg_per_sqrt_h = 0.02\n",
    );
    let dt = 0.01;
    let n = 200_000;
    let mut g = ImuErrorGenerator::new(&e, 11, dt);
    let mut steps: Vec<Vec<f64>> = (0..6).map(|_| Vec::with_capacity(n)).collect();
    let (mut pg, mut pa) = g.random_walk();
    assert_eq!(pg, Vector3::zeros());
    for _ in 0..n {
        g.advance();
        let (rg, ra) = g.random_walk();
        for i in 0..3 {
            steps[i].push(rg[i] - pg[i]);
            steps[3 + i].push(ra[i] - pa[i]);
        }
        (pg, pa) = (rg, ra);
    }
    let q = [e.gyro.random_walk, e.accel.random_walk];
    for (i, x) in steps.iter().enumerate() {
        let r = std_dev(x) / (q[i / 3] * dt.sqrt());
        assert!(
            (r - 1.0).abs() < K / (2.0 * n as f64).sqrt(),
            "axis {i}: {r}"
        );
        assert!(autocorr(x, 1).abs() < K / (n as f64).sqrt());
    }
    // The bias the generator reports is the turn-on bias (none here) plus the walk.
    assert_eq!(g.bias().gyro, pg);
}

/// The random constants, drawn once per run: their spread over many seeds is the datasheet
/// sigma; misalignment matrices have a zero diagonal.
#[test]
fn random_constants_have_the_datasheet_spread() {
    let e = spec(
        "[gyro]\nbias_deg_per_h = 5.0\nscale_factor_ppm = 300.0\nmisalignment_mrad = 0.5\n\
         [accel]\nbias_mg = 2.0\nscale_factor_ppm = 1000.0\nmisalignment_mrad = 1.0\n",
    );
    let seeds = 3000u64;
    let mut bias = [Vec::new(), Vec::new()];
    let mut scale = [Vec::new(), Vec::new()];
    let mut mis = [Vec::new(), Vec::new()];
    for seed in 0..seeds {
        let r = *ImuErrorGenerator::new(&e, seed, 0.005).realised();
        for (k, t) in [r.gyro, r.accel].iter().enumerate() {
            bias[k].extend(t.turn_on_bias.iter());
            scale[k].extend(t.scale.iter());
            for i in 0..3 {
                assert_eq!(t.misalignment[(i, i)], 0.0);
                for j in 0..3 {
                    if i != j {
                        mis[k].push(t.misalignment[(i, j)]);
                    }
                }
            }
        }
    }
    let check = |x: &[f64], sigma: f64, what: &str| {
        let r = std_dev(x) / sigma;
        let tol = K / (2.0 * x.len() as f64).sqrt();
        assert!((r - 1.0).abs() < tol, "{what}: {r} (tol {tol})");
    };
    for (k, s) in [e.gyro, e.accel].iter().enumerate() {
        check(&bias[k], s.bias, "turn-on bias");
        check(&scale[k], s.scale, "scale factor");
        check(&mis[k], s.misalignment, "misalignment");
    }
    // Different seeds give different constants; the same seed the same.
    let a = *ImuErrorGenerator::new(&e, 1, 0.005).realised();
    let b = *ImuErrorGenerator::new(&e, 1, 0.005).realised();
    let c = *ImuErrorGenerator::new(&e, 2, 0.005).realised();
    assert_eq!(a, b);
    assert_ne!(a, c);
}

/// The model `y = (I + S + M) x + b dt` holds for the increments the files carry, with `S`, `M`
/// read back from `imu_errors.toml` and `b` from `imu_errors.csv`, and `x` from an error-free
/// run of the same scenario (no white noise here, so the identity is exact to rounding).
#[test]
fn files_carry_the_error_model() {
    let mut s = scenario("drive15.toml");
    s.segments.truncate(8);
    s.gnss = None;
    s.imu.errors = spec(
        "[gyro]\nbias_deg_per_h = 50.0\nbias_instability_deg_per_h = 10.0\n\
         bias_correlation_time_s = 30.0\nscale_factor_ppm = 3000.0\nmisalignment_mrad = 2.0\n\
         [accel]\nbias_mg = 5.0\nscale_factor_ppm = 2000.0\nmisalignment_mrad = 3.0\n\
         accel_random_walk_mg_per_sqrt_h = 0.5\n",
    );
    let dir = out_dir("files_carry_the_error_model");
    navd::sim::run_to_dir(&s, &dir).unwrap();
    let consts: toml::Table = std::fs::read_to_string(dir.join("imu_errors.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let gain = |triad: &str| {
        let t = consts[triad].as_table().unwrap();
        let sf: Vec<f64> = t["scale_factor"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect();
        let m = t["misalignment_rad"].as_array().unwrap();
        let mut g = Matrix3::identity();
        for i in 0..3 {
            let row = m[i].as_array().unwrap();
            g[(i, i)] += sf[i];
            for j in 0..3 {
                g[(i, j)] += row[j].as_float().unwrap();
            }
        }
        g
    };
    let (gg, ga) = (gain("gyro"), gain("accel"));
    assert!(
        (gg - Matrix3::identity()).amax() > 1e-4,
        "constants were drawn"
    );
    let read = |name: &str| -> Vec<Vec<f64>> {
        std::fs::read_to_string(dir.join(name))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let (incs, biases) = (read("imu_increments.csv"), read("imu_errors.csv"));
    let mut ideal = s.clone();
    ideal.imu.errors_enabled = false;
    let truth: Vec<_> = Simulator::new(&ideal)
        .unwrap()
        .filter_map(|e| e.true_increment)
        .collect();
    assert_eq!(incs.len(), truth.len());
    for (k, (row, t)) in incs.iter().zip(&truth).enumerate() {
        let b = &biases[k + 1];
        assert_eq!(b[0], row[0]);
        let bg = Vector3::new(b[1], b[2], b[3]);
        let ba = Vector3::new(b[4], b[5], b[6]);
        let y_g = gg * t.dtheta_b + bg * t.dt;
        let y_a = ga * t.dv_b + ba * t.dt;
        assert!(
            (Vector3::new(row[1], row[2], row[3]) - y_g).amax() < 1e-17,
            "row {k}"
        );
        assert!(
            (Vector3::new(row[4], row[5], row[6]) - y_a).amax() < 1e-15,
            "row {k}: {} {:?}",
            Vector3::new(row[4], row[5], row[6]) - y_a,
            row
        );
    }
    // The bias file starts at the turn-on bias plus the initial Gauss-Markov state, and the
    // constant accelerometer part is the turn-on bias of imu_errors.toml plus the walk.
    let b0 = consts["accel"]["turn_on_bias_mps2"].as_array().unwrap()[0]
        .as_float()
        .unwrap();
    assert!((biases[0][4] - b0).abs() < 1e-15);
}
