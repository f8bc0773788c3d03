//! The published solution of one IMU epoch, built from the nominal navigator's record (the
//! real-time state) and the aiding filter's latest view (uncertainty and status).
//!
//! The same function serves the daemon's mechanization thread and `navd-replay --out-format
//! solution`, so that the two give identical numbers for the state (position, velocity,
//! attitude, rates, specific force, sensor estimates) once the nominal navigator has one. The
//! sigmas and status, and before the start the aligning estimate (the fix's position, the
//! velocity, the levelled roll and pitch), come from the filter epoch most recently handed to
//! the mechanization thread, which in the daemon depends on thread timing (the filter runs
//! `horizon_s` behind).

use crate::attitude::Euler;
use crate::filter::aiding::{
    AlignStatus, AligningEstimate, FilteredEpoch, NoiseScale, PhaseKind, known,
};
use crate::filter::records::EpochRecord;
use crate::ipc::abi::{NavSolution, SOLUTION_LAYOUT_VERSION, solution_flags, solution_valid};

use super::source::GpsTime;

/// What the mechanization thread knows of the aiding filter: a digest of its latest epoch.
///
/// `Copy` and a few hundred bytes: it crosses from the aiding thread to the mechanization
/// thread through a bounded queue, without allocation.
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
    /// Position error covariance NED (m^2), upper triangle NN, NE, ND, EE, ED, DD (`NaN`
    /// while the filter does not run).
    pub cov_pos_n_m2: [f64; 6],
    /// Velocity error covariance NED (m^2/s^2), upper triangle as `cov_pos_n_m2`.
    pub cov_vel_n_m2ps2: [f64; 6],
    /// Attitude error covariance about N, E, D (rad^2), upper triangle as `cov_pos_n_m2`.
    pub cov_att_n_rad2: [f64; 6],
    /// A GNSS position was accepted within the 2 s before `t`.
    pub aided: bool,
    /// Time since the last accepted GNSS position at `t` (s).
    pub coasting_s: f64,
    /// The stationary detector's verdict at `t`.
    pub stationary: bool,
    /// Measurements rejected up to `t`.
    pub rejected_total: u64,
    /// What the alignment waits for and which groups are known.
    pub align: AlignStatus,
    /// The noise scale the filter uses.
    pub noise: NoiseScale,
    /// What is known while aligning (`AligningEstimate::NONE` once running).
    pub aligning: AligningEstimate,
}

/// The upper triangle (NN, NE, ND, EE, ED, DD) of the 3x3 block of `p` at `(k, k)`.
fn upper_triangle(p: &nalgebra::SMatrix<f64, 9, 9>, k: usize) -> [f64; 6] {
    const IJ: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
    IJ.map(|(i, j)| p[(k + i, k + j)])
}

/// The covariance upper triangle of independent errors with one-sigma `s` (the diagonal
/// `s^2`; a pair is 0, or `NaN` when either sigma is unknown).
fn diagonal_cov(s: [f64; 3]) -> [f64; 6] {
    let off = |a: f64, b: f64| {
        if a.is_finite() && b.is_finite() {
            0.0
        } else {
            f64::NAN
        }
    };
    [
        s[0] * s[0],
        off(s[0], s[1]),
        off(s[0], s[2]),
        s[1] * s[1],
        off(s[1], s[2]),
        s[2] * s[2],
    ]
}

impl FilterView {
    /// Before the filter has produced anything: nothing known (`align` all zero: the filter
    /// has not said what it waits for yet).
    pub const NONE: FilterView = FilterView {
        t: f64::NEG_INFINITY,
        phase: PhaseKind::Levelling,
        sigma_pos_n_m: [f64::NAN; 3],
        sigma_vel_n_mps: [f64::NAN; 3],
        sigma_att_n_rad: [f64::NAN; 3],
        cov_pos_n_m2: [f64::NAN; 6],
        cov_vel_n_m2ps2: [f64::NAN; 6],
        cov_att_n_rad2: [f64::NAN; 6],
        aided: false,
        coasting_s: f64::INFINITY,
        stationary: false,
        rejected_total: 0,
        align: AlignStatus {
            waiting_for: 0,
            known: 0,
        },
        noise: NoiseScale::ONE,
        aligning: AligningEstimate::NONE,
    };

    /// The digest of a filter epoch.
    pub fn of(e: &FilteredEpoch) -> Self {
        let sig = |k: usize| -> [f64; 3] {
            std::array::from_fn(|i| {
                let v = e.p_nav[(3 * k + i, 3 * k + i)];
                if v >= 0.0 { v.sqrt() } else { f64::NAN }
            })
        };
        // Before the filter runs `p_nav` holds no covariance (a NaN diagonal).
        let running = e.status.phase == PhaseKind::Running;
        let cov = |k: usize| {
            if running {
                upper_triangle(&e.p_nav, k)
            } else {
                [f64::NAN; 6]
            }
        };
        Self {
            t: e.t,
            phase: e.status.phase,
            sigma_pos_n_m: sig(0),
            sigma_vel_n_mps: sig(1),
            sigma_att_n_rad: sig(2),
            cov_pos_n_m2: cov(0),
            cov_vel_n_m2ps2: cov(3),
            cov_att_n_rad2: cov(6),
            aided: e.status.aided,
            coasting_s: e.status.coasting_s,
            stationary: e.status.stationary,
            rejected_total: e.status.rejected_total,
            align: e.status.align,
            noise: e.status.noise,
            aligning: e.aligning,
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
///
/// While the filter runs (and the record has a state), every group comes from the nominal
/// state and the filter's covariance, and `valid` is [`solution_valid::ALL`]. Before, the
/// flags are `ALIGNING | INVALID` (not a full navigation solution) and the solution holds what
/// the alignment knows ([`FilterView::aligning`]): the position of the latest fix (the
/// antenna's: its sigma includes the lever arm's horizontal length), the velocity, the
/// levelled roll and pitch; the yaw, the quaternion and every unknown sigma are `NaN`. The
/// rates and specific force are the measured ones (sensor estimates removed), the sensor
/// estimates those in use. `valid` has the bit of each group that is known and finite.
pub fn solution(
    rec: &EpochRecord,
    view: &FilterView,
    meta: &SampleMeta,
    flags_extra: u32,
) -> NavSolution {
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
    let mut sol = NavSolution {
        layout_version: SOLUTION_LAYOUT_VERSION,
        flags,
        seq: 0,
        t_imu_ns: super::clock::s_to_ns(rec.raw.t),
        t_arrival_ns: meta.t_arrival_ns,
        t_publish_ns: 0,
        t_imu_send_ns: meta.t_send_ns,
        gps_week: meta.gps.week,
        phase: view.phase as u32,
        gps_tow_s: meta.gps.tow_s,
        lat_rad: f64::NAN,
        lon_rad: f64::NAN,
        h_m: f64::NAN,
        v_n_mps: [f64::NAN; 3],
        q_b_n: [f64::NAN; 4],
        euler_rad: [f64::NAN; 3],
        w_ib_b_rps: w.into(),
        f_b_mps2: f.into(),
        bias_acc_mps2: rec.sensors.b_a.into(),
        bias_gyro_rps: rec.sensors.b_g.into(),
        sigma_pos_n_m: [f64::NAN; 3],
        sigma_vel_n_mps: [f64::NAN; 3],
        sigma_att_n_rad: [f64::NAN; 3],
        coasting_s,
        rejected_measurements: view.rejected_total,
        rejected_imu_samples: meta.rejected_imu_samples,
        valid: 0,
        reserved0: 0,
        cov_pos_n_m2: [f64::NAN; 6],
        cov_vel_n_m2ps2: [f64::NAN; 6],
        cov_att_n_rad2: [f64::NAN; 6],
    };
    if running {
        let s = &rec.state;
        let q = s.q_b_n.quaternion();
        let e = Euler::from_quat(&s.q_b_n);
        sol.lat_rad = s.pos.lat;
        sol.lon_rad = s.pos.lon;
        sol.h_m = s.pos.h;
        sol.v_n_mps = s.v_n.into();
        sol.q_b_n = [q.w, q.i, q.j, q.k];
        sol.euler_rad = [e.roll, e.pitch, e.yaw];
        sol.sigma_pos_n_m = view.sigma_pos_n_m;
        sol.sigma_vel_n_mps = view.sigma_vel_n_mps;
        sol.sigma_att_n_rad = view.sigma_att_n_rad;
        sol.cov_pos_n_m2 = view.cov_pos_n_m2;
        sol.cov_vel_n_m2ps2 = view.cov_vel_n_m2ps2;
        sol.cov_att_n_rad2 = view.cov_att_n_rad2;
        sol.valid = solution_valid::ALL;
    } else {
        aligning_groups(&mut sol, view);
    }
    sol
}

/// Fills the groups the alignment knows (see [`solution`]) and sets their `valid` bits.
fn aligning_groups(sol: &mut NavSolution, view: &FilterView) {
    let a = &view.aligning;
    let k = view.align.known;
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let pos = [a.pos.lat, a.pos.lon, a.pos.h];
    if k & known::POSITION != 0 && finite(&pos) && finite(&a.sigma_pos_n_m) {
        sol.lat_rad = a.pos.lat;
        sol.lon_rad = a.pos.lon;
        sol.h_m = a.pos.h;
        sol.sigma_pos_n_m = a.sigma_pos_n_m;
        sol.cov_pos_n_m2 = diagonal_cov(a.sigma_pos_n_m);
        sol.valid |= solution_valid::POSITION;
    }
    if k & known::VELOCITY != 0 && finite(&a.v_n_mps) && finite(&a.sigma_v_n_mps) {
        sol.v_n_mps = a.v_n_mps;
        sol.sigma_vel_n_mps = a.sigma_v_n_mps;
        sol.cov_vel_n_m2ps2 = diagonal_cov(a.sigma_v_n_mps);
        sol.valid |= solution_valid::VELOCITY;
    }
    if k & known::ATTITUDE != 0 && finite(&a.roll_pitch_rad) && finite(&a.sigma_roll_pitch_rad) {
        sol.euler_rad = [a.roll_pitch_rad[0], a.roll_pitch_rad[1], f64::NAN];
        // The tilt error about north and east is the roll and pitch error turned by the
        // (unknown) heading: the larger sigma bounds both; about down nothing is known.
        let s = a.sigma_roll_pitch_rad[0].max(a.sigma_roll_pitch_rad[1]);
        sol.sigma_att_n_rad = [s, s, f64::NAN];
        sol.cov_att_n_rad2 = diagonal_cov([s, s, f64::NAN]);
        sol.valid |= solution_valid::ATTITUDE;
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{UnitQuaternion, Vector3};

    use super::*;
    use crate::earth::Geodetic;
    use crate::filter::sensors::SensorEstimates;
    use crate::imu::ImuIncrement;
    use crate::mech::NavState;

    fn record(nav_valid: bool) -> EpochRecord {
        let inc = ImuIncrement {
            t: 10.0,
            dt: 0.005,
            dtheta_b: Vector3::new(1e-7, -2e-7, 3e-7),
            dv_b: Vector3::new(0.0, 0.0, -9.8 * 0.005),
        };
        EpochRecord {
            raw: inc,
            corrected: inc,
            state: NavState {
                t: 10.0,
                pos: Geodetic {
                    lat: 0.5,
                    lon: 2.0,
                    h: 30.0,
                },
                v_n: Vector3::new(1.0, 2.0, 0.0),
                q_b_n: UnitQuaternion::from_euler_angles(0.01, -0.02, 1.0),
            },
            nav_valid,
            sensors: SensorEstimates {
                b_g: Vector3::new(1e-5, 0.0, 0.0),
                ..SensorEstimates::default()
            },
            applied: 0,
        }
    }

    const META: SampleMeta = SampleMeta {
        t_arrival_ns: 5,
        t_send_ns: 0,
        gps: GpsTime::UNKNOWN,
        rejected_imu_samples: 0,
    };

    /// A levelling view with a fix (antenna position) and roll and pitch known.
    fn levelling_view() -> FilterView {
        let mut v = FilterView::NONE;
        v.t = 9.9;
        v.align = AlignStatus {
            waiting_for: crate::filter::aiding::align_wait::HEADING,
            known: known::POSITION | known::ATTITUDE,
        };
        v.aligning.t_fix = 9.5;
        v.aligning.pos = Geodetic {
            lat: 0.52,
            lon: 1.99,
            h: 24.0,
        };
        v.aligning.sigma_pos_n_m = [1.6, 1.7, 3.0];
        v.aligning.roll_pitch_rad = [0.01, -0.02];
        v.aligning.sigma_roll_pitch_rad = [1e-3, 2e-3];
        v
    }

    #[test]
    fn while_aligning_the_known_groups_are_published_and_the_rest_is_nan() {
        let rec = record(false);
        let s = solution(&rec, &levelling_view(), &META, 0);
        assert_eq!(
            s.flags & (solution_flags::ALIGNING | solution_flags::INVALID),
            solution_flags::ALIGNING | solution_flags::INVALID
        );
        assert_eq!(s.flags & solution_flags::ALIGNED, 0);
        assert_eq!(s.valid, solution_valid::POSITION | solution_valid::ATTITUDE);
        // What the alignment knows, not the record's meaningless state.
        assert_eq!((s.lat_rad, s.lon_rad, s.h_m), (0.52, 1.99, 24.0));
        assert_eq!(s.sigma_pos_n_m, [1.6, 1.7, 3.0]);
        assert_eq!(s.cov_pos_n_m2, [1.6 * 1.6, 0.0, 0.0, 1.7 * 1.7, 0.0, 9.0]);
        assert_eq!(&s.euler_rad[..2], &[0.01, -0.02]);
        assert_eq!(&s.sigma_att_n_rad[..2], &[2e-3, 2e-3]);
        // Unknown: NaN, never 0.
        assert!(s.euler_rad[2].is_nan() && s.sigma_att_n_rad[2].is_nan());
        assert!(s.q_b_n.iter().all(|x| x.is_nan()));
        assert!(
            s.v_n_mps
                .iter()
                .chain(&s.sigma_vel_n_mps)
                .all(|x| x.is_nan())
        );
        assert!(s.cov_vel_n_m2ps2.iter().all(|x| x.is_nan()));
        let a = s.cov_att_n_rad2;
        assert!(a[2].is_nan() && a[4].is_nan() && a[5].is_nan() && a[1] == 0.0);
        // Measured: the rates, specific force and sensor estimates.
        for (w, want) in s.w_ib_b_rps.iter().zip([2e-5, -4e-5, 6e-5]) {
            assert!((w - want).abs() < 1e-15, "{w}");
        }
        assert!((s.f_b_mps2[2] + 9.8).abs() < 1e-12);
        assert_eq!(s.bias_gyro_rps, [1e-5, 0.0, 0.0]);
        assert_eq!(s.layout_version, SOLUTION_LAYOUT_VERSION);
    }

    #[test]
    fn a_group_is_valid_only_when_known_and_finite() {
        // Known bits without numbers (a velocity bit before the motion is measured) and
        // numbers without their bit give nothing.
        let mut v = levelling_view();
        v.align.known |= known::VELOCITY;
        v.aligning.roll_pitch_rad = [f64::NAN; 2];
        v.align.known &= !known::POSITION;
        let s = solution(&record(false), &v, &META, 0);
        assert_eq!(s.valid, 0);
        assert!(s.lat_rad.is_nan() && s.h_m.is_nan() && s.sigma_pos_n_m[0].is_nan());
        assert!(s.euler_rad.iter().all(|x| x.is_nan()));
        // Nothing reported yet: nothing valid, every state field NaN.
        let s = solution(&record(false), &FilterView::NONE, &META, 0);
        assert_eq!(s.valid, 0);
        assert!([s.lat_rad, s.lon_rad, s.h_m].iter().all(|x| x.is_nan()));
    }

    #[test]
    fn once_running_every_group_is_valid_with_the_filter_covariance() {
        let mut p = nalgebra::SMatrix::<f64, 9, 9>::identity();
        p[(0, 1)] = 0.25;
        p[(1, 0)] = 0.25;
        p[(6, 8)] = 1e-6;
        p[(8, 6)] = 1e-6;
        let rec = record(true);
        let e = FilteredEpoch {
            t: 9.9,
            state: rec.state,
            sensors: rec.sensors,
            p_nav: p,
            sigma_sensors: [0.0; 12],
            observability: [f64::NAN; 21],
            status: crate::filter::aiding::Status {
                phase: PhaseKind::Running,
                aided: true,
                coasting_s: 0.1,
                stationary: false,
                rejected_total: 2,
                align: AlignStatus {
                    waiting_for: 0,
                    known: known::ALL,
                },
                noise: NoiseScale::ONE,
            },
            nav_valid: true,
            aligning: AligningEstimate::NONE,
        };
        let v = FilterView::of(&e);
        let s = solution(&rec, &v, &META, 0);
        assert_eq!(s.valid, solution_valid::ALL);
        assert_ne!(s.flags & solution_flags::ALIGNED, 0);
        assert_eq!(s.flags & solution_flags::INVALID, 0);
        assert_eq!((s.lat_rad, s.lon_rad, s.h_m), (0.5, 2.0, 30.0));
        assert!(s.q_b_n.iter().all(|x| x.is_finite()));
        assert_eq!(s.cov_pos_n_m2, [1.0, 0.25, 0.0, 1.0, 0.0, 1.0]);
        assert_eq!(s.cov_att_n_rad2, [1.0, 0.0, 1e-6, 1.0, 0.0, 1.0]);
        assert_eq!(s.sigma_vel_n_mps, [1.0; 3]);
        // The view crosses threads by value: small enough.
        assert!(std::mem::size_of::<FilterView>() <= 512);
    }
}
