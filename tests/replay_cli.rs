//! The `navd-replay` binary end to end: outputs in both formats, errors on stderr.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::AtRest;
use navd::formats::{ImuFormat, ImuWriter, NavFormat, NavReader, NavRecord};

const CONFIG: &str = r#"
# stationary test
[init]
t_s = 0.0
lat_deg = 45.0
lon_deg = 7.0
h_m = 300.0
v_n_mps = [0.0, 0.0, 0.0]
roll_deg = 0.5
pitch_deg = -1.0
yaw_deg = 45.0
[mechanization]
frame = "ned"
"#;

fn navd_replay(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_navd-replay"))
        .args(args)
        .output()
        .unwrap()
}

fn setup(dir: &Path, format: ImuFormat, rows: u64) {
    let r = AtRest::new(45.0, 7.0, 300.0, [0.5, -1.0, 45.0], 0.0);
    let mut w = ImuWriter::create(dir.join("imu"), format).unwrap();
    for s in r.increments(0.005, rows) {
        w.write(&s).unwrap();
    }
    w.flush().unwrap();
    std::fs::write(dir.join("replay.toml"), CONFIG).unwrap();
}

fn p(dir: &Path, name: &str) -> String {
    dir.join(name).display().to_string()
}

#[test]
fn kfgins_output_has_eleven_columns_and_parses_back_like_the_csv_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    setup(d, ImuFormat::KfGins, 2000);
    let o = navd_replay(&[
        "--config",
        &p(d, "replay.toml"),
        "--imu",
        &p(d, "imu"),
        "--imu-format",
        "kfgins",
        "--out",
        &p(d, "nav.txt"),
        "--out-format",
        "kfgins",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(d.join("nav.txt")).unwrap();
    assert_eq!(text.lines().count(), 2001);
    for line in text.lines() {
        let cols: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(cols.len(), 11, "{line}");
        assert_eq!(cols[0], "0", "{line}");
        assert!(cols.iter().all(|c| c.parse::<f64>().is_ok()), "{line}");
    }
    let kf: Vec<NavRecord> = NavReader::open(d.join("nav.txt"), Some(NavFormat::KfGins))
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();

    let o = navd_replay(&[
        "--config",
        &p(d, "replay.toml"),
        "--imu",
        &p(d, "imu"),
        "--out",
        &p(d, "nav.csv"),
        "--threads",
        "1",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv: Vec<NavRecord> = NavReader::open(d.join("nav.csv"), None)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(kf.len(), csv.len());
    for (a, b) in kf.iter().zip(&csv) {
        assert_eq!(a.row, b.row);
    }
    // The summary is logged on stderr.
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(
        log.contains("epochs=2000") && log.contains("epochs_per_s"),
        "{log}"
    );
    // The last row is at rest where it started (to well under a millimetre after 10 s).
    let last = csv.last().unwrap().row;
    assert!((last.t_s - 10.0).abs() < 1e-9);
    assert!((last.lat_deg - 45.0).abs() < 1e-9 && (last.lon_deg - 7.0).abs() < 1e-9);
}

#[test]
fn errors_name_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    setup(d, ImuFormat::CsvIncrements, 10);
    // A malformed IMU line.
    let mut text = std::fs::read_to_string(d.join("imu")).unwrap();
    text.push_str("0.055,1,2,3\n");
    std::fs::write(d.join("imu"), text).unwrap();
    let o = navd_replay(&[
        "--config",
        &p(d, "replay.toml"),
        "--imu",
        &p(d, "imu"),
        "--out",
        &p(d, "nav.csv"),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("{}:12:", p(d, "imu")))
            && err.contains("expected 7 columns, found 4"),
        "{err}"
    );
    // An unknown configuration key.
    std::fs::write(
        d.join("bad.toml"),
        CONFIG.replace("yaw_deg = 45.0", "yaw_deg = 45.0\nheading_deg = 1.0"),
    )
    .unwrap();
    let o = navd_replay(&[
        "--config",
        &p(d, "bad.toml"),
        "--imu",
        &p(d, "imu"),
        "--out",
        &p(d, "nav.csv"),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("heading_deg") && err.contains("line 12"),
        "{err}"
    );
}
