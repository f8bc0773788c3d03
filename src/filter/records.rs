//! What passes between the nominal navigator and the aiding filter.
//!
//! The nominal side (the mechanization thread in the daemon) emits one [`EpochRecord`] per IMU
//! epoch; the aiding side (the aiding thread) answers with [`Correction`]s, each tagged with the
//! epoch at which it takes effect, so that the daemon and the offline replay apply every
//! correction at the same epoch.

use nalgebra::SVector;

use super::sensors::SensorEstimates;
use crate::errstate::layout::{ATT, POS, VEL};
use crate::imu::ImuIncrement;
use crate::mech::{NavError, NavState};

/// One IMU epoch as integrated by the nominal navigator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpochRecord {
    /// The raw increment over `(t - dt, t]`, as received.
    pub raw: ImuIncrement,
    /// The increment after removing `sensors`, as integrated.
    pub corrected: ImuIncrement,
    /// Nominal state at `raw.t`, after any correction applied at this epoch. Meaningless while
    /// `nav_valid` is false (before initialisation).
    pub state: NavState,
    /// Whether `state` holds an initialised navigation solution.
    pub nav_valid: bool,
    /// Sensor-error estimates in use after this epoch.
    pub sensors: SensorEstimates,
    /// Identifier of the last correction applied at or before this epoch (0: none).
    pub applied: u64,
}

/// What a correction does to the nominal state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CorrectionKind {
    /// Add an error estimate (truth minus estimate) to the state and the sensor estimates.
    Delta {
        /// Navigation part.
        nav: NavError,
        /// Sensor part, added to the current estimates.
        sensors: SensorEstimates,
    },
    /// Replace the state by `state`, valid at `t_ref`, and the sensor estimates by `sensors`,
    /// then integrate the stored increments after `t_ref` up to the current epoch
    /// (initialisation and heading acquisition, where a linear correction would not hold).
    Reset {
        /// Time `state` refers to.
        t_ref: f64,
        /// The new state at `t_ref`.
        state: NavState,
        /// The new sensor estimates.
        sensors: SensorEstimates,
    },
}

/// A correction and the epoch at which it takes effect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Correction {
    /// Increasing identifier, from 1.
    pub id: u64,
    /// Applied at the end of the first epoch whose time is at or after this.
    pub apply_at: f64,
    /// What to do.
    pub kind: CorrectionKind,
}

/// Splits an error-state vector into the navigation and sensor parts of a correction.
pub fn split_error<const N: usize>(dx: &SVector<f64, N>) -> (NavError, SensorEstimates) {
    let nav = NavError {
        dr_n: dx.fixed_rows::<3>(POS).into(),
        dv_n: dx.fixed_rows::<3>(VEL).into(),
        phi_n: dx.fixed_rows::<3>(ATT).into(),
    };
    let mut sensors = SensorEstimates::default();
    sensors.add(dx);
    (nav, sensors)
}
/// The nominal state at `t` between the records `prev` and `rec` (`prev.t < t <= rec.t`):
/// linear in position and velocity, spherical in attitude. If a correction was applied at
/// `rec`, the state before it is `prev` moved by its velocity.
pub fn interpolate(prev: Option<&EpochRecord>, rec: &EpochRecord, t: f64) -> NavState {
    let Some(p) = prev.filter(|p| p.nav_valid) else {
        return rec.state;
    };
    let span = rec.raw.t - p.raw.t;
    if span <= 0.0 || t >= rec.raw.t {
        return rec.state;
    }
    let f = ((t - p.raw.t) / span).clamp(0.0, 1.0);
    let (a, b) = (&p.state, &rec.state);
    if rec.applied != p.applied {
        let moved = NavState { t, ..*a };
        let dr = a.v_n * (t - a.t);
        return moved.corrected(&crate::mech::NavError {
            dr_n: dr,
            ..Default::default()
        });
    }
    NavState {
        t,
        pos: crate::earth::Geodetic {
            lat: a.pos.lat + f * (b.pos.lat - a.pos.lat),
            lon: a.pos.lon + f * crate::attitude::wrap_pi(b.pos.lon - a.pos.lon),
            h: a.pos.h + f * (b.pos.h - a.pos.h),
        },
        v_n: a.v_n.lerp(&b.v_n, f),
        q_b_n: a.q_b_n.slerp(&b.q_b_n, f),
    }
}
