//! At rest the IMU senses only the Earth's rotation and the reaction to gravity (Farrell
//! eqn. 11.13): `w_ib_b = c_n_b w_ie_n`, `f_b = -c_n_b g_n`.

mod sim_common;

use nalgebra::Vector3;
use navd::attitude::Euler;
use navd::earth::wgs84::OMEGA_IE;
use navd::earth::{earth_rate_n, gravity_n, normal_gravity};
use navd::sim::Simulator;
use sim_common::*;

/// A vehicle parked on a slope with a roll offset, 2 minutes, no errors.
fn parked(lat_deg: f64, h_m: f64) -> navd::sim::Scenario {
    scenario_str(&format!(
        "[start]\nlat_deg = {lat_deg}\nlon_deg = -70.0\nh_m = {h_m}\nroll_deg = -4.0\n\
         pitch_deg = 7.5\nyaw_deg = 135.0\n\
         [[segment]]\nkind = \"static\"\nduration_s = 120.0\n\
         [imu]\nrate_hz = 50.0\nerrors_enabled = false\n"
    ))
}

#[test]
fn rates_at_rest_are_earth_rate_and_minus_gravity() {
    for (lat_deg, h) in [(-33.0, 0.0), (0.0, 20.0), (51.5, 1500.0), (78.0, -30.0)] {
        let s = parked(lat_deg, h);
        let lat = lat_deg.to_radians();
        // Attitude through the quaternion path, independent of the simulator's matrix.
        let c_n_b = Euler::from_degrees(-4.0, 7.5, 135.0)
            .to_quat()
            .inverse()
            .to_rotation_matrix()
            .into_inner();
        let w_expect = c_n_b * earth_rate_n(lat);
        let f_expect = -(c_n_b * gravity_n(lat, h));
        let mut n = 0;
        for e in Simulator::new(&s).unwrap() {
            assert!(
                (e.rates.gyro - w_expect).amax() < 1e-19,
                "{}",
                e.rates.gyro - w_expect
            );
            assert!((e.rates.accel - f_expect).amax() < 1e-14);
            // Magnitudes: the Earth rate, and normal gravity. Above the ellipsoid the plumb line
            // curves (a north component of at most 8.08e-9 h, Groves eqn. 2.140), which adds at
            // most (8.08e-9 h)^2 / (2 g) to the magnitude.
            assert!((e.rates.gyro.norm() - OMEGA_IE).abs() < 1e-19);
            let curvature = (8.08e-9 * h).powi(2) / (2.0 * 9.7);
            let dg = e.rates.accel.norm() - normal_gravity(lat, h);
            assert!(dg > -1e-14 && dg < curvature + 1e-14, "{dg} at h = {h}");
            if let Some(inc) = e.true_increment {
                // A constant integrand integrates to itself times dt.
                assert!((inc.dtheta_b - w_expect * inc.dt).amax() < 1e-20);
                assert!((inc.dv_b - f_expect * inc.dt).amax() < 1e-15);
            }
            // The truth does not move.
            assert_eq!(e.truth.v_n, Vector3::zeros());
            assert_eq!(e.truth.pos, s.start.pos);
            n += 1;
        }
        assert_eq!(n, 6001);
    }
}

#[test]
fn static_scenario_is_ten_minutes_at_rest() {
    let s = scenario("static.toml");
    assert_eq!(s.duration(), 600.0);
    let mut s = s;
    s.imu.errors_enabled = false;
    let sim = Simulator::new(&s).unwrap();
    assert_eq!(sim.n_epochs(), 600 * 200 + 1);
    let last = sim.last().unwrap();
    assert_eq!(last.truth.t, 600.0);
    assert_eq!(last.truth.pos, s.start.pos);
    assert!(
        (last.rates.accel.norm() - normal_gravity(s.start.pos.lat, s.start.pos.h)).abs() < 1e-12
    );
}
