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
use crate::mech::NavState;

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
