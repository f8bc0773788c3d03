//! Scenario files: the examples load and describe what they claim; bad input is rejected with
//! the file, the line and the key named.

mod sim_common;

use navd::sim::{Scenario, ScenarioError, SegmentCommand};
use sim_common::*;

const GOOD: &str = r#"
[start]
lat_deg = 45.0
lon_deg = 7.0
h_m = 300.0

[[segment]]
kind = "static"
duration_s = 10.0

[[segment]]
kind = "accelerate"
speed_mps = 5.0
duration_s = 10.0

[imu]
rate_hz = 100.0

[gnss]
rate_hz = 1.0
sigma_h_m = 1.0
sigma_v_m = 2.0
sigma_vel_mps = 0.1
"#;

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml(text, "bad.toml", "bad")
}

/// The error for `text` with `from` replaced by `to`, as a string.
fn error_for(from: &str, to: &str) -> String {
    assert!(GOOD.contains(from), "{from}");
    parse(&GOOD.replacen(from, to, 1))
        .expect_err("must be rejected")
        .to_string()
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn the_good_scenario_parses_with_defaults() {
    let s = parse(GOOD).unwrap();
    assert_eq!(s.name, "bad");
    assert_eq!(s.imu.substeps, 8);
    assert!(s.imu.errors_enabled);
    assert_eq!(s.segments.len(), 2);
    // Default ramp (2 s) within a 10 s segment.
    assert!(
        matches!(s.segments[1], SegmentCommand::Accelerate { ramp, speed, .. } if ramp == 2.0 && speed == 5.0)
    );
    let g = s.gnss.unwrap();
    assert_eq!((g.offset_s, g.latency_s, g.noise_enabled), (0.0, 0.0, true));
}

#[test]
fn examples_load_and_are_what_they_say() {
    let d = scenario("drive15.toml");
    assert_eq!(d.duration(), 900.0);
    assert_eq!(d.start.speed, 0.0);
    assert!(matches!(d.segments[0], SegmentCommand::Static { .. }));
    let stops = d.segments.windows(2).filter(|w| {
        matches!(w[0], SegmentCommand::Accelerate { speed, .. } if speed == 0.0)
            && matches!(w[1], SegmentCommand::Static { .. })
    });
    assert!(stops.count() >= 3, "stops");
    assert!(d.segments.iter().any(|s| matches!(s, SegmentCommand::Turn { angle, .. } if angle.abs() >= 2.0 * std::f64::consts::PI - 1e-12)), "a loop");
    assert!(
        d.segments
            .iter()
            .any(|s| matches!(s, SegmentCommand::Climb { slope, .. } if *slope > 0.0)),
        "climbs"
    );
    assert!(
        d.segments
            .iter()
            .any(|s| matches!(s, SegmentCommand::Climb { slope, .. } if *slope < 0.0)),
        "descents"
    );
    assert_eq!(d.imu.rate_hz, 200.0);
    let e = d.imu.errors;
    let tol = 1e-12;
    assert!((navd::units::rad_per_s_to_deg_per_h(e.gyro.bias) - 5.0).abs() < tol);
    assert!((navd::units::rad_per_s_to_deg_per_h(e.gyro.gm_sigma) - 3.5).abs() < tol);
    assert_eq!(e.gyro.gm_tau, 100.0);
    assert!((e.gyro.white - 0.25f64.to_radians() / 60.0).abs() < 1e-18);
    assert!((e.accel.bias - 2e-3 * 9.80665).abs() < 1e-15);
    assert!((e.accel.white - 0.03 / 60.0).abs() < 1e-15);
    let g = d.gnss.as_ref().unwrap();
    assert_eq!(
        (g.rate_hz, g.sigma_h_m, g.sigma_v_m, g.sigma_vel_mps),
        (1.0, 1.5, 2.0, 0.05)
    );
    assert!(g.outages.is_empty());

    // The outage variant is the same drive with one 60 s outage while moving and turning.
    let o = scenario("drive15_outage.toml");
    let out = o.gnss.as_ref().unwrap().outages.clone();
    assert_eq!(out.len(), 1);
    assert_eq!(out[0].end - out[0].start, 60.0);
    let mut same = o.clone();
    same.gnss.as_mut().unwrap().outages.clear();
    same.name = d.name.clone();
    assert_eq!(same, d);
    let mut t = 0.0;
    let mut turning = false;
    for s in &o.segments {
        let (a, b) = (t, t + s.duration());
        if matches!(s, SegmentCommand::Turn { .. }) && a < out[0].end && b > out[0].start {
            turning = true;
        }
        if a <= out[0].start && out[0].start < b {
            assert!(
                !matches!(s, SegmentCommand::Static { .. }),
                "moving at the start of the outage"
            );
        }
        t = b;
    }
    assert!(turning);

    let st = scenario("static.toml");
    assert_eq!(st.duration(), 600.0);
    assert!(
        st.segments
            .iter()
            .all(|s| matches!(s, SegmentCommand::Static { .. }))
    );
}

#[test]
fn unknown_keys_are_rejected_with_key_and_line() {
    let bad = GOOD.replace("rate_hz = 100.0", "rate_hz = 100.0\nrate_hzz = 5");
    let e = parse(&bad).unwrap_err().to_string();
    assert!(e.contains("rate_hzz"), "{e}");
    assert!(
        e.contains(&format!("line {}", line_of(&bad, "rate_hzz"))),
        "{e}"
    );
    assert!(e.starts_with("bad.toml"), "{e}");
    // In a segment, and in the error spec under [imu.errors].
    let e = error_for("speed_mps = 5.0", "sped_mps = 5.0");
    assert!(e.contains("sped_mps"), "{e}");
    let e = error_for(
        "rate_hz = 100.0",
        "rate_hz = 100.0\n[imu.errors.gyro]\nbias_deg_per_hr = 1.0",
    );
    assert!(e.contains("bias_deg_per_hr"), "{e}");
    let e = error_for("[start]", "[strat]");
    assert!(e.contains("strat"), "{e}");
    // A key of another segment kind is a mistake too.
    let e = error_for("speed_mps = 5.0", "speed_mps = 5.0\nangle_deg = 3.0");
    assert!(e.contains("segment #2.angle_deg"), "{e}");
}

#[test]
fn bad_values_are_rejected_with_key_line_and_reason() {
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "lat_deg = 45.0",
            "lat_deg = 95.0",
            "start.lat_deg",
            "lat_deg = 95.0",
        ),
        ("h_m = 300.0", "h_m = nan", "start.h_m", "h_m = nan"),
        (
            "duration_s = 10.0",
            "duration_s = -3.0",
            "segment #1.duration_s",
            "duration_s = -3.0",
        ),
        (
            "speed_mps = 5.0",
            "speed_mps = -5.0",
            "segment #2.speed_mps",
            "speed_mps = -5.0",
        ),
        (
            "rate_hz = 100.0",
            "rate_hz = 0.0",
            "imu.rate_hz",
            "rate_hz = 0.0",
        ),
        (
            "rate_hz = 100.0",
            "rate_hz = 100.0\nsubsteps = 3",
            "imu.substeps",
            "substeps = 3",
        ),
        (
            "sigma_h_m = 1.0",
            "sigma_h_m = 0.0",
            "gnss.sigma_h_m",
            "sigma_h_m = 0.0",
        ),
        (
            "rate_hz = 1.0",
            "rate_hz = 1000.0",
            "gnss.rate_hz",
            "rate_hz = 1000.0",
        ),
        (
            "rate_hz = 100.0",
            "rate_hz = 100.0\n[imu.errors.gyro]\nbias_deg_per_h = -1.0",
            "imu.errors.gyro.bias_deg_per_h",
            "bias_deg_per_h = -1.0",
        ),
        (
            "rate_hz = 100.0",
            "rate_hz = 100.0\n[imu.errors.accel]\nbias_instability_mg = 0.1",
            "imu.errors.accel.bias_correlation_time_s",
            "[imu.errors.accel]",
        ),
        (
            "sigma_vel_mps = 0.1",
            "sigma_vel_mps = 0.1\n[[gnss.outage]]\nstart_s = 5.0\nend_s = 4.0",
            "gnss.outage #1.end_s",
            "end_s = 4.0",
        ),
    ];
    for (from, to, key, line_text) in cases {
        let text = GOOD.replacen(from, to, 1);
        let e = parse(&text).expect_err(to).to_string();
        assert!(e.contains(key), "{to}: {e}");
        let line = line_of(&text, line_text);
        assert!(
            e.starts_with(&format!("bad.toml:{line}: ")),
            "{to}: {e} (expected line {line})"
        );
    }
    // Inconsistent segments: a stop while moving, a turn with both an angle and a rate, a
    // climb without its target, a ramp longer than half the segment.
    let moving_stop = format!("{GOOD}\n[[segment]]\nkind = \"static\"\nduration_s = 5.0\n");
    let e = parse(&moving_stop).unwrap_err().to_string();
    assert!(e.contains("segment #3") && e.contains("rest"), "{e}");
    let e = error_for(
        "[imu]",
        "[[segment]]\nkind = \"turn\"\nangle_deg = 9.0\nyaw_rate_deg_s = 1.0\nduration_s = 5.0\n[imu]",
    );
    assert!(
        e.contains("segment #3.angle_deg") && e.contains("exactly one"),
        "{e}"
    );
    let e = error_for(
        "[imu]",
        "[[segment]]\nkind = \"climb\"\nduration_s = 5.0\n[imu]",
    );
    assert!(
        e.contains("segment #3.slope_deg") && e.contains("required"),
        "{e}"
    );
    let e = error_for("speed_mps = 5.0", "speed_mps = 5.0\nramp_s = 6.0");
    assert!(e.contains("segment #2.ramp_s") && e.contains("half"), "{e}");
    let e = error_for("kind = \"static\"", "kind = \"hover\"");
    assert!(e.contains("hover"), "{e}");
    let e = error_for("[[segment]]", "[[segmen]]");
    assert!(e.contains("segmen"), "{e}");
}

#[test]
fn toml_syntax_errors_name_the_file_and_line() {
    let dir = out_dir("toml_syntax_errors");
    let path = dir.join("broken.toml");
    let text = GOOD.replace("h_m = 300.0", "h_m = = 300.0");
    std::fs::write(&path, &text).unwrap();
    let e = Scenario::from_file(&path).unwrap_err().to_string();
    assert!(e.starts_with(&path.display().to_string()), "{e}");
    assert!(
        e.contains(&format!("line {}", line_of(&text, "h_m = ="))),
        "{e}"
    );
    let e = Scenario::from_file(&dir.join("missing.toml")).unwrap_err();
    assert!(matches!(e, ScenarioError::Io { .. }));
    assert!(e.to_string().contains("missing.toml"));
}
