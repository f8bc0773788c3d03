//! `navd-echo` as a real process against publishers in the test: its CSV holds every solution
//! published, bit for bit, in the format `navd-replay --out-format solution` writes, with each
//! waiting mode; a signal flushes everything received; silence makes it fail; a stopped echo
//! never holds up the publisher.

mod ipc_common;

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use ipc_common::child::Guard;
use ipc_common::{solution, status};
use navd::formats::solution::{parse_solutions, read_solutions, same_bits};
use navd::ipc::abi::NavSolution;
use navd::ipc::{IpcSettings, NavdNode, SolutionPublisher, StatusPublisher};

fn echo() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_navd-echo"));
    c.stdout(Stdio::piped()).stderr(Stdio::piped());
    c
}

/// A running navd-echo whose output is read from the start (a full pipe would stop it),
/// killed if the test fails before it ends.
struct Running {
    pid: i32,
    done: std::sync::mpsc::Receiver<Output>,
    finished: bool,
}

impl Drop for Running {
    fn drop(&mut self) {
        // Not reaped yet while the waiting thread has not sent the output: the pid is ours.
        if !self.finished && self.done.try_recv().is_err() {
            // SAFETY: kill(2) on our own child's pid.
            unsafe { libc::kill(self.pid, libc::SIGKILL) };
        }
    }
}

fn spawn(cmd: &mut Command) -> Running {
    let child = cmd.spawn().unwrap();
    let pid = child.id() as i32;
    let (tx, done) = std::sync::mpsc::channel();
    std::thread::spawn(move || tx.send(child.wait_with_output().unwrap()));
    Running {
        pid,
        done,
        finished: false,
    }
}

impl Running {
    fn signal(&self, sig: i32) {
        // SAFETY: kill(2) on our own child's pid.
        assert_eq!(unsafe { libc::kill(self.pid, sig) }, 0);
    }

    /// Waits for the exit at most `limit`; kills it then, so that a hang fails the test.
    fn finish(mut self, limit: Duration) -> Output {
        match self.done.recv_timeout(limit) {
            Ok(out) => {
                self.finished = true;
                out
            }
            Err(_) => {
                self.signal(libc::SIGKILL);
                let out = self.done.recv().unwrap();
                self.finished = true;
                panic!(
                    "navd-echo still running after {limit:?}; stderr:\n{}",
                    String::from_utf8_lossy(&out.stderr)
                );
            }
        }
    }
}

/// Waits until `n()` reaches `want` (the echo has subscribed).
fn wait_for(want: usize, n: impl Fn() -> usize) {
    let start = Instant::now();
    while n() < want {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "no subscriber after 10 s"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn assert_same(got: &[NavSolution], expected: impl IntoIterator<Item = NavSolution>) {
    let expected: Vec<_> = expected.into_iter().collect();
    assert_eq!(got.len(), expected.len());
    for (g, e) in got.iter().zip(&expected) {
        assert!(same_bits(g, e), "seq {}: {g:?}\n!= {e:?}", e.seq);
    }
}

/// Settings with room for every solution of a test in the subscriber's buffer, in a file that
/// both the test and navd-echo read.
fn roomy_settings(dir: &Path, test: &str) -> (IpcSettings, std::path::PathBuf) {
    let f = dir.join("navd.toml");
    let text = format!(
        "[ipc]\nprefix = \"{}\"\n[ipc.solution]\nsubscriber_buffer = 4096\nhistory = 1\n\
         max_publishers = 2\nmax_subscribers = 16\nmax_nodes = 20\noverflow = \"discard_oldest\"\n",
        ipc_common::prefix(test)
    );
    std::fs::write(&f, text).unwrap();
    (IpcSettings::from_toml_file(&f).unwrap(), f)
}

#[test]
fn the_csv_holds_every_solution_bit_for_bit_and_lines_are_decoded() {
    let n = 1000;
    let dir = tempfile::tempdir().unwrap();
    let (s, config) = roomy_settings(dir.path(), "echo-csv");
    let node = NavdNode::new(&s, "navd").unwrap();
    let sol = SolutionPublisher::new(&node).unwrap();
    let st = StatusPublisher::new(&node).unwrap();
    let csv = dir.path().join("echo.csv");
    let start = Instant::now();
    let child = spawn(
        echo()
            .arg("--ipc-config")
            .arg(&config)
            .arg("--csv")
            .arg(&csv)
            .args(["--count", &n.to_string(), "--status", "--wait", "block"]),
    );
    wait_for(1, || sol.subscriber_count());
    wait_for(1, || st.subscriber_count());
    st.publish(&status(1)).unwrap();
    for k in 0..n {
        assert_eq!(sol.publish(&solution(k)).unwrap(), 1);
    }
    let out = child.finish(Duration::from_secs(20));
    let elapsed = start.elapsed();
    let stdout = String::from_utf8(out.stdout).unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("1000 solutions (0 missed)"), "{stderr}");
    assert_same(&read_solutions(&csv).unwrap(), (0..n).map(solution));

    // Human-readable lines: at most 10 per second (and the last one at exit).
    let lines: Vec<_> = stdout.lines().filter(|l| l.starts_with('#')).collect();
    assert!(!lines.is_empty());
    assert!(
        lines.len() as f64 <= 2.0 + 10.0 * elapsed.as_secs_f64(),
        "{} lines in {elapsed:?}",
        lines.len()
    );
    let last = lines.last().unwrap();
    assert!(last.starts_with("#999 "), "{last}");
    // 0.5 + 999e-9 rad in degrees; ALIGNED | GNSS_AIDED; phase 3; t_publish - t_arrival = 100 ns.
    let lat_deg = (0.5 + 999.0 * 1e-9) * 180.0 / std::f64::consts::PI;
    assert!(last.contains(&format!("lat {lat_deg:.8} ")), "{last}");
    assert!(last.contains(" aligned|gnss_aided running "), "{last}");
    assert!(last.contains("arrival->publish 0.1 us"), "{last}");
    // The status: health 0b10111, phase 3, 21 states.
    let status_line = stdout
        .lines()
        .find(|l| l.starts_with("status #1 "))
        .unwrap_or_else(|| panic!("no status line in\n{stdout}"));
    assert!(
        status_line.contains("health imu_ok|gnss_ok|aligned|degraded  running (21 states)"),
        "{status_line}"
    );
    eprintln!("{last}\n{status_line}");
}

#[test]
fn the_csv_on_stdout_with_polling_is_the_solution_format() {
    let n = 300;
    let dir = tempfile::tempdir().unwrap();
    let (mut s, config) = roomy_settings(dir.path(), "echo-stdout-file");
    // --prefix overrides the file's prefix.
    s.prefix = ipc_common::prefix("echo-stdout");
    let node = NavdNode::new(&s, "navd").unwrap();
    let sol = SolutionPublisher::new(&node).unwrap();
    let child = spawn(
        echo()
            .arg("--ipc-config")
            .arg(&config)
            .args(["--prefix", &s.prefix, "--csv", "-"])
            .args(["--count", &n.to_string(), "--wait", "spin"]),
    );
    wait_for(1, || sol.subscriber_count());
    for k in 0..n {
        assert_eq!(sol.publish(&solution(k)).unwrap(), 1);
    }
    let out = child.finish(Duration::from_secs(20));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_same(
        &parse_solutions(&text, "stdout").unwrap(),
        (0..n).map(solution),
    );
}

#[test]
fn sigterm_flushes_every_solution_received() {
    let n = 500;
    let dir = tempfile::tempdir().unwrap();
    let (s, config) = roomy_settings(dir.path(), "echo-sigterm");
    let node = NavdNode::new(&s, "navd").unwrap();
    let sol = SolutionPublisher::new(&node).unwrap();
    let csv = dir.path().join("echo.csv");
    let child = spawn(
        echo()
            .arg("--ipc-config")
            .arg(&config)
            .arg("--csv")
            .arg(&csv)
            .args(["--wait", "hybrid", "--quiet"]),
    );
    wait_for(1, || sol.subscriber_count());
    for k in 0..n {
        // Delivered into the echo's buffer (4096) when publish returns.
        assert_eq!(sol.publish(&solution(k)).unwrap(), 1);
    }
    child.signal(libc::SIGTERM);
    let out = child.finish(Duration::from_secs(10));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("stopped by a signal"), "{stderr}");
    assert!(out.stdout.is_empty());
    assert_same(&read_solutions(&csv).unwrap(), (0..n).map(solution));
}

#[test]
fn nothing_arriving_within_the_timeout_fails() {
    let s = ipc_common::settings("echo-timeout");
    let start = Instant::now();
    let child = spawn(echo().args(["--prefix", &s.prefix, "--timeout", "0.3"]));
    let out = child.finish(Duration::from_secs(10));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("nothing arrived for 0.3 s"), "{stderr}");
    assert!(start.elapsed() >= Duration::from_millis(300));
}

/// The state letter of /proc/<pid>/stat (`T` when stopped).
fn proc_state(pid: i32) -> char {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    // "pid (comm) S ...": the state follows the last ')'.
    stat[stat.rfind(')').unwrap() + 2..].chars().next().unwrap()
}

#[test]
fn a_stopped_echo_never_holds_up_the_publisher() {
    let n = 5000;
    let s = ipc_common::settings("echo-stopped");
    let buffer = s.solution.subscriber_buffer as u64;
    let node = NavdNode::new(&s, "navd").unwrap();
    let sol = SolutionPublisher::new(&node).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("echo.csv");
    let child = spawn(
        echo()
            .args(["--prefix", &s.prefix, "--quiet", "--csv"])
            .arg(&csv),
    );
    wait_for(1, || sol.subscriber_count());
    child.signal(libc::SIGSTOP);
    let start = Instant::now();
    while proc_state(child.pid) != 'T' {
        assert!(start.elapsed() < Duration::from_secs(5), "not stopped");
        std::thread::sleep(Duration::from_millis(2));
    }
    // Every send goes through with the subscriber asleep (a blocking publisher would hang).
    for k in 0..n {
        assert_eq!(sol.publish(&solution(k)).unwrap(), 1);
    }
    child.signal(libc::SIGCONT);
    child.signal(libc::SIGTERM);
    let out = child.finish(Duration::from_secs(10));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Discard-oldest overflow: the echo got the newest `buffer` solutions.
    assert_same(
        &read_solutions(&csv).unwrap(),
        (n - buffer..n).map(solution),
    );
}

#[test]
fn a_closed_stdout_ends_the_echo_quietly() {
    // `navd-echo --csv - | head`: the reader goes away; the echo ends with status 0.
    let s = ipc_common::settings("echo-pipe");
    let node = NavdNode::new(&s, "navd").unwrap();
    let sol = SolutionPublisher::new(&node).unwrap();
    let mut child = Guard::new(
        echo()
            .args(["--prefix", &s.prefix, "--csv", "-"])
            .spawn()
            .unwrap(),
    );
    drop(child.get().stdout.take());
    wait_for(1, || sol.subscriber_count());
    // A dozen rows fill the writer's buffer (8 KiB); its first write to the closed pipe ends it.
    let start = Instant::now();
    let mut k = 0;
    while child.get().try_wait().unwrap().is_none() {
        assert!(start.elapsed() < Duration::from_secs(10), "still running");
        sol.publish(&solution(k % 40)).unwrap();
        k += 1;
        std::thread::sleep(Duration::from_millis(1));
    }
    let out = child.take().wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("ERROR"), "{stderr}");
}
