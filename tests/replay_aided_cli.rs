//! `navd-replay` with the aided filter, end to end through files: navd-sim's drive, the GNSS in
//! our CSV and in KF-GINS text, filtered CSV and KF-GINS output, smoothing, and `navd-eval` on
//! the result.

use std::path::Path;
use std::process::Command;

fn sim(dir: &Path) {
    let sc = navd::sim::Scenario::from_file(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/config/sim/drive15.toml"
    )))
    .unwrap();
    navd::sim::run_to_dir(&sc, dir).unwrap();
    std::fs::write(
        dir.join("aided.toml"),
        r#"
        [filter]
        states = 15
        [imu]
        rate_hz = 200.0
        [imu.gyro]
        bias_deg_per_h = 5.0
        arw_deg_per_sqrt_h = 0.25
        bias_instability_deg_per_h = 3.5
        bias_correlation_time_s = 100.0
        [imu.accel]
        bias_mg = 2.0
        vrw_m_per_s_per_sqrt_h = 0.03
        [gnss]
        lever_arm_m = [0.5, 0.0, -1.2]
        latency_s = 0.05
        [nhc]
        enabled = true
        "#,
    )
    .unwrap();
}

fn replay(dir: &Path, gnss: &str, out: &str, extra: &[&str]) {
    let status = Command::new(env!("CARGO_BIN_EXE_navd-replay"))
        .current_dir(dir)
        .args([
            "--config",
            "aided.toml",
            "--imu",
            "imu_increments.txt",
            "--gnss",
            gnss,
            "--out",
            out,
            "-q",
        ])
        .args(extra)
        .status()
        .unwrap();
    assert!(status.success());
}

/// `navd-eval` JSON of `nav` against the truth over the window after alignment.
fn eval(dir: &Path, nav: &str) -> serde_json::Value {
    let json = dir.join(format!("{nav}.json"));
    let status = Command::new(env!("CARGO_BIN_EXE_navd-eval"))
        .current_dir(dir)
        .args([
            "--truth",
            "truth.csv",
            "--nav",
            nav,
            "--window",
            "130",
            "900",
        ])
        .arg("--json")
        .arg(&json)
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap()
}

fn rms(v: &serde_json::Value, key: &str) -> f64 {
    v["windows"][0]["errors"][key]["rms"].as_f64().unwrap()
}

#[test]
fn aided_replay_from_files_meets_the_accuracy_and_smoothing_improves_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    sim(d);
    replay(d, "gnss.csv", "nav.csv", &[]);
    let text = std::fs::read_to_string(d.join("nav.csv")).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.starts_with(
        "t_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg,sigma_pn_m"
    ));
    assert_eq!(
        header.split(',').count(),
        text.lines().nth(1).unwrap().split(',').count()
    );
    let e = eval(d, "nav.csv");
    let (h, y) = (rms(&e, "pos_hor_m"), rms(&e, "yaw_deg"));
    eprintln!("files: horizontal RMS {h:.3} m, yaw RMS {y:.4} deg");
    assert!(h <= 0.7 && y <= 0.1, "{h} {y}");

    // The same fixes in the KF-GINS GNSS format (no arrival time: the configured latency) give
    // the same solution to the rounding of the text.
    replay(
        d,
        "gnss_kfgins.txt",
        "nav_kfgins.txt",
        &["--out-format", "kfgins"],
    );
    let k = std::fs::read_to_string(d.join("nav_kfgins.txt")).unwrap();
    let row: Vec<&str> = k.lines().nth(1000).unwrap().split_whitespace().collect();
    assert_eq!(row.len(), 11);
    let e2 = eval(d, "nav_kfgins.txt");
    assert!(
        (rms(&e2, "pos_hor_m") - h).abs() < 0.01 * h,
        "{} vs {h}",
        rms(&e2, "pos_hor_m")
    );

    // Observability over the run: the position is observable throughout (GNSS).
    let out = Command::new(env!("CARGO_BIN_EXE_navd-analyze"))
        .current_dir(d)
        .args(["observability", "--run", "nav.csv"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let table = String::from_utf8_lossy(&out.stdout);
    let pos_n = table.lines().find(|l| l.starts_with("pos_n")).unwrap();
    assert!(pos_n.trim_end().ends_with("100.0 %"), "{table}");
    assert_eq!(
        table.lines().filter(|l| l.starts_with("bias_")).count(),
        6,
        "{table}"
    );

    replay(d, "gnss.csv", "nav_smooth.csv", &["--smooth"]);
    let s = eval(d, "nav_smooth.csv");
    let (hs, ys) = (rms(&s, "pos_hor_m"), rms(&s, "yaw_deg"));
    eprintln!("smoothed: horizontal RMS {hs:.3} m, yaw RMS {ys:.4} deg");
    assert!(hs < h && ys < y);
}

#[test]
fn gnss_without_a_filter_section_is_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("free.toml"),
        "[init]\nt_s = 0.0\nlat_deg = 45.0\nlon_deg = 7.0\nh_m = 0.0\nv_n_mps = [0.0, 0.0, 0.0]\nroll_deg = 0.0\npitch_deg = 0.0\nyaw_deg = 0.0\n",
    )
    .unwrap();
    std::fs::write(d.join("imu.txt"), "0.01 0 0 0 0 0 -0.098\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_navd-replay"))
        .current_dir(d)
        .args([
            "--config",
            "free.toml",
            "--imu",
            "imu.txt",
            "--gnss",
            "g.csv",
            "--out",
            "o.csv",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("[filter]") && err.contains("free.toml"),
        "{err}"
    );
}

/// The states-only path (`run_aided_states`, what the KF-GINS output uses) gives exactly the
/// `state` of the filtered epochs `run_aided` builds, epoch for epoch, on the same drive.
#[test]
fn states_only_replay_equals_the_filtered_epochs_states() {
    use navd::filter::aiding::FilteredEpoch;
    use navd::filter::navigator::AidedNavigator;
    use navd::filter::nominal::NominalConfig;
    use navd::formats::{GnssReadOptions, GnssReader, ImuFormatChoice, ImuReader, NonFinitePolicy};
    use navd::measurements::Aid;
    use navd::mech::NavState;
    use navd::replay::aided::{run_aided, run_aided_states, sort_by_arrival};

    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    sim(d);
    let cfg = navd::config::ReplayConfig::load(d.join("aided.toml")).unwrap();
    let mut aids: Vec<Aid> = GnssReader::open(d.join("gnss.csv"), &GnssReadOptions::default())
        .unwrap()
        .map(|r| Aid::Gnss(r.unwrap().fix))
        .collect();
    sort_by_arrival(&mut aids);
    // The first 200 s: alignment, the start, and running with GNSS, ZUPT and NHC.
    let text = std::fs::read_to_string(d.join("imu_increments.txt")).unwrap();
    let short: String = text.lines().take(40_000).flat_map(|l| [l, "\n"]).collect();
    let imu = || {
        ImuReader::new(
            short.as_bytes(),
            "imu_increments.txt".to_string(),
            ImuFormatChoice::Auto,
            NonFinitePolicy::Pass,
        )
        .unwrap()
    };
    let navigator = || {
        let built = cfg.aiding("aided.toml").unwrap().unwrap();
        let nominal = NominalConfig::for_filter(cfg.mechanization.frame, &built.cfg);
        (
            AidedNavigator::new(built.cfg, built.states, nominal, true),
            built.limits,
        )
    };
    let (mut full_nav, limits) = navigator();
    let mut full: Vec<FilteredEpoch> = Vec::new();
    let a = run_aided(&mut full_nav, imu(), &aids, limits, "imu", 0, &mut full).unwrap();
    let (mut state_nav, limits) = navigator();
    let mut states: Vec<NavState> = Vec::new();
    let b = run_aided_states(&mut state_nav, imu(), &aids, limits, "imu", 0, &mut states).unwrap();
    assert_eq!(a.filter.gnss_pos.accepted, b.filter.gnss_pos.accepted);
    assert!(
        a.filter.gnss_pos.accepted >= 100 && a.filter.nhc.accepted > 0,
        "{:?}",
        a.filter
    );
    assert_eq!(a.written, b.written);
    assert_eq!(full.len(), states.len());
    for (e, s) in full.iter().zip(&states) {
        assert_eq!(&e.state, s);
    }
}
