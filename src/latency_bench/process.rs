//! A child process of the benchmark: started in its own process group (a Ctrl-C at the
//! terminal reaches only the orchestrator, which stops the children in order) with
//! `PR_SET_PDEATHSIG` = SIGTERM (an orchestrator that dies, even by SIGKILL, takes its
//! children with it), its stderr in a log file; killed when dropped while still running.

use std::ffi::OsString;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use super::BenchError;

/// How often the orchestrator looks at a child's state.
const POLL: Duration = Duration::from_millis(5);

/// A running child.
#[derive(Debug)]
pub struct Proc {
    what: String,
    child: Child,
    log: PathBuf,
}

impl Proc {
    /// Starts `program args` in `dir` with `envs`, stderr to `log`.
    pub fn spawn(
        what: &str,
        program: &Path,
        args: &[OsString],
        dir: &Path,
        log: &Path,
        envs: &[(&str, &str)],
    ) -> Result<Proc, BenchError> {
        let err_file = std::fs::File::create(log).map_err(|e| BenchError::io(log, e))?;
        let mut cmd = Command::new(program);
        cmd.args(args)
            .current_dir(dir)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(err_file)
            .process_group(0);
        for (k, v) in envs {
            cmd.env(k, v);
        }
        // SAFETY: the closure runs in the child between fork and exec and only makes the
        // prctl system call (async-signal-safe).
        unsafe {
            cmd.pre_exec(|| {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM as libc::c_ulong) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let child = cmd.spawn().map_err(|source| BenchError::Spawn {
            what: what.to_owned(),
            program: program.to_owned(),
            source,
        })?;
        tracing::debug!(what, pid = child.id(), "started");
        Ok(Proc {
            what: what.to_owned(),
            child,
            log: log.to_owned(),
        })
    }

    /// The process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Its exit status, if it has exited.
    pub fn exited(&mut self) -> Option<ExitStatus> {
        self.child.try_wait().ok().flatten()
    }

    /// The last lines of its log.
    pub fn log_tail(&self) -> String {
        let text = std::fs::read_to_string(&self.log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(20)..].join("\n")
    }

    /// Its log so far.
    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    fn failed(&self, reason: String) -> BenchError {
        BenchError::Child {
            what: self.what.clone(),
            reason,
            log: self.log.display().to_string(),
            tail: self.log_tail(),
        }
    }

    /// Waits until `ready()` holds; fails when the child exits first, after `timeout`, or at
    /// a stop request.
    pub fn wait_ready(
        &mut self,
        timeout: Duration,
        stop: &AtomicBool,
        mut ready: impl FnMut(&Proc) -> bool,
    ) -> Result<(), BenchError> {
        let end = Instant::now() + timeout;
        loop {
            if ready(self) {
                return Ok(());
            }
            let reason = if let Some(st) = self.exited() {
                format!("exited ({st})")
            } else if Instant::now() > end {
                format!("not ready after {} s", timeout.as_secs_f64())
            } else if stop.load(Ordering::Relaxed) {
                return Err(BenchError::Interrupted);
            } else {
                std::thread::sleep(POLL);
                continue;
            };
            return Err(BenchError::NotReady {
                what: self.what.clone(),
                reason,
                log: self.log.display().to_string(),
                tail: self.log_tail(),
            });
        }
    }

    /// Waits for the child to exit by itself with status 0 within `timeout`.
    pub fn wait_success(&mut self, timeout: Duration, stop: &AtomicBool) -> Result<(), BenchError> {
        let end = Instant::now() + timeout;
        loop {
            if let Some(st) = self.exited() {
                return if st.success() {
                    Ok(())
                } else {
                    Err(self.failed(format!("exited with {st}")))
                };
            }
            if stop.load(Ordering::Relaxed) {
                return Err(BenchError::Interrupted);
            }
            if Instant::now() > end {
                return Err(self.failed(format!("still running after {} s", timeout.as_secs_f64())));
            }
            std::thread::sleep(POLL);
        }
    }

    /// Sends SIGTERM and waits for a clean exit (status 0) within `timeout`; kills it
    /// otherwise (an error).
    pub fn terminate(&mut self, timeout: Duration) -> Result<(), BenchError> {
        if self.exited().is_none() {
            // SAFETY: kill(2) on our own child, which has not been reaped.
            unsafe { libc::kill(self.pid() as i32, libc::SIGTERM) };
        }
        let end = Instant::now() + timeout;
        loop {
            if let Some(st) = self.exited() {
                return if st.success() {
                    Ok(())
                } else {
                    Err(self.failed(format!("exited with {st} after SIGTERM")))
                };
            }
            if Instant::now() > end {
                let _ = self.child.kill();
                let _ = self.child.wait();
                return Err(self.failed(format!(
                    "no exit {} s after SIGTERM: killed",
                    timeout.as_secs_f64()
                )));
            }
            std::thread::sleep(POLL);
        }
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if self.exited().is_none() {
            // A clean stop first (iceoryx2 removes the node's resources), then SIGKILL.
            // SAFETY: kill(2) on our own child, which has not been reaped.
            unsafe { libc::kill(self.pid() as i32, libc::SIGTERM) };
            let end = Instant::now() + Duration::from_secs(2);
            while self.exited().is_none() && Instant::now() < end {
                std::thread::sleep(POLL);
            }
            if self.exited().is_none() {
                let _ = self.child.kill();
                let _ = self.child.wait();
            }
            tracing::warn!(what = %self.what, "stopped (the run did not finish)");
        }
    }
}
