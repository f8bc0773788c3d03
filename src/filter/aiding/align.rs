//! Start-up: from raw IMU data and GNSS fixes to a running filter (Farrell section 11.6).
//!
//! - **Given state**: reset to it at once.
//! - **Static**: while the detector reports rest, average the specific force and the rate.
//!   After `level_time_s`, level; if the gyros can gyrocompass (predicted sigma below the limit),
//!   or a heading is fixed or measured, start the filter at rest (ZUPT and ZARU then refine
//!   the alignment). Otherwise keep averaging until the vehicle moves, start the nominal
//!   navigator levelled, and wait for the GNSS course.
//! - **Heading from the course**: at the first fix faster than `min_course_speed_mps`, the yaw
//!   of the nominal attitude at the fix time is replaced by the course (minus the mounting yaw),
//!   position and velocity by the fix, and the filter starts with the course's uncertainty.
//! - **Moving start**: if the vehicle never rests, two consecutive fast fixes give the course
//!   and the acceleration; roll and pitch follow from the mean specific force and the
//!   acceleration with the course as yaw.
//!
//! Each start is a [`CorrectionKind::Reset`] at the reference time; the filter proper begins
//! at the first record in which the nominal navigator shows it applied.

use nalgebra::{Matrix3, SMatrix, UnitQuaternion, Vector3};

use super::Aiding;
use super::PhaseKind;
use super::internal::interpolate;
use super::kf::KfState;
use crate::align::{
    gyrocompass, gyrocompass_sigma, level, level_sigma, level_with_known_force_and_yaw,
};
use crate::attitude::Euler;
use crate::earth::{earth_rate_n, gravity_n, normal_gravity};
use crate::errstate::layout::{ATT, BA, BG, POS, VEL};
use crate::filter::config::{AidingConfig, HeadingSource};
use crate::filter::records::{CorrectionKind, EpochRecord};
use crate::filter::sensors::SensorEstimates;
use crate::gnss::GnssFix;
use crate::measurements::Aid;
use crate::mech::{NavError, NavState};

/// Time between the two fixes of a moving start (s).
const MOVING_START_SPAN_S: f64 = 1.0;

/// Static and moving-start accumulators.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Level {
    sum_f: Vector3<f64>,
    sum_w: Vector3<f64>,
    n: usize,
    time: f64,
    /// The previous fix and the specific force summed since it (moving start).
    fix_prev: Option<GnssFix>,
    sum_f_fix: Vector3<f64>,
    n_fix: usize,
    heading: Option<(f64, f64)>,
}

/// What follows a reset once the nominal has applied it.
#[derive(Debug)]
pub(super) enum Next<const N: usize> {
    Run(Box<KfState<N>>),
    AwaitHeading { tilt_noise: f64 },
}

/// Life cycle of the aiding filter.
#[derive(Debug)]
pub(super) enum Phase<const N: usize> {
    /// Only while a step has taken the phase out.
    Placeholder,
    Levelling(Box<Level>),
    AwaitingHeading {
        tilt_noise: f64,
    },
    Resetting {
        id: u64,
        next: Next<N>,
    },
    Running(Box<KfState<N>>),
}

impl<const N: usize> Phase<N> {
    pub fn start(_cfg: &AidingConfig) -> Self {
        Phase::Levelling(Box::default())
    }

    pub fn kind(&self) -> PhaseKind {
        match self {
            Phase::Levelling(_) | Phase::Placeholder => PhaseKind::Levelling,
            Phase::AwaitingHeading { .. } => PhaseKind::AwaitingHeading,
            Phase::Resetting { .. } => PhaseKind::Resetting,
            Phase::Running(_) => PhaseKind::Running,
        }
    }
}

/// Yaw of the vehicle's forward axis in the body frame (the mounting yaw).
fn mounting_yaw(cfg: &AidingConfig) -> f64 {
    let u = cfg.c_b_v.row(0);
    u[1].atan2(u[0])
}

/// The IMU state under an antenna fix: position moved back by the lever arm, velocity less
/// the lever-arm rotation term.
fn state_from_fix(
    fix: &GnssFix,
    q_b_n: UnitQuaternion<f64>,
    w_ib_b: &Vector3<f64>,
    cfg: &AidingConfig,
) -> NavState {
    let c = q_b_n.to_rotation_matrix().into_inner();
    let l = cfg.gnss.lever_arm_b;
    let ant = NavState {
        t: fix.t,
        pos: fix.pos,
        v_n: fix.vel.map_or(Vector3::zeros(), |v| v.v_n),
        q_b_n,
    };
    let w_eb = w_ib_b - c.transpose() * earth_rate_n(fix.pos.lat);
    let mut s = ant.corrected(&NavError {
        dr_n: -(c * l),
        ..Default::default()
    });
    s.v_n -= c * w_eb.cross(&l);
    s
}

impl<const N: usize> Aiding<N> {
    /// The initial covariance: navigation sigmas (position, velocity per axis; attitude about
    /// north, east, down) and the sensor states from the datasheet.
    fn p0(&self, pos: Vector3<f64>, vel: Vector3<f64>, att: Vector3<f64>) -> SMatrix<f64, N, N> {
        let mut p = self.model.sensor_p0();
        for k in 0..3 {
            p[(POS + k, POS + k)] = pos[k] * pos[k];
            p[(VEL + k, VEL + k)] = vel[k] * vel[k];
            p[(ATT + k, ATT + k)] = att[k] * att[k];
        }
        p
    }

    /// Replaces the tilt part of `p` by what levelling leaves: at the levelling instant the
    /// tilt cancels the horizontal accelerometer bias, `phi x f_n = c_b_n db_a`, so with
    /// `f_n = [0, 0, -g]`: `phi_N = (c_b_n db_a)_E / g`, `phi_E = -(c_b_n db_a)_N / g`. The tilt
    /// is then perfectly correlated with the bias (covariance `T P_bb T^T`, cross term
    /// `T P_bb`), plus independent noise of one-sigma `noise` (rad). An uncorrelated prior
    /// would let the filter misread the bias appearing in the first turns as heading error.
    fn correlate_levelling(
        &self,
        p: &mut SMatrix<f64, N, N>,
        c_b_n: &Matrix3<f64>,
        g: f64,
        noise: f64,
    ) {
        let mut t = SMatrix::<f64, 2, 3>::zeros();
        t.row_mut(0).copy_from(&(c_b_n.row(1) / g));
        t.row_mut(1).copy_from(&(-c_b_n.row(0) / g));
        let p_bb: Matrix3<f64> = p.fixed_view::<3, 3>(BA, BA).into();
        let cross = t * p_bb;
        let tilt = cross * t.transpose() + SMatrix::<f64, 2, 2>::identity() * noise * noise;
        p.fixed_view_mut::<2, 2>(ATT, ATT).copy_from(&tilt);
        p.fixed_view_mut::<2, 3>(ATT, BA).copy_from(&cross);
        p.fixed_view_mut::<3, 2>(BA, ATT)
            .copy_from(&cross.transpose());
    }

    /// Likewise for gyrocompassing: the heading error is the east gyro bias over the
    /// horizontal Earth rate, `phi_D = (c_b_n db_g)_E / (W cos lat)`, plus noise `noise` (rad).
    fn correlate_gyrocompass(
        &self,
        p: &mut SMatrix<f64, N, N>,
        c_b_n: &Matrix3<f64>,
        lat: f64,
        noise: f64,
    ) {
        let t = c_b_n.row(1) / (crate::earth::wgs84::OMEGA_IE * lat.cos());
        let p_bb: Matrix3<f64> = p.fixed_view::<3, 3>(BG, BG).into();
        let cross = t * p_bb;
        p[(ATT + 2, ATT + 2)] = (cross * t.transpose())[(0, 0)] + noise * noise;
        p.fixed_view_mut::<1, 3>(ATT + 2, BG).copy_from(&cross);
        p.fixed_view_mut::<3, 1>(BG, ATT + 2)
            .copy_from(&cross.transpose());
    }

    fn reset(&mut self, t_ref: f64, state: NavState, sensors: SensorEstimates, next: Next<N>) {
        let id = self.issue(CorrectionKind::Reset {
            t_ref,
            state,
            sensors,
        });
        self.phase = Phase::Resetting { id, next };
    }

    fn start_running(
        &mut self,
        t_ref: f64,
        state: NavState,
        p0: SMatrix<f64, N, N>,
        sensors: SensorEstimates,
    ) {
        let mut kf = KfState::new(p0, t_ref, 0).with_observability(self.cfg.observability_window_s);
        kf.last_gnss_accept = t_ref;
        if self.smooth {
            kf.log = Some(Box::new(crate::filter::smoother::SmootherLog::new(
                t_ref, p0,
            )));
        }
        self.reset(t_ref, state, sensors, Next::Run(Box::new(kf)));
    }

    pub(super) fn step_aligning(&mut self, i: usize) {
        let rec = self.ring[i];
        let prev = if i > 0 { Some(self.ring[i - 1]) } else { None };
        match std::mem::replace(&mut self.phase, Phase::Placeholder) {
            Phase::Levelling(lv) => self.step_levelling(lv, &rec),
            Phase::AwaitingHeading { tilt_noise } => {
                self.phase = Phase::AwaitingHeading { tilt_noise };
                self.step_awaiting_heading(tilt_noise, &rec, prev.as_ref());
            }
            Phase::Resetting { id, next } => {
                self.drop_measurements_until(rec.raw.t);
                if rec.applied >= id {
                    self.phase = match next {
                        Next::Run(mut kf) => {
                            // The initial covariance holds at the reference time; carry it
                            // over the records skipped while the reset was in flight (with
                            // the reset state's linearisation), so that the correlations the
                            // motion builds meanwhile (heading with velocity) are not lost.
                            kf.propagate_to(rec.raw.t, &rec, &self.model, &mut self.prop);
                            kf.last_applied = rec.applied;
                            Phase::Running(kf)
                        }
                        Next::AwaitHeading { tilt_noise } => Phase::AwaitingHeading { tilt_noise },
                    };
                } else {
                    self.phase = Phase::Resetting { id, next };
                }
            }
            other => self.phase = other,
        }
    }

    fn drop_measurements_until(&mut self, t: f64) {
        while self.meas.front().is_some_and(|m| m.t() <= t) {
            if let Some(Aid::Gnss(f)) = self.meas.pop_front() {
                self.last_fix = Some(f);
            }
            self.stats.too_old += 1;
        }
    }

    fn step_levelling(&mut self, mut lv: Box<Level>, rec: &EpochRecord) {
        let cfg = self.cfg;
        if let Some((given, sig)) = cfg.align.given {
            self.drop_measurements_until(rec.raw.t);
            if rec.raw.t >= given.t {
                let p0 = self.p0(
                    Vector3::repeat(sig[0]),
                    Vector3::repeat(sig[1]),
                    Vector3::repeat(sig[2]),
                );
                self.start_running(given.t, given, p0, SensorEstimates::default());
            } else {
                self.phase = Phase::Levelling(lv);
            }
            return;
        }
        // Aids up to this epoch: fixes feed the position and the moving start.
        while self.meas.front().is_some_and(|m| m.t() <= rec.raw.t) {
            let Some(m) = self.meas.pop_front() else {
                break;
            };
            match m {
                Aid::Gnss(fix) => {
                    self.last_fix = Some(fix);
                    if lv.time < cfg.align.level_time_s {
                        if let Some(start) = self.moving_start(&lv, &fix, rec) {
                            let (state, p0) = start;
                            self.start_running(fix.t, state, p0, SensorEstimates::default());
                            return;
                        }
                    }
                    // Keep the reference fix about a second old, so that the acceleration of a
                    // moving start is a difference of velocities a second apart, whatever the
                    // fix rate (at 10 Hz, 0.1 s apart it would be ten times noisier).
                    if lv
                        .fix_prev
                        .is_none_or(|p| fix.t - p.t >= MOVING_START_SPAN_S)
                    {
                        lv.fix_prev = Some(fix);
                        lv.sum_f_fix = Vector3::zeros();
                        lv.n_fix = 0;
                    }
                }
                Aid::Heading {
                    yaw_rad, sigma_rad, ..
                } => lv.heading = Some((yaw_rad, sigma_rad)),
                Aid::Altitude { .. } => {}
            }
        }
        lv.sum_f_fix += rec.raw.f_b();
        lv.n_fix += 1;
        if self.stationary {
            lv.sum_f += rec.raw.f_b();
            lv.sum_w += rec.raw.w_ib_b();
            lv.n += 1;
            lv.time += rec.raw.dt;
        }
        let levelled = lv.time >= cfg.align.level_time_s && lv.n > 0;
        let Some(fix) = self.last_fix.filter(|_| levelled) else {
            if !self.stationary && !levelled {
                lv.sum_f = Vector3::zeros();
                lv.sum_w = Vector3::zeros();
                lv.n = 0;
                lv.time = 0.0;
            }
            self.phase = Phase::Levelling(lv);
            return;
        };
        let f = lv.sum_f / lv.n as f64;
        let w = lv.sum_w / lv.n as f64;
        let (roll, pitch) = level(&f);
        let g = normal_gravity(fix.pos.lat, fix.pos.h);
        let tilt_sigma = level_sigma(&cfg.imu.accel, g, lv.time);
        // The part of the levelling error that is not the accelerometer bias.
        let tilt_noise = cfg.imu.accel.white / lv.time.sqrt() / g;
        let gc_sigma = gyrocompass_sigma(&cfg.imu.gyro, fix.pos.lat, lv.time);
        let heading = match cfg.align.heading {
            HeadingSource::Fixed(y) => Some((y, 1e-3)),
            HeadingSource::Gyrocompass => Some((gyrocompass(&w, roll, pitch), gc_sigma)),
            HeadingSource::Auto if gc_sigma <= cfg.align.max_gyrocompass_sigma => {
                Some((gyrocompass(&w, roll, pitch), gc_sigma))
            }
            _ => lv.heading,
        };
        let t = rec.raw.t;
        if let Some((yaw, yaw_sigma)) = heading {
            let q = Euler { roll, pitch, yaw }.to_quat();
            let mut state = state_from_fix(&fix, q, &Vector3::zeros(), &cfg);
            state.t = t;
            state.v_n = Vector3::zeros();
            let mut p0 = self.p0(
                fix.sigma_pos_n,
                Vector3::repeat(0.05),
                Vector3::new(tilt_sigma, tilt_sigma, yaw_sigma),
            );
            let c = q.to_rotation_matrix().into_inner();
            self.correlate_levelling(&mut p0, &c, g, tilt_noise);
            if !matches!(cfg.align.heading, HeadingSource::Fixed(_)) && lv.heading.is_none() {
                let gc_noise = cfg.imu.gyro.white
                    / lv.time.sqrt()
                    / (crate::earth::wgs84::OMEGA_IE * fix.pos.lat.cos());
                self.correlate_gyrocompass(&mut p0, &c, fix.pos.lat, gc_noise);
            }
            self.start_running(t, state, p0, SensorEstimates::default());
        } else if !self.stationary {
            // Moving without a heading: start the nominal levelled and wait for the course.
            let state = NavState {
                t,
                pos: fix.pos,
                v_n: Vector3::zeros(),
                q_b_n: Euler {
                    roll,
                    pitch,
                    yaw: 0.0,
                }
                .to_quat(),
            };
            self.reset(
                t,
                state,
                SensorEstimates::default(),
                Next::AwaitHeading { tilt_noise },
            );
        } else {
            self.phase = Phase::Levelling(lv);
        }
    }

    /// Moving start from two consecutive fast fixes: course, acceleration and mean specific
    /// force between them give the attitude.
    fn moving_start(
        &self,
        lv: &Level,
        fix: &GnssFix,
        rec: &EpochRecord,
    ) -> Option<(NavState, SMatrix<f64, N, N>)> {
        let cfg = &self.cfg;
        let prev = lv.fix_prev?;
        let (v1, v2) = (prev.vel?, fix.vel?);
        let dt = fix.t - prev.t;
        let speed = v2.v_n.xy().norm();
        if !(MOVING_START_SPAN_S..=2.0 * MOVING_START_SPAN_S).contains(&dt)
            || speed < cfg.align.min_course_speed_mps
            || lv.n_fix == 0
        {
            return None;
        }
        if v1.v_n.xy().norm() < cfg.align.min_course_speed_mps {
            return None;
        }
        let a_n = (v2.v_n - v1.v_n) / dt;
        let f_n = a_n - gravity_n(fix.pos.lat, fix.pos.h);
        let f_b = lv.sum_f_fix / lv.n_fix as f64;
        let yaw = v2.v_n.y.atan2(v2.v_n.x) - mounting_yaw(cfg);
        let (roll, pitch) = level_with_known_force_and_yaw(&f_b, &f_n, yaw);
        let q = Euler { roll, pitch, yaw }.to_quat();
        let state = state_from_fix(fix, q, &rec.raw.w_ib_b(), cfg);
        // Tilt: the GNSS acceleration is good to about sqrt(2) sigma_v / dt, and the mean
        // specific force is taken over the same interval; 0.5 deg covers the rest (vibration,
        // the mean of a varying attitude).
        let g = normal_gravity(fix.pos.lat, fix.pos.h);
        let sigma_a = 2f64.sqrt() * v2.sigma_v_n.xy().norm() / dt;
        let tilt = (sigma_a / g).hypot(0.5f64.to_radians());
        let yaw_sigma = (v2.sigma_v_n.xy().norm() / speed).hypot(cfg.align.course_extra_sigma);
        let mut p0 = self.p0(
            fix.sigma_pos_n,
            v2.sigma_v_n * 2.0,
            Vector3::new(0.0, 0.0, yaw_sigma),
        );
        self.correlate_levelling(&mut p0, &q.to_rotation_matrix().into_inner(), g, tilt);
        Some((state, p0))
    }

    fn step_awaiting_heading(
        &mut self,
        tilt_noise: f64,
        rec: &EpochRecord,
        prev: Option<&EpochRecord>,
    ) {
        let cfg = self.cfg;
        while self.meas.front().is_some_and(|m| m.t() <= rec.raw.t) {
            let Some(m) = self.meas.pop_front() else {
                break;
            };
            let (t, yaw, yaw_sigma, fix) = match m {
                Aid::Gnss(fix) => {
                    self.last_fix = Some(fix);
                    let Some(v) = fix.vel else { continue };
                    let speed = v.v_n.xy().norm();
                    if speed < cfg.align.min_course_speed_mps {
                        continue;
                    }
                    let yaw = v.v_n.y.atan2(v.v_n.x) - mounting_yaw(&cfg);
                    let sigma =
                        (v.sigma_v_n.xy().norm() / speed).hypot(cfg.align.course_extra_sigma);
                    (fix.t, yaw, sigma, Some(fix))
                }
                Aid::Heading {
                    t,
                    yaw_rad,
                    sigma_rad,
                    ..
                } => (t, yaw_rad, sigma_rad, None),
                Aid::Altitude { .. } => continue,
            };
            if !rec.nav_valid {
                continue;
            }
            let nominal = interpolate(prev, rec, t);
            let turn = yaw - nominal.euler().yaw;
            let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn) * nominal.q_b_n;
            let (state, pos_sigma, vel_sigma) = match fix {
                Some(fix) => (
                    state_from_fix(&fix, q, &rec.corrected.w_ib_b(), &cfg),
                    fix.sigma_pos_n,
                    fix.vel.map_or(Vector3::repeat(1.0), |v| v.sigma_v_n),
                ),
                None => (
                    NavState {
                        q_b_n: q,
                        v_n: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn)
                            * nominal.v_n,
                        ..nominal
                    },
                    Vector3::repeat(50.0),
                    Vector3::repeat(5.0),
                ),
            };
            let mut p0 = self.p0(pos_sigma, vel_sigma, Vector3::new(0.0, 0.0, yaw_sigma));
            let g = normal_gravity(state.pos.lat, state.pos.h);
            self.correlate_levelling(&mut p0, &q.to_rotation_matrix().into_inner(), g, tilt_noise);
            self.start_running(t, NavState { t, ..state }, p0, rec.sensors);
            return;
        }
    }
}
