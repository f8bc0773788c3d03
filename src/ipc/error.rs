//! Errors of the iceoryx2 layer. Each names the service (or node, or file) it concerns.
//!
//! Errors of the per-sample calls (loan, send, notify, receive, wait) carry the service name as
//! an `Arc<str>` shared with the port, so building one allocates nothing.

use std::sync::Arc;

use iceoryx2::node::{NodeCreationFailure, NodeListFailure};
use iceoryx2::port::listener::ListenerWaitError;
use iceoryx2::port::notifier::NotifierNotifyError;
use iceoryx2::port::update_connections::ConnectionFailure;
use iceoryx2::port::{LoanError, ReceiveError, SendError};

/// Something went wrong with navd's iceoryx2 services.
#[derive(Debug, thiserror::Error)]
pub enum IpcError {
    /// The `[ipc]` settings could not be read or are invalid.
    #[error("{file}: {message}")]
    Settings {
        /// The settings file.
        file: String,
        /// What is wrong (toml's message with line and column, or the invalid value).
        message: String,
    },
    /// The iceoryx2 configuration file could not be read.
    #[error("iceoryx2 configuration {file}: {message}")]
    Iceoryx2Config {
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// A service, node or port name is not valid for iceoryx2.
    #[error("invalid iceoryx2 {what} `{name}`: {reason}")]
    InvalidName {
        /// "service name", "node name".
        what: &'static str,
        /// The name.
        name: String,
        /// iceoryx2's reason.
        reason: String,
    },
    /// The node could not be created.
    #[error("cannot create iceoryx2 node `{name}`: {source}")]
    Node {
        /// The node name.
        name: String,
        /// iceoryx2's error.
        source: NodeCreationFailure,
    },
    /// The nodes could not be listed (dead-node cleanup).
    #[error("cannot list iceoryx2 nodes: {0}")]
    NodeList(NodeListFailure),
    /// A service could not be opened or created (typically: another process created it with
    /// other settings or another payload type).
    #[error("cannot open {pattern} service `{service}`: {reason}")]
    Open {
        /// The service name.
        service: String,
        /// "publish-subscribe" or "event".
        pattern: &'static str,
        /// iceoryx2's error.
        reason: String,
    },
    /// A port could not be created (typically: the service's maximum number of publishers,
    /// subscribers, notifiers or listeners is reached).
    #[error("cannot create a {port} on service `{service}`: {reason}")]
    Port {
        /// The service name.
        service: String,
        /// "publisher", "subscriber", "notifier", "listener".
        port: &'static str,
        /// iceoryx2's error.
        reason: String,
    },
    /// No sample could be loaned (all are in use by slow subscribers or loaned already).
    #[error("cannot loan a sample on `{service}`: {source}")]
    Loan {
        /// The service name.
        service: Arc<str>,
        /// iceoryx2's error.
        source: LoanError,
    },
    /// A sample could not be sent.
    #[error("cannot send on `{service}`: {source}")]
    Send {
        /// The service name.
        service: Arc<str>,
        /// iceoryx2's error.
        source: SendError,
    },
    /// The listeners could not be notified.
    #[error("cannot notify the listeners of `{service}`: {source}")]
    Notify {
        /// The service name.
        service: Arc<str>,
        /// iceoryx2's error.
        source: NotifierNotifyError,
    },
    /// Receiving failed.
    #[error("cannot receive on `{service}`: {source}")]
    Receive {
        /// The service name.
        service: Arc<str>,
        /// iceoryx2's error.
        source: ReceiveError,
    },
    /// Waiting for a notification failed.
    #[error("cannot wait on the event service `{service}`: {source}")]
    Wait {
        /// The service name.
        service: Arc<str>,
        /// iceoryx2's error.
        source: ListenerWaitError,
    },
    /// The connections to new subscribers could not be set up.
    #[error("cannot update the connections of `{service}`: {source}")]
    Connections {
        /// The service name.
        service: Arc<str>,
        /// iceoryx2's error.
        source: ConnectionFailure,
    },
}
