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
use crate::filter::records::EpochRecord;
use crate::formats::{ImuRecord, ReadError};
use crate::imu::sample::RejectCounts;
use crate::imu::{ImuLimits, IncrementBuilder};
use crate::measurements::Aid;
use crate::mech::NavState;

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
    /// The noise in use at the end against the configured.
    pub noise: crate::filter::status::NoiseScale,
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
    // Epochs before the nominal has a state (levelling) carry only what the alignment knows;
    // the filtered output starts with the first state.
    let out = Drained {
        sink,
        take: AidedNavigator::drain_epochs_into,
        keep: |e: &FilteredEpoch| e.nav_valid,
    };
    run_drained(nav, imu, aids, limits, source_name, logged_rejects, out)
}

/// Runs the aided replay writing only the estimated state of each epoch (the `state` of the
/// filtered epochs [`run_aided`] writes, the same numbers): for the nav CSV and KF-GINS
/// outputs, which need nothing else, without building whole filtered epochs
/// ([`AidedNavigator::states_only`]). `aids` as for [`run_aided`].
pub fn run_aided_states<S: Sink<NavState>>(
    nav: &mut AidedNavigator,
    imu: impl Iterator<Item = Result<ImuRecord, ReadError>>,
    aids: &[Aid],
    limits: ImuLimits,
    source_name: &str,
    logged_rejects: u64,
    sink: &mut S,
) -> Result<AidedSummary, ReplayError> {
    nav.states_only();
    let out = Drained {
        sink,
        take: AidedNavigator::drain_states_into,
        keep: |_: &NavState| true,
    };
    run_drained(nav, imu, aids, limits, source_name, logged_rejects, out)
}

/// Where the filter's output of a replay goes: `take` moves what the navigator produced since
/// the last call into a buffer, whose items that `keep` accepts are written to `sink`.
struct Drained<'a, T, S> {
    sink: &'a mut S,
    take: fn(&mut AidedNavigator, &mut Vec<T>),
    keep: fn(&T) -> bool,
}

/// The replay loop writing the filter's output after every epoch and at the end.
fn run_drained<T, S: Sink<T>>(
    nav: &mut AidedNavigator,
    imu: impl Iterator<Item = Result<ImuRecord, ReadError>>,
    aids: &[Aid],
    limits: ImuLimits,
    source_name: &str,
    logged_rejects: u64,
    out: Drained<'_, T, S>,
) -> Result<AidedSummary, ReplayError> {
    struct State<'a, T, S> {
        out: Drained<'a, T, S>,
        buf: Vec<T>,
        written: u64,
    }
    impl<T, S: Sink<T>> State<'_, T, S> {
        fn drain(&mut self, nav: &mut AidedNavigator) -> Result<(), ReplayError> {
            (self.out.take)(nav, &mut self.buf);
            // By reference: a filtered epoch is about 1 KB, a move out of the vector is a copy.
            for e in self.buf.iter().filter(|e| (self.out.keep)(e)) {
                self.out.sink.write(e)?;
                self.written += 1;
            }
            self.buf.clear();
            Ok(())
        }
    }
    let mut d = State {
        out,
        buf: Vec::with_capacity(1024),
        written: 0,
    };
    let (epochs, rejects) = drive(
        nav,
        imu,
        aids,
        limits,
        source_name,
        logged_rejects,
        &mut d,
        |nav, _, d| d.drain(nav),
        |nav, d| d.drain(nav),
    )?;
    d.out.sink.finish()?;
    Ok(summary(nav, epochs, d.written, rejects))
}

/// Runs the aided replay and writes the **real-time** solution of every IMU epoch, as the
/// daemon publishes it: the nominal navigator's state right after the epoch (with every
/// correction applied so far), not the filter's delayed estimate. The state, rates and sensor
/// estimates are the daemon's numbers for the same input (see
/// [`crate::daemon::solution::solution`]); the sigmas and flags come from the latest filter
/// epoch at that point of the replay.
pub fn run_aided_solutions<W: std::io::Write>(
    nav: &mut AidedNavigator,
    imu: impl Iterator<Item = Result<ImuRecord, ReadError>>,
    aids: &[Aid],
    limits: ImuLimits,
    source_name: &str,
    logged_rejects: u64,
    out: &mut crate::formats::solution::SolutionWriter<W>,
) -> Result<AidedSummary, ReplayError> {
    use crate::daemon::solution::{FilterView, SampleMeta, solution};
    let mut epochs_buf = Vec::with_capacity(64);
    let mut view = FilterView::NONE;
    let mut seq = 0u64;
    let meta = SampleMeta {
        t_arrival_ns: 0,
        t_send_ns: 0,
        gps: crate::daemon::source::GpsTime::UNKNOWN,
        rejected_imu_samples: 0,
    };
    let (epochs, rejects) = drive(
        nav,
        imu,
        aids,
        limits,
        source_name,
        logged_rejects,
        out,
        |nav, rec, out| {
            nav.drain_epochs_into(&mut epochs_buf);
            if let Some(e) = epochs_buf.last() {
                view = FilterView::of(e);
            }
            epochs_buf.clear();
            let mut s = solution(rec, &view, &meta, 0);
            s.seq = seq;
            seq += 1;
            out.write(&s)?;
            Ok(())
        },
        |_, _| Ok(()),
    )?;
    out.flush()?;
    Ok(summary(nav, epochs, seq, rejects))
}

fn summary(nav: &AidedNavigator, epochs: u64, written: u64, rejects: RejectCounts) -> AidedSummary {
    AidedSummary {
        epochs,
        written,
        rejects,
        filter: nav.stats(),
        nominal: nav.nominal_stats(),
        phase: nav.phase(),
        rejected_steps: nav.nominal().rejected_steps(),
        noise: nav.noise_scale(),
    }
}

/// The replay loop: validation into increments, measurements handed over in arrival order
/// before the first epoch at or after their arrival, one step per increment, `per_epoch`
/// after each step and `at_end` after the final `finish`.
#[allow(clippy::too_many_arguments)]
fn drive<O: ?Sized>(
    nav: &mut AidedNavigator,
    imu: impl Iterator<Item = Result<ImuRecord, ReadError>>,
    aids: &[Aid],
    limits: ImuLimits,
    source_name: &str,
    logged_rejects: u64,
    out: &mut O,
    mut per_epoch: impl FnMut(&mut AidedNavigator, &EpochRecord, &mut O) -> Result<(), ReplayError>,
    at_end: impl FnOnce(&mut AidedNavigator, &mut O) -> Result<(), ReplayError>,
) -> Result<(u64, RejectCounts), ReplayError> {
    let mut builder = IncrementBuilder::new(limits);
    let mut next_aid = 0;
    let mut epochs = 0u64;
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
        let r = nav.step(&inc);
        epochs += 1;
        per_epoch(nav, &r, out)?;
    }
    nav.finish();
    at_end(nav, out)?;
    Ok((epochs, builder.rejects()))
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
