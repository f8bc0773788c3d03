//! Pacing against `CLOCK_MONOTONIC`, for the sources that release samples on a schedule
//! (simulator, replayed files): wait for an absolute due time by sleeping until shortly before
//! it and spinning for the last part (the spin window), so that a sample is released within
//! microseconds of its due time instead of the scheduler's sleep granularity.
//!
//! Deadlines are absolute (`clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)`), so pacing does
//! not drift however long the run. Nothing here allocates.

use std::time::Duration;

use super::super::clock::monotonic_ns;

/// Default spin window (us): the last part of a wait spent spinning instead of sleeping.
pub const DEFAULT_SPIN_WINDOW_US: u64 = 50;

/// Waits for absolute `CLOCK_MONOTONIC` deadlines; see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pacer {
    spin_ns: i64,
}

impl Pacer {
    /// A pacer spinning for the last `spin_window` of each wait (zero: sleep only).
    pub fn new(spin_window: Duration) -> Self {
        Self {
            spin_ns: i64::try_from(spin_window.as_nanos()).unwrap_or(i64::MAX),
        }
    }

    /// Waits until `deadline_ns` (ns, `CLOCK_MONOTONIC`); returns at once if it has passed.
    pub fn wait_until(&self, deadline_ns: i64) {
        let sleep_to = deadline_ns.saturating_sub(self.spin_ns);
        if sleep_to > monotonic_ns() {
            sleep_until(sleep_to);
        }
        while monotonic_ns() < deadline_ns {
            std::hint::spin_loop();
        }
    }

    /// Waits until `due_ns` if that is within `timeout` from now and returns true; otherwise
    /// waits out the timeout and returns false (the sample is not due yet).
    pub fn wait_due(&self, due_ns: i64, timeout: Duration) -> bool {
        let now = monotonic_ns();
        if due_ns <= now {
            return true;
        }
        let timeout_ns = i64::try_from(timeout.as_nanos()).unwrap_or(i64::MAX);
        let limit = now.saturating_add(timeout_ns);
        if due_ns > limit {
            sleep_until(limit);
            return false;
        }
        self.wait_until(due_ns);
        true
    }
}

/// Sleeps until `deadline_ns` (ns, `CLOCK_MONOTONIC`), resuming after signals.
pub fn sleep_until(deadline_ns: i64) {
    let ts = libc::timespec {
        tv_sec: deadline_ns.div_euclid(1_000_000_000),
        tv_nsec: deadline_ns.rem_euclid(1_000_000_000),
    };
    loop {
        // SAFETY: `ts` is a valid timespec; the remaining-time pointer may be null with
        // TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waits_reach_their_deadline_and_timeouts_report_not_due() {
        for spin_us in [0, 50] {
            let p = Pacer::new(Duration::from_micros(spin_us));
            let deadline = monotonic_ns() + 2_000_000;
            p.wait_until(deadline);
            assert!(monotonic_ns() >= deadline);
            // Due far beyond the timeout: not due, and the timeout was waited out.
            let start = monotonic_ns();
            assert!(!p.wait_due(start + 10_000_000_000, Duration::from_millis(1)));
            assert!(monotonic_ns() >= start + 1_000_000);
            // Already due: at once.
            assert!(p.wait_due(start, Duration::ZERO));
        }
    }
}
