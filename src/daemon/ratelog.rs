//! Logging bad input at a limited rate: the first few occurrences, then at most one line per
//! interval with the number suppressed in between (bad input is also counted in the status).

/// A limiter for one kind of message.
#[derive(Debug, Clone)]
pub struct LogLimiter {
    first: u64,
    interval_ns: i64,
    seen: u64,
    last_ns: i64,
    suppressed: u64,
}

impl LogLimiter {
    /// Logs the first `first` occurrences, then one per `interval_s`.
    pub fn new(first: u64, interval_s: f64) -> Self {
        Self {
            first,
            interval_ns: (interval_s * 1e9) as i64,
            seen: 0,
            last_ns: i64::MIN / 2,
            suppressed: 0,
        }
    }

    /// Counts one occurrence at `now_ns`; `Some(suppressed since the last logged one)` if
    /// this one should be logged.
    #[inline]
    pub fn allow(&mut self, now_ns: i64) -> Option<u64> {
        self.seen += 1;
        if self.seen <= self.first || now_ns - self.last_ns >= self.interval_ns {
            self.last_ns = now_ns;
            let s = self.suppressed;
            self.suppressed = 0;
            Some(s)
        } else {
            self.suppressed += 1;
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_ones_then_one_per_interval_with_the_suppressed_count() {
        let mut l = LogLimiter::new(3, 1.0);
        let allowed: Vec<Option<u64>> = (0..10).map(|k| l.allow(k * 1_000_000)).collect();
        assert_eq!(&allowed[..3], &[Some(0), Some(0), Some(0)]);
        assert!(allowed[3..].iter().all(|a| a.is_none()));
        assert_eq!(l.allow(2_000_000_000), Some(7));
    }
}
