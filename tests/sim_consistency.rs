//! Consistency of the simulator with the mechanizations: error-free IMU data integrated by
//! `navd::mech` from the true initial state must stay on the true trajectory.
//!
//! Run with `cargo test --release --test sim_consistency -- --nocapture` to see the figures.

mod sim_common;

use nalgebra::Vector3;
use navd::earth::wgs84::OMEGA_IE;
use navd::mech::MechKind;
use navd::sim::{Scenario, Simulator};
use sim_common::*;

/// The acceptance bounds of the project brief over the 15-minute drive.
const MAX_POS_M: f64 = 0.2;
const MAX_VEL_MPS: f64 = 2e-3;
const MAX_ATT_DEG: f64 = 2e-4;

fn ideal(name: &str) -> Scenario {
    let mut s = scenario(name);
    s.imu.errors_enabled = false;
    s
}

fn check(kind: MechKind, input: Input) {
    let m = mech_errors(&ideal("drive15.toml"), kind, input);
    eprintln!(
        "drive15 {kind:?} {input:?}: max |dr| {:.3e} m, |dv| {:.3e} m/s, |phi| {:.3e} deg over {} epochs",
        m.pos_m, m.vel_mps, m.att_deg, m.epochs
    );
    assert_eq!(m.epochs, 180_000);
    assert!(m.pos_m < MAX_POS_M, "{m:?}");
    assert!(m.vel_mps < MAX_VEL_MPS, "{m:?}");
    assert!(m.att_deg < MAX_ATT_DEG, "{m:?}");
}

#[test]
fn ned_on_increments_follows_the_truth() {
    check(MechKind::Ned, Input::Increments);
}

#[test]
fn ecef_on_increments_follows_the_truth() {
    check(MechKind::Ecef, Input::Increments);
}

#[test]
fn tangent_on_increments_follows_the_truth() {
    check(MechKind::Tangent, Input::Increments);
}

/// Rates go through the trapezoidal rule of `IncrementBuilder`, whose error over an interval is
/// `-(dt^3 / 12) w''`: it telescopes to `(dt^2 / 12) (w'(t) - w'(t_a))` over a manoeuvre, about
/// 0.3 urad for the yaw-rate ramps of the drive (0.16 rad/s^2), and leaves small tilt residues
/// that gravity integrates. Still inside the brief's bounds at 200 Hz.
#[test]
fn every_mechanization_on_rates_follows_the_truth() {
    for kind in [MechKind::Ned, MechKind::Ecef, MechKind::Tangent] {
        check(kind, Input::Rates);
    }
}

/// The residual is the mechanization's own discretisation error: quartering the IMU interval
/// divides it by about 16 (second order), which a simulator inconsistency independent of the
/// interval would not do.
#[test]
fn residual_falls_as_dt_squared() {
    let run = |rate: f64| {
        let mut s = ideal("drive15.toml");
        s.imu.rate_hz = rate;
        mech_errors(&s, MechKind::Ned, Input::Increments)
    };
    let (coarse, fine) = (run(100.0), run(400.0));
    eprintln!("100 Hz {coarse:?}\n400 Hz {fine:?}");
    for (c, f) in [
        (coarse.pos_m, fine.pos_m),
        (coarse.vel_mps, fine.vel_mps),
        (coarse.att_deg, fine.att_deg),
    ] {
        let ratio = c / f;
        assert!((10.0..25.0).contains(&ratio), "ratio {ratio}: {c} vs {f}");
    }
}

/// The quadrature converges at Simpson's fourth order: its error over an interval is
/// `-(dt h^4 / 180) y''''` with `h = dt / N`. For the drive the largest fourth derivative is the
/// yaw-rate ramp, `P (2 pi)^3 / R^4` = 2.4 rad/s^5 (peak rate 0.157 rad/s, ramp 2 s), so two
/// substeps (h = 2.5 ms) err by up to ~3e-15 rad and four by 16 times less.
#[test]
fn quadrature_converges_at_fourth_order() {
    let run = |substeps| {
        let mut s = ideal("drive15.toml");
        s.imu.substeps = substeps;
        Simulator::new(&s).unwrap()
    };
    let diff = |n: usize| {
        let mut worst = (0.0f64, 0.0f64);
        for (a, b) in run(n).zip(run(32)) {
            if let (Some(x), Some(y)) = (a.true_increment, b.true_increment) {
                worst.0 = worst.0.max((x.dtheta_b - y.dtheta_b).amax());
                worst.1 = worst.1.max((x.dv_b - y.dv_b).amax());
            }
        }
        worst
    };
    let (d2, d4) = (diff(2), diff(4));
    eprintln!("vs 32 substeps: 2 -> {d2:?}, 4 -> {d4:?} (rad, m/s)");
    let dt = 1.0 / 200.0;
    let bound = |n: f64| {
        dt * (dt / n).powi(4) / 180.0 * 0.157 * (2.0 * std::f64::consts::PI).powi(3) / 16.0
    };
    assert!(d2.0 < 2.0 * bound(2.0), "{d2:?} vs {}", bound(2.0));
    assert!(d2.0 / d4.0 > 8.0, "{d2:?} {d4:?}");
    // The velocity increments, ~0.05 m/s, agree to rounding.
    assert!(d4.1 < 1e-14, "{d4:?}");
}

/// A pure rotation with a closed form: at rest, level, turning about the vertical at a
/// constant rate `P` (the plateau of a turn), `w_ib_b = [W_N cos psi, -W_N sin psi, W_D + P]`
/// with `W = w_ie_n`, so over `(t_a, t_b]` the angle increments are
/// `[W_N (sin psi_b - sin psi_a) / P, W_N (cos psi_b - cos psi_a) / P, (W_D + P)(t_b - t_a)]`
/// and, at zero height, `dv_b = [0, 0, -g (t_b - t_a)]`.
#[test]
fn pure_rotation_matches_the_closed_form() {
    let (lat_deg, yaw0_deg, angle_deg, dur, ramp) = (40.0f64, 10.0f64, 720.0f64, 40.0, 2.0);
    let s = scenario_str(&format!(
        "[start]\nlat_deg = {lat_deg}\nlon_deg = 5.0\nh_m = 0.0\nyaw_deg = {yaw0_deg}\n\
         [[segment]]\nkind = \"static\"\nduration_s = 1.0\n\
         [[segment]]\nkind = \"turn\"\nangle_deg = {angle_deg}\nduration_s = {dur}\nramp_s = {ramp}\n\
         [imu]\nrate_hz = 100.0\nerrors_enabled = false\n"
    ));
    let lat = lat_deg.to_radians();
    let p = angle_deg.to_radians() / (dur - ramp);
    let (w_n, w_d) = (OMEGA_IE * lat.cos(), -OMEGA_IE * lat.sin());
    let g = navd::earth::normal_gravity(lat, 0.0);
    // Heading on the plateau, which starts at t = 1 + ramp having turned P ramp / 2.
    let psi = |t: f64| yaw0_deg.to_radians() + p * ramp / 2.0 + p * (t - 1.0 - ramp);
    let mut checked = 0;
    let mut t_prev = 0.0;
    for e in Simulator::new(&s).unwrap() {
        let (t_a, t_b) = (t_prev, e.truth.t);
        t_prev = t_b;
        let Some(inc) = e.true_increment else {
            continue;
        };
        if t_a < 1.0 + ramp || t_b > 1.0 + dur - ramp {
            continue;
        }
        let (pa, pb) = (psi(t_a), psi(t_b));
        let dtheta = Vector3::new(
            w_n * (pb.sin() - pa.sin()) / p,
            w_n * (pb.cos() - pa.cos()) / p,
            (w_d + p) * (t_b - t_a),
        );
        let dv = Vector3::new(0.0, 0.0, -g * (t_b - t_a));
        assert!(
            (inc.dtheta_b - dtheta).amax() < 1e-16,
            "t={t_b}: {}",
            inc.dtheta_b - dtheta
        );
        assert!((inc.dv_b - dv).amax() < 1e-15, "t={t_b}: {}", inc.dv_b - dv);
        checked += 1;
    }
    assert!(checked > 3000, "{checked}");
}
