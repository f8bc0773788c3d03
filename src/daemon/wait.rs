//! How a thread waits for the next item of a hand-off (the IMU queue, the record queue, an
//! iceoryx2 subscriber): blocking, busy-polling, or spinning for a while and then blocking.
//!
//! - **Block**: the consumer parks (`futex` wait) until the producer wakes it. Costs nothing
//!   while idle; each wake-up of a sleeping thread costs a system call in the producer and a
//!   scheduler wake-up in the consumer (tens of microseconds on a small virtual machine).
//! - **Spin**: the consumer polls in a loop (`spin_loop` hint). Lowest latency, a whole core per
//!   spinning thread; on a machine with fewer cores than spinning threads it is worse than
//!   blocking, because a spinner can hold the core its producer needs.
//! - **Hybrid**: spin for `spin` (e.g. 50 us, a little longer than the usual gap between two
//!   items in a burst), then block.
//!
//! The producer calls [`Wake::wake`] after each push: a fence and a load when the consumer is
//! awake, and a `futex` wake (std's parker) only when it is parked.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::Thread;
use std::time::{Duration, Instant};

use serde::Deserialize;

/// A waiting strategy (configuration `wait = "block" | "spin" | "hybrid"`, `spin_us`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WaitKind {
    /// Park until woken.
    #[default]
    Block,
    /// Poll in a loop.
    Spin,
    /// Poll for `spin_us`, then park.
    Hybrid,
}

/// A waiting strategy with its spin time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WaitMode {
    /// Which strategy.
    pub kind: WaitKind,
    /// How long `Hybrid` spins before it parks.
    pub spin: Duration,
}

impl Default for WaitMode {
    fn default() -> Self {
        Self {
            kind: WaitKind::Block,
            spin: Duration::from_micros(50),
        }
    }
}

/// The producer's handle to wake one consumer thread.
#[derive(Debug, Clone)]
pub struct Wake {
    thread: Arc<std::sync::OnceLock<Thread>>,
    parks: bool,
    parked: Arc<AtomicBool>,
}

/// The consumer's side: waits, in its mode, until a condition holds.
#[derive(Debug)]
pub struct Waiter {
    mode: WaitMode,
    thread: Arc<std::sync::OnceLock<Thread>>,
    parked: Arc<AtomicBool>,
}

/// A connected pair; call [`Waiter::register`] from the consumer thread before waiting.
pub fn pair(mode: WaitMode) -> (Wake, Waiter) {
    let thread = Arc::new(std::sync::OnceLock::new());
    let parked = Arc::new(AtomicBool::new(false));
    (
        Wake {
            thread: thread.clone(),
            parks: mode.kind != WaitKind::Spin,
            parked: parked.clone(),
        },
        Waiter {
            mode,
            thread,
            parked,
        },
    )
}

impl Wake {
    /// Wakes the consumer if it is parked (no-op for a spinning consumer).
    #[inline]
    pub fn wake(&self) {
        if !self.parks {
            return;
        }
        // Orders the caller's push before the read of `parked` (the consumer orders its
        // `parked = true` before its last check the same way): one of the two sees the other.
        std::sync::atomic::fence(Ordering::SeqCst);
        if self.parked.load(Ordering::Relaxed) {
            if let Some(t) = self.thread.get() {
                t.unpark();
            }
        }
    }
}

impl Waiter {
    /// Binds the waiter to the calling thread (the consumer).
    pub fn register(&self) {
        let _ = self.thread.set(std::thread::current());
    }

    /// The mode.
    pub fn mode(&self) -> WaitMode {
        self.mode
    }

    /// Waits until `ready()` is true or `timeout` has passed; returns the last `ready()`.
    #[inline]
    pub fn wait_until(&self, mut ready: impl FnMut() -> bool, timeout: Duration) -> bool {
        if ready() {
            return true;
        }
        let start = Instant::now();
        let deadline = start + timeout;
        let spin_until = match self.mode.kind {
            WaitKind::Spin => deadline,
            WaitKind::Hybrid => start + self.mode.spin.min(timeout),
            WaitKind::Block => start,
        };
        while Instant::now() < spin_until {
            if ready() {
                return true;
            }
            std::hint::spin_loop();
        }
        loop {
            let now = Instant::now();
            if now >= deadline {
                return ready();
            }
            // Announce the park before the last check, so that a push after the check
            // wakes us (the producer reads `parked` after its push).
            self.parked.store(true, Ordering::SeqCst);
            if ready() {
                self.parked.store(false, Ordering::Relaxed);
                return true;
            }
            std::thread::park_timeout(deadline - now);
            self.parked.store(false, Ordering::Relaxed);
            if ready() {
                return true;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU64;

    fn hand_over(kind: WaitKind) {
        let (wake, waiter) = pair(WaitMode {
            kind,
            spin: Duration::from_micros(20),
        });
        let n = Arc::new(AtomicU64::new(0));
        let n2 = n.clone();
        let consumer = std::thread::spawn(move || {
            waiter.register();
            let mut seen = 0;
            while seen < 1000 {
                assert!(
                    waiter.wait_until(|| n2.load(Ordering::Acquire) > seen, Duration::from_secs(5)),
                    "a wake-up was lost"
                );
                seen = n2.load(Ordering::Acquire);
            }
            seen
        });
        for _ in 0..1000 {
            n.fetch_add(1, Ordering::Release);
            wake.wake();
            if n.load(Ordering::Relaxed) % 100 == 0 {
                std::thread::sleep(Duration::from_micros(200));
            }
        }
        assert_eq!(consumer.join().unwrap(), 1000);
    }

    #[test]
    fn no_wake_up_is_lost_in_any_mode() {
        hand_over(WaitKind::Block);
        hand_over(WaitKind::Spin);
        hand_over(WaitKind::Hybrid);
    }

    #[test]
    fn a_wait_without_a_producer_times_out() {
        let (_wake, waiter) = pair(WaitMode::default());
        waiter.register();
        let t = Instant::now();
        assert!(!waiter.wait_until(|| false, Duration::from_millis(20)));
        assert!(t.elapsed() >= Duration::from_millis(20));
    }
}
