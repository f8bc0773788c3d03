//! Inter-process communication over iceoryx2 (0.10).
//!
//! - [`abi`]: the message layouts (`#[repr(C)]`, shared with other languages).
//! - [`settings`]: [`IpcSettings`], the one set of service properties every navd process uses,
//!   and the service names `<prefix>/imu`, `<prefix>/gnss`, `<prefix>/solution`,
//!   `<prefix>/status`.
//! - [`node`]: [`NavdNode`], a node built with an explicit iceoryx2 configuration after the
//!   dead nodes' resources are removed.
//! - [`publisher`], [`subscriber`]: typed ports ([`SolutionPublisher`], [`ImuSubscriber`],
//!   ...) with the event service of the same name; the waiting choices ([`WaitMode`]).
//! - [`client`]: [`SolutionClient`] and [`StatusClient`] for autonomy processes.
//! - [`convert`]: wire messages to and from navd's types; [`describe`]: flags and phases in
//!   words. The solution as a CSV row is [`crate::formats::solution`].
//!
//! Every service is a publish-subscribe service plus an event service of the same name: the
//! publisher sends a sample and then notifies, so that a subscriber can sleep on the event
//! service's listener instead of polling.

pub mod abi;
pub mod client;
pub mod convert;
pub mod describe;
pub mod error;
pub mod message;
pub mod node;
pub mod publisher;
mod service;
pub mod settings;
pub mod subscriber;
pub mod tool_logging;

pub use client::{Client, SolutionClient, StatusClient};
pub use error::IpcError;
pub use message::Message;
pub use node::{CleanupReport, DeadNode, NavdNode, cleanup_dead_nodes};
pub use publisher::{
    GnssPublisher, ImuPublisher, SolutionPublisher, StatusPublisher, TopicPublisher,
};
pub use service::{PUBLISHER_MAX_LOANED, SUBSCRIBER_MAX_BORROWED};
pub use settings::{DEFAULT_PREFIX, IpcSettings, Overflow, PubSubSettings, Topic};
pub use subscriber::{
    GnssSubscriber, ImuSubscriber, SolutionSubscriber, StatusSubscriber, TopicSubscriber, WaitMode,
};
