//! Covariance analysis against closed-form error growth.
//!
//! At the equator, with the vertical channel held, the north-east channels are undamped Schuler
//! oscillators. For white input of density q the variance of the oscillator's rate state grows
//! as q (t/2 + sin(2 w t) / (4 w)); a random-constant input of sigma b gives the displacement
//! sigma b (1 - cos w t) / w^2.

use navd::analysis::covariance::CovarianceConfig;
use navd::earth::{normal_gravity, radii};

fn config(extra: &str) -> CovarianceConfig {
    let text = format!(
        r#"
        states = 15
        duration_s = 7200.0
        step_s = 10.0
        hold_vertical = true
        [stationary]
        lat_deg = 0.0
        [initial_sigma]
        {extra}
        "#
    );
    toml::from_str(&text).unwrap()
}

/// Schuler frequency of the east (R_N) or north (R_M) channel at the equator.
fn schuler(north: bool) -> f64 {
    let r = radii(0.0);
    (normal_gravity(0.0, 0.0) / if north { r.r_m } else { r.r_n }).sqrt()
}

fn white_oscillator_sigma(q: f64, w: f64, t: f64) -> f64 {
    (q * (t / 2.0 + (2.0 * w * t).sin() / (4.0 * w))).sqrt()
}

#[test]
fn velocity_random_walk_drives_the_schuler_oscillator() {
    let vrw = 0.03; // (m/s)/sqrt(h)
    let mut cfg = config("");
    cfg.imu.accel.vrw_m_per_s_per_sqrt_h = vrw;
    let s = cfg.run().unwrap();
    let q = (vrw / 60.0f64).powi(2);
    let w = schuler(true);
    let mut worst: f64 = 0.0;
    for (t, sig) in s.t.iter().zip(&s.sigma).skip(1) {
        let expect = white_oscillator_sigma(q, w, *t);
        worst = worst.max((sig[3] / expect - 1.0).abs());
    }
    assert!(worst < 0.01, "north velocity sigma deviates by {worst}");
    // Short-time limit: sigma_v = VRW sqrt(t).
    let k = s.t.iter().position(|t| *t >= 60.0).unwrap();
    assert!((s.sigma[k][4] / (q * s.t[k]).sqrt() - 1.0).abs() < 0.01);
}

#[test]
fn angle_random_walk_tilt_follows_the_oscillator() {
    let arw = 0.1; // deg/sqrt(h)
    let mut cfg = config("");
    cfg.imu.gyro.arw_deg_per_sqrt_h = arw;
    let s = cfg.run().unwrap();
    let q = (arw.to_radians() / 60.0).powi(2);
    // Tilt about north drives the east channel (radius R_N).
    let w = schuler(false);
    let mut worst: f64 = 0.0;
    for (t, sig) in s.t.iter().zip(&s.sigma).skip(1) {
        let expect = white_oscillator_sigma(q, w, *t);
        worst = worst.max((sig[6] / expect - 1.0).abs());
    }
    assert!(worst < 0.01, "tilt sigma deviates by {worst}");
}

#[test]
fn accelerometer_bias_gives_the_bounded_schuler_displacement() {
    let bias_mg = 0.1;
    let mut cfg = config("");
    cfg.imu.accel.bias_mg = bias_mg;
    let s = cfg.run().unwrap();
    let b = bias_mg * 1e-3 * 9.80665;
    let w = schuler(true);
    let peak = 2.0 * b / (w * w);
    let mut worst: f64 = 0.0;
    for (t, sig) in s.t.iter().zip(&s.sigma) {
        let expect = b * (1.0 - (w * t).cos()) / (w * w);
        worst = worst.max((sig[0] - expect).abs());
    }
    assert!(worst < 0.01 * peak, "{worst} m against a peak of {peak} m");
}

#[test]
fn initial_sigmas_and_units_reach_the_output() {
    let cfg = config("position_m = [1.0, 2.0, 0.0]\nattitude_deg = 0.5");
    let s = cfg.run().unwrap();
    assert_eq!(s.sigma[0][0], 1.0);
    assert_eq!(s.sigma[0][1], 2.0);
    assert!((s.sigma[0][6] - 0.5f64.to_radians()).abs() < 1e-15);
    assert!(
        s.header()
            .starts_with("t_s,sigma_pos_n_m,sigma_pos_e_m,sigma_pos_d_m,sigma_vel_n_mps")
    );
    assert!(s.header().contains("sigma_att_d_deg,sigma_bias_acc_x_mg"));
    assert!(s.header().ends_with("sigma_bias_gyro_z_deg_per_h"));
}

#[test]
fn bad_configuration_is_rejected_with_the_key() {
    let dir = std::env::temp_dir().join(format!("navd-cov-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    let base = "duration_s = 10.0\n[stationary]\nlat_deg = 10.0\n[initial_sigma]\n";
    for (text, needle) in [
        (format!("states = 16\n{base}"), "states"),
        (
            "duration_s = -1.0\n[stationary]\nlat_deg = 1.0\n[initial_sigma]\n".to_string(),
            "duration_s",
        ),
        (
            format!("{base}velocity_mps = -1.0\n"),
            "initial_sigma.velocity_mps",
        ),
        (format!("{base}colour = 1\n"), "colour"),
        (
            format!("{base}[imu.gyro]\narw_deg_per_sqrt_h = -0.1\n"),
            "arw_deg_per_sqrt_h",
        ),
    ] {
        std::fs::write(&path, text).unwrap();
        let e = CovarianceConfig::from_file(&path).unwrap_err().to_string();
        assert!(e.contains(needle), "{e} should name {needle}");
        assert!(e.contains("bad.toml"), "{e} should name the file");
    }
}

#[test]
fn along_a_recorded_stationary_trajectory_equals_the_stationary_analysis() {
    // Two independent computations: Van Loan with the constant F of the rest state, and the
    // per-epoch series along navd-sim's files of the same rest state (truth and exact rates).
    let dir = tempfile::tempdir().unwrap();
    let mut sc =
        navd::sim::Scenario::from_file(std::path::Path::new("config/sim/static.toml")).unwrap();
    sc.imu.errors_enabled = false;
    sc.segments.truncate(1);
    navd::sim::run_to_dir(&sc, dir.path()).unwrap();
    let text = |table: &str| {
        format!(
            r#"
            states = 15
            duration_s = 300.0
            step_s = 10.0
            {table}
            [initial_sigma]
            position_m = 1.0
            velocity_mps = 0.01
            attitude_deg = [0.05, 0.05, 0.5]
            [imu.gyro]
            bias_deg_per_h = 5.0
            arw_deg_per_sqrt_h = 0.25
            [imu.accel]
            bias_mg = 2.0
            vrw_m_per_s_per_sqrt_h = 0.03
            "#
        )
    };
    let s = sc.start;
    let stationary = format!(
        "[stationary]\nlat_deg = {}\nlon_deg = {}\nh_m = {}\nyaw_deg = {}",
        s.pos.lat_deg(),
        s.pos.lon_deg(),
        s.pos.h,
        s.euler.yaw.to_degrees()
    );
    let cfg_path = dir.path().join("along.toml");
    std::fs::write(
        &cfg_path,
        text("[trajectory]\ntruth = \"truth.csv\"\nimu = \"imu.csv\""),
    )
    .unwrap();
    let along = CovarianceConfig::from_file(&cfg_path)
        .unwrap()
        .run()
        .unwrap();
    let fixed: CovarianceConfig = toml::from_str(&text(&stationary)).unwrap();
    let fixed = fixed.run().unwrap();
    let (a, b) = (along.sigma.last().unwrap(), fixed.sigma.last().unwrap());
    assert!((along.t.last().unwrap() - fixed.t.last().unwrap()).abs() < 1e-6);
    for i in 0..15 {
        assert!(
            (a[i] / b[i] - 1.0).abs() < 0.005,
            "state {i}: {} vs {}",
            a[i],
            b[i]
        );
    }
}
