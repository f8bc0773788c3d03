//! One mechanization step (NED, ECEF, tangent plane) with realistic increments: a vehicle at
//! 45 deg N moving at 20 m/s, turning and accelerating, 200 Hz.

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use navd::attitude::Euler;
use navd::earth::Geodetic;
use navd::imu::ImuIncrement;
use navd::mech::{EarthFixedMech, Mechanization, NavState, NedMech};
use std::hint::black_box;

const DT: f64 = 0.005;

fn start() -> NavState {
    NavState {
        t: 0.0,
        pos: Geodetic::from_degrees(45.0, 7.0, 300.0),
        v_n: Vector3::new(15.0, 13.0, -0.2),
        q_b_n: Euler::from_degrees(2.0, -1.5, 41.0).to_quat(),
    }
}

fn increment(k: u64) -> ImuIncrement {
    // 0.1 rad/s yaw rate with some roll and pitch motion, 0.5 m/s^2 forward acceleration.
    let w = Vector3::new(0.02, -0.01, 0.1);
    let f = Vector3::new(0.5, 2.0, -9.79);
    ImuIncrement {
        t: k as f64 * DT,
        dt: DT,
        dtheta_b: w * DT,
        dv_b: f * DT,
    }
}

fn run<M: Mechanization>(c: &mut Criterion, name: &str, mut m: M) {
    let incs: Vec<ImuIncrement> = (1..=1024).map(increment).collect();
    let mut i = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            m.step(black_box(&incs[i & 1023]));
            i += 1;
        })
    });
    black_box(m.state());
}

fn bench(c: &mut Criterion) {
    let s = start();
    run(c, "ned_step", NedMech::new(&s));
    run(c, "ecef_step", EarthFixedMech::ecef(&s));
    run(c, "tangent_step", EarthFixedMech::tangent(s.pos, &s));
}

criterion_group!(benches, bench);
criterion_main!(benches);
