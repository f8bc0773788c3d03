//! Helpers of the navd-eval tests: synthetic trajectories written through the real writers.
#![allow(dead_code)]

use nalgebra::{SMatrix, Vector3};
use navd::attitude::Euler;
use navd::earth::{Geodetic, radii};
use navd::eval::{EvalError, EvalOptions, Evaluation, TrajectoryReader, evaluate};
use navd::filter::aiding::{
    AlignStatus, AligningEstimate, FilteredEpoch, NoiseScale, PhaseKind, Status, known,
};
use navd::filter::sensors::SensorEstimates;
use navd::formats::{FilteredWriter, NavFormat, NavWriter};
use navd::mech::NavState;

/// A trajectory sampled every `dt` from `t0`, `n` states: latitude, longitude and height
/// linear in time (about 10 m/s north, 5 m/s east, 0.5 m/s up), constant roll and pitch and
/// the yaw turning at 0.5 deg/s through 180 deg (to exercise the wrap).
pub fn truth_states(t0: f64, dt: f64, n: usize) -> Vec<NavState> {
    (0..n).map(|k| truth_at(t0 + k as f64 * dt)).collect()
}

/// The state of [`truth_states`] at time `t`.
pub fn truth_at(t: f64) -> NavState {
    let lat0 = 30.5f64.to_radians();
    let r = radii(lat0);
    NavState {
        t,
        pos: Geodetic {
            lat: lat0 + 10.0 * t / r.r_m,
            lon: 114.25f64.to_radians() + 5.0 * t / (r.r_n * lat0.cos()),
            h: 20.0 + 0.5 * t,
        },
        v_n: Vector3::new(10.0, 5.0, -0.5),
        q_b_n: Euler::from_degrees(1.0, 2.0, 179.0 + 0.5 * t).to_quat(),
    }
}

/// The states as a nav CSV (or KF-GINS nav text).
pub fn nav_text(states: &[NavState], format: NavFormat) -> String {
    let mut w = NavWriter::new(Vec::new(), "mem", format);
    for s in states {
        w.write_state(s).unwrap();
    }
    String::from_utf8(w.into_inner().unwrap()).unwrap()
}

/// A filtered epoch of `state` with covariance `p_nav`, running.
pub fn epoch(state: NavState, p_nav: SMatrix<f64, 9, 9>) -> FilteredEpoch {
    FilteredEpoch {
        t: state.t,
        state,
        sensors: SensorEstimates::default(),
        p_nav,
        sigma_sensors: [0.0; 12],
        observability: [f64::NAN; 21],
        status: Status {
            phase: PhaseKind::Running,
            aided: true,
            coasting_s: 0.0,
            stationary: false,
            rejected_total: 0,
            align: AlignStatus {
                waiting_for: 0,
                known: known::ALL,
            },
            noise: NoiseScale::ONE,
        },
        nav_valid: true,
        aligning: AligningEstimate::NONE,
    }
}

/// The epochs as a filtered CSV.
pub fn filtered_text(epochs: &[FilteredEpoch]) -> String {
    let mut w = FilteredWriter::new(Vec::new(), "mem");
    for e in epochs {
        w.write_epoch(e).unwrap();
    }
    String::from_utf8(w.into_inner().unwrap()).unwrap()
}

/// Evaluates in-memory files, named `truth.csv` and `nav.csv`.
pub fn eval(truth: &str, nav: &str, opts: &EvalOptions) -> Result<Evaluation, EvalError> {
    let t = TrajectoryReader::new(truth.as_bytes(), "truth.csv")?;
    let n = TrajectoryReader::new(nav.as_bytes(), "nav.csv")?;
    evaluate(t, "truth.csv", n, "nav.csv", opts)
}

/// `state` moved `north_m` north and turned by `yaw_deg` (about the local down axis, so that
/// the Euler yaw changes by exactly `yaw_deg`).
pub fn offset(state: &NavState, north_m: f64, dv_n: Vector3<f64>, yaw_deg: f64) -> NavState {
    let r = radii(state.pos.lat);
    let e = state.euler();
    NavState {
        t: state.t,
        pos: Geodetic {
            lat: state.pos.lat + north_m / (r.r_m + state.pos.h),
            ..state.pos
        },
        v_n: state.v_n + dv_n,
        q_b_n: Euler {
            yaw: e.yaw + yaw_deg.to_radians(),
            ..e
        }
        .to_quat(),
    }
}
