//! Matching a nav row to the truth at the same time, streaming through the truth file.
//!
//! The truth at a nav row's time `t` is the truth sample within `tolerance` of `t` when there is
//! one (used as it is: a time offset `dt <= tolerance` adds at most `|v| dt` of position error).
//! Otherwise, when the truth is at another rate, it is interpolated between the two truth
//! samples around `t`, `t_a < t < t_b`, if they are at most `max_gap` apart:
//! - latitude, longitude (across +-180 deg the short way), height and velocity linearly,
//!   `x = x_a + w (x_b - x_a)`, `w = (t - t_a) / (t_b - t_a)`;
//! - attitude by slerp, `q = q_a exp(w log(q_a^-1 q_b))` (exact for a constant body rate).
//!
//! Linear interpolation of a quantity whose second derivative is bounded by `a` errs by at most
//! `a (t_b - t_a)^2 / 8`: for position with 10 m/s^2 of acceleration, 1.25 mm at 100 Hz truth
//! and 12.5 mm at 10 Hz (the default limit, 0.1 s).

use crate::attitude::{quat_to_rotvec, rotvec_to_quat, wrap_pi};
use crate::earth::Geodetic;
use crate::formats::ReadError;
use crate::mech::NavState;

use super::error::EvalError;
use super::source::Sample;

/// The truth found for one nav time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TruthAt {
    /// A truth sample within the tolerance.
    Sample(NavState),
    /// Interpolated between the two truth samples around the time.
    Interpolated(NavState),
    /// The time is before the first truth sample.
    Before,
    /// The time is after the last truth sample.
    After,
}

/// The state at `w` in [0, 1] of the way from `a` to `b` (see the module documentation).
pub fn interpolate(a: &NavState, b: &NavState, t: f64) -> NavState {
    let w = (t - a.t) / (b.t - a.t);
    let lerp = |x: f64, y: f64| x + w * (y - x);
    let dq = a.q_b_n.inverse() * b.q_b_n;
    NavState {
        t,
        pos: Geodetic {
            lat: lerp(a.pos.lat, b.pos.lat),
            lon: wrap_pi(a.pos.lon + w * wrap_pi(b.pos.lon - a.pos.lon)),
            h: lerp(a.pos.h, b.pos.h),
        },
        v_n: a.v_n + (b.v_n - a.v_n) * w,
        q_b_n: a.q_b_n * rotvec_to_quat(&(quat_to_rotvec(&dq) * w)),
    }
}

/// A cursor over the truth samples for increasing nav times.
#[derive(Debug)]
pub struct TruthCursor<I> {
    samples: I,
    file: String,
    tolerance_s: f64,
    /// Interpolation limit (`None`: never interpolate).
    max_gap_s: Option<f64>,
    /// The last sample before `next`.
    prev: Option<Sample>,
    /// The first sample not before `t - tolerance` of the last query.
    next: Option<Sample>,
    started: bool,
    /// First and last truth times read.
    first_s: Option<f64>,
    last_s: Option<f64>,
}

impl<I: Iterator<Item = Result<Sample, ReadError>>> TruthCursor<I> {
    /// A cursor over `samples` (from `file`), matching within `tolerance_s` and interpolating
    /// over gaps up to `max_gap_s` (`None`: a truth sample within the tolerance is required).
    pub fn new(
        samples: I,
        file: impl Into<String>,
        tolerance_s: f64,
        max_gap_s: Option<f64>,
    ) -> Self {
        Self {
            samples,
            file: file.into(),
            tolerance_s,
            max_gap_s,
            prev: None,
            next: None,
            started: false,
            first_s: None,
            last_s: None,
        }
    }

    /// First and last truth times read so far.
    pub fn span(&self) -> Option<(f64, f64)> {
        self.first_s.zip(self.last_s)
    }

    /// Reads every remaining truth sample (checking them), so that [`Self::span`] is the whole
    /// file's.
    pub fn drain(&mut self) -> Result<(), EvalError> {
        while self.pull()?.is_some() {}
        Ok(())
    }

    /// The next truth sample, checked to be later than the one before.
    fn pull(&mut self) -> Result<Option<Sample>, EvalError> {
        let Some(s) = self.samples.next().transpose()? else {
            return Ok(None);
        };
        let t = s.state.t;
        if let Some(prev) = self.last_s {
            // Times are finite: the readers reject non-finite state columns.
            if t <= prev {
                return Err(EvalError::NotIncreasing {
                    file: self.file.clone(),
                    line: s.line,
                    t_s: t,
                    prev_s: prev,
                });
            }
        }
        self.first_s.get_or_insert(t);
        self.last_s = Some(t);
        Ok(Some(s))
    }

    /// The truth at `t`; `t` must not decrease from one call to the next. `nav_file` and
    /// `nav_line` name the nav row in errors.
    pub fn at(&mut self, t: f64, nav_file: &str, nav_line: u64) -> Result<TruthAt, EvalError> {
        if !self.started {
            self.started = true;
            self.next = self.pull()?;
        }
        while let Some(n) = self.next {
            if n.state.t >= t - self.tolerance_s {
                break;
            }
            self.prev = Some(n);
            self.next = self.pull()?;
        }
        let Some(next) = self.next else {
            return Ok(TruthAt::After);
        };
        if (next.state.t - t).abs() <= self.tolerance_s {
            return Ok(TruthAt::Sample(next.state));
        }
        let Some(prev) = self.prev else {
            return Ok(TruthAt::Before);
        };
        let gap = next.state.t - prev.state.t;
        let why = match self.max_gap_s {
            None => Some("are not interpolated (exact matching)".to_owned()),
            // Times in files are rounded: the limit has the tolerance's slack.
            Some(max) if gap > max + self.tolerance_s => Some(format!(
                "are {gap:.9} s apart, more than the interpolation limit of {max} s"
            )),
            Some(_) => None,
        };
        if let Some(why) = why {
            return Err(EvalError::NoTruth {
                file: nav_file.to_owned(),
                line: nav_line,
                t_s: t,
                tolerance_s: self.tolerance_s,
                before_s: prev.state.t,
                after_s: next.state.t,
                why,
            });
        }
        Ok(TruthAt::Interpolated(interpolate(
            &prev.state,
            &next.state,
            t,
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::{Euler, attitude_error};
    use nalgebra::Vector3;

    #[test]
    fn interpolation_is_exact_for_linear_motion_and_constant_rate() {
        let a = NavState {
            t: 1.0,
            pos: Geodetic::from_degrees(10.0, 179.9999, 5.0),
            v_n: Vector3::new(1.0, 2.0, 3.0),
            q_b_n: Euler::from_degrees(1.0, 2.0, 170.0).to_quat(),
        };
        let w_n = Vector3::new(0.1, -0.2, 0.3);
        let b = NavState {
            t: 1.5,
            pos: Geodetic::from_degrees(10.001, -179.9999, 7.0),
            v_n: Vector3::new(2.0, 0.0, 3.0),
            q_b_n: a.q_b_n * rotvec_to_quat(&(w_n * 0.5)),
        };
        let m = interpolate(&a, &b, 1.125);
        assert!((m.pos.lat_deg() - 10.00025).abs() < 1e-12);
        // Across the antimeridian the short way: a quarter of 0.0002 deg east of 179.9999.
        assert!(
            (m.pos.lon_deg() - 179.99995).abs() < 1e-9,
            "{}",
            m.pos.lon_deg()
        );
        assert!((m.pos.h - 5.5).abs() < 1e-12);
        assert!((m.v_n - Vector3::new(1.25, 1.5, 3.0)).norm() < 1e-15);
        let want = a.q_b_n * rotvec_to_quat(&(w_n * 0.125));
        assert!(attitude_error(&want, &m.q_b_n).norm() < 1e-15);
        // The ends are the samples.
        assert_eq!(interpolate(&a, &b, 1.0).pos, a.pos);
    }
}
