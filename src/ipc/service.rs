//! Opening navd's services: one publish-subscribe service and one event service per topic,
//! both named `<prefix>/<topic>`, with the properties of [`super::settings::PubSubSettings`].
//!
//! iceoryx2 0.10 API used here:
//! - `node.service_builder(&name).publish_subscribe::<T>()` with `.subscriber_max_buffer_size`,
//!   `.history_size`, `.max_publishers`, `.max_subscribers`, `.max_nodes`,
//!   `.subscriber_max_borrowed_samples`, `.enable_safe_overflow` and `.open_or_create()`. The
//!   creator fixes these; an opener's values are checked as minimums (and the overflow flag
//!   for equality), so a process with other settings fails to open with an error saying which.
//! - `node.service_builder(&name).event()` with `.max_notifiers`, `.max_listeners`,
//!   `.max_nodes` and `.open_or_create()`.

use iceoryx2::prelude::ipc;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use super::error::IpcError;
use super::message::Message;
use super::node::NavdNode;
use super::settings::Overflow;

/// Borrowed samples per subscriber: the helpers copy a payload out and release it at once.
pub const SUBSCRIBER_MAX_BORROWED: usize = 2;

/// Samples a publisher may have loaned at once (the helpers loan one and send it).
pub const PUBLISHER_MAX_LOANED: usize = 2;

/// The publish-subscribe service of `T`'s topic.
pub(crate) fn open_pubsub<T: Message>(
    node: &NavdNode,
) -> Result<(String, publish_subscribe::PortFactory<ipc::Service, T, ()>), IpcError> {
    let s = *node.settings().topic(T::TOPIC);
    let (name, sn) = node.service_name(T::TOPIC)?;
    let factory = node
        .node()
        .service_builder(&sn)
        .publish_subscribe::<T>()
        .subscriber_max_buffer_size(s.subscriber_buffer)
        .history_size(s.history)
        .max_publishers(s.max_publishers)
        .max_subscribers(s.max_subscribers)
        .max_nodes(s.max_nodes)
        .subscriber_max_borrowed_samples(SUBSCRIBER_MAX_BORROWED)
        .enable_safe_overflow(s.overflow == Overflow::DiscardOldest)
        .open_or_create()
        .map_err(|e| IpcError::Open {
            service: name.clone(),
            pattern: "publish-subscribe",
            reason: format!("{e}"),
        })?;
    Ok((name, factory))
}

/// The event service of `T`'s topic.
pub(crate) fn open_event<T: Message>(
    node: &NavdNode,
) -> Result<event::PortFactory<ipc::Service>, IpcError> {
    let s = *node.settings().topic(T::TOPIC);
    let (name, sn) = node.service_name(T::TOPIC)?;
    node.node()
        .service_builder(&sn)
        .event()
        .max_notifiers(s.max_publishers)
        .max_listeners(s.max_subscribers)
        .max_nodes(s.max_nodes)
        .open_or_create()
        .map_err(|e| IpcError::Open {
            service: name,
            pattern: "event",
            reason: format!("{e}"),
        })
}
