//! Per-phase timing of the mechanization thread's per-sample work, behind the cargo feature
//! `phase-timer` (off by default: then [`PhaseClock::now`] reads no clock and
//! [`PhaseTimer::record`] does nothing, so the loop compiles to what it was).
//!
//! The phases, in the loop's order for a sample that publishes (`navd/src/daemon/mech.rs`):
//!
//! | phase | from | to |
//! |---|---|---|
//! | `corrections` | pop of the sample | the aiding thread's corrections taken |
//! | `step` | | [`crate::filter::nominal::Nominal::step`] done |
//! | `solution` | | the `NavSolution` built |
//! | `publish` | | the iceoryx2 send returned (the end of the own work) |
//! | `wake` | | the consumers' event notification sent (after the own work) |
//! | `record` | | the epoch record pushed to the aiding thread, the filter views taken, the counters set |
//!
//! The first four add up to the own work that `navd-latency` and the status report; `wake`
//! and `record` follow the publish and are not part of it. Each phase has its own histogram
//! (allocated when the thread starts); at the end of the run the thread logs their
//! percentiles:
//!
//! ```text
//! cargo build --release --features phase-timer --bin navd
//! navd --config ... 2>&1 | grep "mechanization phases"
//! ```

#[cfg(feature = "phase-timer")]
use hdrhistogram::Histogram;

/// Phases timed, in order.
pub const PHASES: [&str; 6] = [
    "corrections",
    "step",
    "solution",
    "publish",
    "wake",
    "record",
];

/// Reads the monotonic clock only with the feature on.
#[derive(Debug, Clone, Copy)]
pub struct PhaseClock;

impl PhaseClock {
    /// Now (ns) with the feature on; 0 without it (no clock read).
    #[inline(always)]
    pub fn now() -> i64 {
        #[cfg(feature = "phase-timer")]
        {
            super::clock::monotonic_ns()
        }
        #[cfg(not(feature = "phase-timer"))]
        {
            0
        }
    }
}

/// The histograms of the phases (empty without the feature).
#[derive(Debug)]
pub struct PhaseTimer {
    #[cfg(feature = "phase-timer")]
    hist: Vec<Histogram<u64>>,
}

impl Default for PhaseTimer {
    fn default() -> Self {
        Self::new()
    }
}

impl PhaseTimer {
    /// Histograms for 1 ns to 10 s, allocated here (at the thread's start).
    pub fn new() -> Self {
        Self {
            #[cfg(feature = "phase-timer")]
            hist: PHASES
                .iter()
                .map(|_| Histogram::new_with_bounds(1, 10_000_000_000, 3).expect("valid bounds"))
                .collect(),
        }
    }

    /// Records one sample's phases from its timestamps: `marks[0]` the pop, `marks[k + 1]`
    /// the end of phase `k` ([`PHASES`]).
    #[inline(always)]
    pub fn record(&mut self, marks: &[i64; 7]) {
        #[cfg(feature = "phase-timer")]
        for (k, h) in self.hist.iter_mut().enumerate() {
            let d = (marks[k + 1] - marks[k]).clamp(1, 10_000_000_000) as u64;
            // In range by construction: cannot fail.
            let _ = h.record(d);
        }
        #[cfg(not(feature = "phase-timer"))]
        let _ = marks;
    }

    /// Percentiles (ns) of each phase: p50, p90, p99, p99.9, max and the count, or `None`
    /// without the feature.
    pub fn summary(&self) -> Option<[[u64; 6]; 6]> {
        #[cfg(feature = "phase-timer")]
        {
            let mut out = [[0u64; 6]; 6];
            for (o, h) in out.iter_mut().zip(&self.hist) {
                *o = [
                    h.value_at_quantile(0.5),
                    h.value_at_quantile(0.9),
                    h.value_at_quantile(0.99),
                    h.value_at_quantile(0.999),
                    h.max(),
                    h.len(),
                ];
            }
            Some(out)
        }
        #[cfg(not(feature = "phase-timer"))]
        None
    }

    /// Logs the summary (with the feature on).
    pub fn log(&self) {
        if let Some(s) = self.summary() {
            for (name, p) in PHASES.iter().zip(s) {
                tracing::info!(
                    phase = name,
                    p50_ns = p[0],
                    p90_ns = p[1],
                    p99_ns = p[2],
                    p999_ns = p[3],
                    max_ns = p[4],
                    samples = p[5],
                    "mechanization phases"
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_are_the_differences_of_the_marks() {
        let mut t = PhaseTimer::new();
        // Phases of 10, 20, ..., 60 ns.
        let marks = [0, 10, 30, 60, 100, 150, 210];
        t.record(&marks);
        match t.summary() {
            Some(s) => {
                for (k, p) in s.iter().enumerate() {
                    let want = 10 * (k as u64 + 1);
                    // hdrhistogram at 3 significant digits is exact below 2048.
                    assert_eq!(p[0], want, "{}", PHASES[k]);
                    assert_eq!(p[5], 1);
                }
            }
            None => assert_eq!(PhaseClock::now(), 0, "without the feature no clock is read"),
        }
    }
}
