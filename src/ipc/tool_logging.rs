//! Logging of the command-line tools around the services (`navd-echo`, `navd-imu-publish`,
//! `navd-latency`): `tracing` to stderr at `default` level (`DEBUG` with `-v`), iceoryx2's
//! own log at warnings unless verbose.

use std::io::IsTerminal;

/// Installs the global subscriber; call once, first thing in `main`.
pub fn init(verbose: bool, default: tracing::Level) {
    let level = if verbose {
        tracing::Level::DEBUG
    } else {
        default
    };
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_max_level(level)
        .with_target(false)
        .init();
    if !verbose {
        iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Warn);
    }
}
