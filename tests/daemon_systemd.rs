//! The systemd side of `Type=notify`, played by this test: navd reports READY=1 once its
//! services exist, feeds the watchdog (WATCHDOG_USEC) while the mechanization thread makes
//! progress, stops feeding it when the IMU falls silent (and says so in the status and the
//! solutions), feeds it again when the IMU returns, sends STATUS= lines and STOPPING=1 on
//! SIGTERM. The IMU is a driver in this process publishing on the iceoryx2 IMU service.

mod daemon_common;

use std::os::unix::net::UnixDatagram;
use std::time::{Duration, Instant};

use daemon_common::{DRIVE_IMU_KEYS, Navd, listen, settings, states, unique_prefix};
use nalgebra::UnitQuaternion;
use navd::daemon::clock::monotonic_ns;
use navd::daemon::source::GpsTime;
use navd::earth::Geodetic;
use navd::imu::stationary::stationary_rates;
use navd::imu::{ImuSample, SampleKind};
use navd::ipc::abi::{ImuSampleMsg, health_flags, solution_flags};
use navd::ipc::{ImuPublisher, NavdNode, SolutionClient, StatusClient};

const RATE_HZ: f64 = 200.0;

/// Publishes an IMU at rest at 200 Hz for `duration`, stamped on CLOCK_MONOTONIC; returns
/// the time of the last sample (ns).
fn publish_at_rest(publisher: &ImuPublisher, seq: &mut u64, duration: Duration) -> i64 {
    let pos = Geodetic::from_degrees(45.0, 7.0, 300.0);
    let (w, f) = stationary_rates(&pos, &UnitQuaternion::identity());
    let end = Instant::now() + duration;
    let period = Duration::from_secs_f64(1.0 / RATE_HZ);
    let mut next = Instant::now();
    let mut last = 0;
    while Instant::now() < end {
        let s = ImuSample {
            t: 0.0,
            gyro: w,
            accel: f,
            kind: SampleKind::Rates,
        };
        last = monotonic_ns();
        let msg = ImuSampleMsg::from_sample(&s, *seq, last, GpsTime::UNKNOWN);
        publisher.publish_stamped(&msg).unwrap();
        *seq += 1;
        next += period;
        if let Some(d) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
    }
    last
}

#[test]
fn ready_watchdog_only_while_the_imu_flows_status_and_stopping() {
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("systemd");
    let ipc = settings(&prefix);
    let sock_path = dir.path().join("notify.sock");
    let log = listen(UnixDatagram::bind(&sock_path).unwrap());
    // The driver's service first, then the daemon.
    let node = NavdNode::new(&ipc, "test-imu-driver").unwrap();
    let publisher = ImuPublisher::new(&node).unwrap();
    let mut sols = SolutionClient::new(&ipc).unwrap();
    let mut status = StatusClient::new(&ipc).unwrap();
    let config = format!(
        "[ipc]\nprefix = \"{prefix}\"\n[daemon]\nstatus_period_s = 0.2\n\
         [imu]\nsource = \"iceoryx2\"\n{DRIVE_IMU_KEYS}"
    );
    let sock = sock_path.to_str().unwrap();
    let mut navd = Navd::start(
        dir.path(),
        &config,
        &[("NOTIFY_SOCKET", sock), ("WATCHDOG_USEC", "200000")],
    );
    let t_start = Instant::now();
    while !states(&log).iter().any(|(_, s)| s == "READY=1") {
        assert!(
            t_start.elapsed() < Duration::from_secs(20),
            "no READY=1:\n{}",
            navd.log_text()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let mut seq = 0;
    let last_sample_ns = publish_at_rest(&publisher, &mut seq, Duration::from_secs(2));
    let t_silent = Instant::now();
    // While the IMU is silent: the solutions and the status (their buffers are short, so read
    // them now).
    let mut lost_at = None;
    let mut lost_status = false;
    while t_silent.elapsed() < Duration::from_millis(1200) {
        while let Some(s) = sols.next(Duration::from_millis(5)).unwrap() {
            if s.flags & solution_flags::IMU_LOST != 0 && lost_at.is_none() {
                assert!(s.flags & solution_flags::INVALID != 0);
                lost_at = Some(s.t_publish_ns);
            }
        }
        while let Some(s) = status.next(Duration::ZERO).unwrap() {
            lost_status |= s.health & health_flags::IMU_LOST != 0;
        }
    }
    let t_back = Instant::now();
    publish_at_rest(&publisher, &mut seq, Duration::from_secs(1));
    navd.signal(libc::SIGTERM);
    let exit = navd
        .wait(Duration::from_secs(5))
        .expect("no exit after SIGTERM");
    assert!(exit.success(), "{exit:?}\n{}", navd.log_text());
    std::thread::sleep(Duration::from_millis(150));
    let got = states(&log);

    let first = |what: &str| got.iter().position(|(_, s)| s == what);
    let ready = first("READY=1").unwrap();
    let wd: Vec<Instant> = got
        .iter()
        .filter(|(_, s)| s == "WATCHDOG=1")
        .map(|(t, _)| *t)
        .collect();
    assert!(
        first("WATCHDOG=1").unwrap() > ready,
        "watchdog before READY"
    );
    // Fed at half the 200 ms interval while samples flow: about 20 times in 2 s.
    let fed_before = wd.iter().filter(|t| **t < t_silent).count();
    assert!(fed_before >= 8, "watchdog fed {fed_before} times in 2 s");
    // Not fed while the IMU is silent (after the check that still saw the last samples).
    let silent_from = t_silent + Duration::from_millis(150);
    let fed_silent: Vec<_> = wd
        .iter()
        .filter(|t| **t > silent_from && **t < t_back)
        .collect();
    assert!(
        fed_silent.is_empty(),
        "watchdog fed while the IMU was silent"
    );
    // Fed again once the IMU is back.
    let fed_after = wd.iter().filter(|t| **t > t_back).count();
    assert!(
        fed_after >= 3,
        "watchdog fed {fed_after} times after the IMU returned"
    );
    assert!(got.iter().any(|(_, s)| s.starts_with("STATUS=")));
    let stopping = first("STOPPING=1").expect("no STOPPING=1");
    assert!(stopping > ready);

    // The solutions: one marked lost and invalid soon after the last sample, then valid ones.
    let mut flowing_again = false;
    while let Some(s) = sols.next(Duration::from_millis(50)).unwrap() {
        flowing_again |= s.flags & solution_flags::IMU_LOST == 0;
    }
    let lost_at = lost_at.expect("no solution marked IMU_LOST");
    let delay_ms = (lost_at - last_sample_ns) as f64 * 1e-6;
    eprintln!("IMU loss reported {delay_ms:.1} ms after the last sample (3 periods: 15 ms)");
    // Three periods, plus waking the thread on a shared machine.
    assert!(delay_ms >= 15.0, "loss reported early, after {delay_ms} ms");
    assert!(delay_ms < 15.0 + 10.0, "loss reported after {delay_ms} ms");
    assert!(flowing_again, "no solution after the IMU returned");
    // The status said so too.
    assert!(lost_status, "no status with IMU_LOST");
}
