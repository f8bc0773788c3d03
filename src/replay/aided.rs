//! The aided replay: IMU and aiding files through the nominal navigator and the aiding filter
//! in lock-step ([`AidedNavigator`]), one filtered epoch per IMU epoch to a [`Sink`].
//!
//! Aiding measurements are handed to the filter in the order of their arrival times, each
//! before the first IMU epoch at or after its arrival, exactly as the daemon's aiding thread
//! would see them. The filter runs `horizon_s` behind the IMU, so its estimates come out that
//! much later; at the end of the input the records still inside the horizon are processed.
//! Output rows are the filter's estimate at each epoch (nominal plus every correction known),
//! from the first epoch at which the nominal navigator has a state.

use super::error::ReplayError;
use super::sink::Sink;
use crate::filter::aiding::{AidingStats, FilteredEpoch, PhaseKind};
use crate::filter::navigator::AidedNavigator;
use crate::filter::nominal::NominalStats;
use crate::formats::{ImuRecord, ReadError};
use crate::imu::sample::RejectCounts;
use crate::imu::{ImuLimits, IncrementBuilder};
use crate::measurements::Aid;

/// What an aided replay did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AidedSummary {
    /// IMU increments integrated.
    pub epochs: u64,
    /// Filtered epochs written.
    pub written: u64,
    /// Rejected IMU samples, by reason.
    pub rejects: RejectCounts,
    /// Filter counters.
    pub filter: AidingStats,
    /// Nominal navigator counters.
    pub nominal: NominalStats,
    /// Filter phase at the end.
    pub phase: PhaseKind,
    /// Steps the mechanization discarded as non-finite.
    pub rejected_steps: u64,
}

/// Runs the aided replay. `aids` must be sorted by arrival time (see [`sort_by_arrival`]).
/// `logged_rejects` IMU rejections are logged at warn level, with `source_name` and the line.
pub fn run_aided<S: Sink<FilteredEpoch>>(
    nav: &mut AidedNavigator,
    imu: impl Iterator<Item = Result<ImuRecord, ReadError>>,
    aids: &[Aid],
    limits: ImuLimits,
    source_name: &str,
    logged_rejects: u64,
    sink: &mut S,
) -> Result<AidedSummary, ReplayError> {
    let mut builder = IncrementBuilder::new(limits);
    let mut next_aid = 0;
    let mut epochs = 0u64;
    let mut written = 0u64;
    let mut out = Vec::with_capacity(1024);
    for rec in imu {
        let rec = rec?;
        let inc = match builder.push(&rec.sample) {
            Ok(Some(inc)) => inc,
            Ok(None) => continue,
            Err(e) => {
                if builder.rejects().total() <= logged_rejects {
                    tracing::warn!("{source_name}:{}: IMU sample rejected: {e}", rec.line);
                } else {
                    tracing::debug!("{source_name}:{}: IMU sample rejected: {e}", rec.line);
                }
                continue;
            }
        };
        while next_aid < aids.len() && aids[next_aid].t_arrival() <= inc.t {
            nav.push_aid(aids[next_aid]);
            next_aid += 1;
        }
        nav.step(&inc);
        epochs += 1;
        nav.drain_epochs_into(&mut out);
        // By reference: a filtered epoch is about 1 KB, a move out of the vector is a copy.
        for e in &out {
            sink.write(e)?;
            written += 1;
        }
        out.clear();
    }
    nav.finish();
    nav.drain_epochs_into(&mut out);
    for e in &out {
        sink.write(e)?;
        written += 1;
    }
    sink.finish()?;
    Ok(AidedSummary {
        epochs,
        written,
        rejects: builder.rejects(),
        filter: nav.stats(),
        nominal: nav.nominal_stats(),
        phase: nav.phase(),
        rejected_steps: nav.nominal().rejected_steps(),
    })
}

/// Sorts measurements by arrival time (stable: equal arrivals keep their file order).
pub fn sort_by_arrival(aids: &mut [Aid]) {
    aids.sort_by(|a, b| a.t_arrival().total_cmp(&b.t_arrival()));
}

/// Writes only the state of each filtered epoch with a nav writer (nav CSV or KF-GINS text).
#[derive(Debug)]
pub struct StateOnly<S>(pub S);

impl<S: Sink<crate::mech::NavState>> Sink<FilteredEpoch> for StateOnly<S> {
    #[inline]
    fn write(&mut self, e: &FilteredEpoch) -> Result<(), crate::formats::WriteError> {
        self.0.write(&e.state)
    }

    fn finish(&mut self) -> Result<(), crate::formats::WriteError> {
        self.0.finish()
    }
}

impl<W: std::io::Write> Sink<FilteredEpoch> for crate::formats::FilteredWriter<W> {
    #[inline]
    fn write(&mut self, e: &FilteredEpoch) -> Result<(), crate::formats::WriteError> {
        self.write_epoch(e)
    }

    fn finish(&mut self) -> Result<(), crate::formats::WriteError> {
        self.flush()
    }
}

/// A sink that keeps the epochs for a later pass (the smoother) and forwards nothing.
#[derive(Debug, Default)]
pub struct Collect(pub Vec<FilteredEpoch>);

impl Sink<FilteredEpoch> for Collect {
    #[inline]
    fn write(&mut self, e: &FilteredEpoch) -> Result<(), crate::formats::WriteError> {
        self.0.push(*e);
        Ok(())
    }

    fn finish(&mut self) -> Result<(), crate::formats::WriteError> {
        Ok(())
    }
}
