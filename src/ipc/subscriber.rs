//! Typed subscribers with the three ways of waiting for the next sample.
//!
//! - [`WaitMode::Block`]: sleep in the kernel on the event service's listener
//!   (`Listener::timed_wait`, a `recv` with timeout on a Unix datagram socket) until a
//!   publisher notifies or the timeout passes. Costs a wake-up (some microseconds) but no CPU.
//! - [`WaitMode::BusyPoll`]: call `Subscriber::receive` in a loop until a sample comes or the
//!   timeout passes. Lowest latency; burns a core.
//! - [`WaitMode::SpinThenBlock`]: poll for a while, then block: cheap when samples come at a
//!   steady rate and the spin covers the jitter.
//!
//! A single subscriber does not need a WaitSet: the listener's `timed_wait` is the blocking
//! primitive, and it allocates nothing, whereas `WaitSet::wait_and_process_once_with_timeout`
//! collects the triggered descriptors in a new `Vec` on every call. To wait on several services
//! at once (as `navd-echo` does), attach [`TopicSubscriber::listener`]s to a `WaitSet` and
//! call [`TopicSubscriber::drain_notifications`] when woken.
//!
//! Receiving copies the payload out of shared memory and releases the sample at once; it
//! allocates nothing.

use std::sync::Arc;
use std::time::{Duration, Instant};

use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::{PortFactory, ipc};
use iceoryx2::service::port_factory::{event, publish_subscribe};
use serde::Deserialize;

use super::abi::{GnssFixMsg, ImuSampleMsg, NavSolution, NavStatus};
use super::error::IpcError;
use super::message::Message;
use super::node::NavdNode;
use super::service::{open_event, open_pubsub};

/// Subscriber of IMU samples (`<prefix>/imu`), for navd's IMU source.
pub type ImuSubscriber = TopicSubscriber<ImuSampleMsg>;
/// Subscriber of GNSS fixes (`<prefix>/gnss`), for navd's aiding source.
pub type GnssSubscriber = TopicSubscriber<GnssFixMsg>;
/// Subscriber of solutions (`<prefix>/solution`); clients use [`super::client::SolutionClient`].
pub type SolutionSubscriber = TopicSubscriber<NavSolution>;
/// Subscriber of status messages (`<prefix>/status`).
pub type StatusSubscriber = TopicSubscriber<NavStatus>;

/// How to wait for a sample. In a TOML file: `"block"`, `"busy_poll"` or
/// `{ spin_then_block = { spin_us = 50 } }`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum WaitMode {
    /// Block on the event service's listener.
    #[default]
    Block,
    /// Poll the subscriber until a sample comes or the timeout passes.
    BusyPoll,
    /// Poll for `spin_us` microseconds (at most the timeout), then block.
    SpinThenBlock {
        /// How long to poll before blocking (us).
        spin_us: u64,
    },
}

/// A subscriber of `T` on its topic's service, with a listener of the event service of the
/// same name (unless created with [`TopicSubscriber::new_polling`]). Not `Send`: create it in
/// the thread that receives.
#[derive(Debug)]
pub struct TopicSubscriber<T: Message> {
    // Ports before their factories (fields drop in order).
    subscriber: Subscriber<ipc::Service, T, ()>,
    listener: Option<Listener<ipc::Service>>,
    pubsub: publish_subscribe::PortFactory<ipc::Service, T, ()>,
    _event: Option<event::PortFactory<ipc::Service>>,
    service: Arc<str>,
}

impl<T: Message> TopicSubscriber<T> {
    /// Opens (or creates) the service and its event service; a subscriber with the buffer of
    /// the settings (and the service's history) and a listener.
    pub fn new(node: &NavdNode) -> Result<Self, IpcError> {
        Self::build(node, true)
    }

    /// A subscriber without a listener, for a consumer that only polls
    /// ([`TopicSubscriber::try_receive`]); waiting with it falls back to polling.
    pub fn new_polling(node: &NavdNode) -> Result<Self, IpcError> {
        Self::build(node, false)
    }

    fn build(node: &NavdNode, with_listener: bool) -> Result<Self, IpcError> {
        let (name, pubsub) = open_pubsub::<T>(node)?;
        let buffer = node.settings().topic(T::TOPIC).subscriber_buffer;
        let port_err = |port: &'static str, reason: String| IpcError::Port {
            service: name.clone(),
            port,
            reason,
        };
        let subscriber = pubsub
            .subscriber_builder()
            .buffer_size(buffer)
            .create()
            .map_err(|e| port_err("subscriber", format!("{e}")))?;
        let (event, listener) = if with_listener {
            let event = open_event::<T>(node)?;
            let listener = event
                .listener_builder()
                .create()
                .map_err(|e| port_err("listener", format!("{e}")))?;
            (Some(event), Some(listener))
        } else {
            (None, None)
        };
        Ok(Self {
            subscriber,
            listener,
            pubsub,
            _event: event,
            service: name.into(),
        })
    }

    /// The service name (`<prefix>/<topic>`).
    pub fn service(&self) -> &str {
        &self.service
    }

    /// The oldest sample in the buffer, without waiting.
    #[inline]
    pub fn try_receive(&self) -> Result<Option<T>, IpcError> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => Ok(Some(*sample.payload())),
            Ok(None) => Ok(None),
            Err(source) => Err(IpcError::Receive {
                service: Arc::clone(&self.service),
                source,
            }),
        }
    }

    /// The next sample, waiting at most `timeout` as `mode` says; `None` on timeout (or when a
    /// signal interrupted the wait, so that the caller can look at its shutdown flag). A
    /// sample already in the buffer is returned at once, whatever the timeout.
    pub fn receive(&self, mode: WaitMode, timeout: Duration) -> Result<Option<T>, IpcError> {
        if let Some(x) = self.try_receive()? {
            return Ok(Some(x));
        }
        let start = Instant::now();
        let deadline = start
            .checked_add(timeout)
            .unwrap_or(start + Duration::from_secs(1 << 30));
        match mode {
            WaitMode::Block => self.block_until(deadline),
            WaitMode::BusyPoll => self.poll_until(deadline),
            WaitMode::SpinThenBlock { spin_us } => {
                let spin_end = start + Duration::from_micros(spin_us).min(timeout);
                match self.poll_until(spin_end)? {
                    Some(x) => Ok(Some(x)),
                    None => self.block_until(deadline),
                }
            }
        }
    }

    /// [`WaitMode::Block`].
    pub fn receive_blocking(&self, timeout: Duration) -> Result<Option<T>, IpcError> {
        self.receive(WaitMode::Block, timeout)
    }

    /// [`WaitMode::BusyPoll`].
    pub fn receive_busy(&self, timeout: Duration) -> Result<Option<T>, IpcError> {
        self.receive(WaitMode::BusyPoll, timeout)
    }

    fn poll_until(&self, deadline: Instant) -> Result<Option<T>, IpcError> {
        loop {
            if let Some(x) = self.try_receive()? {
                return Ok(Some(x));
            }
            if Instant::now() >= deadline {
                return Ok(None);
            }
            std::hint::spin_loop();
        }
    }

    fn block_until(&self, deadline: Instant) -> Result<Option<T>, IpcError> {
        let Some(listener) = &self.listener else {
            return self.poll_until(deadline);
        };
        loop {
            if let Some(x) = self.try_receive()? {
                return Ok(Some(x));
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            // Wakes on any notification since the last wait: one for a sample already taken
            // just loops once more.
            match listener.timed_wait(|_| {}, deadline - now) {
                Ok(_) => {}
                Err(ListenerWaitError::InterruptSignal) => return self.try_receive(),
                Err(source) => {
                    return Err(IpcError::Wait {
                        service: Arc::clone(&self.service),
                        source,
                    });
                }
            }
        }
    }

    /// Consumes pending notifications without waiting (after a `WaitSet` reported the
    /// listener, which otherwise stays ready).
    pub fn drain_notifications(&self) -> Result<(), IpcError> {
        if let Some(l) = &self.listener {
            l.try_wait(|_| {}).map_err(|source| IpcError::Wait {
                service: Arc::clone(&self.service),
                source,
            })?;
        }
        Ok(())
    }

    /// The event service's listener (to attach to a `WaitSet`), if the subscriber has one.
    pub fn listener(&self) -> Option<&Listener<ipc::Service>> {
        self.listener.as_ref()
    }

    /// Publishers currently connected to the service (from any process).
    pub fn publisher_count(&self) -> usize {
        self.pubsub.dynamic_config().number_of_publishers()
    }

    /// The iceoryx2 subscriber.
    pub fn subscriber(&self) -> &Subscriber<ipc::Service, T, ()> {
        &self.subscriber
    }
}
