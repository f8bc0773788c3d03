//! Allocations on the per-sample path, counted by a global allocator once the connections are
//! set up:
//! - receiving (non-blocking, blocking on the listener, busy-polling) and the IMU source's
//!   `next` allocate nothing;
//! - publishing (loan, write, send, notify) allocates exactly what iceoryx2 0.10's own
//!   `Publisher::loan_uninit` + `send` allocate, and at most one block per sample: iceoryx2
//!   0.10 puts each loaned sample's shared state in an `Rc` (`SampleMutUninit::new` ->
//!   `ChunkMutSharedState::new` -> `ArcSyncPolicy::new`), which no public API avoids. Our
//!   layer adds nothing.
//!
//! This binary holds one test only: the counter is per thread, but other tests would share the
//! process.

mod ipc_common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::Duration;

use navd::daemon::source::ipc_imu::{IpcImuOptions, IpcImuSource};
use navd::daemon::source::{GpsTime, ImuPoll, ImuSource};
use navd::imu::{ImuSample, SampleKind};
use navd::ipc::abi::ImuSampleMsg;
use navd::ipc::{ImuPublisher, NavdNode, SolutionPublisher, SolutionSubscriber, WaitMode};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

/// Allocations made by `f`.
fn counted(f: impl FnOnce()) -> u64 {
    let before = allocations();
    f();
    allocations() - before
}

#[test]
fn the_per_sample_path_allocates_nothing_of_its_own() {
    let s = ipc_common::settings("no-alloc");
    let node = NavdNode::new(&s, "navd").unwrap();
    let publisher = SolutionPublisher::new(&node).unwrap();
    let subscriber = SolutionSubscriber::new(&node).unwrap();
    let mut source = IpcImuSource::new(
        &s,
        IpcImuOptions {
            latency_s: 0.0,
            nominal_rate_hz: 1000.0,
            wait: WaitMode::Block,
        },
    )
    .unwrap();
    let driver = ImuPublisher::new(&node).unwrap();
    let msg = ImuSampleMsg::from_sample(
        &ImuSample {
            t: 0.0,
            gyro: Default::default(),
            accel: Default::default(),
            kind: SampleKind::Increments,
        },
        0,
        1,
        GpsTime::UNKNOWN,
    );
    let solution = ipc_common::solution(1);

    // Connections are made (and allocate) on the first sends.
    for _ in 0..100 {
        publisher.publish_stamped(&solution).unwrap();
        subscriber.try_receive().unwrap().unwrap();
        driver.publish_stamped(&msg).unwrap();
        source.next(Duration::from_secs(1)).unwrap();
    }

    const N: u64 = 3000;
    let mut publish = 0;
    let mut raw = 0;
    let mut receive = 0;
    for k in 0..N {
        publish += counted(|| {
            publisher.publish_stamped(&solution).unwrap();
        });
        receive += counted(|| {
            let got = match k % 3 {
                0 => subscriber.try_receive().unwrap(),
                1 => subscriber
                    .receive(WaitMode::Block, Duration::from_secs(1))
                    .unwrap(),
                _ => subscriber
                    .receive(WaitMode::BusyPoll, Duration::from_secs(1))
                    .unwrap(),
            };
            assert!(got.is_some());
        });
        publish += counted(|| {
            driver.publish_stamped(&msg).unwrap();
        });
        receive += counted(|| {
            assert!(matches!(
                source.next(Duration::from_secs(1)).unwrap(),
                ImuPoll::Sample(_)
            ));
        });
        // iceoryx2 alone, on the same ports: loan, write, send.
        raw += counted(|| {
            let sample = publisher.publisher().loan_uninit().unwrap();
            sample.write_payload(solution).send().unwrap();
        });
        raw += counted(|| {
            let sample = driver.publisher().loan_uninit().unwrap();
            sample.write_payload(msg).send().unwrap();
        });
        subscriber.try_receive().unwrap().unwrap();
        source.next(Duration::from_secs(1)).unwrap();
    }
    assert_eq!(receive, 0);
    assert_eq!(publish, raw, "the wrapper adds no allocation to iceoryx2's");
    assert!(
        publish <= 2 * N,
        "{publish} allocations for {} sends",
        2 * N
    );
    // The counter does count.
    assert_eq!(counted(|| drop(std::hint::black_box(vec![1u8; 10]))), 1);
}
