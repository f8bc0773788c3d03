//! The aiding thread: owns the error-state filter and the aiding sources; follows the
//! mechanization thread's epoch records, fuses every measurement at its own time and sends
//! the corrections back through a lock-free queue.
//!
//! Per record, in order (the order of [`crate::replay::aided::run_aided`], so that a replay
//! source gives the numbers of `navd-replay`): the measurements the sources have for this
//! epoch ([`AidSource::poll`]), the record, the filter up to its horizon, the corrections to
//! the mechanization thread, and the latest filter view.

use std::sync::Arc;
use std::time::Duration;

use crate::filter::aiding::FilteredEpoch;
use crate::filter::navigator::AnyAiding;
use crate::filter::records::Correction;
use crate::measurements::Aid;

use super::clock::monotonic_ns;
use super::ratelog::LogLimiter;
use super::shared::{FilterSummary, Shared};
use super::solution::FilterView;
use super::source::AidSource;
use super::wait::Waiter;

/// Runs the aiding loop until a stop is requested, or the mechanization thread has stopped and
/// every record is processed.
///
/// Without records the thread waits up to `period` (the mechanization thread does not wake
/// it per record; see [`super::mech`]), then takes every record that has arrived.
pub fn run(
    mut filter: AnyAiding,
    mut sources: Vec<Box<dyn AidSource>>,
    shared: Arc<Shared>,
    waiter: Waiter,
    period: Duration,
) {
    waiter.register();
    let c = &shared.aiding;
    let mut aids: Vec<Aid> = Vec::with_capacity(64);
    let mut corrections: Vec<Correction> = Vec::with_capacity(16);
    let mut epochs: Vec<FilteredEpoch> = Vec::with_capacity(64);
    let mut invalid_log = LogLimiter::new(10, 1.0);
    let mut view = FilterView::NONE;
    let mut observability = [f64::NAN; 21];
    let mut last_summary = 0i64;
    let states = filter.states();
    let mut live: Vec<bool> = vec![true; sources.len()];
    for s in &sources {
        tracing::info!(source = %s.describe(), "aiding source");
    }
    loop {
        waiter.wait_until(
            || {
                !shared.record_queue.is_empty()
                    || shared.stopping()
                    || shared.mech_done.load(std::sync::atomic::Ordering::Relaxed)
            },
            period,
        );
        if shared.stopping() {
            break;
        }
        while let Some(rec) = shared.record_queue.pop() {
            for (k, src) in sources.iter_mut().enumerate() {
                if !live[k] {
                    continue;
                }
                if let Err(e) = src.poll(rec.raw.t, &mut aids) {
                    tracing::error!(source = %src.describe(), "aiding source failed, closed: {e}");
                    c.source_errors.add(1);
                    live[k] = false;
                }
            }
            for a in aids.drain(..) {
                c.aids_received.add(1);
                if matches!(a, Aid::Gnss(_)) {
                    c.gnss_received.add(1);
                }
                if !a.is_valid()
                    && let Some(suppressed) = invalid_log.allow(monotonic_ns())
                {
                    tracing::warn!(suppressed, "invalid measurement dropped: {a:?}");
                }
                filter.push_aid(a);
            }
            filter.push_record(rec);
            filter.run();
            filter.drain_corrections_into(&mut corrections);
            for corr in corrections.drain(..) {
                if shared.correction_queue.push(corr).is_err() {
                    c.correction_queue_full.add(1);
                }
            }
            filter.drain_epochs_into(&mut epochs);
            if let Some(last) = epochs.last() {
                view = FilterView::of(last);
                observability = last.observability;
                shared.view_queue.force_push(view);
            }
            epochs.clear();
            c.records.add(1);
            let now = monotonic_ns();
            if now - last_summary >= 100_000_000 {
                last_summary = now;
                shared.summary_queue.force_push(FilterSummary {
                    stats: filter.stats(),
                    view,
                    observability,
                    states,
                });
            }
        }
        if shared.mech_done.load(std::sync::atomic::Ordering::Acquire)
            && shared.record_queue.is_empty()
        {
            break;
        }
    }
    shared.summary_queue.force_push(FilterSummary {
        stats: filter.stats(),
        view,
        observability,
        states,
    });
}
