//! The numbers of one chain (count, drops, percentiles) and the comparison of navd's chain
//! with the baseline; the histogram's transport between processes (HdrHistogram V2 encoding,
//! as hexadecimal text in the consumer's JSON report).

use hdrhistogram::Histogram;
use hdrhistogram::serialization::{Deserializer, Serializer, V2Serializer};
use serde::{Deserialize, Serialize};

use crate::daemon::supervisor::RUN_OWN_WORK_TAG as NAVD_OWN_WORK_TAG;
use crate::ipc::abi::LatencyPercentiles;

/// Percentiles of a latency distribution (ns).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Percentiles {
    /// Median.
    pub p50_ns: u64,
    /// 90th percentile.
    pub p90_ns: u64,
    /// 99th percentile.
    pub p99_ns: u64,
    /// 99.9th percentile.
    pub p999_ns: u64,
    /// 99.99th percentile.
    pub p9999_ns: u64,
    /// Largest.
    pub max_ns: u64,
}

impl Percentiles {
    /// The quantiles reported, in the order of the fields (the maximum is the last).
    pub const QUANTILES: [f64; 5] = [0.5, 0.9, 0.99, 0.999, 0.9999];

    /// The percentiles of `h` (each the highest value equivalent to the one at its quantile,
    /// HdrHistogram's convention); all 0 for an empty histogram.
    pub fn of(h: &Histogram<u64>) -> Self {
        let q = |x: f64| {
            if h.is_empty() {
                0
            } else {
                h.value_at_quantile(x)
            }
        };
        Self {
            p50_ns: q(0.5),
            p90_ns: q(0.9),
            p99_ns: q(0.99),
            p999_ns: q(0.999),
            p9999_ns: q(0.9999),
            max_ns: if h.is_empty() {
                0
            } else {
                h.highest_equivalent(h.max())
            },
        }
    }

    /// The six values in field order.
    pub fn values(&self) -> [u64; 6] {
        [
            self.p50_ns,
            self.p90_ns,
            self.p99_ns,
            self.p999_ns,
            self.p9999_ns,
            self.max_ns,
        ]
    }
}

/// What one chain measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainSummary {
    /// Latencies recorded (solutions received after the warm-up).
    pub count: u64,
    /// IMU samples that should have produced a solution and whose solution never reached the
    /// consumer (lost anywhere in the chain): `expected - received`.
    pub drops: u64,
    /// Sequence numbers missing in the solution stream the consumer saw (part of `drops`).
    pub seq_gaps: u64,
    /// IMU samples the producer sent.
    pub sent: u64,
    /// Solutions the chain should deliver: `sent` minus the samples that by design give none
    /// (navd's first sample only starts the first increment interval).
    pub expected: u64,
    /// Solutions the consumer received (warm-up included).
    pub received: u64,
    /// The latency percentiles (after the warm-up).
    #[serde(flatten)]
    pub percentiles: Percentiles,
    /// The middle process's own work per sample (ns) over its whole run, every sample, as
    /// navd measures it: from the input in hand to the solution delivered to the subscribers,
    /// the sample loaned beforehand and the consumers woken afterwards (navd's pop to
    /// publish, the forwarder's sample received to solution sent); `null` where it gave none.
    pub own_work: Option<LatencyPercentiles>,
}

/// navd's own work per sample (pop to publish) from its log: the `over the run:` line it
/// writes when it stops, `p50 A p90 B p99 C p99.9 D max E us (n N)`
/// ([`crate::ipc::describe::percentiles_us`], microseconds to 0.1). `None` without such a
/// line or where it does not parse.
pub fn navd_own_work_from_log(log: &str) -> Option<LatencyPercentiles> {
    let line = log.lines().rev().find(|l| l.contains(NAVD_OWN_WORK_TAG))?;
    let rest = &line[line.find(NAVD_OWN_WORK_TAG)? + NAVD_OWN_WORK_TAG.len()..];
    let mut t = rest.split_whitespace();
    let mut us = |name: &str| -> Option<u64> {
        (t.next()? == name).then_some(())?;
        let v: f64 = t.next()?.parse().ok()?;
        (v.is_finite() && v >= 0.0).then(|| (v * 1e3).round() as u64)
    };
    let (p50_ns, p90_ns, p99_ns, p999_ns, max_ns) =
        (us("p50")?, us("p90")?, us("p99")?, us("p99.9")?, us("max")?);
    (t.next()? == "us").then_some(())?;
    let count = t.next()?.strip_prefix("(n")?;
    let count = if count.is_empty() { t.next()? } else { count };
    let count = count.trim_end_matches([')', ';']).parse().ok()?;
    Some(LatencyPercentiles {
        count,
        p50_ns,
        p90_ns,
        p99_ns,
        p999_ns,
        max_ns,
    })
}

impl ChainSummary {
    /// The summary of `received` solutions of `expected`, `seq_gaps` missing in the stream,
    /// the latencies in `h`.
    pub fn new(h: &Histogram<u64>, sent: u64, expected: u64, received: u64, seq_gaps: u64) -> Self {
        Self {
            count: h.len(),
            drops: expected.saturating_sub(received),
            seq_gaps,
            sent,
            expected,
            received,
            percentiles: Percentiles::of(h),
            own_work: None,
        }
    }
}

/// navd's chain against the baseline, percentile by percentile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// navd minus baseline (ns; negative where the baseline was slower).
    pub difference: SignedPercentiles,
    /// navd divided by baseline.
    pub ratio: RatioPercentiles,
}

/// Percentile differences (ns).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct SignedPercentiles {
    pub p50_ns: i64,
    pub p90_ns: i64,
    pub p99_ns: i64,
    pub p999_ns: i64,
    pub p9999_ns: i64,
    pub max_ns: i64,
}

/// Percentile ratios (`NaN`, written as JSON `null`, where the baseline's value is 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct RatioPercentiles {
    pub p50: f64,
    pub p90: f64,
    pub p99: f64,
    pub p999: f64,
    pub p9999: f64,
    pub max: f64,
}

impl Comparison {
    /// `navd - baseline` and `navd / baseline` for every percentile.
    pub fn of(navd: &Percentiles, baseline: &Percentiles) -> Self {
        let n = navd.values();
        let b = baseline.values();
        let d: [i64; 6] = std::array::from_fn(|i| n[i] as i64 - b[i] as i64);
        let r: [f64; 6] = std::array::from_fn(|i| {
            if b[i] == 0 {
                f64::NAN
            } else {
                n[i] as f64 / b[i] as f64
            }
        });
        Self {
            difference: SignedPercentiles {
                p50_ns: d[0],
                p90_ns: d[1],
                p99_ns: d[2],
                p999_ns: d[3],
                p9999_ns: d[4],
                max_ns: d[5],
            },
            ratio: RatioPercentiles {
                p50: r[0],
                p90: r[1],
                p99: r[2],
                p999: r[3],
                p9999: r[4],
                max: r[5],
            },
        }
    }
}

/// The histogram in HdrHistogram's V2 encoding, as lowercase hexadecimal text.
pub fn encode_histogram(h: &Histogram<u64>) -> String {
    let mut bytes = Vec::new();
    V2Serializer::new()
        .serialize(h, &mut bytes)
        .expect("serializing into memory");
    let mut text = String::with_capacity(2 * bytes.len());
    for b in bytes {
        text.push_str(&format!("{b:02x}"));
    }
    text
}

/// The histogram of [`encode_histogram`]'s text.
pub fn decode_histogram(text: &str) -> Result<Histogram<u64>, String> {
    if text.len() % 2 != 0 || !text.is_ascii() {
        return Err("histogram: not hexadecimal text of whole bytes".into());
    }
    let bytes = (0..text.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&text[i..i + 2], 16))
        .collect::<Result<Vec<u8>, _>>()
        .map_err(|e| format!("histogram: {e}"))?;
    Deserializer::new()
        .deserialize(&mut bytes.as_slice())
        .map_err(|e| format!("histogram: {e:?}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::latency_bench::record::new_histogram;

    #[test]
    fn percentiles_of_a_known_distribution() {
        // 1..=10_000 us once each: the q-quantile is q * 10_000 us (to 3 digits).
        let mut h = new_histogram();
        for us in 1..=10_000u64 {
            h.record(us * 1_000).unwrap();
        }
        let p = Percentiles::of(&h);
        for (got, q) in p.values().iter().zip(Percentiles::QUANTILES) {
            let want = (q * 10_000.0).round() as u64 * 1_000;
            assert!(h.equivalent(*got, want), "q {q}: {got} vs {want}");
        }
        assert!(h.equivalent(p.max_ns, 10_000_000));
        assert!(p.values().windows(2).all(|w| w[0] <= w[1]));
        assert_eq!(Percentiles::of(&new_histogram()).values(), [0; 6]);
    }

    #[test]
    fn navd_own_work_is_read_back_from_its_stop_line() {
        // The line as navd's supervisor writes it, values to 0.1 us as printed.
        let own = LatencyPercentiles {
            count: 599_999,
            p50_ns: 1_400,
            p90_ns: 4_900,
            p99_ns: 9_700,
            p999_ns: 14_700,
            max_ns: 688_600,
        };
        let arrival = LatencyPercentiles {
            count: 7,
            ..Default::default()
        };
        let log = format!(
            "2026-12-19T02:14:08Z  INFO navd::daemon::supervisor: stopped: running\n\
             2026-12-19T02:14:08Z  INFO navd::daemon::supervisor: {NAVD_OWN_WORK_TAG}{}; \
             IMU arrival to publish {}\n",
            crate::ipc::describe::percentiles_us(&own),
            crate::ipc::describe::percentiles_us(&arrival)
        );
        assert_eq!(navd_own_work_from_log(&log), Some(own));
        assert_eq!(navd_own_work_from_log("navd running\n"), None);
        let cut = log.replace(" max 688.6", "");
        assert_eq!(navd_own_work_from_log(&cut), None);
    }

    #[test]
    fn the_histogram_survives_its_text_encoding_exactly() {
        let mut h = new_histogram();
        for v in [1u64, 17, 999, 1_000, 123_456, 999_999_999] {
            h.record_n(v, v % 7 + 1).unwrap();
        }
        let back = decode_histogram(&encode_histogram(&h)).unwrap();
        assert_eq!(back, h);
        assert!(decode_histogram("abc").is_err());
        assert!(decode_histogram("zz").is_err());
    }

    #[test]
    fn difference_and_ratio() {
        let b = Percentiles {
            p50_ns: 10,
            p90_ns: 20,
            p99_ns: 40,
            p999_ns: 80,
            p9999_ns: 0,
            max_ns: 100,
        };
        let n = Percentiles {
            p50_ns: 15,
            p90_ns: 20,
            p99_ns: 20,
            p999_ns: 160,
            p9999_ns: 5,
            max_ns: 300,
        };
        let c = Comparison::of(&n, &b);
        assert_eq!(c.difference.p50_ns, 5);
        assert_eq!(c.difference.p99_ns, -20);
        assert_eq!(c.ratio.p50, 1.5);
        assert_eq!(c.ratio.p90, 1.0);
        assert_eq!(c.ratio.p999, 2.0);
        assert!(c.ratio.p9999.is_nan());
        assert_eq!(c.ratio.max, 3.0);
    }
}
