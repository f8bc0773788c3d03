//! Clocks: `CLOCK_MONOTONIC` in nanoseconds, and conversions to the daemon's seconds.
//!
//! `clock_gettime(CLOCK_MONOTONIC)` is answered by the vDSO on Linux (no system call), so the
//! per-sample path may read it.

/// `CLOCK_MONOTONIC` now (ns).
#[inline]
pub fn monotonic_ns() -> i64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    debug_assert_eq!(rc, 0);
    ts.tv_sec * 1_000_000_000 + ts.tv_nsec
}

/// Nanoseconds to seconds (`f64`: 0.1 ns resolution up to 10^6 s of uptime).
#[inline]
pub fn ns_to_s(ns: i64) -> f64 {
    ns as f64 * 1e-9
}

/// Seconds to nanoseconds, rounded to the nearest (saturating outside `i64`; `NaN` gives 0).
#[inline]
pub fn s_to_ns(s: f64) -> i64 {
    (s * 1e9).round() as i64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotonic_clock_moves_forward_and_converts_both_ways() {
        let a = monotonic_ns();
        std::thread::sleep(std::time::Duration::from_millis(2));
        let b = monotonic_ns();
        assert!(b - a >= 2_000_000, "{a} {b}");
        for ns in [0i64, 1, 999_999_999, 123_456_789_012_345] {
            assert_eq!(s_to_ns(ns_to_s(ns)), ns);
        }
    }
}
