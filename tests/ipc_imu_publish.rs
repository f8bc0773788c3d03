//! `navd-imu-publish` as a real process, received in the test by navd's own iceoryx2 sources:
//! a file's samples all arrive, in order, with the bits the file reader gives and contiguous
//! sequence numbers, never before their due time; the synthetic IMU at rest measures the
//! Earth's rate and normal gravity; SIGINT stops it cleanly with its summary.

mod ipc_common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use ipc_common::child::Guard;
use navd::daemon::clock::s_to_ns;
use navd::daemon::source::ipc_imu::{IpcImuOptions, IpcImuSource};
use navd::daemon::source::{ImuInput, ImuPoll, ImuSource};
use navd::formats::{GnssReadOptions, GnssReader, ImuFormatChoice, ImuReader, NonFinitePolicy};
use navd::imu::SampleKind;
use navd::ipc::abi::GnssFixMsg;
use navd::ipc::{GnssSubscriber, IpcSettings, NavdNode, WaitMode};

fn driver(settings: &IpcSettings) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_navd-imu-publish"));
    c.args(["--prefix", &settings.prefix, "--wait-subscribers", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

fn source(settings: &IpcSettings, rate_hz: f64) -> IpcImuSource {
    IpcImuSource::new(
        settings,
        IpcImuOptions {
            latency_s: 0.0,
            nominal_rate_hz: rate_hz,
            wait: WaitMode::Block,
        },
    )
    .unwrap()
}

/// Receives until `n` samples came or nothing came for 5 s; GNSS fixes on the way.
fn receive(
    src: &mut IpcImuSource,
    gnss: Option<&GnssSubscriber>,
    n: usize,
) -> (Vec<ImuInput>, Vec<GnssFixMsg>) {
    let (mut imu, mut fixes) = (Vec::new(), Vec::new());
    while imu.len() < n {
        match src.next(Duration::from_secs(5)).unwrap() {
            ImuPoll::Sample(s) => imu.push(s),
            ImuPoll::Timeout | ImuPoll::End => break,
        }
        while let Some(f) = gnss.and_then(|g| g.try_receive().unwrap()) {
            fixes.push(f);
        }
    }
    (imu, fixes)
}

fn finish(child: Guard) -> String {
    let out = child.take().wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{:?}\n{err}", out.status);
    err
}

/// The `published N IMU samples` count of the summary line.
fn published(summary: &str) -> usize {
    let rest = summary
        .split("published ")
        .nth(1)
        .unwrap_or_else(|| panic!("no summary in {summary}"));
    rest.split(' ').next().unwrap().parse().unwrap()
}

fn write_files(dir: &Path, n: usize) -> (std::path::PathBuf, std::path::PathBuf) {
    // 200 Hz increments; values of every magnitude and sign, a negative zero, a subnormal.
    let imu = dir.join("imu_increments.csv");
    let mut text =
        String::from("t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps\n");
    for k in 0..n {
        let x = k as f64;
        text += &format!(
            "{:?},{:?},{:?},{:?},{:?},{:?},{:?}\n",
            1000.0 + x * 0.005,
            1e-6 * (x * 0.37).sin(),
            if k % 7 == 0 { -0.0 } else { -3.3e-7 * x },
            if k % 11 == 0 { 5e-324 } else { 1.0 / (x + 3.0) },
            0.001 * x,
            -2.5e-4,
            -0.049 - x * 1e-9,
        );
    }
    std::fs::write(&imu, text).unwrap();
    // Three fixes inside the IMU span, one without velocity (NaN columns).
    let gnss = dir.join("gnss.csv");
    let mut text = String::from(
        "t_s,t_arrival_s,lat_deg,lon_deg,h_m,sigma_n_m,sigma_e_m,sigma_d_m,vn_mps,ve_mps,vd_mps,\
         sigma_vn_mps,sigma_ve_mps,sigma_vd_mps\n",
    );
    for (k, t) in [1000.5, 1001.0, 1001.5].into_iter().enumerate() {
        let vel = if k == 1 {
            "NaN,NaN,NaN,NaN,NaN,NaN".to_owned()
        } else {
            format!("{},-0.25,0.01,0.05,0.05,0.1", 1.5 + k as f64)
        };
        text += &format!(
            "{t},{},{},{},{},1.5,1.25,3.0,{vel}\n",
            t + 0.08,
            30.123_456_789_01 + k as f64 * 1e-7,
            114.2,
            20.5 + k as f64
        );
    }
    std::fs::write(&gnss, text).unwrap();
    (imu, gnss)
}

#[test]
fn every_sample_of_a_file_arrives_in_order_with_the_readers_bits() {
    let n = 600;
    let speed = 10.0;
    let dir = tempfile::tempdir().unwrap();
    let (imu_path, gnss_path) = write_files(dir.path(), n);
    let expected: Vec<_> = ImuReader::open(&imu_path, ImuFormatChoice::Auto, NonFinitePolicy::Pass)
        .unwrap()
        .map(|r| r.unwrap().sample)
        .collect();
    let expected_fixes: Vec<_> = GnssReader::open(&gnss_path, &GnssReadOptions::default())
        .unwrap()
        .map(|r| r.unwrap().fix)
        .collect();
    assert_eq!((expected.len(), expected_fixes.len()), (n, 3));
    assert!(expected_fixes[1].vel.is_none() && expected_fixes[0].vel.is_some());

    let s = ipc_common::settings("imu-publish-file");
    let mut src = source(&s, 200.0);
    let node = NavdNode::new(&s, "gnss-sink").unwrap();
    let gnss_sub = GnssSubscriber::new(&node).unwrap();
    let child = Guard::new(
        driver(&s)
            .arg("--imu")
            .arg(&imu_path)
            .arg("--gnss")
            .arg(&gnss_path)
            .args(["--speed", &speed.to_string()])
            .spawn()
            .unwrap(),
    );
    let (got, fixes) = receive(&mut src, Some(&gnss_sub), n);
    let summary = finish(child);
    assert_eq!(published(&summary), n, "{summary}");
    assert!(summary.contains("3 GNSS fixes"), "{summary}");
    assert_eq!(got.len(), n, "every sample arrives");
    assert_eq!(src.unreadable(), 0);

    // The driver's clock: t_meas of the first sample is its start.
    let t0_s = got[0].sample.t;
    let start_ns = s_to_ns(t0_s);
    for (k, (g, e)) in got.iter().zip(&expected).enumerate() {
        assert_eq!(g.seq, Some(k as u64), "contiguous seq");
        assert_eq!(g.sample.kind, SampleKind::Increments);
        for i in 0..3 {
            assert_eq!(
                g.sample.gyro[i].to_bits(),
                e.gyro[i].to_bits(),
                "{k} gyro {i}"
            );
            assert_eq!(
                g.sample.accel[i].to_bits(),
                e.accel[i].to_bits(),
                "{k} accel {i}"
            );
        }
        // The file's intervals are kept (to the nanosecond of the stamp and the f64 of ~1e4 s
        // of CLOCK_MONOTONIC), whatever the speed.
        let dt_got = g.sample.t - t0_s;
        let dt_file = e.t - expected[0].t;
        assert!(
            (dt_got - dt_file).abs() < 3e-9,
            "{k}: {dt_got} vs {dt_file}"
        );
        // Never sent before its due time, start + (t - t0) / speed.
        let due = start_ns + s_to_ns(dt_file / speed);
        assert!(
            g.t_send_ns >= due - 1,
            "{k}: sent {} ns early",
            due - g.t_send_ns
        );
        assert!(g.gps.week == -1 && g.gps.tow_s.is_nan());
    }

    assert_eq!(fixes.len(), 3, "every fix arrives");
    for (k, (m, e)) in fixes.iter().zip(&expected_fixes).enumerate() {
        assert_eq!(m.seq, k as u64);
        let fix = m.to_fix(0.0, f64::NAN).unwrap();
        assert_eq!(fix.pos.lat.to_bits(), e.pos.lat.to_bits());
        assert_eq!(fix.pos.lon.to_bits(), e.pos.lon.to_bits());
        assert_eq!(fix.pos.h.to_bits(), e.pos.h.to_bits());
        assert_eq!(fix.sigma_pos_n, e.sigma_pos_n);
        assert_eq!(fix.vel, e.vel);
        // Measurement time in the IMU's clock: start + (t - t0_imu).
        assert!((fix.t - t0_s - (e.t - expected[0].t)).abs() < 3e-9);
        // Sent at its arrival time (t_arrival_s = t + 0.08), not before.
        let due = start_ns + s_to_ns((e.t_arrival - expected[0].t) / speed);
        assert!(m.t_send_ns >= due - 1);
    }
}

#[test]
fn the_synthetic_imu_at_rest_measures_earth_rate_and_normal_gravity() {
    let rate = 400.0;
    let n = 200; // 0.5 s
    let s = ipc_common::settings("imu-publish-rest");
    let mut src = source(&s, rate);
    let child = Guard::new(
        driver(&s)
            .args(["--rate-hz", "400", "--duration", "0.5", "--speed", "4"])
            .args(["--lat-deg", "30", "--h-m", "0", "--yaw-deg", "0"])
            .spawn()
            .unwrap(),
    );
    let (got, _) = receive(&mut src, None, n);
    let summary = finish(child);
    // Increments over (0, 0.5]: 200 of them, the first ending at dt, and no more.
    assert_eq!((got.len(), published(&summary)), (n, n), "{summary}");
    assert_eq!(
        src.next(Duration::from_millis(200)).unwrap(),
        ImuPoll::Timeout
    );

    // Published constants: WGS-84 Earth rate; Somigliana's normal gravity on the ellipsoid
    // (NIMA TR8350.2: gamma_e, k, e^2).
    let omega = 7.292_115e-5;
    let lat = 30f64.to_radians();
    let s2 = lat.sin().powi(2);
    let gamma = 9.780_325_335_9 * (1.0 + 0.001_931_852_652_41 * s2)
        / (1.0 - 0.006_694_379_990_14 * s2).sqrt();
    let dt = 1.0 / rate;
    for (k, g) in got.iter().enumerate() {
        assert_eq!(g.seq, Some(k as u64));
        assert_eq!(g.sample.kind, SampleKind::Increments);
        let w = g.sample.gyro / dt;
        let f = g.sample.accel / dt;
        assert!((w.norm() - omega).abs() < 1e-15, "{k}: {}", w.norm());
        // Level and facing north: the Earth's rate is (cos lat, 0, -sin lat) in body axes.
        assert!((w.x - omega * lat.cos()).abs() < 1e-15);
        assert!(w.y.abs() < 1e-15);
        assert!((w.z + omega * lat.sin()).abs() < 1e-15);
        // Specific force at rest: straight up, normal gravity in magnitude.
        assert!((f.z + gamma).abs() < 1e-9, "{k}: {}", f.z);
        assert!(f.x.abs() < 1e-9 && f.y.abs() < 1e-9);
        if k > 0 {
            assert!((g.sample.t - got[k - 1].sample.t - dt).abs() < 2e-9);
        }
    }
}

#[test]
fn sigint_stops_the_driver_with_its_summary() {
    let s = ipc_common::settings("imu-publish-sigint");
    let mut src = source(&s, 500.0);
    let mut child = Guard::new(
        driver(&s)
            .args(["--rate-hz", "500", "--duration", "600"])
            .spawn()
            .unwrap(),
    );
    // Running: some samples arrive.
    let (first, _) = receive(&mut src, None, 50);
    assert_eq!(first.len(), 50);
    let sent = Instant::now();
    // SAFETY: kill(2) on our own child's pid.
    assert_eq!(
        unsafe { libc::kill(child.get().id() as i32, libc::SIGINT) },
        0
    );
    let summary = finish(child);
    assert!(sent.elapsed() < Duration::from_secs(5));
    assert!(summary.contains("stopped by a signal"), "{summary}");
    // Everything published before the signal arrives, in order.
    let mut all = first;
    while let ImuPoll::Sample(x) = src.next(Duration::from_millis(300)).unwrap() {
        all.push(x);
    }
    assert_eq!(all.len(), published(&summary), "{summary}");
    assert!(all.iter().enumerate().all(|(k, x)| x.seq == Some(k as u64)));
}
