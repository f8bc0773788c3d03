//! The IMU ingest thread: owns the IMU source, checks every sample, stamps its arrival and
//! pushes it into the bounded lock-free queue to the mechanization thread.
//!
//! Checks ([`IncrementBuilder`]): finite values, within the configured range, time moving
//! forward, no gap longer than the limit; rates are turned into increments here. A rejected
//! sample is counted by reason and logged at a limited rate; it never reaches the queue. A
//! full queue drops the sample and counts it (a sensor cannot wait), except for sources that
//! can wait (a file read as fast as possible), which wait for room.
//!
//! Silence: the thread publishes the arrival time of each sample and the silence limit
//! (`silence_periods` nominal periods of its source) in [`Shared`]; the mechanization thread
//! sets [`Shared::imu_lost`] when the limit passes, and this thread clears it at the next
//! sample.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use crate::imu::{ImuLimits, IncrementBuilder, SampleError};

use super::clock::monotonic_ns;
use super::ratelog::LogLimiter;
use super::shared::{QueuedSample, Shared};
use super::solution::SampleMeta;
use super::source::{ImuPoll, ImuSource, SourceError};
use super::wait::Wake;

/// Settings of the ingest thread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IngestParams {
    /// Sample checks.
    pub limits: ImuLimits,
    /// Periods without a sample before the IMU counts as lost.
    pub silence_periods: f64,
}

/// Runs the ingest loop until a stop is requested or the source ends or fails.
pub fn run(
    mut source: Box<dyn ImuSource>,
    shared: Arc<Shared>,
    wake_mech: Wake,
    params: IngestParams,
) -> Result<(), SourceError> {
    let name = source.describe();
    let period_s = 1.0 / source.nominal_rate_hz().max(1e-3);
    let silence_period_s = 1.0 / source.silence_rate_hz().max(1e-3);
    let silence_ns = (params.silence_periods * silence_period_s * 1e9) as i64;
    // Wake at least once per period and every 20 ms, so that a stop request is seen within
    // 20 ms (the source's wait, a socket receive for iceoryx2, cannot be woken from outside).
    let timeout = Duration::from_secs_f64(period_s.clamp(1e-4, 0.02));
    let mut builder = IncrementBuilder::new(params.limits);
    let mut reject_log = LogLimiter::new(10, 1.0);
    let mut full_log = LogLimiter::new(3, 1.0);
    let mut lost_log = LogLimiter::new(3, 1.0);
    let mut back_log = LogLimiter::new(3, 1.0);
    let mut last_seq: Option<u64> = None;
    let mut rejected_total = 0u64;
    let c = &shared.ingest;
    c.last_arrival_ns.store(monotonic_ns(), Ordering::Relaxed);
    shared
        .silence_ns
        .store(silence_ns.max(1), Ordering::Release);
    tracing::info!(source = %name, rate_hz = 1.0 / period_s, "IMU ingest running");
    while !shared.stopping() {
        let input = match source.next(timeout)? {
            ImuPoll::Sample(s) => s,
            // Silence is detected by the mechanization thread, whose wait ends on time (the
            // source's wait may overrun: iceoryx2's listener times out in kernel ticks).
            ImuPoll::Timeout => continue,
            ImuPoll::End => {
                tracing::info!(source = %name, "IMU source ended");
                shared.imu_ended.store(true, Ordering::Release);
                wake_mech.wake();
                return Ok(());
            }
        };
        let now = monotonic_ns();
        c.last_arrival_ns.store(now, Ordering::Release);
        c.received.add(1);
        if shared.imu_lost.load(Ordering::Relaxed) {
            shared.imu_lost.store(false, Ordering::Release);
            if let Some(suppressed) = back_log.allow(now) {
                tracing::info!(source = %name, suppressed, "IMU back");
            }
        }
        if let Some(seq) = input.seq {
            if let Some(prev) = last_seq {
                let expected = prev.wrapping_add(1);
                if seq != expected {
                    c.seq_gaps.add(1);
                }
                // A jump forward is samples lost before navd (the driver's or iceoryx2's
                // buffer); a sequence that goes back is a driver that restarted.
                if seq > expected {
                    let lost = seq - expected;
                    c.seq_lost.add(lost);
                    if let Some(suppressed) = lost_log.allow(now) {
                        tracing::warn!(
                            source = %name,
                            lost,
                            suppressed,
                            "IMU samples lost before navd (gap in the driver's sequence numbers)"
                        );
                    }
                }
            }
            last_seq = Some(seq);
        }
        let inc = match builder.push(&input.sample) {
            Ok(Some(inc)) => inc,
            Ok(None) => continue,
            Err(e) => {
                let k = match e {
                    SampleError::NonFinite { .. } => 0,
                    SampleError::OutOfRange { .. } => 1,
                    SampleError::TimeNotIncreasing { .. } => 2,
                    SampleError::GapTooLong { .. } => 3,
                };
                c.rejected[k].add(1);
                rejected_total += 1;
                if let Some(suppressed) = reject_log.allow(now) {
                    tracing::warn!(source = %name, suppressed, "IMU sample rejected: {e}");
                }
                continue;
            }
        };
        let item = QueuedSample {
            inc,
            meta: SampleMeta {
                t_arrival_ns: now,
                t_send_ns: input.t_send_ns,
                gps: input.gps,
                rejected_imu_samples: rejected_total,
            },
        };
        let mut item = Some(item);
        while let Some(it) = item.take() {
            match shared.imu_queue.push(it) {
                Ok(()) => {}
                Err(back) if source.can_wait() && !shared.stopping() => {
                    wake_mech.wake();
                    std::thread::yield_now();
                    item = Some(back);
                }
                Err(_) => {
                    c.queue_full.add(1);
                    if let Some(suppressed) = full_log.allow(now) {
                        tracing::warn!(source = %name, suppressed, "IMU queue full: sample dropped");
                    }
                }
            }
        }
        c.queue_high_water.max(shared.imu_queue.len() as u64);
        wake_mech.wake();
    }
    Ok(())
}
