//! One covariance propagation step of the 21-state (and 15-state) error model:
//! building `F` and `G Q G^T` at a moving state, then `P <- Phi P Phi^T + Qd` with the
//! block-sparse propagator, compared in the same run with the dense product.
//!
//! Run: `cargo bench --bench cov_propagation`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{SMatrix, Vector3};
use navd::attitude::Euler;
use navd::earth::Geodetic;
use navd::errstate::{CovPropagator, ErrorModel, Linearization, discretize_series};
use navd::imu::ImuErrorSpec;
use navd::mech::NavState;

fn setup<const N: usize>() -> (ErrorModel<N>, Linearization, SMatrix<f64, N, N>) {
    let spec: ImuErrorSpec = toml::from_str(
        "[gyro]\nbias_deg_per_h = 5.0\narw_deg_per_sqrt_h = 0.25\nbias_instability_deg_per_h = 3.5\n\
         bias_correlation_time_s = 100.0\nscale_factor_ppm = 500\n\
         [accel]\nbias_mg = 2.0\nvrw_m_per_s_per_sqrt_h = 0.03\nscale_factor_ppm = 500\n",
    )
    .unwrap();
    let model = ErrorModel::<N>::new(spec.to_si().unwrap());
    let s = NavState {
        t: 0.0,
        pos: Geodetic::from_degrees(30.5, 114.3, 20.0),
        v_n: Vector3::new(12.0, -8.0, 0.1),
        q_b_n: Euler::from_degrees(1.0, -2.0, 130.0).to_quat(),
    };
    let lin = Linearization::new(
        &s,
        Vector3::new(0.3, -0.1, -9.79),
        Vector3::new(0.001, -0.002, 0.1),
    );
    let mut p = model.sensor_p0();
    for i in 0..9 {
        p[(i, i)] = 0.1 * (i + 1) as f64;
    }
    (model, lin, p)
}

fn bench_n<const N: usize>(c: &mut Criterion) {
    let (model, lin, p0) = setup::<N>();
    let dt = 0.005;
    let mut prop = CovPropagator::<N>::for_model(&model);
    let mut p = p0;
    c.bench_function(&format!("cov_step_{N}_block_sparse (F, Qc, Phi, P)"), |b| {
        b.iter(|| {
            let f = model.f(black_box(&lin));
            let qc = model.qc(&lin);
            prop.propagate(&mut p, &f, &qc, black_box(dt));
            // Keep P bounded across iterations.
            if p[(0, 0)] > 1e6 {
                p = p0;
            }
        })
    });
    let mut p = p0;
    c.bench_function(&format!("cov_step_{N}_dense (F, Qc, Phi, P)"), |b| {
        b.iter(|| {
            let f = model.f(black_box(&lin));
            let qc = model.qc(&lin);
            let (phi, qd) = discretize_series(&f, &qc, black_box(dt));
            p = phi * p * phi.transpose() + qd;
            if p[(0, 0)] > 1e6 {
                p = p0;
            }
        })
    });
    c.bench_function(&format!("f_matrix_{N}"), |b| {
        b.iter(|| model.f(black_box(&lin)))
    });
}

fn benches(c: &mut Criterion) {
    bench_n::<21>(c);
    bench_n::<15>(c);
}

criterion_group!(cov, benches);
criterion_main!(cov);
