//! One Kalman measurement update of the 15-state filter (`navd::filter::update::kalman_update`:
//! products over H's non-zero columns, the Joseph form as rank-M updates), compared in the
//! same run with the textbook Joseph form `(I - K H) P (I - K H)^T + K R K^T` in dense
//! products, for the measurement shapes the filter fuses most: a 3-row GNSS position
//! (position and attitude columns, the lever arm), a 2-row vehicle constraint (velocity and
//! attitude) and a 3-row ZUPT (velocity).
//!
//! Run: `cargo bench --bench kalman_update`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{SMatrix, SVector};
use navd::filter::update::{Innovation, kalman_update};

const N: usize = 15;

/// A symmetric positive definite prior.
fn prior() -> SMatrix<f64, N, N> {
    let l = SMatrix::<f64, N, N>::from_fn(|i, j| ((i * 7 + j * 3) % 11) as f64 * 0.01 - 0.05);
    let p = l * l.transpose() + SMatrix::<f64, N, N>::identity() * 0.1;
    0.5 * (p + p.transpose())
}

/// `H` with the given non-zero columns per row (a deterministic fill).
fn h_of<const M: usize>(cols: &[&[usize]; M]) -> SMatrix<f64, M, N> {
    let mut h = SMatrix::<f64, M, N>::zeros();
    for (m, row) in cols.iter().enumerate() {
        for (k, &c) in row.iter().enumerate() {
            h[(m, c)] = 1.0 - 0.3 * k as f64 + 0.1 * m as f64;
        }
    }
    h
}

fn textbook<const M: usize>(
    p: &mut SMatrix<f64, N, N>,
    dx: &mut SVector<f64, N>,
    inn: &Innovation<M, N>,
) {
    let s = inn.h * *p * inn.h.transpose() + inn.r;
    let k = *p * inn.h.transpose() * s.try_inverse().unwrap();
    let i_kh = SMatrix::<f64, N, N>::identity() - k * inn.h;
    *dx += k * (inn.y - inn.h * *dx);
    *p = i_kh * *p * i_kh.transpose() + k * inn.r * k.transpose();
}

fn case<const M: usize>(c: &mut Criterion, name: &str, cols: &[&[usize]; M]) {
    let p0 = prior();
    let inn = Innovation {
        y: SVector::<f64, M>::from_fn(|i, _| 0.1 * (i + 1) as f64),
        h: h_of(cols),
        r: SMatrix::<f64, M, M>::identity() * 0.04,
    };
    c.bench_function(&format!("update_{name}_navd"), |b| {
        b.iter(|| {
            let (mut p, mut dx) = (p0, SVector::<f64, N>::zeros());
            kalman_update(&mut p, &mut dx, black_box(&inn), f64::INFINITY);
            black_box((p, dx))
        })
    });
    c.bench_function(&format!("update_{name}_textbook_dense"), |b| {
        b.iter(|| {
            let (mut p, mut dx) = (p0, SVector::<f64, N>::zeros());
            textbook(&mut p, &mut dx, black_box(&inn));
            black_box((p, dx))
        })
    });
}

fn benches(c: &mut Criterion) {
    case::<3>(
        c,
        "gnss_position",
        &[&[0, 6, 7, 8], &[1, 6, 7, 8], &[2, 6, 7, 8]],
    );
    case::<2>(c, "nhc", &[&[3, 4, 5, 6, 7, 8], &[3, 4, 5, 6, 7, 8]]);
    case::<3>(c, "zupt", &[&[3], &[4], &[5]]);
}

criterion_group!(g, benches);
criterion_main!(g);
