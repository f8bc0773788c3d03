//! Fault injection with real processes around a running navd (its built-in simulator at
//! 200 Hz): consumers (`navd-echo --csv`) killed or stopped never hold navd or the other
//! consumers up, and navd killed with SIGKILL and started again is found by the consumers
//! that kept running, after it cleaned up what the dead process left.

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
    let exit = navd.wait(Duration::from_secs(3)).expect("navd still running");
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
    assert!(last + 150 > steady.last().unwrap().seq, "the stalled consumer did not resume");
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
        let rows = read_solutions(d.join("consumer.csv")).map(|s| s.len()).unwrap_or(0);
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
