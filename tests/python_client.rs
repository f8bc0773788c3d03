//! The Python client (`tools/python/navd_client.py`, official iceoryx2 bindings): its ctypes
//! structures have the layout the Rust compiler gives the messages (an independent
//! cross-check: ctypes applies the C rules by itself), and it receives what a Rust publisher
//! sends, value for value, opening the services with the same settings whichever side
//! creates them.
//!
//! And against the real `navd` (its built-in simulator): the solutions of a running daemon.
//!
//! Skipped, with a message, when `python3` or its `iceoryx2` package is missing (`.ci/run`
//! installs the pinned version).

mod daemon_common;
mod ipc_common;

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::prelude::{MessagingPattern, ServiceName, ipc};
use iceoryx2::service::Service;
use ipc_common::child::Guard;
use ipc_common::layout::rust_layouts;
use ipc_common::{solution, status};
use navd::formats::solution::{parse_solutions, same_bits};
use navd::ipc::{IpcSettings, NavdNode, SolutionPublisher, StatusPublisher, Topic};

/// The iceoryx2 version of the Python bindings that pairs with the Rust crate (Cargo.lock).
const PY_ICEORYX2: &str = "0.10.0";

fn script() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tools/python/navd_client.py")
}

/// True when python3 and its iceoryx2 package are there (else prints why the test is skipped).
fn python_ready(test: &str) -> bool {
    let probe = Command::new("python3")
        .args([
            "-c",
            "import importlib.metadata as m, iceoryx2; print(m.version('iceoryx2'))",
        ])
        .output();
    match probe {
        Err(e) => {
            eprintln!("SKIPPED {test}: python3 cannot be run ({e})");
            false
        }
        Ok(out) if !out.status.success() => {
            eprintln!(
                "SKIPPED {test}: the iceoryx2 Python package is missing \
                 (python3 -m pip install iceoryx2=={PY_ICEORYX2}): {}",
                String::from_utf8_lossy(&out.stderr).trim()
            );
            false
        }
        Ok(out) => {
            let v = String::from_utf8_lossy(&out.stdout).trim().to_owned();
            assert_eq!(
                v, PY_ICEORYX2,
                "the iceoryx2 Python package must be the version of the Rust crate"
            );
            true
        }
    }
}

fn python() -> Command {
    let mut c = Command::new("python3");
    c.arg(script())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

#[test]
fn ctypes_layouts_equal_the_rust_layouts() {
    if !python_ready("ctypes_layouts_equal_the_rust_layouts") {
        return;
    }
    let out = python().arg("--layout").output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let py: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let py = py.as_object().unwrap();
    let rust = rust_layouts();
    assert_eq!(py.len(), rust.len(), "the same messages");
    for l in &rust {
        let p = &py[l.name];
        assert_eq!(p["type_name"], l.type_name, "{}", l.name);
        assert_eq!(p["size"], l.size, "{}: size", l.name);
        assert_eq!(p["align"], l.align, "{}: alignment", l.name);
        let fields = p["fields"].as_array().unwrap();
        assert_eq!(fields.len(), l.fields.len(), "{}: field count", l.name);
        for (pf, rf) in fields.iter().zip(&l.fields) {
            assert_eq!(pf[0], rf.name, "{}: field order", l.name);
            assert_eq!(pf[1], rf.offset, "{}.{}: offset", l.name, rf.name);
            assert_eq!(pf[2], rf.size, "{}.{}: size", l.name, rf.name);
        }
    }
}

/// Runs the client to completion (at most `limit`), reading its output meanwhile.
fn finish(child: Guard, limit: Duration) -> Output {
    let child = child.take();
    let pid = child.id() as i32;
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || tx.send(child.wait_with_output().unwrap()));
    rx.recv_timeout(limit).unwrap_or_else(|_| {
        // SAFETY: kill(2) on our own child's pid.
        unsafe { libc::kill(pid, libc::SIGKILL) };
        let out = rx.recv().unwrap();
        panic!(
            "navd_client.py still running after {limit:?}:\n{}",
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

/// Waits until `ok()`; fails with the client's stderr if it exits first or after 20 s.
fn wait_until(what: &str, child: &mut Guard, ok: impl Fn() -> bool) {
    let child = child.get();
    let start = Instant::now();
    while !ok() {
        let exited = child.try_wait().unwrap();
        if exited.is_some() || start.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                std::io::Read::read_to_string(&mut e, &mut err).unwrap();
            }
            panic!("no {what} (client exit: {exited:?}); the client said:\n{err}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The Python client subscribes (creating the services when `python_first`), a Rust
/// publisher sends `n` solutions and a status, and the client's CSV holds them exactly.
fn receive_case(test: &str, python_first: bool) {
    let n = 40; // within the default buffer (64): none can be lost
    let s = ipc_common::settings(test);
    let mut cmd = python();
    cmd.args(["--prefix", &s.prefix, "--csv", "--status"])
        .args(["--count", &n.to_string()]);
    let config = s.iceoryx2_config().unwrap();
    let exists = |topic: Topic, pattern| {
        let name = ServiceName::new(&s.service_name(topic)).unwrap();
        ipc::Service::does_exist(&name, &config, pattern).unwrap()
    };
    let (mut child, node) = if python_first {
        let mut child = Guard::new(cmd.spawn().unwrap());
        for topic in [Topic::Solution, Topic::Status] {
            wait_until("services", &mut child, || {
                exists(topic, MessagingPattern::PublishSubscribe)
                    && exists(topic, MessagingPattern::Event)
            });
        }
        (child, NavdNode::new(&s, "navd").unwrap())
    } else {
        let node = NavdNode::new(&s, "navd").unwrap();
        (Guard::new(cmd.spawn().unwrap()), node)
    };
    // Opening what the other side created succeeds only with identical settings.
    let sol = SolutionPublisher::new(&node).unwrap();
    let st = StatusPublisher::new(&node).unwrap();
    wait_until("Python subscriber", &mut child, || {
        sol.subscriber_count() >= 1 && st.subscriber_count() >= 1
    });
    st.publish(&status(3)).unwrap();
    for k in 0..n {
        assert_eq!(sol.publish(&solution(k)).unwrap(), 1);
    }
    let out = finish(child, Duration::from_secs(30));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let text = String::from_utf8(out.stdout).unwrap();
    let got = parse_solutions(&text, "navd_client.py stdout").unwrap();
    assert_eq!(got.len(), n as usize, "{stderr}");
    for (k, g) in got.iter().enumerate() {
        let e = solution(k as u64);
        assert!(same_bits(g, &e), "seq {k}: {g:?}\n!= {e:?}");
    }
    // The status, decoded in Python: health 0b10111, phase 3.
    let line = stderr
        .lines()
        .find(|l| l.starts_with("status #3 "))
        .unwrap_or_else(|| panic!("no status line in {stderr}"));
    assert!(
        line.contains(" health imu_ok|gnss_ok|aligned|degraded running "),
        "{line}"
    );
    assert!(line.contains(" lost 53 "), "{line}");
    // The last fields of the layout (NavStatus_v3): what the alignment waits for, what it
    // knows, the noise scale.
    assert!(
        line.ends_with(
            " waiting for gnss_fix|heading known position|velocity|attitude \
             noise 1.00 4.50 nan 0.75"
        ),
        "{line}"
    );
}

#[test]
fn the_client_receives_what_rust_publishes() {
    if python_ready("the_client_receives_what_rust_publishes") {
        receive_case("py-rust-first", false);
    }
}

#[test]
fn rust_opens_the_services_the_python_client_created() {
    if python_ready("rust_opens_the_services_the_python_client_created") {
        receive_case("py-python-first", true);
    }
}

#[test]
fn the_client_times_out_when_nothing_comes() {
    if !python_ready("the_client_times_out_when_nothing_comes") {
        return;
    }
    let s = IpcSettings::with_prefix(ipc_common::prefix("py-timeout"));
    let out = finish(
        Guard::new(
            python()
                .args(["--prefix", &s.prefix, "--timeout", "0.3"])
                .spawn()
                .unwrap(),
        ),
        Duration::from_secs(20),
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nothing arrived for 0.3 s"));
}

#[test]
fn sigint_and_sigterm_end_the_client_with_everything_received() {
    if !python_ready("sigint_and_sigterm_end_the_client_with_everything_received") {
        return;
    }
    for (i, sig) in [libc::SIGINT, libc::SIGTERM].into_iter().enumerate() {
        let s = ipc_common::settings(&format!("py-signal-{i}"));
        let node = NavdNode::new(&s, "navd").unwrap();
        let sol = SolutionPublisher::new(&node).unwrap();
        let mut child = Guard::new(
            python()
                .args(["--prefix", &s.prefix, "--csv"])
                .spawn()
                .unwrap(),
        );
        wait_until("Python subscriber", &mut child, || {
            sol.subscriber_count() >= 1
        });
        for k in 0..5 {
            // In the client's buffer when publish returns.
            assert_eq!(sol.publish(&solution(k)).unwrap(), 1);
        }
        // SAFETY: kill(2) on our own child's pid.
        assert_eq!(unsafe { libc::kill(child.get().id() as i32, sig) }, 0);
        let out = finish(child, Duration::from_secs(20));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "signal {sig}: {stderr}");
        assert!(stderr.contains("5 solutions from"), "{stderr}");
        let got = parse_solutions(&String::from_utf8(out.stdout).unwrap(), "stdout").unwrap();
        assert_eq!(got.len(), 5);
        assert!(got.iter().zip(0..).all(|(g, k)| same_bits(g, &solution(k))));
    }
}

#[test]
fn the_client_receives_a_running_navds_solutions() {
    if !python_ready("the_client_receives_a_running_navds_solutions") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let prefix = daemon_common::unique_prefix("py-navd");
    let config = format!("[ipc]\nprefix = \"{prefix}\"\n[daemon]\nimu_silence_periods = 20\n");
    let navd = daemon_common::Navd::start(dir.path(), &config, &[]);
    let n = 100;
    let mut cmd = python();
    cmd.args(["--prefix", &prefix, "--csv", "--timeout", "20"])
        .args(["--count", &n.to_string()]);
    let out = finish(Guard::new(cmd.spawn().unwrap()), Duration::from_secs(40));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}\nnavd:\n{}", navd.log_text());
    let text = String::from_utf8(out.stdout).unwrap();
    let got = parse_solutions(&text, "navd_client.py stdout").unwrap();
    assert_eq!(got.len(), n, "{stderr}");
    // Consecutive solutions of the 200 Hz simulator, stamped by navd as they went out, and
    // (once aligned) at the scenario's start (drive15: 30.5 N, 114.3 E, 25 m).
    for w in got.windows(2) {
        assert_eq!(w[1].seq, w[0].seq + 1);
        let dt = (w[1].t_imu_ns - w[0].t_imu_ns) as f64 * 1e-9;
        assert!((dt - 0.005).abs() < 1e-6, "{dt}");
        assert!(w[1].t_publish_ns >= w[1].t_arrival_ns);
    }
    use navd::ipc::abi::{solution_flags, solution_valid};
    for g in &got {
        assert_eq!(g.layout_version, navd::ipc::abi::SOLUTION_LAYOUT_VERSION);
        // Before the alignment the solution is flagged ALIGNING|INVALID and holds what is
        // known: the position of the first fix (its bit in `valid`), never a zero for an
        // unknown; the heading is not known.
        if g.flags & solution_flags::INVALID != 0 {
            assert_ne!(g.valid & solution_valid::HEADING, solution_valid::HEADING);
            assert!(g.euler_rad[2].is_nan() && g.q_b_n.iter().all(|x| x.is_nan()));
            if g.valid & solution_valid::POSITION == 0 {
                assert!(g.lat_rad.is_nan() && g.h_m.is_nan(), "{g:?}");
                continue;
            }
        } else {
            assert_eq!(g.valid, solution_valid::ALL);
        }
        assert!(
            (g.lat_rad.to_degrees() - 30.5).abs() < 1e-3,
            "{}",
            g.lat_rad
        );
        assert!(
            (g.lon_rad.to_degrees() - 114.3).abs() < 1e-3,
            "{}",
            g.lon_rad
        );
        assert!((g.h_m - 25.0).abs() < 50.0, "{}", g.h_m);
    }
}
