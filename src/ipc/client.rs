//! The client API for autonomy processes: the navigation solution and the daemon status.
//!
//! A [`SolutionClient`] subscribes to `<prefix>/solution`; [`Client::next`] blocks (on the
//! event service, no spinning) until the next solution or the timeout, and returns the
//! solutions in order, so a loop over `next` sees every one that its buffer
//! ([`super::settings::PubSubSettings::subscriber_buffer`], 64 by default) did not have to
//! drop; [`Client::latest`] takes everything that has arrived and returns the newest
//! solution received so far, without waiting. The services keep a history of one message, so
//! a client that starts while navd is running receives the last solution (or status) as soon
//! as navd next publishes or updates its connections. [`StatusClient`] does the same for
//! `<prefix>/status` (once per second).
//!
//! ```
//! use std::time::Duration;
//! use navd::ipc::{IpcSettings, NavdNode, SolutionClient, SolutionPublisher, abi};
//!
//! # fn main() -> Result<(), navd::ipc::IpcError> {
//! // The daemon's side (here in the same process, with a prefix of its own).
//! let settings = IpcSettings::with_prefix(format!("navd-doc-{}", std::process::id()));
//! let node = NavdNode::new(&settings, "doc-publisher")?;
//! let publisher = SolutionPublisher::new(&node)?;
//!
//! // The client.
//! let mut client = SolutionClient::new(&settings)?;
//! let mut solution = abi::NavSolution::empty();
//! solution.seq = 7;
//! solution.lat_rad = 0.5;
//! publisher.publish_stamped(&solution)?;
//!
//! let got = client.next(Duration::from_secs(1))?.expect("a solution within 1 s");
//! assert_eq!((got.seq, got.lat_rad), (7, 0.5));
//! assert!(got.flags & abi::solution_flags::INVALID != 0);
//! assert_eq!(client.latest()?.map(|s| s.seq), Some(7));
//! # Ok(())
//! # }
//! ```

use std::time::Duration;

use super::abi::{NavSolution, NavStatus};
use super::error::IpcError;
use super::message::Message;
use super::node::NavdNode;
use super::settings::IpcSettings;
use super::subscriber::{TopicSubscriber, WaitMode};

/// Receives navd's solutions (`<prefix>/solution`).
pub type SolutionClient = Client<NavSolution>;
/// Receives navd's status messages (`<prefix>/status`).
pub type StatusClient = Client<NavStatus>;

/// A client of one of navd's output services. Not `Send`: create it in the thread that reads.
#[derive(Debug)]
pub struct Client<T: Message> {
    subscriber: TopicSubscriber<T>,
    latest: Option<T>,
    _node: NavdNode,
}

impl<T: Message> Client<T> {
    /// Creates a node (`navd-client`) and subscribes, with `settings` (which must be those of
    /// the daemon: the default settings, or the same `[ipc]` table).
    pub fn new(settings: &IpcSettings) -> Result<Self, IpcError> {
        Self::with_node_name(settings, "navd-client")
    }

    /// [`Client::new`] with another node name (shown by iceoryx2's tools).
    pub fn with_node_name(settings: &IpcSettings, node_name: &str) -> Result<Self, IpcError> {
        let node = NavdNode::new(settings, node_name)?;
        let subscriber = TopicSubscriber::new(&node)?;
        Ok(Self {
            subscriber,
            latest: None,
            _node: node,
        })
    }

    /// The next message (the oldest not yet returned), blocking at most `timeout`; `None` if
    /// none came.
    pub fn next(&mut self, timeout: Duration) -> Result<Option<T>, IpcError> {
        let got = self.subscriber.receive(WaitMode::Block, timeout)?;
        if got.is_some() {
            self.latest = got;
        }
        Ok(got)
    }

    /// Takes every message that has arrived and returns the newest message received so far
    /// (by this call or an earlier one), without waiting; `None` before the first.
    pub fn latest(&mut self) -> Result<Option<T>, IpcError> {
        while let Some(x) = self.subscriber.try_receive()? {
            self.latest = Some(x);
        }
        Ok(self.latest)
    }

    /// The subscriber, e.g. to attach its listener to a `WaitSet`.
    pub fn subscriber(&self) -> &TopicSubscriber<T> {
        &self.subscriber
    }
}
