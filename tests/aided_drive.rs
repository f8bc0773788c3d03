//! The aided filter on navd-sim's 15-minute car drive (mid-grade MEMS IMU at 200 Hz, 1 Hz GNSS
//! with 1.5 m / 2 m / 0.05 m/s noise, lever arm, 50 ms latency), starting at rest with unknown
//! attitude. Each test states the requirement it checks.

mod common;

use common::aided::{Paired, Run, rms, run_scenario};
use navd::units::STANDARD_GRAVITY;

const DRIVE: &str = "config/sim/drive15.toml";
const OUTAGE: &str = "config/sim/drive15_outage.toml";

fn nhc(on: bool) -> impl FnOnce(&mut navd::filter::config::AidingConfig, &navd::mech::NavState) {
    move |c, _| c.nhc.enabled = on
}

fn report(name: &str, run: &Run) -> (f64, f64, f64) {
    let h = rms(run.aligned().map(|p| p.error().dr_n.xy().norm()));
    let rp = rms(run.aligned().flat_map(|p| {
        let e = p.euler_error_deg();
        [e[0], e[1]]
    }));
    let y = rms(run.aligned().map(|p| p.euler_error_deg()[2]));
    eprintln!("{name}: horizontal RMS {h:.3} m, roll/pitch RMS {rp:.4} deg, yaw RMS {y:.4} deg");
    (h, rp, y)
}

#[test]
fn car_drive_accuracy_with_nhc_meets_the_requirements() {
    let run = run_scenario(DRIVE, 15, |_| {}, nhc(true));
    let (h, rp, y) = report("drive15 + NHC", &run);
    assert!(h <= 0.7, "horizontal RMS {h}");
    assert!(rp <= 0.03, "roll/pitch RMS {rp}");
    assert!(y <= 0.1, "yaw RMS {y}");
}

#[test]
fn car_drive_accuracy_without_nhc() {
    // Without the lateral constraint the heading is observable only in accelerations and
    // turns; position and tilt still meet the requirements.
    let run = run_scenario(DRIVE, 15, |_| {}, nhc(false));
    let (h, rp, y) = report("drive15, GNSS only", &run);
    assert!(h <= 0.7, "horizontal RMS {h}");
    assert!(rp <= 0.05, "roll/pitch RMS {rp}");
    assert!(y <= 0.3, "yaw RMS {y}");
}

/// The drive with the IMU and GNSS noise seeds `k` and `k + 1` (the scenario's own are 1, 2).
fn seeded(k: u64) -> impl FnOnce(&mut navd::sim::Scenario) {
    move |sc| {
        sc.imu.seed = k;
        if let Some(g) = sc.gnss.as_mut() {
            g.seed = k + 1;
        }
    }
}

/// Seeds of the realisations pooled by the statistical tests: one 15-minute run is too short
/// for a statistic such as "95 % of epochs inside the 95 % bound" (the errors are correlated
/// over tens of seconds, so a run holds only a few dozen independent samples).
const SEEDS: [u64; 4] = [1, 3, 5, 7];

#[test]
fn bias_estimates_stay_within_their_three_sigma_bounds() {
    let (mut n, mut inside) = (0usize, 0usize);
    for k in SEEDS {
        let run = run_scenario(DRIVE, 15, seeded(k), nhc(true));
        let (mut nk, mut ik) = (0usize, 0usize);
        for p in run.aligned() {
            let est = p.est.sensors;
            for a in 0..3 {
                let ea = (est.b_a[a] - p.bias.accel[a]).abs();
                let eg = (est.b_g[a] - p.bias.gyro[a]).abs();
                ik += (ea <= 3.0 * p.est.sigma_sensors[a]) as usize;
                ik += (eg <= 3.0 * p.est.sigma_sensors[3 + a]) as usize;
                nk += 2;
            }
        }
        eprintln!(
            "seed {k}: bias components inside 3 sigma {:.2} %",
            100.0 * ik as f64 / nk as f64
        );
        n += nk;
        inside += ik;
    }
    let frac = inside as f64 / n as f64;
    eprintln!("pooled: {:.2} %", 100.0 * frac);
    // A Gaussian error is inside 3 sigma 99.7 % of the time.
    assert!(frac >= 0.99, "{frac}");
}

#[test]
fn the_filter_is_consistent() {
    // NEES of the 9 navigation states averaged over the runs within [0.5, 2] x 9, and 95 % of
    // epochs inside the 95 % chi-square(9) bound (16.92), pooled over the seeds; with and
    // without NHC.
    let bound = navd::filter::update::chi2_gate(9, 0.95);
    for on in [true, false] {
        let mut values = Vec::new();
        for k in SEEDS {
            let run = run_scenario(DRIVE, 15, seeded(k), nhc(on));
            let v: Vec<f64> = run
                .epochs
                .iter()
                .filter(|p| p.running())
                .map(Paired::nees9)
                .collect();
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let inside = v.iter().filter(|x| **x <= bound).count() as f64 / v.len() as f64;
            eprintln!(
                "NHC {on}, seed {k}: NEES mean {mean:.2}, inside the 95 % bound {:.1} %",
                100.0 * inside
            );
            values.extend(v);
        }
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let inside = values.iter().filter(|x| **x <= bound).count() as f64 / values.len() as f64;
        eprintln!(
            "NHC {on}, pooled: NEES mean {mean:.2} (dimension 9), inside {:.1} %",
            100.0 * inside
        );
        assert!((4.5..=18.0).contains(&mean), "{mean}");
        assert!(inside >= 0.95, "{inside}");
    }
}

#[test]
fn static_alignment_reaches_the_accelerometer_bias_limit_and_heading_follows_the_motion() {
    // At rest the tilt and the horizontal accelerometer biases are not separately observable:
    // levelling leaves pitch error b_x / g and roll error -b_y / g (level attitude). Once the
    // vehicle turns the filter separates them. The heading comes from the GNSS course and must
    // be within 1 deg 30 s after the vehicle starts to move.
    let run = run_scenario(DRIVE, 15, |_| {}, nhc(true));
    let at = |t: f64| run.epochs.iter().find(|p| p.est.t >= t).unwrap();
    let rest = at(run.t_move - 1.0);
    let e = rest.euler_error_deg();
    let g = STANDARD_GRAVITY;
    let pitch_limit = (rest.bias.accel.x / g).to_degrees();
    let roll_limit = (-rest.bias.accel.y / g).to_degrees();
    eprintln!(
        "end of the 60 s rest: roll error {:.4} deg (bias limit {roll_limit:.4}), pitch error {:.4} deg (limit {pitch_limit:.4})",
        e[0], e[1]
    );
    assert!((e[0] - roll_limit).abs() < 0.01 && (e[1] - pitch_limit).abs() < 0.01);
    let moving = at(run.t_move + 30.0);
    let y = moving.euler_error_deg()[2];
    eprintln!("heading error 30 s after starting to move: {y:.4} deg");
    assert!(moving.running() && y.abs() < 1.0);
    let turned = at(run.t_move + 60.0).euler_error_deg();
    assert!(
        turned[0].abs() < 0.05 && turned[1].abs() < 0.05,
        "{turned:?}"
    );
}

#[test]
fn gnss_outage_while_driving_and_turning() {
    // 60 s outage from 490 s at 20 m/s through two turns: flagged as coasting, sigmas grow,
    // the error stays within 15 m (GNSS only) or 5 m (with NHC), and the filter re-converges.
    for (on, limit) in [(false, 15.0), (true, 5.0)] {
        let run = run_scenario(OUTAGE, 15, |_| {}, nhc(on));
        let during: Vec<&Paired> = run
            .epochs
            .iter()
            .filter(|p| p.est.t > 490.0 && p.est.t <= 551.0)
            .collect();
        let max = during
            .iter()
            .map(|p| p.error().dr_n.xy().norm())
            .fold(0.0, f64::max);
        let sigma = |p: &Paired| (p.est.p_nav[(0, 0)] + p.est.p_nav[(1, 1)]).sqrt();
        let before = run.epochs.iter().find(|p| p.est.t >= 489.0).unwrap();
        let late = during.iter().rev().find(|p| p.est.t <= 549.5).unwrap();
        eprintln!(
            "outage, NHC {on}: max horizontal error {max:.2} m, horizontal sigma {:.2} -> {:.2} m, coasting {:.1} s",
            sigma(before),
            sigma(late),
            late.est.status.coasting_s
        );
        assert!(max <= limit, "NHC {on}: {max} m");
        assert!(!late.est.status.aided && late.est.status.coasting_s > 55.0);
        assert!(sigma(late) > 3.0 * sigma(before));
        let after = run
            .epochs
            .iter()
            .filter(|p| p.est.t >= 580.0 && p.est.t <= 600.0);
        let back = after
            .map(|p| p.error().dr_n.xy().norm())
            .fold(0.0, f64::max);
        assert!(back < 2.0, "re-converged to {back} m");
    }
}

#[test]
fn covariance_propagation_at_an_eighth_of_the_imu_rate_changes_nothing() {
    // Propagating P every 8 IMU epochs (25 Hz) instead of every epoch: the estimates and the
    // consistency are the same to a fraction of a percent.
    let stats = |dec: usize| {
        let run = run_scenario(
            DRIVE,
            15,
            |_| {},
            move |c, _| {
                c.nhc.enabled = true;
                c.cov_decimation = dec;
            },
        );
        let (h, rp, y) = report(&format!("covariance every {dec} epochs"), &run);
        let v: Vec<f64> = run
            .epochs
            .iter()
            .filter(|p| p.running())
            .map(Paired::nees9)
            .collect();
        let nees = v.iter().sum::<f64>() / v.len() as f64;
        println!("covariance every {dec} epochs: horizontal RMS {h:.6} m, NEES mean {nees:.6}");
        (h, rp, y, nees)
    };
    let a = stats(1);
    let b = stats(8);
    for (x, y) in [(a.0, b.0), (a.1, b.1), (a.2, b.2), (a.3, b.3)] {
        assert!((x / y - 1.0).abs() < 0.01, "{a:?} vs {b:?}");
    }
}

#[test]
fn the_smoother_reduces_the_errors_most_where_the_filter_coasted() {
    // RTS uses the measurements after each epoch as well: its errors are smaller everywhere,
    // and much smaller inside a GNSS outage, where the filter only had the past.
    let mut run = run_scenario(OUTAGE, 15, |_| {}, nhc(false));
    let filtered: Vec<Paired> = run.epochs.clone();
    // Re-run with the smoother's log kept and smooth the epochs.
    let smoothed = common::aided::run_scenario_smoothed(OUTAGE, 15, |_| {}, nhc(false));
    run.epochs = smoothed;
    let window = |v: &[Paired], a: f64, b: f64| -> f64 {
        v.iter()
            .filter(|p| p.running() && p.est.t > a && p.est.t <= b)
            .map(|p| p.error().dr_n.xy().norm())
            .fold(0.0, f64::max)
    };
    let f_out = window(&filtered, 490.0, 551.0);
    let s_out = window(&run.epochs, 490.0, 551.0);
    let f_rms = rms(aligned_of(&filtered, run.t_move).map(|p| p.error().dr_n.xy().norm()));
    let s_rms = rms(aligned_of(&run.epochs, run.t_move).map(|p| p.error().dr_n.xy().norm()));
    eprintln!(
        "outage max horizontal: filtered {f_out:.2} m, smoothed {s_out:.2} m; RMS {f_rms:.3} -> {s_rms:.3} m"
    );
    assert!(s_out < 0.5 * f_out, "{s_out} vs {f_out}");
    assert!(s_rms < f_rms);
    // The smoothed covariance is never larger than the filtered one.
    for (f, s) in filtered
        .iter()
        .zip(&run.epochs)
        .filter(|(f, _)| f.running())
    {
        assert!(s.est.p_nav[(0, 0)] <= f.est.p_nav[(0, 0)] * (1.0 + 1e-9) + 1e-12);
    }
}

fn aligned_of(v: &[Paired], t_move: f64) -> impl Iterator<Item = &Paired> {
    v.iter()
        .filter(move |p| p.running() && p.est.t >= t_move + 60.0)
}

#[test]
fn heading_and_horizontal_accelerometer_biases_are_observable_only_with_horizontal_acceleration() {
    // Farrell section 11.8: with position and velocity aiding, heading and the horizontal
    // accelerometer biases are observable only when the vehicle accelerates horizontally
    // (turns, speed changes). The filter's degree of observability over 10 s windows (the
    // variance the measurements removed, relative to an unaided propagation) must be higher in
    // windows with horizontal acceleration than in windows of steady motion, and position
    // stays observable throughout (GNSS).
    let run = run_scenario(DRIVE, 15, |_| {}, nhc(false));
    let accel_h = |p: &Paired| {
        let f_n = p.truth.c_b_n * p.truth.f_b;
        let g = navd::earth::gravity_n(p.truth.pos.lat, p.truth.pos.h);
        (f_n + g).xy().norm()
    };
    let mut windows = Vec::new();
    let mut last = [f64::NAN; 21];
    let mut max_a: f64 = 0.0;
    let mut moving = false;
    for p in run.epochs.iter().filter(|p| p.running()) {
        max_a = max_a.max(accel_h(p));
        moving |= p.truth.speed > 1.0;
        let o = p.est.observability;
        // A new window closed when the degrees change (the 15 estimated states are finite).
        if o[8].is_finite() && o[..15] != last[..15] {
            windows.push((max_a, moving, o));
            last = o;
            max_a = 0.0;
            moving = false;
        }
    }
    type Window = (f64, bool, [f64; 21]);
    let mean = |sel: &dyn Fn(&Window) -> bool, i: usize| {
        let v: Vec<f64> = windows.iter().filter(|w| sel(w)).map(|w| w.2[i]).collect();
        (v.iter().sum::<f64>() / v.len() as f64, v.len())
    };
    let manoeuvre = |w: &Window| w.0 > 0.5;
    let steady = |w: &Window| w.0 < 0.05 && w.1;
    for (name, i) in [("heading", 8), ("accel bias x", 9), ("accel bias y", 10)] {
        let (m, nm) = mean(&manoeuvre, i);
        let (s, ns) = mean(&steady, i);
        eprintln!("{name}: degree {m:.2} in {nm} manoeuvring windows, {s:.2} in {ns} steady ones");
        assert!(nm >= 5 && ns >= 3);
        assert!(m >= 2.0 * s && m - s >= 0.03, "{name}: {m} vs {s}");
    }
    let (pos, _) = mean(&|_| true, 0);
    eprintln!("position north: mean degree {pos:.2}");
    assert!(pos > 0.5);
}

#[test]
fn gnss_outliers_are_rejected_and_a_real_jump_is_reacquired() {
    // 5 % of the fixes jump by 50 m or 1 km (one in twenty, alternating): the gate rejects them
    // and the solution keeps its normal error. From 600 s every fix is 20 m east (a real
    // change, e.g. of the receiver's datum): after the configured run of rejections the filter
    // inflates its covariance and follows, instead of ignoring GNSS for ever.
    use navd::mech::NavError;
    let outlier = |f: &mut navd::gnss::GnssFix| {
        let k = (f.t.round() as i64) % 20;
        if k == 7 || k == 17 {
            let jump = if k == 7 { 50.0 } else { 1000.0 };
            let s = NavState {
                t: f.t,
                pos: f.pos,
                v_n: nalgebra::Vector3::zeros(),
                q_b_n: Default::default(),
            };
            f.pos = s
                .corrected(&NavError {
                    dr_n: nalgebra::Vector3::new(jump, jump, 0.0) / 2f64.sqrt(),
                    ..Default::default()
                })
                .pos;
        }
        true
    };
    use navd::mech::NavState;
    let clean = run_scenario(DRIVE, 15, |_| {}, nhc(true));
    let dirty = common::aided::run_scenario_with_fixes(DRIVE, 15, nhc(true), &outlier);
    let (hc, _, _) = report("clean", &clean);
    let (hd, _, _) = report("5 % outliers", &dirty);
    eprintln!("rejected GNSS positions: {}", dirty.stats.gnss_pos.rejected);
    assert!(
        dirty.stats.gnss_pos.rejected >= 80,
        "{:?}",
        dirty.stats.gnss_pos
    );
    assert!(hd <= 1.1 * hc, "{hd} vs {hc}");
    assert_eq!(dirty.stats.reacquisitions, 0);

    let shift = |f: &mut navd::gnss::GnssFix| {
        if f.t >= 600.0 {
            let s = NavState {
                t: f.t,
                pos: f.pos,
                v_n: nalgebra::Vector3::zeros(),
                q_b_n: Default::default(),
            };
            f.pos = s
                .corrected(&NavError {
                    dr_n: nalgebra::Vector3::new(0.0, 20.0, 0.0),
                    ..Default::default()
                })
                .pos;
        }
        true
    };
    let jumped = common::aided::run_scenario_with_fixes(DRIVE, 15, nhc(true), &shift);
    // The truth did not move, so after the re-acquisition the estimate is 20 m east of it.
    let late: Vec<f64> = jumped
        .epochs
        .iter()
        .filter(|p| p.est.t > 650.0)
        .map(|p| -p.error().dr_n.y)
        .collect();
    let mean_east = late.iter().sum::<f64>() / late.len() as f64;
    eprintln!(
        "after the jump: reacquisitions {}, estimate {mean_east:.2} m east of the truth",
        jumped.stats.reacquisitions
    );
    assert!(jumped.stats.reacquisitions >= 1);
    assert!((mean_east - 20.0).abs() < 1.0, "{mean_east}");
}

#[test]
fn altitude_aiding_holds_the_vertical_channel_without_gnss() {
    // GNSS ends at 300 s; a barometer (true height plus 0.3 m white noise, 1 Hz) keeps the
    // height error at the barometer's level, where the unaided vertical channel drifts away.
    use rand::{RngExt, SeedableRng};
    let stop = |f: &mut navd::gnss::GnssFix| f.t < 300.0;
    let run = |baro: bool| {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut last = f64::NEG_INFINITY;
        let mut extra = |tr: &navd::sim::Truth| {
            if !baro || tr.t - last < 1.0 {
                return None;
            }
            last = tr.t;
            let noise: f64 = rng.sample(rand_distr::StandardNormal);
            Some(navd::measurements::Aid::Altitude {
                t: tr.t,
                t_arrival: tr.t,
                h_m: tr.pos.h + 0.3 * noise,
                sigma_m: 0.3,
            })
        };
        let r = common::aided::run_scenario_with_extra(DRIVE, 15, nhc(true), &stop, &mut extra);
        let late: Vec<f64> = r
            .epochs
            .iter()
            .filter(|p| p.est.t > 800.0)
            .map(|p| p.error().dr_n.z.abs())
            .collect();
        (
            late.iter().copied().fold(0.0, f64::max),
            r.stats.altitude.accepted,
        )
    };
    let (with, n) = run(true);
    let (without, _) = run(false);
    eprintln!(
        "height error after 500 s without GNSS: {with:.2} m with the barometer ({n} updates), {without:.2} m without"
    );
    assert!(with < 1.0, "{with}");
    assert!(without > 3.0 * with, "{without} vs {with}");
}

#[test]
fn a_navigation_grade_imu_gyrocompasses_at_rest() {
    // Gyros good enough to see the Earth rate: the filter decides from the configured noise to
    // gyrocompass, starts at rest with the heading, within three of its predicted sigmas.
    let spec: navd::imu::ImuErrorSpec = toml::from_str(
        "[gyro]\nbias_deg_per_h = 0.005\narw_deg_per_sqrt_h = 0.002\n[accel]\nbias_mg = 0.025\nvrw_m_per_s_per_sqrt_h = 0.003\n",
    )
    .unwrap();
    let errors = spec.to_si().unwrap();
    let run = run_scenario(
        "config/sim/static.toml",
        15,
        |sc| sc.imu.errors = errors,
        |c, _| {
            let lever = c.gnss.lever_arm_b;
            *c = navd::filter::config::AidingConfig::defaults(errors, c.imu_dt);
            c.gnss.lever_arm_b = lever;
        },
    );
    let first = run
        .epochs
        .iter()
        .find(|p| p.running())
        .expect("the filter starts at rest");
    let yaw = first.euler_error_deg()[2];
    let sigma = first.est.p_nav[(8, 8)].sqrt().to_degrees();
    eprintln!(
        "gyrocompassed at {:.1} s: heading error {yaw:.3} deg, sigma {sigma:.3} deg",
        first.est.t
    );
    assert!(first.truth.speed == 0.0 && first.est.t < 20.0);
    assert!(sigma < 1.0 && yaw.abs() < 3.0 * sigma, "{yaw} vs {sigma}");
}
