//! The nominal navigator: the per-sample half of the filter (the mechanization thread's work).
//!
//! Per IMU increment, in order:
//! 1. remove the current sensor-error estimates from the raw increment;
//! 2. integrate it with the mechanization (nothing else: no covariance work here);
//! 3. apply every correction that is due at this epoch ([`Correction::apply_at`]);
//! 4. emit the [`EpochRecord`] for the aiding side.
//!
//! A [`CorrectionKind::Reset`] restores a state at an earlier time and re-integrates the
//! increments kept since then (at most [`NominalConfig::history`] of them); it is used only for
//! initialisation and heading acquisition. Nothing here allocates after construction.

use std::collections::VecDeque;

use super::records::{Correction, CorrectionKind, EpochRecord};
use super::sensors::SensorEstimates;
use crate::imu::ImuIncrement;
use crate::mech::{AnyMech, MechKind, Mechanization, NavState};

/// Sizes and choices of the nominal navigator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalConfig {
    /// Mechanization frame.
    pub mech: MechKind,
    /// Raw increments kept for re-integration after a reset.
    pub history: usize,
    /// Corrections that may wait for their epoch at once; more are dropped and counted.
    pub queue: usize,
    /// Decay rates (1/s) of the accelerometer and gyro bias estimates. A Gauss-Markov bias
    /// reverts to zero, so its estimate must too (`db_hat/dt = -beta b_hat`) for the error
    /// `b - b_hat` to follow the filter's model `d(db)/dt = -beta db + w`; zero for random
    /// constants and random walks (see [`crate::errstate::model::bias_decay`]).
    pub bias_decay: [f64; 2],
}

impl NominalConfig {
    /// The nominal navigator that goes with the filter `cfg`, in frame `mech`: the bias
    /// estimates decay as the filter's bias model says ([`crate::errstate::model::bias_decay`]),
    /// the other settings are the defaults. `navd-replay` and the daemon both use it.
    pub fn for_filter(mech: MechKind, cfg: &crate::filter::config::AidingConfig) -> Self {
        use crate::errstate::model::bias_decay;
        Self {
            mech,
            bias_decay: [bias_decay(&cfg.imu.accel), bias_decay(&cfg.imu.gyro)],
            ..Self::default()
        }
    }
}

impl Default for NominalConfig {
    fn default() -> Self {
        Self {
            mech: MechKind::Ned,
            history: 1024,
            queue: 64,
            bias_decay: [0.0, 0.0],
        }
    }
}

/// Counters of the nominal navigator.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NominalStats {
    /// Corrections applied.
    pub applied: u64,
    /// Corrections applied later than their epoch (they arrived late).
    pub late: u64,
    /// Corrections dropped because the queue was full.
    pub dropped: u64,
    /// Resets whose reference time was older than the kept history.
    pub reset_truncated: u64,
}

/// The nominal navigator; see the module documentation.
#[derive(Debug, Clone)]
pub struct Nominal {
    cfg: NominalConfig,
    mech: Option<AnyMech>,
    sensors: SensorEstimates,
    queue: VecDeque<Correction>,
    history: VecDeque<ImuIncrement>,
    applied: u64,
    stats: NominalStats,
}

impl Nominal {
    /// An uninitialised navigator: it records increments until a reset gives it a state.
    pub fn new(cfg: NominalConfig) -> Self {
        Self {
            cfg,
            mech: None,
            sensors: SensorEstimates::default(),
            queue: VecDeque::with_capacity(cfg.queue),
            history: VecDeque::with_capacity(cfg.history),
            applied: 0,
            stats: NominalStats::default(),
        }
    }

    /// Counters.
    pub fn stats(&self) -> NominalStats {
        self.stats
    }

    /// The current state, once initialised.
    pub fn state(&self) -> Option<NavState> {
        self.mech.as_ref().map(|m| m.state())
    }

    /// The sensor-error estimates in use.
    pub fn sensors(&self) -> SensorEstimates {
        self.sensors
    }

    /// Steps the mechanization discarded as non-finite.
    pub fn rejected_steps(&self) -> u64 {
        self.mech.as_ref().map_or(0, |m| m.rejected_steps())
    }

    /// Queues a correction (from the aiding side) for its epoch.
    pub fn push_correction(&mut self, c: Correction) {
        if self.queue.len() >= self.cfg.queue {
            self.stats.dropped += 1;
            return;
        }
        self.queue.push_back(c);
    }

    /// Integrates one raw increment and returns the epoch record.
    #[inline]
    pub fn step(&mut self, raw: &ImuIncrement) -> EpochRecord {
        if self.history.len() == self.cfg.history {
            self.history.pop_front();
        }
        self.history.push_back(*raw);
        let [beta_a, beta_g] = self.cfg.bias_decay;
        if beta_a > 0.0 {
            self.sensors.b_a *= (-beta_a * raw.dt).exp();
        }
        if beta_g > 0.0 {
            self.sensors.b_g *= (-beta_g * raw.dt).exp();
        }
        let corrected = self.sensors.correct(raw);
        if let Some(m) = self.mech.as_mut() {
            m.step(&corrected);
        }
        while let Some(c) = self.queue.front().copied() {
            if c.apply_at > raw.t {
                break;
            }
            self.queue.pop_front();
            self.apply(&c, raw);
        }
        EpochRecord {
            raw: *raw,
            corrected,
            state: self.mech.as_ref().map_or(PLACEHOLDER, |m| m.state()),
            nav_valid: self.mech.is_some(),
            sensors: self.sensors,
            applied: self.applied,
        }
    }

    fn apply(&mut self, c: &Correction, raw: &ImuIncrement) {
        // An epoch interval is at most one sample long: a correction due before the start of
        // this interval arrived late.
        if c.apply_at < raw.t - raw.dt {
            self.stats.late += 1;
        }
        match c.kind {
            CorrectionKind::Delta { nav, sensors } => {
                if let Some(m) = self.mech.as_mut() {
                    m.correct(&nav);
                }
                self.sensors.b_a += sensors.b_a;
                self.sensors.b_g += sensors.b_g;
                self.sensors.s_a += sensors.s_a;
                self.sensors.s_g += sensors.s_g;
            }
            CorrectionKind::Reset {
                t_ref,
                state,
                sensors,
            } => {
                self.sensors = sensors;
                let mut m = AnyMech::new(self.cfg.mech, &state);
                if self.history.front().is_some_and(|f| f.t - f.dt > t_ref) {
                    self.stats.reset_truncated += 1;
                }
                for inc in self.history.iter().filter(|i| i.t > t_ref) {
                    m.step(&self.sensors.correct(inc));
                }
                self.mech = Some(m);
            }
        }
        self.applied = c.id;
        self.stats.applied += 1;
    }
}

/// The state placed in records before initialisation (never read: `nav_valid` is false).
const PLACEHOLDER: NavState = NavState {
    t: f64::NAN,
    pos: crate::earth::Geodetic {
        lat: 0.0,
        lon: 0.0,
        h: 0.0,
    },
    v_n: nalgebra::Vector3::new(0.0, 0.0, 0.0),
    q_b_n: nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(1.0, 0.0, 0.0, 0.0)),
};
