//! Whole free-inertial replay throughput: parse a 1-hour 200 Hz increments file (720,000
//! rows), mechanize, write every epoch as nav CSV.
//!
//! The file is generated in a temporary directory (a vehicle at rest at 45 deg N; increments
//! `dtheta = c_n_b w_ie_n dt`, `dv = -c_n_b g_n dt`, written losslessly). Set
//! `NAVD_BENCH_DIR=/some/dir` to generate the files there and keep them (for timing the
//! `navd-replay` binary on the same file).

#[path = "../../tests/common/mod.rs"]
mod common;

use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use navd::formats::{
    ImuFormat, ImuFormatChoice, ImuReader, ImuWriter, NavFormat, NavWriter, NonFinitePolicy,
};
use navd::mech::MechKind;
use navd::replay::{FreeInertial, InputEvent, Replay, ReplayOptions, Threaded, ThreadedSink};

const DT: f64 = 0.005;
const ROWS: u64 = 720_000;

fn write_inputs(dir: &Path) -> common::AtRest {
    let rest = common::AtRest::new(45.0, 7.0, 300.0, [1.0, -2.0, 30.0], 0.0);
    let mut w =
        ImuWriter::create(dir.join("imu_increments.csv"), ImuFormat::CsvIncrements).unwrap();
    for s in rest.increments(DT, ROWS) {
        w.write(&s).unwrap();
    }
    w.flush().unwrap();
    let cfg = "[init]\nt_s = 0.0\nlat_deg = 45.0\nlon_deg = 7.0\nh_m = 300.0\n\
               v_n_mps = [0.0, 0.0, 0.0]\nroll_deg = 1.0\npitch_deg = -2.0\nyaw_deg = 30.0\n\
               [mechanization]\nframe = \"ned\"\n";
    std::fs::write(dir.join("replay.toml"), cfg).unwrap();
    rest
}

/// One whole replay with 1, 2 (reader thread) or 3 (reader and writer threads) threads.
fn replay_once(dir: &Path, kind: MechKind, threads: u8) -> u64 {
    let rest = common::AtRest::new(45.0, 7.0, 300.0, [1.0, -2.0, 30.0], 0.0);
    let reader = ImuReader::open(
        dir.join("imu_increments.csv"),
        ImuFormatChoice::Auto,
        NonFinitePolicy::Pass,
    )
    .unwrap();
    let writer = NavWriter::create(dir.join("nav.csv"), NavFormat::Csv).unwrap();
    let nav = FreeInertial::new(kind, &rest.state(0.0));
    let events = reader.map(|r| r.map(InputEvent::from));
    let opts = ReplayOptions::default();
    let s = match threads {
        1 => Replay::new(nav, writer, opts).run(events),
        2 => Replay::new(nav, writer, opts).run(Threaded::spawn(events).unwrap()),
        _ => Replay::new(nav, ThreadedSink::spawn(writer).unwrap(), opts)
            .run(Threaded::spawn(events).unwrap()),
    }
    .unwrap();
    assert_eq!(s.epochs, ROWS);
    s.epochs
}

fn read_only(dir: &Path) -> u64 {
    let reader = ImuReader::open(
        dir.join("imu_increments.csv"),
        ImuFormatChoice::Auto,
        NonFinitePolicy::Pass,
    )
    .unwrap();
    let mut n = 0;
    for r in reader {
        std::hint::black_box(r.unwrap());
        n += 1;
    }
    assert_eq!(n, ROWS);
    n
}

fn write_only(dir: &Path) -> u64 {
    let rest = common::AtRest::new(45.0, 7.0, 300.0, [1.0, -2.0, 30.0], 0.0);
    let mut w = NavWriter::create(dir.join("nav_w.csv"), NavFormat::Csv).unwrap();
    let mut s = rest.state(0.0);
    for k in 1..=ROWS {
        s.t = k as f64 * DT;
        w.write_state(std::hint::black_box(&s)).unwrap();
    }
    w.flush().unwrap();
    ROWS
}

fn bench(c: &mut Criterion) {
    let tmp;
    let dir = match std::env::var_os("NAVD_BENCH_DIR") {
        Some(d) => {
            std::fs::create_dir_all(&d).unwrap();
            std::path::PathBuf::from(d)
        }
        None => {
            tmp = tempfile::tempdir().unwrap();
            tmp.path().to_path_buf()
        }
    };
    write_inputs(&dir);
    let mut g = c.benchmark_group("replay_1h_200hz");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(12));
    g.throughput(Throughput::Elements(ROWS));
    for (name, kind) in [
        ("ned", MechKind::Ned),
        ("ecef", MechKind::Ecef),
        ("tangent", MechKind::Tangent),
    ] {
        g.bench_function(format!("{name}_3_threads"), |b| {
            b.iter(|| replay_once(&dir, kind, 3))
        });
    }
    g.bench_function("ned_2_threads", |b| {
        b.iter(|| replay_once(&dir, MechKind::Ned, 2))
    });
    g.bench_function("ned_1_thread", |b| {
        b.iter(|| replay_once(&dir, MechKind::Ned, 1))
    });
    // The parts, for the breakdown: parsing alone, formatting and writing alone.
    g.bench_function("read_only", |b| b.iter(|| read_only(&dir)));
    g.bench_function("write_only", |b| b.iter(|| write_only(&dir)));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
