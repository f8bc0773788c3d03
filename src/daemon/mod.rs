//! The navd daemon: sources, threads, queues and the services they publish.

pub mod clock;
pub mod source;
