//! Vibration, exact turn-on biases and stamp jitter (`[imu.vibration]`, `[imu.turn_on_bias]`,
//! `[imu.timestamps]`), checked against physics and the recording `drive15_vibration` is sized
//! after, never against numbers taken from the code's output.
//!
//! Statistical bounds are `K` standard deviations of the estimator. For `y = s + w` with a
//! (nearly) deterministic line `s` of mean square `a^2` and white noise of variance `sigma^2`
//! over `n` samples, the sample mean square has the standard deviation
//! `sqrt(4 a^2 sigma^2 + 2 sigma^4) / sqrt(n)`; the sample mean of a sinusoid of RMS `a` over
//! `n` samples at `f dt` cycles per sample differs from 0 by at most
//! `sqrt(2) a / (n |sin(pi f dt)|)`.

mod sim_common;

use std::f64::consts::{PI, SQRT_2};

use nalgebra::Vector3;
use navd::sim::{Scenario, SegmentCommand, Simulator};
use sim_common::*;

const K: f64 = 5.0;
/// WGS-84 Earth rate (rad/s).
const OMEGA_E: f64 = 7.292_115e-5;

/// Amplitude of the sinusoid of frequency `f` in `x` sampled at `t` (one-sided DFT).
fn amplitude(x: &[f64], t: &[f64], f: f64) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (x, t) in x.iter().zip(t) {
        let p = 2.0 * PI * f * t;
        re += x * p.cos();
        im -= x * p.sin();
    }
    2.0 * (re * re + im * im).sqrt() / x.len() as f64
}

/// The frequency on `grid` with the largest amplitude.
fn peak(x: &[f64], t: &[f64], grid: impl Iterator<Item = f64>) -> f64 {
    grid.map(|f| (f, amplitude(x, t, f)))
        .fold((0.0, -1.0), |b, c| if c.1 > b.1 { c } else { b })
        .0
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn rms_about_mean(x: &[f64]) -> f64 {
    let m = mean(x);
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
}

/// Rates (gyro deg/s, accel m/s^2) of the epochs with `t0 <= t <= t1`, per channel, with the
/// epoch times.
fn rates(s: &Scenario, t0: f64, t1: f64) -> (Vec<Vec<f64>>, Vec<f64>) {
    let mut ch = vec![Vec::new(); 6];
    let mut t = Vec::new();
    for e in Simulator::new(s).unwrap() {
        if e.truth.t < t0 || e.truth.t > t1 {
            continue;
        }
        for i in 0..3 {
            ch[i].push(e.rates.gyro[i].to_degrees());
            ch[3 + i].push(e.rates.accel[i]);
        }
        t.push(e.truth.t);
    }
    (ch, t)
}

/// The recording: per-axis RMS at rest, engine running (gyro deg/s, accel m/s^2).
const RECORDED_GYRO_DEG_S: [f64; 3] = [0.4, 2.4, 0.1];
const RECORDED_ACCEL_MPS2: [f64; 3] = [0.07, 0.1, 0.6];

/// drive15_vibration at rest (the first 59 s, before the first ramp): per-axis RMS of the
/// rates minus their mean = the recording's, within the sampling bound (see the header) plus
/// the rounding of the scenario's amplitudes to 4 decimals.
#[test]
fn rest_rms_matches_the_recording() {
    let s = scenario("drive15_vibration.toml");
    let (ch, _) = rates(&s, 0.0, 59.0);
    let n = ch[0].len() as f64;
    assert_eq!(n, 5901.0);
    let dt = s.imu.dt();
    let white_g = (0.23 / 60.0) / dt.sqrt(); // ARW (deg/sqrt(s)) / sqrt(dt), deg/s
    let white_a = (0.04 / 60.0) / dt.sqrt();
    for i in 0..6 {
        let (expect, sigma) = if i < 3 {
            (RECORDED_GYRO_DEG_S[i], white_g)
        } else {
            (RECORDED_ACCEL_MPS2[i - 3], white_a)
        };
        let a2 = expect * expect - sigma * sigma;
        let sd_ms = (4.0 * a2 * sigma * sigma + 2.0 * sigma.powi(4)).sqrt() / n.sqrt();
        let tol = K * sd_ms / (2.0 * expect * expect) + 1e-3;
        let rms = rms_about_mean(&ch[i]);
        assert!(
            (rms / expect - 1.0).abs() < tol,
            "channel {i}: rms {rms} vs recorded {expect} (tol {tol})"
        );
    }
}

/// The spectrum at rest peaks at the engine line (27 Hz, wander 0.3 Hz RMS) on every axis.
#[test]
fn rest_spectrum_peaks_at_the_engine_line() {
    let s = scenario("drive15_vibration.toml");
    let (ch, t) = rates(&s, 0.0, 59.0);
    for (i, x) in ch.iter().enumerate() {
        let m = mean(x);
        let x: Vec<f64> = x.iter().map(|v| v - m).collect();
        let f = peak(&x, &t, (2..=98).map(|j| j as f64 * 0.5));
        assert!((f - 27.0).abs() <= 1.0, "channel {i}: peak at {f} Hz");
    }
}

/// Aliasing: a 130 Hz line sampled at 100 Hz. The rate samples are point values: the line
/// appears at 130 - 100 = 30 Hz with its full amplitude `sqrt(2) a`. The increments integrate
/// it: the same alias, attenuated by `|sinc(pi f dt)| = |sin(1.3 pi) / (1.3 pi)|` = 0.198.
#[test]
fn a_line_above_nyquist_aliases_and_averaging_attenuates_it() {
    let s = scenario_str(
        "[start]\nlat_deg = 30.5\nlon_deg = 114.3\nh_m = 25.0\n\
         [[segment]]\nkind = \"static\"\nduration_s = 60.0\n\
         [imu]\nrate_hz = 100.0\nsubsteps = 2\n\
         [imu.vibration]\nengine_freq_hz = 130.0\nengine_gyro_rms_deg_s = [1.0, 0.0, 0.0]\n\
         engine_accel_rms_mps2 = [0.0, 0.0, 0.5]\n",
    );
    let (mut rg, mut ig, mut ia, mut t) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for e in Simulator::new(&s).unwrap() {
        let (Some(m), Some(tr)) = (e.increment, e.true_increment) else {
            continue;
        };
        rg.push((e.rates.gyro.x - e.truth.w_ib_b.x).to_degrees());
        ig.push((m.gyro.x - tr.dtheta_b.x).to_degrees() / tr.dt);
        ia.push((m.accel.z - tr.dv_b.z) / tr.dt);
        t.push(e.truth.t);
    }
    let grid = || (1..=99).map(|j| j as f64 * 0.5);
    assert_eq!(peak(&rg, &t, grid()), 30.0);
    assert_eq!(peak(&ig, &t, grid()), 30.0);
    let x = 1.3 * PI;
    let att = (x.sin() / x).abs();
    let ar = amplitude(&rg, &t, 30.0);
    let ai = amplitude(&ig, &t, 30.0);
    let aa = amplitude(&ia, &t, 30.0);
    assert!(
        (ar / SQRT_2 - 1.0).abs() < 1e-9,
        "rate alias amplitude {ar}"
    );
    assert!(
        (ai / (SQRT_2 * att) - 1.0).abs() < 1e-6,
        "increment amplitude {ai}"
    );
    assert!(
        (aa / (0.5 * SQRT_2 * att) - 1.0).abs() < 1e-6,
        "accel amplitude {aa}"
    );
}

/// WGS-84 normal gravity (Somigliana, with the second-order height expansion).
fn normal_gravity(lat: f64, h: f64) -> f64 {
    let (ge, k, e2) = (9.780_325_335_9, 0.001_931_852_652_41, 0.006_694_379_990_13);
    let (a, f, m) = (6_378_137.0, 1.0 / 298.257_223_563, 0.003_449_786_003_08);
    let s2 = lat.sin().powi(2);
    let g0 = ge * (1.0 + k * s2) / (1.0 - e2 * s2).sqrt();
    g0 * (1.0 - 2.0 / a * (1.0 + f + m - 2.0 * f * s2) * h + 3.0 * h * h / (a * a))
}

/// The exact turn-on biases appear as the mean at rest: mean rate minus the Earth rate
/// (`c_n_b w_ie_n` at yaw 60 deg, level) = [80, -250, -620] deg/h; mean specific force plus
/// normal gravity = [3, -2.5, 4] mg. A 600 s stop with drive15_vibration's IMU and the bias
/// instability off (it is not the turn-on bias).
#[test]
fn exact_turn_on_biases_are_the_mean_at_rest() {
    let mut s = scenario("drive15_vibration.toml");
    s.segments = vec![SegmentCommand::Static { duration: 600.0 }];
    s.imu.errors.gyro.gm_sigma = 0.0;
    let (ch, _) = rates(&s, 0.0, 600.0);
    let n = ch[0].len() as f64;
    let dt = s.imu.dt();
    let (lat, yaw) = (30.5f64.to_radians(), 60.0f64.to_radians());
    let earth = Vector3::new(
        yaw.cos() * OMEGA_E * lat.cos(),
        -yaw.sin() * OMEGA_E * lat.cos(),
        -OMEGA_E * lat.sin(),
    );
    let (f_line, a_line) = (27.0, [0.3982, 2.3997, 0.0924]);
    for (i, expect) in [80.0, -250.0, -620.0].into_iter().enumerate() {
        let mean_deg_h = (mean(&ch[i]).to_radians() - earth[i]).to_degrees() * 3600.0;
        // white: (ARW / sqrt(dt)) / sqrt(n); line: the bound of the header, doubled for the wander.
        let white = (0.23 / 60.0) / dt.sqrt() / n.sqrt() * 3600.0;
        let line = 2.0 * SQRT_2 * a_line[i] * 3600.0 / (n * (PI * f_line * dt).sin());
        let tol = K * white + line;
        assert!(
            (mean_deg_h - expect).abs() < tol,
            "gyro {i}: {mean_deg_h} deg/h vs {expect} (tol {tol})"
        );
    }
    let g = normal_gravity(lat, 25.0);
    for (i, expect_mg) in [3.0, -2.5, 4.0].into_iter().enumerate() {
        let f_expect = if i == 2 { -g } else { 0.0 };
        let mean_mg = (mean(&ch[3 + i]) - f_expect) / 9.806_65 * 1e3;
        let white = (0.04 / 60.0) / dt.sqrt() / n.sqrt();
        let line = 2.0 * SQRT_2 * [0.0697, 0.0998, 0.6][i] / (n * (PI * f_line * dt).sin());
        let tol = (K * white + line) / 9.806_65 * 1e3 + 1e-3;
        assert!(
            (mean_mg - expect_mg).abs() < tol,
            "accel {i}: {mean_mg} mg vs {expect_mg} (tol {tol})"
        );
    }
}

/// Moving at the reference speed (the 20 m/s hold of drive15, 427-483 s) the road noise adds
/// its RMS in quadrature: measured minus true rate minus true bias has the mean square
/// `a^2 + r^2 + N^2 / dt` per axis. The road noise is correlated over `tau = 5.3 ms`
/// (lag-one correlation 0.15): the bound allows twice the independent-sample spread.
#[test]
fn road_noise_adds_when_moving() {
    let s = scenario("drive15_vibration.toml");
    let v = s.imu.vibration.unwrap();
    let (mut ss, mut n) = (Vector3::zeros(), 0.0);
    for e in Simulator::new(&s).unwrap() {
        if e.truth.t < 427.0 || e.truth.t > 483.0 {
            continue;
        }
        assert!((e.truth.v_n.norm() - 20.0).abs() < 1e-9);
        let d = e.rates.gyro - e.truth.w_ib_b - e.bias.gyro;
        ss += d.component_mul(&d);
        n += 1.0;
    }
    let dt = s.imu.dt();
    let white = (0.23f64 / 60.0).to_radians() / dt.sqrt();
    for i in 0..3 {
        let (a, r) = (v.engine_gyro_rms[i], v.road_gyro_rms[i]);
        let expect = a * a + r * r + white * white;
        let sd = (2.0
            * (4.0 * a * a * (r * r + white * white) + 2.0 * (r * r + white * white).powi(2))
            / n)
            .sqrt();
        let ms = ss[i] / n;
        assert!((ms - expect).abs() < K * sd, "axis {i}: {ms} vs {expect}");
        let without_road = a * a + white * white;
        assert!(
            ms - without_road > 0.5 * r * r,
            "axis {i}: the road noise shows"
        );
    }
}

/// The stamps jitter with the configured RMS (300 us), never go backwards, and the truth stays
/// on the regular grid; rates and increments of an epoch carry the same stamp.
#[test]
fn stamps_jitter_with_the_configured_rms() {
    let s = scenario("drive15_vibration.toml");
    let dt = s.imu.dt();
    let (mut prev, mut ss, mut n) = (f64::NEG_INFINITY, 0.0, 0.0);
    for (k, e) in Simulator::new(&s).unwrap().enumerate() {
        assert_eq!(e.truth.t, k as f64 / 100.0);
        assert!(e.rates.t > prev, "stamp goes backwards at {}", e.truth.t);
        if let Some(i) = e.increment {
            assert_eq!(i.t, e.rates.t);
        }
        prev = e.rates.t;
        ss += (e.rates.t - e.truth.t).powi(2);
        n += 1.0;
    }
    let rms = (ss / n).sqrt();
    assert!(
        (rms / 300e-6 - 1.0).abs() < K * (0.5 / n).sqrt(),
        "rms {rms}"
    );
    assert!(dt > 20.0 * 300e-6);
}

/// The equivalent densities navd-sim reports agree with the simulated increments: at rest, the
/// per-axis standard deviation of the increments (minus their mean) over `sqrt(dt)` is the
/// reported per-sample density; the rate RMS is the recording's.
#[test]
fn reported_equivalent_noise_matches_the_simulated_increments() {
    let mut s = scenario("drive15_vibration.toml");
    s.segments = vec![SegmentCommand::Static { duration: 600.0 }];
    s.imu.errors.gyro.gm_sigma = 0.0;
    let sim = Simulator::new(&s).unwrap();
    let eq = sim.equivalent_noise(false).unwrap();
    let mut ch = vec![Vec::new(); 6];
    for e in sim {
        if let Some(m) = e.increment {
            for i in 0..3 {
                ch[i].push(m.gyro[i]);
                ch[3 + i].push(m.accel[i]);
            }
        }
    }
    let n = ch[0].len() as f64;
    let dt = s.imu.dt();
    for i in 0..6 {
        let reported = if i < 3 {
            eq.per_sample.0[i]
        } else {
            eq.per_sample.1[i - 3]
        };
        let measured = rms_about_mean(&ch[i]) / dt.sqrt();
        // Mostly a line plus a little white noise: the sd of the RMS is at most that of the
        // white part, 1 / sqrt(2 n) relative.
        assert!(
            (measured / reported - 1.0).abs() < K / (2.0 * n).sqrt() + 1e-3,
            "channel {i}: {measured} vs reported {reported}"
        );
        let rate = if i < 3 {
            eq.rate_rms.0[i].to_degrees() / RECORDED_GYRO_DEG_S[i]
        } else {
            eq.rate_rms.1[i - 3] / RECORDED_ACCEL_MPS2[i - 3]
        };
        assert!(
            (rate - 1.0).abs() < 1e-3,
            "channel {i}: rate rms ratio {rate}"
        );
    }
}

/// Tables with zero sizes leave drive15 exactly as it was (the new processes draw from
/// streams of their own), and an exact turn-on bias changes nothing but the bias.
#[test]
fn new_tables_leave_the_other_draws_unchanged() {
    let text = std::fs::read_to_string(config("drive15.toml")).unwrap();
    let plain = scenario("drive15.toml");
    let zero = scenario_str(&format!(
        "{text}\n[imu.vibration]\nengine_freq_hz = 27.0\nengine_freq_wander_hz = 0.3\n\
         engine_freq_wander_time_s = 2.0\n[imu.timestamps]\njitter_rms_us = 0.0\n"
    ));
    let biased = scenario_str(&format!(
        "{text}\n[imu.turn_on_bias]\ngyro_deg_per_h = [80.0, -250.0, -620.0]\n"
    ));
    let given = Vector3::new(80.0, -250.0, -620.0).map(|x: f64| (x / 3600.0).to_radians());
    let drawn = Simulator::new(&plain)
        .unwrap()
        .realised_errors()
        .gyro
        .turn_on_bias;
    let runs = Simulator::new(&plain)
        .unwrap()
        .zip(Simulator::new(&zero).unwrap())
        .zip(Simulator::new(&biased).unwrap());
    let mut n = 0;
    for ((p, z), b) in runs {
        assert_eq!(
            p, z,
            "zero-sized vibration and jitter change epoch {}",
            p.truth.t
        );
        assert_eq!(p.truth, b.truth);
        assert_eq!(p.gnss, b.gnss);
        assert_eq!(p.bias.accel, b.bias.accel);
        let d = b.bias.gyro - p.bias.gyro - (given - drawn);
        assert!(d.amax() < 1e-18, "bias difference at {}", p.truth.t);
        n += 1;
    }
    assert_eq!(n, 180_001);
}

/// Bad values are reported with the key and its line.
#[test]
fn bad_vibration_and_stamp_values_are_rejected() {
    let base = std::fs::read_to_string(config("drive15.toml")).unwrap();
    for (extra, key) in [
        (
            "[imu.vibration]\nengine_freq_hz = 0.0\n",
            "imu.vibration.engine_freq_hz",
        ),
        (
            "[imu.vibration]\nengine_freq_hz = 27.0\nengine_freq_wander_hz = 0.3\n",
            "imu.vibration.engine_freq_wander_time_s",
        ),
        (
            "[imu.vibration]\nengine_freq_hz = 27.0\nroad_gyro_rms_deg_s = [0.1, -0.1, 0.1]\n",
            "imu.vibration.road_gyro_rms_deg_s.y",
        ),
        (
            "[imu.timestamps]\njitter_rms_us = 600.0\n",
            "imu.timestamps.jitter_rms_us",
        ),
        (
            "[imu.timestamps]\nresolution_us = 2000.0\n",
            "imu.timestamps.resolution_us",
        ),
    ] {
        let text = format!("{base}\n{extra}");
        let e = Scenario::from_toml(&text, "x.toml", "x")
            .unwrap_err()
            .to_string();
        let line = text.lines().count();
        assert!(e.contains(key), "{e}");
        assert!(e.starts_with("x.toml:"), "{e}");
        let reported: usize = e.split(':').nth(1).unwrap().parse().unwrap();
        assert!(
            reported > line - 4 && reported <= line,
            "{e} (file has {line} lines)"
        );
    }
    let typo = format!("{base}\n[imu.vibration]\nengine_freq_hz = 27.0\nengine_rms = 1.0\n");
    assert!(Scenario::from_toml(&typo, "x", "x").is_err());
}
