//! The 1 Hz status: counters of every thread, rates over the last period, latency
//! percentiles, the filter's statistics and observability ([`NavStatus`]).

use std::sync::atomic::Ordering;

use crate::ipc::abi::{NavStatus, STATUS_LAYOUT_VERSION, health_flags};

use super::clock::monotonic_ns;
use super::pipeline::Pipeline;
use super::shared::FilterSummary;

/// Builds successive status messages; keeps what the rates are computed from.
#[derive(Debug)]
pub struct StatusBuilder {
    seq: u64,
    t_start_ns: i64,
    prev_ns: i64,
    prev_imu: u64,
    prev_gnss: u64,
    prev_published: u64,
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
            prev_ns: now,
            prev_imu: 0,
            prev_gnss: 0,
            prev_published: 0,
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

    /// The status now.
    pub fn build(&mut self, p: &Pipeline) -> NavStatus {
        let s = &p.shared;
        while let Some(sum) = s.summary_queue.pop() {
            self.summary = Some(sum);
        }
        let now = monotonic_ns();
        let dt = ((now - self.prev_ns) as f64 * 1e-9).max(1e-9);
        let imu = s.ingest.received.get();
        let gnss = s.aiding.gnss_received.get();
        let published = s.mech.published.get();
        let queue_full = s.ingest.queue_full.get() + s.mech.record_queue_full.get();
        let late = s.mech.corrections_late.get();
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
            imu_rate_hz: (imu - self.prev_imu) as f64 / dt,
            gnss_rate_hz: (gnss - self.prev_gnss) as f64 / dt,
            solution_rate_hz: (published - self.prev_published) as f64 / dt,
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
        self.prev_ns = now;
        self.prev_imu = imu;
        self.prev_gnss = gnss;
        self.prev_published = published;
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
