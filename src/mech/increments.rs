//! Two-sample coning and sculling corrections for IMU increments.
//!
//! Over one interval the body rotates, so `dtheta` is not exactly the rotation vector of
//! `b(k)` relative to `b(k-1)` (coning) and `dv` is not the velocity change resolved in
//! `b(k-1)` (rotation and sculling). Assuming the angular rate and specific force vary linearly
//! over two successive intervals, the corrections are (Savage, *Strapdown Analytics*, 2nd ed.,
//! sections 7.1.1.1 and 7.2.2.2; Shin 2001, eqns. 2.38 and 2.48):
//! - rotation vector `phi = dtheta_k + (1/12) dtheta_{k-1} x dtheta_k`;
//! - velocity increment in `b(k-1)`:
//!   `dv' = dv_k + (1/2) dtheta_k x dv_k + (1/12) (dtheta_{k-1} x dv_k + dv_{k-1} x dtheta_k)`.

use nalgebra::Vector3;

/// Coning-corrected rotation vector and rotation- and sculling-corrected velocity increment
/// from the current and previous increments.
#[inline]
pub fn coning_sculling(
    dtheta: &Vector3<f64>,
    dv: &Vector3<f64>,
    prev_dtheta: &Vector3<f64>,
    prev_dv: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let phi = dtheta + prev_dtheta.cross(dtheta) / 12.0;
    let dv_c = dv + 0.5 * dtheta.cross(dv) + (prev_dtheta.cross(dv) + prev_dv.cross(dtheta)) / 12.0;
    (phi, dv_c)
}

/// The previous increment a mechanization keeps for [`coning_sculling`]. Before the first step
/// it is zero, which leaves the first increment uncorrected.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PrevIncrement {
    /// Previous angle increment (rad).
    pub dtheta: Vector3<f64>,
    /// Previous velocity increment (m/s).
    pub dv: Vector3<f64>,
}

impl PrevIncrement {
    /// Corrects the increment with this history and remembers it for the next step.
    #[inline]
    pub fn apply(
        &mut self,
        dtheta: &Vector3<f64>,
        dv: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let out = coning_sculling(dtheta, dv, &self.dtheta, &self.dv);
        self.dtheta = *dtheta;
        self.dv = *dv;
        out
    }
}
