//! navd-eval errors and statistics from independent facts: a nav file equal to the truth has
//! no error, a known constant offset gives exactly that RMS and mean (truth minus estimate),
//! windows select the epochs they cover, truth at another rate is interpolated.

mod eval_common;

use eval_common::*;
use nalgebra::Vector3;
use navd::eval::{EvalOptions, TrajectoryFormat};
use navd::formats::NavFormat;

fn opts() -> EvalOptions {
    EvalOptions::default()
}

#[test]
fn a_nav_file_equal_to_the_truth_has_zero_error() {
    let truth = nav_text(&truth_states(100.0, 0.01, 1001), NavFormat::Csv);
    let ev = eval(&truth, &truth, &opts()).unwrap();
    let r = &ev.report;
    assert_eq!(r.matching.matched, 1001);
    assert_eq!(r.matching.exact, 1001);
    assert_eq!(r.convention, "truth_minus_estimate");
    let w = &r.windows[0];
    assert_eq!(w.epochs, 1001);
    assert_eq!((w.first_t_s, w.last_t_s), (100.0, 110.0));
    for (name, c) in w.errors.rows() {
        assert!(c.rms <= 1e-12 && c.max_abs <= 1e-12, "{name}: {c:?}");
    }
    // A nav CSV has no covariance: no NEES.
    assert!(w.nees.is_none());
    assert_eq!(r.nav_format, TrajectoryFormat::NavCsv.name());
}

#[test]
fn a_constant_offset_gives_exactly_that_rms_with_the_sign_of_truth_minus_estimate() {
    let states = truth_states(0.0, 0.005, 2001);
    let dv = Vector3::new(0.1, -0.2, 0.05);
    let nav: Vec<_> = states.iter().map(|s| offset(s, 1.0, dv, 0.1)).collect();
    let ev = eval(
        &nav_text(&states, NavFormat::Csv),
        &nav_text(&nav, NavFormat::Csv),
        &opts(),
    )
    .unwrap();
    let e = &ev.report.windows[0].errors;
    // The estimate is 1 m north of the truth: truth - estimate = -1 m north. The chord of a
    // 1 m meridian arc sags 1 / (2 R) = 8e-8 m below the local level; the file rounds the
    // latitude to 1e-12 deg (1e-7 m).
    let tol = 1e-6;
    assert!((e.pos_n_m.rms - 1.0).abs() < tol, "{:?}", e.pos_n_m);
    assert!((e.pos_n_m.mean + 1.0).abs() < tol);
    assert!((e.pos_n_m.max_abs - 1.0).abs() < tol);
    assert!(e.pos_e_m.rms < tol && e.pos_d_m.rms < tol);
    assert!((e.pos_hor_m.rms - 1.0).abs() < tol && (e.pos_3d_m.rms - 1.0).abs() < tol);
    // Velocity: -dv, written to 1e-6 m/s.
    for (c, want) in [
        (&e.vel_n_mps, -0.1),
        (&e.vel_e_mps, 0.2),
        (&e.vel_d_mps, -0.05),
    ] {
        assert!(
            (c.mean - want).abs() < 1e-6 && (c.rms - want.abs()).abs() < 1e-6,
            "{c:?}"
        );
    }
    let hor = 0.1f64.hypot(0.2);
    assert!((e.vel_hor_mps.rms - hor).abs() < 1e-6);
    assert!((e.vel_3d_mps.rms - (hor.hypot(0.05))).abs() < 1e-6);
    // Yaw 0.1 deg more in the estimate: the yaw difference is -0.1 deg even where the yaw
    // wraps through 180 deg, and phi_n is a rotation of -0.1 deg about down. Euler angles are
    // written to 1e-9 deg.
    let tol = 1e-8;
    assert!((e.yaw_deg.mean + 0.1).abs() < tol && (e.yaw_deg.rms - 0.1).abs() < tol);
    assert!((e.att_d_deg.mean + 0.1).abs() < tol && (e.att_d_deg.rms - 0.1).abs() < tol);
    assert!((e.att_3d_deg.rms - 0.1).abs() < tol);
    for c in [&e.roll_deg, &e.pitch_deg, &e.att_n_deg, &e.att_e_deg] {
        assert!(c.rms < tol, "{c:?}");
    }
}

#[test]
fn windows_select_the_epochs_they_cover() {
    // 1 m offset up to 5 s, 3 m after.
    let states = truth_states(0.0, 0.01, 1001);
    let nav: Vec<_> = states
        .iter()
        .map(|s| {
            offset(
                s,
                if s.t < 4.999 { 1.0 } else { 3.0 },
                Vector3::zeros(),
                0.0,
            )
        })
        .collect();
    let (truth, nav) = (
        nav_text(&states, NavFormat::Csv),
        nav_text(&nav, NavFormat::Csv),
    );
    let mut o = opts();
    o.windows = vec![(0.0, 4.995), (5.0, 10.0), (2.0, 7.0)];
    let ev = eval(&truth, &nav, &o).unwrap();
    let w = &ev.report.windows;
    assert_eq!(w.len(), 3);
    // Ends included: 0.00 .. 4.99 is 500 epochs, 5.00 .. 10.00 is 501, 2.00 .. 7.00 is 501.
    assert_eq!([w[0].epochs, w[1].epochs, w[2].epochs], [500, 501, 501]);
    assert_eq!((w[1].first_t_s, w[1].last_t_s), (5.0, 10.0));
    assert_eq!((w[0].t0_s, w[0].t1_s), (0.0, 4.995));
    assert!((w[0].errors.pos_n_m.rms - 1.0).abs() < 1e-6);
    assert!((w[1].errors.pos_n_m.rms - 3.0).abs() < 1e-6);
    // The overlapping window: 300 epochs at 1 m, 201 at 3 m.
    let mixed = ((300.0 + 201.0 * 9.0) / 501.0f64).sqrt();
    assert!((w[2].errors.pos_n_m.rms - mixed).abs() < 1e-6);
    assert!((w[2].errors.pos_n_m.max_abs - 3.0).abs() < 1e-6);
    assert!(w[2].errors.pos_n_m.t_max_s >= 5.0);
    // The default window is the whole overlap.
    let all = eval(&truth, &nav, &opts()).unwrap().report.windows[0];
    assert_eq!(all.epochs, 1001);
    assert_eq!((all.t0_s, all.t1_s), (0.0, 10.0));
    // A window outside the data is an error naming it and the data's span.
    o.windows = vec![(20.0, 30.0)];
    let err = eval(&truth, &nav, &o).unwrap_err().to_string();
    assert!(
        err.contains("window 20 .. 30 s holds no evaluated epoch"),
        "{err}"
    );
    assert!(err.contains("0 .. 10 s"), "{err}");
    o.windows = vec![(3.0, 1.0)];
    let err = eval(&truth, &nav, &o).unwrap_err().to_string();
    assert!(err.contains("start must be before the end"), "{err}");
}

#[test]
fn truth_at_another_rate_is_interpolated() {
    // Truth at 10 Hz, nav at 100 Hz on motion that is linear in latitude, longitude, height
    // and velocity, with a constant yaw rate: linear interpolation and slerp are exact.
    let truth = nav_text(&truth_states(0.0, 0.1, 101), NavFormat::Csv);
    let nav = nav_text(&truth_states(0.0, 0.01, 1001), NavFormat::Csv);
    let ev = eval(&truth, &nav, &opts()).unwrap();
    let m = &ev.report.matching;
    assert_eq!((m.matched, m.exact, m.interpolated), (1001, 101, 900));
    let e = &ev.report.windows[0].errors;
    assert!(e.pos_3d_m.max_abs < 1e-6, "{:?}", e.pos_3d_m);
    assert!(e.vel_3d_mps.max_abs < 1e-9);
    assert!(e.att_3d_deg.max_abs < 1e-8, "{:?}", e.att_3d_deg);
    // With a 0.05 s limit the 0.1 s gaps are not bridged.
    let mut o = opts();
    o.max_gap_s = Some(0.05);
    let err = eval(&truth, &nav, &o).unwrap_err().to_string();
    assert!(
        err.starts_with("nav.csv:3: no truth at t = 0.01 s"),
        "{err}"
    );
    assert!(
        err.contains("more than the interpolation limit of 0.05 s"),
        "{err}"
    );
    o.max_gap_s = None;
    let err = eval(&truth, &nav, &o).unwrap_err().to_string();
    assert!(err.contains("exact matching"), "{err}");
}

#[test]
fn nav_rows_outside_the_truth_are_counted_not_evaluated() {
    let truth = nav_text(&truth_states(1.0, 0.01, 101), NavFormat::Csv);
    let nav = nav_text(&truth_states(0.0, 0.01, 301), NavFormat::Csv);
    let ev = eval(&truth, &nav, &opts()).unwrap();
    let m = &ev.report.matching;
    assert_eq!((m.before_truth, m.matched, m.after_truth), (100, 101, 100));
    assert_eq!((m.truth_t0_s, m.truth_t1_s), (1.0, 2.0));
    assert_eq!((m.nav_t0_s, m.nav_t1_s), (0.0, 3.0));
    assert_eq!(ev.report.windows[0].epochs, 101);
}

#[test]
fn kfgins_nav_text_is_read_with_week_zero_seconds() {
    let states = truth_states(500.0, 0.01, 201);
    let truth = nav_text(&states, NavFormat::Csv);
    let nav = nav_text(&states, NavFormat::KfGins);
    let ev = eval(&truth, &nav, &opts()).unwrap();
    assert_eq!(ev.report.nav_format, "kfgins");
    assert_eq!(ev.report.matching.matched, 201);
    assert!(ev.report.windows[0].errors.pos_3d_m.max_abs < 1e-6);
}

#[test]
fn skipping_by_phase_needs_a_filtered_file() {
    let truth = nav_text(&truth_states(0.0, 0.01, 11), NavFormat::Csv);
    let mut o = opts();
    o.skip_phase_before_running = true;
    let err = eval(&truth, &truth, &o).unwrap_err().to_string();
    assert!(
        err.contains("nav.csv: skipping epochs before the filter runs needs the phase column"),
        "{err}"
    );
}

#[test]
fn json_has_stable_keys_and_null_for_what_is_missing() {
    let states = truth_states(0.0, 0.01, 101);
    let nav: Vec<_> = states
        .iter()
        .map(|s| offset(s, 2.0, Vector3::zeros(), 0.0))
        .collect();
    let ev = eval(
        &nav_text(&states, NavFormat::Csv),
        &nav_text(&nav, NavFormat::Csv),
        &opts(),
    )
    .unwrap();
    let v: serde_json::Value = serde_json::from_str(&ev.report.to_json()).unwrap();
    // serde_json's map sorts the keys; compare as sets, and check the order in the text.
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort_unstable();
    let mut want = [
        "truth_file",
        "truth_format",
        "nav_file",
        "nav_format",
        "convention",
        "matching",
        "nees_interval",
        "windows",
    ];
    want.sort_unstable();
    assert_eq!(keys, want);
    let w = &v["windows"][0];
    let rms = w["errors"]["pos_n_m"]["rms"].as_f64().unwrap();
    assert!((rms - 2.0).abs() < 1e-6);
    assert!(w["nees"].is_null());
    assert_eq!(v["matching"]["max_gap_s"].as_f64(), Some(0.1));
    assert_eq!(v["nees_interval"]["kind"], "two_sided");
    let json = ev.report.to_json();
    let at = |k: &str| json.find(&format!("\"{k}\":")).unwrap();
    let comps = navd::eval::stats::COMPONENTS;
    assert_eq!(w["errors"].as_object().unwrap().len(), comps.len());
    assert!(comps.windows(2).all(|p| at(p[0]) < at(p[1])));
    // The text report has one row per component.
    let text = ev.report.to_text();
    for name in navd::eval::stats::COMPONENTS {
        assert!(text.contains(&format!("\n{name} ")), "{name}");
    }
}
