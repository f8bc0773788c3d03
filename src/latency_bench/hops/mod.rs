//! The loops of the helper processes `navd-latency producer|forwarder|consumer`. Each runs
//! until it is done or `stop` is set (by SIGINT/SIGTERM), waits in slices of at most
//! [`SLICE`] so that a stop is seen promptly, and tells the orchestrator that it is ready by
//! creating a file ([`mark_ready`]).

pub mod consumer;
pub mod forwarder;
pub mod producer;

use std::path::Path;
use std::time::Duration;

use super::BenchError;

/// Longest single wait of a helper process.
pub const SLICE: Duration = Duration::from_millis(100);

/// Creates `path` (written under another name and renamed, so that it appears whole).
pub fn mark_ready(path: &Path) -> Result<(), BenchError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, b"ready\n").map_err(|e| BenchError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| BenchError::io(path, e))
}

/// Writes `value` as JSON to `path`.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), BenchError> {
    let text = serde_json::to_string_pretty(value).expect("serializing a report");
    std::fs::write(path, text).map_err(|e| BenchError::io(path, e))
}

/// Reads a JSON report written by [`write_json`].
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, BenchError> {
    let text = std::fs::read_to_string(path).map_err(|e| BenchError::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| BenchError::Report {
        path: path.to_owned(),
        reason: e.to_string(),
    })
}
