//! The consumer: receives every `NavSolution` on `<prefix>/solution` (from navd or the
//! forwarder) and records `t_receive - t_imu_send_ns` ([`LatencyRecorder`]), where
//! `t_receive` is read right after the solution was copied out of shared memory.
//!
//! It is ready (creates its ready file) once a publisher is connected to the service, so that
//! the producer starts only when the whole chain exists. At a stop it takes what is already
//! in its buffer and returns its report.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use serde::{Deserialize, Serialize};

use super::{SLICE, mark_ready};
use crate::daemon::clock::monotonic_ns;
use crate::ipc::{IpcSettings, NavdNode, SolutionSubscriber};
use crate::latency_bench::record::LatencyRecorder;
use crate::latency_bench::summary::encode_histogram;
use crate::latency_bench::{BenchError, HopWait};

/// What the consumer received.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ConsumerReport {
    /// Solutions received (warm-up included).
    pub received: u64,
    /// Sequence numbers missing in the stream.
    pub seq_missing: u64,
    /// Solutions whose sequence number did not move forward.
    pub seq_backwards: u64,
    /// Solutions without a send time.
    pub unstamped: u64,
    /// Solutions received in the warm-up (not recorded).
    pub in_warmup: u64,
    /// The recorded latencies ([`encode_histogram`]).
    pub histogram: String,
}

/// Receives until `stop` is set.
pub fn run(
    settings: &IpcSettings,
    wait: HopWait,
    warmup_ns: i64,
    ready_file: Option<&Path>,
    stop: &AtomicBool,
) -> Result<ConsumerReport, BenchError> {
    let node = NavdNode::new(settings, "navd-latency-consumer")?;
    let subscriber = SolutionSubscriber::new(&node)?;
    while subscriber.publisher_count() == 0 {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    if let Some(f) = ready_file {
        mark_ready(f)?;
    }
    let mode = wait.ipc_mode();
    let mut rec = LatencyRecorder::new(warmup_ns);
    while !stop.load(Ordering::Relaxed) {
        if let Some(s) = subscriber.receive(mode, SLICE)? {
            let now = monotonic_ns();
            rec.record(s.seq, s.t_imu_ns, s.t_imu_send_ns, now);
        }
    }
    while let Some(s) = subscriber.try_receive()? {
        rec.record(s.seq, s.t_imu_ns, s.t_imu_send_ns, monotonic_ns());
    }
    Ok(ConsumerReport {
        received: rec.received,
        seq_missing: rec.seq_missing,
        seq_backwards: rec.seq_backwards,
        unstamped: rec.unstamped,
        in_warmup: rec.in_warmup,
        histogram: encode_histogram(rec.histogram()),
    })
}
