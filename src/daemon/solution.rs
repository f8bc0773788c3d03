//! The published solution of one IMU epoch, built from the nominal navigator's record (the
//! real-time state) and the aiding filter's latest view (uncertainty and status).
//!
//! The same function serves the daemon's mechanization thread and `navd-replay --out-format
//! solution`, so that the two give identical numbers for the state (position, velocity,
//! attitude, rates, specific force, sensor estimates). The sigmas and status come from the
//! filter epoch most recently handed to the mechanization thread, which in the daemon depends
//! on thread timing (the filter runs `horizon_s` behind).

use crate::attitude::Euler;
use crate::filter::aiding::{FilteredEpoch, PhaseKind};
use crate::filter::records::EpochRecord;
use crate::ipc::abi::{LAYOUT_VERSION, NavSolution, solution_flags};

use super::source::GpsTime;

/// What the mechanization thread knows of the aiding filter: a digest of its latest epoch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterView {
    /// Time of the filter epoch (s, the daemon's clock domain).
    pub t: f64,
    /// Filter phase.
    pub phase: PhaseKind,
    /// One-sigma position error NED (m).
    pub sigma_pos_n_m: [f64; 3],
    /// One-sigma velocity error NED (m/s).
    pub sigma_vel_n_mps: [f64; 3],
    /// One-sigma attitude error `phi_n` (rad).
    pub sigma_att_n_rad: [f64; 3],
    /// A GNSS position was accepted within the 2 s before `t`.
    pub aided: bool,
    /// Time since the last accepted GNSS position at `t` (s).
    pub coasting_s: f64,
    /// The stationary detector's verdict at `t`.
    pub stationary: bool,
    /// Measurements rejected up to `t`.
    pub rejected_total: u64,
}

impl FilterView {
    /// Before the filter has produced anything.
    pub const NONE: FilterView = FilterView {
        t: f64::NEG_INFINITY,
        phase: PhaseKind::Levelling,
        sigma_pos_n_m: [f64::NAN; 3],
        sigma_vel_n_mps: [f64::NAN; 3],
        sigma_att_n_rad: [f64::NAN; 3],
        aided: false,
        coasting_s: f64::INFINITY,
        stationary: false,
        rejected_total: 0,
    };

    /// The digest of a filter epoch.
    pub fn of(e: &FilteredEpoch) -> Self {
        let sig = |k: usize| -> [f64; 3] {
            std::array::from_fn(|i| {
                let v = e.p_nav[(3 * k + i, 3 * k + i)];
                if v >= 0.0 { v.sqrt() } else { f64::NAN }
            })
        };
        Self {
            t: e.t,
            phase: e.status.phase,
            sigma_pos_n_m: sig(0),
            sigma_vel_n_mps: sig(1),
            sigma_att_n_rad: sig(2),
            aided: e.status.aided,
            coasting_s: e.status.coasting_s,
            stationary: e.status.stationary,
            rejected_total: e.status.rejected_total,
        }
    }
}

/// Per-sample facts that travel with the IMU sample through the queue.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleMeta {
    /// Ingest arrival time (ns, `CLOCK_MONOTONIC`).
    pub t_arrival_ns: i64,
    /// Driver's send time (ns, `CLOCK_MONOTONIC`; 0 unknown).
    pub t_send_ns: i64,
    /// GPS time of the sample.
    pub gps: GpsTime,
    /// IMU samples the ingest thread had rejected before this one (the solution's
    /// `rejected_imu_samples`; it travels with the sample so that the mechanization thread
    /// does not read the ingest thread's counters).
    pub rejected_imu_samples: u64,
}

/// Builds the solution of `rec` (without `seq` and `t_publish_ns`, which the publisher sets).
///
/// `flags_extra` is ORed into the flags (e.g. [`solution_flags::IMU_LOST`]).
pub fn solution(
    rec: &EpochRecord,
    view: &FilterView,
    meta: &SampleMeta,
    flags_extra: u32,
) -> NavSolution {
    let s = &rec.state;
    let q = s.q_b_n.quaternion();
    let e = Euler::from_quat(&s.q_b_n);
    let dt = rec.corrected.dt;
    let w = rec.corrected.dtheta_b / dt;
    let f = rec.corrected.dv_b / dt;
    let running = matches!(view.phase, PhaseKind::Running) && rec.nav_valid;
    // The coasting time grows from the filter's epoch to this one.
    let coasting_s = view.coasting_s + (rec.raw.t - view.t).max(0.0);
    let mut flags = flags_extra;
    if running {
        flags |= solution_flags::ALIGNED;
    } else {
        flags |= solution_flags::ALIGNING | solution_flags::INVALID;
    }
    if view.aided && coasting_s <= 2.0 {
        flags |= solution_flags::GNSS_AIDED;
    } else if running {
        flags |= solution_flags::COASTING;
    }
    if view.stationary {
        flags |= solution_flags::STATIONARY;
    }
    if flags & solution_flags::IMU_LOST != 0 {
        flags |= solution_flags::INVALID;
    }
    NavSolution {
        layout_version: LAYOUT_VERSION,
        flags,
        seq: 0,
        t_imu_ns: super::clock::s_to_ns(rec.raw.t),
        t_arrival_ns: meta.t_arrival_ns,
        t_publish_ns: 0,
        t_imu_send_ns: meta.t_send_ns,
        gps_week: meta.gps.week,
        phase: view.phase as u32,
        gps_tow_s: meta.gps.tow_s,
        lat_rad: s.pos.lat,
        lon_rad: s.pos.lon,
        h_m: s.pos.h,
        v_n_mps: s.v_n.into(),
        q_b_n: [q.w, q.i, q.j, q.k],
        euler_rad: [e.roll, e.pitch, e.yaw],
        w_ib_b_rps: w.into(),
        f_b_mps2: f.into(),
        bias_acc_mps2: rec.sensors.b_a.into(),
        bias_gyro_rps: rec.sensors.b_g.into(),
        sigma_pos_n_m: view.sigma_pos_n_m,
        sigma_vel_n_mps: view.sigma_vel_n_mps,
        sigma_att_n_rad: view.sigma_att_n_rad,
        coasting_s,
        rejected_measurements: view.rejected_total,
        rejected_imu_samples: meta.rejected_imu_samples,
    }
}
