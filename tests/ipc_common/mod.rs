//! Helpers of the iceoryx2 tests: a service-name prefix of one's own per test (tests and test
//! binaries run in parallel), and deterministic payloads with a distinct value in every field.
#![allow(dead_code)]

pub mod child;
pub mod layout;

use navd::ipc::IpcSettings;
use navd::ipc::abi::{LatencyPercentiles, NavSolution, NavStatus, solution_flags};

/// A prefix unique to this test and process: `navd-test/<test>-<pid>`.
pub fn prefix(test: &str) -> String {
    format!("navd-test/{test}-{}", std::process::id())
}

/// Default settings under [`prefix`].
pub fn settings(test: &str) -> IpcSettings {
    IpcSettings::with_prefix(prefix(test))
}

/// A solution whose every field depends on `seq` and on the field's position (so that a
/// field read from the wrong offset shows), with a `NaN`, an infinity and a negative zero.
pub fn solution(seq: u64) -> NavSolution {
    let k = seq as f64;
    let f = |i: u32| (i as f64 + 1.0) * 1.000_001 + k / 7.0;
    let a3 = |i: u32| [f(i), -f(i + 1), f(i + 2) * 1e-7];
    NavSolution {
        layout_version: navd::ipc::abi::SOLUTION_LAYOUT_VERSION,
        flags: solution_flags::ALIGNED | solution_flags::GNSS_AIDED,
        seq,
        t_imu_ns: 1_000_000_000 + seq as i64 * 5_000_000,
        t_arrival_ns: 1_000_000_100 + seq as i64 * 5_000_000,
        t_publish_ns: 1_000_000_200 + seq as i64 * 5_000_000,
        t_imu_send_ns: -(seq as i64) - 1,
        gps_week: 2300 + seq as i32,
        phase: 3,
        gps_tow_s: if seq % 2 == 0 {
            f64::NAN
        } else {
            345_600.5 + k
        },
        lat_rad: 0.5 + k * 1e-9,
        lon_rad: -2.0 + k * 1e-9,
        h_m: 100.0 + k / 3.0,
        v_n_mps: a3(10),
        q_b_n: [0.5, -0.5, 0.5, -0.5 + k * 1e-12],
        euler_rad: a3(20),
        w_ib_b_rps: a3(30),
        f_b_mps2: a3(40),
        bias_acc_mps2: a3(50),
        bias_gyro_rps: [-0.0, f(61), f(62)],
        sigma_pos_n_m: a3(70),
        sigma_vel_n_mps: a3(80),
        sigma_att_n_rad: a3(90),
        coasting_s: if seq % 3 == 0 {
            f64::INFINITY
        } else {
            k * 0.01
        },
        rejected_measurements: 1_000 + seq,
        rejected_imu_samples: u64::MAX - seq,
        valid: navd::ipc::abi::solution_valid::ALL ^ (seq as u32 & 0b1000),
        reserved0: 0,
        cov_pos_n_m2: [f(100), -f(101), f(102), f(103), -0.0, f(105)],
        cov_vel_n_m2ps2: [f(110), f64::NAN, f(112), f(113), f(114), f(115) * 1e-9],
        cov_att_n_rad2: [
            f(120) * 1e-12,
            f(121),
            f(122),
            f64::INFINITY,
            f(124),
            f(125),
        ],
    }
}

/// A status with a distinct value in every field.
pub fn status(seq: u64) -> NavStatus {
    let k = seq as f64;
    let lat = |b: u64| LatencyPercentiles {
        count: b + seq,
        p50_ns: b + 1,
        p90_ns: b + 2,
        p99_ns: b + 3,
        p999_ns: b + 4,
        max_ns: b + 5,
    };
    let mut obs = [0.0; 21];
    for (i, o) in obs.iter_mut().enumerate() {
        *o = i as f64 / 21.0 + k * 1e-3;
    }
    obs[20] = f64::NAN;
    NavStatus {
        layout_version: navd::ipc::abi::STATUS_LAYOUT_VERSION,
        health: 0b10111,
        seq,
        t_status_ns: 7_000_000_000 + seq as i64,
        uptime_s: 10.25 + k,
        imu_rate_hz: 200.5,
        gnss_rate_hz: 1.25,
        solution_rate_hz: 199.75,
        phase: 3,
        states: 21,
        imu_received: 1_000_000 + seq,
        imu_rejected: [11, 12, 13, 14],
        imu_queue_full: 15,
        imu_queue_high_water: 16,
        imu_queue_capacity: 17,
        record_queue_full: 18,
        record_queue_high_water: 19,
        corrections_applied: 20,
        corrections_late: 21,
        solutions_published: 22,
        solutions_failed: 23,
        gnss_received: 24,
        gnss_invalid: 25,
        updates_accepted: [31, 32, 33, 34, 35, 36, 37],
        updates_rejected: [41, 42, 43, 44, 45, 46, 47],
        measurements_too_old: 48,
        reacquisitions: 49,
        gnss_pos_mean_nis: 2.875,
        gnss_vel_mean_nis: f64::NAN,
        observability: obs,
        mech_latency: lat(100),
        arrival_to_publish: lat(200),
        imu_silence_s: 0.004_5 + k,
        imu_lost_samples: 50 + seq,
        noise_scale: [1.0, 1.5 + k, f64::NAN, 0.75],
        align_waiting_for: 0b1_0001,
        align_known: 0b0111,
    }
}
