//! Regression on a real recording with a centimetre reference: rtklibexplorer's walk_0827 (a
//! consumer MEMS IMU logged by RTKLIB, a u-blox RTK receiver at 4 Hz, a person walking tight
//! turns; `tests/data/rtklibexplorer-walk0827/README.md`), run as a new user would: the IMU
//! converted with `navd-convert rtklib-imu`, replayed with `navd-replay` and a configuration
//! holding the datasheet only (the README's figures), every other key at its default.
//!
//! GNSS outages of 10 s every 30 s from 40 s after the first fix are simulated by withholding
//! those epochs; the withheld RTK-fixed epochs (`Q` = 1) are the reference. The score is the
//! mean over the outages of the largest horizontal error in each.
//!
//! The same run is repeated with the adaptation off over a grid of hand tunings (ARW and VRW
//! times 1, 2, 4, 8, 16): adaptation must come within 1.2 x of the best of them. With two
//! outages only, the score moves by tenths of a metre with any change of the filter.

use std::path::{Path, PathBuf};
use std::process::Command;

use chrono::NaiveDateTime;

const DATA: &str = "tests/data/rtklibexplorer-walk0827";

/// The datasheet (README: ARW 0.23 deg/sqrt(h), VRW 0.041 m/s/sqrt(h), gyro bias up to
/// 1000 deg/h, accelerometer bias up to 15 mg; the IMU 5 cm from the antenna; walking, so
/// no NHC).
fn config(arw: f64, vrw: f64, adaptive: bool) -> String {
    format!(
        "[filter]\nstates = 15\nadaptive_noise = {adaptive}\n\
         [imu]\nrate_hz = 166.0\n\
         [imu.gyro]\nbias_deg_per_h = 1000.0\narw_deg_per_sqrt_h = {arw}\n\
         [imu.accel]\nbias_mg = 15.0\nvrw_m_per_s_per_sqrt_h = {vrw}\n\
         [gnss]\nlever_arm_m = [0.0, 0.0, -0.05]\n\
         [nhc]\nenabled = false\n"
    )
}

/// GPS seconds of week of an RTKLIB `YYYY/MM/DD HH:MM:SS.SSS` GPST time (parsed here, apart
/// from navd's reader).
fn gps_sow(date: &str, time: &str) -> f64 {
    let t =
        NaiveDateTime::parse_from_str(&format!("{date} {time}"), "%Y/%m/%d %H:%M:%S%.f").unwrap();
    let epoch = NaiveDateTime::parse_from_str("1980/01/06 00:00:00", "%Y/%m/%d %H:%M:%S").unwrap();
    let s = (t - epoch).num_microseconds().unwrap() as f64 * 1e-6;
    s.rem_euclid(604_800.0)
}

/// One `.pos` epoch: time (s of week), latitude and longitude (deg), quality.
struct Epoch {
    line: String,
    t: f64,
    lat: f64,
    lon: f64,
    q: f64,
}

fn read_pos(path: &Path) -> (Vec<String>, Vec<Epoch>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut header = Vec::new();
    let mut rows = Vec::new();
    for line in text.lines() {
        if line.starts_with('%') {
            header.push(line.to_string());
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        rows.push(Epoch {
            line: line.to_string(),
            t: gps_sow(f[0], f[1]),
            lat: f[2].parse().unwrap(),
            lon: f[3].parse().unwrap(),
            q: f[5].parse().unwrap(),
        });
    }
    (header, rows)
}

struct Run {
    score: f64,
    outages: usize,
    accepted: u64,
    total: u64,
    /// Accepted and total GNSS positions of the RTK-fixed (`Q` = 1) fixes.
    fixed: (u64, u64),
    /// Accepted and total GNSS positions of the float (`Q` = 2) fixes.
    float: (u64, u64),
}

/// The accepted/total of quality `name` in the replay's `gnss_pos_by_quality` field
/// (`float 120/133 fixed 200/201`); (0, 0) when the quality had no fixes.
fn quality_counts(log: &str, name: &str) -> (u64, u64) {
    let field = log
        .split("gnss_pos_by_quality=\"")
        .nth(1)
        .and_then(|r| r.split('"').next())
        .unwrap_or_else(|| panic!("no per-quality GNSS counts in {log}"));
    let words: Vec<&str> = field.split_whitespace().collect();
    words.chunks(2).find(|w| w[0] == name).map_or((0, 0), |w| {
        let (a, t) = w[1].split_once('/').unwrap();
        (a.parse().unwrap(), t.parse().unwrap())
    })
}

fn run(dir: &Path, imu: &Path, gnss: &Path, withheld: &[&Epoch], cfg: &str) -> Run {
    let cfg_path = dir.join("walk.toml");
    std::fs::write(&cfg_path, cfg).unwrap();
    let nav = dir.join("nav.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_navd-replay"))
        .args(["--config".as_ref(), cfg_path.as_os_str()])
        .args(["--imu".as_ref(), imu.as_os_str()])
        .args(["--gnss".as_ref(), gnss.as_os_str()])
        .args(["--out".as_ref(), nav.as_os_str()])
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{log}");
    let counts = log
        .split("gnss_pos=\"")
        .nth(1)
        .and_then(|r| r.split('"').next())
        .unwrap_or_else(|| panic!("no GNSS counts in {log}"))
        .to_string();
    let (a, t) = counts.split_once('/').unwrap();
    // Navigation output: t_s, lat_deg, lon_deg first.
    let text = std::fs::read_to_string(&nav).unwrap();
    let rows: Vec<[f64; 3]> = text
        .lines()
        .skip(1)
        .map(|l| {
            let mut f = l.split(',').map(|x| x.parse::<f64>().unwrap());
            [f.next().unwrap(), f.next().unwrap(), f.next().unwrap()]
        })
        .collect();
    assert!(!rows.is_empty(), "no solution at all");
    let r_earth = 6_371_000.0;
    let mut outages: Vec<f64> = Vec::new();
    let mut last_t = f64::NEG_INFINITY;
    for e in withheld {
        let k = rows.partition_point(|r| r[0] <= e.t);
        assert!(k > 0 && k < rows.len(), "no solution at t = {}", e.t);
        let (p, n) = (rows[k - 1], rows[k]);
        let f = (e.t - p[0]) / (n[0] - p[0]);
        let lat = p[1] + f * (n[1] - p[1]);
        let lon = p[2] + f * (n[2] - p[2]);
        let dn = (lat - e.lat).to_radians() * r_earth;
        let de = (lon - e.lon).to_radians() * r_earth * e.lat.to_radians().cos();
        let err = dn.hypot(de);
        if e.t - last_t > 2.0 {
            outages.push(err);
        } else {
            let m = outages.last_mut().unwrap();
            *m = m.max(err);
        }
        last_t = e.t;
    }
    Run {
        score: outages.iter().sum::<f64>() / outages.len() as f64,
        outages: outages.len(),
        accepted: a.parse().unwrap(),
        total: t.parse().unwrap(),
        fixed: quality_counts(&log, "fixed"),
        float: quality_counts(&log, "float"),
    }
}

#[test]
fn the_walk_with_a_datasheet_config_matches_the_best_hand_tuning() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join(DATA);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // 1. The IMU, as the README's users convert it.
    let imu: PathBuf = dir.join("imu.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_navd-convert"))
        .args(["rtklib-imu", "--csv"])
        .arg(data.join("imu_1730.csv"))
        .arg("--tag")
        .arg(data.join("imu_1730.csv.tag"))
        .args(["--rpy-deg", "180,0,-90", "--out"])
        .arg(&imu)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // 2. The outages.
    let (header, epochs) = read_pos(&data.join("gnss_1730_sf.pos"));
    let t0 = epochs[0].t;
    let out_of = |e: &Epoch| e.t - t0 >= 40.0 && (e.t - t0 - 40.0).rem_euclid(30.0) < 10.0;
    let kept: Vec<&str> = header
        .iter()
        .map(String::as_str)
        .chain(
            epochs
                .iter()
                .filter(|e| !out_of(e))
                .map(|e| e.line.as_str()),
        )
        .collect();
    let gnss = dir.join("gnss.pos");
    std::fs::write(&gnss, kept.join("\n") + "\n").unwrap();
    let withheld: Vec<&Epoch> = epochs.iter().filter(|e| out_of(e) && e.q == 1.0).collect();
    assert!(withheld.len() > 20);
    // 3. The datasheet, adaptation on (the default).
    let ours = run(dir, &imu, &gnss, &withheld, &config(0.23, 0.041, true));
    eprintln!(
        "walk, datasheet: mean per-outage maximum {:.2} m over {} outages; GNSS positions \
         accepted {}/{} (RTK fixed {}/{}, float {}/{})",
        ours.score,
        ours.outages,
        ours.accepted,
        ours.total,
        ours.fixed.0,
        ours.fixed.1,
        ours.float.0,
        ours.float.1
    );
    // 4. The grid of hand tunings, adaptation off.
    let mut best = (f64::INFINITY, 0.0, 0.0);
    for ka in [1.0, 2.0, 4.0, 8.0, 16.0] {
        for kv in [1.0, 2.0, 4.0, 8.0, 16.0] {
            let r = run(
                dir,
                &imu,
                &gnss,
                &withheld,
                &config(0.23 * ka, 0.041 * kv, false),
            );
            eprintln!(
                "  hand-tuned ARW x{ka} VRW x{kv}: {:.2} m, GNSS {}/{} (fixed {}/{}, float {}/{})",
                r.score, r.accepted, r.total, r.fixed.0, r.fixed.1, r.float.0, r.float.1
            );
            if r.score < best.0 {
                best = (r.score, ka, kv);
            }
        }
    }
    eprintln!(
        "walk, best hand tuning (ARW x{}, VRW x{}): {:.2} m",
        best.1, best.2, best.0
    );
    assert!(
        ours.score <= 1.2 * best.0,
        "datasheet with adaptation {:.2} m against the best hand tuning {:.2} m",
        ours.score,
        best.0
    );
    // Rejections: no more than 1 % of the RTK-fixed epochs rejected, float ones (claiming 1 cm
    // in this file) down-weighted rather than rejected, also within 1 %.
    let rejected = |(a, t): (u64, u64)| (t - a) as f64 / t.max(1) as f64;
    assert!(
        ours.float.1 > 0 && ours.fixed.1 > 0,
        "both qualities are in the file"
    );
    assert_eq!(
        ours.fixed.1 + ours.float.1,
        ours.total,
        "only Q = 1 and 2 in the file"
    );
    assert!(
        rejected(ours.float) <= 0.01,
        "float {}/{}",
        ours.float.0,
        ours.float.1
    );
    assert!(
        rejected(ours.fixed) <= 0.01,
        "RTK fixed {}/{}",
        ours.fixed.0,
        ours.fixed.1
    );
}
