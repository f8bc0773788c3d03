//! Aided replay throughput, the real `navd-replay` binary end to end: navd-sim's 15-minute
//! drive (`config/sim/drive15.toml`, 180,000 IMU epochs at 200 Hz, 1 Hz GNSS) with the filter
//! of `config/replay_aided.toml` (15 states, GNSS position and velocity, ZUPT/ZARU, NHC),
//! parsing the increments and GNSS files and writing the filtered CSV at every epoch.
//!
//! The time includes process start and the automatic alignment; throughput is IMU epochs per
//! second of wall time. Cases: the default three threads, KF-GINS text in and out (the
//! comparison with KF-GINS), one thread, and without NHC.
//! `NAVD_BENCH_DIR=/some/dir` keeps the simulated files there.

use std::path::Path;
use std::process::Command;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const EPOCHS: u64 = 180_000;

fn replay(dir: &Path, config: &str, threads: &str) {
    run(
        dir,
        config,
        threads,
        &["--gnss", "gnss.csv", "--out", "filtered.csv"],
    );
}

/// The measure: KF-GINS text in (IMU increments and GNSS) and out.
fn replay_kfgins(dir: &Path) {
    run(
        dir,
        "aided.toml",
        "3",
        &[
            "--gnss",
            "gnss_kfgins.txt",
            "--out",
            "nav.txt",
            "--out-format",
            "kfgins",
        ],
    );
}

fn run(dir: &Path, config: &str, threads: &str, io: &[&str]) {
    let status = Command::new(env!("CARGO_BIN_EXE_navd-replay"))
        .current_dir(dir)
        .args([
            "--config",
            config,
            "--imu",
            "imu_increments.txt",
            "--threads",
            threads,
            "-q",
        ])
        .args(io)
        .status()
        .unwrap();
    assert!(status.success());
}

fn bench(c: &mut Criterion) {
    let root = env!("CARGO_MANIFEST_DIR");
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
    let sc =
        navd::sim::Scenario::from_file(&Path::new(root).join("config/sim/drive15.toml")).unwrap();
    navd::sim::run_to_dir(&sc, &dir).unwrap();
    let with_nhc =
        std::fs::read_to_string(Path::new(root).join("config/replay_aided.toml")).unwrap();
    std::fs::write(dir.join("aided.toml"), &with_nhc).unwrap();
    let without = with_nhc.replacen("[nhc]\nenabled = true", "[nhc]\nenabled = false", 1);
    assert_ne!(
        without, with_nhc,
        "the [nhc] section of replay_aided.toml moved"
    );
    std::fs::write(dir.join("aided_no_nhc.toml"), without).unwrap();

    let mut g = c.benchmark_group("aided_replay_drive15");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(10));
    g.throughput(Throughput::Elements(EPOCHS));
    g.bench_function("nhc_3_threads", |b| {
        b.iter(|| replay(&dir, "aided.toml", "3"))
    });
    g.bench_function("kfgins_in_out_3_threads", |b| {
        b.iter(|| replay_kfgins(&dir))
    });
    g.bench_function("nhc_1_thread", |b| {
        b.iter(|| replay(&dir, "aided.toml", "1"))
    });
    g.bench_function("no_nhc_3_threads", |b| {
        b.iter(|| replay(&dir, "aided_no_nhc.toml", "3"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
