//! Helpers shared by the integration tests.
#![allow(dead_code)]

use nalgebra::Vector3;
use navd::attitude::Euler;
use navd::earth::Geodetic;
use navd::imu::ImuIncrement;
use navd::imu::stationary::stationary_increment;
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
