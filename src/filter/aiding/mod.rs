//! The aiding filter: the delayed-fusion error-state Kalman filter (the aiding thread's work).
//!
//! It consumes the nominal navigator's [`EpochRecord`]s and the external [`Aid`]s, and produces
//! [`Correction`]s for the nominal navigator and, optionally, one [`FilteredEpoch`] per IMU epoch.
//!
//! **Delayed fusion.** The filter runs `horizon_s` behind the newest record (the pattern of PX4's
//! EKF2). A measurement stamped `t_m` that arrives late but within the horizon is fused at
//! `t_m`, against the nominal state recorded for `t_m` (interpolated between the two records
//! around it, with the covariance propagated exactly to `t_m`); one older than the horizon on
//! arrival is rejected and counted. The error estimate `dx(t_m)` is then carried to the newest
//! record with the transition matrices of the records in between, and issued as a correction
//! that takes effect `apply_delay_s` later. The nominal applies it at exactly that epoch, in the
//! daemon and in the replay alike, so the two agree whenever corrections arrive in time.
//!
//! **Bookkeeping.** Until a correction shows up as applied in a record, the filter carries it
//! along (propagated by the same transition matrices as the covariance): the nominal's error is
//! `dx + in-flight + residual`, where the residual is the difference between a correction's
//! value at the epoch it was applied and the value sent (the part carried over `apply_delay_s`
//! with the extrapolated transition matrix). The residual is issued with the next correction.

// Layers, each using only those below it (besides the `Aiding` they extend):
// `align` (start-up: `course` for the GNSS course and the moving start) and `running` (the
// running filter's step: measurements, constraints, `robust` weights, `noise` adaptation)
// over `kf` (the Kalman state and its elementary operations), over the smoother's log
// (`filter::smoother`) and the plain values `filter::{epoch, status, records}`.
mod align;
mod course;
mod kf;
mod noise;
mod robust;
mod running;

use std::collections::VecDeque;

use nalgebra::{SMatrix, SVector, Vector3};

use super::config::AidingConfig;
use super::records::{Correction, CorrectionKind, EpochRecord};
use crate::errstate::propagate::mat_vec;
use crate::errstate::{CovPropagator, ErrorModel};
use crate::filter::update::chi2_gate;
use crate::gnss::FixQuality;
use crate::measurements::Aid;
use crate::measurements::stationary::RestLevel;
use align::Phase;
use kf::KfState;

pub use super::epoch::FilteredEpoch;
pub use super::status::{
    AlignStatus, AligningEstimate, NoiseScale, PhaseKind, Status, align_wait, known,
};

/// Most records [`Aiding::new`] reserves room for (the configuration checks keep the window
/// below this; see [`crate::config::aiding::MAX_WINDOW_RECORDS`]).
const MAX_RESERVED_RECORDS: usize = 1 << 22;

/// Accepted and rejected counts of one measurement type, with the running NIS sum.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct UpdateCounts {
    /// Measurements applied.
    pub accepted: u64,
    /// Measurements rejected by the NIS gate.
    pub rejected: u64,
    /// Sum of the NIS of the accepted measurements.
    pub nis_sum: f64,
}

impl UpdateCounts {
    fn count(&mut self, outcome: &crate::filter::update::UpdateOutcome) {
        use crate::filter::update::UpdateOutcome::*;
        match outcome {
            Accepted { nis } => {
                self.accepted += 1;
                self.nis_sum += nis;
            }
            Rejected { .. } => self.rejected += 1,
            Invalid => self.rejected += 1,
        }
    }

    /// Mean NIS of the accepted measurements.
    pub fn mean_nis(&self) -> f64 {
        if self.accepted == 0 {
            f64::NAN
        } else {
            self.nis_sum / self.accepted as f64
        }
    }
}

/// Counters of the aiding filter.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AidingStats {
    /// GNSS positions.
    pub gnss_pos: UpdateCounts,
    /// GNSS positions by the fix's quality, indexed by [`FixQuality::index`] (their sum is
    /// `gnss_pos`); see [`Self::gnss_pos_of`].
    pub gnss_pos_by_quality: [UpdateCounts; FixQuality::ALL.len()],
    /// GNSS velocities.
    pub gnss_vel: UpdateCounts,
    /// Zero-velocity updates.
    pub zupt: UpdateCounts,
    /// Zero-rate updates.
    pub zaru: UpdateCounts,
    /// Non-holonomic constraints.
    pub nhc: UpdateCounts,
    /// Altitude updates.
    pub altitude: UpdateCounts,
    /// Heading updates.
    pub heading: UpdateCounts,
    /// Measurements that arrived older than the horizon, or during a reset.
    pub too_old: u64,
    /// Measurements with unusable numbers.
    pub invalid: u64,
    /// Covariance inflations to re-acquire GNSS after consecutive rejections.
    pub reacquisitions: u64,
    /// Resets issued (initialisation, heading acquisition).
    pub resets: u64,
    /// Corrections issued.
    pub corrections: u64,
    /// Records dropped because the record window was full.
    pub records_dropped: u64,
}

impl AidingStats {
    /// The GNSS position counts of the fixes of quality `q`.
    pub fn gnss_pos_of(&self, q: FixQuality) -> UpdateCounts {
        self.gnss_pos_by_quality[q.index()]
    }

    /// The per-quality GNSS position counts as `float 150/160 fixed 340/341` (accepted/total
    /// of each quality that had fixes, in [`FixQuality::ALL`] order; `-` when none had).
    pub fn gnss_pos_by_quality_text(&self) -> String {
        let parts: Vec<String> = FixQuality::ALL
            .iter()
            .map(|q| (q, self.gnss_pos_of(*q)))
            .filter(|(_, c)| c.accepted + c.rejected > 0)
            .map(|(q, c)| format!("{} {}/{}", q.name(), c.accepted, c.accepted + c.rejected))
            .collect();
        if parts.is_empty() {
            "-".to_owned()
        } else {
            parts.join(" ")
        }
    }

    /// Every measurement rejected, for any reason.
    pub fn rejected_total(&self) -> u64 {
        self.gnss_pos.rejected
            + self.gnss_vel.rejected
            + self.zupt.rejected
            + self.zaru.rejected
            + self.nhc.rejected
            + self.altitude.rejected
            + self.heading.rejected
            + self.too_old
            + self.invalid
    }
}

/// The aiding filter with `N` error states (15 or 21).
#[derive(Debug)]
pub struct Aiding<const N: usize> {
    cfg: AidingConfig,
    model: ErrorModel<N>,
    prop: CovPropagator<N>,
    /// Records not yet processed, preceded by up to `keep_back` processed ones.
    ring: VecDeque<EpochRecord>,
    /// The time and the mean corrected specific force and rate of each record of `ring`
    /// (same indices): the stationary detector reads each record in about twenty windows,
    /// and divides no increment by its interval more than once (the time is kept here too,
    /// so that a window reads only this compact ring, not the records).
    rates: VecDeque<(f64, Vector3<f64>, Vector3<f64>)>,
    /// Records dropped from the front of `ring` so far: `ring[k]` is record number
    /// `popped + k` of the run.
    popped: u64,
    /// `F` at the records of the correction carry's grid ([`Self::carry_to_newest`]), by
    /// record number, oldest first.
    carry_f: VecDeque<(u64, SMatrix<f64, N, N>)>,
    processed: usize,
    keep_back: usize,
    capacity: usize,
    meas: VecDeque<Aid>,
    phase: Phase<N>,
    next_id: u64,
    corrections: Vec<Correction>,
    epochs: Option<Vec<FilteredEpoch>>,
    /// Only the estimated states of the epochs at which the nominal had one, instead of
    /// whole [`FilteredEpoch`]s (see [`Self::states_only`]).
    states: Option<Vec<crate::mech::NavState>>,
    stats: AidingStats,
    last_fix: Option<crate::gnss::GnssFix>,
    stationary: bool,
    /// Mean corrected rate over the last detector window (for ZARU).
    window_w_mean: nalgebra::Vector3<f64>,
    /// Time of the last stationary test.
    last_detect: f64,
    /// Keep the forward-pass log for the smoother.
    smooth: bool,
    /// Chi-square gates (NIS thresholds), computed once: 3 and 2 degrees of freedom at the
    /// GNSS gate probability, 1 at the scalar one.
    gates: Gates,
    /// Recent fixes and the IMU motion between them (course from positions, moving start).
    history: course::FixHistory,
    /// What the IMU does when GNSS shows the vehicle still (the detector's reference).
    rest: RestLevel,
    /// The IMU's white noise at the filter's time scale, measured at rest.
    allan: noise::RestAllan,
    /// Gyro bias and its per-axis variance from the mean rate at rest (levelling).
    rest_gyro: Option<(nalgebra::Vector3<f64>, nalgebra::Vector3<f64>)>,
    /// Robust (IGG-III) weights of the GNSS measurements.
    robust: robust::Robust,
    /// Sigma factors of the latest GNSS position and velocity (robust weights).
    gnss_scale: (f64, f64),
    /// Online factor on the IMU noise from the GNSS innovations.
    innovation: noise::InnovationScale,
}

/// Step of the transition that carries an issued correction to the newest record (s).
const CARRY_STEP_S: f64 = 0.05;

/// Averaging time of the rest noise measurement (s): between the usual GNSS intervals of 0.1
/// and 1 s, the time scale over which the filter integrates the noise between two fixes.
const NOISE_TAU_S: f64 = 0.5;

/// NIS thresholds of the gated updates.
#[derive(Debug, Clone, Copy)]
pub(super) struct Gates {
    pub(super) dof3: f64,
    pub(super) dof2: f64,
    pub(super) scalar: f64,
}

impl<const N: usize> Aiding<N> {
    /// A filter with `cfg`; `keep_epochs` makes it produce [`FilteredEpoch`]s (replay).
    pub fn new(cfg: AidingConfig, keep_epochs: bool) -> Self {
        let rate = 1.0 / cfg.imu_dt;
        // Saturating: a window too long to count (not accepted by the configuration checks)
        // makes a ring that never drops, not an overflow.
        let keep_back = ((0.5 * cfg.zupt.window_s * rate).ceil() as usize).saturating_add(2);
        let capacity = (((cfg.horizon_s + cfg.apply_delay_s + 1.0) * rate).ceil() as usize)
            .saturating_add(keep_back);
        let model = ErrorModel::new(cfg.imu);
        Self {
            cfg,
            model,
            prop: CovPropagator::for_model(&model),
            // Reserved up front up to what the configuration checks allow; beyond, it grows.
            ring: VecDeque::with_capacity(capacity.min(MAX_RESERVED_RECORDS)),
            rates: VecDeque::with_capacity(capacity.min(MAX_RESERVED_RECORDS)),
            popped: 0,
            carry_f: VecDeque::with_capacity(
                ((cfg.horizon_s + cfg.apply_delay_s + 1.0) / CARRY_STEP_S).ceil() as usize + 2,
            ),
            processed: 0,
            keep_back,
            capacity,
            meas: VecDeque::with_capacity(64),
            phase: Phase::start(&cfg),
            next_id: 1,
            corrections: Vec::with_capacity(8),
            epochs: keep_epochs.then(|| Vec::with_capacity(256)),
            states: None,
            stats: AidingStats::default(),
            last_fix: None,
            stationary: false,
            window_w_mean: nalgebra::Vector3::zeros(),
            last_detect: f64::NEG_INFINITY,
            smooth: false,
            gates: Gates {
                dof3: chi2_gate(3, cfg.gnss.gate_prob),
                dof2: chi2_gate(2, cfg.gnss.gate_prob),
                scalar: chi2_gate(1, cfg.scalar_gate_prob),
            },
            history: course::FixHistory::new(),
            rest: RestLevel::default(),
            allan: noise::RestAllan::new(NOISE_TAU_S),
            rest_gyro: None,
            robust: robust::Robust::new(3, cfg.gnss.gate_prob),
            gnss_scale: (1.0, 1.0),
            innovation: noise::InnovationScale::default(),
        }
    }

    /// Logs the forward pass for [`Self::smooth`] (set before the filter starts; memory grows
    /// with the run, see [`crate::filter::smoother`]).
    pub fn enable_smoothing(&mut self) {
        self.smooth = true;
    }

    /// Smooths `epochs` (this run's filtered epochs, after [`Self::finish`]) with the
    /// Rauch-Tung-Striebel backward pass. Without a log (smoothing not enabled, or the
    /// filter never ran) the epochs are left as they are.
    pub fn smooth(&self, epochs: &mut [FilteredEpoch]) {
        if let Phase::Running(kf) = &self.phase {
            if let Some(log) = kf.log.as_ref() {
                log.smooth(epochs);
            }
        }
    }

    /// Counters.
    pub fn stats(&self) -> AidingStats {
        self.stats
    }

    /// Current phase.
    pub fn phase(&self) -> PhaseKind {
        self.phase.kind()
    }

    /// Takes the corrections issued since the last call (for the nominal navigator).
    pub fn drain_corrections(&mut self) -> std::vec::Drain<'_, Correction> {
        self.corrections.drain(..)
    }

    /// Takes the filtered epochs produced since the last call at which the nominal had a state
    /// (`nav_valid`).
    pub fn drain_epochs(&mut self) -> Vec<FilteredEpoch> {
        let mut v = self.epochs.as_mut().map(std::mem::take).unwrap_or_default();
        v.retain(|e| e.nav_valid);
        v
    }

    /// Keeps only the estimated state of each epoch at which the nominal had one (the
    /// `state` of the [`FilteredEpoch`]s with `nav_valid`, the same numbers), for
    /// [`Self::drain_states_into`], instead of whole filtered epochs: what an output of the
    /// states alone needs, without building and moving a kilobyte per epoch. Call before the
    /// first record.
    pub fn states_only(&mut self) {
        self.epochs = None;
        self.states = Some(Vec::with_capacity(256));
    }

    /// Moves the estimated states produced since the last call to `out` (after
    /// [`Self::states_only`]; nothing otherwise).
    pub fn drain_states_into(&mut self, out: &mut Vec<crate::mech::NavState>) {
        if let Some(s) = self.states.as_mut() {
            out.append(s);
        }
    }

    /// Moves every filtered epoch produced since the last call to `out`, the levelling ones
    /// (`nav_valid` false, with what the alignment knows) included (no allocation once both
    /// vectors have grown).
    pub fn drain_epochs_into(&mut self, out: &mut Vec<FilteredEpoch>) {
        if let Some(e) = self.epochs.as_mut() {
            out.append(e);
        }
    }

    /// Adds an epoch record from the nominal navigator.
    pub fn push_record(&mut self, rec: EpochRecord) {
        if self.ring.len() >= self.capacity {
            // Never expected (the window covers the horizon); losing the oldest processed
            // record is harmless, an unprocessed one is counted.
            if self.processed == 0 {
                self.stats.records_dropped += 1;
            } else {
                self.processed -= 1;
            }
            self.pop_record();
        }
        self.rates
            .push_back((rec.raw.t, rec.corrected.f_b(), rec.corrected.w_ib_b()));
        self.ring.push_back(rec);
    }

    /// Adds an external measurement; it is rejected at once if invalid or older than the
    /// horizon.
    pub fn push_aid(&mut self, aid: Aid) {
        if !aid.is_valid() {
            self.stats.invalid += 1;
            return;
        }
        let t_f = self.filter_time();
        if aid.t() <= t_f {
            self.stats.too_old += 1;
            return;
        }
        let at = self.meas.partition_point(|m| m.t() <= aid.t());
        if self.meas.len() >= 256 {
            self.stats.too_old += 1;
            return;
        }
        self.meas.insert(at, aid);
    }

    /// Time up to which the filter has processed records.
    pub fn filter_time(&self) -> f64 {
        if self.processed == 0 {
            f64::NEG_INFINITY
        } else {
            self.ring[self.processed - 1].raw.t
        }
    }

    /// Processes every record that is at least `horizon_s` older than the newest one.
    pub fn run(&mut self) {
        let Some(newest) = self.ring.back().map(|r| r.raw.t) else {
            return;
        };
        self.advance_until(newest - self.cfg.horizon_s);
    }

    /// Processes every remaining record (end of a replay).
    pub fn finish(&mut self) {
        self.advance_until(f64::INFINITY);
    }

    fn advance_until(&mut self, t_target: f64) {
        while self.processed < self.ring.len() && self.ring[self.processed].raw.t <= t_target {
            let i = self.processed;
            self.process(i);
            self.processed += 1;
            while self.processed > self.keep_back {
                self.pop_record();
                self.processed -= 1;
            }
        }
    }

    /// Drops the oldest record.
    fn pop_record(&mut self) {
        self.ring.pop_front();
        self.rates.pop_front();
        self.popped += 1;
    }

    fn process(&mut self, i: usize) {
        let rec = self.ring[i];
        let prev = if i > 0 { Some(self.ring[i - 1]) } else { None };
        // The detector runs at the ZUPT rate (`interval_s`), in every phase: its window (1 s by
        // default, centred) is much longer than that, so levelling loses nothing by it.
        let q_nominal = rec.nav_valid.then_some(&rec.state.q_b_n);
        self.history.integrate(&rec.corrected, q_nominal);
        self.allan.add(&rec.corrected, self.stationary);
        if rec.raw.t - self.last_detect >= self.cfg.zupt.interval_s - 1e-9 {
            self.stationary = self.detect_stationary(i);
            self.last_detect = rec.raw.t;
            self.adapt_imu_noise();
        }
        match std::mem::replace(&mut self.phase, Phase::Placeholder) {
            Phase::Running(mut kf) => {
                self.step_running(&mut kf, i, &rec, prev.as_ref());
                self.phase = Phase::Running(kf);
            }
            other => {
                self.phase = other;
                self.step_aligning(i);
            }
        }
        self.emit_epoch(&rec);
    }

    fn next_correction_id(&mut self) -> u64 {
        let id = self.next_id;
        self.next_id += 1;
        id
    }

    fn issue(&mut self, kind: CorrectionKind) -> u64 {
        let id = self.next_correction_id();
        let newest = self.ring.back().map_or(0.0, |r| r.raw.t);
        self.corrections.push(Correction {
            id,
            apply_at: newest + self.cfg.apply_delay_s,
            kind,
        });
        if matches!(kind, CorrectionKind::Reset { .. }) {
            self.stats.resets += 1;
        } else {
            self.stats.corrections += 1;
        }
        id
    }

    /// Carries an error vector valid at record `i` to the newest record, with transition
    /// matrices over steps of [`CARRY_STEP_S`] on a grid of record numbers, each linearised
    /// at its grid record. The carry need only be first-order right: what it misses comes
    /// back as the residual of the correction and is issued with the next one. The grid is
    /// fixed, so consecutive issues (a few per step) share its `F`s, computed once each and
    /// kept in `carry_f`.
    fn carry_to_newest(&mut self, i: usize, v: &SVector<f64, N>) -> SVector<f64, N> {
        let chunk = ((CARRY_STEP_S / self.cfg.imu_dt).round() as u64).max(1);
        let newest = self.ring.len().saturating_sub(1);
        let mut out = *v;
        let mut k = i;
        let first = self.popped + i as u64;
        while self
            .carry_f
            .front()
            .is_some_and(|e| e.0 < first - first % chunk)
        {
            self.carry_f.pop_front();
        }
        while k < newest {
            let n = self.popped + k as u64;
            let g = n - n % chunk;
            let end = ((g + chunk - self.popped) as usize).min(newest);
            let dt = self.ring[end].raw.t - self.ring[k].raw.t;
            let cached = self.carry_f.iter().position(|e| e.0 == g);
            let idx = match cached {
                Some(idx) => idx,
                None => {
                    // The grid record, or (gone from the ring) the step's first one.
                    let at = g.checked_sub(self.popped).map_or(k, |x| x as usize);
                    let f = self.model.f(&kf::linearization(&self.ring[at]));
                    if self.carry_f.back().is_some_and(|e| e.0 > g) {
                        self.carry_f.clear();
                    }
                    self.carry_f.push_back((g, f));
                    self.carry_f.len() - 1
                }
            };
            // `Phi v = v + F v dt + F (F v) dt^2 / 2`, the second-order transition applied to
            // the vector without forming `Phi` (two products with `F` instead of `F^2`).
            let f = &self.carry_f[idx].1;
            let fv = mat_vec(f, &out);
            out += fv * dt + mat_vec(f, &fv) * (0.5 * dt * dt);
            k = end;
        }
        out
    }

    fn emit_epoch(&mut self, rec: &EpochRecord) {
        if let Some(states) = self.states.as_mut() {
            if rec.nav_valid {
                states.push(match &self.phase {
                    Phase::Running(kf) => kf.estimate(rec).0,
                    _ => rec.state,
                });
            }
            return;
        }
        if self.epochs.is_none() {
            return;
        }
        let status = self.status(rec.raw.t);
        let epoch = match &self.phase {
            Phase::Running(kf) => kf.epoch(rec, status),
            _ => FilteredEpoch {
                t: rec.raw.t,
                state: rec.state,
                sensors: rec.sensors,
                p_nav: SMatrix::from_diagonal_element(f64::NAN),
                sigma_sensors: [f64::NAN; 12],
                observability: [f64::NAN; 21],
                status,
                nav_valid: rec.nav_valid,
                aligning: self.aligning_estimate(rec),
            },
        };
        if let Some(epochs) = self.epochs.as_mut() {
            epochs.push(epoch);
        }
    }

    fn status(&self, t: f64) -> Status {
        let (aided, coasting_s) = match &self.phase {
            Phase::Running(kf) => {
                let c = t - kf.last_gnss_accept;
                (c <= 2.0, c)
            }
            _ => (false, f64::INFINITY),
        };
        Status {
            phase: self.phase.kind(),
            aided,
            coasting_s,
            stationary: self.stationary,
            rejected_total: self.stats.rejected_total(),
            align: self.align_status(),
            noise: self.noise_scale(),
        }
    }

    /// The noise in use against the configured.
    pub fn noise_scale(&self) -> NoiseScale {
        let ratio = |used: f64, cfg: f64| if cfg > 0.0 { used / cfg } else { 1.0 };
        NoiseScale {
            gyro: ratio(self.model.imu.gyro.white, self.cfg.imu.gyro.white),
            accel: ratio(self.model.imu.accel.white, self.cfg.imu.accel.white),
            gnss_pos: self.gnss_scale.0,
            gnss_vel: self.gnss_scale.1,
        }
    }

    /// Takes the IMU white noise measured at rest into the filter's model (never below the
    /// configured densities).
    ///
    /// The online factor from the innovations multiplies both.
    fn adapt_imu_noise(&mut self) {
        if !self.cfg.adaptive_noise {
            return;
        }
        let (mut g, mut a) = (self.cfg.imu.gyro.white, self.cfg.imu.accel.white);
        if let Some((n_w, n_f)) = self.allan.densities() {
            g = noise::density_in_use(g, &n_w);
            a = noise::density_in_use(a, &n_f);
        }
        let k = self.innovation.factor().sqrt();
        self.model.imu.gyro.white = g * k;
        self.model.imu.accel.white = a * k;
    }

    /// Notes a GNSS fix taken in (every phase).
    fn take_fix(&mut self, fix: crate::gnss::GnssFix) {
        self.last_fix = Some(fix);
        self.history.push(fix);
    }
}

impl<const N: usize> KfState<N> {
    /// The estimate at `rec`: its nominal state corrected by every error known, and the
    /// sensor-error part of those errors.
    fn estimate(
        &self,
        rec: &EpochRecord,
    ) -> (
        crate::mech::NavState,
        crate::filter::sensors::SensorEstimates,
    ) {
        let (nav, sensors) = super::records::split_error(&(self.dx + self.pending()));
        (rec.state.corrected(&nav), sensors)
    }

    fn epoch(&self, rec: &EpochRecord, status: Status) -> FilteredEpoch {
        let (state, sensors) = self.estimate(rec);
        let mut est = rec.sensors;
        est.b_a += sensors.b_a;
        est.b_g += sensors.b_g;
        est.s_a += sensors.s_a;
        est.s_g += sensors.s_g;
        let mut sigma_sensors = [0.0; 12];
        for (k, s) in sigma_sensors.iter_mut().enumerate().take(N - 9) {
            *s = self.p[(9 + k, 9 + k)].max(0.0).sqrt();
        }
        FilteredEpoch {
            t: rec.raw.t,
            state,
            sensors: est,
            p_nav: self.p.fixed_view::<9, 9>(0, 0).into(),
            sigma_sensors,
            observability: self.observability(),
            status,
            nav_valid: rec.nav_valid,
            aligning: AligningEstimate::NONE,
        }
    }
}
