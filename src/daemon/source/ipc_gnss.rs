//! GNSS fixes from a driver over iceoryx2 (`<prefix>/gnss`, [`GnssFixMsg`]).
//!
//! `poll` never waits: it takes every fix that has arrived, each as
//! `Aid::Gnss(GnssFix)` with `t = t_meas_ns * 1e-9 - latency_s` and `t_arrival` = the time it
//! was received (`CLOCK_MONOTONIC`, s). A message with another `layout_version` or a
//! `has_velocity` other than 0 or 1 cannot be interpreted: it is counted
//! ([`IpcGnssSource::unreadable`]) and skipped. Values are not checked (the aiding thread
//! does).
//!
//! The source opens (or creates) both services of the topic, the publish-subscribe service
//! and the event service of the same name, as every other navd port does, so that a driver
//! that only opens them (iceoryx2's `open()`, not `open_or_create()`) finds them while navd
//! runs. Its listener is not waited on: the aiding thread polls at every epoch record (every
//! `aiding_period_ms`), and fuses a fix at its measurement time whenever it arrives within
//! the horizon, so waking it per fix would save at most an aiding period. The driver's
//! notifications are consumed after the fixes they announce (a non-blocking receive), so
//! that they never pile up.

use serde::Deserialize;

use super::{AidSource, SourceError};
use crate::daemon::clock::{monotonic_ns, ns_to_s};
use crate::ipc::convert::Unreadable;
use crate::ipc::{GnssSubscriber, IpcError, IpcSettings, NavdNode, Topic};
use crate::measurements::Aid;

/// Options of an [`IpcGnssSource`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IpcGnssOptions {
    /// The receiver's fixed latency (s), subtracted from `t_meas_ns`. Default 0.
    #[serde(default)]
    pub latency_s: f64,
}

/// An [`AidSource`] reading `<prefix>/gnss`. Create it in the aiding thread.
#[derive(Debug)]
pub struct IpcGnssSource {
    subscriber: GnssSubscriber,
    options: IpcGnssOptions,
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

impl IpcGnssSource {
    /// Creates a node (`navd-gnss-source`), subscribes to `<prefix>/gnss` and listens on its
    /// event service (both opened, or created if the driver has not yet).
    pub fn new(settings: &IpcSettings, options: IpcGnssOptions) -> Result<Self, SourceError> {
        let name = format!("gnss iceoryx2 {}", settings.service_name(Topic::Gnss));
        let node = NavdNode::new(settings, "navd-gnss-source").map_err(|e| ipc_error(&name, e))?;
        let subscriber = GnssSubscriber::new(&node).map_err(|e| ipc_error(&name, e))?;
        Ok(Self {
            subscriber,
            options,
            unreadable: 0,
            last_unreadable: None,
            name,
            _node: node,
        })
    }

    /// Messages skipped because they could not be interpreted.
    pub fn unreadable(&self) -> u64 {
        self.unreadable
    }

    /// Why the last skipped message could not be interpreted.
    pub fn last_unreadable(&self) -> Option<Unreadable> {
        self.last_unreadable
    }
}

impl AidSource for IpcGnssSource {
    fn poll(&mut self, _t: f64, out: &mut Vec<Aid>) -> Result<(), SourceError> {
        let mut received = false;
        while let Some(msg) = self
            .subscriber
            .try_receive()
            .map_err(|e| ipc_error(&self.name, e))?
        {
            let t_arrival = ns_to_s(monotonic_ns());
            match msg.to_fix(self.options.latency_s, t_arrival) {
                Ok(fix) => out.push(Aid::Gnss(fix)),
                Err(why) => {
                    self.unreadable += 1;
                    self.last_unreadable = Some(why);
                }
            }
            received = true;
        }
        // The notifications of the fixes just taken (none is waited for). A failure only
        // leaves notifications pending (a driver's notify then finds the listener full and
        // drops it), never a fix: it does not close the source.
        if received && let Err(e) = self.subscriber.drain_notifications() {
            tracing::debug!(source = %self.name, "notifications not consumed: {e}");
        }
        Ok(())
    }

    fn describe(&self) -> String {
        self.name.clone()
    }
}
