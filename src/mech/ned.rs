//! Strapdown mechanization in the geographic (NED) frame (Farrell section 11.2.4).
//!
//! Continuous-time equations integrated:
//! - attitude `dc_b_n/dt = c_b_n [w_ib_b x] - [w_in_n x] c_b_n`, `w_in_n = w_ie_n + w_en_n`
//!   (eqn. 11.26 with the navigation frame's own rotation);
//! - velocity `dv_n/dt = c_b_n f_b - (2 w_ie_n + w_en_n) x v_n + g_n` (eqn. 11.25 in `n`);
//! - position `dlat/dt = v_N / (R_M + h)`, `dlon/dt = v_E / ((R_N + h) cos lat)`, `dh/dt = -v_D`.
//!
//! One step, in this order (Savage's velocity-position-attitude sequence, as in KF-GINS):
//! 1. `NedMech::correct_increments`: two-sample coning and sculling;
//! 2. `NedMech::update_velocity`: the specific-force increment resolved in `n(k-1)`, carried to
//!    `n(k)` by half the navigation-frame rotation, plus gravity and Coriolis at the mid-interval
//!    state extrapolated from the previous step;
//! 3. `NedMech::update_position`: trapezoidal velocity, radii at mid-interval latitude;
//! 4. `NedMech::update_attitude`: `c_b_n(k) = exp(-[zeta x]) c_b_n(k-1) exp([phi x])`, with the
//!    body rotation vector `phi` and the navigation-frame rotation `zeta = w_in_n dt`, evaluated
//!    at the mid-interval state now known from steps 2 and 3.

use nalgebra::{UnitQuaternion, Vector3};

use super::increments::PrevIncrement;
use super::{Mechanization, NavState};
use crate::attitude::rotvec_to_quat;
use crate::earth::geodetic::{Geodetic, Radii, radii_from_sin};
use crate::earth::gravity::gravity_n_sc;
use crate::earth::rates::{earth_rate_n_sc, transport_rate_n};
use crate::imu::ImuIncrement;

/// NED-frame mechanization; see the module documentation for the algorithm.
#[derive(Debug, Clone, Copy)]
pub struct NedMech {
    t: f64,
    lat: f64,
    lon: f64,
    h: f64,
    v_n: Vector3<f64>,
    q_b_n: UnitQuaternion<f64>,
    prev: PrevIncrement,
    /// Change of latitude, height and velocity over the last step, for the extrapolation of
    /// mid-interval values (zero before the first step).
    last_dlat: f64,
    last_dh: f64,
    last_dv_n: Vector3<f64>,
    /// Steps whose result was not finite and that were discarded.
    rejected: u64,
}

/// Quantities at mid-interval that the velocity and attitude updates share.
struct MidFrame {
    w_ie_n: Vector3<f64>,
    w_en_n: Vector3<f64>,
    radii: Radii,
    sin_lat: f64,
    cos_lat: f64,
}

impl MidFrame {
    #[inline]
    fn at(lat: f64, h: f64, v_n: &Vector3<f64>) -> Self {
        let (s, c) = lat.sin_cos();
        let radii = radii_from_sin(s);
        Self {
            w_ie_n: earth_rate_n_sc(s, c),
            w_en_n: transport_rate_n(&radii, s / c, h, v_n),
            radii,
            sin_lat: s,
            cos_lat: c,
        }
    }
}

impl NedMech {
    /// A mechanization starting at `s`, with no history.
    pub fn new(s: &NavState) -> Self {
        Self {
            t: s.t,
            lat: s.pos.lat,
            lon: s.pos.lon,
            h: s.pos.h,
            v_n: s.v_n,
            q_b_n: s.q_b_n,
            prev: PrevIncrement::default(),
            last_dlat: 0.0,
            last_dh: 0.0,
            last_dv_n: Vector3::zeros(),
            rejected: 0,
        }
    }

    fn is_finite(&self) -> bool {
        self.lat.is_finite()
            && self.lon.is_finite()
            && self.h.is_finite()
            && self.v_n.iter().all(|x| x.is_finite())
            && self.q_b_n.coords.iter().all(|x| x.is_finite())
    }

    /// Step 1: coning-corrected rotation vector and sculling-corrected velocity increment.
    #[inline]
    fn correct_increments(&mut self, inc: &ImuIncrement) -> (Vector3<f64>, Vector3<f64>) {
        self.prev.apply(&inc.dtheta_b, &inc.dv_b)
    }

    /// Step 2: velocity at `t_k`; returns the velocity at `t_{k-1}`.
    #[inline]
    fn update_velocity(&mut self, dv_b: &Vector3<f64>, dt: f64) -> Vector3<f64> {
        let lat_m = self.lat + 0.5 * self.last_dlat;
        let h_m = self.h + 0.5 * self.last_dh;
        let v_m = self.v_n + 0.5 * self.last_dv_n;
        let mid = MidFrame::at(lat_m, h_m, &v_m);
        let zeta = (mid.w_ie_n + mid.w_en_n) * dt;
        let dv_f = self.q_b_n * dv_b;
        let dv_f = dv_f - 0.5 * zeta.cross(&dv_f);
        let g_n = gravity_n_sc(mid.sin_lat, mid.cos_lat, h_m);
        let dv_g = (g_n - (2.0 * mid.w_ie_n + mid.w_en_n).cross(&v_m)) * dt;
        let v_new = self.v_n + dv_f + dv_g;
        self.last_dv_n = v_new - self.v_n;
        let v_old = self.v_n;
        self.v_n = v_new;
        v_old
    }

    /// Step 3: position at `t_k` from the mean velocity over the interval.
    /// Returns the mid-interval frame, now from the updated position and velocity.
    #[inline]
    fn update_position(&mut self, v_old: &Vector3<f64>, dt: f64) -> MidFrame {
        let v_mid = 0.5 * (v_old + self.v_n);
        let h_new = self.h - v_mid.z * dt;
        let h_mid = 0.5 * (self.h + h_new);
        // Latitude first with the meridian radius at the extrapolated mid-latitude, then the
        // mid-interval frame from the new latitude for the longitude and the attitude update.
        let lat_guess = self.lat + 0.5 * self.last_dlat;
        let r_m = radii_from_sin(lat_guess.sin()).r_m;
        let lat_new = self.lat + v_mid.x / (r_m + h_mid) * dt;
        let lat_mid = 0.5 * (self.lat + lat_new);
        let mid = MidFrame::at(lat_mid, h_mid, &v_mid);
        self.lon += v_mid.y / ((mid.radii.r_n + h_mid) * mid.cos_lat) * dt;
        self.last_dlat = lat_new - self.lat;
        self.last_dh = h_new - self.h;
        self.lat = lat_new;
        self.h = h_new;
        mid
    }

    /// Step 4: attitude at `t_k`.
    #[inline]
    fn update_attitude(&mut self, phi_b: &Vector3<f64>, mid: &MidFrame, dt: f64) {
        let zeta = (mid.w_ie_n + mid.w_en_n) * dt;
        let q = rotvec_to_quat(&(-zeta)) * self.q_b_n * rotvec_to_quat(phi_b);
        // Renormalise: one step's rounding would otherwise accumulate over hours.
        self.q_b_n = UnitQuaternion::new_normalize(q.into_inner());
    }
}

impl Mechanization for NedMech {
    #[inline]
    fn step(&mut self, inc: &ImuIncrement) {
        let before = *self;
        let dt = inc.dt;
        let (phi_b, dv_b) = self.correct_increments(inc);
        let v_old = self.update_velocity(&dv_b, dt);
        let mid = self.update_position(&v_old, dt);
        self.update_attitude(&phi_b, &mid, dt);
        self.t = inc.t;
        if !self.is_finite() {
            *self = before;
            self.rejected += 1;
        }
    }

    fn rejected_steps(&self) -> u64 {
        self.rejected
    }

    fn state(&self) -> NavState {
        NavState {
            t: self.t,
            pos: Geodetic {
                lat: self.lat,
                lon: self.lon,
                h: self.h,
            },
            v_n: self.v_n,
            q_b_n: self.q_b_n,
        }
    }

    fn set_state(&mut self, s: &NavState) {
        self.t = s.t;
        self.lat = s.pos.lat;
        self.lon = s.pos.lon;
        self.h = s.pos.h;
        self.v_n = s.v_n;
        self.q_b_n = s.q_b_n;
    }
}
