//! `navd-bridge`: navd's solution and status for other computers, over Zenoh.
//!
//! The bridge is one more local consumer of navd's iceoryx2 services: it subscribes to
//! `<prefix>/solution` and `<prefix>/status` (blocking on their event services) and puts each
//! message, decimated, on a Zenoh key. It cannot slow navd: iceoryx2's publishers never wait
//! for a subscriber (a bridge that falls behind loses the oldest messages of its buffer, seen
//! as gaps in `seq` and counted), and the bridge never waits for the network (Zenoh's
//! congestion control `Drop`; no queue of its own).
//!
//! - [`config`]: the TOML file (`config/navd-bridge.toml`).
//! - [`wire`]: the native encoding (the ABI bytes, the type name, the attachment).
//! - [`outbound`]: encoders, decimation, publishers, the input's sequence tracking.
//! - [`ros2_out`]: the ROS 2 topics (rmw_zenoh conventions): the node's liveliness tokens,
//!   the encoders of `NavSatFix`, `Odometry`, `Imu`, `DiagnosticArray`, the odometry anchor.
//! - [`gnss_in`]: inbound GNSS fixes (native or ROS 2 `NavSatFix`) from Zenoh to
//!   `<prefix>/gnss`.
//! - [`run`]: the process: Zenoh session, the loops, the bridge's status, systemd.

pub mod config;
pub mod gnss_in;
pub mod outbound;
pub mod ros2_out;
pub mod run;
pub mod wire;

pub use config::BridgeConfig;

/// Why the bridge cannot run.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// The configuration.
    #[error(transparent)]
    Config(#[from] crate::daemon::config::ConfigFileError),
    /// iceoryx2.
    #[error(transparent)]
    Ipc(#[from] crate::ipc::IpcError),
    /// Zenoh.
    #[error("Zenoh: {what}: {message}")]
    Zenoh {
        /// What the bridge was doing.
        what: String,
        /// Zenoh's message.
        message: String,
    },
    /// A thread of the bridge.
    #[error("{0}")]
    Thread(String),
}
