//! The navigator: what the replay driver calls at each epoch.
//!
//! A navigator owns the navigation solution. The driver hands it every validated IMU increment
//! in time order ([`Navigator::propagate`]) and writes [`Navigator::solution`] after each one.
//! [`FreeInertial`] (the mechanization alone) is the first navigator; an aided navigator (an
//! error-state Kalman filter around a mechanization) implements the same trait and adds its
//! measurement updates, which the driver will call for the aiding events of its input.

use crate::imu::ImuIncrement;
use crate::mech::{AnyMech, MechKind, Mechanization, NavState};

/// Something that turns IMU increments (and later aiding measurements) into a navigation
/// solution.
pub trait Navigator {
    /// Advances the solution over one validated increment, `(inc.t - inc.dt, inc.t]`.
    fn propagate(&mut self, inc: &ImuIncrement);

    /// The current navigation solution.
    fn solution(&self) -> NavState;
}

/// Free-inertial navigation: the mechanization integrates the increments, nothing corrects it.
#[derive(Debug, Clone)]
pub struct FreeInertial<M = AnyMech> {
    mech: M,
}

impl FreeInertial<AnyMech> {
    /// A free-inertial navigator with mechanization `kind` starting at `init`.
    pub fn new(kind: MechKind, init: &NavState) -> Self {
        Self {
            mech: AnyMech::new(kind, init),
        }
    }
}

impl<M: Mechanization> FreeInertial<M> {
    /// A free-inertial navigator around an existing mechanization.
    pub fn with_mechanization(mech: M) -> Self {
        Self { mech }
    }

    /// The mechanization.
    pub fn mechanization(&self) -> &M {
        &self.mech
    }
}

impl<M: Mechanization> Navigator for FreeInertial<M> {
    #[inline]
    fn propagate(&mut self, inc: &ImuIncrement) {
        self.mech.step(inc);
    }

    #[inline]
    fn solution(&self) -> NavState {
        self.mech.state()
    }
}
