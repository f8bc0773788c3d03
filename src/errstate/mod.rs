//! The linear error-state model of the strapdown INS (Farrell section 11.4) and its
//! discretisation.
//!
//! State vector (truth minus estimate), 15 or 21 elements, slots named in [`layout`]:
//! `dr_n` (NED position error, m), `dv_n` (m/s), `phi_n` (attitude error, rad), `db_a` (accelerometer
//! bias, m/s^2), `db_g` (gyro bias, rad/s) and, with 21 states, `ds_a`, `ds_g` (scale factors).
//!
//! - [`model`]: the continuous-time `F`, the noise input and its spectral density (`G Q G^T`),
//!   evaluated along the estimated trajectory.
//! - [`discrete`]: the transition matrix `Phi` and the discrete noise `Qd`, by Van Loan's method
//!   (exact for constant `F`) or a second-order series (the filter's per-step form).
//! - [`propagate`]: `P <- Phi P Phi^T + Qd` exploiting the block sparsity of `Phi`.

pub mod discrete;
pub mod layout;
pub mod model;
pub mod propagate;

pub use discrete::{discretize_series, discretize_van_loan};
pub use layout::{ATT, BA, BG, POS, SA, SG, VEL};
pub use model::{ErrorModel, Linearization};
pub use propagate::CovPropagator;
