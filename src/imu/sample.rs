//! IMU samples and the increments the mechanization integrates.
//!
//! Real IMUs deliver one of two kinds of data:
//! - **rates**: angular rate `w_ib_b` (rad/s) and specific force `f_b` (m/s^2) at the instant `t_k`;
//! - **increments**: `dtheta_b = integral of w_ib_b dt` (rad) and `dv_b = integral of f_b dt`
//!   (m/s) over `(t_{k-1}, t_k]`, stamped `t_k` (the end of the interval). Both integrals are in
//!   the moving body frame, as the instrument produces them; the coning and sculling corrections
//!   of the mechanization account for that.
//!
//! [`IncrementBuilder`] turns either kind into [`ImuIncrement`]s, checking each sample first.
//! Rates become increments by the trapezoidal rule over the interval, which is second-order
//! accurate; increments pass through unchanged.

use nalgebra::Vector3;
use thiserror::Error;

/// What an [`ImuSample`] holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SampleKind {
    /// `gyro` is `w_ib_b` (rad/s), `accel` is `f_b` (m/s^2), both at `t`.
    Rates,
    /// `gyro` is `dtheta_b` (rad), `accel` is `dv_b` (m/s), over `(t_prev, t]`.
    Increments,
}

/// One IMU record as read from a sensor or a file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// Time of the sample (s); for increments, the end of the interval.
    pub t: f64,
    /// Gyro output: rate (rad/s) or angle increment (rad), body frame.
    pub gyro: Vector3<f64>,
    /// Accelerometer output: specific force (m/s^2) or velocity increment (m/s), body frame.
    pub accel: Vector3<f64>,
    /// Which of the two the sample holds.
    pub kind: SampleKind,
}

/// Angle and velocity increments over `(t - dt, t]`, body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuIncrement {
    /// End of the interval (s).
    pub t: f64,
    /// Length of the interval (s).
    pub dt: f64,
    /// Integral of `w_ib_b` over the interval (rad).
    pub dtheta_b: Vector3<f64>,
    /// Integral of `f_b` over the interval (m/s).
    pub dv_b: Vector3<f64>,
}

impl ImuIncrement {
    /// Mean angular rate over the interval (rad/s).
    pub fn w_ib_b(&self) -> Vector3<f64> {
        self.dtheta_b / self.dt
    }

    /// Mean specific force over the interval (m/s^2).
    pub fn f_b(&self) -> Vector3<f64> {
        self.dv_b / self.dt
    }
}

/// Physical limits a sample must respect to be accepted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuLimits {
    /// Largest accepted angular rate magnitude per axis (rad/s).
    pub max_rate: f64,
    /// Largest accepted specific force magnitude per axis (m/s^2).
    pub max_accel: f64,
    /// Longest accepted interval between samples (s); a longer gap restarts the increments.
    pub max_dt: f64,
}

impl Default for ImuLimits {
    /// 2000 deg/s, 50 g, 1 s: beyond the range of the IMUs navd is meant for.
    fn default() -> Self {
        Self {
            max_rate: crate::units::deg_to_rad(2000.0),
            max_accel: 50.0 * crate::units::STANDARD_GRAVITY,
            max_dt: 1.0,
        }
    }
}

/// Why a sample was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum SampleError {
    /// A value (time, gyro or accelerometer) is NaN or infinite.
    #[error("non-finite value in IMU sample at t={t}")]
    NonFinite {
        /// Sample time as received.
        t: f64,
    },
    /// The time did not move forward from the previous accepted sample.
    #[error("IMU time {t} s does not advance past the previous sample at {prev} s")]
    TimeNotIncreasing {
        /// Sample time.
        t: f64,
        /// Previous accepted sample time.
        prev: f64,
    },
    /// The gap to the previous sample exceeds [`ImuLimits::max_dt`].
    #[error("IMU gap of {dt} s before t={t} s exceeds the limit; increments restart")]
    GapTooLong {
        /// Sample time.
        t: f64,
        /// Gap (s).
        dt: f64,
    },
    /// A rate or specific force exceeds the configured range.
    #[error("IMU sample at t={t} s out of range ({what})")]
    OutOfRange {
        /// Sample time.
        t: f64,
        /// "angular rate" or "specific force".
        what: &'static str,
    },
}

/// Counts of rejected samples, by reason.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RejectCounts {
    /// Samples with NaN or infinite values.
    pub non_finite: u64,
    /// Samples whose time did not advance.
    pub time_not_increasing: u64,
    /// Gaps longer than the limit.
    pub gap_too_long: u64,
    /// Samples beyond the physical range.
    pub out_of_range: u64,
}

impl RejectCounts {
    /// Total rejected samples.
    pub fn total(&self) -> u64 {
        self.non_finite + self.time_not_increasing + self.gap_too_long + self.out_of_range
    }

    fn count(&mut self, e: &SampleError) {
        match e {
            SampleError::NonFinite { .. } => self.non_finite += 1,
            SampleError::TimeNotIncreasing { .. } => self.time_not_increasing += 1,
            SampleError::GapTooLong { .. } => self.gap_too_long += 1,
            SampleError::OutOfRange { .. } => self.out_of_range += 1,
        }
    }
}

/// Checks samples and turns them into increments.
///
/// The first accepted sample only fixes the start time (an increment needs an interval, a rate
/// needs a neighbour). A rejected sample leaves the builder as it was, with one exception: an
/// *increment* whose time is valid and advances but whose values are rejected (non-finite or
/// out of range) still ends its interval, so that the next increment covers only its own
/// interval `(t_bad, t_next]` (the bad interval is lost, not merged into the next one's `dt`,
/// which would integrate gravity over two intervals against one interval of specific force).
/// After a gap longer than [`ImuLimits::max_dt`] the builder restarts from the sample after
/// the gap.
#[derive(Debug, Clone)]
pub struct IncrementBuilder {
    limits: ImuLimits,
    prev: Option<ImuSample>,
    rejects: RejectCounts,
    /// The stream's sample period, a running mean of the accepted intervals (s).
    typical_dt: Option<f64>,
    /// An increment was rejected without a usable time: the next one's start is unknown.
    start_unknown: bool,
}

impl IncrementBuilder {
    /// A builder with the given limits.
    pub fn new(limits: ImuLimits) -> Self {
        Self {
            limits,
            prev: None,
            rejects: RejectCounts::default(),
            typical_dt: None,
            start_unknown: false,
        }
    }

    /// Rejection counts so far.
    pub fn rejects(&self) -> RejectCounts {
        self.rejects
    }

    /// Time of the last accepted sample.
    pub fn last_time(&self) -> Option<f64> {
        self.prev.map(|p| p.t)
    }

    /// Checks `s`; returns the increment ending at `s.t`, `Ok(None)` for the first sample,
    /// or the reason the sample was rejected (and counted).
    pub fn push(&mut self, s: &ImuSample) -> Result<Option<ImuIncrement>, SampleError> {
        match self.check(s) {
            Ok(inc) => Ok(inc),
            Err(e) => {
                self.rejects.count(&e);
                match e {
                    SampleError::GapTooLong { .. } => {
                        // Start again from this sample: it is valid, only the interval is not.
                        self.prev = Some(*s);
                    }
                    SampleError::NonFinite { .. } | SampleError::OutOfRange { .. }
                        if s.kind == SampleKind::Increments
                            && s.t.is_finite()
                            && self.prev.is_some_and(|p| s.t > p.t) =>
                    {
                        // The bad increment still ends its interval (only its time is used).
                        self.prev = Some(ImuSample {
                            gyro: Vector3::zeros(),
                            accel: Vector3::zeros(),
                            ..*s
                        });
                    }
                    // An increment whose time cannot be used (it runs backwards or is not a
                    // number) still held the data of one sample period: the next increment
                    // starts where it ended, which is not known.
                    SampleError::TimeNotIncreasing { .. } | SampleError::NonFinite { .. }
                        if s.kind == SampleKind::Increments =>
                    {
                        self.start_unknown = true;
                    }
                    _ => {}
                }
                Err(e)
            }
        }
    }

    fn check(&mut self, s: &ImuSample) -> Result<Option<ImuIncrement>, SampleError> {
        let finite = s.t.is_finite()
            && s.gyro.iter().all(|x| x.is_finite())
            && s.accel.iter().all(|x| x.is_finite());
        if !finite {
            return Err(SampleError::NonFinite { t: s.t });
        }
        let Some(prev) = self.prev else {
            self.check_range(s, None)?;
            self.prev = Some(*s);
            return Ok(None);
        };
        let dt = s.t - prev.t;
        if dt <= 0.0 {
            return Err(SampleError::TimeNotIncreasing {
                t: s.t,
                prev: prev.t,
            });
        }
        self.check_range(s, Some(dt))?;
        if dt > self.limits.max_dt {
            return Err(SampleError::GapTooLong { t: s.t, dt });
        }
        let inc = match s.kind {
            SampleKind::Increments => {
                // After a rejected increment the interval's start is unknown, and taking it
                // from the last accepted sample would count the rejected one's period twice
                // (its data is not in this increment): an increment holds one sample period
                // of data, so its length is the stream's period (the time in between is not
                // integrated; at rest that costs nothing, where twice the length would
                // integrate gravity over data that is not there).
                // An interval under 1.5 periods has no room for the rejected sample's data
                // (it was an extra, garbage sample): it is taken as it is.
                let own = if std::mem::take(&mut self.start_unknown) {
                    self.typical_dt
                        .map_or(dt, |p| if dt < 1.5 * p { dt } else { dt.min(p) })
                } else {
                    self.typical_dt = Some(self.typical_dt.map_or(dt, |p| p + 0.05 * (dt - p)));
                    dt
                };
                ImuIncrement {
                    t: s.t,
                    dt: own,
                    dtheta_b: s.gyro,
                    dv_b: s.accel,
                }
            }
            SampleKind::Rates => ImuIncrement {
                t: s.t,
                dt,
                dtheta_b: 0.5 * (prev.gyro + s.gyro) * dt,
                dv_b: 0.5 * (prev.accel + s.accel) * dt,
            },
        };
        self.prev = Some(*s);
        Ok(Some(inc))
    }

    fn check_range(&self, s: &ImuSample, dt: Option<f64>) -> Result<(), SampleError> {
        // Increments are compared as mean rates over their interval; the first increment of a
        // stream has no interval and is only checked for finiteness.
        let scale = match (s.kind, dt) {
            (SampleKind::Rates, _) => 1.0,
            (SampleKind::Increments, Some(dt)) => 1.0 / dt,
            (SampleKind::Increments, None) => return Ok(()),
        };
        if s.gyro.amax() * scale > self.limits.max_rate {
            return Err(SampleError::OutOfRange {
                t: s.t,
                what: "angular rate",
            });
        }
        if s.accel.amax() * scale > self.limits.max_accel {
            return Err(SampleError::OutOfRange {
                t: s.t,
                what: "specific force",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rate(t: f64, g: f64) -> ImuSample {
        ImuSample {
            t,
            gyro: Vector3::new(g, 0.0, 0.0),
            accel: Vector3::new(0.0, 0.0, -9.8),
            kind: SampleKind::Rates,
        }
    }

    #[test]
    fn rates_integrate_exactly_for_linear_rate() {
        // Trapezoid is exact for a rate linear in time: w = 2t integrates to t^2.
        let mut b = IncrementBuilder::new(ImuLimits::default());
        assert_eq!(b.push(&rate(1.0, 2.0)).unwrap(), None);
        let inc = b.push(&rate(1.5, 3.0)).unwrap().unwrap();
        assert!((inc.dtheta_b.x - (1.5f64.powi(2) - 1.0)).abs() < 1e-15);
        assert!((inc.dt - 0.5).abs() < 1e-15);
    }

    #[test]
    fn bad_samples_are_rejected_and_counted_without_changing_state() {
        let mut b = IncrementBuilder::new(ImuLimits::default());
        b.push(&rate(0.0, 0.1)).unwrap();
        assert!(matches!(
            b.push(&rate(f64::NAN, 0.1)),
            Err(SampleError::NonFinite { .. })
        ));
        assert!(matches!(
            b.push(&rate(0.01, f64::INFINITY)),
            Err(SampleError::NonFinite { .. })
        ));
        assert!(matches!(
            b.push(&rate(0.0, 0.1)),
            Err(SampleError::TimeNotIncreasing { .. })
        ));
        assert!(matches!(
            b.push(&rate(-1.0, 0.1)),
            Err(SampleError::TimeNotIncreasing { .. })
        ));
        assert!(matches!(
            b.push(&rate(0.01, 100.0)),
            Err(SampleError::OutOfRange { .. })
        ));
        let inc = b.push(&rate(0.01, 0.1)).unwrap().unwrap();
        assert!((inc.dt - 0.01).abs() < 1e-15);
        let r = b.rejects();
        assert_eq!(
            (r.non_finite, r.time_not_increasing, r.out_of_range),
            (2, 2, 1)
        );
        assert_eq!(r.total(), 5);
    }

    #[test]
    fn a_rejected_increment_still_ends_its_interval() {
        let inc = |t: f64, dv: f64| ImuSample {
            t,
            gyro: Vector3::zeros(),
            accel: Vector3::new(0.0, 0.0, dv),
            kind: SampleKind::Increments,
        };
        let mut b = IncrementBuilder::new(ImuLimits::default());
        b.push(&inc(0.0, 0.0)).unwrap();
        b.push(&inc(0.005, -0.049)).unwrap();
        assert!(b.push(&inc(0.010, f64::NAN)).is_err());
        // The next increment covers (0.010, 0.015] only, like its data.
        let next = b.push(&inc(0.015, -0.049)).unwrap().unwrap();
        assert!((next.dt - 0.005).abs() < 1e-15, "{}", next.dt);
        // Out of range: same. A non-finite time cannot end an interval.
        assert!(b.push(&inc(0.020, 1e3)).is_err());
        assert!((b.push(&inc(0.025, -0.049)).unwrap().unwrap().dt - 0.005).abs() < 1e-15);
        // A non-finite time leaves the next start unknown: one sample period (5 ms), not the
        // 10 ms since the last accepted sample (the data of the first 5 ms was in the
        // rejected increment).
        assert!(b.push(&inc(f64::NAN, -0.049)).is_err());
        assert!((b.push(&inc(0.035, -0.049)).unwrap().unwrap().dt - 0.005).abs() < 1e-15);
        // Rates keep interpolating across a rejected sample.
        let mut b = IncrementBuilder::new(ImuLimits::default());
        b.push(&rate(0.0, 0.1)).unwrap();
        assert!(b.push(&rate(0.01, f64::NAN)).is_err());
        assert!((b.push(&rate(0.02, 0.1)).unwrap().unwrap().dt - 0.02).abs() < 1e-15);
    }

    #[test]
    fn an_increment_after_one_stamped_backwards_is_one_period_long() {
        // At rest at 200 Hz, each increment holds 5 ms of gravity's reaction. A driver stamps
        // one sample 50 ms backwards: it is rejected, and the next increment, which holds 5 ms
        // of data, must not be integrated over the 10 ms since the last accepted sample
        // (that would halve its specific force: a 5 cm/s vertical velocity error).
        let g = 9.80665;
        let inc = |t: f64| ImuSample {
            t,
            gyro: Vector3::zeros(),
            accel: Vector3::new(0.0, 0.0, -g * 0.005),
            kind: SampleKind::Increments,
        };
        let mut b = IncrementBuilder::new(ImuLimits::default());
        for k in 0..=200 {
            b.push(&inc(k as f64 * 0.005)).unwrap();
        }
        assert!(matches!(
            b.push(&inc(1.005 - 0.050)),
            Err(SampleError::TimeNotIncreasing { .. })
        ));
        let next = b.push(&inc(1.010)).unwrap().unwrap();
        assert!((next.f_b().z + g).abs() < 1e-9, "{}", next.f_b().z);
        // And the stream goes on with its own intervals.
        let after = b.push(&inc(1.015)).unwrap().unwrap();
        assert!((after.dt - 0.005).abs() < 1e-12);
    }

    #[test]
    fn long_gap_restarts_the_increments() {
        let mut b = IncrementBuilder::new(ImuLimits::default());
        b.push(&rate(0.0, 0.1)).unwrap();
        assert!(matches!(
            b.push(&rate(5.0, 0.1)),
            Err(SampleError::GapTooLong { .. })
        ));
        let inc = b.push(&rate(5.01, 0.1)).unwrap().unwrap();
        assert!((inc.dt - 0.01).abs() < 1e-12);
    }
}
