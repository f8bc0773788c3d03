//! The mechanization thread: pops IMU increments, applies the aiding thread's corrections at
//! their epochs (never waiting for them), integrates, hands the epoch record to the aiding
//! thread and publishes the solution.
//!
//! Per sample, in order, on the path from pop to publish: take the corrections that have
//! arrived (a lock-free queue, no waiting); [`Nominal::step`] (sensor-error removal,
//! mechanization, due corrections); build and publish the solution every `solution_every`
//! samples. Then, off that path: record the own-work latency (pop to publish: until the
//! solution is delivered to the subscribers) and the arrival-to-publish latency; wake blocked
//! consumers (the event notification, a system call); push the record to the aiding thread
//! (a full queue drops it and counts); take the latest filter view, which the next solutions
//! carry. The record and the view wait until after the publish because nobody waits for them
//! within a sample: the aiding thread takes records every aiding period, and a view is already
//! milliseconds old when it arrives. Nothing here allocates, locks or makes a system call
//! except the publish and the wake: the aiding thread is not woken per record (it runs every
//! aiding period, or at once when the record queue is half full).
//!
//! Lock-step (a recording as the source: no real-time deadline): a correction issued when the
//! aiding thread processes the record at `t_r` takes effect at the first epoch at or after
//! `t_r + apply_delay_s`. Before stepping the epoch at `t`, the thread waits until the aiding
//! thread has processed every record with `t_r + apply_delay_s <= t` ([`Shared::records_done`]),
//! so that no correction is ever late and the stream equals `navd-replay`'s at any speed. The
//! threads still overlap by `apply_delay_s` of records. Live sources never wait.
//!
//! Silence: while the queue is empty the thread waits at most until the IMU's silence limit
//! (the ingest thread's last arrival plus `silence_periods` sample periods); if nothing came
//! by then it sets [`Shared::imu_lost`] and publishes the last solution once more, marked
//! `IMU_LOST` and `INVALID`. Its own wait ends on time, whatever the source's wait does.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use crate::filter::nominal::Nominal;
use crate::ipc::abi::{NavSolution, solution_flags};

use super::clock::monotonic_ns;
use super::latency::Recorder;
use super::phase::{PhaseClock, PhaseTimer};
use super::shared::Shared;
use super::solution::{FilterView, solution};
use super::wait::{Waiter, Wake};

/// Where solutions go (the iceoryx2 publisher in the daemon; a collector in tests).
pub trait SolutionSink {
    /// Publishes one solution (delivered to the subscribers); false if it could not be sent
    /// (counted, never retried).
    fn publish(&mut self, s: &NavSolution) -> bool;

    /// Wakes consumers blocked waiting for a solution (called after `publish`, outside the
    /// thread's own-work measurement: a system call whose cost is the consumers' wake-up).
    fn wake(&mut self) {}
}

/// Latency recorders of the mechanization thread.
#[derive(Debug)]
pub struct MechLatency {
    /// Pop to publish (the thread's own work).
    pub own: Recorder,
    /// Ingest arrival to publish.
    pub arrival: Recorder,
}

/// Runs the mechanization loop until a stop is requested, or the IMU source has ended and the
/// queue is empty.
pub fn run(
    mut nominal: Nominal,
    sink: &mut dyn SolutionSink,
    shared: Arc<Shared>,
    waiter: Waiter,
    wake_aiding: Wake,
    mut latency: MechLatency,
    lockstep: Option<f64>,
) {
    waiter.register();
    let mut lock = lockstep.map(|d| LockStep::new(d, shared.record_queue.capacity()));
    let c = &shared.mech;
    let mut view = FilterView::NONE;
    let mut seq = 0u64;
    let mut last: Option<NavSolution> = None;
    let mut lost_announced = false;
    let mut last_hand_over = monotonic_ns();
    let mut epochs = 0u64;
    let mut lost_log = super::ratelog::LogLimiter::new(3, 1.0);
    let mut phases = PhaseTimer::new();
    loop {
        let ready = || {
            !shared.imu_queue.is_empty()
                || shared.stopping()
                || shared.imu_lost.load(Ordering::Relaxed) != lost_announced
                || shared.imu_ended.load(Ordering::Relaxed)
        };
        waiter.wait_until(ready, wait_limit(&shared));
        if shared.stopping() {
            break;
        }
        check_silence(&shared, &mut lost_log);
        while let Some(s) = shared.imu_queue.pop() {
            if let Some(l) = lock.as_mut() {
                l.wait_for_aiding(s.inc.t, &shared, &waiter, &wake_aiding);
            }
            let t0 = monotonic_ns();
            // Phase marks (feature `phase-timer`; without it they read no clock).
            let mut marks = [0i64; 7];
            marks[0] = t0;
            while let Some(corr) = shared.correction_queue.pop() {
                nominal.push_correction(corr);
            }
            marks[1] = PhaseClock::now();
            let rec = nominal.step(&s.inc);
            marks[2] = PhaseClock::now();
            epochs += 1;
            let publishing = epochs % shared.solution_every.load(Ordering::Relaxed) == 0;
            if publishing {
                let mut sol = solution(&rec, &view, &s.meta, 0);
                sol.seq = seq;
                seq += 1;
                sol.t_publish_ns = monotonic_ns();
                marks[3] = sol.t_publish_ns;
                let sent = sink.publish(&sol);
                let t1 = monotonic_ns();
                marks[4] = t1;
                latency.own.record(t1 - t0);
                latency.arrival.record(t1 - s.meta.t_arrival_ns);
                sink.wake();
                marks[5] = PhaseClock::now();
                if sent {
                    c.published.add(1);
                } else {
                    c.publish_failed.add(1);
                }
                last = Some(sol);
            }
            let t_rec = rec.raw.t;
            match shared.record_queue.push(rec) {
                Ok(()) => {
                    if let Some(l) = lock.as_mut() {
                        l.pushed(t_rec);
                    }
                    let len = shared.record_queue.len();
                    c.record_queue_high_water.max(len as u64);
                    // The aiding thread wakes by itself every aiding period; waking it here
                    // would put a system call on every sample. Only a filling queue does.
                    if 2 * len >= shared.record_queue.capacity() {
                        wake_aiding.wake();
                    }
                }
                Err(_) => c.record_queue_full.add(1),
            }
            while let Some(v) = shared.view_queue.pop() {
                view = v;
            }
            c.epochs.set(epochs);
            let ns = nominal.stats();
            c.corrections_applied.set(ns.applied);
            c.corrections_late.set(ns.late);
            c.corrections_dropped.set(ns.dropped);
            lost_announced = false;
            if publishing {
                marks[6] = PhaseClock::now();
                phases.record(&marks);
            }
            if t0 - last_hand_over >= 250_000_000 {
                latency.own.hand_over();
                latency.arrival.hand_over();
                last_hand_over = t0;
            }
        }
        // The IMU fell silent: say so once, with the last solution marked lost and invalid.
        let lost = shared.imu_lost.load(Ordering::Acquire);
        if lost && !lost_announced {
            lost_announced = true;
            if let Some(mut sol) = last {
                sol.flags |= solution_flags::IMU_LOST | solution_flags::INVALID;
                sol.flags &= !(solution_flags::ALIGNED | solution_flags::GNSS_AIDED);
                sol.seq = seq;
                seq += 1;
                sol.t_publish_ns = monotonic_ns();
                if sink.publish(&sol) {
                    c.published.add(1);
                } else {
                    c.publish_failed.add(1);
                }
                sink.wake();
            }
        }
        let now = monotonic_ns();
        if now - last_hand_over >= 250_000_000 {
            latency.own.hand_over();
            latency.arrival.hand_over();
            last_hand_over = now;
        }
        if shared.imu_ended.load(Ordering::Acquire) && shared.imu_queue.is_empty() {
            break;
        }
    }
    phases.log();
    // The aiding thread finishes the records it has, then stops.
    shared.mech_done.store(true, Ordering::Release);
    wake_aiding.wake();
}

/// The mechanization thread's side of the lock-step: the records queued and not yet known to
/// be processed, with their sequence numbers (a ring reserved at the start: no allocation).
#[derive(Debug)]
struct LockStep {
    apply_delay_s: f64,
    queued: std::collections::VecDeque<(u64, f64)>,
    capacity: usize,
    pushed: u64,
    /// Records the aiding thread must have processed before the next epoch.
    needed: u64,
}

impl LockStep {
    fn new(apply_delay_s: f64, record_queue: usize) -> Self {
        // The aiding thread holds at most the queue's records besides those listed here.
        let capacity = 2 * record_queue + 16;
        Self {
            apply_delay_s,
            queued: std::collections::VecDeque::with_capacity(capacity),
            capacity,
            pushed: 0,
            needed: 0,
        }
    }

    fn pushed(&mut self, t: f64) {
        self.pushed += 1;
        if self.queued.len() == self.capacity {
            // Never expected (the thread waits before the queue can hold that many); the
            // oldest entry is then required at once.
            if let Some((k, _)) = self.queued.pop_front() {
                self.needed = self.needed.max(k);
            }
        }
        self.queued.push_back((self.pushed, t));
    }

    /// Waits until every record whose correction would fall due at the epoch ending at `t`
    /// (`t_r + apply_delay_s <= t`, the nominal's own test) is processed.
    fn wait_for_aiding(&mut self, t: f64, shared: &Shared, waiter: &Waiter, wake_aiding: &Wake) {
        while let Some(&(k, t_r)) = self.queued.front() {
            if t_r + self.apply_delay_s > t {
                break;
            }
            self.needed = k;
            self.queued.pop_front();
        }
        let needed = self.needed;
        let done = || shared.records_done.load(Ordering::Acquire) >= needed;
        while !done() && !shared.stopping() {
            wake_aiding.wake();
            waiter.wait_until(|| done() || shared.stopping(), Duration::from_millis(100));
        }
    }
}

/// How long to wait for a sample: 100 ms, or until the IMU's silence limit if sooner.
fn wait_limit(shared: &Shared) -> Duration {
    const MAX: Duration = Duration::from_millis(100);
    let silence = shared.silence_ns.load(Ordering::Acquire);
    if silence == 0 || shared.imu_lost.load(Ordering::Relaxed) {
        return MAX;
    }
    let last = shared.ingest.last_arrival_ns.load(Ordering::Acquire);
    let left = last + silence - monotonic_ns();
    // A few microseconds past the limit, so that the check after the wait sees it passed.
    Duration::from_nanos(left.max(0) as u64 + 5_000).min(MAX)
}

/// Sets [`Shared::imu_lost`] when no sample has arrived within the silence limit (and the
/// source has not simply ended).
fn check_silence(shared: &Shared, log: &mut super::ratelog::LogLimiter) {
    let silence = shared.silence_ns.load(Ordering::Acquire);
    if silence == 0
        || shared.imu_lost.load(Ordering::Relaxed)
        || shared.imu_ended.load(Ordering::Relaxed)
        || !shared.imu_queue.is_empty()
    {
        return;
    }
    let now = monotonic_ns();
    let last = shared.ingest.last_arrival_ns.load(Ordering::Acquire);
    if now - last > silence {
        shared.imu_lost.store(true, Ordering::Release);
        if let Some(suppressed) = log.allow(now) {
            tracing::warn!(
                silent_ms = (now - last) as f64 * 1e-6,
                suppressed,
                "IMU lost: no sample within the silence limit"
            );
        }
    }
}
