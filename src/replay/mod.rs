//! The offline replay driver behind `navd-replay`.
//!
//! [`Replay`] pulls input events from a source iterator (IMU records from
//! [`crate::formats::ImuReader`], possibly on a reader thread with [`Threaded`]), validates
//! each IMU sample with [`IncrementBuilder`], hands every accepted increment to a
//! [`Navigator`] and writes the navigator's solution to a [`NavSink`] after each one (possibly
//! on a writer thread with [`ThreadedSink`]).
//! [`FreeInertial`] is the navigator for free-inertial replay; an aided navigator and aiding
//! events (GNSS) plug into the same driver: [`InputEvent`] gets one variant per event kind and
//! the driver one match arm.
//!
//! # Output
//! The first row is the initial state at `t_s`; then one row per accepted increment, at the
//! increment's end time. For the simulator's files (no rejected samples) the rows match those
//! of `truth.csv` one for one.
//!
//! # Start
//! The navigator's initial solution is at `t_s` (the config's `[init]`). Let a sample be *at*
//! `t_s` when `|t - t_s| <=` [`START_TOLERANCE_S`]; the first interval always starts at `t_s`
//! exactly (the navigator's time), whatever the rounding of that sample's time stamp.
//! - Records with `t <= t_s + START_TOLERANCE_S` are skipped (counted in
//!   [`ReplaySummary::skipped_before_start`], not validated): they describe the time before
//!   the start.
//! - **Increments** (a row stamped `t_k` covers `(t_{k-1}, t_k]`): the first integrated
//!   increment must start at `t_s`. If rows were skipped, the last one must be at `t_s` (it
//!   ends where the first integrated one begins); otherwise [`ReplayError::StartNotOnEpoch`].
//!   If the file starts after `t_s` (the simulator's files: first row at `t0 + dt`), the first
//!   row is taken to cover `(t_s, t_1]`, which must not be longer than
//!   [`ImuLimits::max_dt`] ([`ReplayError::StartGap`]).
//! - **Rates** (instantaneous values; the simulator's `imu.csv` includes `t0`): the first
//!   interval `(t_s, t_1]` is integrated by the trapezoid from the rates at `t_s` and `t_1`,
//!   so the last skipped row must be at `t_s` and valid ([`ReplayError::NoRateAtStart`],
//!   [`ReplayError::StartSampleRejected`]).
//! - A source with no record after `t_s` is [`ReplayError::NoDataAfterStart`].
//!
//! # Bad samples
//! After the start, a sample that [`IncrementBuilder`] rejects (non-finite value, time not
//! increasing, gap longer than `max_dt`, out of range) is counted by reason
//! ([`ReplaySummary::rejects`]) and logged (the first [`ReplayOptions::logged_rejects`] at
//! `warn` level with file and line, the rest at `debug`); it never reaches the navigator. The
//! next accepted sample's increment starts at the last accepted sample, or, for increments, at
//! the last rejected one whose time was valid (its interval is then lost rather than merged
//! into the next increment); after a long gap it starts at the first sample after the gap (the
//! gap itself is not integrated). A lost interval is not integrated at all: the solution moves
//! on to the next increment's start time. Should the solution ever become non-finite, the
//! replay stops with [`ReplayError::Diverged`] rather than write it.

pub mod aided;
pub mod error;
pub mod navigator;
pub mod sink;
pub mod threaded;

pub use error::ReplayError;
pub use navigator::{FreeInertial, Navigator};
pub use sink::{NavSink, Sink};
pub use threaded::{Threaded, ThreadedSink};

use nalgebra::Vector3;

use crate::formats::{ImuRecord, ReadError};
use crate::imu::sample::RejectCounts;
use crate::imu::{ImuLimits, ImuSample, IncrementBuilder, SampleError, SampleKind};
use crate::mech::NavState;

/// Two times closer than this are the same epoch (s). IMU time stamps in files are decimal and
/// rounded; 1 us is far below any IMU period and far above the rounding of a printed time.
pub const START_TOLERANCE_S: f64 = 1e-6;

/// One input of the replay, in time order.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum InputEvent {
    /// An IMU sample.
    Imu(ImuRecord),
}

impl From<ImuRecord> for InputEvent {
    fn from(r: ImuRecord) -> Self {
        Self::Imu(r)
    }
}

/// Settings of the driver.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayOptions {
    /// Limits applied to every IMU sample.
    pub limits: ImuLimits,
    /// Name of the IMU source for messages (the file name).
    pub source_name: String,
    /// How many rejected samples are logged individually at `warn` level.
    pub logged_rejects: u64,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        Self {
            limits: ImuLimits::default(),
            source_name: "IMU input".into(),
            logged_rejects: 20,
        }
    }
}

/// What a replay did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReplaySummary {
    /// Increments integrated (= rows written after the initial row).
    pub epochs: u64,
    /// Records at or before the initial time, skipped.
    pub skipped_before_start: u64,
    /// Samples rejected by validation, by reason.
    pub rejects: RejectCounts,
    /// Time of the last solution written (s); the initial time if there was no epoch.
    pub last_t: f64,
}

/// The replay driver: source events in, one navigator step and one sink row per epoch out.
#[derive(Debug)]
pub struct Replay<N, S> {
    nav: N,
    sink: S,
    builder: IncrementBuilder,
    opts: ReplayOptions,
    summary: ReplaySummary,
}

fn is_finite(s: &NavState) -> bool {
    s.t.is_finite()
        && s.pos.lat.is_finite()
        && s.pos.lon.is_finite()
        && s.pos.h.is_finite()
        && s.v_n.iter().all(|x| x.is_finite())
        && s.q_b_n.coords.iter().all(|x| x.is_finite())
}

impl<N: Navigator, S: NavSink> Replay<N, S> {
    /// A driver for `nav`, whose current solution is the initial state, writing to `sink`.
    pub fn new(nav: N, sink: S, opts: ReplayOptions) -> Self {
        Self {
            builder: IncrementBuilder::new(opts.limits),
            summary: ReplaySummary {
                last_t: nav.solution().t,
                ..ReplaySummary::default()
            },
            nav,
            sink,
            opts,
        }
    }

    /// The navigator.
    pub fn navigator(&self) -> &N {
        &self.nav
    }

    /// The navigator and the sink.
    pub fn into_parts(self) -> (N, S) {
        (self.nav, self.sink)
    }

    /// Runs the replay over `source` to its end: writes the initial solution, then one
    /// solution per accepted increment, and finishes the sink. A `Replay` runs one source:
    /// call this once.
    pub fn run<I>(&mut self, source: I) -> Result<ReplaySummary, ReplayError>
    where
        I: IntoIterator<Item = Result<InputEvent, ReadError>>,
    {
        let init = self.nav.solution();
        let t_s = init.t;
        self.sink.write(&init)?;
        let mut source = source.into_iter();

        // Skip to the first record after the start, remembering the last one before it.
        let mut last_before: Option<ImuRecord> = None;
        let first = loop {
            match source.next() {
                None => {
                    return Err(ReplayError::NoDataAfterStart {
                        file: self.opts.source_name.clone(),
                        t_s,
                        skipped: self.summary.skipped_before_start,
                    });
                }
                Some(ev) => {
                    let InputEvent::Imu(rec) = ev?;
                    if rec.sample.t <= t_s + START_TOLERANCE_S {
                        self.summary.skipped_before_start += 1;
                        last_before = Some(rec);
                    } else {
                        break rec;
                    }
                }
            }
        };
        self.start(t_s, last_before.as_ref(), &first)?;
        self.imu(&first)?;
        for ev in source {
            let InputEvent::Imu(rec) = ev?;
            self.imu(&rec)?;
        }
        self.sink.finish()?;
        self.summary.rejects = self.builder.rejects();
        Ok(self.summary)
    }

    /// Primes the increment builder so that the first increment starts at `t_s` (module
    /// documentation, "Start").
    fn start(
        &mut self,
        t_s: f64,
        before: Option<&ImuRecord>,
        first: &ImuRecord,
    ) -> Result<(), ReplayError> {
        let file = || self.opts.source_name.clone();
        let at_start = |r: &ImuRecord| (r.sample.t - t_s).abs() <= START_TOLERANCE_S;
        match first.sample.kind {
            SampleKind::Increments => {
                if let Some(b) = before.filter(|b| !at_start(b)) {
                    return Err(ReplayError::StartNotOnEpoch {
                        file: file(),
                        line: first.line,
                        t_s,
                        prev_t: b.sample.t,
                        first_t: first.sample.t,
                    });
                }
                let gap = first.sample.t - t_s;
                if gap > self.opts.limits.max_dt {
                    return Err(ReplayError::StartGap {
                        file: file(),
                        line: first.line,
                        t_s,
                        first_t: first.sample.t,
                        gap,
                        max_dt: self.opts.limits.max_dt,
                    });
                }
                // A zero increment at t_s: only fixes the start of the first interval.
                let origin = ImuSample {
                    t: t_s,
                    gyro: Vector3::zeros(),
                    accel: Vector3::zeros(),
                    kind: SampleKind::Increments,
                };
                self.builder
                    .push(&origin)
                    .map_err(|reason| ReplayError::StartSampleRejected {
                        file: file(),
                        line: first.line,
                        reason,
                    })?;
            }
            SampleKind::Rates => match before.filter(|b| at_start(b)) {
                Some(b) => {
                    // Taken to be at t_s exactly, like the increments' origin.
                    let at_t_s = ImuSample { t: t_s, ..b.sample };
                    self.builder.push(&at_t_s).map_err(|reason| {
                        ReplayError::StartSampleRejected {
                            file: file(),
                            line: b.line,
                            reason,
                        }
                    })?;
                }
                None => {
                    return Err(ReplayError::NoRateAtStart {
                        file: file(),
                        line: first.line,
                        t_s,
                        prev_t: before.map(|b| b.sample.t),
                        first_t: first.sample.t,
                    });
                }
            },
        }
        Ok(())
    }

    /// One IMU record after the start.
    #[inline]
    fn imu(&mut self, rec: &ImuRecord) -> Result<(), ReplayError> {
        match self.builder.push(&rec.sample) {
            Ok(Some(inc)) => {
                self.nav.propagate(&inc);
                let s = self.nav.solution();
                if !is_finite(&s) {
                    return Err(ReplayError::Diverged {
                        file: self.opts.source_name.clone(),
                        line: rec.line,
                        t: inc.t,
                    });
                }
                self.sink.write(&s)?;
                self.summary.epochs += 1;
                self.summary.last_t = s.t;
            }
            // Only the first sample of a builder gives no increment; after `start` there is none.
            Ok(None) => {}
            Err(e) => self.log_reject(rec, &e),
        }
        Ok(())
    }

    #[cold]
    fn log_reject(&self, rec: &ImuRecord, e: &SampleError) {
        let n = self.builder.rejects().total();
        let file = &self.opts.source_name;
        if n <= self.opts.logged_rejects {
            tracing::warn!("{file}:{}: IMU sample rejected: {e}", rec.line);
            if n == self.opts.logged_rejects {
                tracing::warn!(
                    "{file}: further rejected samples are counted, logged at debug level"
                );
            }
        } else {
            tracing::debug!("{file}:{}: IMU sample rejected: {e}", rec.line);
        }
    }
}
