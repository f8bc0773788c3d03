//! The running filter's step over one record: external measurements at their own times, the
//! covariance propagation, the filter-generated constraints (ZUPT, ZARU, NHC) and the issue of
//! the correction.

use nalgebra::SMatrix;

use super::Aiding;
use super::kf::KfState;
use crate::errstate::layout::{POS, VEL};
use crate::filter::records::interpolate;
use crate::filter::records::{CorrectionKind, EpochRecord, split_error};
use crate::filter::update::UpdateOutcome;
use crate::gnss::GnssFix;
use crate::measurements::stationary::window_stats;
use crate::measurements::{Aid, Prior, altitude, gnss, heading, nhc, zero_motion};

/// Largest GNSS jump the covariance is inflated for (m).
const MAX_JUMP_M: f64 = 1e6;

/// Largest velocity residual a forced ZUPT inflates the covariance for (m/s).
const MAX_ZUPT_RESIDUAL_MPS: f64 = 1e3;

/// Time after which ZUPTs refused at rest are forced through (s).
const ZUPT_RECOVER_S: f64 = 1.0;

/// Sigma factor above which a kept GNSS position still counts towards a jump.
const SUSPECT_SIGMA_FACTOR: f64 = 3.0;

/// Time a GNSS jump must be held by consecutive rejected fixes before it is followed (s).
const REACQUIRE_HOLD_S: f64 = 3.0;

/// Horizontal GNSS speed below which the vehicle is taken to stand still (m/s), when the
/// speed is known to better than a third of `zupt.max_gnss_speed_mps`.
const STILL_SPEED_MPS: f64 = 0.1;

/// The GNSS's verdict on the motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum GnssMotion {
    /// No recent fix, or its speed is not known well enough.
    Unknown,
    /// Standing still.
    Still,
    /// Moving.
    Moving,
}

/// The time a constraint fused at `t` counts as fused at: the one it was due at,
/// `last + interval`, when `t` is within an interval of it (fused on the covariance grid near
/// its due time), else `t` (the schedule starts again after a pause).
pub(super) fn on_schedule(last: f64, interval: f64, t: f64) -> f64 {
    let due = last + interval;
    if (t - due).abs() < interval { due } else { t }
}

impl<const N: usize> Aiding<N> {
    /// What the GNSS says of the motion at `t`: from the latest fix if it is at most 1.5 s
    /// old, by its velocity or, without one, by its displacement over at least a second.
    fn gnss_motion(&self, t: f64) -> GnssMotion {
        let Some(fix) = self.last_fix.filter(|f| t - f.t <= 1.5) else {
            return GnssMotion::Unknown;
        };
        let still_below = self.cfg.zupt.max_gnss_speed_mps.min(STILL_SPEED_MPS);
        let (speed, sigma) = match fix.vel {
            Some(v) => (v.v_n.xy().norm(), v.sigma_v_n.xy().norm()),
            None => match self.history.motion(1.0) {
                Some(m) => (m.speed(), m.sigma_v_n.xy().norm()),
                None => return GnssMotion::Unknown,
            },
        };
        if speed > self.cfg.zupt.max_gnss_speed_mps.max(3.0 * sigma) {
            GnssMotion::Moving
        } else if speed <= still_below && 3.0 * sigma <= self.cfg.zupt.max_gnss_speed_mps {
            GnssMotion::Still
        } else {
            GnssMotion::Unknown
        }
    }

    /// The stationary detector over the window centred on record `i`.
    ///
    /// The IMU statistic is normalised by what the vehicle's IMU does when GNSS shows it still
    /// ([`RestLevel`], learnt from those windows; the datasheet noise until then), so that an
    /// idling engine is not taken for motion. GNSS decides when it can: moving is never
    /// stationary; still is stationary unless the IMU (once its rest level is known) shows
    /// motion. Without a recent fix the IMU decides alone.
    pub(super) fn detect_stationary(&mut self, i: usize) -> bool {
        let t = self.ring[i].raw.t;
        let half = 0.5 * self.cfg.zupt.window_s;
        // Records are in time order: the window is a contiguous range around `i`.
        let reach = (half / self.cfg.imu_dt).ceil() as usize + 1;
        let lo = i.saturating_sub(reach);
        let hi = (i + reach + 1).min(self.ring.len());
        let window = self
            .rates
            .range(lo..hi)
            .filter(move |r| (r.0 - t).abs() <= half)
            .map(|r| (r.1, r.2));
        let det = self.cfg.zupt.detector;
        let stats = window_stats(window, &det);
        self.window_w_mean = stats.w_mean;
        let min_n = (0.5 * self.cfg.zupt.window_s / self.cfg.imu_dt) as usize;
        if stats.n < min_n.max(2) {
            return false;
        }
        let gnss = self.gnss_motion(t);
        if gnss == GnssMotion::Still {
            self.rest.learn(&stats);
        }
        let imu_still = self.rest.statistic(&stats, &det) <= det.threshold;
        match gnss {
            GnssMotion::Moving => false,
            GnssMotion::Still => imu_still || self.rest.level().is_none(),
            GnssMotion::Unknown => imu_still,
        }
    }

    pub(super) fn step_running(
        &mut self,
        kf: &mut KfState<N>,
        i: usize,
        rec: &EpochRecord,
        prev: Option<&EpochRecord>,
    ) {
        // 1. External measurements up to this epoch, each at its own time.
        while self.meas.front().is_some_and(|m| m.t() <= rec.raw.t) {
            let Some(m) = self.meas.pop_front() else {
                break;
            };
            if m.t() < kf.t_x {
                self.stats.too_old += 1;
                continue;
            }
            kf.propagate_to(m.t(), rec, &self.model, &mut self.prop);
            let prior = Prior {
                state: interpolate(prev, rec, m.t()),
                w_ib_b: rec.corrected.w_ib_b(),
            };
            self.fuse_aid(kf, &m, &prior);
        }
        // 2. The covariance every `cov_decimation` records (and at each measurement's time,
        //    above); the constraints generated from the records are fused on that grid, at the
        //    grid record nearest to when they fall due. Between two propagations, a record
        //    that shows a correction applied, or follows an update, carries only the error
        //    vectors to its time (the booking and the issue need them there).
        kf.since_prop += 1;
        let applied_new = rec.applied > kf.last_applied;
        let grid = kf.since_prop >= self.cfg.cov_decimation;
        let early = self.grid_half_step();
        let t = rec.raw.t;
        let zupt_due =
            grid && self.stationary && t - kf.last_zupt >= self.cfg.zupt.interval_s - early;
        let nhc_due =
            grid && self.cfg.nhc.enabled && t - kf.last_nhc >= self.cfg.nhc.interval_s - early;
        let height_due = grid
            && self
                .cfg
                .known_height
                .is_some_and(|k| t - kf.last_height >= k.interval_s - early);
        if grid {
            kf.propagate_to(t, rec, &self.model, &mut self.prop);
        } else if applied_new || kf.updated {
            kf.advance_vectors(t, rec, &self.model, &mut self.prop);
        }
        // 3. Corrections the nominal applied at this epoch.
        if applied_new {
            kf.book_applied(rec.applied);
        }
        // 4. Constraints generated from the record.
        let prior = Prior {
            state: rec.state,
            w_ib_b: rec.corrected.w_ib_b(),
        };
        let speed = (rec.state.v_n + kf.dx.fixed_rows::<3>(VEL)).norm();
        if zupt_due {
            self.zero_motion_updates(kf, rec);
        }
        if nhc_due && !self.stationary && speed >= self.cfg.nhc.min_speed_mps {
            let gate = self.gates.dof2;
            let out = kf.fuse(
                &nhc::nhc(&prior, &self.cfg.c_b_v, self.cfg.nhc.sigma_mps),
                gate,
            );
            self.stats.nhc.count(&out);
            kf.last_nhc = on_schedule(kf.last_nhc, self.cfg.nhc.interval_s, t);
        }
        if let (true, Some(k)) = (height_due, self.cfg.known_height) {
            let gate = self.gates.scalar;
            let out = kf.fuse(&altitude::altitude(&prior, k.h_m, k.sigma_m), gate);
            self.stats.altitude.count(&out);
            kf.last_height = on_schedule(kf.last_height, k.interval_s, t);
        }
        // 5. Issue what was learnt, carried to the newest record.
        self.issue_learnt(kf, i);
    }

    /// Half the covariance grid's step (s): a constraint due within it of a grid record is
    /// fused there, and its schedule kept ([`on_schedule`]), so that on average it runs at
    /// its configured interval.
    pub(super) fn grid_half_step(&self) -> f64 {
        0.5 * self.cfg.cov_decimation as f64 * self.cfg.imu_dt
    }

    /// ZUPT and ZARU at record `rec` (the detector calls the vehicle still and they are due),
    /// when enabled and the estimated speed is below `zupt.max_speed_mps`.
    pub(super) fn zero_motion_updates(&mut self, kf: &mut KfState<N>, rec: &EpochRecord) {
        let prior = Prior {
            state: rec.state,
            w_ib_b: rec.corrected.w_ib_b(),
        };
        let speed = (rec.state.v_n + kf.dx.fixed_rows::<3>(VEL)).norm();
        if !self.cfg.zupt.enabled || speed > self.cfg.zupt.max_speed_mps {
            return;
        }
        let gate = self.gates.dof3;
        let inn = zero_motion::zupt(&prior, self.cfg.zupt.sigma_mps);
        let mut out = kf.fuse(&inn, gate);
        // A ZUPT the gate keeps refusing while the detector (independently of the filter)
        // calls the vehicle still means the velocity estimate is wrong, not the rest:
        // after `ZUPT_RECOVER_S` of refusals the velocity covariance takes the residual
        // and the update is applied, as GNSS re-acquires after a jump.
        if matches!(out, UpdateOutcome::Rejected { .. }) {
            if kf.zupt_rejects_in_row == 0 {
                kf.zupt_first_reject = rec.raw.t;
            }
            kf.zupt_rejects_in_row += 1;
            if rec.raw.t - kf.zupt_first_reject >= ZUPT_RECOVER_S {
                let r = kf.residual_of(&inn);
                for k in 0..3 {
                    let v = r[k].clamp(-MAX_ZUPT_RESIDUAL_MPS, MAX_ZUPT_RESIDUAL_MPS);
                    kf.p[(VEL + k, VEL + k)] += v * v;
                }
                out = kf.fuse(&inn, f64::INFINITY);
                self.stats.reacquisitions += 1;
                kf.zupt_rejects_in_row = 0;
            }
        } else {
            kf.zupt_rejects_in_row = 0;
        }
        self.stats.zupt.count(&out);
        if self.cfg.zupt.zaru {
            let w = self.window_w_mean;
            // The rate noise measured at rest scales the ZARU sigma as it does the ARW.
            let sigma = self.cfg.zupt.zaru_sigma_rps * self.noise_scale().gyro;
            let out = kf.fuse(&zero_motion::zaru(&prior, &w, sigma), gate);
            self.stats.zaru.count(&out);
        }
        kf.last_zupt = on_schedule(kf.last_zupt, self.cfg.zupt.interval_s, rec.raw.t);
    }

    /// Issues what the updates at record `i` learnt, carried to the newest record, and books
    /// it as in flight.
    pub(super) fn issue_learnt(&mut self, kf: &mut KfState<N>, i: usize) {
        if !kf.updated {
            return;
        }
        let total = kf.to_issue();
        let sent = self.carry_to_newest(i, &total);
        let (nav, sensors) = split_error(&sent);
        let id = self.issue(CorrectionKind::Delta { nav, sensors });
        kf.issued(id, total, sent);
    }

    /// The fix with the sigmas the filter uses: scaled by `sigma_scale`, then raised to
    /// `min_sigma_pos_m` (`min_sigma_vel_mps`) and, for positions, to the floor of the fix's
    /// quality class ([`crate::gnss::FixQuality::min_sigma_pos_m`]), so that an overconfident
    /// float or single fix is down-weighted by the robust weights rather than rejected.
    fn scaled_fix(&self, fix: &GnssFix) -> GnssFix {
        let g = &self.cfg.gnss;
        let mut f = *fix;
        let floor = g.min_sigma_pos_m.max(fix.quality.min_sigma_pos_m());
        f.sigma_pos_n = (fix.sigma_pos_n * g.sigma_scale).map(|s| s.max(floor));
        if let Some(v) = f.vel.as_mut() {
            v.sigma_v_n = (v.sigma_v_n * g.sigma_scale).map(|s| s.max(g.min_sigma_vel_mps));
        }
        f
    }

    fn fuse_aid(&mut self, kf: &mut KfState<N>, m: &Aid, prior: &Prior) {
        match m {
            Aid::Gnss(raw) => {
                let fix = self.scaled_fix(raw);
                let lever = self.cfg.gnss.lever_arm_b;
                if self.cfg.gnss.position {
                    let mut inn = gnss::position::<N>(prior, &fix, &lever);
                    let nis_raw = kf.nis(&inn);
                    let w = self.robust.weigh(kf, &mut inn);
                    if let (true, Some(nis)) = (w.is_finite(), nis_raw) {
                        self.innovation.update(nis.min(self.robust.k1_squared()), 3);
                        self.adapt_imu_noise();
                    }
                    self.gnss_scale.0 = w;
                    // A jump is followed once consistent fixes have held it for
                    // `REACQUIRE_HOLD_S` (and `reacquire_after` of them came in): fixes
                    // rejected, or kept with their sigma raised more than
                    // `SUSPECT_SIGMA_FACTOR` times, in a row.
                    let suspect = w > SUSPECT_SIGMA_FACTOR;
                    if suspect {
                        if kf.gnss_rejects_in_row == 0 {
                            kf.gnss_first_reject = fix.t;
                        }
                        kf.gnss_rejects_in_row += 1;
                    }
                    let held = suspect
                        && fix.t - kf.gnss_first_reject >= REACQUIRE_HOLD_S
                        && kf.gnss_rejects_in_row >= self.cfg.gnss.reacquire_after;
                    let out = if held {
                        let raw_inn = gnss::position::<N>(prior, &fix, &lever);
                        self.inflate_for(kf, &raw_inn, fix.t);
                        self.stats.reacquisitions += 1;
                        kf.fuse(&raw_inn, f64::INFINITY)
                    } else if w.is_infinite() {
                        UpdateOutcome::Rejected {
                            nis: nis_raw.unwrap_or(f64::INFINITY),
                        }
                    } else {
                        kf.fuse(&inn, f64::INFINITY)
                    };
                    if let UpdateOutcome::Accepted { .. } = out {
                        if !suspect {
                            kf.gnss_rejects_in_row = 0;
                        }
                        kf.last_gnss_accept = fix.t;
                    }
                    self.stats.gnss_pos.count(&out);
                    self.stats.gnss_pos_by_quality[raw.quality.index()].count(&out);
                }
                if self.cfg.gnss.velocity {
                    if let Some(mut inn) = gnss::velocity::<N>(prior, &fix, &lever) {
                        let nis_raw = kf.nis(&inn);
                        let w = self.robust.weigh(kf, &mut inn);
                        if let (true, Some(nis)) = (w.is_finite(), nis_raw) {
                            self.innovation.update(nis.min(self.robust.k1_squared()), 3);
                            self.adapt_imu_noise();
                        }
                        self.gnss_scale.1 = w;
                        let out = if w.is_infinite() {
                            UpdateOutcome::Rejected {
                                nis: kf.nis(&inn).unwrap_or(f64::INFINITY),
                            }
                        } else {
                            kf.fuse(&inn, f64::INFINITY)
                        };
                        self.stats.gnss_vel.count(&out);
                    }
                }
                self.take_fix(*raw);
            }
            Aid::Altitude { h_m, sigma_m, .. } => {
                let inn = altitude::altitude::<N>(prior, *h_m, *sigma_m);
                let out = kf.fuse(&inn, self.gates.scalar);
                self.stats.altitude.count(&out);
            }
            Aid::Heading {
                yaw_rad, sigma_rad, ..
            } => {
                let inn = heading::heading::<N>(prior, *yaw_rad, *sigma_rad);
                let out = kf.fuse(&inn, self.gates.scalar);
                self.stats.heading.count(&out);
            }
        }
    }

    /// Inflates the position (and velocity) covariance so that a position innovation that the
    /// gate keeps rejecting becomes acceptable: `P_pos += diag(r^2)` and
    /// `P_vel += diag((r / t_coast)^2)`, with `r` the residual and `t_coast` the time since the
    /// last accepted fix (at least 1 s).
    fn inflate_for(
        &self,
        kf: &mut KfState<N>,
        inn: &crate::filter::update::Innovation<3, N>,
        t: f64,
    ) {
        // A jump beyond `MAX_JUMP_M` is no position to follow (and its square must stay finite).
        let r = kf
            .residual_of(inn)
            .map(|x| x.clamp(-MAX_JUMP_M, MAX_JUMP_M));
        let coast = (t - kf.last_gnss_accept).clamp(1.0, 1e6);
        let mut add = SMatrix::<f64, N, N>::zeros();
        for k in 0..3 {
            add[(POS + k, POS + k)] = r[k] * r[k];
            add[(VEL + k, VEL + k)] = (r[k] / coast).powi(2);
        }
        kf.p += add;
        kf.gnss_rejects_in_row = 0;
    }
}
