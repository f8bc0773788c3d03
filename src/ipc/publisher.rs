//! Typed publishers: loan a sample, write the payload, send it, notify the event service.
//!
//! The publish path adds no allocation and no lock of its own (`ipc::Service` ports are
//! single-threaded). iceoryx2 0.10 itself allocates one small block per loaned sample (the
//! sample's shared state is an `Rc`: `SampleMutUninit::new` -> `ChunkMutSharedState::new`),
//! freed when the sample is sent; no public API avoids it (`tests/ipc_no_alloc.rs` pins that
//! this is the only allocation). Its system calls are iceoryx2's: none for the sample itself
//! (shared memory), and for the notification a datagram to each listener that is waiting (a
//! listener that has not consumed the previous notification gets none). When a subscriber joins or
//! leaves, the next send maps or unmaps its connection (that send allocates); it also delivers
//! the history to a new subscriber then, so a publisher that sends rarely can call
//! [`TopicPublisher::update_connections`] to serve late subscribers sooner.
//!
//! A full subscriber never blocks the publisher ([`super::settings::Overflow`]); the publisher
//! is created with `BackpressureStrategy::DiscardData` so that iceoryx2's own default
//! (`RetryUntilDelivered`) can never apply.

use std::cell::Cell;
use std::mem::MaybeUninit;
use std::sync::Arc;

use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::{BackpressureStrategy, PortFactory, ipc};
use iceoryx2::sample_mut_uninit::SampleMutUninit;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use super::abi::{GnssFixMsg, ImuSampleMsg, NavSolution, NavStatus};
use super::error::IpcError;
use super::message::Message;
use super::node::NavdNode;
use super::service::{PUBLISHER_MAX_LOANED, open_event, open_pubsub};
use crate::daemon::clock::monotonic_ns;

/// Publisher of the navigation solution (`<prefix>/solution`), for navd.
pub type SolutionPublisher = TopicPublisher<NavSolution>;
/// Publisher of the status (`<prefix>/status`), for navd.
pub type StatusPublisher = TopicPublisher<NavStatus>;
/// Publisher of IMU samples (`<prefix>/imu`), for IMU drivers.
pub type ImuPublisher = TopicPublisher<ImuSampleMsg>;
/// Publisher of GNSS fixes (`<prefix>/gnss`), for GNSS drivers.
pub type GnssPublisher = TopicPublisher<GnssFixMsg>;

/// A sample of a [`TopicPublisher`] loaned ahead of its message ([`TopicPublisher::loan`]);
/// dropping it returns the chunk. Drop it before its publisher.
pub struct Loan<T: Message>(SampleMutUninit<ipc::Service, MaybeUninit<T>, ()>);

impl<T: Message> std::fmt::Debug for Loan<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Loan")
    }
}

/// A publisher of `T` on its topic's service, with the notifier of the event service of the
/// same name. Not `Send`: create it in the thread that publishes.
#[derive(Debug)]
pub struct TopicPublisher<T: Message> {
    // Ports before their factories (fields drop in order).
    publisher: Publisher<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
    pubsub: publish_subscribe::PortFactory<ipc::Service, T, ()>,
    _event: event::PortFactory<ipc::Service>,
    service: Arc<str>,
    notify_errors: Cell<u64>,
}

impl<T: Message> TopicPublisher<T> {
    /// Opens (or creates) the service and its event service and creates the two ports.
    pub fn new(node: &NavdNode) -> Result<Self, IpcError> {
        let (name, pubsub) = open_pubsub::<T>(node)?;
        let event = open_event::<T>(node)?;
        let port_err = |port: &'static str, reason: String| IpcError::Port {
            service: name.clone(),
            port,
            reason,
        };
        let publisher = pubsub
            .publisher_builder()
            .max_loaned_samples(PUBLISHER_MAX_LOANED)
            .backpressure_strategy(BackpressureStrategy::DiscardData)
            .create()
            .map_err(|e| port_err("publisher", format!("{e}")))?;
        let notifier = event
            .notifier_builder()
            .create()
            .map_err(|e| port_err("notifier", format!("{e}")))?;
        Ok(Self {
            publisher,
            notifier,
            pubsub,
            _event: event,
            service: name.into(),
            notify_errors: Cell::new(0),
        })
    }

    /// The service name (`<prefix>/<topic>`).
    pub fn service(&self) -> &str {
        &self.service
    }

    /// Sends a copy of `msg` (loan, write, send) and notifies the listeners. Returns the
    /// number of subscribers that received it.
    #[inline]
    pub fn publish(&self, msg: &T) -> Result<usize, IpcError> {
        self.send(msg, false)
    }

    /// As [`TopicPublisher::publish`], and writes `CLOCK_MONOTONIC` into the message's send
    /// time ([`Message::stamp_send`]: `t_publish_ns`, `t_send_ns`) in the loaned sample, just
    /// before it is sent.
    #[inline]
    pub fn publish_stamped(&self, msg: &T) -> Result<usize, IpcError> {
        self.send(msg, true)
    }

    /// Sends a copy of `msg` without notifying: the sample is delivered (a polling subscriber
    /// sees it at once) but blocked listeners sleep on until [`TopicPublisher::notify`].
    /// Splitting the two lets a real-time thread finish its own work before it pays for the
    /// wake-up (a system call).
    #[inline]
    pub fn send_only(&self, msg: &T) -> Result<usize, IpcError> {
        self.deliver(msg, false)
    }

    /// Wakes the listeners of the event service (after [`TopicPublisher::send_only`]); a
    /// failure is counted ([`TopicPublisher::notify_errors`]).
    #[inline]
    pub fn notify(&self) {
        if self.notifier.notify().is_err() {
            self.notify_errors.set(self.notify_errors.get() + 1);
        }
    }

    #[inline]
    fn send(&self, msg: &T, stamp: bool) -> Result<usize, IpcError> {
        let delivered = self.deliver(msg, stamp)?;
        // The sample is delivered; a missing wake-up only delays a blocked listener until its
        // timeout. Counted, not logged (this runs once per sample).
        self.notify();
        Ok(delivered)
    }

    /// Loans a sample now for a later [`TopicPublisher::send_loaned`]. The loan (iceoryx2
    /// reclaims the samples the subscribers released and takes a free chunk) is most of the
    /// cost of a publish and its slowest part; a real-time thread loans the next sample after
    /// a publish, while it waits for its next input, and so takes the loan off its
    /// input-to-publish path. A loan holds one of the publisher's
    /// [`PUBLISHER_MAX_LOANED`] chunks until it is sent or dropped.
    #[inline]
    pub fn loan(&self) -> Result<Loan<T>, IpcError> {
        self.publisher
            .loan_uninit()
            .map(Loan)
            .map_err(|source| IpcError::Loan {
                service: Arc::clone(&self.service),
                source,
            })
    }

    /// Writes `msg` into a sample loaned by [`TopicPublisher::loan`] and sends it without
    /// notifying (as [`TopicPublisher::send_only`]).
    #[inline]
    pub fn send_loaned(&self, loan: Loan<T>, msg: &T) -> Result<usize, IpcError> {
        self.send_sample(loan, msg, false)
    }

    /// Sends `msg` without notifying, in the sample `next` holds (taken out of it), or, when
    /// it holds none, in one loaned now (as [`TopicPublisher::send_only`]). With
    /// [`TopicPublisher::reloan`] after the notify, this keeps the loan off the path from an
    /// input to its publish.
    #[inline]
    pub fn send_preloaned(&self, next: &mut Option<Loan<T>>, msg: &T) -> Result<usize, IpcError> {
        match next.take() {
            Some(loan) => self.send_loaned(loan, msg),
            None => self.send_only(msg),
        }
    }

    /// Loans the sample for the next [`TopicPublisher::send_preloaned`] into `next` unless it
    /// holds one. A failed loan leaves it empty: the next send loans again and reports it.
    #[inline]
    pub fn reloan(&self, next: &mut Option<Loan<T>>) {
        if next.is_none() {
            *next = self.loan().ok();
        }
    }

    #[inline]
    fn deliver(&self, msg: &T, stamp: bool) -> Result<usize, IpcError> {
        let loan = self.loan()?;
        self.send_sample(loan, msg, stamp)
    }

    #[inline]
    fn send_sample(&self, loan: Loan<T>, msg: &T, stamp: bool) -> Result<usize, IpcError> {
        let mut sample = loan.0.write_payload(*msg);
        if stamp {
            sample.payload_mut().stamp_send(monotonic_ns());
        }
        sample.send().map_err(|source| IpcError::Send {
            service: Arc::clone(&self.service),
            source,
        })
    }

    /// Notifications that failed so far (the samples were sent).
    pub fn notify_errors(&self) -> u64 {
        self.notify_errors.get()
    }

    /// Connects new subscribers now and delivers the history to them (otherwise done by the
    /// next publish).
    pub fn update_connections(&self) -> Result<(), IpcError> {
        self.publisher
            .update_connections()
            .map_err(|source| IpcError::Connections {
                service: Arc::clone(&self.service),
                source,
            })
    }

    /// Subscribers currently connected to the service (from any process).
    pub fn subscriber_count(&self) -> usize {
        self.pubsub.dynamic_config().number_of_subscribers()
    }

    /// The iceoryx2 publisher.
    pub fn publisher(&self) -> &Publisher<ipc::Service, T, ()> {
        &self.publisher
    }
}
