//! The GNSS course and velocity before the filter runs, from the receiver's velocities or, for
//! position-only receivers, from successive positions.
//!
//! [`FixHistory`] keeps the last few fixes, each with a [`Snapshot`] of the IMU's motion when
//! it was taken in: the body rotation `C_b^b0` and the integrated specific force
//! `V = int C_b^b0 f_b dt` in a frame `b0` fixed at the start of the history. Between two times
//! the velocity change in the navigation frame satisfies `dv_n - g_n dt = C_b0^n (V_2 - V_1)`
//! (the Coriolis and transport terms, below 1e-3 m/s^2 at road speeds, neglected over the
//! seconds this spans), so a moving start needs no constant attitude: a vehicle that turns
//! while it accelerates is levelled from the rotation-compensated integral.
//!
//! A velocity from positions is the mean over the span between two fixes, `(p_b - p_a) / dt`,
//! valid at the middle of the span, with one-sigma `sqrt(s_a^2 + s_b^2) / dt` per axis.

use nalgebra::{UnitQuaternion, Vector3};

use crate::attitude::{Euler, rotvec_to_quat, wrap_pi};
use crate::earth::geodetic::radii;
use crate::gnss::GnssFix;
use crate::imu::ImuIncrement;

/// Fixes kept (at 10 Hz, 4.8 s; at 1-4 Hz, 12 s or more: enough for two velocities a few
/// seconds apart from positions).
const CAP: usize = 48;

/// Course sigma (rad) at which a position difference is long enough.
const COURSE_SIGMA_GOAL: f64 = 0.03;
/// Longest position difference, in spans.
const MAX_SPAN_FACTOR: f64 = 4.0;
/// Fastest velocity believed (m/s): 1000 knots, the export-control limit above which civil
/// GNSS receivers give no solution. A faster one, measured or from two positions, comes
/// from a bad fix (a jump, a fix on the wrong side of the Earth) and starts nothing.
pub(super) const MAX_GNSS_SPEED_MPS: f64 = 1000.0 * 1852.0 / 3600.0;

/// The IMU's motion since the start of the history, at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Snapshot {
    /// Time (s).
    pub t: f64,
    /// `C_b^b0`, the body attitude relative to the body at the start.
    pub q_b_b0: UnitQuaternion<f64>,
    /// `int C_b^b0 f_b dt` since the start (m/s).
    pub v_b0: Vector3<f64>,
    /// The nominal navigator's yaw at this instant (rad; `NaN` without a nominal state).
    pub yaw_nominal: f64,
}

/// A velocity of the antenna, with the time it is valid at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Motion {
    /// Time the velocity is valid at (s).
    pub t: f64,
    /// Velocity NED (m/s).
    pub v_n: Vector3<f64>,
    /// One-sigma per axis (m/s).
    pub sigma_v_n: Vector3<f64>,
    /// From the receiver's velocity (false: from positions).
    pub measured: bool,
}

impl Motion {
    /// Horizontal speed (m/s).
    pub fn speed(&self) -> f64 {
        self.v_n.xy().norm()
    }

    /// Course over ground (rad).
    pub fn course(&self) -> f64 {
        self.v_n.y.atan2(self.v_n.x)
    }

    /// One-sigma of the course (rad), small-angle.
    pub fn course_sigma(&self) -> f64 {
        self.sigma_v_n.xy().norm() / self.speed().max(1e-9)
    }
}

/// The recent fixes and the IMU motion integrator.
#[derive(Debug, Clone)]
pub(super) struct FixHistory {
    fixes: [(GnssFix, Snapshot); CAP],
    len: usize,
    /// The integrator's current value.
    now: Snapshot,
    /// The nominal's attitude at `now` (`None` without a state).
    q_nominal: Option<UnitQuaternion<f64>>,
}

/// NED displacement (m) from `a` to `b` (small distances).
fn displacement(a: &GnssFix, b: &GnssFix) -> Vector3<f64> {
    let r = radii(a.pos.lat);
    Vector3::new(
        (b.pos.lat - a.pos.lat) * (r.r_m + a.pos.h),
        wrap_pi(b.pos.lon - a.pos.lon) * (r.r_n + a.pos.h) * a.pos.lat.cos(),
        -(b.pos.h - a.pos.h),
    )
}

impl FixHistory {
    /// An empty history.
    pub fn new() -> Self {
        let snap = Snapshot {
            t: f64::NEG_INFINITY,
            q_b_b0: UnitQuaternion::identity(),
            v_b0: Vector3::zeros(),
            yaw_nominal: f64::NAN,
        };
        let fix = GnssFix {
            t: f64::NEG_INFINITY,
            t_arrival: f64::NEG_INFINITY,
            pos: crate::earth::Geodetic {
                lat: 0.0,
                lon: 0.0,
                h: 0.0,
            },
            sigma_pos_n: Vector3::zeros(),
            vel: None,
            quality: crate::gnss::FixQuality::Unknown,
        };
        Self {
            fixes: [(fix, snap); CAP],
            len: 0,
            now: snap,
            q_nominal: None,
        }
    }

    /// Integrates one IMU increment (bias-corrected as far as known); `q_nominal` is the
    /// nominal's attitude after it (`None` without a state), whose yaw the snapshots keep.
    pub fn integrate(&mut self, inc: &ImuIncrement, q_nominal: Option<&UnitQuaternion<f64>>) {
        let s = &mut self.now;
        // Specific force over the interval in the frame at its middle, then to b0.
        // (The exponential map by its series for the small increments: no sine and cosine.)
        let half = rotvec_to_quat(&(inc.dtheta_b * 0.5));
        s.v_b0 += s.q_b_b0 * (half * inc.dv_b);
        s.q_b_b0 *= rotvec_to_quat(&inc.dtheta_b);
        s.t = inc.t;
        // The yaw is taken from it only when a snapshot is read (`current`), not per epoch.
        self.q_nominal = q_nominal.copied();
    }

    /// The current integrator value, with the nominal's yaw.
    fn current(&self) -> Snapshot {
        Snapshot {
            yaw_nominal: self
                .q_nominal
                .map_or(f64::NAN, |q| Euler::from_quat(&q).yaw),
            ..self.now
        }
    }

    /// Adds a fix taken in at the current integrator time; fixes that do not advance in time
    /// are ignored.
    pub fn push(&mut self, fix: GnssFix) {
        if self.latest().is_some_and(|l| fix.t <= l.t) {
            return;
        }
        if self.len == CAP {
            self.fixes.copy_within(1.., 0);
            self.len -= 1;
        }
        self.fixes[self.len] = (fix, self.current());
        self.len += 1;
    }

    /// The latest fix.
    pub fn latest(&self) -> Option<&GnssFix> {
        self.len.checked_sub(1).map(|k| &self.fixes[k].0)
    }

    /// The fix to difference fix `k` with: the newest at least `span` older whose displacement
    /// gives the course to [`COURSE_SIGMA_GOAL`], or failing that the oldest within
    /// [`MAX_SPAN_FACTOR`] spans (a longer baseline for metre-level positions).
    fn partner(&self, k: usize, span: f64) -> Option<usize> {
        let b = &self.fixes[k].0;
        let mut best = None;
        for j in (0..k).rev() {
            let a = &self.fixes[j].0;
            let dt = b.t - a.t;
            if dt < span {
                continue;
            }
            if dt > MAX_SPAN_FACTOR * span {
                break;
            }
            best = Some(j);
            let d = displacement(a, b).xy().norm();
            let s = a.sigma_pos_n.xy().norm().hypot(b.sigma_pos_n.xy().norm());
            if s <= COURSE_SIGMA_GOAL * d {
                break;
            }
        }
        best
    }

    /// The antenna velocity at fix `k`: its own, or from the positions `span` before it;
    /// `None` when it is faster than [`MAX_GNSS_SPEED_MPS`].
    fn motion_at(&self, k: usize, span: f64) -> Option<Motion> {
        let b = &self.fixes[k].0;
        let m = if let Some(v) = b.vel {
            Motion {
                t: b.t,
                v_n: v.v_n,
                sigma_v_n: v.sigma_v_n,
                measured: true,
            }
        } else {
            let a = &self.fixes[self.partner(k, span)?].0;
            let dt = b.t - a.t;
            let sigma = a
                .sigma_pos_n
                .zip_map(&b.sigma_pos_n, |x, y| x.hypot(y) / dt);
            Motion {
                t: 0.5 * (a.t + b.t),
                v_n: displacement(a, b) / dt,
                sigma_v_n: sigma,
                measured: false,
            }
        };
        (m.v_n.norm() <= MAX_GNSS_SPEED_MPS).then_some(m)
    }

    /// The latest antenna velocity (own, or from positions at least `span` apart).
    pub fn motion(&self, span: f64) -> Option<Motion> {
        self.motion_at(self.len.checked_sub(1)?, span)
    }

    /// Two velocities at least `span` apart, the newer at the latest fix.
    pub fn two_motions(&self, span: f64) -> Option<(Motion, Motion)> {
        let k = self.len.checked_sub(1)?;
        let newer = self.motion_at(k, span)?;
        // The older one's own span must end before the newer one's starts (independent
        // position differences) when both come from positions.
        let j = (0..k)
            .rev()
            .find(|&j| newer.t - self.motion_at(j, span).map_or(f64::INFINITY, |m| m.t) >= span)?;
        let older = self.motion_at(j, span)?;
        (newer.t - older.t <= MAX_SPAN_FACTOR * span).then_some((older, newer))
    }

    /// The motion snapshot at time `t`, interpolated between the fixes' snapshots (or the
    /// current one); `None` outside the history.
    pub fn snapshot_at(&self, t: f64) -> Option<Snapshot> {
        let snaps = self.fixes[..self.len]
            .iter()
            .map(|(_, s)| *s)
            .chain(std::iter::once(self.current()));
        let mut prev: Option<Snapshot> = None;
        for s in snaps {
            if s.t >= t {
                let Some(p) = prev else {
                    return ((s.t - t).abs() < 1e-9).then_some(s);
                };
                let span = s.t - p.t;
                let f = if span > 0.0 {
                    ((t - p.t) / span).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                return Some(Snapshot {
                    t,
                    q_b_b0: p.q_b_b0.slerp(&s.q_b_b0, f),
                    v_b0: p.v_b0.lerp(&s.v_b0, f),
                    yaw_nominal: p.yaw_nominal + f * wrap_pi(s.yaw_nominal - p.yaw_nominal),
                });
            }
            prev = Some(s);
        }
        None
    }

    /// The current integrator value.
    #[cfg(test)]
    pub fn now(&self) -> Snapshot {
        self.current()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::earth::Geodetic;
    use crate::gnss::GnssVelocity;

    fn fix(t: f64, north_m: f64, east_m: f64, vel: Option<Vector3<f64>>) -> GnssFix {
        let o = Geodetic::from_degrees(45.0, 7.0, 100.0);
        let r = radii(o.lat);
        GnssFix {
            t,
            t_arrival: t,
            pos: Geodetic {
                lat: o.lat + north_m / (r.r_m + o.h),
                lon: o.lon + east_m / ((r.r_n + o.h) * o.lat.cos()),
                h: o.h,
            },
            sigma_pos_n: Vector3::repeat(0.02),
            vel: vel.map(|v| GnssVelocity {
                v_n: v,
                sigma_v_n: Vector3::repeat(0.05),
            }),
            quality: crate::gnss::FixQuality::Fixed,
        }
    }

    #[test]
    fn velocity_from_positions_is_the_mean_over_the_span_at_its_middle() {
        let mut h = FixHistory::new();
        // 5 m/s north-east (course 45 deg), 4 Hz, positions only.
        let v = 5.0 / 2f64.sqrt();
        for k in 0..9 {
            let t = k as f64 * 0.25;
            h.push(fix(t, v * t, v * t, None));
        }
        let m = h.motion(1.0).unwrap();
        assert!(!m.measured);
        assert!((m.t - 1.5).abs() < 1e-12, "{}", m.t);
        // The fixes were laid out with the origin's radii, the displacement uses the first
        // fix's: a few 1e-7 of relative difference.
        assert!((m.speed() - 5.0).abs() < 1e-5, "{}", m.speed());
        assert!((m.course() - 45f64.to_radians()).abs() < 1e-5);
        // sqrt(2) 2 cm over 1 s.
        assert!((m.sigma_v_n.x - 0.02 * 2f64.sqrt()).abs() < 1e-12);
        let (a, b) = h.two_motions(1.0).unwrap();
        assert!(b.t - a.t >= 1.0 && a.t < b.t);
    }

    #[test]
    fn a_receiver_velocity_is_used_as_it_is() {
        let mut h = FixHistory::new();
        h.push(fix(0.0, 0.0, 0.0, Some(Vector3::new(0.0, -3.0, 0.0))));
        let m = h.motion(1.0).unwrap();
        assert!(m.measured);
        assert!((m.course() + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // One fix alone gives no velocity from positions.
        let mut h = FixHistory::new();
        h.push(fix(0.0, 0.0, 0.0, None));
        assert!(h.motion(1.0).is_none());
    }

    #[test]
    fn a_velocity_faster_than_civil_receivers_report_is_not_believed() {
        // 1000 knots is 514.444 m/s (1 knot = 1852 m / h, exactly).
        assert!((MAX_GNSS_SPEED_MPS - 514.444).abs() < 1e-3);
        // A receiver velocity of 600 m/s east: none.
        let mut h = FixHistory::new();
        h.push(fix(0.0, 0.0, 0.0, Some(Vector3::new(0.0, 600.0, 0.0))));
        assert!(h.motion(1.0).is_none());
        // Positions 1 s apart: 500 m gives a velocity, 20 km (a jump) none; a fix at the
        // antipode between two good ones neither.
        for (d, some) in [(500.0, true), (20e3, false)] {
            let mut h = FixHistory::new();
            h.push(fix(0.0, 0.0, 0.0, None));
            h.push(fix(1.0, d, 0.0, None));
            assert_eq!(h.motion(1.0).is_some(), some, "{d} m");
        }
        let mut h = FixHistory::new();
        h.push(fix(0.0, 0.0, 0.0, None));
        let mut far = fix(1.0, 0.0, 0.0, None);
        far.pos.lat = -far.pos.lat;
        far.pos.lon += std::f64::consts::PI;
        h.push(far);
        assert!(h.motion(1.0).is_none());
        h.push(fix(2.0, 0.0, 0.0, None));
        assert!(h.motion(1.0).is_none());
    }

    #[test]
    fn rotation_compensated_integral_of_a_turning_body_matches_the_inertial_one() {
        // A body turning at 0.5 rad/s about its z axis with a constant specific force of
        // 1 m/s^2 along its own x axis: in b0, int f dt = [sin(w t), 1 - cos(w t), 0] / w.
        let mut h = FixHistory::new();
        let (w, dt) = (0.5, 0.005);
        for k in 1..=400 {
            let inc = ImuIncrement {
                t: k as f64 * dt,
                dt,
                dtheta_b: Vector3::new(0.0, 0.0, w * dt),
                dv_b: Vector3::new(1.0 * dt, 0.0, 0.0),
            };
            h.integrate(&inc, Some(&UnitQuaternion::identity()));
        }
        let t: f64 = 2.0;
        let expect = Vector3::new((w * t).sin(), 1.0 - (w * t).cos(), 0.0) / w;
        assert!((h.now().v_b0 - expect).norm() < 1e-6, "{}", h.now().v_b0);
    }
}
