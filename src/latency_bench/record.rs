//! The consumer's recorder: one latency per solution into an HdrHistogram (1 ns .. 1 s, three
//! significant digits), the warm-up left out, sequence gaps counted.
//!
//! The warm-up is measured on the producer's schedule: a solution whose IMU sample was due
//! (its `t_imu_ns`, the producer's `t_meas_ns`) less than `warmup_ns` after that of the first
//! solution this recorder saw is counted as received but not recorded (page faults,
//! connection set-up and caches warming up belong to the start, not to the steady state). The
//! schedule, not the send time, so that a producer held up at the start does not move the
//! end of the warm-up.

use hdrhistogram::Histogram;

/// Largest latency the histogram holds (ns); a larger one is recorded as this.
pub const HIST_MAX_NS: u64 = 1_000_000_000;

/// Significant decimal digits of the histogram.
pub const HIST_DIGITS: u8 = 3;

/// An empty histogram of 1 ns .. [`HIST_MAX_NS`] with [`HIST_DIGITS`] digits.
pub fn new_histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, HIST_MAX_NS, HIST_DIGITS).expect("valid histogram bounds")
}

/// Records the solutions one consumer receives.
#[derive(Debug, Clone)]
pub struct LatencyRecorder {
    hist: Histogram<u64>,
    warmup_ns: i64,
    first_imu_ns: Option<i64>,
    last_seq: Option<u64>,
    /// Solutions received (warm-up included).
    pub received: u64,
    /// Sequence numbers missing between consecutive solutions (a jump from 4 to 7 is 2).
    pub seq_missing: u64,
    /// Solutions whose sequence number did not move forward.
    pub seq_backwards: u64,
    /// Solutions without a send time (`t_imu_send_ns` 0), received but not recorded.
    pub unstamped: u64,
    /// Solutions received during the warm-up (not recorded).
    pub in_warmup: u64,
}

impl LatencyRecorder {
    /// A recorder that leaves out the first `warmup_ns` of the producer's sends.
    pub fn new(warmup_ns: i64) -> Self {
        Self {
            hist: new_histogram(),
            warmup_ns: warmup_ns.max(0),
            first_imu_ns: None,
            last_seq: None,
            received: 0,
            seq_missing: 0,
            seq_backwards: 0,
            unstamped: 0,
            in_warmup: 0,
        }
    }

    /// One solution: its sequence number, its IMU sample's time and send time, and when it
    /// was received (ns, `CLOCK_MONOTONIC`).
    #[inline]
    pub fn record(&mut self, seq: u64, t_imu_ns: i64, t_imu_send_ns: i64, t_receive_ns: i64) {
        self.received += 1;
        match self.last_seq {
            Some(prev) if seq > prev => self.seq_missing += seq - prev - 1,
            Some(_) => self.seq_backwards += 1,
            None => {}
        }
        self.last_seq = Some(seq);
        if t_imu_send_ns == 0 {
            self.unstamped += 1;
            return;
        }
        let first = *self.first_imu_ns.get_or_insert(t_imu_ns);
        if t_imu_ns - first < self.warmup_ns {
            self.in_warmup += 1;
            return;
        }
        // The clock is the same on both sides, so a latency is never negative; 0 (within the
        // clock's resolution) is recorded as the histogram's lowest value.
        let latency = (t_receive_ns - t_imu_send_ns).max(1) as u64;
        self.hist.saturating_record(latency);
    }

    /// The latencies recorded (after the warm-up).
    pub fn histogram(&self) -> &Histogram<u64> {
        &self.hist
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_count_the_missing_numbers_and_the_warmup_is_left_out() {
        let mut r = LatencyRecorder::new(1_000);
        // Due every 100 ns from t = 10_000 (the first sent 500 ns late, the others 5 ns),
        // each received 50 ns after its send; seq 3 and 5, 6 lost.
        for seq in [0u64, 1, 2, 4, 7, 8, 9, 10, 11, 12, 13, 14, 15] {
            let due = 10_000 + 100 * seq as i64;
            let sent = due + if seq == 0 { 500 } else { 5 };
            r.record(seq, due, sent, sent + 50);
        }
        assert_eq!(r.received, 13);
        assert_eq!(r.seq_missing, 3);
        assert_eq!(r.seq_backwards, 0);
        // Due before 10_000 + 1_000: seq 0..=9 minus the lost ones (7 solutions).
        assert_eq!(r.in_warmup, 7);
        assert_eq!(r.histogram().len(), 6);
        assert_eq!(r.histogram().min(), 50);
        assert_eq!(r.histogram().max(), 50);
    }

    #[test]
    fn a_repeated_number_unstamped_and_huge_latencies_are_handled() {
        let mut r = LatencyRecorder::new(0);
        r.record(5, 100, 100, 200);
        r.record(5, 300, 0, 300);
        r.record(6, 400, 400, 400 + 5_000_000_000);
        assert_eq!(r.seq_backwards, 1);
        assert_eq!(r.unstamped, 1);
        assert_eq!(r.histogram().len(), 2);
        // Saturated at the top of the range (within the histogram's 3 digits).
        let top = r.histogram().max();
        assert!(r.histogram().equivalent(top, HIST_MAX_NS));
    }
}
