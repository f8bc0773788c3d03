//! Latency histograms recorded on the per-sample path and read by the main thread for the
//! status, without a lock and without allocation after start-up.
//!
//! The recording thread owns one histogram and records into it; about once per status period
//! it hands the filled histogram to the main thread through a lock-free queue and takes an
//! emptied one back from a second queue (three histograms circulate, allocated at start-up).
//! If no emptied histogram is available it keeps recording into the current one.

use std::sync::Arc;

use crossbeam_queue::ArrayQueue;
use hdrhistogram::Histogram;

use crate::ipc::abi::LatencyPercentiles;

/// Largest latency recorded (ns); larger values are recorded as this.
pub const MAX_NS: u64 = 10_000_000_000;

/// The two queues between a recorder and the reader.
#[derive(Debug)]
pub struct Exchange {
    full: ArrayQueue<Box<Histogram<u64>>>,
    empty: ArrayQueue<Box<Histogram<u64>>>,
}

/// A new histogram for 1 ns .. [`MAX_NS`] with 3 significant digits.
fn histogram() -> Box<Histogram<u64>> {
    Box::new(Histogram::new_with_bounds(1, MAX_NS, 3).expect("valid bounds"))
}

/// The recording side.
#[derive(Debug)]
pub struct Recorder {
    current: Box<Histogram<u64>>,
    exchange: Arc<Exchange>,
}

/// The reading side. Besides the percentiles of each period it keeps a histogram of the
/// whole run ([`Reader::run_total`]).
#[derive(Debug)]
pub struct Reader {
    exchange: Arc<Exchange>,
    total: std::sync::Mutex<Box<Histogram<u64>>>,
}

/// A connected recorder and reader.
pub fn channel() -> (Recorder, Reader) {
    let exchange = Arc::new(Exchange {
        full: ArrayQueue::new(2),
        empty: ArrayQueue::new(2),
    });
    let _ = exchange.empty.push(histogram());
    let _ = exchange.empty.push(histogram());
    (
        Recorder {
            current: histogram(),
            exchange: exchange.clone(),
        },
        Reader {
            exchange,
            total: std::sync::Mutex::new(histogram()),
        },
    )
}

impl Recorder {
    /// Records one latency (ns); negative values count as 1 ns, huge ones as [`MAX_NS`].
    #[inline]
    pub fn record(&mut self, ns: i64) {
        let v = (ns.max(1) as u64).min(MAX_NS);
        // In range by construction: cannot fail.
        let _ = self.current.record(v);
    }

    /// Hands the current histogram to the reader if an emptied one is available.
    pub fn hand_over(&mut self) {
        if self.exchange.full.is_full() {
            return;
        }
        if let Some(fresh) = self.exchange.empty.pop() {
            let full = std::mem::replace(&mut self.current, fresh);
            // Cannot fail: checked not full, and this is the only pusher.
            let _ = self.exchange.full.push(full);
        }
    }
}

impl Reader {
    /// Percentiles of everything handed over since the last call, and resets.
    pub fn take(&self) -> LatencyPercentiles {
        let mut out = LatencyPercentiles::default();
        let mut merged: Option<Box<Histogram<u64>>> = None;
        while let Some(mut h) = self.exchange.full.pop() {
            match merged.as_mut() {
                None => merged = Some(h),
                Some(m) => {
                    let _ = m.add(&*h);
                    h.reset();
                    let _ = self.exchange.empty.push(h);
                }
            }
        }
        if let Some(mut h) = merged {
            out = percentiles(&h);
            if let Ok(mut total) = self.total.lock() {
                // Same bounds: cannot fail.
                let _ = total.add(&*h);
            }
            h.reset();
            let _ = self.exchange.empty.push(h);
        }
        out
    }

    /// Percentiles of everything taken so far by [`Reader::take`] (the whole run).
    pub fn run_total(&self) -> LatencyPercentiles {
        self.total
            .lock()
            .map(|h| percentiles(&h))
            .unwrap_or_default()
    }
}

/// The percentiles of `h` (all zero when it is empty), as the status and the stop line give
/// them.
pub fn percentiles(h: &Histogram<u64>) -> LatencyPercentiles {
    if h.is_empty() {
        return LatencyPercentiles::default();
    }
    LatencyPercentiles {
        count: h.len(),
        p50_ns: h.value_at_quantile(0.50),
        p90_ns: h.value_at_quantile(0.90),
        p99_ns: h.value_at_quantile(0.99),
        p999_ns: h.value_at_quantile(0.999),
        max_ns: h.max(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_a_known_distribution() {
        let (mut rec, reader) = channel();
        // 1..=1000 us uniformly: p50 = 500 us, p99 = 990 us, max 1000 us (3 digits).
        for k in 1..=1000i64 {
            rec.record(k * 1000);
        }
        rec.hand_over();
        let p = reader.take();
        assert_eq!(p.count, 1000);
        let near = |a: u64, b: u64| (a as f64 / b as f64 - 1.0).abs() < 2e-3;
        assert!(near(p.p50_ns, 500_000), "{p:?}");
        assert!(near(p.p99_ns, 990_000), "{p:?}");
        assert!(near(p.max_ns, 1_000_000), "{p:?}");
    }

    #[test]
    fn nothing_is_lost_when_the_reader_is_late() {
        let (mut rec, reader) = channel();
        let mut taken = 0;
        for period in 0..20u64 {
            for _ in 0..100 {
                rec.record(5_000);
            }
            rec.hand_over();
            // The reader misses every other period: nothing may be lost, only delayed.
            if period % 2 == 1 {
                taken += reader.take().count;
            }
        }
        rec.hand_over();
        taken += reader.take().count;
        rec.hand_over();
        taken += reader.take().count;
        assert_eq!(taken, 2000);
    }

    #[test]
    fn the_run_total_holds_every_period() {
        let (mut rec, reader) = channel();
        // Two periods, 1..=1000 us then 1001..=2000 us: each period's own percentiles, and
        // over the run p50 = 1000 us, p99 = 1980 us, max 2000 us.
        for period in 0..2i64 {
            for k in 1..=1000i64 {
                rec.record((period * 1000 + k) * 1000);
            }
            rec.hand_over();
            let p = reader.take();
            assert_eq!(p.count, 1000);
            assert!(p.max_ns > (period as u64 * 1000 + 999) * 1000, "{p:?}");
        }
        let near = |a: u64, b: u64| (a as f64 / b as f64 - 1.0).abs() < 2e-3;
        let t = reader.run_total();
        assert_eq!(t.count, 2000);
        assert!(near(t.p50_ns, 1_000_000), "{t:?}");
        assert!(near(t.p99_ns, 1_980_000), "{t:?}");
        assert!(near(t.max_ns, 2_000_000), "{t:?}");
    }
}
