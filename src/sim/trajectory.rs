//! Exact kinematics of the commanded motion: the true angular rate and specific force.
//!
//! Given the commanded state and rates ([`Command`]) and the position, everything an ideal IMU
//! senses follows in closed form:
//! - velocity `v_n = V [cos gamma cos psi, cos gamma sin psi, -sin gamma]` (velocity along the
//!   body forward axis, pitch = slope `gamma`, yaw = heading `psi`), and its derivative
//!   `dv_n/dt = dV/dt u + V du/dt` with `u` the unit direction above;
//! - body rate relative to `n` from the Euler rates, `w_nb_b = E(phi, gamma) [dphi, dgamma,
//!   dpsi]` ([`Euler::rates_to_body`]);
//! - `w_ib_b = w_nb_b + c_n_b (w_ie_n + w_en_n)` (the rotation of `b` relative to `i` is that of
//!   `n` relative to `i` plus that of `b` relative to `n`);
//! - `f_b = c_n_b (dv_n/dt + (2 w_ie_n + w_en_n) x v_n - g_n)`, the NED velocity equation
//!   (eqn. 11.25 written in `n`, see [`crate::mech::ned`]) solved for the specific force, with
//!   the same WGS-84 normal gravity `g_n` the mechanizations use.
//!
//! The position is the only integrated quantity:
//! `dlat/dt = v_N / (R_M + h)`, `dlon/dt = v_E / ((R_N + h) cos lat)`, `dh/dt = -v_D`,
//! by classical fourth-order Runge-Kutta over the simulator's substeps ([`rk4_position`]).

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use super::profile::{Command, MotionProfile};
use crate::attitude::{Euler, wrap_pi};
use crate::earth::Geodetic;
use crate::earth::geodetic::radii_from_sin;
use crate::earth::gravity::gravity_n_sc;
use crate::earth::rates::{earth_rate_n_sc, transport_rate_n};
use crate::mech::NavState;

/// The true motion at one instant, with what an ideal IMU at the body origin senses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// Time (s).
    pub t: f64,
    /// Position of the body (IMU) origin.
    pub pos: Geodetic,
    /// Velocity relative to the Earth, NED (m/s).
    pub v_n: Vector3<f64>,
    /// Attitude as ZYX Euler angles (yaw not wrapped).
    pub euler: Euler,
    /// Body-to-NED rotation.
    pub c_b_n: Matrix3<f64>,
    /// Angular rate of `b` relative to `i`, in `b` (rad/s).
    pub w_ib_b: Vector3<f64>,
    /// Angular rate of `b` relative to `e`, in `b` (rad/s); moves a lever arm.
    pub w_eb_b: Vector3<f64>,
    /// Specific force in `b` (m/s^2).
    pub f_b: Vector3<f64>,
    /// Speed along the body forward axis (m/s).
    pub speed: f64,
}

impl Truth {
    /// Attitude as a quaternion (`c_b_n`).
    pub fn q_b_n(&self) -> UnitQuaternion<f64> {
        self.euler.to_quat()
    }

    /// The true navigation state, in the form the mechanizations report.
    pub fn nav_state(&self) -> NavState {
        NavState {
            t: self.t,
            pos: self.pos,
            v_n: self.v_n,
            q_b_n: self.q_b_n(),
        }
    }

    /// Euler angles with the yaw wrapped to (-pi, pi], as written to files.
    pub fn euler_wrapped(&self) -> Euler {
        Euler {
            yaw: wrap_pi(self.euler.yaw),
            ..self.euler
        }
    }
}

/// Unit direction of travel in NED and its time derivative.
#[inline]
fn direction(c: &Command) -> (Vector3<f64>, Vector3<f64>) {
    let (sy, cy) = c.yaw.sin_cos();
    let (sg, cg) = c.slope.sin_cos();
    let u = Vector3::new(cg * cy, cg * sy, -sg);
    let du = Vector3::new(
        -sg * cy * c.slope_rate - cg * sy * c.yaw_rate,
        -sg * sy * c.slope_rate + cg * cy * c.yaw_rate,
        -cg * c.slope_rate,
    );
    (u, du)
}

/// Velocity `v_n` of a command (m/s).
#[inline]
pub fn velocity_n(c: &Command) -> Vector3<f64> {
    direction(c).0 * c.speed
}

/// The exact kinematics at time `t` for command `c` at position `pos` (module documentation).
#[inline]
pub fn truth_at(t: f64, c: &Command, pos: &Geodetic) -> Truth {
    let (u, du) = direction(c);
    let v_n = u * c.speed;
    let a_n = u * c.accel + du * c.speed;
    let (sl, cl) = pos.lat.sin_cos();
    let radii = radii_from_sin(sl);
    let w_ie_n = earth_rate_n_sc(sl, cl);
    let w_en_n = transport_rate_n(&radii, sl / cl, pos.h, &v_n);
    let g_n = gravity_n_sc(sl, cl, pos.h);
    let f_n = a_n + (2.0 * w_ie_n + w_en_n).cross(&v_n) - g_n;
    let euler = Euler {
        roll: c.roll,
        pitch: c.slope,
        yaw: c.yaw,
    };
    let c_b_n = euler.to_dcm();
    let c_n_b = c_b_n.transpose();
    let w_nb_b = euler.rates_to_body() * Vector3::new(c.roll_rate, c.slope_rate, c.yaw_rate);
    Truth {
        t,
        pos: *pos,
        v_n,
        euler,
        c_b_n,
        w_ib_b: w_nb_b + c_n_b * (w_ie_n + w_en_n),
        w_eb_b: w_nb_b + c_n_b * w_en_n,
        f_b: c_n_b * f_n,
        speed: c.speed,
    }
}

/// `[dlat/dt, dlon/dt, dh/dt]` at latitude `lat`, height `h`, velocity `v_n`.
#[inline]
fn position_rate(lat: f64, h: f64, v_n: &Vector3<f64>) -> Vector3<f64> {
    let (sl, cl) = lat.sin_cos();
    let r = radii_from_sin(sl);
    Vector3::new(v_n.x / (r.r_m + h), v_n.y / ((r.r_n + h) * cl), -v_n.z)
}

/// One classical RK4 step of the position from `t` to `t + dt`; `v_t` is the velocity at `t`.
/// Returns the change `[dlat, dlon, dh]` over the step and the command at `t + dt` (which the
/// caller needs next). The change is returned rather than the new position so that the caller
/// can accumulate it with compensated summation ([`PositionSum`]).
#[inline]
pub fn rk4_position(
    profile: &MotionProfile,
    t: f64,
    dt: f64,
    pos: &Geodetic,
    v_t: &Vector3<f64>,
) -> (Vector3<f64>, Command) {
    let c_mid = profile.at(t + 0.5 * dt);
    let c_end = profile.at(t + dt);
    let v_mid = velocity_n(&c_mid);
    let v_end = velocity_n(&c_end);
    let y = Vector3::new(pos.lat, pos.lon, pos.h);
    let k1 = position_rate(y.x, y.z, v_t);
    let y2 = y + 0.5 * dt * k1;
    let k2 = position_rate(y2.x, y2.z, &v_mid);
    let y3 = y + 0.5 * dt * k2;
    let k3 = position_rate(y3.x, y3.z, &v_mid);
    let y4 = y + dt * k3;
    let k4 = position_rate(y4.x, y4.z, &v_end);
    (dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), c_end)
}

/// Position accumulated with Kahan's compensated summation.
///
/// A substep moves the latitude by about `V h / R`, some 1e-9 rad, while one unit in the last
/// place of the latitude is 1.1e-16 rad: plain summation would lose a relative 1e-7 of every
/// step, and the rounding is systematic at constant velocity (about a millimetre over a 10 km
/// drive). The compensation keeps the lost low-order part and feeds it back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionSum {
    sum: Vector3<f64>,
    comp: Vector3<f64>,
}

impl PositionSum {
    /// Starts at `pos`.
    pub fn new(pos: &Geodetic) -> Self {
        Self {
            sum: Vector3::new(pos.lat, pos.lon, pos.h),
            comp: Vector3::zeros(),
        }
    }

    /// Adds a change `[dlat, dlon, dh]`.
    #[inline]
    pub fn add(&mut self, d: &Vector3<f64>) {
        let y = d - self.comp;
        let t = self.sum + y;
        self.comp = (t - self.sum) - y;
        self.sum = t;
    }

    /// The current position.
    #[inline]
    pub fn pos(&self) -> Geodetic {
        Geodetic {
            lat: self.sum.x,
            lon: self.sum.y,
            h: self.sum.z,
        }
    }
}

/// The position `pos` moved by `[dlat, dlon, dh]` (plain addition, for single partial steps).
#[inline]
pub fn offset(pos: &Geodetic, d: &Vector3<f64>) -> Geodetic {
    Geodetic {
        lat: pos.lat + d.x,
        lon: pos.lon + d.y,
        h: pos.h + d.z,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::earth::gravity::normal_gravity;

    #[test]
    fn at_rest_senses_earth_rate_and_minus_gravity() {
        let c = Command {
            yaw: 0.7,
            slope: 0.1,
            roll: -0.2,
            ..Command::default()
        };
        let pos = Geodetic::from_degrees(48.0, 11.0, 500.0);
        let k = truth_at(0.0, &c, &pos);
        assert!((k.w_ib_b.norm() - crate::earth::wgs84::OMEGA_IE).abs() < 1e-18);
        // |g_n| includes the small north component above the ellipsoid.
        let g = gravity_n_sc(pos.lat.sin(), pos.lat.cos(), pos.h).norm();
        assert!((k.f_b.norm() - g).abs() < 1e-12);
        assert!((g - normal_gravity(pos.lat, pos.h)).abs() < 1e-8);
        assert_eq!(k.w_eb_b, Vector3::zeros());
    }

    #[test]
    fn velocity_is_along_body_forward_axis() {
        let c = Command {
            speed: 13.0,
            yaw: -2.0,
            slope: 0.08,
            roll: 0.15,
            ..Command::default()
        };
        let k = truth_at(0.0, &c, &Geodetic::from_degrees(10.0, 20.0, 0.0));
        let v_b = k.c_b_n.transpose() * k.v_n;
        assert!((v_b - Vector3::new(13.0, 0.0, 0.0)).norm() < 1e-13);
    }
}
