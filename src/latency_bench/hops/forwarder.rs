//! The baseline's stand-in for navd: receives each `ImuSampleMsg` on `<prefix>/imu` and
//! publishes a `NavSolution` (the same 360 bytes navd publishes) on `<prefix>/solution` with
//! the sample's `seq`, `t_meas_ns` and `t_send_ns` copied, its own arrival and publish times,
//! and every other field zero. No navigation: what remains is the cost of the two iceoryx2
//! hops, the wake-ups and the copies, which the navd chain pays as well.
//!
//! It publishes the way navd's mechanization thread does: the sample is loaned after the
//! previous publish, written and sent, and the consumers are woken afterwards. Its own work
//! per sample (sample received to solution sent, the counterpart of navd's pop to publish)
//! goes into its report: the least an iceoryx2 hop in navd's place costs on the machine.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use super::{SLICE, mark_ready};
use crate::daemon::clock::monotonic_ns;
use crate::daemon::latency::percentiles;
use crate::ipc::abi::{ImuSampleMsg, LatencyPercentiles, NavSolution, SOLUTION_LAYOUT_VERSION};
use crate::ipc::{ImuSubscriber, IpcSettings, NavdNode, SolutionPublisher};
use crate::latency_bench::record::new_histogram;
use crate::latency_bench::{BenchError, HopWait};

/// The solution the forwarder publishes for `msg`, received at `t_arrival_ns`
/// (`t_publish_ns` is stamped by the send).
pub fn forwarded(msg: &ImuSampleMsg, t_arrival_ns: i64) -> NavSolution {
    NavSolution {
        layout_version: SOLUTION_LAYOUT_VERSION,
        flags: 0,
        seq: msg.seq,
        t_imu_ns: msg.t_meas_ns,
        t_arrival_ns,
        t_publish_ns: 0,
        t_imu_send_ns: msg.t_send_ns,
        gps_week: 0,
        phase: 0,
        gps_tow_s: 0.0,
        lat_rad: 0.0,
        lon_rad: 0.0,
        h_m: 0.0,
        v_n_mps: [0.0; 3],
        q_b_n: [0.0; 4],
        euler_rad: [0.0; 3],
        w_ib_b_rps: [0.0; 3],
        f_b_mps2: [0.0; 3],
        bias_acc_mps2: [0.0; 3],
        bias_gyro_rps: [0.0; 3],
        sigma_pos_n_m: [0.0; 3],
        sigma_vel_n_mps: [0.0; 3],
        sigma_att_n_rad: [0.0; 3],
        coasting_s: 0.0,
        rejected_measurements: 0,
        rejected_imu_samples: 0,
        valid: 0,
        reserved0: 0,
        cov_pos_n_m2: [0.0; 6],
        cov_vel_n_m2ps2: [0.0; 6],
        cov_att_n_rad2: [0.0; 6],
    }
}

/// What the forwarder did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ForwarderReport {
    /// Solutions published.
    pub forwarded: u64,
    /// Sample received to solution sent, every sample.
    pub own_work: LatencyPercentiles,
}

/// Forwards until `stop` is set. Creates `ready_file` once both ports exist.
pub fn run(
    settings: &IpcSettings,
    wait: HopWait,
    ready_file: Option<&Path>,
    stop: &AtomicBool,
) -> Result<ForwarderReport, BenchError> {
    let node = NavdNode::new(settings, "navd-latency-forwarder")?;
    let subscriber = ImuSubscriber::new(&node)?;
    let publisher = SolutionPublisher::new(&node)?;
    if let Some(f) = ready_file {
        mark_ready(f)?;
    }
    let mode = wait.ipc_mode();
    let mut forwarded_n = 0u64;
    let mut own = new_histogram();
    let mut next = publisher.loan().ok();
    while !stop.load(Ordering::Relaxed) {
        if let Some(msg) = subscriber.receive(mode, SLICE)? {
            let t0 = monotonic_ns();
            let mut sol = forwarded(&msg, t0);
            sol.t_publish_ns = monotonic_ns();
            publisher.send_preloaned(&mut next, &sol)?;
            own.saturating_record((monotonic_ns() - t0).max(0) as u64);
            publisher.notify();
            publisher.reloan(&mut next);
            forwarded_n += 1;
        }
    }
    Ok(ForwarderReport {
        forwarded: forwarded_n,
        own_work: percentiles(&own),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ipc::abi::LAYOUT_VERSION;

    #[test]
    fn the_forwarded_solution_carries_the_sample_identity_and_nothing_else() {
        let msg = ImuSampleMsg {
            layout_version: LAYOUT_VERSION,
            kind: 1,
            seq: 41,
            t_meas_ns: 1_000,
            t_send_ns: 1_234,
            gps_week: 7,
            reserved0: 0,
            gps_tow_s: 3.0,
            gyro: [1.0; 3],
            accel: [2.0; 3],
        };
        let s = forwarded(&msg, 2_000);
        assert_eq!((s.seq, s.t_imu_ns, s.t_imu_send_ns), (41, 1_000, 1_234));
        assert_eq!(s.t_arrival_ns, 2_000);
        assert_eq!(s.layout_version, SOLUTION_LAYOUT_VERSION);
        assert_eq!(s.f_b_mps2, [0.0; 3]);
        assert_eq!(s.gps_week, 0);
    }
}
