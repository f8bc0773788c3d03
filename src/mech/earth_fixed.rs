//! Strapdown mechanization in an Earth-fixed Cartesian frame: ECEF (Farrell section 11.2.2) or
//! a tangent plane (section 11.2.3).
//!
//! Both frames rotate with the Earth at `w_ie` and differ only by a constant rotation and origin
//! shift, so one implementation serves both. With `x` the frame (`e` or `t`):
//! - attitude `dc_b_x/dt = c_b_x [w_ib_b x] - [w_ie_x x] c_b_x` (eqn. 11.26 with the frame rate);
//! - velocity `dv_x/dt = c_b_x f_b - 2 w_ie_x x v_x + g_x(r)` (eqn. 11.25, gravity `g` of
//!   eqn. 11.14 holding the centrifugal term);
//! - position `dr_x/dt = v_x`.
//!
//! The step sequence is that of [`super::NedMech`]: coning and sculling, velocity (increment
//! resolved in `x(k-1)` and carried half the frame rotation, gravity and Coriolis at the
//! extrapolated mid-interval state), trapezoidal position, attitude. Gravity is WGS-84 normal
//! gravity at the geodetic position of the Cartesian point, so that the three mechanizations
//! share one gravity model.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use super::increments::PrevIncrement;
use super::{Mechanization, NavState};
use crate::attitude::rotvec_to_quat;
use crate::earth::frames::{TangentFrame, c_e_n};
use crate::earth::geodetic::{Geodetic, ecef_to_geodetic, geodetic_to_ecef};
use crate::earth::gravity::gravity_n;
use crate::earth::rates::earth_rate_e;
use crate::imu::ImuIncrement;

/// Mechanization in an Earth-fixed Cartesian frame `x` (ECEF or a tangent plane).
#[derive(Debug, Clone, Copy)]
pub struct EarthFixedMech {
    /// ECEF position of the frame origin (zero for ECEF).
    origin_e: Vector3<f64>,
    /// Rotation from ECEF to the frame (identity for ECEF).
    c_e_x: Matrix3<f64>,
    /// Earth rate resolved in the frame.
    w_ie_x: Vector3<f64>,
    t: f64,
    r_x: Vector3<f64>,
    v_x: Vector3<f64>,
    q_b_x: UnitQuaternion<f64>,
    prev: PrevIncrement,
    last_dr_x: Vector3<f64>,
    last_dv_x: Vector3<f64>,
    /// Steps whose result was not finite and that were discarded.
    rejected: u64,
}

fn quat_of(m: &Matrix3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*m))
}

impl EarthFixedMech {
    /// ECEF-frame mechanization starting at `s`.
    pub fn ecef(s: &NavState) -> Self {
        Self::with_frame(Vector3::zeros(), Matrix3::identity(), s)
    }

    /// Tangent-plane mechanization with the frame origin at `origin`, starting at `s`.
    pub fn tangent(origin: Geodetic, s: &NavState) -> Self {
        let tf = TangentFrame::new(origin);
        Self::with_frame(tf.origin_e, tf.c_e_t, s)
    }

    fn with_frame(origin_e: Vector3<f64>, c_e_x: Matrix3<f64>, s: &NavState) -> Self {
        let mut m = Self {
            origin_e,
            c_e_x,
            w_ie_x: c_e_x * earth_rate_e(),
            t: s.t,
            r_x: Vector3::zeros(),
            v_x: Vector3::zeros(),
            q_b_x: UnitQuaternion::identity(),
            prev: PrevIncrement::default(),
            last_dr_x: Vector3::zeros(),
            last_dv_x: Vector3::zeros(),
            rejected: 0,
        };
        m.set_state(s);
        m
    }

    /// Position in the frame (m).
    pub fn r_x(&self) -> Vector3<f64> {
        self.r_x
    }

    /// Velocity relative to the Earth, resolved in the frame (m/s).
    pub fn v_x(&self) -> Vector3<f64> {
        self.v_x
    }

    /// Normal gravity resolved in the frame at frame position `r_x`.
    #[inline]
    fn gravity_x(&self, r_x: &Vector3<f64>) -> Vector3<f64> {
        let r_e = self.origin_e + self.c_e_x.transpose() * r_x;
        let p = ecef_to_geodetic(&r_e);
        let c_n_x = self.c_e_x * c_e_n(p.lat, p.lon).transpose();
        c_n_x * gravity_n(p.lat, p.h)
    }
}

impl Mechanization for EarthFixedMech {
    #[inline]
    fn step(&mut self, inc: &ImuIncrement) {
        let before = *self;
        let dt = inc.dt;
        let (phi_b, dv_b) = self.prev.apply(&inc.dtheta_b, &inc.dv_b);
        let zeta = self.w_ie_x * dt;

        // Velocity.
        let r_m = self.r_x + 0.5 * self.last_dr_x;
        let v_m = self.v_x + 0.5 * self.last_dv_x;
        let dv_f = self.q_b_x * dv_b;
        let dv_f = dv_f - 0.5 * zeta.cross(&dv_f);
        let dv_g = (self.gravity_x(&r_m) - 2.0 * self.w_ie_x.cross(&v_m)) * dt;
        let v_old = self.v_x;
        self.v_x += dv_f + dv_g;
        self.last_dv_x = self.v_x - v_old;

        // Position.
        self.last_dr_x = 0.5 * (v_old + self.v_x) * dt;
        self.r_x += self.last_dr_x;

        // Attitude.
        let q = rotvec_to_quat(&(-zeta)) * self.q_b_x * rotvec_to_quat(&phi_b);
        self.q_b_x = UnitQuaternion::new_normalize(q.into_inner());
        self.t = inc.t;
        let finite = self
            .r_x
            .iter()
            .chain(self.v_x.iter())
            .all(|x| x.is_finite())
            && self.q_b_x.coords.iter().all(|x| x.is_finite());
        if !finite {
            *self = before;
            self.rejected += 1;
        }
    }

    fn rejected_steps(&self) -> u64 {
        self.rejected
    }

    fn state(&self) -> NavState {
        let r_e = self.origin_e + self.c_e_x.transpose() * self.r_x;
        let pos = ecef_to_geodetic(&r_e);
        let c_x_n = c_e_n(pos.lat, pos.lon) * self.c_e_x.transpose();
        NavState {
            t: self.t,
            pos,
            v_n: c_x_n * self.v_x,
            q_b_n: quat_of(&c_x_n) * self.q_b_x,
        }
    }

    fn set_state(&mut self, s: &NavState) {
        let r_e = geodetic_to_ecef(&s.pos);
        let c_n_x = self.c_e_x * c_e_n(s.pos.lat, s.pos.lon).transpose();
        self.t = s.t;
        self.r_x = self.c_e_x * (r_e - self.origin_e);
        self.v_x = c_n_x * s.v_n;
        self.q_b_x = quat_of(&c_n_x) * s.q_b_n;
    }
}
