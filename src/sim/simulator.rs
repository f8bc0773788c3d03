//! The simulator as a generator: one IMU epoch (and any GNSS fix due) per call.
//!
//! Epochs are `t_k = t0 + k / rate`, `k = 0..=K` with `K = floor(duration * rate)`. Over each
//! interval `(t_{k-1}, t_k]` the position is integrated by RK4 over `N` equal substeps (the
//! scenario's `substeps`), the exact `w_ib_b` and `f_b` ([`super::trajectory`]) are evaluated at
//! the `N + 1` nodes, and the increments are their integrals in the moving body frame by the
//! composite Simpson rule,
//! `integral = h/3 [y_0 + 4 y_1 + 2 y_2 + ... + 4 y_{N-1} + y_N]`, `h = dt / N`,
//! whose error is `-(dt h^4 / 180) y''''`: far below the rounding of the outputs for any
//! vehicle motion. No coning or sculling compensation is applied: that is the mechanization's
//! job, as with a real IMU. The rate sample at `t_k` is the instantaneous value at the node.
//!
//! With `[imu.vibration]` the vibration ([`super::vibration`]) is added to the sensor input
//! (`x + vibration`, through the error model; the truth stays unvibrated), and with
//! `[imu.timestamps]` the samples carry jittered stamps ([`super::stamps`]) while the truth,
//! the bias and the data stay on the regular grid. Both have random streams of their own, so
//! the other draws, and a scenario without them, are unchanged bit for bit. With the IMU errors
//! disabled neither applies: the IMU outputs the exact truth at the exact times.
//!
//! GNSS measurement times falling inside a substep get the truth by a partial RK4 step to that
//! exact time. A fix is returned with the first epoch at or after its arrival time.

use std::collections::VecDeque;

use nalgebra::Vector3;

use super::gnss::GnssGenerator;
use super::imu_errors::{ImuBias, ImuErrorGenerator, RealisedImuErrors};
use super::profile::{MotionProfile, ProfileError};
use super::scenario::Scenario;
use super::stamps::StampJitter;
use super::trajectory::{PositionSum, Truth, offset, rk4_position, truth_at};
use super::vibration::{EquivalentNoise, VibrationGenerator};
use crate::gnss::GnssFix;
use crate::imu::{ImuIncrement, ImuSample, SampleKind};
use crate::mech::NavState;

/// Tolerance for comparing a GNSS time with an epoch time computed by a different formula (s).
const TIME_EPS: f64 = 1e-9;

/// Why a simulator cannot be built from a scenario.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The motion cannot be driven.
    #[error(transparent)]
    Profile(#[from] ProfileError),
    /// An IMU setting is unusable.
    #[error("imu: {0}")]
    Imu(&'static str),
}

/// Everything the simulator produces at one IMU epoch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimEpoch {
    /// The true state and the error-free rates at `t_k`.
    pub truth: Truth,
    /// Measured rates at `t_k` (`kind == Rates`); `t` is the reported stamp (`t_k` unless the
    /// scenario has stamp jitter).
    pub rates: ImuSample,
    /// Measured increments over `(t_{k-1}, t_k]` (`kind == Increments`), stamped as the rates;
    /// `None` at `t0`.
    pub increment: Option<ImuSample>,
    /// The error-free increments over the same interval; `None` at `t0`.
    pub true_increment: Option<ImuIncrement>,
    /// Total IMU bias applied at this epoch.
    pub bias: ImuBias,
    /// A GNSS fix delivered at this epoch (its `t_arrival` is in `(t_{k-1}, t_k]`).
    pub gnss: Option<GnssFix>,
}

/// The truth simulator; see the module documentation.
#[derive(Debug, Clone)]
pub struct Simulator {
    profile: MotionProfile,
    t0: f64,
    rate_hz: f64,
    substeps: usize,
    n_intervals: u64,
    /// Index of the next epoch to produce.
    k: u64,
    /// Truth at epoch `k - 1` (at `t0` before the first call).
    truth: Truth,
    /// Truth at `t0`.
    initial: Truth,
    /// The position, compensated sum of the RK4 steps.
    pos: PositionSum,
    errors: ImuErrorGenerator,
    vibration: Option<VibrationGenerator>,
    /// Datasheet white-noise densities (gyro, accel), SI.
    white: (f64, f64),
    stamps: Option<StampJitter>,
    gnss: Option<GnssGenerator>,
    pending: VecDeque<GnssFix>,
}

impl Simulator {
    /// A simulator for `scenario`.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        let imu = &scenario.imu;
        if !(imu.rate_hz.is_finite() && imu.rate_hz > 0.0) {
            return Err(SimError::Imu("rate_hz must be > 0"));
        }
        if imu.substeps < 2 || imu.substeps % 2 != 0 {
            return Err(SimError::Imu("substeps must be even and >= 2"));
        }
        let profile = MotionProfile::new(scenario.motion_start(), &scenario.segments)?;
        let t0 = profile.t0();
        let dt = imu.dt();
        let n_intervals = ((profile.t_end() - t0) * imu.rate_hz + 1e-6).floor() as u64;
        let t_last = t0 + n_intervals as f64 / imu.rate_hz;
        let mut errors = if imu.errors_enabled {
            ImuErrorGenerator::new(&imu.errors, imu.seed, dt)
        } else {
            ImuErrorGenerator::disabled(dt)
        };
        errors.set_turn_on_bias(imu.turn_on_bias_gyro, imu.turn_on_bias_accel);
        let truth = truth_at(t0, &profile.at(t0), &scenario.start.pos);
        let (vibration, stamps) = if imu.errors_enabled {
            (
                imu.vibration
                    .as_ref()
                    .map(|v| VibrationGenerator::new(v, truth.v_n.norm())),
                imu.stamps.as_ref().map(|s| StampJitter::new(s, dt)),
            )
        } else {
            (None, None)
        };
        Ok(Self {
            gnss: scenario
                .gnss
                .as_ref()
                .map(|g| GnssGenerator::new(g, t0, t_last)),
            profile,
            t0,
            rate_hz: imu.rate_hz,
            substeps: imu.substeps,
            n_intervals,
            k: 0,
            truth,
            initial: truth,
            pos: PositionSum::new(&scenario.start.pos),
            errors,
            vibration,
            white: (imu.errors.gyro.white, imu.errors.accel.white),
            stamps,
            pending: VecDeque::new(),
        })
    }

    /// Time of the first epoch (s).
    pub fn t0(&self) -> f64 {
        self.t0
    }

    /// IMU interval (s).
    pub fn dt(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// Number of epochs the simulator produces (including the one at `t0`).
    pub fn n_epochs(&self) -> u64 {
        self.n_intervals + 1
    }

    /// The truth at `t0`.
    pub fn initial_truth(&self) -> Truth {
        self.initial
    }

    /// The true navigation state at `t0` (what a replay should start from).
    pub fn initial_state(&self) -> NavState {
        self.initial.nav_state()
    }

    /// The IMU error constants drawn for this run.
    pub fn realised_errors(&self) -> &RealisedImuErrors {
        self.errors.realised()
    }

    /// The IMU error generator (its current bias parts, for analysis).
    pub fn imu_errors(&self) -> &ImuErrorGenerator {
        &self.errors
    }

    /// The vibration generator, when the scenario has one and the IMU errors are enabled.
    pub fn vibration(&self) -> Option<&VibrationGenerator> {
        self.vibration.as_ref()
    }

    /// Datasheet white noise plus vibration as equivalent white-noise densities, for the
    /// vehicle at rest (`over_run == false`) or with the vibration variances averaged over the
    /// commanded speed at every epoch of the run. `None` without vibration.
    pub fn equivalent_noise(&self, over_run: bool) -> Option<EquivalentNoise> {
        let v = self.vibration.as_ref()?.config();
        let white = (self.white.0, self.white.1);
        let dt = self.dt();
        Some(if over_run {
            let speeds = (0..self.n_epochs()).map(|k| self.profile.at(self.epoch_time(k)).speed);
            EquivalentNoise::new(v, white, dt, speeds)
        } else {
            EquivalentNoise::new(v, white, dt, [0.0])
        })
    }

    /// The commanded motion.
    pub fn profile(&self) -> &MotionProfile {
        &self.profile
    }

    /// Fixes measured but not delivered (their arrival is after the current epoch). After the
    /// last epoch these are the fixes a receiver would have delivered after the run ended.
    pub fn drain_pending_gnss(&mut self) -> Vec<GnssFix> {
        self.pending.drain(..).collect()
    }

    fn epoch_time(&self, k: u64) -> f64 {
        self.t0 + k as f64 / self.rate_hz
    }

    /// Measures every GNSS fix with time in `(t, t_next]` from the position `pos` at `t`.
    fn measure_gnss(
        &mut self,
        t: f64,
        t_next: f64,
        pos: &crate::earth::Geodetic,
        v: &Vector3<f64>,
    ) {
        let Some(g) = self.gnss.as_mut() else {
            return;
        };
        while let Some(tg) = g.next_time() {
            if tg > t_next + TIME_EPS {
                break;
            }
            let truth = if tg <= t {
                truth_at(tg, &self.profile.at(tg), pos)
            } else {
                let (d, c) = rk4_position(&self.profile, t, tg - t, pos, v);
                truth_at(tg, &c, &offset(pos, &d))
            };
            self.pending.push_back(g.measure(&truth));
        }
    }

    fn deliver_gnss(&mut self, t_k: f64) -> Option<GnssFix> {
        match self.pending.front() {
            Some(f) if f.t_arrival <= t_k + TIME_EPS => self.pending.pop_front(),
            _ => None,
        }
    }

    /// Integrates one IMU interval from `self.truth`; returns the new truth and the exact
    /// increments.
    fn integrate_interval(&mut self, t_prev: f64, t_k: f64) -> (Truth, Vector3<f64>, Vector3<f64>) {
        let n = self.substeps;
        let h = (t_k - t_prev) / n as f64;
        let mut sum_w = self.truth.w_ib_b;
        let mut sum_f = self.truth.f_b;
        let mut cur = self.truth;
        for j in 1..=n {
            let t_next = if j == n { t_k } else { t_prev + j as f64 * h };
            self.measure_gnss(cur.t, t_next, &cur.pos, &cur.v_n);
            let (d, cmd) = rk4_position(&self.profile, cur.t, t_next - cur.t, &cur.pos, &cur.v_n);
            self.pos.add(&d);
            cur = truth_at(t_next, &cmd, &self.pos.pos());
            let weight = if j == n {
                1.0
            } else if j % 2 == 1 {
                4.0
            } else {
                2.0
            };
            sum_w += weight * cur.w_ib_b;
            sum_f += weight * cur.f_b;
        }
        (cur, sum_w * (h / 3.0), sum_f * (h / 3.0))
    }

    /// The next epoch, or `None` after the last one.
    pub fn next_epoch(&mut self) -> Option<SimEpoch> {
        if self.k > self.n_intervals {
            return None;
        }
        let t_k = self.epoch_time(self.k);
        let stamp = match self.stamps.as_mut() {
            Some(s) => s.stamp(t_k),
            None => t_k,
        };
        let (increment, true_increment) = if self.k == 0 {
            let pos = self.truth.pos;
            let v = self.truth.v_n;
            self.measure_gnss(t_k, t_k, &pos, &v);
            (None, None)
        } else {
            let t_prev = self.epoch_time(self.k - 1);
            let (truth, dtheta, dv) = self.integrate_interval(t_prev, t_k);
            self.truth = truth;
            self.errors.advance();
            let (g, a) = match self.vibration.as_mut() {
                Some(v) => {
                    let s = v.step(t_k - t_prev, self.truth.v_n.norm());
                    let (x, y) = (dtheta + s.dtheta, dv + s.dv);
                    self.errors.apply_increments(&x, &y, t_k - t_prev)
                }
                None => self.errors.apply_increments(&dtheta, &dv, t_k - t_prev),
            };
            (
                Some(ImuSample {
                    t: stamp,
                    gyro: g,
                    accel: a,
                    kind: SampleKind::Increments,
                }),
                Some(ImuIncrement {
                    t: t_k,
                    dt: t_k - t_prev,
                    dtheta_b: dtheta,
                    dv_b: dv,
                }),
            )
        };
        let (g, a) = match self.vibration.as_ref() {
            Some(v) => {
                let s = v.sample();
                let (x, y) = (
                    self.truth.w_ib_b + s.gyro_rate,
                    self.truth.f_b + s.accel_rate,
                );
                self.errors.apply_rates(&x, &y)
            }
            None => self.errors.apply_rates(&self.truth.w_ib_b, &self.truth.f_b),
        };
        self.k += 1;
        Some(SimEpoch {
            truth: self.truth,
            rates: ImuSample {
                t: stamp,
                gyro: g,
                accel: a,
                kind: SampleKind::Rates,
            },
            increment,
            true_increment,
            bias: self.errors.bias(),
            gnss: self.deliver_gnss(t_k),
        })
    }
}

impl Iterator for Simulator {
    type Item = SimEpoch;

    fn next(&mut self) -> Option<SimEpoch> {
        self.next_epoch()
    }
}
