//! GNSS fixes: timing, outages, latency, lever arm and noise.

mod sim_common;

use std::collections::HashMap;

use nalgebra::Vector3;
use navd::earth::{c_e_n, geodetic_to_ecef};
use navd::gnss::GnssFix;
use navd::sim::{Scenario, SimEpoch, Simulator};
use sim_common::*;

fn run(s: &Scenario) -> (Vec<SimEpoch>, Vec<GnssFix>) {
    let mut sim = Simulator::new(s).unwrap();
    let mut epochs = Vec::new();
    let mut fixes = Vec::new();
    while let Some(e) = sim.next_epoch() {
        fixes.extend(e.gnss);
        epochs.push(e);
    }
    fixes.extend(sim.drain_pending_gnss());
    (epochs, fixes)
}

fn exact(name: &str) -> Scenario {
    let mut s = scenario(name);
    s.imu.errors_enabled = false;
    s.gnss.as_mut().unwrap().noise_enabled = false;
    s
}

#[test]
fn outage_holds_no_fix_and_the_rest_are_on_the_grid() {
    let s = scenario("drive15_outage.toml");
    let g = s.gnss.clone().unwrap();
    assert_eq!(g.outages.len(), 1);
    let o = g.outages[0];
    assert_eq!((o.start, o.end), (490.0, 550.0));
    let (_, fixes) = run(&s);
    assert!(fixes.iter().all(|f| f.t < o.start || f.t > o.end));
    // Every grid time t0 + offset + j / rate outside the outage has exactly one fix.
    let expected: Vec<f64> = (0..=900)
        .map(|j| s.start.t0 + g.offset_s + j as f64 / g.rate_hz)
        .filter(|t| !o.contains(*t))
        .collect();
    let got: Vec<f64> = fixes.iter().map(|f| f.t).collect();
    assert_eq!(got, expected);
    assert_eq!(got.len(), 901 - 61);
    // The same scenario without the outage has the missing fixes.
    let (_, all) = run(&scenario("drive15.toml"));
    assert_eq!(all.len(), 901);
}

#[test]
fn fixes_are_delivered_at_the_first_epoch_after_their_latency() {
    let mut s = scenario("drive15.toml");
    s.imu.errors_enabled = false;
    let g = s.gnss.as_mut().unwrap();
    g.latency_s = 0.123;
    g.offset_s = 0.4;
    g.rate_hz = 2.0;
    let dt = s.imu.dt();
    let mut n = 0;
    let mut sim = Simulator::new(&s).unwrap();
    while let Some(e) = sim.next_epoch() {
        if let Some(f) = e.gnss {
            assert!((f.t_arrival - f.t - 0.123).abs() < 1e-12);
            let wait = e.truth.t - f.t_arrival;
            assert!(
                (-1e-9..dt).contains(&wait),
                "fix at {} delivered at {}",
                f.t,
                e.truth.t
            );
            n += 1;
        }
    }
    // Measurement times 0.4 + j / 2 up to 899.9 s: 1800 fixes, the last arriving after the end.
    assert_eq!(n, 1799);
    let late = sim.drain_pending_gnss();
    assert_eq!(late.len(), 1);
    assert!((late[0].t - 899.9).abs() < 1e-9 && late[0].t_arrival > 900.0);
}

/// With exact fixes, antenna minus IMU position, resolved in NED, is the lever arm rotated into
/// NED, `c_b_n l_b`.
#[test]
fn antenna_position_is_offset_by_the_rotated_lever_arm() {
    let mut s = exact("drive15.toml");
    let l_b = Vector3::new(1.2, -0.4, -1.5);
    s.gnss.as_mut().unwrap().lever_arm_b = l_b;
    let (epochs, fixes) = run(&s);
    let truth: HashMap<i64, &SimEpoch> = epochs
        .iter()
        .map(|e| ((e.truth.t * 200.0).round() as i64, e))
        .collect();
    for f in &fixes {
        let e = truth[&((f.t * 200.0).round() as i64)];
        assert_eq!(e.truth.t, f.t);
        let p = e.truth.pos;
        let dr_n = c_e_n(p.lat, p.lon) * (geodetic_to_ecef(&f.pos) - geodetic_to_ecef(&p));
        let l_n = e.truth.q_b_n() * l_b;
        assert!((dr_n - l_n).norm() < 1e-8, "t={}: {}", f.t, dr_n - l_n);
        assert_eq!(f.sigma_pos_n, Vector3::new(1.5, 1.5, 2.0));
    }
    assert_eq!(fixes.len(), 901);
}

/// The antenna velocity is the time derivative of the antenna position: central differences
/// of exact 100 Hz fixes, resolved in NED, against the reported velocity (which includes the
/// lever-arm term `c_b_n (w_eb_b x l_b)`, up to 0.3 m/s here). The fixes are offset from the
/// IMU epochs, so this also checks the truth at times between epochs.
#[test]
fn antenna_velocity_is_the_derivative_of_antenna_position() {
    let mut s = exact("drive15.toml");
    let l_b = Vector3::new(1.2, -0.4, -1.5);
    let g = s.gnss.as_mut().unwrap();
    g.lever_arm_b = l_b;
    g.rate_hz = 100.0;
    g.offset_s = 0.0037;
    let (_, fixes) = run(&s);
    let mut no_lever = s.clone();
    no_lever.gnss.as_mut().unwrap().lever_arm_b = Vector3::zeros();
    let (_, at_imu) = run(&no_lever);
    let h = 0.01;
    let mut worst = 0.0f64;
    let mut lever_term = 0.0f64;
    for (f, g) in fixes.iter().zip(&at_imu) {
        lever_term = lever_term.max((f.vel.unwrap().v_n - g.vel.unwrap().v_n).norm());
    }
    for w in fixes.windows(3) {
        let (a, b, c) = (&w[0], &w[1], &w[2]);
        assert!((c.t - a.t - 2.0 * h).abs() < 1e-9);
        let v_fd = c_e_n(b.pos.lat, b.pos.lon)
            * (geodetic_to_ecef(&c.pos) - geodetic_to_ecef(&a.pos))
            / (2.0 * h);
        let v = b.vel.unwrap().v_n;
        worst = worst.max((v_fd - v).norm());
    }
    eprintln!("fd vs reported {worst:.2e} m/s, lever-arm term up to {lever_term:.3} m/s");
    // Central-difference error h^2 / 6 |d^3 r / dt^3|: the jerk of the antenna peaks near
    // 2 m/s^3 in the turn ramps, so about 3e-5 m/s.
    assert!(worst < 1e-4, "worst {worst}");
    assert!(
        lever_term > 0.2,
        "the lever arm moves the antenna: {lever_term}"
    );
}

/// Noise: antenna errors have the configured sigmas per axis, and they are independent.
#[test]
fn noise_has_the_configured_sigmas() {
    let mut noisy = scenario("static.toml");
    noisy.imu.errors_enabled = false;
    noisy.imu.rate_hz = 20.0;
    noisy.gnss.as_mut().unwrap().rate_hz = 20.0;
    let mut clean = noisy.clone();
    clean.gnss.as_mut().unwrap().noise_enabled = false;
    let (_, a) = run(&noisy);
    let (_, b) = run(&clean);
    assert_eq!(a.len(), b.len());
    let n = a.len() as f64;
    assert_eq!(n, 12_001.0);
    let mut sq = [0.0; 6];
    let mut cross = 0.0;
    for (f, g) in a.iter().zip(&b) {
        let dr =
            c_e_n(g.pos.lat, g.pos.lon) * (geodetic_to_ecef(&f.pos) - geodetic_to_ecef(&g.pos));
        let dv = f.vel.unwrap().v_n - g.vel.unwrap().v_n;
        for i in 0..3 {
            sq[i] += dr[i] * dr[i];
            sq[3 + i] += dv[i] * dv[i];
        }
        cross += dr.x * dr.y;
    }
    let sig = [1.5, 1.5, 2.0, 0.05, 0.05, 0.05];
    let tol = 5.0 / (2.0 * n).sqrt();
    for i in 0..6 {
        let r = (sq[i] / n).sqrt() / sig[i];
        assert!((r - 1.0).abs() < tol, "axis {i}: {r}");
    }
    let corr = cross / (sq[0] * sq[1]).sqrt();
    assert!(corr.abs() < 5.0 / n.sqrt(), "{corr}");
}
