//! The navd daemon: sources, threads, queues and the services they publish.

pub mod aiding;
pub mod clock;
pub mod config;
pub mod ingest;
pub mod latency;
pub mod launch;
pub mod mech;
pub mod phase;
pub mod pipeline;
pub mod ratelog;
pub mod rt;
pub mod shared;
pub mod solution;
pub mod source;
pub mod status;
pub mod supervisor;
pub mod wait;
