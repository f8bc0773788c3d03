//! Helpers for the tests that run the real `navd` binary: service prefixes of their own,
//! configuration files, a short simulated drive, starting and signalling the daemon.

#![allow(dead_code)]

use std::os::unix::net::UnixDatagram;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use navd::ipc::IpcSettings;

/// A service prefix no other test (or test run) uses.
pub fn unique_prefix(tag: &str) -> String {
    static N: AtomicU32 = AtomicU32::new(0);
    format!(
        "navdtest-{tag}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

/// The IPC settings navd gets from `[ipc] prefix = ...` with the defaults otherwise.
pub fn settings(prefix: &str) -> IpcSettings {
    IpcSettings::with_prefix(prefix)
}

/// The IMU model of `config/sim/drive15.toml` as the filter's `[imu]` keys (without the
/// table header, so that a daemon configuration can add `source`).
pub const DRIVE_IMU_KEYS: &str = "rate_hz = 200.0\n\
[imu.gyro]\nbias_deg_per_h = 5.0\narw_deg_per_sqrt_h = 0.25\n\
bias_instability_deg_per_h = 3.5\nbias_correlation_time_s = 100.0\n\
[imu.accel]\nbias_mg = 2.0\nvrw_m_per_s_per_sqrt_h = 0.03\n";

/// A 40 s drive (15 s at rest for the alignment, away to 10 m/s, a right turn, a straight),
/// with drive15's IMU and GNSS, simulated by `navd-sim` into `dir`.
pub fn simulate_short_drive(dir: &Path) {
    simulate_drive(
        dir,
        "[[segment]]\nkind = \"static\"\nduration_s = 15.0\n\
         [[segment]]\nkind = \"accelerate\"\nduration_s = 5.0\nspeed_mps = 10.0\n\
         [[segment]]\nkind = \"turn\"\nduration_s = 10.0\nangle_deg = 90.0\n\
         [[segment]]\nkind = \"hold\"\nduration_s = 10.0\n",
    );
}

/// drive15's start, IMU and GNSS with `segments` (scenario TOML: `[[segment]]` tables, and
/// `[[gnss.outage]]` ones if wanted), simulated by `navd-sim` into `dir`.
pub fn simulate_drive(dir: &Path, segments: &str) {
    let drive15 = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("config/sim/drive15.toml"),
    )
    .unwrap();
    let head = &drive15[..drive15.find("[[segment]]").unwrap()];
    let path = dir.join("scenario.toml");
    std::fs::write(&path, format!("{head}\n{segments}")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_navd-sim"))
        .arg("--scenario")
        .arg(&path)
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "navd-sim: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A running `navd` with its stderr in a file.
pub struct Navd {
    pub child: Child,
    pub log: PathBuf,
    pub started: Instant,
}

impl Navd {
    /// Starts `navd --config <dir>/navd.toml` with `config` written there, `envs` added.
    pub fn start(dir: &Path, config: &str, envs: &[(&str, &str)]) -> Navd {
        Self::start_with_args(dir, config, &[], envs)
    }

    /// [`Navd::start`] with `args` after `--config FILE`.
    pub fn start_with_args(dir: &Path, config: &str, args: &[&str], envs: &[(&str, &str)]) -> Navd {
        let cfg = dir.join("navd.toml");
        std::fs::write(&cfg, config).unwrap();
        let log = dir.join("navd.log");
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_navd"));
        cmd.arg("--config")
            .arg(&cfg)
            .args(args)
            .current_dir(dir)
            .env_remove("NOTIFY_SOCKET")
            .env_remove("WATCHDOG_USEC")
            .env_remove("WATCHDOG_PID")
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log).unwrap());
        for (k, v) in envs {
            cmd.env(k, v);
        }
        let child = cmd.spawn().unwrap();
        Navd {
            child,
            log,
            started: Instant::now(),
        }
    }

    /// Sends `sig` to the daemon.
    pub fn signal(&self, sig: i32) {
        // SAFETY: kill(2) on our own child's pid.
        let rc = unsafe { libc::kill(self.child.id() as i32, sig) };
        assert_eq!(rc, 0, "kill");
    }

    /// Waits up to `timeout` for the daemon to exit.
    pub fn wait(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let end = Instant::now() + timeout;
        loop {
            if let Some(st) = self.child.try_wait().unwrap() {
                return Some(st);
            }
            if Instant::now() >= end {
                return None;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    /// The daemon's log so far.
    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Waits up to `timeout` for `text` in the log (panics with the log if it never comes).
    pub fn wait_log(&self, text: &str, timeout: Duration) {
        let end = Instant::now() + timeout;
        while !self.log_text().contains(text) {
            assert!(
                Instant::now() < end,
                "no `{text}` in navd's log within {timeout:?}:\n{}",
                self.log_text()
            );
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

impl Drop for Navd {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Notifications received on a `NOTIFY_SOCKET`, with their arrival.
pub type Log = Arc<Mutex<Vec<(Instant, String)>>>;

/// Plays systemd's side of `NOTIFY_SOCKET`: receives the daemon's notifications on `sock`
/// in a thread, one entry per line, until the log is dropped.
pub fn listen(sock: UnixDatagram) -> Log {
    let log: Log = Arc::default();
    let l = log.clone();
    sock.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        loop {
            match sock.recv(&mut buf) {
                Ok(n) => {
                    let text = String::from_utf8_lossy(&buf[..n]).into_owned();
                    let now = Instant::now();
                    let mut g = l.lock().unwrap();
                    for line in text.lines() {
                        g.push((now, line.to_owned()));
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                Err(_) => return,
            }
            if Arc::strong_count(&l) == 1 {
                return;
            }
        }
    });
    log
}

/// The notifications so far.
pub fn states(log: &Log) -> Vec<(Instant, String)> {
    log.lock().unwrap().clone()
}
