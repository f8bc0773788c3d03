//! Fault injection with real processes around a running navd (its built-in simulator at
//! 200 Hz, or an iceoryx2 IMU driver): consumers (`navd-echo --csv`) killed or stopped never
//! hold navd or the other consumers up; navd killed with SIGKILL and started again is found by
//! the consumers that kept running, after it cleaned up what the dead process left; an IMU
//! driver killed with SIGKILL is reported lost within three periods (solutions, status,
//! systemd's watchdog) and navd recovers by itself when a driver returns.

mod daemon_common;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use daemon_common::{Navd, unique_prefix};
use navd::formats::solution::read_solutions;
use navd::ipc::abi::NavSolution;

fn echo(dir: &Path, prefix: &str, name: &str) -> Child {
    Command::new(env!("CARGO_BIN_EXE_navd-echo"))
        .args(["--prefix", prefix, "-q", "--csv"])
        .arg(dir.join(name))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: kill(2) on our own child's pid.
    assert_eq!(unsafe { libc::kill(child.id() as i32, sig) }, 0);
}

/// Stops an echo with SIGTERM (it flushes its CSV) and reads what it received.
fn finish(mut child: Child, dir: &Path, name: &str) -> Vec<NavSolution> {
    signal(&child, libc::SIGTERM);
    let st = child.wait().unwrap();
    assert!(st.success(), "{name}: {st:?}");
    read_solutions(dir.join(name)).unwrap()
}

/// Waits until the CSV `name` holds at least `n` rows (navd-echo flushes as it goes).
fn wait_rows(dir: &Path, name: &str, n: usize, navd: &Navd) {
    let start = Instant::now();
    loop {
        let rows = std::fs::read_to_string(dir.join(name))
            .map(|t| t.lines().count().saturating_sub(1))
            .unwrap_or(0);
        if rows >= n {
            return;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "{name}: {rows} rows\n{}",
            navd.log_text()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn gaps(s: &[NavSolution]) -> usize {
    s.windows(2).filter(|w| w[1].seq != w[0].seq + 1).count()
}

fn config(prefix: &str) -> String {
    // Generous silence limit: a loaded test machine must not flag the simulator as lost.
    format!("[ipc]\nprefix = \"{prefix}\"\n[daemon]\nimu_silence_periods = 20\n")
}

#[test]
fn killed_and_stalled_consumers_never_hold_navd_or_the_others_up() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let prefix = unique_prefix("consumers");
    let mut navd = Navd::start(d, &config(&prefix), &[]);
    let steady = echo(d, &prefix, "steady.csv");
    let killed = echo(d, &prefix, "killed.csv");
    let stalled = echo(d, &prefix, "stalled.csv");
    wait_rows(d, "steady.csv", 200, &navd);
    wait_rows(d, "killed.csv", 1, &navd);
    wait_rows(d, "stalled.csv", 1, &navd);
    let mut killed = killed;
    signal(&killed, libc::SIGKILL);
    killed.wait().unwrap();
    signal(&stalled, libc::SIGSTOP);
    // Two seconds: 400 solutions, far beyond the stalled consumer's 64-sample buffer.
    std::thread::sleep(Duration::from_secs(2));
    signal(&stalled, libc::SIGCONT);
    std::thread::sleep(Duration::from_millis(500));
    let steady = finish(steady, d, "steady.csv");
    let stalled = finish(stalled, d, "stalled.csv");
    navd.signal(libc::SIGTERM);
    let exit = navd
        .wait(Duration::from_secs(3))
        .expect("navd still running");
    assert!(exit.success(), "{exit:?}\n{}", navd.log_text());

    // The steady consumer saw every solution, at the IMU rate, across both faults.
    assert!(steady.len() > 600, "{}", steady.len());
    assert_eq!(gaps(&steady), 0, "the steady consumer missed solutions");
    let span_s = (steady.last().unwrap().t_imu_ns - steady[0].t_imu_ns) as f64 * 1e-9;
    let rate = (steady.len() - 1) as f64 / span_s;
    assert!((rate - 200.0).abs() < 1.0, "{rate} Hz");
    // The stalled one lost what did not fit its buffer, and resumed with the newest.
    assert!(gaps(&stalled) >= 1, "the stalled consumer lost nothing?");
    let last = stalled.last().unwrap().seq;
    assert!(
        last + 150 > steady.last().unwrap().seq,
        "the stalled consumer did not resume"
    );
}

#[test]
fn navd_killed_and_restarted_is_found_again_by_running_consumers() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let prefix = unique_prefix("restart");
    let mut first = Navd::start(d, &config(&prefix), &[]);
    let consumer = echo(d, &prefix, "consumer.csv");
    wait_rows(d, "consumer.csv", 200, &first);
    first.child.kill().unwrap(); // SIGKILL: no clean-up of its own
    first.child.wait().unwrap();
    let before = read_solutions(d.join("consumer.csv")).unwrap().len();
    // The second daemon logs to its own file.
    let d2 = d.join("second");
    std::fs::create_dir(&d2).unwrap();
    let mut second = Navd::start(&d2, &config(&prefix), &[]);
    let start = Instant::now();
    loop {
        let rows = read_solutions(d.join("consumer.csv"))
            .map(|s| s.len())
            .unwrap_or(0);
        if rows >= before + 200 {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the consumer got nothing from the restarted navd:\n{}",
            second.log_text()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let got = finish(consumer, d, "consumer.csv");
    second.signal(libc::SIGTERM);
    assert!(second.wait(Duration::from_secs(3)).unwrap().success());
    // The restarted daemon removed what the killed one left behind.
    let log = second.log_text();
    assert!(log.contains("removed the stale resources of dead"), "{log}");
    // The consumer's stream: the first daemon's sequence, then the second's from 0.
    let restart = got
        .windows(2)
        .position(|w| w[1].seq < w[0].seq)
        .expect("no restart in the stream");
    assert_eq!(got[restart + 1].seq, 0, "the new daemon's first solution");
    assert_eq!(gaps(&got[..=restart]), 0);
    assert_eq!(gaps(&got[restart + 1..]), 0);
}

#[test]
fn a_killed_imu_driver_is_reported_lost_and_navd_recovers_when_it_returns() {
    use navd::ipc::abi::{health_flags, solution_flags};
    use navd::ipc::{SolutionClient, StatusClient};
    use std::os::unix::net::UnixDatagram;

    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let prefix = unique_prefix("driver-kill");
    let ipc = daemon_common::settings(&prefix);
    let sock_path = d.join("notify.sock");
    let notes = daemon_common::listen(UnixDatagram::bind(&sock_path).unwrap());
    let mut sol = SolutionClient::new(&ipc).unwrap();
    let mut status = StatusClient::new(&ipc).unwrap();
    let config = format!(
        "[ipc]\nprefix = \"{prefix}\"\n[daemon]\nstatus_period_s = 0.2\n\
         [imu]\nsource = \"iceoryx2\"\n{}",
        daemon_common::DRIVE_IMU_KEYS
    );
    let mut navd = Navd::start(
        d,
        &config,
        &[
            ("NOTIFY_SOCKET", sock_path.to_str().unwrap()),
            ("WATCHDOG_USEC", "200000"),
        ],
    );
    let driver = || {
        Command::new(env!("CARGO_BIN_EXE_navd-imu-publish"))
            .args(["--prefix", &prefix, "--rate-hz", "200", "--duration", "60"])
            .args(["--wait-subscribers", "1"])
            .stderr(Stdio::null())
            .spawn()
            .unwrap()
    };
    // Reads solutions and status for `dur`; returns (solutions, any status with IMU_LOST).
    let mut read_for = |dur: Duration| {
        let end = Instant::now() + dur;
        let mut got = Vec::new();
        let mut lost_status = false;
        while Instant::now() < end {
            if let Some(s) = sol.next(Duration::from_millis(10)).unwrap() {
                got.push(s);
            }
            while let Some(s) = status.next(Duration::ZERO).unwrap() {
                lost_status |= s.health & health_flags::IMU_LOST != 0;
            }
        }
        (got, lost_status)
    };
    let mut first = driver();
    let (running, _) = read_for(Duration::from_secs(2));
    assert!(
        running.len() > 200,
        "{}\n{}",
        running.len(),
        navd.log_text()
    );
    let killed_at = Instant::now();
    first.kill().unwrap(); // SIGKILL
    first.wait().unwrap();
    let (silent, lost_status) = read_for(Duration::from_secs(1));
    let t_back = Instant::now();
    let mut second = driver();
    let (back, _) = read_for(Duration::from_secs(2));
    second.kill().unwrap();
    second.wait().unwrap();
    navd.signal(libc::SIGTERM);
    assert!(navd.wait(Duration::from_secs(3)).unwrap().success());

    // Lost within three periods (15 ms) of the last sample, plus waking on a shared machine.
    let last_sample = running
        .iter()
        .chain(&silent)
        .filter(|s| s.flags & solution_flags::IMU_LOST == 0)
        .map(|s| s.t_arrival_ns)
        .max()
        .unwrap();
    let lost = silent
        .iter()
        .chain(&running)
        .find(|s| s.flags & solution_flags::IMU_LOST != 0 && s.t_publish_ns > last_sample)
        .expect("no solution flagged IMU_LOST after the driver died");
    assert!(lost.flags & solution_flags::INVALID != 0);
    let delay_ms = (lost.t_publish_ns - last_sample) as f64 * 1e-6;
    assert!((15.0..25.0).contains(&delay_ms), "lost after {delay_ms} ms");
    assert!(lost_status, "no status with IMU_LOST");
    // Recovered by itself: valid solutions from the new driver, in sequence.
    let fresh: Vec<_> = back
        .iter()
        .filter(|s| s.flags & solution_flags::IMU_LOST == 0)
        .collect();
    assert!(
        fresh.len() > 200,
        "{} solutions after the driver returned",
        fresh.len()
    );
    let all: Vec<_> = running.iter().chain(&silent).chain(&back).collect();
    assert!(
        all.windows(2).all(|w| w[1].seq == w[0].seq + 1),
        "a gap in seq"
    );
    // The watchdog: fed before, not while the IMU was lost, fed again after.
    let wd: Vec<Instant> = daemon_common::states(&notes)
        .into_iter()
        .filter(|(_, s)| s == "WATCHDOG=1")
        .map(|(t, _)| t)
        .collect();
    assert!(wd.iter().any(|t| *t < killed_at));
    let quiet_from = killed_at + Duration::from_millis(150);
    assert!(
        !wd.iter().any(|t| *t > quiet_from && *t < t_back),
        "watchdog fed while the IMU was lost"
    );
    assert!(wd.iter().any(|t| *t > t_back + Duration::from_millis(500)));
}

/// Truth positions of a `navd-sim` run: (t, lat_rad, lon_rad).
fn truth(dir: &Path) -> Vec<(f64, f64, f64)> {
    std::fs::read_to_string(dir.join("truth.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').take(3).map(|x| x.parse().unwrap()).collect();
            (v[0], v[1].to_radians(), v[2].to_radians())
        })
        .collect()
}

/// Horizontal distance (m) of a solution from the truth at its time.
fn horizontal_error(truth: &[(f64, f64, f64)], s: &NavSolution) -> f64 {
    let t = s.t_imu_ns as f64 * 1e-9;
    let k = truth
        .partition_point(|r| r.0 < t - 1e-6)
        .min(truth.len() - 1);
    let (_, lat, lon) = truth[k];
    let r = navd::earth::wgs84::A;
    let dn = (s.lat_rad - lat) * r;
    let de = (s.lon_rad - lon) * r * lat.cos();
    dn.hypot(de)
}

#[test]
fn a_gnss_outage_is_coasted_through_and_outliers_are_rejected() {
    use navd::ipc::abi::solution_flags::{COASTING, GNSS_AIDED};
    use navd::ipc::{SolutionClient, StatusClient};

    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 15 s at rest, away to 10 m/s, a straight, a right turn and a long straight; no GNSS
    // from 60 s to 120 s.
    daemon_common::simulate_drive(
        d,
        "[[segment]]\nkind = \"static\"\nduration_s = 15.0\n\
         [[segment]]\nkind = \"accelerate\"\nduration_s = 5.0\nspeed_mps = 10.0\n\
         [[segment]]\nkind = \"hold\"\nduration_s = 30.0\n\
         [[segment]]\nkind = \"turn\"\nduration_s = 10.0\nangle_deg = 90.0\n\
         [[segment]]\nkind = \"hold\"\nduration_s = 75.0\n\
         [[gnss.outage]]\nstart_s = 60.0\nend_s = 120.0\n",
    );
    // Outliers in 5 % of the fixes before the outage: 50 m and 1 km north, alternately.
    let gnss = std::fs::read_to_string(d.join("gnss.csv")).unwrap();
    let mut lines: Vec<String> = gnss.lines().map(str::to_owned).collect();
    let mut outliers = 0;
    for (j, line) in lines.iter_mut().enumerate().skip(1) {
        let mut v: Vec<String> = line.split(',').map(str::to_owned).collect();
        let t: f64 = v[0].parse().unwrap();
        if j % 20 == 7 && (25.0..60.0).contains(&t) {
            let jump_m = if outliers % 2 == 0 { 50.0 } else { 1000.0 };
            let lat: f64 = v[2].parse().unwrap();
            v[2] = format!("{}", lat + (jump_m / navd::earth::wgs84::A).to_degrees());
            *line = v.join(",");
            outliers += 1;
        }
    }
    assert!(outliers >= 2);
    std::fs::write(d.join("gnss.csv"), lines.join("\n") + "\n").unwrap();

    let prefix = unique_prefix("outage");
    let ipc = daemon_common::settings(&prefix);
    let mut sol = SolutionClient::new(&ipc).unwrap();
    let mut status = StatusClient::new(&ipc).unwrap();
    let config = format!(
        "[ipc]\nprefix = \"{prefix}\"\n[daemon]\nimu_silence_periods = 100\n\
         [filter]\napply_delay_s = 0.25\n[nhc]\nenabled = true\n\
         [gnss]\nsource = \"replay\"\nlever_arm_m = [0.5, 0.0, -1.2]\n\
         [gnss.replay]\nfile = \"{}\"\n\
         [imu]\nsource = \"replay\"\n{}[imu.replay]\nfile = \"{}\"\nspeed = 10.0\n",
        d.join("gnss.csv").display(),
        daemon_common::DRIVE_IMU_KEYS,
        d.join("imu_increments.txt").display()
    );
    let mut navd = Navd::start(d, &config, &[]);
    let mut got = Vec::new();
    let mut last_status = None;
    let start = Instant::now();
    loop {
        match sol.next(Duration::from_millis(200)).unwrap() {
            Some(s) => got.push(s),
            None if navd.child.try_wait().unwrap().is_some() => break,
            None => {}
        }
        while let Some(s) = status.next(Duration::ZERO).unwrap() {
            last_status = Some(s);
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{}",
            navd.log_text()
        );
    }
    while let Some(s) = status.next(Duration::from_millis(100)).unwrap() {
        last_status = Some(s);
    }
    assert!(navd.wait(Duration::from_secs(1)).unwrap().success());
    let truth = truth(d);
    let at = |t: f64| {
        got.iter()
            .find(|s| s.t_imu_ns as f64 * 1e-9 >= t)
            .unwrap_or_else(|| panic!("no solution at {t} s"))
    };
    let sigma_h = |s: &NavSolution| s.sigma_pos_n_m[0].hypot(s.sigma_pos_n_m[1]);

    // Every outlier rejected by the gate; the solution kept its normal error meanwhile.
    let st = last_status.expect("a final status");
    assert!(
        st.updates_rejected[0] >= outliers,
        "{:?}",
        st.updates_rejected
    );
    let worst_before = got
        .iter()
        .filter(|s| (25.0..60.0).contains(&(s.t_imu_ns as f64 * 1e-9)))
        .map(|s| horizontal_error(&truth, s))
        .fold(0.0, f64::max);
    assert!(worst_before < 2.0, "{worst_before} m with outliers");
    // During the outage: coasting, not aided, sigmas growing.
    let before = at(59.0);
    assert!(before.flags & GNSS_AIDED != 0);
    for t in [70.0, 90.0, 119.0] {
        let s = at(t);
        assert!(
            s.flags & COASTING != 0 && s.flags & GNSS_AIDED == 0,
            "{t} s: {:#x}",
            s.flags
        );
    }
    assert!(at(119.0).coasting_s > 55.0);
    assert!(
        sigma_h(at(119.0)) > 3.0 * sigma_h(before),
        "{} vs {}",
        sigma_h(at(119.0)),
        sigma_h(before)
    );
    // Re-converged after it.
    let after = at(134.0);
    assert!(after.flags & GNSS_AIDED != 0, "{:#x}", after.flags);
    assert!(
        sigma_h(after) < 1.5 * sigma_h(before),
        "{} vs {}",
        sigma_h(after),
        sigma_h(before)
    );
    let err = horizontal_error(&truth, after);
    assert!(err < 2.0, "{err} m after the outage");
}
