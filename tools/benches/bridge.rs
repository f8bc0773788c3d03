//! `navd-bridge` measured: latency from navd's publish to a remote-style Zenoh subscriber,
//! beside a bare Zenoh publisher-to-subscriber of the same 512-byte payload on the same
//! loopback in the same run; the bridge's CPU and RSS at a 1 kHz solution decimated to
//! 100 Hz.
//!
//! ```text
//! cargo bench --bench bridge -- [--seconds 30] [--rate-hz 1000] [--every 10] [--subscribers 1]
//! ```
//!
//! This process plays navd (an iceoryx2 publisher of `NavSolution`s at `--rate-hz`, stamping
//! `t_publish_ns` as navd does, just before the send), runs the real `navd-bridge` binary
//! (`every = --every`) and opens `--subscribers` Zenoh sessions in client mode connected to
//! the bridge over `tcp/127.0.0.1` (a remote subscriber's path, on the loopback); the first
//! one's receive time minus `t_publish_ns` is the latency. Beside it, a bare Zenoh session
//! (peer, listening on another loopback port, congestion control Drop, express, as the
//! bridge) puts the same payload at the bridge's output rate to a client session: put to
//! receive is the baseline. CPU is the bridge's user + system time over the run
//! (`/proc/<pid>/stat`) per wall second; RSS its `VmRSS` at the end and `VmHWM`.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use hdrhistogram::Histogram;
use navd::bridge::wire::Wire;
use navd::daemon::clock::monotonic_ns;
use navd::ipc::abi::{NavSolution, NavStatus};
use navd::ipc::{IpcSettings, NavdNode, SolutionPublisher, StatusPublisher};
use zenoh::Wait;

struct Args {
    seconds: f64,
    rate_hz: f64,
    every: u64,
    subscribers: usize,
}

fn args() -> Args {
    let mut a = Args {
        seconds: 30.0,
        rate_hz: 1000.0,
        every: 10,
        subscribers: 1,
    };
    let v: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < v.len() {
        let next = |i: usize| v.get(i + 1).cloned().unwrap_or_default();
        match v[i].as_str() {
            "--seconds" => a.seconds = next(i).parse().expect("--seconds"),
            "--rate-hz" => a.rate_hz = next(i).parse().expect("--rate-hz"),
            "--every" => a.every = next(i).parse().expect("--every"),
            "--subscribers" => a.subscribers = next(i).parse().expect("--subscribers"),
            _ => {
                i += 1;
                continue;
            }
        }
        i += 2;
    }
    a
}

fn port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn client_session(port: u16) -> zenoh::Session {
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", "\"client\"").unwrap();
    c.insert_json5("connect/endpoints", &format!("[\"tcp/127.0.0.1:{port}\"]"))
        .unwrap();
    c.insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    zenoh::open(c).wait().unwrap()
}

type Hist = Arc<Mutex<Histogram<u64>>>;

fn hist() -> Hist {
    Arc::new(Mutex::new(
        Histogram::new_with_bounds(1, 10_000_000_000, 3).unwrap(),
    ))
}

fn line(name: &str, h: &Histogram<u64>) -> String {
    let us = |q: f64| h.value_at_quantile(q) as f64 * 1e-3;
    format!(
        "{name}: n {} p50 {:.1} us p90 {:.1} us p99 {:.1} us max {:.1} us",
        h.len(),
        us(0.5),
        us(0.9),
        us(0.99),
        h.max() as f64 * 1e-3
    )
}

/// (utime + stime in clock ticks, VmRSS kB, VmHWM kB) of `pid`.
fn proc_stats(pid: u32) -> (u64, u64, u64) {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    let after = &stat[stat.rfind(')').unwrap() + 2..];
    let f: Vec<&str> = after.split_whitespace().collect();
    // Fields 14 and 15 of stat(5), counted from the state (field 3).
    let ticks = f[11].parse::<u64>().unwrap() + f[12].parse::<u64>().unwrap();
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let kb = |k: &str| {
        status
            .lines()
            .find(|l| l.starts_with(k))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    };
    (ticks, kb("VmRSS:"), kb("VmHWM:"))
}

fn main() {
    let a = args();
    let prefix = format!("navd-bench-bridge-{}", std::process::id());
    let dir = tempfile::tempdir().unwrap();
    let (bridge_port, bare_port) = (port(), port());
    let cfg = dir.path().join("bridge.toml");
    std::fs::write(
        &cfg,
        format!(
            "[ipc]\nprefix = \"{prefix}\"\n[zenoh]\nlisten = [\"tcp/127.0.0.1:{bridge_port}\"]\n\
             [solution]\nevery = {}\n[bridge]\nlog_period_s = 0\n",
            a.every
        ),
    )
    .unwrap();
    let settings = IpcSettings::with_prefix(&prefix);
    let node = NavdNode::new(&settings, "bench-navd").unwrap();
    let publisher = SolutionPublisher::new(&node).unwrap();
    let status_publisher = StatusPublisher::new(&node).unwrap();
    let mut bridge = std::process::Command::new(env!("CARGO_BIN_EXE_navd-bridge"))
        .arg("--config")
        .arg(&cfg)
        .env("RUST_LOG", "warn")
        .env_remove("NOTIFY_SOCKET")
        .spawn()
        .unwrap();
    let end = Instant::now() + Duration::from_secs(20);
    while publisher.subscriber_count() < 1 {
        assert!(Instant::now() < end, "navd-bridge did not subscribe");
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(300));

    // The remote-style subscribers of the bridge.
    let via_bridge = hist();
    let measuring = Arc::new(AtomicBool::new(false));
    // Per subscriber: solutions and statuses received while measuring, and the sequence
    // numbers missing between consecutive ones (the bridge forwards every `every`-th `seq`).
    // Index 3 holds the last `seq` received plus one (0: none yet).
    let counts: Vec<Arc<[AtomicU64; 4]>> = (0..a.subscribers)
        .map(|_| Arc::new(std::array::from_fn(|_| AtomicU64::new(0))))
        .collect();
    let mut sessions = Vec::new();
    let mut subs = Vec::new();
    for (k, count) in counts.iter().enumerate() {
        let s = client_session(bridge_port);
        let (h, c, m) = (via_bridge.clone(), count.clone(), measuring.clone());
        let every = a.every;
        let sub = s
            .declare_subscriber(format!("{prefix}/solution"))
            .callback(move |sample| {
                let t = monotonic_ns();
                if !m.load(Ordering::Relaxed) {
                    return;
                }
                if let Some(sol) = NavSolution::from_bytes(&sample.payload().to_bytes()) {
                    c[0].fetch_add(1, Ordering::Relaxed);
                    let last = c[3].swap(sol.seq + 1, Ordering::Relaxed);
                    if last > 0 {
                        let missing = (sol.seq.saturating_sub(last - 1) / every).saturating_sub(1);
                        c[2].fetch_add(missing, Ordering::Relaxed);
                    }
                    if k == 0 {
                        let _ = h
                            .lock()
                            .unwrap()
                            .record((t - sol.t_publish_ns).max(1) as u64);
                    }
                }
            })
            .wait()
            .unwrap();
        let (c, m) = (count.clone(), measuring.clone());
        let status_sub = s
            .declare_subscriber(format!("{prefix}/status"))
            .callback(move |sample| {
                if m.load(Ordering::Relaxed)
                    && sample.payload().len() == std::mem::size_of::<NavStatus>()
                {
                    c[1].fetch_add(1, Ordering::Relaxed);
                }
            })
            .wait()
            .unwrap();
        sessions.push(s);
        subs.push(sub);
        subs.push(status_sub);
    }
    // The baseline: a bare Zenoh pub -> sub of the same payload.
    let mut pc = zenoh::Config::default();
    pc.insert_json5("mode", "\"peer\"").unwrap();
    pc.insert_json5(
        "listen/endpoints",
        &format!("[\"tcp/127.0.0.1:{bare_port}\"]"),
    )
    .unwrap();
    pc.insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    let bare_pub_session = zenoh::open(pc).wait().unwrap();
    let bare_pub = bare_pub_session
        .declare_publisher(format!("{prefix}/bare"))
        .congestion_control(zenoh::qos::CongestionControl::Drop)
        .express(true)
        .encoding(zenoh::bytes::Encoding::from(NavSolution::encoding()))
        .wait()
        .unwrap();
    let bare_sub_session = client_session(bare_port);
    let bare = hist();
    let (h, m) = (bare.clone(), measuring.clone());
    let _bare_sub = bare_sub_session
        .declare_subscriber(format!("{prefix}/bare"))
        .callback(move |sample| {
            let t = monotonic_ns();
            if !m.load(Ordering::Relaxed) {
                return;
            }
            if let Some(sol) = NavSolution::from_bytes(&sample.payload().to_bytes()) {
                let _ = h
                    .lock()
                    .unwrap()
                    .record((t - sol.t_publish_ns).max(1) as u64);
            }
        })
        .wait()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));

    let (t0, _, _) = proc_stats(bridge.id());
    let wall0 = Instant::now();
    measuring.store(true, Ordering::Relaxed);
    let period = Duration::from_secs_f64(1.0 / a.rate_hz);
    let n = (a.seconds * a.rate_hz) as u64;
    let mut next = Instant::now();
    let mut s = NavSolution::empty();
    let status_every = a.rate_hz.round().max(1.0) as u64;
    let mut statuses = 0u64;
    for seq in 0..n {
        s.seq = seq;
        s.t_imu_ns = monotonic_ns();
        publisher.publish_stamped(&s).unwrap();
        if seq % status_every == status_every / 2 {
            // navd's status at 1 Hz, half a period off the solutions the bridge forwards.
            status_publisher.publish(&NavStatus::empty()).unwrap();
            statuses += 1;
        }
        if seq % a.every == 5 {
            // Between two bridge outputs: the two paths do not share the instant.
            let mut b = s;
            b.t_publish_ns = monotonic_ns();
            let _ = bare_pub.put(b.as_bytes().to_vec()).wait();
        }
        next += period;
        if let Some(d) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
    }
    std::thread::sleep(Duration::from_millis(200));
    measuring.store(false, Ordering::Relaxed);
    let wall = wall0.elapsed().as_secs_f64();
    let (t1, rss, hwm) = proc_stats(bridge.id());
    // SAFETY: sysconf has no preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    let cpu = (t1 - t0) as f64 / hz / wall * 100.0;
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(bridge.id() as i32, libc::SIGTERM) };
    let _ = bridge.wait();

    let vb = via_bridge.lock().unwrap();
    let bb = bare.lock().unwrap();
    println!(
        "input {} solutions at {} Hz, every {} -> {} Hz, {} subscriber(s), {:.1} s",
        n,
        a.rate_hz,
        a.every,
        a.rate_hz / a.every as f64,
        a.subscribers,
        wall
    );
    println!(
        "{}",
        line("navd publish -> bridge -> Zenoh subscriber", &vb)
    );
    for (k, c) in counts.iter().enumerate() {
        println!(
            "subscriber {k}: solutions {} of {}, statuses {} of {statuses}, sequence gaps {}",
            c[0].load(Ordering::Relaxed),
            n / a.every,
            c[1].load(Ordering::Relaxed),
            c[2].load(Ordering::Relaxed)
        );
    }
    println!("{}", line("bare Zenoh put -> subscriber (baseline)", &bb));
    println!(
        "bridge adds at p50: {:.1} us; p99 ratio to the baseline: {:.2}",
        (vb.value_at_quantile(0.5) as f64 - bb.value_at_quantile(0.5) as f64) * 1e-3,
        vb.value_at_quantile(0.99) as f64 / bb.value_at_quantile(0.99).max(1) as f64
    );
    println!(
        "bridge CPU {cpu:.2} % of a core, RSS {:.1} MiB (peak {:.1} MiB)",
        rss as f64 / 1024.0,
        hwm as f64 / 1024.0
    );
    drop(subs);
    drop(sessions);
}
