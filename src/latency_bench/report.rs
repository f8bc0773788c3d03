//! The results of a run: the table printed on stdout and the JSON document (`--json`).
//!
//! JSON keys: `parameters` (the run's options), `navd` and `baseline` (each [`ChainSummary`]:
//! `count`, `drops`, `seq_gaps`, `sent`, `expected`, `received`, `p50_ns`, `p90_ns`,
//! `p99_ns`, `p999_ns`, `p9999_ns`, `max_ns`, and `own_work`: the middle process's own work
//! per sample, `count`, `p50_ns`, `p90_ns`, `p99_ns`, `p999_ns`, `max_ns`, or `null`),
//! `difference` (navd minus baseline, ns, keys as the percentiles) and `ratio` (navd over
//! baseline: `p50` ... `max`); a chain not run and the comparison without both chains are
//! `null`.

use serde::Serialize;

use super::chain::RunOptions;
use super::navd_config::NavdCpus;
use super::summary::{RatioPercentiles, SignedPercentiles};
use super::{ChainSummary, Comparison};

/// The run's options as written in the JSON document.
#[derive(Debug, Clone, Serialize)]
pub struct Parameters {
    /// IMU samples per second.
    pub rate_hz: f64,
    /// Producer's duration (s).
    pub duration_s: f64,
    /// Left out at the start (s).
    pub warmup_s: f64,
    /// Waiting mode of every hop.
    pub wait: String,
    /// Spin window of `hybrid` (us).
    pub spin_us: u64,
    /// The producer's pacing spin window (us).
    pub producer_spin_us: u64,
    /// CPU of the producer.
    pub cpu_producer: Option<usize>,
    /// CPU of navd and the forwarder.
    pub cpu_navd: Option<usize>,
    /// CPU of each of navd's threads (`ingest`, `mechanization`, `aiding`; `null`: as
    /// `cpu_navd`).
    pub cpu_navd_threads: NavdCpus,
    /// CPU of the consumer.
    pub cpu_consumer: Option<usize>,
    /// `SCHED_FIFO` priority.
    pub rt_priority: Option<i32>,
    /// Subscriber buffer of the IMU and solution services (`null`: the defaults, 256 and 64).
    pub buffer: Option<usize>,
    /// Which chains ran: `both`, `navd` or `baseline`.
    pub only: String,
    /// CPUs online on the machine.
    pub cpus_online: usize,
}

impl Parameters {
    /// The parameters of `opts`.
    pub fn new(opts: &RunOptions, only: &str) -> Self {
        Self {
            rate_hz: opts.rate_hz,
            duration_s: opts.duration_s,
            warmup_s: opts.warmup_s,
            wait: opts.wait.name().to_owned(),
            spin_us: opts.wait.spin_us,
            producer_spin_us: opts.producer_spin_us,
            cpu_producer: opts.cpu_producer,
            cpu_navd: opts.cpu_navd,
            cpu_navd_threads: opts.cpu_navd_threads,
            cpu_consumer: opts.cpu_consumer,
            rt_priority: opts.rt_priority,
            buffer: opts.buffer,
            only: only.to_owned(),
            cpus_online: std::thread::available_parallelism().map_or(0, |n| n.get()),
        }
    }
}

/// The JSON document of a run.
#[derive(Debug, Clone, Serialize)]
pub struct Document {
    /// The options.
    pub parameters: Parameters,
    /// navd's chain.
    pub navd: Option<ChainSummary>,
    /// The baseline chain.
    pub baseline: Option<ChainSummary>,
    /// navd minus baseline.
    pub difference: Option<SignedPercentiles>,
    /// navd over baseline.
    pub ratio: Option<RatioPercentiles>,
}

impl Document {
    /// The document of the chains that ran.
    pub fn new(
        parameters: Parameters,
        navd: Option<ChainSummary>,
        baseline: Option<ChainSummary>,
    ) -> Self {
        let cmp = match (&navd, &baseline) {
            (Some(n), Some(b)) => Some(Comparison::of(&n.percentiles, &b.percentiles)),
            _ => None,
        };
        Self {
            parameters,
            navd,
            baseline,
            difference: cmp.map(|c| c.difference),
            ratio: cmp.map(|c| c.ratio),
        }
    }

    /// The table: one row per chain (percentiles in us), the difference and the ratio.
    pub fn table(&self) -> String {
        let mut t = String::new();
        t.push_str(&format!(
            "{:<10} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>7}\n",
            "us", "p50", "p90", "p99", "p99.9", "p99.99", "max", "count", "drops"
        ));
        let us = |ns: f64| format!("{:.1}", ns * 1e-3);
        for (name, s) in [("navd", &self.navd), ("baseline", &self.baseline)] {
            if let Some(s) = s {
                let v = s.percentiles.values();
                t.push_str(&format!("{name:<10}"));
                for x in v {
                    t.push_str(&format!(" {:>9}", us(x as f64)));
                }
                t.push_str(&format!(" {:>9} {:>7}\n", s.count, s.drops));
            }
        }
        if let Some(d) = &self.difference {
            t.push_str(&format!("{:<10}", "difference"));
            for x in [
                d.p50_ns, d.p90_ns, d.p99_ns, d.p999_ns, d.p9999_ns, d.max_ns,
            ] {
                t.push_str(&format!(" {:>9}", us(x as f64)));
            }
            t.push('\n');
        }
        if let Some(r) = &self.ratio {
            t.push_str(&format!("{:<10}", "ratio"));
            for x in [r.p50, r.p90, r.p99, r.p999, r.p9999, r.max] {
                t.push_str(&format!(" {:>9}", format!("{x:.2}")));
            }
            t.push('\n');
        }
        let own: Vec<_> = [("navd", &self.navd), ("baseline", &self.baseline)]
            .into_iter()
            .filter_map(|(name, s)| Some((name, s.as_ref()?.own_work?)))
            .collect();
        if !own.is_empty() {
            t.push_str(&format!(
                "\nown work per sample (navd: pop to publish; baseline: received to sent)\n\
                 {:<10} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}\n",
                "us", "p50", "p90", "p99", "p99.9", "max", "count"
            ));
            for (name, o) in own {
                t.push_str(&format!("{name:<10}"));
                for x in [o.p50_ns, o.p90_ns, o.p99_ns, o.p999_ns, o.max_ns] {
                    t.push_str(&format!(" {:>9}", us(x as f64)));
                }
                t.push_str(&format!(" {:>9}\n", o.count));
            }
        }
        t
    }
}
