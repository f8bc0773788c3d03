//! Replayed files as daemon sources: the IMU source yields exactly the file's samples (paced
//! or as fast as possible; strict and lenient malformed lines), and the aiding source hands
//! out the same measurements in the same order, at the same IMU epochs, as `navd-replay`
//! (the `navd::formats` readers, `sort_by_arrival`, and `run_aided`'s rule: a measurement goes
//! before the first IMU epoch at or after its arrival).

use std::path::Path;
use std::time::{Duration, Instant};

use navd::daemon::source::replay::{
    ImuFileFormat, ReplayAidConfig, ReplayAidSource, ReplayImuConfig, ReplayImuSource,
};
use navd::daemon::source::{AidSource, ImuPoll, ImuSource, SourceError};
use navd::formats::aiding::read_aids;
use navd::formats::{
    GnssReadOptions, GnssReader, ImuFormatChoice, ImuReader, LineError, NonFinitePolicy, ReadError,
};
use navd::imu::{ImuSample, SampleKind};
use navd::measurements::Aid;
use navd::replay::aided::sort_by_arrival;

/// A 20 s scenario with 1 Hz GNSS, simulated into `dir`.
fn simulate(dir: &Path) {
    let text = r#"
[start]
lat_deg = 30.5
lon_deg = 114.3
h_m = 25.0
[imu]
rate_hz = 50.0
[gnss]
rate_hz = 1.0
offset_s = 0.5
sigma_h_m = 1.5
sigma_v_m = 2.0
sigma_vel_mps = 0.05
latency_s = 0.05
[[segment]]
kind = "static"
duration_s = 5.0
[[segment]]
kind = "accelerate"
duration_s = 10.0
speed_mps = 5.0
[[segment]]
kind = "hold"
duration_s = 5.0
"#;
    let s = navd::sim::Scenario::from_toml(text, "s.toml", "s").unwrap();
    navd::sim::run_to_dir(&s, dir).unwrap();
}

fn file_samples(path: &Path) -> Vec<ImuSample> {
    ImuReader::open(path, ImuFormatChoice::Auto, NonFinitePolicy::Pass)
        .unwrap()
        .map(|r| r.unwrap().sample)
        .collect()
}

fn drain(src: &mut ReplayImuSource) -> Result<Vec<ImuSample>, SourceError> {
    let mut v = Vec::new();
    loop {
        match src.next(Duration::from_secs(5))? {
            ImuPoll::Sample(s) => v.push(s.sample),
            ImuPoll::Timeout => {}
            ImuPoll::End => return Ok(v),
        }
    }
}

#[test]
fn the_imu_source_yields_exactly_the_files_samples() {
    let dir = tempfile::tempdir().unwrap();
    simulate(dir.path());
    for (name, kind) in [
        ("imu_increments.txt", SampleKind::Increments),
        ("imu_increments.csv", SampleKind::Increments),
        ("imu.csv", SampleKind::Rates),
    ] {
        let path = dir.path().join(name);
        let cfg = ReplayImuConfig {
            speed: 0.0,
            ..ReplayImuConfig::new(&path)
        };
        let mut src = ReplayImuSource::new(&cfg).unwrap();
        assert_eq!(src.kind(), kind);
        assert!(src.can_wait());
        // 50 Hz, estimated from the file.
        assert!(
            (src.file_rate_hz() - 50.0).abs() < 1e-6,
            "{}",
            src.file_rate_hz()
        );
        let got = drain(&mut src).unwrap();
        let want = file_samples(&path);
        assert!(want.len() >= 1000);
        assert_eq!(got, want, "{name}: bit for bit, times unchanged");
        assert_eq!(src.next(Duration::ZERO).unwrap(), ImuPoll::End);
    }
}

#[test]
fn latency_is_subtracted_and_pacing_follows_the_file_clock() {
    let dir = tempfile::tempdir().unwrap();
    simulate(dir.path());
    let path = dir.path().join("imu_increments.csv");
    let want = file_samples(&path);
    // 20 s at speed 100: the last sample is due 0.2 s after the first.
    let cfg = ReplayImuConfig {
        speed: 100.0,
        latency_s: 0.004,
        format: ImuFileFormat::Csv,
        ..ReplayImuConfig::new(&path)
    };
    let mut src = ReplayImuSource::new(&cfg).unwrap();
    assert!(!src.can_wait());
    assert!((src.nominal_rate_hz() - 5000.0).abs() < 1e-3);
    let started = Instant::now();
    let got = drain(&mut src).unwrap();
    let span = want.last().unwrap().t - want[0].t;
    assert!(started.elapsed().as_secs_f64() >= 0.99 * span / 100.0);
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g.t, w.t - 0.004);
        assert_eq!((g.gyro, g.accel), (w.gyro, w.accel));
    }
    // Slowed down, the second sample is not due within a zero timeout, and is not lost.
    let cfg = ReplayImuConfig {
        speed: 0.001,
        ..ReplayImuConfig::new(&path)
    };
    let mut src = ReplayImuSource::new(&cfg).unwrap();
    assert!(matches!(
        src.next(Duration::ZERO).unwrap(),
        ImuPoll::Sample(_)
    ));
    assert_eq!(src.next(Duration::ZERO).unwrap(), ImuPoll::Timeout);
    assert_eq!(src.samples(), 1);
}

#[test]
fn malformed_lines_stop_strictly_with_file_and_line_or_are_skipped_leniently() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("imu.txt");
    let mut text = String::new();
    for k in 1..=40 {
        let t = 0.01 * f64::from(k);
        if k == 30 {
            text.push_str("0.3 1 2 x 4 5 6\n");
        } else {
            text.push_str(&format!("{t} 0 0 0 0 0 -0.0981\n"));
        }
    }
    std::fs::write(&path, text).unwrap();
    let cfg = ReplayImuConfig {
        speed: 0.0,
        ..ReplayImuConfig::new(&path)
    };
    let mut src = ReplayImuSource::new(&cfg).unwrap();
    let mut n = 0;
    let err = loop {
        match src.next(Duration::ZERO) {
            Ok(ImuPoll::Sample(_)) => n += 1,
            Ok(other) => panic!("{other:?}"),
            Err(e) => break e,
        }
    };
    assert_eq!(n, 29);
    let SourceError::Read(ReadError::Line { file, line, reason }) = &err else {
        panic!("{err:?}")
    };
    assert_eq!(*line, 30);
    assert!(file.ends_with("imu.txt"));
    assert!(
        matches!(reason, LineError::BadNumber { column: 4, .. }),
        "{reason:?}"
    );
    assert!(err.to_string().contains("imu.txt:30:"), "{err}");
    assert_eq!(src.next(Duration::ZERO).unwrap(), ImuPoll::End);

    let cfg = ReplayImuConfig {
        lenient: true,
        ..cfg
    };
    let mut src = ReplayImuSource::new(&cfg).unwrap();
    assert_eq!(drain(&mut src).unwrap().len(), 39);
    assert_eq!(src.skipped(), 1);
}

/// What navd-replay fuses: the GNSS file then the aiding files, stable-sorted by arrival,
/// each assigned to the first IMU epoch at or after its arrival.
fn replay_batches(cfg: &ReplayAidConfig, imu_t: &[f64]) -> Vec<(usize, Aid)> {
    let mut aids = Vec::new();
    if let Some(p) = &cfg.file {
        let opts = GnssReadOptions {
            latency_s: cfg.latency_s,
            ..GnssReadOptions::default()
        };
        for r in GnssReader::open(p, &opts).unwrap() {
            aids.push(Aid::Gnss(r.unwrap().fix));
        }
    }
    for p in &cfg.aid_files {
        aids.extend(read_aids(p).unwrap());
    }
    sort_by_arrival(&mut aids);
    let mut out = Vec::new();
    let mut next = 0;
    for (k, &t) in imu_t.iter().enumerate() {
        while next < aids.len() && aids[next].t_arrival() <= t {
            out.push((k, aids[next]));
            next += 1;
        }
    }
    out
}

fn source_batches(cfg: &ReplayAidConfig, imu_t: &[f64]) -> Vec<(usize, Aid)> {
    let mut src = ReplayAidSource::new(cfg).unwrap();
    let mut out = Vec::new();
    let mut batch = Vec::new();
    for (k, &t) in imu_t.iter().enumerate() {
        src.poll(t, &mut batch).unwrap();
        out.extend(batch.drain(..).map(|a| (k, a)));
    }
    out
}

#[test]
fn the_aid_source_hands_out_what_navd_replay_fuses_at_the_same_epochs() {
    let dir = tempfile::tempdir().unwrap();
    simulate(dir.path());
    let imu_t: Vec<f64> = file_samples(&dir.path().join("imu_increments.txt"))
        .iter()
        .map(|s| s.t)
        .collect();
    // Altitudes arriving exactly with the GNSS fixes (ties: GNSS first, then file order),
    // headings between them and one out of order.
    let alt = dir.path().join("alt.csv");
    let mut text = String::from("t_s,h_m,sigma_m\n");
    for j in 0..20 {
        text.push_str(&format!("{},25.0,0.5\n", f64::from(j) + 0.55));
    }
    std::fs::write(&alt, text).unwrap();
    let head = dir.path().join("heading.csv");
    std::fs::write(
        &head,
        "t_s,yaw_deg,sigma_deg\n3.3,1.0,0.5\n0.55,2.0,0.5\n7.01,3.0,0.5\n7.01,4.0,0.5\n",
    )
    .unwrap();
    for gnss in ["gnss.csv", "gnss_kfgins.txt"] {
        let cfg = ReplayAidConfig {
            file: Some(dir.path().join(gnss)),
            latency_s: 0.05,
            aid_files: vec![alt.clone(), head.clone()],
            ..ReplayAidConfig::default()
        };
        let want = replay_batches(&cfg, &imu_t);
        assert_eq!(want.len(), 20 + 20 + 4, "{gnss}");
        let got = source_batches(&cfg, &imu_t);
        assert_eq!(got, want, "{gnss}");
        let mut src = ReplayAidSource::new(&cfg).unwrap();
        let mut all = Vec::new();
        src.poll(f64::INFINITY, &mut all).unwrap();
        assert_eq!(all.len(), want.len());
        assert!(src.ended());
    }
}

#[test]
fn a_gnss_file_out_of_arrival_order_is_sorted_as_navd_replay_sorts_it() {
    let dir = tempfile::tempdir().unwrap();
    let gnss = dir.path().join("gnss.csv");
    // Arrival latencies vary, so the third fix arrives before the second.
    let mut text = navd::formats::gnss::GNSS_CSV_COLUMNS.join(",") + "\n";
    for (t, a) in [(1.0, 1.1), (2.0, 2.9), (2.5, 2.6), (3.0, 3.05), (4.0, 4.0)] {
        text.push_str(&format!(
            "{t},{a},30.5,114.3,25,1.5,1.5,2,NaN,NaN,NaN,NaN,NaN,NaN\n"
        ));
    }
    std::fs::write(&gnss, text).unwrap();
    let cfg = ReplayAidConfig {
        file: Some(gnss),
        ..ReplayAidConfig::default()
    };
    let imu_t: Vec<f64> = (0..500).map(|k| 0.01 * f64::from(k)).collect();
    let want = replay_batches(&cfg, &imu_t);
    let got = source_batches(&cfg, &imu_t);
    assert_eq!(got, want);
    let order: Vec<f64> = got.iter().map(|(_, a)| a.t()).collect();
    assert_eq!(order, [1.0, 2.5, 2.0, 3.0, 4.0]);
}

#[test]
fn a_malformed_gnss_line_is_reported_when_the_source_is_built() {
    let dir = tempfile::tempdir().unwrap();
    let gnss = dir.path().join("gnss.txt");
    std::fs::write(
        &gnss,
        "1.0 30.5 114.3 25 1.5 1.5 2\n2.0 30.5 nope 25 1.5 1.5 2\n3.0 30.5 114.3 25 1.5 1.5 2\n",
    )
    .unwrap();
    let cfg = ReplayAidConfig {
        file: Some(gnss),
        ..ReplayAidConfig::default()
    };
    let err = ReplayAidSource::new(&cfg).unwrap_err();
    assert!(err.to_string().contains("gnss.txt:2:"), "{err}");
    let cfg = ReplayAidConfig {
        lenient: true,
        ..cfg
    };
    let mut src = ReplayAidSource::new(&cfg).unwrap();
    assert_eq!(src.gnss_skipped_lines(), 1);
    let mut out = Vec::new();
    src.poll(10.0, &mut out).unwrap();
    assert_eq!(out.len(), 2);
}

#[test]
fn configuration_keys_defaults_and_unknown_keys() {
    let c: ReplayImuConfig = toml::from_str("file = \"imu.txt\"").unwrap();
    assert_eq!(c, ReplayImuConfig::new("imu.txt"));
    assert!(toml::from_str::<ReplayImuConfig>("file = \"x\"\nspeeed = 1").is_err());
    assert!(
        toml::from_str::<ReplayImuConfig>("speed = 1").is_err(),
        "file is required"
    );
    let c: ReplayAidConfig = toml::from_str(
        "file = \"g.pos\"\naid_files = [\"a.csv\"]\n[nmea]\ndate = \"2024-03-01\"\n",
    )
    .unwrap();
    assert_eq!(c.aid_files.len(), 1);
    assert!(c.read_options().unwrap().nmea.date.is_some());
    assert!(toml::from_str::<ReplayAidConfig>("[nmea]\nuer = 3").is_err());
    let bad = ReplayAidConfig {
        format: "gpx".into(),
        ..ReplayAidConfig::default()
    };
    assert!(bad.read_options().is_err());
}
