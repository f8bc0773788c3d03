//! Which payload travels on which service, and where its send time is stamped.

use std::fmt::Debug;

use iceoryx2::prelude::ZeroCopySend;

use super::abi::{GnssFixMsg, ImuSampleMsg, NavSolution, NavStatus};
use super::settings::Topic;

/// A payload of one of navd's services.
pub trait Message: ZeroCopySend + Copy + Debug + 'static {
    /// The service it travels on.
    const TOPIC: Topic;

    /// The payload's `layout_version` field.
    fn layout_version(&self) -> u32;

    /// Writes `t_ns` (`CLOCK_MONOTONIC`) into the field that records when the message was sent
    /// (`t_send_ns`, `t_publish_ns`); nothing for a message without one.
    fn stamp_send(&mut self, t_ns: i64);
}

impl Message for ImuSampleMsg {
    const TOPIC: Topic = Topic::Imu;
    fn layout_version(&self) -> u32 {
        self.layout_version
    }
    fn stamp_send(&mut self, t_ns: i64) {
        self.t_send_ns = t_ns;
    }
}

impl Message for GnssFixMsg {
    const TOPIC: Topic = Topic::Gnss;
    fn layout_version(&self) -> u32 {
        self.layout_version
    }
    fn stamp_send(&mut self, t_ns: i64) {
        self.t_send_ns = t_ns;
    }
}

impl Message for NavSolution {
    const TOPIC: Topic = Topic::Solution;
    fn layout_version(&self) -> u32 {
        self.layout_version
    }
    fn stamp_send(&mut self, t_ns: i64) {
        self.t_publish_ns = t_ns;
    }
}

impl Message for NavStatus {
    const TOPIC: Topic = Topic::Status;
    fn layout_version(&self) -> u32 {
        self.layout_version
    }
    /// `NavStatus` has no send time (`t_status_ns` is when it was made).
    fn stamp_send(&mut self, _t_ns: i64) {}
}
