//! Errors of the latency benchmark.

use std::path::PathBuf;

/// A failure of a benchmark run or of one of its processes.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A child process could not be started.
    #[error("cannot start {what} ({program}): {source}")]
    Spawn {
        /// Which process (navd, producer, ...).
        what: String,
        /// The executable.
        program: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// A child process did not become ready in time, or exited early.
    #[error("{what} did not become ready: {reason}\n--- {log} ---\n{tail}")]
    NotReady {
        /// Which process.
        what: String,
        /// Why (timeout, exit status).
        reason: String,
        /// Its log file.
        log: String,
        /// The end of its log.
        tail: String,
    },
    /// A child process failed (exit status other than 0, or it had to be killed).
    #[error("{what} failed: {reason}\n--- {log} ---\n{tail}")]
    Child {
        /// Which process.
        what: String,
        /// Exit status or what happened.
        reason: String,
        /// Its log file.
        log: String,
        /// The end of its log.
        tail: String,
    },
    /// Nobody subscribed to a helper's service in time.
    #[error("no subscriber on {service} after {waited_s} s")]
    NoSubscriber {
        /// The service.
        service: String,
        /// How long the helper waited (s).
        waited_s: f64,
    },
    /// A signal asked the benchmark to stop.
    #[error("interrupted by a signal")]
    Interrupted,
    /// Reading or writing a file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// A report file of a helper process could not be read.
    #[error("{path}: {reason}")]
    Report {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// An iceoryx2 error in a helper process.
    #[error(transparent)]
    Ipc(#[from] crate::ipc::IpcError),
    /// A bad option value.
    #[error("{0}")]
    Options(String),
    /// The plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::analysis::plot::PlotError),
}

impl BenchError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        BenchError::Io {
            path: path.into(),
            source,
        }
    }
}
