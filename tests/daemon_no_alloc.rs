//! No heap allocation per sample after start-up: the daemon's pipeline (replayed files, the
//! real iceoryx2 solution publisher) under a counting allocator that attributes every
//! allocation to the thread that made it. Once the filter runs (after the alignment, which
//! creates the Kalman filter's state), the ingest and aiding threads allocate nothing, and
//! the mechanization thread only what iceoryx2 0.10 itself allocates to loan a sample (one
//! `Rc` per `Publisher::loan_uninit`, freed when the sample is sent; no public API avoids
//! it), counted here independently on a bare publisher.

mod daemon_common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use daemon_common::{DRIVE_IMU_KEYS, simulate_short_drive, unique_prefix};
use navd::daemon::config::DaemonConfig;
use navd::daemon::launch::pipeline_spec;
use navd::daemon::pipeline::Pipeline;

/// Which pipeline thread the current thread is (0: none of them).
const INGEST: u8 = 1;
const MECH: u8 = 2;
const AIDING: u8 = 3;

thread_local! {
    static ROLE: Cell<u8> = const { Cell::new(0) };
}

static ALLOCS: [AtomicU64; 4] = [
    AtomicU64::new(0),
    AtomicU64::new(0),
    AtomicU64::new(0),
    AtomicU64::new(0),
];

struct Counting;

// SAFETY: forwards to the system allocator; the bookkeeping neither allocates nor unwinds.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's contract is passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

fn count() {
    let role = ROLE.try_with(Cell::get).unwrap_or(0);
    ALLOCS[role as usize].fetch_add(1, Ordering::Relaxed);
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn snapshot() -> [u64; 4] {
    std::array::from_fn(|k| ALLOCS[k].load(Ordering::Relaxed))
}

#[test]
fn the_pipeline_threads_do_not_allocate_per_sample() {
    let dir = tempfile::tempdir().unwrap();
    simulate_short_drive(dir.path());
    let prefix = unique_prefix("noalloc");
    let text = format!(
        "[ipc]\nprefix = \"{prefix}\"\n[nhc]\nenabled = true\n\
         [gnss]\nsource = \"replay\"\nlever_arm_m = [0.5, 0.0, -1.2]\n\
         [gnss.replay]\nfile = \"{}\"\n\
         [imu]\nsource = \"replay\"\n{DRIVE_IMU_KEYS}\
         [imu.replay]\nfile = \"{}\"\nspeed = 4.0\n",
        dir.path().join("gnss.csv").display(),
        dir.path().join("imu_increments.txt").display(),
    );
    let cfg = DaemonConfig::parse(&text, "noalloc.toml").unwrap();
    let per_loan = iceoryx2_allocations_per_publish(&prefix);
    let mut spec = pipeline_spec(&cfg);
    // Mark each thread when it makes its part (the first thing it does).
    let (imu, aids, sink) = (spec.imu, spec.aids, spec.sink);
    spec.imu = Box::new(move || {
        ROLE.set(INGEST);
        imu()
    });
    spec.aids = Box::new(move || {
        ROLE.set(AIDING);
        aids()
    });
    spec.sink = Box::new(move || {
        ROLE.set(MECH);
        sink()
    });
    // Four times real time: the 40 s drive (levelling, heading from the GNSS course once
    // moving, GNSS and NHC updates) in 10 s.
    let mut p = Pipeline::start(spec).unwrap();
    let epochs = |p: &Pipeline| p.shared.mech.epochs.get();
    let wait_for = |p: &Pipeline, n: u64| {
        let start = Instant::now();
        while epochs(p) < n {
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "stuck at {}",
                epochs(p)
            );
            std::thread::sleep(Duration::from_millis(5));
        }
    };
    // Start-up: the first 20 s of samples (levelling at rest, heading from the GNSS course
    // once moving, the filter started); then to the end of the drive.
    wait_for(&p, 4000);
    let before = snapshot();
    let e0 = epochs(&p);
    let p0 = p.shared.mech.published.get();
    wait_for(&p, 7900);
    let after = snapshot();
    let e1 = epochs(&p);
    let p1 = p.shared.mech.published.get();
    p.stop();
    let per = |k: usize| after[k] - before[k];
    eprintln!(
        "allocations over {} samples: ingest {}, mechanization {}, aiding {}",
        e1 - e0,
        per(INGEST as usize),
        per(MECH as usize),
        per(AIDING as usize)
    );
    assert_eq!(per(INGEST as usize), 0, "the ingest thread allocated");
    // One publish per sample, and one more each time a loaded machine starves the replay past
    // the silence limit (the last solution again, flagged IMU_LOST): iceoryx2 allocates per
    // loan, so per publish. (The counters are read a moment apart.)
    let n = e1 - e0;
    let expected = (p1 - p0) * per_loan;
    let got = per(MECH as usize);
    assert!(
        got.abs_diff(expected) <= 4 * per_loan,
        "the mechanization thread allocated {got} times over {n} samples; iceoryx2's loans \
         account for {expected} ({per_loan} per publish, {} publishes)",
        p1 - p0
    );
    assert_eq!(per(AIDING as usize), 0, "the aiding thread allocated");
}

/// Allocations of one loan-write-send on a bare iceoryx2 publisher (no navd code), counted in
/// this thread.
fn iceoryx2_allocations_per_publish(prefix: &str) -> u64 {
    use iceoryx2::prelude::*;
    let node = NodeBuilder::new()
        .config(&iceoryx2::config::Config::default())
        .create::<ipc::Service>()
        .unwrap();
    let name: ServiceName = format!("{prefix}/bare").as_str().try_into().unwrap();
    let service = node
        .service_builder(&name)
        .publish_subscribe::<u64>()
        .open_or_create()
        .unwrap();
    let publisher = service.publisher_builder().create().unwrap();
    publisher.send_copy(0).unwrap();
    let before = ALLOCS[0].load(Ordering::Relaxed);
    for k in 0..100 {
        let sample = publisher.loan_uninit().unwrap();
        sample.write_payload(k).send().unwrap();
    }
    let n = ALLOCS[0].load(Ordering::Relaxed) - before;
    assert_eq!(n % 100, 0, "{n} allocations in 100 loans");
    n / 100
}
