//! The layout of every message of `navd::ipc::abi` as the Rust compiler lays it out
//! (`offset_of!`, `size_of`, `align_of`) and the iceoryx2 type names, for the layout tests.

use std::mem::{align_of, offset_of, size_of};

use iceoryx2::prelude::ZeroCopySend;
use navd::ipc::abi::{GnssFixMsg, ImuSampleMsg, LatencyPercentiles, NavSolution, NavStatus};

/// One field: name, byte offset, size in bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    pub name: &'static str,
    pub offset: usize,
    pub size: usize,
}

/// One message type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// The Rust type's name (`NavSolution`).
    pub name: &'static str,
    /// The iceoryx2 type name (`navd::NavSolution_v2`).
    pub type_name: &'static str,
    pub size: usize,
    pub align: usize,
    /// In declaration order.
    pub fields: Vec<Field>,
}

/// The size of the field a projection reaches (no instance needed).
fn size_of_field<T, F>(_: fn(&T) -> &F) -> usize {
    size_of::<F>()
}

macro_rules! layout {
    ($t:ident; $($f:ident),+ $(,)?) => {
        Layout {
            name: stringify!($t),
            // SAFETY: `type_name` only returns the `#[type_name]` string.
            type_name: unsafe { <$t as ZeroCopySend>::type_name() },
            size: size_of::<$t>(),
            align: align_of::<$t>(),
            fields: vec![$(Field {
                name: stringify!($f),
                offset: offset_of!($t, $f),
                size: size_of_field(|x: &$t| &x.$f),
            }),+],
        }
    };
}

/// Every message, fields in declaration order (the order of `src/ipc/abi.rs`).
pub fn rust_layouts() -> Vec<Layout> {
    vec![
        layout!(ImuSampleMsg; layout_version, kind, seq, t_meas_ns, t_send_ns, gps_week,
            reserved0, gps_tow_s, gyro, accel),
        layout!(GnssFixMsg; layout_version, has_velocity, seq, t_meas_ns, t_send_ns, gps_week,
            fix_quality, gps_tow_s, lat_rad, lon_rad, h_m, sigma_pos_n_m, v_n_mps,
            sigma_v_n_mps, num_satellites, reserved0),
        layout!(NavSolution; layout_version, flags, seq, t_imu_ns, t_arrival_ns, t_publish_ns,
            t_imu_send_ns, gps_week, phase, gps_tow_s, lat_rad, lon_rad, h_m, v_n_mps, q_b_n,
            euler_rad, w_ib_b_rps, f_b_mps2, bias_acc_mps2, bias_gyro_rps, sigma_pos_n_m,
            sigma_vel_n_mps, sigma_att_n_rad, coasting_s, rejected_measurements,
            rejected_imu_samples, valid, reserved0, cov_pos_n_m2, cov_vel_n_m2ps2,
            cov_att_n_rad2),
        layout!(LatencyPercentiles; count, p50_ns, p90_ns, p99_ns, p999_ns, max_ns),
        layout!(NavStatus; layout_version, health, seq, t_status_ns, uptime_s, imu_rate_hz,
            gnss_rate_hz, solution_rate_hz, phase, states, imu_received, imu_rejected,
            imu_queue_full, imu_queue_high_water, imu_queue_capacity, record_queue_full,
            record_queue_high_water, corrections_applied, corrections_late,
            solutions_published, solutions_failed, gnss_received, gnss_invalid,
            updates_accepted, updates_rejected, measurements_too_old, reacquisitions,
            gnss_pos_mean_nis, gnss_vel_mean_nis, observability, mech_latency,
            arrival_to_publish, imu_silence_s, imu_lost_samples, noise_scale,
            align_waiting_for, align_known),
    ]
}
