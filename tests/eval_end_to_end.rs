//! navd-eval on a real aided run, cross-checked against a second, independent computation:
//! the simulator's truth and the filter's epochs are compared in memory (no files, no time
//! matching, the covariance blocks taken straight from `p_nav` and inverted directly), and the
//! RMS, maxima and mean NEES must agree with what navd-eval finds through the written files.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use navd::eval::{EvalOptions, evaluate_files};
use navd::filter::aiding::{FilteredEpoch, PhaseKind};
use navd::filter::config::AidingConfig;
use navd::filter::navigator::AidedNavigator;
use navd::filter::nominal::NominalConfig;
use navd::formats::{FilteredWriter, NavFormat, NavWriter};
use navd::imu::{ImuLimits, ImuSample, IncrementBuilder};
use navd::measurements::Aid;
use navd::mech::NavState;
use navd::sim::{Scenario, Simulator};

/// Runs the aided filter on the first `duration_s` of the drive; returns the truth at every
/// epoch and the filtered epochs.
fn aided_run(duration_s: f64) -> (Vec<NavState>, Vec<FilteredEpoch>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/sim/drive15.toml");
    let sc = Scenario::from_file(&path).unwrap();
    let mut sim = Simulator::new(&sc).unwrap();
    let mut cfg = AidingConfig::defaults(sc.imu.errors, sim.dt());
    if let Some(g) = &sc.gnss {
        cfg.gnss.lever_arm_b = g.lever_arm_b;
    }
    let mut nav = AidedNavigator::new(cfg, 15, NominalConfig::default(), true);
    let mut builder = IncrementBuilder::new(ImuLimits::default());
    let (mut truth, mut epochs, mut pending) = (Vec::new(), Vec::new(), Vec::new());
    while let Some(ep) = sim.next_epoch() {
        if ep.truth.t > sim.t0() + duration_s {
            break;
        }
        truth.push(ep.truth.nav_state());
        pending.extend(ep.gnss);
        pending.retain(|f| {
            let due = f.t_arrival <= ep.truth.t;
            if due {
                nav.push_aid(Aid::Gnss(*f));
            }
            !due
        });
        let Some(s) = ep.increment else {
            let _ = builder.push(&ep.rates);
            continue;
        };
        if builder.last_time().is_none() {
            let _ = builder.push(&ImuSample { t: sim.t0(), ..s });
        }
        if let Ok(Some(inc)) = builder.push(&s) {
            nav.step(&inc);
        }
        epochs.extend(nav.drain_epochs());
    }
    nav.finish();
    epochs.extend(nav.drain_epochs());
    (truth, epochs)
}

#[test]
fn eval_through_files_agrees_with_an_in_memory_computation() {
    let (truth, epochs) = aided_run(300.0);
    let running: Vec<&FilteredEpoch> = epochs
        .iter()
        .filter(|e| e.status.phase == PhaseKind::Running)
        .collect();
    assert!(
        running.len() > 10_000,
        "the filter never ran: {}",
        running.len()
    );

    // In memory: truth by exact time key, errors with NavState::error_to, NEES with the
    // inverse of the p_nav blocks.
    let key = |t: f64| (t * 1e6).round() as i64;
    let by_t: HashMap<i64, &NavState> = truth.iter().map(|s| (key(s.t), s)).collect();
    let (mut n, mut sum_h2, mut max_h, mut sum_yaw2) = (0.0, 0.0, 0.0f64, 0.0);
    let mut nees_sum = [0.0; 3];
    for e in &running {
        let tr = by_t[&key(e.t)];
        let err = e.state.error_to(tr);
        let h2 = err.dr_n.x.powi(2) + err.dr_n.y.powi(2);
        n += 1.0;
        sum_h2 += h2;
        max_h = max_h.max(h2.sqrt());
        sum_yaw2 += err.phi_n.z.to_degrees().powi(2);
        for (k, x) in [err.dr_n, err.dv_n, err.phi_n].iter().enumerate() {
            let p: Matrix3<f64> = e.p_nav.fixed_view::<3, 3>(3 * k, 3 * k).into();
            let x: Vector3<f64> = *x;
            nees_sum[k] += (x.transpose() * p.try_inverse().unwrap() * x)[0];
        }
    }

    // Through the files.
    let dir = tempfile::tempdir().unwrap();
    let (tp, fp) = (
        dir.path().join("truth.csv"),
        dir.path().join("filtered.csv"),
    );
    let mut w = NavWriter::create(&tp, NavFormat::Csv).unwrap();
    for s in &truth {
        w.write_state(s).unwrap();
    }
    w.flush().unwrap();
    let mut w = FilteredWriter::create(&fp).unwrap();
    for e in &epochs {
        w.write_epoch(e).unwrap();
    }
    w.flush().unwrap();
    let opts = EvalOptions {
        skip_phase_before_running: true,
        ..EvalOptions::default()
    };
    let ev = evaluate_files(&tp, &fp, &opts).unwrap();
    let m = &ev.report.matching;
    assert_eq!(m.evaluated as usize, running.len());
    assert_eq!(m.interpolated, 0);
    let win = &ev.report.windows[0];
    let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol * b.abs().max(1e-3);
    assert!(close(win.errors.pos_hor_m.rms, (sum_h2 / n).sqrt(), 1e-6));
    assert!(close(win.errors.pos_hor_m.max_abs, max_h, 1e-6));
    assert!(close(win.errors.att_d_deg.rms, (sum_yaw2 / n).sqrt(), 1e-6));
    let nees = win.nees.unwrap();
    for (got, sum) in [nees.pos.mean, nees.vel.mean, nees.att.mean]
        .iter()
        .zip(nees_sum)
    {
        assert!(close(*got, sum / n, 1e-4), "{got} vs {}", sum / n);
    }
}
