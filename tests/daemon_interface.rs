//! The real `navd` from outside: `--prefix` on the command line, the rates of the line it
//! logs when it stops, the GNSS event service a driver opens, and a prompt stop while the IMU
//! is lost.

mod daemon_common;

use std::process::Command;
use std::time::{Duration, Instant};

use daemon_common::{DRIVE_IMU_KEYS, Navd, settings, unique_prefix};
use iceoryx2::prelude::PortFactory;
use nalgebra::{UnitQuaternion, Vector3};
use navd::daemon::clock::monotonic_ns;
use navd::daemon::source::GpsTime;
use navd::earth::Geodetic;
use navd::gnss::{FixQuality, GnssFix};
use navd::imu::stationary::stationary_rates;
use navd::imu::{ImuSample, SampleKind};
use navd::ipc::abi::{GnssFixMsg, ImuSampleMsg, NavStatus, health_flags};
use navd::ipc::{GnssPublisher, ImuPublisher, NavdNode, StatusClient, Topic};

const START: Duration = Duration::from_secs(30);

fn repo_file(p: &str) -> String {
    format!("{}/{p}", env!("CARGO_MANIFEST_DIR"))
}

/// The built-in simulator (drive15: 200 Hz IMU, 1 Hz GNSS) in real time, with a generous
/// silence limit for a loaded machine, on `prefix`, plus `extra`.
fn sim_config(prefix: &str, extra: &str) -> String {
    format!("[ipc]\nprefix = \"{prefix}\"\n[daemon]\nimu_silence_periods = 20\n{extra}")
}

/// Statuses until `stop(status)` holds or `timeout` passes (then panics with the log).
fn status_until(
    client: &mut StatusClient,
    navd: &Navd,
    timeout: Duration,
    mut stop: impl FnMut(&NavStatus) -> bool,
) -> NavStatus {
    let end = Instant::now() + timeout;
    loop {
        if let Some(s) = client.next(Duration::from_millis(50)).unwrap()
            && stop(&s)
        {
            return s;
        }
        assert!(
            Instant::now() < end,
            "no such status within {timeout:?}:\n{}",
            navd.log_text()
        );
    }
}

#[test]
fn check_config_with_prefix_names_the_services_under_it_and_refuses_a_bad_one() {
    let out = Command::new(env!("CARGO_BIN_EXE_navd"))
        .args(["--prefix", "cli-x", "--check-config"])
        .arg(repo_file("config/navd.toml"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("on cli-x/solution"), "{stdout}");
    assert!(!stdout.contains("navd/solution"), "{stdout}");

    let out = Command::new(env!("CARGO_BIN_EXE_navd"))
        .args(["--prefix", "/cli-x", "--check-config"])
        .arg(repo_file("config/navd.toml"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("--prefix"), "{stderr}");

    let help = Command::new(env!("CARGO_BIN_EXE_navd"))
        .arg("--help")
        .output()
        .unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(help.contains("--prefix <NAME>"), "{help}");
}

#[test]
fn the_prefix_on_the_command_line_overrides_the_files() {
    let dir = tempfile::tempdir().unwrap();
    let in_file = unique_prefix("file");
    let given = unique_prefix("cli");
    let mut status = StatusClient::new(&settings(&given)).unwrap();
    let mut navd = Navd::start_with_args(
        dir.path(),
        &sim_config(&in_file, "status_period_s = 0.2\n"),
        &["--prefix", &given],
        &[],
    );
    navd.wait_log("navd running", START);
    let s = status_until(&mut status, &navd, Duration::from_secs(10), |s| {
        s.imu_received > 0
    });
    assert!(s.solutions_published > 0);
    assert!(navd.log_text().contains(&format!("on {given}/solution")));
    // A reload re-reads the file but keeps the command line's prefix.
    navd.signal(libc::SIGHUP);
    navd.wait_log("configuration reloaded", Duration::from_secs(5));
    let log = navd.log_text();
    assert!(!log.contains("take effect after a restart"), "{log}");
    let seq = s.seq;
    status_until(&mut status, &navd, Duration::from_secs(10), |s| {
        s.seq > seq + 2
    });
    navd.signal(libc::SIGTERM);
    let exit = navd.wait(Duration::from_secs(5)).expect("no exit");
    assert!(exit.success(), "{exit:?}");
}

/// The GNSS rate of navd's `stopped: ...` line.
fn stop_line_gnss_hz(log: &str) -> f64 {
    let line = log
        .lines()
        .find(|l| l.contains("stopped: "))
        .unwrap_or_else(|| panic!("no stop line:\n{log}"));
    let after = &line[line.find("GNSS ").expect("GNSS in the stop line") + 5..];
    after[..after.find(" Hz").unwrap()].parse().unwrap()
}

#[test]
fn the_stop_line_reports_the_gnss_rate_of_a_whole_period() {
    // The simulator's receiver gives one fix per second; statuses every 2 s; the stop comes
    // 0.3 s into a period, so a rate over that fraction would be 0 or above 3 Hz.
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("rate");
    let mut status = StatusClient::new(&settings(&prefix)).unwrap();
    let mut navd = Navd::start(
        dir.path(),
        &sim_config(&prefix, "status_period_s = 2.0\n"),
        &[],
    );
    navd.wait_log("navd running", START);
    let last = status_until(&mut status, &navd, Duration::from_secs(20), |s| s.seq >= 2);
    std::thread::sleep(Duration::from_millis(300));
    navd.signal(libc::SIGTERM);
    let exit = navd.wait(Duration::from_secs(5)).expect("no exit");
    assert!(exit.success(), "{exit:?}");
    let mut fin = None;
    while let Some(s) = status.next(Duration::from_millis(100)).unwrap() {
        fin = Some(s);
    }
    let fin = fin.expect("the final status");
    assert_eq!(
        fin.seq,
        last.seq + 1,
        "the final status follows the last regular one"
    );
    assert!(fin.gnss_received >= last.gnss_received);
    let stop_hz = stop_line_gnss_hz(&navd.log_text());
    eprintln!(
        "last status {} Hz, final status {} Hz, stop line {stop_hz} Hz",
        last.gnss_rate_hz, fin.gnss_rate_hz
    );
    // One function for both: the stop line is the final status, whose rates are the last
    // whole period's.
    assert_eq!(fin.gnss_rate_hz, last.gnss_rate_hz);
    assert!((stop_hz - fin.gnss_rate_hz).abs() < 0.051, "{stop_hz}");
    // A 1 Hz receiver counted over 2 s: 1, 2 or 3 fixes.
    assert!(
        (0.4..=1.6).contains(&stop_hz),
        "{stop_hz} Hz for a 1 Hz receiver"
    );
    assert!(
        (fin.imu_rate_hz - 200.0).abs() < 20.0,
        "{}",
        fin.imu_rate_hz
    );
}

#[test]
fn a_gnss_driver_finds_the_event_service_while_navd_runs_and_its_fixes_arrive() {
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("gnssev");
    let ipc = settings(&prefix);
    let mut status = StatusClient::new(&ipc).unwrap();
    let mut navd = Navd::start(
        dir.path(),
        &sim_config(
            &prefix,
            "status_period_s = 0.2\n[gnss]\nsource = \"iceoryx2\"\n",
        ),
        &[],
    );
    navd.wait_log("navd running", START);

    // A driver that only opens (never creates) both services of <prefix>/gnss.
    let node = NavdNode::new(&ipc, "test-gnss-driver").unwrap();
    let (_, sn) = node.service_name(Topic::Gnss).unwrap();
    let s = ipc.gnss;
    let event = node
        .node()
        .service_builder(&sn)
        .event()
        .max_notifiers(s.max_publishers)
        .max_listeners(s.max_subscribers)
        .max_nodes(s.max_nodes)
        .open()
        .expect("navd created the event service <prefix>/gnss");
    // navd listens on it.
    assert_eq!(event.dynamic_config().number_of_listeners(), 1);
    let notifier = event.notifier_builder().create().unwrap();
    let pubsub = node
        .node()
        .service_builder(&sn)
        .publish_subscribe::<GnssFixMsg>()
        .open()
        .expect("navd created the publish-subscribe service <prefix>/gnss");
    assert!(pubsub.dynamic_config().number_of_subscribers() >= 1);
    drop(pubsub);

    // Fixes published (with their notification) reach the aiding thread.
    let publisher = GnssPublisher::new(&node).unwrap();
    let before = status_until(&mut status, &navd, Duration::from_secs(5), |_| true);
    let sent = 5;
    for k in 0..sent {
        let t_ns = monotonic_ns();
        let t = t_ns as f64 * 1e-9;
        let fix = GnssFix {
            t,
            t_arrival: t,
            pos: Geodetic::from_degrees(30.0, 114.0, 20.0),
            sigma_pos_n: Vector3::new(1.5, 1.5, 3.0),
            vel: None,
            quality: FixQuality::Single,
        };
        publisher
            .publish(&GnssFixMsg::from_fix(&fix, k, t_ns))
            .unwrap();
        notifier.notify().unwrap();
        std::thread::sleep(Duration::from_millis(50));
    }
    let after = status_until(&mut status, &navd, Duration::from_secs(5), |s| {
        s.gnss_received >= before.gnss_received + sent
    });
    assert!(after.health & health_flags::GNSS_OK != 0);
    navd.signal(libc::SIGTERM);
    let exit = navd.wait(Duration::from_secs(5)).expect("no exit");
    assert!(exit.success(), "{exit:?}\n{}", navd.log_text());
}

/// Publishes an IMU at rest at 200 Hz for `duration` (stamped on CLOCK_MONOTONIC).
fn publish_at_rest(publisher: &ImuPublisher, seq: &mut u64, duration: Duration) {
    let pos = Geodetic::from_degrees(45.0, 7.0, 300.0);
    let (w, f) = stationary_rates(&pos, &UnitQuaternion::identity());
    let end = Instant::now() + duration;
    let period = Duration::from_secs_f64(1.0 / 200.0);
    let mut next = Instant::now();
    while Instant::now() < end {
        let s = ImuSample {
            t: 0.0,
            gyro: w,
            accel: f,
            kind: SampleKind::Rates,
        };
        let msg = ImuSampleMsg::from_sample(&s, *seq, monotonic_ns(), GpsTime::UNKNOWN);
        publisher.publish_stamped(&msg).unwrap();
        *seq += 1;
        next += period;
        if let Some(d) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
    }
}

/// `stop_ms=` of navd's `stopped` line: from the stop request to every thread joined.
fn stop_ms(log: &str) -> f64 {
    let line = log.lines().find(|l| l.contains("stopped: ")).unwrap();
    let v = &line[line.find("stop_ms=").unwrap() + 8..];
    v[..v
        .find(|c: char| c != '.' && !c.is_ascii_digit())
        .unwrap_or(v.len())]
        .parse()
        .unwrap()
}

#[test]
fn sigterm_stops_navd_promptly_while_the_imu_is_lost() {
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("lost");
    let ipc = settings(&prefix);
    let node = NavdNode::new(&ipc, "test-imu-driver").unwrap();
    let publisher = ImuPublisher::new(&node).unwrap();
    let mut status = StatusClient::new(&ipc).unwrap();
    let config = format!(
        "[ipc]\nprefix = \"{prefix}\"\n[daemon]\nstatus_period_s = 0.1\n\
         [imu]\nsource = \"iceoryx2\"\n{DRIVE_IMU_KEYS}"
    );
    let mut navd = Navd::start(dir.path(), &config, &[]);
    navd.wait_log("navd running", START);
    let mut seq = 0;
    publish_at_rest(&publisher, &mut seq, Duration::from_millis(500));
    // Silent: lost within three periods; then well into the mechanization thread's wait.
    status_until(&mut status, &navd, Duration::from_secs(5), |s| {
        s.health & health_flags::IMU_LOST != 0
    });
    std::thread::sleep(Duration::from_millis(250));
    navd.signal(libc::SIGTERM);
    let t = Instant::now();
    let exit = navd.wait(Duration::from_secs(5)).expect("no exit");
    let elapsed = t.elapsed();
    assert!(exit.success(), "{exit:?}\n{}", navd.log_text());
    let joined = stop_ms(&navd.log_text());
    eprintln!(
        "IMU lost: SIGTERM to exit {:.1} ms, stop request to threads joined {joined:.1} ms",
        elapsed.as_secs_f64() * 1e3
    );
    // Generous: a loaded machine delays everything; the figures are printed above.
    assert!(elapsed < Duration::from_secs(1), "{elapsed:?}");
}
