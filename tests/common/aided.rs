//! Runs a navd-sim scenario through the aided navigator in memory and pairs every filtered
//! epoch with the truth and the true IMU bias at that epoch.

use std::collections::HashMap;
use std::path::Path;

use navd::filter::aiding::{AidingStats, FilteredEpoch, PhaseKind};
use navd::filter::config::AidingConfig;
use navd::filter::navigator::AidedNavigator;
use navd::filter::nominal::NominalConfig;
use navd::imu::{ImuLimits, ImuSample, IncrementBuilder};
use navd::measurements::Aid;
use navd::mech::{NavError, NavState};
use navd::sim::{ImuBias, Scenario, Simulator, Truth};

/// One filtered epoch with the truth at its time.
#[derive(Debug, Clone, Copy)]
pub struct Paired {
    /// The filter's estimate.
    pub est: FilteredEpoch,
    /// The true state.
    pub truth: Truth,
    /// The true IMU bias.
    pub bias: ImuBias,
}

impl Paired {
    /// The true state as a `NavState`.
    pub fn truth_state(&self) -> NavState {
        NavState {
            t: self.truth.t,
            pos: self.truth.pos,
            v_n: self.truth.v_n,
            q_b_n: self.truth.q_b_n(),
        }
    }

    /// Truth minus estimate.
    pub fn error(&self) -> NavError {
        self.est.state.error_to(&self.truth_state())
    }

    /// Roll, pitch, yaw errors (estimate minus truth, deg, yaw wrapped).
    pub fn euler_error_deg(&self) -> [f64; 3] {
        let e = self.est.state.euler();
        let t = self.truth_state().euler();
        [
            navd::attitude::wrap_pi(e.roll - t.roll).to_degrees(),
            (e.pitch - t.pitch).to_degrees(),
            navd::attitude::wrap_pi(e.yaw - t.yaw).to_degrees(),
        ]
    }

    /// Normalised estimation error squared of the 9 navigation states with the full
    /// covariance.
    pub fn nees9(&self) -> f64 {
        let e = self.error();
        let mut x = nalgebra::SVector::<f64, 9>::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&e.dr_n);
        x.fixed_rows_mut::<3>(3).copy_from(&e.dv_n);
        x.fixed_rows_mut::<3>(6).copy_from(&e.phi_n);
        let pinv = self.est.p_nav.try_inverse().unwrap();
        (x.transpose() * pinv * x)[(0, 0)]
    }

    /// Whether the filter was running.
    pub fn running(&self) -> bool {
        self.est.status.phase == PhaseKind::Running
    }
}

/// A whole run.
pub struct Run {
    /// Every filtered epoch that has a truth.
    pub epochs: Vec<Paired>,
    /// Filter counters at the end.
    pub stats: AidingStats,
    /// First time the vehicle moves (true speed above 0.1 m/s).
    pub t_move: f64,
}

impl Run {
    /// Epochs after alignment: the filter running and 60 s of driving (the horizontal
    /// accelerometer biases and the heading become observable with the first manoeuvres).
    pub fn aligned(&self) -> impl Iterator<Item = &Paired> {
        let t0 = self.t_move + 60.0;
        self.epochs
            .iter()
            .filter(move |p| p.running() && p.est.t >= t0)
    }

    /// Time of the first running epoch (infinite if the filter never ran).
    pub fn first_running(&self) -> f64 {
        self.epochs
            .iter()
            .find(|p| p.running())
            .map_or(f64::INFINITY, |p| p.est.t)
    }
}

/// The scenario at `path` (relative to the crate root) through the filter with `states`
/// error states, configured from the scenario's IMU and GNSS and then by `configure`.
pub fn run_scenario(
    path: &str,
    states: usize,
    edit_scenario: impl FnOnce(&mut Scenario),
    configure: impl FnOnce(&mut AidingConfig, &NavState),
) -> Run {
    run_scenario_with(path, states, edit_scenario, configure, false, &|_| true)
}

/// As [`run_scenario`], with every GNSS fix passed through `edit_fix` before the filter sees
/// it (a fix for which it returns false is dropped).
pub fn run_scenario_with_fixes(
    path: &str,
    states: usize,
    configure: impl FnOnce(&mut AidingConfig, &NavState),
    edit_fix: &dyn Fn(&mut navd::gnss::GnssFix) -> bool,
) -> Run {
    run_scenario_with(path, states, |_| {}, configure, false, edit_fix)
}

/// As [`run_scenario_with_fixes`], with the scenario edited first (15 states).
pub fn run_scenario_with_edits(
    path: &str,
    edit_scenario: impl FnOnce(&mut Scenario),
    configure: impl FnOnce(&mut AidingConfig, &NavState),
    edit_fix: &dyn Fn(&mut navd::gnss::GnssFix) -> bool,
) -> Run {
    run_scenario_with(path, 15, edit_scenario, configure, false, edit_fix)
}

/// The extra measurements a run may get: `extra(truth)` at every epoch may return one (e.g. a
/// barometer reading made from the true height).
pub type Extra<'a> = &'a mut dyn FnMut(&Truth) -> Option<Aid>;

/// As [`run_scenario_with_fixes`], with `extra` measurements.
pub fn run_scenario_with_extra(
    path: &str,
    states: usize,
    configure: impl FnOnce(&mut AidingConfig, &NavState),
    edit_fix: &dyn Fn(&mut navd::gnss::GnssFix) -> bool,
    extra: Extra,
) -> Run {
    run_scenario_inner(path, states, |_| {}, configure, false, edit_fix, extra)
}

/// As [`run_scenario`], with the RTS smoother applied to the epochs (the filtered ones are
/// replaced by the smoothed).
pub fn run_scenario_smoothed(
    path: &str,
    states: usize,
    edit_scenario: impl FnOnce(&mut Scenario),
    configure: impl FnOnce(&mut AidingConfig, &NavState),
) -> Vec<Paired> {
    run_scenario_with(path, states, edit_scenario, configure, true, &|_| true).epochs
}

fn run_scenario_with(
    path: &str,
    states: usize,
    edit_scenario: impl FnOnce(&mut Scenario),
    configure: impl FnOnce(&mut AidingConfig, &NavState),
    smooth: bool,
    edit_fix: &dyn Fn(&mut navd::gnss::GnssFix) -> bool,
) -> Run {
    run_scenario_inner(
        path,
        states,
        edit_scenario,
        configure,
        smooth,
        edit_fix,
        &mut |_| None,
    )
}

fn run_scenario_inner(
    path: &str,
    states: usize,
    edit_scenario: impl FnOnce(&mut Scenario),
    configure: impl FnOnce(&mut AidingConfig, &NavState),
    smooth: bool,
    edit_fix: &dyn Fn(&mut navd::gnss::GnssFix) -> bool,
    extra: Extra,
) -> Run {
    let mut sc = Scenario::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap();
    // The filter's model is the scenario's datasheet, before any edit of the simulated sensor.
    let datasheet = sc.imu.errors;
    edit_scenario(&mut sc);
    let mut sim = Simulator::new(&sc).unwrap();
    let mut cfg = AidingConfig::defaults(datasheet, sim.dt());
    if let Some(g) = &sc.gnss {
        cfg.gnss.lever_arm_b = g.lever_arm_b;
    }
    configure(&mut cfg, &sim.initial_state());
    let nominal = NominalConfig::for_filter(navd::mech::MechKind::Ned, &cfg);
    let mut nav = AidedNavigator::new(cfg, states, nominal, true);
    if smooth {
        nav.enable_smoothing();
    }
    let mut builder = IncrementBuilder::new(ImuLimits::default());
    builder
        .push(&ImuSample {
            t: sim.t0(),
            kind: navd::imu::SampleKind::Increments,
            gyro: nalgebra::Vector3::zeros(),
            accel: nalgebra::Vector3::zeros(),
        })
        .unwrap();
    let mut truth = HashMap::new();
    let mut pending: Vec<navd::gnss::GnssFix> = Vec::new();
    let mut out = Vec::new();
    let mut t_move = f64::INFINITY;
    let key = |t: f64| (t * 1e6).round() as i64;
    while let Some(ep) = sim.next_epoch() {
        truth.insert(key(ep.truth.t), (ep.truth, ep.bias));
        if ep.truth.speed > 0.1 && t_move.is_infinite() {
            t_move = ep.truth.t;
        }
        if let Some(mut f) = ep.gnss {
            if edit_fix(&mut f) {
                pending.push(f);
            }
        }
        let t = ep.truth.t;
        if let Some(a) = extra(&ep.truth) {
            nav.push_aid(a);
        }
        pending.retain(|f| {
            if f.t_arrival <= t {
                nav.push_aid(Aid::Gnss(*f));
                false
            } else {
                true
            }
        });
        if let Some(s) = ep.increment {
            if let Ok(Some(inc)) = builder.push(&s) {
                nav.step(&inc);
            }
        }
        out.extend(nav.drain_epochs());
    }
    nav.finish();
    out.extend(nav.drain_epochs());
    if smooth {
        nav.smooth(&mut out);
    }
    let epochs = out
        .into_iter()
        .filter_map(|est| {
            truth
                .get(&key(est.t))
                .map(|&(truth, bias)| Paired { est, truth, bias })
        })
        .collect();
    Run {
        epochs,
        stats: nav.stats(),
        t_move,
    }
}

/// Root mean square.
pub fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (s / n.max(1) as f64).sqrt()
}
