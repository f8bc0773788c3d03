//! Continuous-time error-state model `d(dx)/dt = F dx + G w` (Farrell section 11.4).
//!
//! Derived for the crate's convention (truth minus estimate, `c_b_n = (I + [phi x]) c_b_n_hat`)
//! from the NED mechanization equations, with the IMU model of [`crate::imu::error_model`]
//! (`f_meas = (I + S_a) f + b_a + w_a`, and likewise for the gyros). With `f_n = c_b_n f_b`,
//! `w_in_n = w_ie_n + w_en_n` and `D_*` the Jacobians of the Earth and transport rates with
//! respect to position and velocity error:
//!
//! ```text
//! d(dr)/dt  = F_rr dr + dv
//! d(dv)/dt  = ([v x](2 D_ie + D_en,r) + D_g) dr + ([v x] D_en,v - [(2 w_ie + w_en) x]) dv
//!             - [f_n x] phi - c_b_n db_a - c_b_n diag(f_b) ds_a - c_b_n w_a
//! d(phi)/dt = -(D_ie + D_en,r) dr - D_en,v dv - [w_in x] phi
//!             - c_b_n db_g - c_b_n diag(w_ib_b) ds_g - c_b_n w_g
//! d(db)/dt  = -beta db + w_b
//! d(ds)/dt  = 0                        (random constants)
//! ```
//!
//! **Bias state.** One state per axis carries the whole bias: turn-on constant, Gauss-Markov
//! instability and random walk. Its driving noise is the sum of the Gauss-Markov PSD
//! `2 sigma^2 / tau` and the random-walk PSD. When the datasheet gives no turn-on bias the state
//! is the Gauss-Markov process itself (`beta = 1 / tau`). When it does, a decaying state would
//! wrongly forget the constant part, so `beta = 0`: the state is a random constant plus a
//! random walk whose short-term increments equal the Gauss-Markov ones; its variance grows
//! without bound past `tau` where the true one saturates, a conservative over-bound.
//!
//! **Gravity and Schuler.** `D_g` holds the gravity error of eqn. 11.21 in this formulation: the
//! vertical term `d g_D / d r_D = +2 g / R` (the unstable vertical channel, eigenvalue
//! `+sqrt(2 g / R)`). The horizontal terms `-g/R dn`, `-g/R de` of eqn. 11.22 belong to the
//! formulation whose attitude error is taken relative to the *computed* frame (the psi-angle
//! model); here the attitude error `phi` is taken relative to the *true* geographic frame, so
//! the same restoring force enters through the transport-rate coupling `-D_en,v dv` of the
//! attitude equation together with `-[f_n x] phi`: a north velocity error tilts the computed
//! frame by `dv_N / R` per second, and the tilt feeds back `-g phi_E` into the north
//! acceleration. The two models are related by `psi = phi - dtheta` (the position angle) and
//! have the same eigenvalues: the Schuler frequency `sqrt(g / R)` split by the Foucault
//! frequency `w_ie sin(lat)`, the Earth-rate mode and the vertical pair. The tests check these
//! eigenvalues and the agreement of this model with the nonlinear mechanization.
//!
//! Small terms dropped, as in Farrell and Groves: the derivatives of the radii of curvature with
//! latitude and of `R` with time (of order `e^2` relative), and second-order error products.

use nalgebra::{Matrix3, SMatrix, Vector3};

use super::layout::{ATT, BA, BG, POS, SA, SG, VEL};
use crate::attitude::skew;
use crate::earth::geodetic::{Geodetic, radii};
use crate::earth::gravity::gravity_n_position_jacobian;
use crate::earth::rates::{earth_rate_n, transport_rate_n};
use crate::earth::wgs84::OMEGA_IE;
use crate::imu::ImuErrors;
use crate::mech::NavState;

/// The estimated trajectory point the model is linearised about.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearization {
    /// Estimated position.
    pub pos: Geodetic,
    /// Estimated velocity, NED (m/s).
    pub v_n: Vector3<f64>,
    /// Estimated body-to-NED rotation.
    pub c_b_n: Matrix3<f64>,
    /// Corrected specific force, body frame (m/s^2).
    pub f_b: Vector3<f64>,
    /// Corrected angular rate `w_ib_b` (rad/s).
    pub w_ib_b: Vector3<f64>,
}

impl Linearization {
    /// The linearisation point at a state, with the corrected IMU output there.
    pub fn new(s: &NavState, f_b: Vector3<f64>, w_ib_b: Vector3<f64>) -> Self {
        Self {
            pos: s.pos,
            v_n: s.v_n,
            c_b_n: s.q_b_n.to_rotation_matrix().into_inner(),
            f_b,
            w_ib_b,
        }
    }
}

/// The error-state model with `N` states: 15 (position, velocity, attitude, biases) or 21 (plus
/// scale factors).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorModel<const N: usize> {
    /// The instrument error model (SI).
    pub imu: ImuErrors,
}

/// Jacobians of the Earth rate and the transport rate with respect to the position error
/// (`d_ie_r`, `d_en_r`) and the velocity error (`d_en_v`), all resolved in NED.
struct RateJacobians {
    d_ie_r: Matrix3<f64>,
    d_en_r: Matrix3<f64>,
    d_en_v: Matrix3<f64>,
}

fn rate_jacobians(lin: &Linearization) -> (RateJacobians, Vector3<f64>, Vector3<f64>) {
    let (sl, cl) = lin.pos.lat.sin_cos();
    let tl = sl / cl;
    let r = radii(lin.pos.lat);
    let h = lin.pos.h;
    let (rm_h, rn_h) = (r.r_m + h, r.r_n + h);
    let (vn, ve) = (lin.v_n.x, lin.v_n.y);
    let w_ie = earth_rate_n(lin.pos.lat);
    let w_en = transport_rate_n(&r, tl, h, &lin.v_n);
    // d(w_ie_n)/d(lat) * d(lat)/d(dr_N), lat changes by dr_N / (R_M + h).
    let mut d_ie_r = Matrix3::zeros();
    d_ie_r[(0, 0)] = -OMEGA_IE * sl / rm_h;
    d_ie_r[(2, 0)] = -OMEGA_IE * cl / rm_h;
    // Transport rate: latitude through dr_N, height through dr_D = -dh.
    let mut d_en_r = Matrix3::zeros();
    d_en_r[(2, 0)] = -ve / (cl * cl * rn_h * rm_h);
    d_en_r[(0, 2)] = ve / (rn_h * rn_h);
    d_en_r[(1, 2)] = -vn / (rm_h * rm_h);
    d_en_r[(2, 2)] = -ve * tl / (rn_h * rn_h);
    let mut d_en_v = Matrix3::zeros();
    d_en_v[(0, 1)] = 1.0 / rn_h;
    d_en_v[(1, 0)] = -1.0 / rm_h;
    d_en_v[(2, 1)] = -tl / rn_h;
    (
        RateJacobians {
            d_ie_r,
            d_en_r,
            d_en_v,
        },
        w_ie,
        w_en,
    )
}

/// Position-error kinematics `F_rr` (NED metres; height error `dh = -dr_D`).
fn f_rr(lin: &Linearization) -> Matrix3<f64> {
    let r = radii(lin.pos.lat);
    let tl = lin.pos.lat.tan();
    let (rm_h, rn_h) = (r.r_m + lin.pos.h, r.r_n + lin.pos.h);
    let (vn, ve, vd) = (lin.v_n.x, lin.v_n.y, lin.v_n.z);
    Matrix3::new(
        -vd / rm_h,
        0.0,
        vn / rm_h,
        ve * tl / rm_h,
        -(vd / rn_h + vn * tl / rm_h),
        ve / rn_h,
        0.0,
        0.0,
        0.0,
    )
}

impl<const N: usize> ErrorModel<N> {
    /// The model for an IMU with the given error model.
    pub fn new(imu: ImuErrors) -> Self {
        const { assert!(N == 15 || N == 21, "the error state has 15 or 21 elements") };
        Self { imu }
    }

    /// Whether the scale-factor states are present.
    pub const HAS_SCALE: bool = N == 21;

    /// The system matrix `F` at `lin`.
    pub fn f(&self, lin: &Linearization) -> SMatrix<f64, N, N> {
        let (j, w_ie, w_en) = rate_jacobians(lin);
        let v_x = skew(&lin.v_n);
        let f_n = lin.c_b_n * lin.f_b;
        let c = lin.c_b_n;
        let mut f = SMatrix::<f64, N, N>::zeros();
        let mut put = |r: usize, col: usize, m: &Matrix3<f64>| {
            f.fixed_view_mut::<3, 3>(r, col).copy_from(m);
        };
        put(POS, POS, &f_rr(lin));
        put(POS, VEL, &Matrix3::identity());
        put(
            VEL,
            POS,
            &(v_x * (2.0 * j.d_ie_r + j.d_en_r)
                + gravity_n_position_jacobian(lin.pos.lat, lin.pos.h)),
        );
        put(VEL, VEL, &(v_x * j.d_en_v - skew(&(2.0 * w_ie + w_en))));
        put(VEL, ATT, &(-skew(&f_n)));
        put(VEL, BA, &(-c));
        put(ATT, POS, &(-(j.d_ie_r + j.d_en_r)));
        put(ATT, VEL, &(-j.d_en_v));
        put(ATT, ATT, &(-skew(&(w_ie + w_en))));
        put(ATT, BG, &(-c));
        put(
            BA,
            BA,
            &(Matrix3::identity() * -bias_decay(&self.imu.accel)),
        );
        put(BG, BG, &(Matrix3::identity() * -bias_decay(&self.imu.gyro)));
        if Self::HAS_SCALE {
            put(VEL, SA, &(-c * Matrix3::from_diagonal(&lin.f_b)));
            put(ATT, SG, &(-c * Matrix3::from_diagonal(&lin.w_ib_b)));
        }
        f
    }

    /// The spectral density of the process noise in state space, `G Q G^T`, at `lin`.
    ///
    /// `Q` holds the white-noise densities squared: VRW and ARW drive velocity and attitude
    /// through `-c_b_n`; the bias driving noise (Gauss-Markov plus random walk) drives the bias
    /// states. Scale factors are random constants (no noise).
    pub fn qc(&self, lin: &Linearization) -> SMatrix<f64, N, N> {
        let c = lin.c_b_n;
        let mut q = SMatrix::<f64, N, N>::zeros();
        let qa = self.imu.accel.white.powi(2);
        let qg = self.imu.gyro.white.powi(2);
        q.fixed_view_mut::<3, 3>(VEL, VEL)
            .copy_from(&(c * Matrix3::identity() * qa * c.transpose()));
        q.fixed_view_mut::<3, 3>(ATT, ATT)
            .copy_from(&(c * Matrix3::identity() * qg * c.transpose()));
        for i in 0..3 {
            q[(BA + i, BA + i)] = self.imu.accel.bias_psd();
            q[(BG + i, BG + i)] = self.imu.gyro.bias_psd();
        }
        q
    }

    /// Initial variances of the sensor-error states from the datasheet (turn-on bias and
    /// Gauss-Markov sigma; scale factors), with the navigation states left to the caller.
    pub fn sensor_p0(&self) -> SMatrix<f64, N, N> {
        let mut p = SMatrix::<f64, N, N>::zeros();
        for i in 0..3 {
            p[(BA + i, BA + i)] = self.imu.accel.bias_var0();
            p[(BG + i, BG + i)] = self.imu.gyro.bias_var0();
            if Self::HAS_SCALE {
                p[(SA + i, SA + i)] = self.imu.accel.scale.powi(2);
                p[(SG + i, SG + i)] = self.imu.gyro.scale.powi(2);
            }
        }
        p
    }
}

/// The bias state's decay rate `beta` (see the module documentation).
pub fn bias_decay(e: &crate::imu::SensorErrors) -> f64 {
    if e.bias == 0.0 && e.gm_tau.is_finite() && e.gm_tau > 0.0 {
        1.0 / e.gm_tau
    } else {
        0.0
    }
}
