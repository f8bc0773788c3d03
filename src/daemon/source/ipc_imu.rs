//! IMU samples from a driver over iceoryx2 (`<prefix>/imu`, [`ImuSampleMsg`]).
//!
//! Each message becomes an [`ImuInput`] with `sample.t = t_meas_ns * 1e-9 - latency_s` and the
//! kind (rates or increments) the message declares ([`ImuSampleMsg::to_input`]). A message
//! with another `layout_version` or an unknown `kind` cannot be interpreted: it is counted
//! ([`IpcImuSource::unreadable`]) and skipped. Values are not checked (the ingest thread does).
//!
//! `next(timeout)` waits as the [`WaitMode`] says: blocking on the event service, busy-polling,
//! or spinning for a while and then blocking. The per-sample path allocates nothing.

use std::time::{Duration, Instant};

use serde::Deserialize;

use super::{ImuPoll, ImuSource, SourceError};
use crate::ipc::abi::ImuSampleMsg;
use crate::ipc::convert::Unreadable;
use crate::ipc::{ImuSubscriber, IpcError, IpcSettings, NavdNode, Topic, WaitMode};

/// Options of an [`IpcImuSource`].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IpcImuOptions {
    /// The driver's fixed latency (s), subtracted from `t_meas_ns`. Default 0.
    #[serde(default)]
    pub latency_s: f64,
    /// The driver's nominal sample rate (Hz), for the silence detector.
    pub nominal_rate_hz: f64,
    /// How `next` waits. Default [`WaitMode::Block`].
    #[serde(default)]
    pub wait: WaitMode,
}

/// An [`ImuSource`] reading `<prefix>/imu`. Create it in the ingest thread.
#[derive(Debug)]
pub struct IpcImuSource {
    subscriber: ImuSubscriber,
    options: IpcImuOptions,
    unreadable: u64,
    last_unreadable: Option<Unreadable>,
    name: String,
    _node: NavdNode,
}

fn ipc_error(name: &str, e: IpcError) -> SourceError {
    SourceError::Ipc {
        source_name: name.to_owned(),
        message: e.to_string(),
    }
}

impl IpcImuSource {
    /// Creates a node (`navd-imu-source`) and subscribes to `<prefix>/imu`.
    pub fn new(settings: &IpcSettings, options: IpcImuOptions) -> Result<Self, SourceError> {
        let name = format!("imu iceoryx2 {}", settings.service_name(Topic::Imu));
        let node = NavdNode::new(settings, "navd-imu-source").map_err(|e| ipc_error(&name, e))?;
        let subscriber = ImuSubscriber::new(&node).map_err(|e| ipc_error(&name, e))?;
        Ok(Self {
            subscriber,
            options,
            unreadable: 0,
            last_unreadable: None,
            name,
            _node: node,
        })
    }

    /// Messages skipped because they could not be interpreted (wrong `layout_version`,
    /// unknown `kind`).
    pub fn unreadable(&self) -> u64 {
        self.unreadable
    }

    /// Why the last skipped message could not be interpreted.
    pub fn last_unreadable(&self) -> Option<Unreadable> {
        self.last_unreadable
    }

    /// The subscriber (e.g. to attach its listener to a `WaitSet`).
    pub fn subscriber(&self) -> &ImuSubscriber {
        &self.subscriber
    }

    fn convert(&mut self, msg: &ImuSampleMsg) -> Option<ImuPoll> {
        match msg.to_input(self.options.latency_s) {
            Ok(input) => Some(ImuPoll::Sample(input)),
            Err(why) => {
                self.unreadable += 1;
                self.last_unreadable = Some(why);
                None
            }
        }
    }
}

impl ImuSource for IpcImuSource {
    fn next(&mut self, timeout: Duration) -> Result<ImuPoll, SourceError> {
        let start = Instant::now();
        loop {
            let remaining = timeout.saturating_sub(start.elapsed());
            let got = self
                .subscriber
                .receive(self.options.wait, remaining)
                .map_err(|e| ipc_error(&self.name, e))?;
            match got {
                None => return Ok(ImuPoll::Timeout),
                Some(msg) => {
                    if let Some(poll) = self.convert(&msg) {
                        return Ok(poll);
                    }
                    // Skipped: wait for the next one within what is left of the timeout.
                }
            }
        }
    }

    fn describe(&self) -> String {
        self.name.clone()
    }

    fn nominal_rate_hz(&self) -> f64 {
        self.options.nominal_rate_hz
    }
}
