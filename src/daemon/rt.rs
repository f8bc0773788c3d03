//! Real-time settings of a thread: CPU pinning and `SCHED_FIFO` priority, and locking the
//! process's memory. Where the system refuses (no `CAP_SYS_NICE`, `LimitRTPRIO` too low, a CPU
//! that does not exist), navd warns and goes on with the default scheduling.

use serde::Deserialize;

use super::wait::{WaitKind, WaitMode};

/// `[threads.<name>]`: scheduling and waiting of one daemon thread.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThreadSettings {
    /// Pin the thread to this CPU (0-based); absent: any CPU.
    pub cpu: Option<usize>,
    /// `SCHED_FIFO` priority 1..=99; absent: the normal time-sharing scheduler.
    pub rt_priority: Option<i32>,
    /// How the thread waits for its input: "block" (default), "spin" or "hybrid".
    pub wait: WaitKind,
    /// How long "hybrid" spins before it blocks (us); default 50.
    pub spin_us: u64,
}

impl Default for ThreadSettings {
    fn default() -> Self {
        Self {
            cpu: None,
            rt_priority: None,
            wait: WaitKind::Block,
            spin_us: 50,
        }
    }
}

impl ThreadSettings {
    /// The waiting mode.
    pub fn wait_mode(&self) -> WaitMode {
        WaitMode {
            kind: self.wait,
            spin: std::time::Duration::from_micros(self.spin_us),
        }
    }

    /// Applies pinning and priority to the calling thread; failures are logged as warnings.
    pub fn apply(&self, thread: &str) {
        if let Some(cpu) = self.cpu {
            match pin_to_cpu(cpu) {
                Ok(()) => tracing::info!(thread, cpu, "pinned"),
                Err(e) => {
                    tracing::warn!(thread, cpu, "cannot pin the thread: {e}; running unpinned")
                }
            }
        }
        if let Some(prio) = self.rt_priority {
            match set_fifo_priority(prio) {
                Ok(()) => tracing::info!(thread, priority = prio, "SCHED_FIFO"),
                Err(e) => tracing::warn!(
                    thread,
                    priority = prio,
                    "cannot set SCHED_FIFO: {e}; running with normal scheduling \
                     (needs CAP_SYS_NICE or LimitRTPRIO)"
                ),
            }
        }
    }
}

/// Pins the calling thread to `cpu`.
pub fn pin_to_cpu(cpu: usize) -> std::io::Result<()> {
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(std::io::Error::from(std::io::ErrorKind::InvalidInput));
    }
    // SAFETY: `set` is a plain bit set initialised by CPU_ZERO; the call only reads it.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_ZERO(&mut set);
        libc::CPU_SET(cpu, &mut set);
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

/// The CPUs the calling thread may run on (its affinity mask, `sched_getaffinity(2)`), in
/// increasing order; empty if the call fails.
pub fn allowed_cpus() -> Vec<usize> {
    // SAFETY: `set` is a plain bit set the call fills; CPU_ISSET only reads it.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Vec::new();
        }
        (0..libc::CPU_SETSIZE as usize)
            .filter(|&c| libc::CPU_ISSET(c, &set))
            .collect()
    }
}

/// Gives the calling thread `SCHED_FIFO` at `priority` (1..=99).
pub fn set_fifo_priority(priority: i32) -> std::io::Result<()> {
    if !(1..=99).contains(&priority) {
        return Err(std::io::Error::from(std::io::ErrorKind::InvalidInput));
    }
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is valid for the call; pthread_self() is the calling thread.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    if rc != 0 {
        return Err(std::io::Error::from_raw_os_error(rc));
    }
    Ok(())
}

/// Locks the process's current and future pages in memory (no page faults on the real-time
/// path); needs `LimitMEMLOCK` large enough.
pub fn lock_memory() -> std::io::Result<()> {
    // SAFETY: mlockall has no memory-safety preconditions.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pinning_to_a_cpu_that_exists_works_and_to_one_that_does_not_fails() {
        std::thread::spawn(|| {
            pin_to_cpu(0).unwrap();
            // SAFETY: sched_getcpu has no preconditions.
            assert_eq!(unsafe { libc::sched_getcpu() }, 0);
            assert!(pin_to_cpu(100_000).is_err());
        })
        .join()
        .unwrap();
    }

    #[test]
    fn the_allowed_cpus_are_the_affinity_that_was_set() {
        std::thread::spawn(|| {
            // At least one CPU, and the count the standard library sees (it reads the same
            // affinity mask).
            let all = allowed_cpus();
            let n = std::thread::available_parallelism().map_or(1, |n| n.get());
            assert_eq!(all.len(), n, "{all:?}");
            let last = *all.last().unwrap();
            pin_to_cpu(last).unwrap();
            assert_eq!(allowed_cpus(), vec![last]);
        })
        .join()
        .unwrap();
    }

    #[test]
    fn an_invalid_priority_is_refused_before_the_system_call() {
        assert!(set_fifo_priority(0).is_err());
        assert!(set_fifo_priority(100).is_err());
    }
}
