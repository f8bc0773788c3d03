//! The IMU producer: an IMU at rest (Earth rate and normal gravity, as increments) published
//! as `ImuSampleMsg` on `<prefix>/imu` at a fixed rate, each stamped `t_send_ns` just before
//! the send.
//!
//! Sample `k` (1, 2, ..., `round(duration * rate)`) is due at `start + k / rate` and stamped
//! `t_meas_ns` = its due time (the end of its interval `((k-1)/rate, k/rate]`). The pacing
//! ([`Pacer`]) sleeps until `spin_us` before the due time, then spins.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use nalgebra::UnitQuaternion;
use serde::{Deserialize, Serialize};

use super::SLICE;
use crate::daemon::clock::{monotonic_ns, s_to_ns};
use crate::daemon::source::GpsTime;
use crate::daemon::source::pace::Pacer;
use crate::earth::Geodetic;
use crate::imu::stationary::stationary_rates;
use crate::imu::{ImuSample, SampleKind};
use crate::ipc::abi::ImuSampleMsg;
use crate::ipc::{ImuPublisher, IpcSettings, NavdNode};
use crate::latency_bench::BenchError;

/// What the producer does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProducerOptions {
    /// Samples per second.
    pub rate_hz: f64,
    /// How long (s).
    pub duration_s: f64,
    /// The pacing's spin window before each due time (us).
    pub spin_us: u64,
    /// Give up when no subscriber is on `<prefix>/imu` after this long (s).
    pub subscriber_timeout_s: f64,
}

/// What the producer did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ProducerReport {
    /// Samples sent.
    pub sent: u64,
    /// Sends that reached no subscriber.
    pub unheard: u64,
    /// Mean lateness of the sends after their due times (ns).
    pub late_mean_ns: f64,
    /// Worst lateness (ns).
    pub late_max_ns: i64,
    /// Stopped by a signal before the end.
    pub stopped: bool,
}

/// Publishes until the duration is over or `stop` is set.
pub fn run(
    settings: &IpcSettings,
    opts: &ProducerOptions,
    stop: &AtomicBool,
) -> Result<ProducerReport, BenchError> {
    let valid = opts.rate_hz > 0.0
        && opts.rate_hz.is_finite()
        && opts.duration_s >= 0.0
        && opts.duration_s.is_finite();
    if !valid {
        return Err(BenchError::Options(
            "the rate must be positive and the duration not negative".into(),
        ));
    }
    let node = NavdNode::new(settings, "navd-latency-producer")?;
    let publisher = ImuPublisher::new(&node)?;
    let give_up = monotonic_ns() + s_to_ns(opts.subscriber_timeout_s);
    while publisher.subscriber_count() == 0 {
        if stop.load(Ordering::Relaxed) || monotonic_ns() > give_up {
            return Err(BenchError::NoSubscriber {
                service: publisher.service().to_owned(),
                waited_s: opts.subscriber_timeout_s,
            });
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let dt = 1.0 / opts.rate_hz;
    let (w, f) = stationary_rates(
        &Geodetic::from_degrees(45.0, 7.0, 300.0),
        &UnitQuaternion::identity(),
    );
    let sample = ImuSample {
        t: 0.0,
        gyro: w * dt,
        accel: f * dt,
        kind: SampleKind::Increments,
    };
    let n = (opts.duration_s * opts.rate_hz).round() as u64;
    let pacer = Pacer::new(Duration::from_micros(opts.spin_us));
    let mut report = ProducerReport {
        sent: 0,
        unheard: 0,
        late_mean_ns: 0.0,
        late_max_ns: 0,
        stopped: false,
    };
    let mut late_sum = 0i64;
    // The first sample is due one period from now.
    let start = monotonic_ns();
    for k in 1..=n {
        let due = start + s_to_ns(k as f64 * dt);
        while !pacer.wait_due(due, SLICE) {
            if stop.load(Ordering::Relaxed) {
                break;
            }
        }
        if stop.load(Ordering::Relaxed) {
            report.stopped = true;
            break;
        }
        let late = (monotonic_ns() - due).max(0);
        let msg = ImuSampleMsg::from_sample(&sample, k - 1, due, GpsTime::UNKNOWN);
        if publisher.publish_stamped(&msg)? == 0 {
            report.unheard += 1;
        }
        report.sent += 1;
        late_sum += late;
        report.late_max_ns = report.late_max_ns.max(late);
    }
    if report.sent > 0 {
        report.late_mean_ns = late_sum as f64 / report.sent as f64;
    }
    Ok(report)
}
