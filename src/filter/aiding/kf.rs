//! The running Kalman filter's state and its elementary operations.

use std::collections::VecDeque;

use nalgebra::{SMatrix, SVector};

use crate::errstate::propagate::mat_vec;
use crate::errstate::{CovPropagator, ErrorModel, Linearization};
use crate::filter::records::EpochRecord;
use crate::filter::update::{Innovation, UpdateOutcome, kalman_update};

/// A correction sent to the nominal navigator and not yet seen applied.
#[derive(Debug, Clone, Copy)]
pub(super) struct Inflight<const N: usize> {
    pub id: u64,
    /// Its value propagated to the filter time.
    pub value: SVector<f64, N>,
    /// The value sent (valid at the epoch it is applied).
    pub sent: SVector<f64, N>,
}

/// Degree of observability of every state over consecutive windows (Farrell section 11.8):
/// a copy of the covariance is propagated from the start of the window with the same
/// transition and noise but no measurements; at the window's end the degree of state `i` is
/// `1 - P_ii / P_free_ii`, the share of the variance accumulated without measurements that the
/// measurements removed (0: nothing learnt about it, 1: fully determined).
#[derive(Debug, Clone)]
pub(super) struct ObsWindow<const N: usize> {
    pub p_free: SMatrix<f64, N, N>,
    pub t0: f64,
    pub window_s: f64,
    /// Degrees of the last complete window (`NaN` before the first).
    pub degree: [f64; 21],
}

impl<const N: usize> ObsWindow<N> {
    fn close(&mut self, p: &SMatrix<f64, N, N>, t: f64) {
        for i in 0..N {
            let free = self.p_free[(i, i)];
            self.degree[i] = if free > 0.0 {
                (1.0 - p[(i, i)] / free).clamp(0.0, 1.0)
            } else {
                f64::NAN
            };
        }
        self.p_free = *p;
        self.t0 = t;
    }
}

/// The Kalman filter proper: covariance, error estimate and correction bookkeeping.
#[derive(Debug, Clone)]
pub(super) struct KfState<const N: usize> {
    pub p: SMatrix<f64, N, N>,
    /// Error estimate not yet issued (truth minus nominal-with-pending).
    pub dx: SVector<f64, N>,
    /// Applied corrections' value minus what was sent, not yet issued.
    residual: SVector<f64, N>,
    inflight: VecDeque<Inflight<N>>,
    /// `residual` plus every in-flight value ([`Self::pending`]), summed again whenever one
    /// of them changes (rarely: at a propagation, a booking or an issue) rather than at every
    /// epoch that asks for it.
    pending_sum: SVector<f64, N>,
    /// Time of `p`.
    pub t_p: f64,
    /// Time of `dx`, `residual` and `inflight`: at `t_p`, or later when they were carried
    /// ahead of the covariance ([`Self::advance_vectors`]).
    pub t_x: f64,
    /// The transition from `t_p` to `t_x` while the vectors are ahead (`ahead`).
    phi_ahead: SMatrix<f64, N, N>,
    ahead: bool,
    /// Records since the last covariance propagation.
    pub since_prop: usize,
    /// Last correction id seen applied in a record.
    pub last_applied: u64,
    pub last_gnss_accept: f64,
    pub gnss_rejects_in_row: u32,
    /// Time of the first of the current run of rejected GNSS positions.
    pub gnss_first_reject: f64,
    /// ZUPTs refused in a row, and the time of the first.
    pub zupt_rejects_in_row: u32,
    pub zupt_first_reject: f64,
    pub last_zupt: f64,
    pub last_nhc: f64,
    pub last_height: f64,
    /// An update happened since the last correction was issued.
    pub updated: bool,
    /// The forward-pass log for the smoother, when smoothing.
    pub log: Option<Box<crate::filter::smoother::SmootherLog<N>>>,
    /// The observability measurement, when on.
    pub obs: Option<Box<ObsWindow<N>>>,
}

/// The linearisation point of a record: its nominal state and corrected IMU output.
pub(super) fn linearization(r: &EpochRecord) -> Linearization {
    Linearization::new(&r.state, r.corrected.f_b(), r.corrected.w_ib_b())
}

impl<const N: usize> KfState<N> {
    pub fn new(p0: SMatrix<f64, N, N>, t: f64, applied: u64) -> Self {
        Self {
            p: p0,
            dx: SVector::zeros(),
            residual: SVector::zeros(),
            inflight: VecDeque::with_capacity(64),
            pending_sum: SVector::zeros(),
            t_p: t,
            t_x: t,
            phi_ahead: SMatrix::identity(),
            ahead: false,
            since_prop: 0,
            last_applied: applied,
            last_gnss_accept: f64::NEG_INFINITY,
            gnss_rejects_in_row: 0,
            gnss_first_reject: f64::NAN,
            zupt_rejects_in_row: 0,
            zupt_first_reject: f64::NAN,
            last_zupt: f64::NEG_INFINITY,
            last_nhc: f64::NEG_INFINITY,
            last_height: f64::NEG_INFINITY,
            updated: false,
            log: None,
            obs: None,
        }
    }

    /// Starts measuring observability over windows of `window_s` (0: off).
    pub fn with_observability(mut self, window_s: f64) -> Self {
        if window_s > 0.0 {
            self.obs = Some(Box::new(ObsWindow {
                p_free: self.p,
                t0: self.t_p,
                window_s,
                degree: [f64::NAN; 21],
            }));
        }
        self
    }

    /// Degrees of observability of the last complete window.
    pub fn observability(&self) -> [f64; 21] {
        self.obs.as_ref().map_or([f64::NAN; 21], |o| o.degree)
    }

    /// Corrections known to the filter but not (yet) in the nominal state.
    pub fn pending(&self) -> SVector<f64, N> {
        self.pending_sum
    }

    fn refresh_pending(&mut self) {
        self.pending_sum = self
            .inflight
            .iter()
            .fold(self.residual, |acc, c| acc + c.value);
    }

    /// What is to be issued: the error estimate plus the residual of applied corrections.
    pub fn to_issue(&self) -> SVector<f64, N> {
        self.dx + self.residual
    }

    /// Books `value` (from [`Self::to_issue`]) as issued under `id`, sent as `sent` (its
    /// value carried to the epoch it is applied at), and starts the next estimate from zero.
    pub fn issued(&mut self, id: u64, value: SVector<f64, N>, sent: SVector<f64, N>) {
        self.inflight.push_back(Inflight { id, value, sent });
        self.dx.fill(0.0);
        self.residual.fill(0.0);
        self.updated = false;
        self.refresh_pending();
    }

    fn carry_vectors(&mut self, phi: &SMatrix<f64, N, N>) {
        self.dx = mat_vec(phi, &self.dx);
        self.residual = mat_vec(phi, &self.residual);
        for c in self.inflight.iter_mut() {
            c.value = mat_vec(phi, &c.value);
        }
        self.refresh_pending();
    }

    /// Carries the error vectors (not the covariance) from `t_x` to `t`, linearised at `lin`:
    /// what booking an applied correction or issuing one needs between two propagations of
    /// the covariance. The transition is kept, and the next [`Self::propagate_to`] carries the
    /// covariance over the whole interval with the product of the transitions.
    pub fn advance_vectors(
        &mut self,
        t: f64,
        lin: &EpochRecord,
        model: &ErrorModel<N>,
        prop: &mut CovPropagator<N>,
    ) {
        let dt = t - self.t_x;
        if dt <= 0.0 {
            return;
        }
        prop.transition(&model.f(&linearization(lin)), dt);
        let phi = *prop.phi();
        self.carry_vectors(&phi);
        self.phi_ahead = if self.ahead {
            phi * self.phi_ahead
        } else {
            phi
        };
        self.ahead = true;
        self.t_x = t;
    }

    /// Propagates the covariance from `t_p`, and every carried vector from `t_x`, to `t`,
    /// linearised at `lin` (the noise over the whole interval from `lin`; the transition over
    /// a part the vectors already took is the one they took).
    pub fn propagate_to(
        &mut self,
        t: f64,
        lin: &EpochRecord,
        model: &ErrorModel<N>,
        prop: &mut CovPropagator<N>,
    ) {
        let dt = t - self.t_p;
        if dt <= 0.0 {
            return;
        }
        let l = linearization(lin);
        let f = model.f(&l);
        let qc = model.qc(&l);
        let step = t - self.t_x;
        if step > 0.0 {
            prop.transition(&f, step);
            let phi = *prop.phi();
            self.carry_vectors(&phi);
        }
        if self.ahead {
            let total = if step > 0.0 {
                prop.phi() * self.phi_ahead
            } else {
                self.phi_ahead
            };
            prop.set_phi(&total);
            self.ahead = false;
        }
        prop.propagate_with_last_phi(&mut self.p, &qc, dt);
        if let Some(obs) = self.obs.as_mut() {
            prop.propagate_with_last_phi(&mut obs.p_free, &qc, dt);
            if t - obs.t0 >= obs.window_s {
                obs.close(&self.p, t);
            }
        }
        if let Some(log) = self.log.as_mut() {
            log.propagated(prop.phi());
        }
        self.t_p = t;
        self.t_x = t;
        self.since_prop = 0;
    }

    /// A measurement update against the nominal-with-pending estimate.
    pub fn fuse<const M: usize>(&mut self, inn: &Innovation<M, N>, gate: f64) -> UpdateOutcome {
        let pend = self.pending();
        let mut work = self.dx + pend;
        let p_before = self.log.as_ref().map(|_| self.p);
        let out = kalman_update(&mut self.p, &mut work, inn, gate);
        if let UpdateOutcome::Accepted { .. } = out {
            let new_dx = work - pend;
            if let (Some(log), Some(pb)) = (self.log.as_mut(), p_before) {
                log.updated(self.t_p, &pb, &self.p, &(new_dx - self.dx));
            }
            self.dx = new_dx;
            self.updated = true;
        }
        out
    }

    /// The normalised innovation squared of `inn` against the current estimate, without
    /// updating (`None` when `S` is singular or a value is not finite).
    pub fn nis<const M: usize>(&self, inn: &Innovation<M, N>) -> Option<f64> {
        let r = self.residual_of(inn);
        let s = inn.h * self.p * inn.h.transpose() + inn.r;
        let nis = (r.transpose() * s.try_inverse()? * r)[(0, 0)];
        (nis.is_finite() && nis >= 0.0).then_some(nis)
    }

    /// The part of `inn.y` not explained by the current estimate (for covariance inflation).
    pub fn residual_of<const M: usize>(&self, inn: &Innovation<M, N>) -> SVector<f64, M> {
        inn.y - inn.h * (self.dx + self.pending())
    }

    /// Moves corrections applied up to id `applied` from in-flight to the residual.
    pub fn book_applied(&mut self, applied: u64) {
        while let Some(c) = self.inflight.front() {
            if c.id > applied {
                break;
            }
            self.residual += c.value - c.sent;
            self.inflight.pop_front();
        }
        self.refresh_pending();
        self.last_applied = applied;
    }
}
