//! The 1 Hz status: counters of every thread, rates over the last period, latency
//! percentiles, the filter's statistics and observability ([`NavStatus`]).

use std::sync::atomic::Ordering;

use crate::ipc::abi::{NavStatus, STATUS_LAYOUT_VERSION, health_flags};

use super::clock::monotonic_ns;
use super::pipeline::Pipeline;
use super::shared::FilterSummary;

/// The rates of the status (IMU samples, GNSS fixes, solutions per second), each counted over
/// a whole status period.
///
/// A period is what lies between two regular statuses. The final status, made when navd stops
/// part-way through a period, reports the rates of the last whole period: a count over a
/// fraction of a period says little about a slow source (one 1 Hz fix in the 0.3 s before a
/// stop would read 3.3 Hz, none 0 Hz). Before the first whole period, the time since the
/// start is all there is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodRates<const K: usize> {
    start_ns: i64,
    start: [u64; K],
    last: Option<[f64; K]>,
}

impl<const K: usize> PeriodRates<K> {
    /// Counting from `start` at `now_ns`.
    pub fn new(now_ns: i64, start: [u64; K]) -> Self {
        Self {
            start_ns: now_ns,
            start,
            last: None,
        }
    }

    /// The rates (Hz) of `counts` at `now_ns`. `ends_period`: a regular status, which closes
    /// the period (its rates are those of the period, and the next period starts now); false
    /// for a status within a period (the final one), which reports the last whole period's
    /// rates and changes nothing.
    pub fn rates(&mut self, now_ns: i64, counts: [u64; K], ends_period: bool) -> [f64; K] {
        if !ends_period && let Some(r) = self.last {
            return r;
        }
        let dt = ((now_ns - self.start_ns) as f64 * 1e-9).max(1e-9);
        let r = std::array::from_fn(|k| counts[k].saturating_sub(self.start[k]) as f64 / dt);
        if ends_period {
            self.start_ns = now_ns;
            self.start = counts;
            self.last = Some(r);
        }
        r
    }
}

/// Builds successive status messages; keeps what the rates are computed from.
#[derive(Debug)]
pub struct StatusBuilder {
    seq: u64,
    t_start_ns: i64,
    rates: PeriodRates<3>,
    prev_imu: u64,
    prev_gnss: u64,
    prev_queue_full: u64,
    prev_late: u64,
    prev_lost_samples: u64,
    prev_gnss_pos: (u64, f64),
    prev_gnss_vel: (u64, f64),
    summary: Option<FilterSummary>,
    imu_capacity: u64,
    last_gnss_ns: i64,
}

impl StatusBuilder {
    /// A builder for a pipeline whose IMU queue holds `imu_capacity` samples.
    pub fn new(imu_capacity: usize) -> Self {
        let now = monotonic_ns();
        Self {
            seq: 0,
            t_start_ns: now,
            rates: PeriodRates::new(now, [0; 3]),
            prev_imu: 0,
            prev_gnss: 0,
            prev_queue_full: 0,
            prev_late: 0,
            prev_lost_samples: 0,
            prev_gnss_pos: (0, 0.0),
            prev_gnss_vel: (0, 0.0),
            summary: None,
            imu_capacity: imu_capacity as u64,
            last_gnss_ns: i64::MIN / 2,
        }
    }

    /// The latest filter summary seen (for the watchdog and `STATUS=` lines).
    pub fn summary(&self) -> Option<&FilterSummary> {
        self.summary.as_ref()
    }

    /// The status now, at the end of a status period (the rates are the period's).
    pub fn build(&mut self, p: &Pipeline) -> NavStatus {
        self.make(p, true)
    }

    /// The final status, made when navd stops within a period: the counters now, the rates
    /// of the last whole period ([`PeriodRates`]).
    pub fn build_final(&mut self, p: &Pipeline) -> NavStatus {
        self.make(p, false)
    }

    fn make(&mut self, p: &Pipeline, ends_period: bool) -> NavStatus {
        let s = &p.shared;
        while let Some(sum) = s.summary_queue.pop() {
            self.summary = Some(sum);
        }
        let now = monotonic_ns();
        let imu = s.ingest.received.get();
        let gnss = s.aiding.gnss_received.get();
        let published = s.mech.published.get();
        let queue_full = s.ingest.queue_full.get() + s.mech.record_queue_full.get();
        let late = s.mech.corrections_late.get();
        let [imu_rate_hz, gnss_rate_hz, solution_rate_hz] =
            self.rates.rates(now, [imu, gnss, published], ends_period);
        if gnss > self.prev_gnss {
            self.last_gnss_ns = now;
        }
        let lost = s.imu_lost.load(Ordering::Relaxed);
        let last_arrival = s.ingest.last_arrival_ns.load(Ordering::Relaxed);
        let stats = self.summary.map(|x| x.stats).unwrap_or_default();
        let view = self.summary.map(|x| x.view);
        let aligned = view.is_some_and(|v| v.phase == crate::filter::aiding::PhaseKind::Running);
        let mut health = 0;
        if imu > self.prev_imu && !lost {
            health |= health_flags::IMU_OK;
        }
        if now - self.last_gnss_ns <= 2_000_000_000 {
            health |= health_flags::GNSS_OK;
        }
        if aligned {
            health |= health_flags::ALIGNED;
        }
        if lost {
            health |= health_flags::IMU_LOST;
        }
        let lost_samples = s.ingest.seq_lost.get();
        if queue_full > self.prev_queue_full
            || late > self.prev_late
            || lost_samples > self.prev_lost_samples
        {
            health |= health_flags::DEGRADED;
        }
        let period_nis = |c: &crate::filter::aiding::UpdateCounts, prev: &mut (u64, f64)| {
            let n = c.accepted - prev.0;
            let sum = c.nis_sum - prev.1;
            *prev = (c.accepted, c.nis_sum);
            if n == 0 { f64::NAN } else { sum / n as f64 }
        };
        let counts = |f: fn(&crate::filter::aiding::UpdateCounts) -> u64| {
            [
                f(&stats.gnss_pos),
                f(&stats.gnss_vel),
                f(&stats.zupt),
                f(&stats.zaru),
                f(&stats.nhc),
                f(&stats.altitude),
                f(&stats.heading),
            ]
        };
        let status = NavStatus {
            layout_version: STATUS_LAYOUT_VERSION,
            health,
            seq: self.seq,
            t_status_ns: now,
            uptime_s: (now - self.t_start_ns) as f64 * 1e-9,
            imu_rate_hz,
            gnss_rate_hz,
            solution_rate_hz,
            phase: view.map_or(0, |v| v.phase as u32),
            states: self.summary.map_or(0, |x| x.states),
            imu_received: imu,
            imu_rejected: std::array::from_fn(|k| s.ingest.rejected[k].get()),
            imu_queue_full: s.ingest.queue_full.get(),
            imu_queue_high_water: s.ingest.queue_high_water.get(),
            imu_queue_capacity: self.imu_capacity,
            record_queue_full: s.mech.record_queue_full.get(),
            record_queue_high_water: s.mech.record_queue_high_water.get(),
            corrections_applied: s.mech.corrections_applied.get(),
            corrections_late: late,
            solutions_published: published,
            solutions_failed: s.mech.publish_failed.get(),
            gnss_received: gnss,
            gnss_invalid: stats.invalid,
            updates_accepted: counts(|c| c.accepted),
            updates_rejected: counts(|c| c.rejected),
            measurements_too_old: stats.too_old,
            reacquisitions: stats.reacquisitions,
            gnss_pos_mean_nis: period_nis(&stats.gnss_pos, &mut self.prev_gnss_pos),
            gnss_vel_mean_nis: period_nis(&stats.gnss_vel, &mut self.prev_gnss_vel),
            observability: self.summary.map_or([f64::NAN; 21], |x| x.observability),
            mech_latency: p.mech_latency.take(),
            arrival_to_publish: p.arrival_latency.take(),
            imu_silence_s: if last_arrival == 0 {
                f64::INFINITY
            } else {
                (now - last_arrival) as f64 * 1e-9
            },
            imu_lost_samples: lost_samples,
            noise_scale: view.map_or([f64::NAN; 4], |v| {
                [
                    v.noise.gyro,
                    v.noise.accel,
                    v.noise.gnss_pos,
                    v.noise.gnss_vel,
                ]
            }),
            align_waiting_for: view.map_or(0, |v| v.align.waiting_for),
            align_known: view.map_or(0, |v| v.align.known),
        };
        self.seq += 1;
        self.prev_imu = imu;
        self.prev_gnss = gnss;
        self.prev_queue_full = queue_full;
        self.prev_late = late;
        self.prev_lost_samples = lost_samples;
        status
    }
}

/// A one-line summary for `STATUS=` and the log.
pub fn status_line(s: &NavStatus) -> String {
    let phase = ["levelling", "awaiting heading", "resetting", "running"]
        .get(s.phase as usize)
        .copied()
        .unwrap_or("?");
    let waiting = if s.align_waiting_for != 0 {
        format!(
            " (waiting for {})",
            crate::filter::status::align_wait::describe(s.align_waiting_for)
        )
    } else {
        String::new()
    };
    format!(
        "{phase}{waiting}; IMU {:.0} Hz, GNSS {:.1} Hz, {} solutions; drops {}, IMU lost before navd {}; \
         own p50 {:.1} p99 {:.1} us",
        s.imu_rate_hz,
        s.gnss_rate_hz,
        s.solutions_published,
        s.imu_queue_full + s.record_queue_full,
        s.imu_lost_samples,
        s.mech_latency.p50_ns as f64 * 1e-3,
        s.mech_latency.p99_ns as f64 * 1e-3
    )
}

#[cfg(test)]
mod tests {
    use super::PeriodRates;

    const S: i64 = 1_000_000_000;

    #[test]
    fn a_status_within_a_period_reports_the_last_whole_periods_rates() {
        // A 1 Hz receiver: one fix per second, statuses at 1 s and 2 s, the stop 0.3 s later
        // with a fix in between, then one without.
        let mut r = PeriodRates::new(0, [0]);
        assert_eq!(r.rates(S, [1], true), [1.0]);
        assert_eq!(r.rates(2 * S, [2], true), [1.0]);
        assert_eq!(r.rates(2 * S + 3 * S / 10, [3], false), [1.0]);
        assert_eq!(r.rates(2 * S + 3 * S / 10, [2], false), [1.0]);
        // The final status changed nothing: the next period still starts at 2 s.
        assert_eq!(r.rates(4 * S, [4], true), [1.0]);
    }

    #[test]
    fn before_the_first_whole_period_the_rate_is_over_the_time_since_the_start() {
        let mut r = PeriodRates::new(0, [0, 0]);
        assert_eq!(r.rates(S / 2, [100, 1], false), [200.0, 2.0]);
        // Still no whole period: the same answer, from the start again.
        assert_eq!(r.rates(S, [200, 1], false), [200.0, 1.0]);
    }

    #[test]
    fn a_regular_status_counts_its_own_period_only() {
        let mut r = PeriodRates::new(0, [10]);
        assert_eq!(r.rates(2 * S, [30], true), [10.0]);
        assert_eq!(r.rates(3 * S, [30], true), [0.0]);
    }
}
