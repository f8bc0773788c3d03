//! Bad IMU input never panics and never puts a non-finite value into the state.

mod common;

use nalgebra::Vector3;
use navd::imu::{ImuLimits, ImuSample, IncrementBuilder, SampleKind};
use navd::mech::{AnyMech, MechKind, Mechanization};
use proptest::prelude::*;

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -20.0..20.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => -1e300..1e300f64,
        1 => Just(0.0),
    ]
}

fn sample() -> impl Strategy<Value = (f64, [f64; 3], [f64; 3], bool)> {
    (
        prop_oneof![8 => 0.0..0.02f64, 1 => Just(0.0), 1 => -1.0..0.0f64, 1 => 0.5..3.0f64, 1 => Just(f64::NAN)],
        [value(), value(), value()],
        [value(), value(), value()],
        any::<bool>(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn random_imu_streams_never_corrupt_the_state(stream in prop::collection::vec(sample(), 1..400)) {
        for kind in [MechKind::Ned, MechKind::Ecef, MechKind::Tangent] {
            let start = common::rest_state(45.0, 7.0, 100.0, [0.0, 0.0, 30.0]);
            let mut mech = AnyMech::new(kind, &start);
            let mut builder = IncrementBuilder::new(ImuLimits::default());
            let mut t = 0.0;
            let mut errors = 0u64;
            for &(dt, g, a, rates) in &stream {
                t += dt;
                let s = ImuSample {
                    t,
                    gyro: Vector3::from(g),
                    accel: Vector3::from(a),
                    kind: if rates { SampleKind::Rates } else { SampleKind::Increments },
                };
                match builder.push(&s) {
                    Ok(Some(inc)) => mech.step(&inc),
                    Ok(None) => {}
                    Err(_) => errors += 1,
                }
                let st = mech.state();
                prop_assert!(st.pos.lat.is_finite() && st.pos.lon.is_finite() && st.pos.h.is_finite());
                prop_assert!(st.v_n.iter().all(|x| x.is_finite()));
                prop_assert!(st.q_b_n.coords.iter().all(|x| x.is_finite()));
                if t.is_nan() {
                    t = 0.0;
                }
            }
            prop_assert_eq!(builder.rejects().total(), errors);
        }
    }
}

#[test]
fn a_non_finite_increment_that_reaches_the_mechanization_is_discarded() {
    let start = common::rest_state(10.0, 0.0, 0.0, [0.0, 0.0, 0.0]);
    for kind in [MechKind::Ned, MechKind::Ecef, MechKind::Tangent] {
        let mut mech = AnyMech::new(kind, &start);
        let before = mech.state();
        mech.step(&navd::imu::ImuIncrement {
            t: 0.01,
            dt: 0.01,
            dtheta_b: Vector3::new(f64::NAN, 0.0, 0.0),
            dv_b: Vector3::zeros(),
        });
        assert_eq!(mech.state(), before, "{kind:?}");
        assert_eq!(mech.rejected_steps(), 1);
    }
}
