//! WGS-84 Earth model against published values and independent computations.

use nalgebra::Vector3;
use navd::earth::gravity::{gravity_n_position_jacobian, normal_gravity_height_gradient};
use navd::earth::wgs84::{A, B, GM, OMEGA_IE};
use navd::earth::*;

#[test]
fn normal_gravity_equals_published_equator_and_pole_values() {
    // WGS-84 (TR8350.2 table 3.4): 9.7803253359 at the equator, 9.8321849378 at the poles.
    assert!((normal_gravity(0.0, 0.0) - 9.780_325_335_9).abs() < 1e-10);
    assert!((normal_gravity(std::f64::consts::FRAC_PI_2, 0.0) - 9.832_184_937_8).abs() < 1e-10);
    assert!((normal_gravity(-std::f64::consts::FRAC_PI_2, 0.0) - 9.832_184_937_8).abs() < 1e-10);
}

#[test]
fn free_air_gradient_is_about_3_086e_minus_6() {
    // The textbook free-air gradient is 0.3086 mGal/m = 3.086e-6 s^-2.
    let g = normal_gravity_height_gradient(45f64.to_radians(), 0.0);
    assert!((g + 3.086e-6).abs() < 0.005e-6, "{g}");
    // and the finite difference of the height formula agrees with its derivative
    let fd = (normal_gravity(0.3, 1.0) - normal_gravity(0.3, -1.0)) / 2.0;
    assert!((fd - normal_gravity_height_gradient(0.3, 0.0)).abs() < 1e-12);
}

#[test]
fn radii_match_published_values() {
    // Meridian radius at the equator a(1-e^2) = 6335439.327 m; at the pole both radii equal the
    // polar radius of curvature a^2/b = 6399593.626 m (TR8350.2 table 3.3).
    let r0 = radii(0.0);
    assert!((r0.r_m - 6_335_439.327).abs() < 1e-3);
    assert!((r0.r_n - A).abs() < 1e-9);
    let rp = radii(std::f64::consts::FRAC_PI_2);
    assert!((rp.r_m - 6_399_593.626).abs() < 1e-3);
    assert!((rp.r_n - 6_399_593.626).abs() < 1e-3);
    assert!((rp.r_n - A * A / B).abs() < 1e-6);
}

#[test]
fn ecef_of_reference_points() {
    let p = geodetic_to_ecef(&Geodetic::from_degrees(0.0, 0.0, 0.0));
    assert!((p - Vector3::new(A, 0.0, 0.0)).norm() < 1e-9);
    let p = geodetic_to_ecef(&Geodetic::from_degrees(90.0, 0.0, 0.0));
    assert!((p - Vector3::new(0.0, 0.0, B)).norm() < 1e-6);
    let p = geodetic_to_ecef(&Geodetic::from_degrees(0.0, 90.0, 1000.0));
    assert!((p - Vector3::new(0.0, A + 1000.0, 0.0)).norm() < 1e-6);
    // A published example (Hofmann-Wellenhof, Lichtenegger, Collins, GPS Theory and Practice,
    // 5th ed., section 10.2.1): lat 47.0641 deg... here the point at 45 deg N, 0 E, h = 0:
    // x = z / (1 - e^2) at 45 deg because tan(lat) = z / ((1-e^2) p).
    let p = geodetic_to_ecef(&Geodetic::from_degrees(45.0, 0.0, 0.0));
    assert!((p.z / (p.x * (1.0 - navd::earth::wgs84::E2)) - 1.0).abs() < 1e-15);
    // Distance from the centre at 45 deg on the ellipsoid: 6367489.54 m (geocentric radius).
    assert!((p.norm() - 6_367_489.544).abs() < 1e-2, "{}", p.norm());
}

/// One unit in the last place of an f64 ECEF coordinate between 4194 km and 8389 km (2^-30 m).
const ULP_AT_EARTH_RADIUS: f64 = 9.313_225_746_154_785e-10;

#[test]
fn geodetic_ecef_round_trip_is_at_f64_resolution_over_the_globe() {
    // Geodetic -> ECEF -> geodetic over the globe, heights -1 km .. 100 km, errors in metres.
    // The conversion cannot be better than the rounding of the ECEF coordinates it passes
    // through (one ulp = 0.93 nm; the forward conversion alone rounds by up to 2 ulp): the
    // bound is 1e-9 m on average and 5 ulp at worst.
    let (mut worst, mut sum, mut n) = (0.0f64, 0.0f64, 0usize);
    for ilat in -900i32..=900 {
        for &lon_deg in &[-179.9, -120.0, -45.0, 0.0, 33.3, 90.0, 150.0, 180.0] {
            for &h in &[-1000.0, -10.0, 0.0, 1.0, 500.0, 8848.0, 20_000.0, 100_000.0] {
                let lat_deg = (ilat as f64 / 10.0 + 0.0137).min(90.0);
                let g = Geodetic::from_degrees(lat_deg, lon_deg, h);
                let back = ecef_to_geodetic(&geodetic_to_ecef(&g));
                let r = radii(g.lat);
                let d_lon = navd::attitude::wrap_pi(back.lon - g.lon);
                let err = Vector3::new(
                    (back.lat - g.lat) * (r.r_m + h),
                    d_lon * (r.r_n + h) * g.lat.cos(),
                    back.h - h,
                )
                .norm();
                worst = worst.max(err);
                sum += err;
                n += 1;
            }
        }
    }
    let mean = sum / n as f64;
    assert!(mean < 1e-9, "mean round trip {mean} m");
    assert!(
        worst <= 5.0 * ULP_AT_EARTH_RADIUS,
        "worst round trip {worst} m"
    );
    eprintln!("round trip: mean {mean:.2e} m, worst {worst:.2e} m");
}

#[test]
fn ned_rotation_is_orthonormal_and_points_down_to_the_ellipsoid_normal() {
    let p = Geodetic::from_degrees(37.7, -122.4, 50.0);
    let c = c_n_e(p.lat, p.lon);
    assert!((c * c.transpose() - nalgebra::Matrix3::identity()).norm() < 1e-15);
    assert!((c.determinant() - 1.0).abs() < 1e-15);
    // Moving 1 m along "down" lowers the height by 1 m.
    let r = geodetic_to_ecef(&p) + c * Vector3::new(0.0, 0.0, 1.0);
    assert!((ecef_to_geodetic(&r).h - (p.h - 1.0)).abs() < 1e-8);
    // Moving 1 m north raises latitude by 1/(R_M + h).
    let r = geodetic_to_ecef(&p) + c * Vector3::new(1.0, 0.0, 0.0);
    let dl = ecef_to_geodetic(&r).lat - p.lat;
    assert!((dl * (radii(p.lat).r_m + p.h) - 1.0).abs() < 1e-6);
}

#[test]
fn tangent_frame_round_trip_and_origin() {
    let o = Geodetic::from_degrees(45.0, 10.0, 200.0);
    let tf = TangentFrame::new(o);
    assert!(tf.from_ecef(&geodetic_to_ecef(&o)).norm() < 1e-9);
    let r = Vector3::new(1234.5, -987.6, -55.0);
    assert!((tf.from_ecef(&tf.to_ecef(&r)) - r).norm() < 1e-9);
}

#[test]
fn earth_rate_in_ned_has_the_earth_rate_magnitude_and_lies_in_the_meridian() {
    let w = earth_rate_n(0.7);
    assert!((w.norm() - OMEGA_IE).abs() < 1e-20);
    assert_eq!(w.y, 0.0);
    // Same vector as the ECEF Earth rate rotated into NED.
    let w2 = c_e_n(0.7, 1.3) * earth_rate_e();
    assert!((w - w2).norm() < 1e-20);
}

#[test]
fn transport_rate_equals_finite_difference_of_the_ned_frame() {
    // Move east at 100 m/s and north at 50 m/s for 1 s; the NED frame rotation seen from ECEF
    // must equal w_en_n.
    let p0 = Geodetic::from_degrees(50.0, 5.0, 1000.0);
    let v_n = Vector3::new(50.0, 100.0, -3.0);
    let r = radii(p0.lat);
    let dt = 1e-3;
    let p1 = Geodetic {
        lat: p0.lat + v_n.x / (r.r_m + p0.h) * dt,
        lon: p0.lon + v_n.y / ((r.r_n + p0.h) * p0.lat.cos()) * dt,
        h: p0.h - v_n.z * dt,
    };
    let c0 = c_n_e(p0.lat, p0.lon);
    let c1 = c_n_e(p1.lat, p1.lon);
    // c1 = c0 (I + [w_en_n x] dt)
    let d = (c0.transpose() * c1 - nalgebra::Matrix3::identity()) / dt;
    let w_fd = Vector3::new(d[(2, 1)], d[(0, 2)], d[(1, 0)]);
    let pm = Geodetic {
        lat: 0.5 * (p0.lat + p1.lat),
        ..p0
    };
    let w = transport_rate_n(&radii(pm.lat), pm.lat.tan(), p0.h, &v_n);
    // Rounding in (c0^T c1 - I) / dt limits the finite difference to about 1e-8 relative.
    assert!((w - w_fd).norm() < 1e-6 * w.norm(), "{w} vs {w_fd}");
}

#[test]
fn gravity_equals_gravitation_minus_centrifugal_for_a_j2_earth() {
    // Independent check of Somigliana's formula: J2 gravitation minus the centrifugal term
    // (eqn. 11.14) is gravity; the two agree to the size of the neglected J4 term (about 1e-4 m/s^2, largest at
    // the poles), i.e. to 15 ppm.
    for ilat in (-90..=90).step_by(15) {
        let p = Geodetic::from_degrees(ilat as f64, 25.0, 0.0);
        let r = geodetic_to_ecef(&p);
        let g_j2 = c_e_n(p.lat, p.lon) * gravity_from_gravitation(&gravitation_j2(&r), &r);
        let g = gravity_n(p.lat, p.h);
        assert!(
            (g_j2 - g).norm() < 1.5e-4,
            "lat {ilat}: {}",
            (g_j2 - g).norm()
        );
    }
}

#[test]
fn north_gravity_above_the_ellipsoid_matches_the_j2_field() {
    // The plumb line curves with height: compare the change of the north component between
    // 0 and 10 km with that of the J2 model.
    for &lat_deg in &[20.0, 45.0, 70.0] {
        let north = |h: f64| {
            let p = Geodetic::from_degrees(lat_deg, 0.0, h);
            let r = geodetic_to_ecef(&p);
            (c_e_n(p.lat, p.lon) * gravity_from_gravitation(&gravitation_j2(&r), &r)).x
        };
        let dj2 = north(10_000.0) - north(0.0);
        let p = Geodetic::from_degrees(lat_deg, 0.0, 10_000.0);
        let dn = gravity_n(p.lat, p.h).x;
        assert!(
            (dn - dj2).abs() < 0.1 * dj2.abs(),
            "{lat_deg}: {dn} vs {dj2}"
        );
    }
}

#[test]
fn gravitation_gradient_in_ned_is_diag_1_1_minus_2_times_minus_g_over_r() {
    // Eqn. 11.20: for the central field at p_n = [0, 0, -R], dG/dp = -GM/R^3 diag(1, 1, -2).
    let p = Geodetic::from_degrees(30.0, 40.0, 0.0);
    let r = geodetic_to_ecef(&p);
    // Resolve in the geocentric NED frame (down through the centre) so that p_n = [0,0,-R].
    let lat_c = (r.z / r.xy().norm()).atan();
    let c = c_e_n(lat_c, p.lon);
    let grad_n = c * gravitation_gradient_central(&r) * c.transpose();
    let rr = r.norm();
    let expect = -GM / rr.powi(3) * nalgebra::Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -2.0));
    assert!((grad_n - expect).norm() < 1e-18, "{grad_n}");
    // and the gradient is the derivative of the central gravitation (finite difference)
    let d = Vector3::new(3.0, -2.0, 5.0);
    let fd = (gravitation_central(&(r + d)) - gravitation_central(&(r - d))) / 2.0;
    assert!((fd - gravitation_gradient_central(&r) * d).norm() < 1e-14);
}

#[test]
fn gravity_position_jacobian_is_the_vertical_instability_term() {
    // d g_D / d r_D = +2 g / R to within the ellipsoid's flattening (eqn. 11.21).
    let lat = 45f64.to_radians();
    let j = gravity_n_position_jacobian(lat, 0.0);
    let r = radii(lat);
    let rg = (r.r_m * r.r_n).sqrt();
    let expect = 2.0 * normal_gravity(lat, 0.0) / rg;
    assert!(
        (j[(2, 2)] / expect - 1.0).abs() < 5e-3,
        "{} vs {expect}",
        j[(2, 2)]
    );
    // and it is the derivative of gravity_n with height (finite difference)
    let fd = (gravity_n(lat, -1.0) - gravity_n(lat, 1.0)) / 2.0; // d/d r_D = -d/dh
    assert!((fd - j.column(2)).norm() < 1e-12);
}
