//! Shared test (and benchmark) helpers: error-free IMU data of a vehicle at rest on the Earth.
//!
//! At rest the body turns with the Earth and feels the reaction to gravity, both constant in
//! the body frame: `w_ib_b = c_n_b w_ie_n`, `f_b = -c_n_b g_n` (Farrell eqn. 11.13, `g` the
//! normal gravity, which holds the centrifugal term). The increments over any interval are
//! then exact: `dtheta = c_n_b w_ie_n dt`, `dv = -c_n_b g_n dt`.
#![allow(dead_code)]

use nalgebra::Vector3;
use navd::attitude::Euler;
use navd::earth::{Geodetic, earth_rate_n, gravity_n};
use navd::imu::{ImuSample, SampleKind};
use navd::mech::NavState;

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
        let c_n_b = self.euler.to_quat().inverse();
        (
            c_n_b * earth_rate_n(self.pos.lat),
            -(c_n_b * gravity_n(self.pos.lat, self.pos.h)),
        )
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
