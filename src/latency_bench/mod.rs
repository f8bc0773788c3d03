//! End-to-end latency measurement of the daemon (`navd-latency`): an IMU producer, the real
//! `navd` and a solution consumer as separate processes, against a baseline chain in which a
//! bare forwarder takes navd's place (same producer, same consumer, same iceoryx2 hops, no
//! navigation), so that navd's own cost is the difference of the two.
//!
//! ```text
//!   navd chain:      producer ──<p>/imu──► navd ───────<p>/solution──► consumer
//!   baseline chain:  producer ──<q>/imu──► forwarder ──<q>/solution──► consumer
//! ```
//!
//! The latency of one solution is `t_receive - t_imu_send_ns`: from just before the producer
//! sent the IMU sample to just after the consumer copied the solution out (both
//! `CLOCK_MONOTONIC`, one machine).
//!
//! - [`record`]: the consumer's recorder (histogram, warm-up, sequence gaps).
//! - [`summary`]: a chain's numbers (count, drops, percentiles) and the comparison of two.
//! - [`hops`]: the loops of the three helper processes (producer, forwarder, consumer).
//! - [`sched`]: CPU pinning and `SCHED_FIFO` of a helper process.
//! - [`navd_config`]: the daemon's configuration for a run.
//! - [`chain`]: starting, synchronising and stopping the processes of one chain
//!   ([`process`]: one child process).
//! - [`report`]: the table and the JSON document; [`plot`]: the latency CDF.

pub mod chain;
pub mod error;
pub mod hops;
pub mod navd_config;
pub mod plot;
pub mod process;
pub mod record;
pub mod report;
pub mod sched;
pub mod summary;

pub use error::BenchError;
pub use summary::{ChainSummary, Comparison, Percentiles};

use crate::daemon::wait::WaitKind;
use crate::ipc::{IpcSettings, WaitMode};

/// The service settings of every process of a chain: the defaults with `prefix`, and with
/// `buffer` (if given) as the subscriber buffer of `<prefix>/imu` and `<prefix>/solution`
/// (a larger buffer rides out longer stalls of a consumer on a loaded machine without a drop;
/// it does not change the latency of a sample that is not dropped).
pub fn run_settings(prefix: &str, buffer: Option<usize>) -> IpcSettings {
    let mut s = IpcSettings::with_prefix(prefix);
    if let Some(b) = buffer {
        s.imu.subscriber_buffer = b;
        s.solution.subscriber_buffer = b;
    }
    s
}

/// How every hop waits for its input: the consumer and the forwarder through
/// [`crate::ipc::TopicSubscriber::receive`], navd's ingest and mechanization threads through
/// their `[threads.*] wait`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HopWait {
    /// Block, spin or hybrid.
    pub kind: WaitKind,
    /// The spin window of `Hybrid` (us).
    pub spin_us: u64,
}

impl HopWait {
    /// The subscriber's waiting mode: `Block`, `BusyPoll` or `SpinThenBlock { spin_us }`.
    pub fn ipc_mode(&self) -> WaitMode {
        match self.kind {
            WaitKind::Block => WaitMode::Block,
            WaitKind::Spin => WaitMode::BusyPoll,
            WaitKind::Hybrid => WaitMode::SpinThenBlock {
                spin_us: self.spin_us,
            },
        }
    }

    /// The name used on the command line and in navd's configuration.
    pub fn name(&self) -> &'static str {
        match self.kind {
            WaitKind::Block => "block",
            WaitKind::Spin => "spin",
            WaitKind::Hybrid => "hybrid",
        }
    }
}
