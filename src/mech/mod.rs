//! Strapdown inertial mechanizations (seed section 11.2 onward).
//!
//! Three implementations of the same kinematics, behind one trait:
//! - [`NedMech`]: the geographic frame, state latitude/longitude/height, `v_n`, `c_b_n`
//!   (Farrell section 11.2.4). Undefined at the poles (the longitude rate is singular).
//! - [`EarthFixedMech::ecef`]: the ECEF frame, state `r_e`, `v_e`, `c_b_e` (section 11.2.2).
//! - [`EarthFixedMech::tangent`]: a tangent plane fixed to the Earth at an origin, state `r_t`,
//!   `v_t`, `c_b_t` (section 11.2.3).
//!
//! All three integrate the increments of [`crate::imu::ImuIncrement`] with the same two-sample
//! coning and sculling corrections ([`increments`]) and report and accept their state in one
//! geodetic form, [`NavState`], so that the error-state filter can run on any of them.
//! The per-sample step allocates nothing.

pub mod earth_fixed;
pub mod increments;
pub mod ned;
pub mod state;

pub use earth_fixed::EarthFixedMech;
pub use ned::NedMech;
pub use state::{NavError, NavState};

use crate::imu::ImuIncrement;

/// A strapdown mechanization: integrates IMU increments into position, velocity and attitude.
pub trait Mechanization {
    /// Integrates one increment covering `(inc.t - inc.dt, inc.t]`. The increment must already
    /// be corrected for the sensor errors the caller estimates.
    ///
    /// A step whose result would not be finite (non-finite or absurd input that slipped past
    /// the checks of [`crate::imu::IncrementBuilder`]) is discarded: the state stays as it was
    /// and [`Mechanization::rejected_steps`] counts it.
    fn step(&mut self, inc: &ImuIncrement);

    /// Number of steps discarded because their result was not finite.
    fn rejected_steps(&self) -> u64;

    /// The current state in geodetic form.
    fn state(&self) -> NavState;

    /// Replaces the current state, keeping the integration history (the previous increment
    /// for coning and sculling, the last step's change for the midpoint extrapolation).
    fn set_state(&mut self, s: &NavState);

    /// Applies an error estimate (truth minus estimate) to the state; see [`NavState::corrected`].
    fn correct(&mut self, e: &NavError) {
        let s = self.state().corrected(e);
        self.set_state(&s);
    }
}

/// Which mechanization to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MechKind {
    /// Geographic NED frame.
    #[default]
    Ned,
    /// ECEF frame.
    Ecef,
    /// Tangent plane at the initial position.
    Tangent,
}

/// Any of the mechanizations, chosen at run time (static dispatch on the per-sample path).
#[derive(Debug, Clone, Copy)]
pub enum AnyMech {
    /// See [`NedMech`].
    Ned(NedMech),
    /// See [`EarthFixedMech`] (ECEF or tangent plane).
    EarthFixed(EarthFixedMech),
}

impl AnyMech {
    /// A mechanization of `kind` starting at `s` (the tangent plane takes its origin there).
    pub fn new(kind: MechKind, s: &NavState) -> Self {
        match kind {
            MechKind::Ned => Self::Ned(NedMech::new(s)),
            MechKind::Ecef => Self::EarthFixed(EarthFixedMech::ecef(s)),
            MechKind::Tangent => Self::EarthFixed(EarthFixedMech::tangent(s.pos, s)),
        }
    }
}

impl Mechanization for AnyMech {
    #[inline]
    fn step(&mut self, inc: &ImuIncrement) {
        match self {
            Self::Ned(m) => m.step(inc),
            Self::EarthFixed(m) => m.step(inc),
        }
    }

    fn rejected_steps(&self) -> u64 {
        match self {
            Self::Ned(m) => m.rejected_steps(),
            Self::EarthFixed(m) => m.rejected_steps(),
        }
    }

    fn state(&self) -> NavState {
        match self {
            Self::Ned(m) => m.state(),
            Self::EarthFixed(m) => m.state(),
        }
    }

    fn set_state(&mut self, s: &NavState) {
        match self {
            Self::Ned(m) => m.set_state(s),
            Self::EarthFixed(m) => m.set_state(s),
        }
    }

    fn correct(&mut self, e: &NavError) {
        match self {
            Self::Ned(m) => m.correct(e),
            Self::EarthFixed(m) => m.correct(e),
        }
    }
}
