//! Free-inertial (unaided) behaviour of the mechanizations against closed-form physics.

mod common;

use common::{StationaryRun, horizontal_error, rest_state, run_stationary};
use nalgebra::Vector3;
use navd::earth::{normal_gravity, radii};
use navd::mech::{AnyMech, MechKind, Mechanization, NavError, NavState};

const KINDS: [MechKind; 3] = [MechKind::Ned, MechKind::Ecef, MechKind::Tangent];

/// Radius of curvature of the Schuler loop for an error along north (R_M) or east (R_N).
fn loop_radius(s: &NavState, north: bool) -> f64 {
    let r = radii(s.pos.lat);
    s.pos.h + if north { r.r_m } else { r.r_n }
}

/// Schuler frequency sqrt(g / R) for an error along north or east.
fn schuler(s: &NavState, north: bool) -> f64 {
    (normal_gravity(s.pos.lat, s.pos.h) / loop_radius(s, north)).sqrt()
}

#[test]
fn error_free_stationary_imu_drifts_less_than_1_cm_in_an_hour() {
    let truth = rest_state(45.0, 10.0, 100.0, [1.0, -2.0, 30.0]);
    for kind in KINDS {
        let mut m = AnyMech::new(kind, &truth);
        let mut worst: f64 = 0.0;
        run_stationary(&mut m, &truth, StationaryRun::new(200.0, 3600.0), |_, s| {
            worst = worst.max(horizontal_error(s, &truth));
        });
        let e = m.state().error_to(&truth);
        eprintln!(
            "{kind:?}: worst horizontal {worst:.3e} m, final height {:.3e} m",
            e.dr_n.z
        );
        assert!(worst < 0.01, "{kind:?}: horizontal drift {worst} m");
        assert!(e.dv_n.norm() < 1e-4, "{kind:?}: velocity {}", e.dv_n);
    }
}

#[test]
fn tilt_error_oscillates_with_the_schuler_period() {
    // Initial tilt dtheta: the horizontal error follows R dtheta (1 - cos w_s t) when the
    // Earth-rate coupling is absent. At the equator a tilt about north (east error) has no
    // Earth-rate coupling at all, so the closed form holds there exactly; at 45 N the Foucault
    // and 24-hour couplings move it by about 3 % in two hours, and the full linear model that
    // includes them is checked instead (error_model.rs).
    // The vertical channel is held (as by an altimeter): left free, the Coriolis term of the
    // horizontal velocity error drives the unstable vertical mode (test below) and, through R,
    // the Schuler frequency itself.
    let dtheta = 0.01f64.to_radians();
    let truth = rest_state(0.0, 0.0, 0.0, [0.0, 0.0, 0.0]);
    let ws = schuler(&truth, false);
    let rr = loop_radius(&truth, false);
    let start = truth.corrected(&NavError {
        phi_n: Vector3::new(-dtheta, 0.0, 0.0),
        ..Default::default()
    });
    let peak = 2.0 * rr * dtheta;
    let mut worst: f64 = 0.0;
    let mut m = AnyMech::new(MechKind::Ned, &start);
    let run = StationaryRun {
        hold_vertical: true,
        ..StationaryRun::new(100.0, 7200.0)
    };
    run_stationary(&mut m, &truth, run, |t, s| {
        let model = rr * dtheta * (1.0 - (ws * t).cos());
        worst = worst.max((horizontal_error(s, &truth) - model).abs());
    });
    eprintln!(
        "tilt: worst deviation {:.3} % of the peak {peak:.1} m",
        100.0 * worst / peak
    );
    assert!(worst < 0.03 * peak, "{worst} m vs peak {peak} m");
}

#[test]
fn gyro_bias_gives_a_linearly_growing_position_error() {
    // Gyro bias b about north at the equator: phi_N = -(b / w_s) sin(w_s t) and the east error
    // grows as R b (t - sin(w_s t) / w_s), with no Earth-rate coupling on this axis.
    let b = 0.01f64.to_radians() / 3600.0; // 0.01 deg/h
    let truth = rest_state(0.0, 0.0, 0.0, [0.0, 0.0, 0.0]);
    let ws = schuler(&truth, false);
    let rr = loop_radius(&truth, false);
    let mut m = AnyMech::new(MechKind::Ned, &truth);
    let run = StationaryRun {
        bias_g: Vector3::new(b, 0.0, 0.0),
        hold_vertical: true,
        ..StationaryRun::new(100.0, 7200.0)
    };
    let mut worst: f64 = 0.0;
    let mut last = 0.0;
    run_stationary(&mut m, &truth, run, |t, s| {
        let model = rr * b * (t - (ws * t).sin() / ws);
        last = model;
        worst = worst.max((horizontal_error(s, &truth) - model).abs());
    });
    eprintln!(
        "gyro bias: worst deviation {:.3} % of the final {last:.0} m",
        100.0 * worst / last
    );
    assert!(worst < 0.03 * last);
}

#[test]
fn accelerometer_bias_gives_a_schuler_bounded_position_error() {
    // Bias b along north: dn = (b / w_s^2)(1 - cos w_s t), bounded at 2 b / w_s^2.
    let b = 1e-3 * 9.80665; // 1 mg
    let truth = rest_state(0.0, 0.0, 0.0, [0.0, 0.0, 0.0]);
    let ws = schuler(&truth, true);
    let peak = 2.0 * b / (ws * ws);
    let mut worst: f64 = 0.0;
    let mut m = AnyMech::new(MechKind::Ned, &truth);
    // Body x is north (yaw 0); the mechanization believes the biased output.
    let run = StationaryRun {
        bias_a: Vector3::new(b, 0.0, 0.0),
        hold_vertical: true,
        ..StationaryRun::new(100.0, 7200.0)
    };
    run_stationary(&mut m, &truth, run, |t, s| {
        let model = b / (ws * ws) * (1.0 - (ws * t).cos());
        // error_to gives truth minus estimate; the estimate moves north.
        let got = -s.error_to(&truth).dr_n.x;
        worst = worst.max((got - model).abs());
    });
    eprintln!(
        "accel bias: worst deviation {:.2} % of the peak {peak:.0} m",
        100.0 * worst / peak
    );
    assert!(worst < 0.03 * peak);
}

#[test]
fn height_error_grows_with_the_unstable_vertical_mode() {
    // dh'' = (2 g / R) dh: from dh(0) = 1 m at rest, dh(t) = cosh(sqrt(2 g / R) t).
    let truth = rest_state(45.0, 0.0, 0.0, [0.0, 0.0, 0.0]);
    let r = radii(truth.pos.lat);
    let lambda = (2.0 * normal_gravity(truth.pos.lat, 0.0) / (r.r_m * r.r_n).sqrt()).sqrt();
    for kind in KINDS {
        let start = truth.corrected(&NavError {
            dr_n: Vector3::new(0.0, 0.0, -1.0),
            ..Default::default()
        });
        let mut m = AnyMech::new(kind, &start);
        let mut worst: f64 = 0.0;
        run_stationary(&mut m, &truth, StationaryRun::new(100.0, 1200.0), |t, s| {
            let model = (lambda * t).cosh();
            let got = s.pos.h - truth.pos.h;
            worst = worst.max((got / model - 1.0).abs());
        });
        eprintln!(
            "{kind:?}: worst relative deviation from cosh {:.3} %",
            100.0 * worst
        );
        assert!(worst < 0.05, "{kind:?}: {worst}");
    }
}
