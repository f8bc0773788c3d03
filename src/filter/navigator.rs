//! The aided navigator in lock-step: the nominal navigator and the aiding filter in one thread,
//! as `navd-replay` and the tests run them. The daemon runs the same two halves in two threads.

use super::aiding::{Aiding, AidingStats, FilteredEpoch, PhaseKind};
use super::config::AidingConfig;
use super::nominal::{Nominal, NominalConfig, NominalStats};
use super::records::EpochRecord;
use crate::imu::ImuIncrement;
use crate::measurements::Aid;

/// The aiding filter with its state count chosen at run time.
#[derive(Debug)]
pub enum AnyAiding {
    /// 15 states (biases).
    S15(Box<Aiding<15>>),
    /// 21 states (biases and scale factors).
    S21(Box<Aiding<21>>),
}

macro_rules! each {
    ($s:expr, $a:ident => $e:expr) => {
        match $s {
            AnyAiding::S15($a) => $e,
            AnyAiding::S21($a) => $e,
        }
    };
}

impl AnyAiding {
    /// A filter with `states` (15 or 21; anything else gives 15).
    pub fn new(cfg: AidingConfig, states: usize, keep_epochs: bool) -> Self {
        if states == 21 {
            Self::S21(Box::new(Aiding::new(cfg, keep_epochs)))
        } else {
            Self::S15(Box::new(Aiding::new(cfg, keep_epochs)))
        }
    }

    /// See [`Aiding::push_record`].
    pub fn push_record(&mut self, rec: EpochRecord) {
        each!(self, a => a.push_record(rec))
    }

    /// See [`Aiding::push_aid`].
    pub fn push_aid(&mut self, aid: Aid) {
        each!(self, a => a.push_aid(aid))
    }

    /// See [`Aiding::run`].
    pub fn run(&mut self) {
        each!(self, a => a.run())
    }

    /// See [`Aiding::finish`].
    pub fn finish(&mut self) {
        each!(self, a => a.finish())
    }

    /// See [`Aiding::drain_epochs`].
    pub fn drain_epochs(&mut self) -> Vec<FilteredEpoch> {
        each!(self, a => a.drain_epochs())
    }

    /// See [`Aiding::drain_epochs_into`].
    pub fn drain_epochs_into(&mut self, out: &mut Vec<FilteredEpoch>) {
        each!(self, a => a.drain_epochs_into(out))
    }

    /// See [`Aiding::states_only`].
    pub fn states_only(&mut self) {
        each!(self, a => a.states_only())
    }

    /// See [`Aiding::drain_states_into`].
    pub fn drain_states_into(&mut self, out: &mut Vec<crate::mech::NavState>) {
        each!(self, a => a.drain_states_into(out))
    }

    /// See [`Aiding::stats`].
    pub fn stats(&self) -> AidingStats {
        each!(self, a => a.stats())
    }

    /// See [`Aiding::enable_smoothing`].
    pub fn enable_smoothing(&mut self) {
        each!(self, a => a.enable_smoothing())
    }

    /// See [`Aiding::noise_scale`].
    pub fn noise_scale(&self) -> super::status::NoiseScale {
        each!(self, a => a.noise_scale())
    }

    /// See [`Aiding::smooth`].
    pub fn smooth(&self, epochs: &mut [FilteredEpoch]) {
        each!(self, a => a.smooth(epochs))
    }

    /// See [`Aiding::phase`].
    pub fn phase(&self) -> PhaseKind {
        each!(self, a => a.phase())
    }

    /// Moves the issued corrections to `out` (the daemon's aiding thread sends them on).
    pub fn drain_corrections_into(&mut self, out: &mut Vec<super::records::Correction>) {
        each!(self, a => out.extend(a.drain_corrections()))
    }

    /// Number of error states (15 or 21).
    pub fn states(&self) -> u32 {
        match self {
            AnyAiding::S15(_) => 15,
            AnyAiding::S21(_) => 21,
        }
    }

    /// Moves the issued corrections to `nominal`.
    pub fn forward_corrections(&mut self, nominal: &mut Nominal) {
        each!(self, a => for c in a.drain_corrections() { nominal.push_correction(c) })
    }
}

/// Nominal navigator and aiding filter in lock-step.
#[derive(Debug)]
pub struct AidedNavigator {
    nominal: Nominal,
    aiding: AnyAiding,
}

impl AidedNavigator {
    /// A navigator with `states` error states; `keep_epochs` keeps the filtered epochs.
    pub fn new(
        cfg: AidingConfig,
        states: usize,
        nominal: NominalConfig,
        keep_epochs: bool,
    ) -> Self {
        Self {
            nominal: Nominal::new(nominal),
            aiding: AnyAiding::new(cfg, states, keep_epochs),
        }
    }

    /// Hands a measurement to the filter; call it before the first IMU epoch at or after the
    /// measurement's arrival time.
    pub fn push_aid(&mut self, aid: Aid) {
        self.aiding.push_aid(aid);
    }

    /// One raw IMU increment: the nominal step, then the filter up to its horizon, then the
    /// corrections back to the nominal (to take effect at their epochs).
    pub fn step(&mut self, raw: &ImuIncrement) -> EpochRecord {
        let rec = self.nominal.step(raw);
        self.aiding.push_record(rec);
        self.aiding.run();
        self.aiding.forward_corrections(&mut self.nominal);
        rec
    }

    /// Processes the records still inside the horizon (end of input).
    pub fn finish(&mut self) {
        self.aiding.finish();
        self.aiding.forward_corrections(&mut self.nominal);
    }

    /// Filtered epochs produced since the last call (when kept).
    pub fn drain_epochs(&mut self) -> Vec<FilteredEpoch> {
        self.aiding.drain_epochs()
    }

    /// Moves the filtered epochs produced since the last call to `out`.
    pub fn drain_epochs_into(&mut self, out: &mut Vec<FilteredEpoch>) {
        self.aiding.drain_epochs_into(out)
    }

    /// Produces only the estimated states, not whole filtered epochs; call before the first
    /// step ([`Aiding::states_only`]).
    pub fn states_only(&mut self) {
        self.aiding.states_only()
    }

    /// Moves the estimated states produced since the last call to `out` (after
    /// [`Self::states_only`]).
    pub fn drain_states_into(&mut self, out: &mut Vec<crate::mech::NavState>) {
        self.aiding.drain_states_into(out)
    }

    /// Filter counters.
    pub fn stats(&self) -> AidingStats {
        self.aiding.stats()
    }

    /// The noise in use against the configured.
    pub fn noise_scale(&self) -> super::status::NoiseScale {
        self.aiding.noise_scale()
    }

    /// Nominal counters.
    pub fn nominal_stats(&self) -> NominalStats {
        self.nominal.stats()
    }

    /// Keeps the forward-pass log for [`Self::smooth`]; call before the first step.
    pub fn enable_smoothing(&mut self) {
        self.aiding.enable_smoothing();
    }

    /// Smooths this run's filtered epochs (after [`Self::finish`]).
    pub fn smooth(&self, epochs: &mut [FilteredEpoch]) {
        self.aiding.smooth(epochs);
    }

    /// Filter phase.
    pub fn phase(&self) -> PhaseKind {
        self.aiding.phase()
    }

    /// The nominal navigator (the real-time solution).
    pub fn nominal(&self) -> &Nominal {
        &self.nominal
    }
}
