//! Regression on a real recording: comma2k19 Example_1 (phone IMU, u-blox GNSS, 60 s of
//! highway, never stopping; see `../shared/data/comma2k19-example1/README.md`). The reference is
//! comma.ai's offline GNSS/INS/vision pose of the camera, not of the IMU. The filter starts
//! from the GNSS course while moving and must stay as close to the reference as the u-blox fixes
//! themselves are (their error against the reference is computed here independently), with
//! attitude within the camera-to-IMU mounting offset.

use std::path::Path;

use navd::config::ReplayConfig;
use navd::filter::aiding::PhaseKind;
use navd::filter::navigator::AidedNavigator;
use navd::filter::nominal::NominalConfig;
use navd::formats::comma2k19::{CommaOptions, read};
use navd::imu::IncrementBuilder;
use navd::measurements::Aid;
use navd::mech::NavState;

/// A copy of `../shared/data/comma2k19-example1` (MIT licence, copyright 2018 comma.ai; its
/// LICENSE and README are kept with it), so that the test runs wherever the repository is.
const DATA: &str = "tests/data/comma2k19-example1";

/// The reference at `t`, linear in position and velocity, spherical in attitude.
fn truth_at(truth: &[NavState], t: f64) -> Option<NavState> {
    let k = truth.partition_point(|s| s.t <= t);
    if k == 0 || k >= truth.len() {
        return None;
    }
    let (a, b) = (&truth[k - 1], &truth[k]);
    let f = (t - a.t) / (b.t - a.t);
    Some(NavState {
        t,
        pos: navd::earth::Geodetic {
            lat: a.pos.lat + f * (b.pos.lat - a.pos.lat),
            lon: a.pos.lon + f * (b.pos.lon - a.pos.lon),
            h: a.pos.h + f * (b.pos.h - a.pos.h),
        },
        v_n: a.v_n.lerp(&b.v_n, f),
        q_b_n: a.q_b_n.slerp(&b.q_b_n, f),
    })
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn phone_imu_and_ublox_through_the_filter_stay_at_the_gnss_accuracy() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(DATA);
    let data = read(&dir, &CommaOptions::default()).unwrap();
    let cfg_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/replay_comma2k19.toml");
    let cfg = ReplayConfig::load(&cfg_path).unwrap();
    let built = cfg.aiding("replay_comma2k19.toml").unwrap().unwrap();
    let nominal = NominalConfig::for_filter(cfg.mechanization.frame, &built.cfg);
    let mut nav = AidedNavigator::new(built.cfg, built.states, nominal, true);
    let mut builder = IncrementBuilder::new(built.limits);
    let mut k = 0;
    let mut epochs = Vec::new();
    for s in &data.imu {
        let Ok(Some(inc)) = builder.push(s) else {
            continue;
        };
        while k < data.gnss.len() && data.gnss[k].t_arrival <= inc.t {
            nav.push_aid(Aid::Gnss(data.gnss[k]));
            k += 1;
        }
        nav.step(&inc);
        epochs.extend(nav.drain_epochs());
    }
    nav.finish();
    epochs.extend(nav.drain_epochs());
    let running: Vec<_> = epochs
        .iter()
        .filter(|e| e.status.phase == PhaseKind::Running)
        .collect();
    let t_start = running.first().unwrap().t - data.imu[0].t;
    // The u-blox fixes against the reference.
    let (mut ub_h, mut ub_v) = (Vec::new(), Vec::new());
    for f in &data.gnss {
        let Some(tr) = truth_at(&data.truth, f.t) else {
            continue;
        };
        let fix = NavState {
            t: f.t,
            pos: f.pos,
            v_n: f.vel.unwrap().v_n,
            q_b_n: tr.q_b_n,
        };
        let e = fix.error_to(&tr);
        ub_h.push(e.dr_n.xy().norm());
        ub_v.push(e.dv_n.xy().norm());
    }
    let (mut h, mut v) = (Vec::new(), Vec::new());
    let mut att = [Vec::new(), Vec::new(), Vec::new()];
    for e in &running {
        let Some(tr) = truth_at(&data.truth, e.t) else {
            continue;
        };
        let err = e.state.error_to(&tr);
        h.push(err.dr_n.xy().norm());
        v.push(err.dv_n.xy().norm());
        let (a, b) = (e.state.euler(), tr.euler());
        att[0].push((a.roll - b.roll).to_degrees());
        att[1].push((a.pitch - b.pitch).to_degrees());
        att[2].push(navd::attitude::wrap_pi(a.yaw - b.yaw).to_degrees());
    }
    let (rh, rv) = (rms(&h), rms(&v));
    let (ruh, ruv) = (rms(&ub_h), rms(&ub_v));
    let ra = att.each_ref().map(|x| rms(x));
    eprintln!(
        "comma2k19: running after {t_start:.2} s; horizontal RMS {rh:.3} m (u-blox {ruh:.3} m), \
         horizontal velocity RMS {rv:.3} m/s (u-blox {ruv:.3} m/s), roll/pitch/yaw RMS {:.3}/{:.3}/{:.3} deg",
        ra[0], ra[1], ra[2]
    );
    assert!(t_start < 5.0, "the moving start took {t_start} s");
    assert!(rh <= 1.1 * ruh, "{rh} vs u-blox {ruh}");
    assert!(rv <= 1.1 * ruv, "{rv} vs u-blox {ruv}");
    // The reference is the camera's attitude; the IMU is close to aligned with it.
    assert!(ra.iter().all(|x| *x < 1.5), "{ra:?}");
}
