//! The real `navd-latency`: both chains (producer -> navd -> consumer and producer ->
//! forwarder -> consumer) as separate processes for 2 s at 1 kHz. It exits 0, its JSON has
//! every sample accounted for (no drops, the count the rate, duration and warm-up give) and
//! ordered percentiles; no latency threshold is asserted (the machine is shared). The IMU
//! and solution buffers hold the whole run (`--buffer 2048`), so that a consumer descheduled
//! for a while on a loaded machine loses nothing: what is checked is that every sample is
//! delivered and measured, not how long a stall the default buffers ride out. A SIGINT in the
//! middle of a run stops every child process. `--cpu-navd-threads` puts each of navd's threads
//! on its CPU (read from `/proc` while the run goes on).

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_navd-latency");

#[test]
fn both_chains_deliver_every_sample_and_report_ordered_percentiles() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("latency.json");
    let png = dir.path().join("latency.png");
    let (rate, duration, warmup) = (1000.0, 2.0, 1.0);
    let out = Command::new(BIN)
        .args(["--rate-hz", "1000", "--duration", "2", "--warmup", "1"])
        .args(["--buffer", "2048"])
        .arg("--json")
        .arg(&json)
        .arg("--plot")
        .arg(&png)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{}\n{stdout}\n{stderr}", out.status);
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["parameters"]["rate_hz"], rate);
    assert_eq!(doc["parameters"]["duration_s"], duration);
    assert_eq!(doc["parameters"]["wait"], "block");
    assert_eq!(doc["parameters"]["buffer"], 2048);
    let want = rate * (duration - warmup);
    for chain in ["navd", "baseline"] {
        let c = &doc[chain];
        let count = c["count"].as_u64().unwrap() as f64;
        assert!(
            (count - want).abs() <= 0.05 * want,
            "{chain}: {count} latencies, expected about {want}\n{stdout}"
        );
        assert_eq!(c["drops"], 0, "{chain}\n{stdout}");
        assert_eq!(c["seq_gaps"], 0, "{chain}\n{stdout}");
        assert_eq!(c["sent"], (rate * duration) as u64, "{chain}");
        let keys = [
            "p50_ns", "p90_ns", "p99_ns", "p999_ns", "p9999_ns", "max_ns",
        ];
        let p: Vec<u64> = keys.iter().map(|k| c[k].as_u64().unwrap()).collect();
        assert!(p[0] > 0, "{chain}: {p:?}");
        assert!(p.windows(2).all(|w| w[0] <= w[1]), "{chain}: {p:?}");
        // The middle process's own work: one measurement per solution it made (navd's from
        // its stop line, the forwarder's from its report), ordered percentiles.
        let own = &c["own_work"];
        assert_eq!(own["count"], c["expected"], "{chain}: {own}");
        let keys = ["p50_ns", "p90_ns", "p99_ns", "p999_ns", "max_ns"];
        let o: Vec<u64> = keys.iter().map(|k| own[k].as_u64().unwrap()).collect();
        assert!(o[0] > 0, "{chain}: {o:?}");
        assert!(o.windows(2).all(|w| w[0] <= w[1]), "{chain}: {o:?}");
    }
    // The comparison is the two chains' numbers combined.
    let n50 = doc["navd"]["p50_ns"].as_i64().unwrap();
    let b50 = doc["baseline"]["p50_ns"].as_i64().unwrap();
    assert_eq!(doc["difference"]["p50_ns"].as_i64().unwrap(), n50 - b50);
    let r = doc["ratio"]["p50"].as_f64().unwrap();
    assert!((r - n50 as f64 / b50 as f64).abs() < 1e-12);
    // The table names both chains; the plot is a PNG.
    for row in ["navd", "baseline", "difference", "ratio"] {
        assert!(
            stdout.lines().any(|l| l.starts_with(row)),
            "no {row} row:\n{stdout}"
        );
    }
    let own_rows = stdout.split("own work per sample").nth(1).unwrap_or("");
    for row in ["navd", "baseline"] {
        assert!(
            own_rows.lines().any(|l| l.starts_with(row)),
            "no own-work {row} row:\n{stdout}"
        );
    }
    let head = std::fs::read(&png).unwrap();
    assert_eq!(&head[..8], b"\x89PNG\r\n\x1a\n");
}

/// Processes whose command line mentions `tag`.
fn processes_with(tag: &str) -> Vec<String> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let cmdline = entry.path().join("cmdline");
        if let Ok(bytes) = std::fs::read(&cmdline) {
            let text = String::from_utf8_lossy(&bytes).replace('\0', " ");
            if text.contains(tag) {
                found.push(format!("{}: {text}", entry.file_name().to_string_lossy()));
            }
        }
    }
    found
}

#[test]
fn sigint_stops_every_child() {
    let mut child = Command::new(BIN)
        .args(["--duration", "30", "--only", "navd"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The run's files and service prefix are named after the orchestrator's pid.
    let tag = format!("navd-latency-{}-", child.id());
    let start = Instant::now();
    while !processes_with(&tag).iter().any(|p| p.contains("producer")) {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the producer never started: {:?}",
            processes_with(&tag)
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "navd-latency exited early"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(processes_with(&tag).iter().any(|p| p.contains("navd.toml")));
    // SAFETY: kill(2) on our own child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let t = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        assert!(
            t.elapsed() < Duration::from_secs(15),
            "no exit after SIGINT"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    assert!(
        !status.success(),
        "an interrupted run must not report success"
    );
    let left = processes_with(&tag);
    assert!(left.is_empty(), "processes left behind: {left:?}");
    // Nor the run's directory (it is kept after a failure, not after a stop request).
    let dirs: Vec<_> = std::fs::read_dir(std::env::temp_dir())
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(&tag))
        .collect();
    assert!(dirs.is_empty(), "run directory left behind: {dirs:?}");
}

/// `(comm, Cpus_allowed_list)` of every thread of process `pid`.
fn threads_of(pid: &str) -> Vec<(String, String)> {
    let mut v = Vec::new();
    for task in std::fs::read_dir(format!("/proc/{pid}/task"))
        .unwrap()
        .flatten()
    {
        let comm = std::fs::read_to_string(task.path().join("comm")).unwrap_or_default();
        let status = std::fs::read_to_string(task.path().join("status")).unwrap_or_default();
        if let Some(cpus) = status
            .lines()
            .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
        {
            v.push((comm.trim().to_owned(), cpus.trim().to_owned()));
        }
    }
    v
}

#[test]
fn cpu_navd_threads_places_each_navd_thread_on_its_cpu() {
    // Two CPUs are enough to tell the placement apart: ingest and mechanization on CPU 0,
    // aiding on CPU 1 (one CPU: everything on 0, still each thread pinned as asked).
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let aiding = if cpus >= 2 { "1" } else { "0" };
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("latency.json");
    let mut child = Command::new(BIN)
        .args([
            "--only",
            "navd",
            "--duration",
            "3",
            "--warmup",
            "0.5",
            "--buffer",
            "4096",
            "--cpu-navd-threads",
            &format!("ingest=0,mech=0,aiding={aiding}"),
            "--json",
        ])
        .arg(&json)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let tag = format!("navd-latency-{}-", child.id());
    // navd is running (ready, threads started and pinned) once the producer has started.
    let start = Instant::now();
    let navd_pid = loop {
        let procs = processes_with(&tag);
        if procs.iter().any(|p| p.contains("producer")) {
            let navd = procs
                .iter()
                .find(|p| p.contains("navd.toml"))
                .expect("navd runs while the producer does");
            break navd[..navd.find(':').unwrap()].to_owned();
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the producer never started: {procs:?}"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "navd-latency exited early"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    let threads = threads_of(&navd_pid);
    eprintln!("navd's threads: {threads:?}");
    let of = |name: &str| {
        threads
            .iter()
            .find(|(c, _)| c == name)
            .unwrap_or_else(|| panic!("no thread {name}: {threads:?}"))
            .1
            .clone()
    };
    assert_eq!(of("navd-ingest"), "0");
    assert_eq!(of("navd-mech"), "0");
    assert_eq!(of("navd-aiding"), aiding);
    // The main thread is not pinned: it keeps what navd-latency (like this test) may use.
    let own = std::fs::read_to_string("/proc/self/status").unwrap();
    let own = own
        .lines()
        .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
        .unwrap()
        .trim()
        .to_owned();
    assert_eq!(of("navd"), own);

    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let p = &doc["parameters"]["cpu_navd_threads"];
    assert_eq!(p["ingest"], 0);
    assert_eq!(p["mechanization"], 0);
    assert_eq!(p["aiding"], aiding.parse::<u64>().unwrap());
    assert!(doc["parameters"]["cpu_navd"].is_null());
}

#[test]
fn a_cpu_this_machine_does_not_offer_is_refused_before_anything_runs() {
    // CPU 4095: beyond glibc's fixed-size cpu_set_t (1024 CPUs), so never in the affinity
    // mask that sched_getaffinity gives here.
    for args in [
        &["--cpu-navd", "4095"][..],
        &["--cpu-consumer", "4095"],
        &["--cpu-navd-threads", "ingest=0,mech=4095,aiding=0"],
    ] {
        let out = Command::new(BIN)
            .args(["--duration", "2"])
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}: {err}");
        assert!(
            err.contains("CPU 4095 is not one this process may run on"),
            "{args:?}: {err}"
        );
        assert!(err.contains(args[0]), "{args:?} names the flag: {err}");
    }
}
