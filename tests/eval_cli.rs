//! The navd-eval command line: report on stdout, JSON and PNG files, errors on stderr.

mod eval_common;

use std::process::Command;

use eval_common::*;
use nalgebra::{SMatrix, Vector3};
use navd::formats::NavFormat;

fn navd_eval(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_navd-eval"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn report_json_and_plot_of_a_filtered_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).display().to_string();
    let states = truth_states(0.0, 0.01, 501);
    std::fs::write(p("truth.csv"), nav_text(&states, NavFormat::Csv)).unwrap();
    let epochs: Vec<_> = states
        .iter()
        .map(|s| {
            epoch(
                offset(s, 0.5, Vector3::zeros(), 0.0),
                SMatrix::identity() * 0.25,
            )
        })
        .collect();
    std::fs::write(p("filtered.csv"), filtered_text(&epochs)).unwrap();
    let out = navd_eval(&[
        "--truth",
        &p("truth.csv"),
        "--nav",
        &p("filtered.csv"),
        "--window",
        "-1",
        "2",
        "--window",
        "2",
        "5",
        "--json",
        &p("eval.json"),
        "--plot",
        &p("eval.png"),
        "--skip-phase-before-running",
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("window -1.000 .. 2.000 s: 201 epochs"),
        "{stdout}"
    );
    assert!(
        stdout.contains("window 2.000 .. 5.000 s: 301 epochs"),
        "{stdout}"
    );
    assert!(stdout.contains("pos_n_m "), "{stdout}");
    assert!(stdout.contains("NEES"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p("eval.json")).unwrap()).unwrap();
    assert_eq!(v["windows"].as_array().unwrap().len(), 2);
    // 0.5 m north error with a 0.5 m sigma in each axis: position NEES exactly 1.
    let nees = v["windows"][1]["nees"]["pos"]["mean"].as_f64().unwrap();
    assert!((nees - 1.0).abs() < 1e-5, "{nees}");
    let png = std::fs::read(p("eval.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn errors_go_to_stderr_with_a_failure_status() {
    let dir = tempfile::tempdir().unwrap();
    let truth = dir.path().join("truth.csv").display().to_string();
    std::fs::write(
        &truth,
        nav_text(&truth_states(0.0, 0.01, 11), NavFormat::Csv),
    )
    .unwrap();
    let out = navd_eval(&["--truth", &truth, "--nav", &truth, "--window", "3", "1"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("window 3 .. 1 s: the start must be before the end"),
        "{err}"
    );
    let out = navd_eval(&["--truth", &truth, "--nav", "missing.csv"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.csv"));
    let out = navd_eval(&[
        "--truth",
        &truth,
        "--nav",
        &truth,
        "--exact",
        "--max-gap",
        "1",
    ]);
    assert!(!out.status.success());
    // A plain nav file: no NEES, and no phase to skip by.
    let out = navd_eval(&["--truth", &truth, "--nav", &truth]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("NEES: not available"));
    let out = navd_eval(&[
        "--truth",
        &truth,
        "--nav",
        &truth,
        "--skip-phase-before-running",
    ]);
    assert!(!out.status.success());
}
