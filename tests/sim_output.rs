//! The files navd-sim writes: the column contract of the project brief, exact round trips
//! against the generator, and the command line.

mod sim_common;

use std::path::Path;
use std::process::Command;

use navd::imu::ImuIncrement;
use navd::mech::{MechKind, Mechanization, NavState};
use navd::sim::{Simulator, run_to_dir};
use sim_common::*;

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn rows(text: &str, sep: char, skip_header: bool) -> Vec<Vec<f64>> {
    text.lines()
        .skip(usize::from(skip_header))
        .map(|l| {
            let v: Vec<f64> = if sep == ' ' {
                l.split_whitespace().map(|x| x.parse().unwrap()).collect()
            } else {
                l.split(sep).map(|x| x.parse().unwrap()).collect()
            };
            v
        })
        .collect()
}

/// A 2-minute piece of the drive with errors, GNSS at an offset and latency.
fn short() -> navd::sim::Scenario {
    let mut s = scenario("drive15.toml");
    s.segments.truncate(6);
    let g = s.gnss.as_mut().unwrap();
    g.offset_s = 0.25;
    s
}

#[test]
fn files_follow_the_column_contract() {
    let s = short();
    let dir = out_dir("files_follow_the_column_contract");
    let summary = run_to_dir(&s, &dir).unwrap();
    // Headers exactly as the project brief specifies them.
    let headers = [
        (
            "truth.csv",
            "t_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg",
        ),
        (
            "imu.csv",
            "t_s,gyro_x_rps,gyro_y_rps,gyro_z_rps,accel_x_mps2,accel_y_mps2,accel_z_mps2",
        ),
        (
            "imu_increments.csv",
            "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps",
        ),
        (
            "gnss.csv",
            "t_s,t_arrival_s,lat_deg,lon_deg,h_m,sigma_n_m,sigma_e_m,sigma_d_m,vn_mps,ve_mps,vd_mps,sigma_vn_mps,sigma_ve_mps,sigma_vd_mps",
        ),
        (
            "imu_errors.csv",
            "t_s,gyro_bias_x_rps,gyro_bias_y_rps,gyro_bias_z_rps,accel_bias_x_mps2,accel_bias_y_mps2,accel_bias_z_mps2",
        ),
    ];
    for (name, h) in headers {
        assert_eq!(read(&dir, name).lines().next().unwrap(), h, "{name}");
    }
    let dt = s.imu.dt();
    let n = (s.duration() / dt).round() as usize + 1;
    let truth = rows(&read(&dir, "truth.csv"), ',', true);
    let rates = rows(&read(&dir, "imu.csv"), ',', true);
    let inc = rows(&read(&dir, "imu_increments.csv"), ',', true);
    let inc_txt = rows(&read(&dir, "imu_increments.txt"), ' ', false);
    let errs = rows(&read(&dir, "imu_errors.csv"), ',', true);
    assert_eq!((truth.len(), rates.len(), errs.len()), (n, n, n));
    assert_eq!((inc.len(), inc_txt.len()), (n - 1, n - 1));
    assert_eq!(summary.epochs as usize, n);
    // Truth and rates include t0; increments start at t0 + dt and the text file equals the CSV.
    assert_eq!(truth[0][0], s.start.t0);
    assert_eq!(rates[0][0], s.start.t0);
    assert_eq!(inc_txt[0][0], s.start.t0 + dt);
    assert_eq!(inc, inc_txt);
    // Decimals: lat/lon at least 11, Euler angles 9.
    let line = read(&dir, "truth.csv")
        .lines()
        .nth(500)
        .unwrap()
        .to_string();
    let f: Vec<&str> = line.split(',').collect();
    for (i, min) in [(1, 11), (2, 11), (7, 9), (8, 9), (9, 9)] {
        let decimals = f[i].split('.').nth(1).map_or(0, str::len);
        assert!(decimals >= min, "column {i}: {}", f[i]);
    }
    // GNSS: the text file is the CSV without t_arrival.
    let g = rows(&read(&dir, "gnss.csv"), ',', true);
    let gk = rows(&read(&dir, "gnss_kfgins.txt"), ' ', false);
    assert_eq!(g.len(), gk.len());
    assert_eq!(g.len() as u64, summary.fixes);
    for (a, b) in g.iter().zip(&gk) {
        assert_eq!(a.len(), 14);
        assert_eq!(b.len(), 13);
        assert_eq!(a[0], b[0]);
        assert_eq!(&a[2..], &b[1..]);
        assert!((a[1] - a[0] - 0.05).abs() < 1e-12);
    }
    assert!((g[0][0] - 0.25).abs() < 1e-12);
}

#[test]
fn files_round_trip_the_generator_exactly() {
    let s = short();
    let dir = out_dir("files_round_trip_the_generator_exactly");
    run_to_dir(&s, &dir).unwrap();
    let truth = rows(&read(&dir, "truth.csv"), ',', true);
    let rates = rows(&read(&dir, "imu.csv"), ',', true);
    let inc = rows(&read(&dir, "imu_increments.csv"), ',', true);
    let errs = rows(&read(&dir, "imu_errors.csv"), ',', true);
    for (k, e) in Simulator::new(&s).unwrap().enumerate() {
        // Shortest round-trip decimals: bit-exact.
        let r = &rates[k];
        assert_eq!(r[0], e.truth.t);
        assert_eq!(&r[1..4], e.rates.gyro.as_slice());
        assert_eq!(&r[4..7], e.rates.accel.as_slice());
        assert_eq!(&errs[k][1..4], e.bias.gyro.as_slice());
        assert_eq!(&errs[k][4..7], e.bias.accel.as_slice());
        if let Some(i) = e.increment {
            assert_eq!(&inc[k - 1][1..4], i.gyro.as_slice());
            assert_eq!(&inc[k - 1][4..7], i.accel.as_slice());
        }
        // Truth: h and velocity exact, lat/lon to the 12th decimal of a degree, Euler to the 9th.
        let t = &truth[k];
        assert_eq!(t[3], e.truth.pos.h);
        assert_eq!(&t[4..7], e.truth.v_n.as_slice());
        assert!((t[1] - e.truth.pos.lat_deg()).abs() <= 0.5e-12 + 1e-14);
        assert!((t[2] - e.truth.pos.lon_deg()).abs() <= 0.5e-12 + 1e-13);
        let eul = e.truth.euler_wrapped();
        for (j, a) in [eul.roll, eul.pitch, eul.yaw].iter().enumerate() {
            assert!((t[7 + j] - a.to_degrees()).abs() <= 0.5e-9 + 1e-12);
            assert!(t[9] > -180.0 && t[9] <= 180.0);
        }
    }
}

/// `replay.toml` is a navd-replay configuration in the brief's schema, whose `[init]` is the
/// first truth row, and from which a mechanization on the file's increments follows the truth.
#[test]
fn replay_config_starts_at_the_truth() {
    let mut s = short();
    s.imu.errors_enabled = false;
    let dir = out_dir("replay_config_starts_at_the_truth");
    run_to_dir(&s, &dir).unwrap();
    let cfg: toml::Table = read(&dir, "replay.toml").parse().unwrap();
    let keys: Vec<&str> = cfg.keys().map(String::as_str).collect();
    assert_eq!(keys, ["init", "mechanization"]);
    assert_eq!(cfg["mechanization"]["frame"].as_str(), Some("ned"));
    let init = cfg["init"].as_table().unwrap();
    let mut init_keys: Vec<&str> = init.keys().map(String::as_str).collect();
    init_keys.sort();
    assert_eq!(
        init_keys,
        [
            "h_m",
            "lat_deg",
            "lon_deg",
            "pitch_deg",
            "roll_deg",
            "t_s",
            "v_n_mps",
            "yaw_deg"
        ]
    );
    let f = |k: &str| init[k].as_float().unwrap();
    let truth = rows(&read(&dir, "truth.csv"), ',', true);
    let t0 = &truth[0];
    assert_eq!(f("t_s"), t0[0]);
    assert!((f("lat_deg") - t0[1]).abs() < 1e-12 && (f("lon_deg") - t0[2]).abs() < 1e-12);
    assert_eq!(f("h_m"), t0[3]);
    let v: Vec<f64> = init["v_n_mps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_float().unwrap())
        .collect();
    assert_eq!(v, t0[4..7]);
    for (k, c) in [("roll_deg", 7), ("pitch_deg", 8), ("yaw_deg", 9)] {
        assert!((f(k) - t0[c]).abs() < 1e-9, "{k}");
    }
    // Start a mechanization from replay.toml and drive it with imu_increments.txt.
    let init_state = NavState {
        t: f("t_s"),
        pos: navd::earth::Geodetic::from_degrees(f("lat_deg"), f("lon_deg"), f("h_m")),
        v_n: nalgebra::Vector3::new(v[0], v[1], v[2]),
        q_b_n: navd::attitude::Euler::from_degrees(f("roll_deg"), f("pitch_deg"), f("yaw_deg"))
            .to_quat(),
    };
    let mut mech = navd::mech::AnyMech::new(MechKind::Ned, &init_state);
    let mut t_prev = init_state.t;
    let mut worst = 0.0f64;
    for (row, tr) in rows(&read(&dir, "imu_increments.txt"), ' ', false)
        .iter()
        .zip(&truth[1..])
    {
        mech.step(&ImuIncrement {
            t: row[0],
            dt: row[0] - t_prev,
            dtheta_b: nalgebra::Vector3::new(row[1], row[2], row[3]),
            dv_b: nalgebra::Vector3::new(row[4], row[5], row[6]),
        });
        t_prev = row[0];
        let st = mech.state();
        assert_eq!(st.t, tr[0]);
        let dn = (st.pos.lat_deg() - tr[1]).to_radians() * 6.37e6;
        let de = (st.pos.lon_deg() - tr[2]).to_radians() * 6.37e6 * st.pos.lat.cos();
        worst = worst.max(dn.hypot(de)).max((st.pos.h - tr[3]).abs());
    }
    assert!(worst < 0.01, "{worst}");
}

#[test]
fn command_line_runs_and_reports_bad_input() {
    let exe = env!("CARGO_BIN_EXE_navd-sim");
    let dir = out_dir("command_line");
    let st = Command::new(exe)
        .args([
            "--scenario",
            config("static.toml").to_str().unwrap(),
            "--out",
        ])
        .arg(dir.join("run"))
        .args(["--log", "warn"])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    for f in [
        "truth.csv",
        "imu.csv",
        "imu_increments.csv",
        "imu_increments.txt",
        "gnss.csv",
        "gnss_kfgins.txt",
        "imu_errors.csv",
        "imu_errors.toml",
        "replay.toml",
    ] {
        assert!(dir.join("run").join(f).is_file(), "{f}");
    }
    assert_eq!(
        read(&dir.join("run"), "truth.csv").lines().count(),
        1 + 600 * 200 + 1
    );
    // A scenario with a bad value: non-zero exit, the file, line and key on stderr.
    let bad = dir.join("bad.toml");
    let text = std::fs::read_to_string(config("static.toml"))
        .unwrap()
        .replace("rate_hz = 200.0", "rate_hz = -200.0");
    std::fs::write(&bad, &text).unwrap();
    let st = Command::new(exe)
        .args(["--scenario", bad.to_str().unwrap(), "--out"])
        .arg(dir.join("bad"))
        .output()
        .unwrap();
    assert!(!st.status.success());
    let err = String::from_utf8_lossy(&st.stderr);
    let line = text
        .lines()
        .position(|l| l.contains("rate_hz = -200.0"))
        .unwrap()
        + 1;
    assert!(
        err.contains(&format!("{}:{line}: imu.rate_hz", bad.display())),
        "{err}"
    );
}
