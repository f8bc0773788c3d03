//! Helpers shared by the integration tests: error-free IMU data of a vehicle at rest on the
//! Earth (see `navd::imu::stationary`), and runs of a mechanization on it.
#![allow(dead_code)]

pub mod aided;

use nalgebra::Vector3;
use navd::attitude::Euler;
use navd::earth::Geodetic;
use navd::imu::stationary::stationary_increment;
use navd::imu::{ImuIncrement, ImuSample, SampleKind};
use navd::mech::{Mechanization, NavState};

/// A state at rest at `lat_deg`, `lon_deg`, height `h`, with the given attitude (degrees).
pub fn rest_state(lat_deg: f64, lon_deg: f64, h: f64, rpy_deg: [f64; 3]) -> NavState {
    NavState {
        t: 0.0,
        pos: Geodetic::from_degrees(lat_deg, lon_deg, h),
        v_n: Vector3::zeros(),
        q_b_n: Euler::from_degrees(rpy_deg[0], rpy_deg[1], rpy_deg[2]).to_quat(),
    }
}

/// How a stationary run is set up.
#[derive(Clone, Copy)]
pub struct StationaryRun {
    /// IMU rate (Hz).
    pub rate_hz: f64,
    /// Duration (s).
    pub duration: f64,
    /// Accelerometer bias added to the IMU output (m/s^2).
    pub bias_a: Vector3<f64>,
    /// Gyro bias added to the IMU output (rad/s).
    pub bias_g: Vector3<f64>,
    /// Hold the vertical channel at the truth (perfect altitude aiding), as the classic
    /// horizontal-only error models assume.
    pub hold_vertical: bool,
    /// Call the observer every this many steps.
    pub every: usize,
}

impl StationaryRun {
    /// `duration` seconds at `rate_hz`, error-free, observer once per second.
    pub fn new(rate_hz: f64, duration: f64) -> Self {
        Self {
            rate_hz,
            duration,
            bias_a: Vector3::zeros(),
            bias_g: Vector3::zeros(),
            hold_vertical: false,
            every: rate_hz.round() as usize,
        }
    }
}

/// Runs `mech` on the stationary IMU of `truth` as set up in `run`, calling `each(t, state)`.
pub fn run_stationary<M: Mechanization>(
    mech: &mut M,
    truth: &NavState,
    run: StationaryRun,
    mut each: impl FnMut(f64, &NavState),
) {
    let StationaryRun {
        rate_hz,
        duration,
        bias_a,
        bias_g,
        hold_vertical,
        every,
    } = run;
    let dt = 1.0 / rate_hz;
    let n = (duration * rate_hz).round() as usize;
    for k in 1..=n {
        let t = k as f64 * dt;
        let clean = stationary_increment(&truth.pos, &truth.q_b_n, t, dt);
        let inc = ImuIncrement {
            dtheta_b: clean.dtheta_b + bias_g * dt,
            dv_b: clean.dv_b + bias_a * dt,
            ..clean
        };
        mech.step(&inc);
        if hold_vertical {
            let mut s = mech.state();
            s.pos.h = truth.pos.h;
            s.v_n.z = truth.v_n.z;
            mech.set_state(&s);
        }
        if k % every == 0 {
            each(t, &mech.state());
        }
    }
}

/// Horizontal distance between two states (m).
pub fn horizontal_error(est: &NavState, truth: &NavState) -> f64 {
    est.error_to(truth).dr_n.xy().norm()
}

/// A vehicle at rest.
#[derive(Debug, Clone, Copy)]
pub struct AtRest {
    /// Position.
    pub pos: Geodetic,
    /// Attitude.
    pub euler: Euler,
    /// Time of the initial state (s).
    pub t0: f64,
}

impl AtRest {
    /// At `lat_deg`, `lon_deg`, `h_m`, with attitude roll, pitch, yaw in degrees, from `t0`.
    pub fn new(lat_deg: f64, lon_deg: f64, h_m: f64, rpy_deg: [f64; 3], t0: f64) -> Self {
        Self {
            pos: Geodetic::from_degrees(lat_deg, lon_deg, h_m),
            euler: Euler::from_degrees(rpy_deg[0], rpy_deg[1], rpy_deg[2]),
            t0,
        }
    }

    /// The (true, constant) navigation state at time `t`.
    pub fn state(&self, t: f64) -> NavState {
        NavState {
            t,
            pos: self.pos,
            v_n: Vector3::zeros(),
            q_b_n: self.euler.to_quat(),
        }
    }

    /// Angular rate `w_ib_b` (rad/s) and specific force `f_b` (m/s^2).
    pub fn rates(&self) -> (Vector3<f64>, Vector3<f64>) {
        navd::imu::stationary::stationary_rates(&self.pos, &self.euler.to_quat())
    }

    /// Increments rows `k = 1..=n`, stamped `t0 + k dt`, each covering `(t0 + (k-1) dt, t0 + k dt]`.
    pub fn increments(&self, dt: f64, n: u64) -> impl Iterator<Item = ImuSample> + use<> {
        let (w, f) = self.rates();
        let t0 = self.t0;
        (1..=n).map(move |k| ImuSample {
            t: t0 + k as f64 * dt,
            gyro: w * dt,
            accel: f * dt,
            kind: SampleKind::Increments,
        })
    }

    /// Rate rows `k = 0..=n`, stamped `t0 + k dt` (including `t0`).
    pub fn rate_samples(&self, dt: f64, n: u64) -> impl Iterator<Item = ImuSample> + use<> {
        let (w, f) = self.rates();
        let t0 = self.t0;
        (0..=n).map(move |k| ImuSample {
            t: t0 + k as f64 * dt,
            gyro: w,
            accel: f,
            kind: SampleKind::Rates,
        })
    }
}
