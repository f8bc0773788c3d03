//! Measurement models: each turns an aiding measurement and the prior estimate at the
//! measurement time into a linearised [`Innovation`] `y = z - h(x_hat) = H dx + v`.
//!
//! All models use the crate's error convention (truth minus estimate, `phi_n` with
//! `c_b_n = (I + [phi x]) c_b_n_hat`) and return `H` over the named slots of
//! [`crate::errstate::layout`].

pub mod altitude;
pub mod gnss;
pub mod heading;
pub mod nhc;
pub mod stationary;
pub mod zero_motion;

use nalgebra::{Matrix3, Vector3};

pub use crate::filter::update::Innovation;
use crate::gnss::GnssFix;
use crate::mech::NavState;

/// An external aiding measurement, as it reaches the filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Aid {
    /// A GNSS position (and velocity) fix.
    Gnss(GnssFix),
    /// An ellipsoidal height (barometer referenced to the ellipsoid, or a known height).
    Altitude {
        /// Measurement time (s).
        t: f64,
        /// When it became available (s).
        t_arrival: f64,
        /// Height (m).
        h_m: f64,
        /// One sigma (m).
        sigma_m: f64,
    },
    /// A yaw measurement (dual-antenna GNSS, magnetometer).
    Heading {
        /// Measurement time (s).
        t: f64,
        /// When it became available (s).
        t_arrival: f64,
        /// Yaw of the body x axis (rad).
        yaw_rad: f64,
        /// One sigma (rad).
        sigma_rad: f64,
    },
}

impl Aid {
    /// Measurement time.
    pub fn t(&self) -> f64 {
        match self {
            Aid::Gnss(f) => f.t,
            Aid::Altitude { t, .. } | Aid::Heading { t, .. } => *t,
        }
    }

    /// Time the measurement became available.
    pub fn t_arrival(&self) -> f64 {
        match self {
            Aid::Gnss(f) => f.t_arrival,
            Aid::Altitude { t_arrival, .. } | Aid::Heading { t_arrival, .. } => *t_arrival,
        }
    }

    /// Whether every number is usable (finite, sigmas positive, arrival not before the
    /// measurement, coordinates possible).
    pub fn is_valid(&self) -> bool {
        match self {
            Aid::Gnss(f) => f.is_valid() && f.pos.h.abs() < 1e7,
            Aid::Altitude {
                t,
                t_arrival,
                h_m,
                sigma_m,
            } => {
                t.is_finite()
                    && t_arrival >= t
                    && h_m.is_finite()
                    && h_m.abs() < 1e7
                    && sigma_m.is_finite()
                    && *sigma_m > 0.0
            }
            Aid::Heading {
                t,
                t_arrival,
                yaw_rad,
                sigma_rad,
            } => {
                t.is_finite()
                    && t_arrival >= t
                    && yaw_rad.is_finite()
                    && sigma_rad.is_finite()
                    && *sigma_rad > 0.0
            }
        }
    }
}

/// The prior estimate at a measurement time: the navigation state and the corrected IMU rate
/// there (needed by the lever-arm and non-holonomic models).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prior {
    /// Estimated state (nominal plus any correction not yet applied).
    pub state: NavState,
    /// Corrected angular rate `w_ib_b` (rad/s).
    pub w_ib_b: Vector3<f64>,
}

impl Prior {
    /// Body-to-NED rotation matrix.
    pub fn c_b_n(&self) -> Matrix3<f64> {
        self.state.q_b_n.to_rotation_matrix().into_inner()
    }
}
