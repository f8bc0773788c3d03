//! NEES from independent facts: errors drawn from N(0, P) (fixed seed) average to the
//! dimension within the chi-square bound of the sample size, land inside the 95 % interval
//! about 95 % of the time, and a single epoch's NEES is the quadratic form `e^T P^-1 e`.

mod eval_common;

use eval_common::*;
use nalgebra::{Matrix3, SMatrix, Vector3};
use navd::eval::{EvalOptions, NeesStats};
use navd::formats::NavFormat;
use navd::mech::{NavError, NavState};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// Correlated 3x3 covariances of position (m^2), velocity ((m/s)^2) and attitude (rad^2).
fn blocks() -> [Matrix3<f64>; 3] {
    let corr = |a: f64, b: f64, c: f64| Matrix3::new(1.0, a, b, a, 1.0, c, b, c, 1.0);
    let scale = |s: [f64; 3], c: Matrix3<f64>| {
        let d = Matrix3::from_diagonal(&Vector3::from(s));
        d * c * d
    };
    [
        scale([2.0, 3.0, 5.0], corr(0.6, -0.3, 0.2)),
        scale([0.05, 0.08, 0.1], corr(-0.5, 0.1, 0.4)),
        scale([1e-3, 2e-3, 8e-3], corr(0.3, 0.2, -0.7)),
    ]
}

fn block_diag(b: &[Matrix3<f64>; 3]) -> SMatrix<f64, 9, 9> {
    let mut p = SMatrix::<f64, 9, 9>::zeros();
    for (k, m) in b.iter().enumerate() {
        p.fixed_view_mut::<3, 3>(3 * k, 3 * k).copy_from(m);
    }
    p
}

/// The estimate whose error (truth minus estimate) with respect to `truth` is `e`.
fn estimate_with_error(truth: &NavState, e: &NavError) -> NavState {
    truth.corrected(&NavError {
        dr_n: -e.dr_n,
        dv_n: -e.dv_n,
        phi_n: -e.phi_n,
    })
}

/// `k` epochs with covariance `s_k^2 P` (s_k between 0.5 and 1.5) and errors drawn from
/// N(0, (f s_k)^2 P).
fn run(k: usize, f: f64, seed: u64) -> navd::eval::NeesReport {
    let states = truth_states(0.0, 0.01, k);
    let b = blocks();
    let l = b.map(|m| m.cholesky().unwrap().l());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let epochs: Vec<_> = states
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let sk = 1.0 + 0.5 * (i as f64 * 0.01).sin();
            let mut draw = |l: &Matrix3<f64>| {
                let z = Vector3::from_fn(|_, _| rng.sample::<f64, _>(StandardNormal));
                l * z * (f * sk)
            };
            let e = NavError {
                dr_n: draw(&l[0]),
                dv_n: draw(&l[1]),
                phi_n: draw(&l[2]),
            };
            epoch(estimate_with_error(s, &e), block_diag(&b) * (sk * sk))
        })
        .collect();
    let ev = eval(
        &nav_text(&states, NavFormat::Csv),
        &filtered_text(&epochs),
        &EvalOptions::default(),
    )
    .unwrap();
    ev.report.windows[0].nees.unwrap()
}

/// The two-sided 99.9 % interval of the mean of `k` independent chi-square(`dof`) values:
/// their sum is chi-square(`dof * k`).
fn mean_bound(dof: u32, k: usize) -> (f64, f64) {
    let d = ChiSquared::new(f64::from(dof) * k as f64).unwrap();
    (
        d.inverse_cdf(0.0005) / k as f64,
        d.inverse_cdf(0.9995) / k as f64,
    )
}

fn assert_consistent(n: &NeesStats, k: usize) {
    assert_eq!(n.epochs, k as u64);
    let (lo, hi) = mean_bound(n.dof, k);
    assert!(
        lo <= n.mean && n.mean <= hi,
        "dof {}: mean NEES {} outside [{lo}, {hi}]",
        n.dof,
        n.mean
    );
    // The fraction inside the 95 % interval is binomial(k, 0.95)/k: within 4 standard
    // deviations.
    let sd = (0.95 * 0.05 / k as f64).sqrt();
    assert!((n.frac_inside - 0.95).abs() < 4.0 * sd, "{n:?}");
    let sd = (0.025 * 0.975 / k as f64).sqrt();
    assert!((n.frac_below - 0.025).abs() < 4.0 * sd, "{n:?}");
    assert!((n.frac_above - 0.025).abs() < 4.0 * sd, "{n:?}");
    assert!((n.frac_inside + n.frac_below + n.frac_above - 1.0).abs() < 1e-12);
}

#[test]
fn errors_drawn_from_the_covariance_give_nees_of_the_dimension() {
    let k = 4000;
    let n = run(k, 1.0, 20240601);
    for (s, dof) in [(&n.pos, 3), (&n.vel, 3), (&n.att, 3), (&n.all, 9)] {
        assert_eq!(s.dof, dof);
        assert_consistent(s, k);
    }
    // The interval is the published chi-square one.
    assert!((n.pos.lower - 0.2158).abs() < 1e-4 && (n.pos.upper - 9.3484).abs() < 1e-4);
    assert!((n.all.lower - 2.7004).abs() < 1e-4 && (n.all.upper - 19.0228).abs() < 1e-4);
}

#[test]
fn errors_twice_the_covariance_are_flagged() {
    // Errors with twice the sigma: NEES about 4 x 3 = 12, far outside the bound, and most
    // epochs above the interval's upper end is the optimistic-filter signature.
    let k = 2000;
    let n = run(k, 2.0, 7);
    let (_, hi) = mean_bound(3, k);
    assert!(
        n.pos.mean > hi && (n.pos.mean / 12.0 - 1.0).abs() < 0.1,
        "{:?}",
        n.pos
    );
    assert!(n.all.frac_above > 0.3, "{:?}", n.all);
    // Half the sigma: NEES about 3 / 4, epochs below the lower end.
    let n = run(k, 0.5, 8);
    let (lo, _) = mean_bound(3, k);
    assert!(
        n.att.mean < lo && (n.att.mean / 0.75 - 1.0).abs() < 0.1,
        "{:?}",
        n.att
    );
    assert!(n.att.frac_below > 0.1, "{:?}", n.att);
}

#[test]
fn one_epoch_nees_is_the_quadratic_form_with_the_full_block() {
    let truth = truth_at(3.0);
    let b = blocks();
    let e = NavError {
        dr_n: Vector3::new(1.0, -2.0, 4.0),
        dv_n: Vector3::new(0.03, 0.05, -0.1),
        phi_n: Vector3::new(-1e-3, 2e-3, 5e-3),
    };
    let ev = eval(
        &nav_text(&[truth], NavFormat::Csv),
        &filtered_text(&[epoch(estimate_with_error(&truth, &e), block_diag(&b))]),
        &EvalOptions::default(),
    )
    .unwrap();
    let n = ev.report.windows[0].nees.unwrap();
    let q = |x: &Vector3<f64>, p: &Matrix3<f64>| (x.transpose() * p.try_inverse().unwrap() * x)[0];
    let want = [q(&e.dr_n, &b[0]), q(&e.dv_n, &b[1]), q(&e.phi_n, &b[2])];
    for (got, want) in [n.pos.mean, n.vel.mean, n.att.mean].iter().zip(want) {
        // The position error is rebuilt through the files and the Earth model to ~1e-6 m.
        assert!((got / want - 1.0).abs() < 1e-5, "{got} vs {want}");
    }
    assert!((n.all.mean / want.iter().sum::<f64>() - 1.0).abs() < 1e-5);
    // Ignoring the correlations would give a different number for this error.
    let diag: f64 = (0..3).map(|i| e.dr_n[i].powi(2) / b[0][(i, i)]).sum();
    assert!((diag / want[0] - 1.0).abs() > 0.1);
}
