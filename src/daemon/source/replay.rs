//! Recorded files as daemon sources, in `navd-replay`'s formats: the IMU paced against the wall
//! clock ([`ReplayImuSource`]), the aiding measurements (GNSS in any supported format, the
//! `--aid` altitude and heading CSV files) handed out by arrival time ([`ReplayAidSource`]).
//!
//! **Clock domain: the file's own clock.** Sample and measurement times are passed on as the
//! files have them (minus the configured IMU `latency_s`; GNSS times with `navd-replay`'s
//! `latency_s`, `time_offset_s` and `leap_seconds` conventions), so every source of a daemon
//! running a replay must be a replay of the same recording: a live source (monotonic clock)
//! cannot be combined with it. A file's clock never jumps by itself: a backward step in the
//! file is passed on (the ingest thread rejects the non-increasing sample), a forward gap is
//! replayed as a wait of `gap / speed`.
//!
//! With `speed = 0` the IMU is read as fast as the pipeline takes it, and the ingest thread
//! waits for queue room instead of dropping ([`super::ImuSource::can_wait`]); the aiding source
//! is never paced, so the daemon fuses exactly what `navd-replay` fuses, at the same epochs.

mod aid;
mod imu;

pub use aid::{ReplayAidConfig, ReplayAidSource};
pub use imu::{ImuFileFormat, ReplayImuConfig, ReplayImuSource};
