//! Throughput of the truth simulator: epochs of the 15-minute drive (200 Hz, 8 substeps, IMU
//! errors and GNSS on), generated in memory and written to files.
//!
//! Run: `cargo bench --bench sim`. One simulated hour at 200 Hz is 720 000 epochs; divide by
//! the measured epochs per second for the time `navd-sim` needs.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use navd::sim::{Scenario, SegmentCommand, Simulator, run_to_dir};

fn drive(seconds: f64) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("config/sim/drive15.toml");
    let mut s = Scenario::from_file(&path).unwrap();
    // The first segments up to `seconds` (the drive starts with a 60 s stop: keep the moving
    // part by starting after it).
    s.segments.remove(0);
    let mut t = 0.0;
    s.segments.retain(|c| {
        t += c.duration();
        t <= seconds
    });
    assert!(
        !s.segments
            .iter()
            .all(|c| matches!(c, SegmentCommand::Static { .. }))
    );
    s
}

fn bench(c: &mut Criterion) {
    let s = drive(60.0);
    let epochs = Simulator::new(&s).unwrap().n_epochs();
    let mut g = c.benchmark_group("sim");
    g.throughput(Throughput::Elements(epochs));
    g.sample_size(10);
    g.bench_function("generate", |b| {
        b.iter(|| {
            let mut n = 0u64;
            for e in Simulator::new(black_box(&s)).unwrap() {
                n += u64::from(e.gnss.is_some()) + 1;
            }
            black_box(n)
        })
    });
    let dir = std::env::temp_dir().join(format!("navd-sim-bench-{}", std::process::id()));
    g.bench_function("generate_and_write", |b| {
        b.iter(|| run_to_dir(black_box(&s), &dir).unwrap())
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
