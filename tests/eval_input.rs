//! navd-eval input checks: mismatched times and bad rows are rejected with errors that name
//! the file and the line.

mod eval_common;

use std::path::PathBuf;

use eval_common::*;
use nalgebra::SMatrix;
use navd::eval::{EvalError, EvalOptions, evaluate_files};
use navd::filter::aiding::PhaseKind;
use navd::formats::NavFormat;

fn files(truth: &str, nav: &str) -> (tempfile::TempDir, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let (t, n) = (dir.path().join("truth.csv"), dir.path().join("nav.csv"));
    std::fs::write(&t, truth).unwrap();
    std::fs::write(&n, nav).unwrap();
    (dir, t, n)
}

fn run(truth: &str, nav: &str, opts: &EvalOptions) -> Result<String, String> {
    let (_dir, t, n) = files(truth, nav);
    evaluate_files(&t, &n, opts)
        .map(|e| e.report.to_text())
        .map_err(|e| e.to_string())
}

fn replace_line(text: &str, line: usize, with: &str) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    lines[line - 1] = with;
    lines.join("\n") + "\n"
}

#[test]
fn files_in_different_clocks_have_no_overlap() {
    let truth = nav_text(&truth_states(0.0, 0.01, 101), NavFormat::Csv);
    let nav = nav_text(&truth_states(345_600.0, 0.01, 101), NavFormat::Csv);
    let err = run(&truth, &nav, &EvalOptions::default()).unwrap_err();
    assert!(err.starts_with("no common time: "), "{err}");
    assert!(err.contains("truth.csv covers 0 .. 1 s"), "{err}");
    assert!(err.contains("nav.csv covers 345600 .. 345601 s"), "{err}");
}

#[test]
fn epochs_offset_from_the_truth_need_interpolation_or_are_rejected() {
    // Same rate, shifted by 2.5 ms: with exact matching every row is rejected; the first one
    // inside the truth's span is named.
    let truth = nav_text(&truth_states(0.0, 0.005, 201), NavFormat::Csv);
    let nav = nav_text(&truth_states(0.0025, 0.005, 200), NavFormat::Csv);
    let o = EvalOptions {
        max_gap_s: None,
        ..EvalOptions::default()
    };
    let err = run(&truth, &nav, &o).unwrap_err();
    assert!(err.contains("nav.csv:2: no truth at t = 0.0025 s"), "{err}");
    assert!(err.contains("(0 s and 0.005 s)"), "{err}");
    // By default they are interpolated (and reported so).
    let text = run(&truth, &nav, &EvalOptions::default()).unwrap();
    assert!(text.contains("0 at a truth sample"), "{text}");
    assert!(text.contains("200 interpolated"), "{text}");
}

#[test]
fn times_that_do_not_increase_are_named_by_file_and_line() {
    let good = nav_text(&truth_states(0.0, 0.01, 20), NavFormat::Csv);
    let row5 = good.lines().nth(4).unwrap().to_owned();
    // Line 8 repeats the row of line 5 (t = 0.03 after 0.06).
    let bad = replace_line(&good, 8, &row5);
    let err = run(&good, &bad, &EvalOptions::default()).unwrap_err();
    assert!(
        err.contains("nav.csv:8: time 0.03 s is not after the previous row's 0.05 s"),
        "{err}"
    );
    let err = run(&bad, &good, &EvalOptions::default()).unwrap_err();
    assert!(
        err.contains("truth.csv:8: time 0.03 s is not after"),
        "{err}"
    );
}

#[test]
fn bad_rows_are_named_by_file_and_line() {
    let good = nav_text(&truth_states(0.0, 0.01, 20), NavFormat::Csv);
    let cols: Vec<String> = good
        .lines()
        .nth(6)
        .unwrap()
        .split(',')
        .map(String::from)
        .collect();
    let mut broken = cols.clone();
    broken[3] = "12x".into();
    let bad = replace_line(&good, 7, &broken.join(","));
    let err = run(&good, &bad, &EvalOptions::default()).unwrap_err();
    assert!(
        err.contains("nav.csv:7: column 4 (h_m): `12x` is not a number"),
        "{err}"
    );
    let err = run(&bad, &good, &EvalOptions::default()).unwrap_err();
    assert!(err.contains("truth.csv:7: column 4 (h_m)"), "{err}");
    // A bad truth row after the nav's end is still reported: the whole truth is read.
    let short = nav_text(&truth_states(0.0, 0.01, 5), NavFormat::Csv);
    let err = run(&bad, &short, &EvalOptions::default()).unwrap_err();
    assert!(err.contains("truth.csv:7:"), "{err}");
    // A short row of a filtered file.
    let f = filtered_text(&[
        epoch(truth_at(0.0), SMatrix::identity()),
        epoch(truth_at(0.01), SMatrix::identity()),
    ]);
    let cut = f.rsplit_once(',').unwrap().0;
    let err = run(&good, cut, &EvalOptions::default()).unwrap_err();
    assert!(
        err.contains("nav.csv:3: expected 84 columns, found 83"),
        "{err}"
    );
    // An unknown header.
    let err = run(&good, "a,b,c\n1,2,3\n", &EvalOptions::default()).unwrap_err();
    assert!(err.contains("nav.csv:1: header mismatch"), "{err}");
    // A missing file.
    let err = evaluate_files(
        "no/such/truth.csv".as_ref(),
        "no/such/nav.csv".as_ref(),
        &EvalOptions::default(),
    )
    .unwrap_err();
    assert!(err.to_string().starts_with("no/such/truth.csv: "), "{err}");
}

#[test]
fn empty_files_are_rejected() {
    let good = nav_text(&truth_states(0.0, 0.01, 5), NavFormat::Csv);
    let header_only = good.lines().next().unwrap().to_owned() + "\n";
    let err = run(&good, &header_only, &EvalOptions::default()).unwrap_err();
    assert!(err.ends_with("/nav.csv: no data rows"), "{err}");
    let err = run(&header_only, &good, &EvalOptions::default()).unwrap_err();
    assert!(err.ends_with("truth.csv: no data rows"), "{err}");
}

#[test]
fn skipping_before_running_leaves_out_the_other_phases() {
    let states = truth_states(0.0, 0.01, 100);
    let truth = nav_text(&states, NavFormat::Csv);
    let mut epochs: Vec<_> = states
        .iter()
        .map(|s| epoch(offset(s, 5.0, Default::default(), 0.0), SMatrix::identity()))
        .collect();
    // Levelling (10 m off, no covariance) for the first 30, a reset in the middle.
    for (k, e) in epochs.iter_mut().enumerate() {
        if k < 30 || (60..65).contains(&k) {
            e.status.phase = if k < 30 {
                PhaseKind::Levelling
            } else {
                PhaseKind::Resetting
            };
            e.p_nav = SMatrix::from_element(f64::NAN);
            e.state = offset(&states[k], 10.0, Default::default(), 0.0);
        }
    }
    let nav = filtered_text(&epochs);
    let (_dir, t, n) = files(&truth, &nav);
    let o = EvalOptions {
        skip_phase_before_running: true,
        ..EvalOptions::default()
    };
    let ev = evaluate_files(&t, &n, &o).unwrap();
    let m = ev.report.matching;
    assert_eq!((m.matched, m.skipped_phase, m.evaluated), (100, 35, 65));
    let w = &ev.report.windows[0];
    assert!((w.errors.pos_n_m.rms - 5.0).abs() < 1e-6);
    assert_eq!(w.first_t_s, 0.3);
    // Every evaluated epoch has a covariance.
    assert_eq!(w.nees.unwrap().pos.epochs, 65);
    // Without skipping, the epochs without covariance are in the errors but not in the NEES.
    let ev = evaluate_files(&t, &n, &EvalOptions::default()).unwrap();
    let w = &ev.report.windows[0];
    assert_eq!(w.epochs, 100);
    assert_eq!(w.nees.unwrap().all.epochs, 65);
    assert!((w.errors.pos_n_m.max_abs - 10.0).abs() < 1e-6);
    // All skipped: nothing left.
    for e in &mut epochs {
        e.status.phase = PhaseKind::AwaitingHeading;
    }
    let (_dir, t, n) = files(&truth, &filtered_text(&epochs));
    let err = evaluate_files(&t, &n, &o).unwrap_err();
    assert!(
        matches!(
            err,
            EvalError::NothingLeft {
                matched: 100,
                skipped: 100
            }
        ),
        "{err}"
    );
}
