//! CPU pinning and real-time priority of a helper process (producer, forwarder, consumer),
//! applied to its main thread before it creates any other (threads inherit both). Where the
//! system refuses, a warning is logged and the process goes on with the default scheduling,
//! as navd does for its threads.

use crate::daemon::rt::{pin_to_cpu, set_fifo_priority};

/// What [`apply`] achieved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Applied {
    /// Pinned to the requested CPU.
    pub pinned: bool,
    /// Running under `SCHED_FIFO` at the requested priority.
    pub fifo: bool,
}

/// Pins the calling thread to `cpu` and gives it `SCHED_FIFO` at `rt_priority`, each if
/// given; failures are warnings.
pub fn apply(process: &str, cpu: Option<usize>, rt_priority: Option<i32>) -> Applied {
    let mut done = Applied::default();
    if let Some(cpu) = cpu {
        match pin_to_cpu(cpu) {
            Ok(()) => {
                done.pinned = true;
                tracing::debug!(process, cpu, "pinned");
            }
            Err(e) => tracing::warn!(process, cpu, "cannot pin: {e}; running unpinned"),
        }
    }
    if let Some(prio) = rt_priority {
        match set_fifo_priority(prio) {
            Ok(()) => {
                done.fifo = true;
                tracing::debug!(process, priority = prio, "SCHED_FIFO");
            }
            Err(e) => tracing::warn!(
                process,
                priority = prio,
                "cannot set SCHED_FIFO: {e}; running with normal scheduling"
            ),
        }
    }
    done
}
