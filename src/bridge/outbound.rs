//! From iceoryx2 to Zenoh: the input's sequence tracking, the outputs (decimation, Zenoh
//! publisher, counters) and the encoders that make a sample of a message.
//!
//! An output is an [`Encoder`] (what a message becomes on one key) with its decimation and
//! its Zenoh publisher. The native outputs are [`NativeEncoder`]s; the ROS 2 topics
//! ([`super::ros2_out`]) are other `Encoder`s of the same messages, in the same lists.
//!
//! Nothing here waits on the network: the publishers use Zenoh's congestion control `Drop`
//! (a full transmission queue drops the sample instead of blocking the put), and a sample is
//! encoded, put and forgotten: the bridge holds no queue of its own (at most the message it is
//! handling, per topic). A put that fails is counted and logged at a limited rate.

use serde::Serialize;
use zenoh::Wait;
use zenoh::bytes::Encoding;
use zenoh::qos::CongestionControl;

use super::wire::{NativeAttachment, Wire};
use crate::daemon::ratelog::LogLimiter;

/// One sample for Zenoh.
#[derive(Debug, Clone, PartialEq)]
pub struct Encoded {
    /// The payload.
    pub payload: Vec<u8>,
    /// The attachment, if the encoding has one.
    pub attachment: Option<Vec<u8>>,
    /// The message was stamped with the bridge's clock (it had no time of its own).
    pub stamped_by_bridge: bool,
}

/// What a message of type `T` becomes on one Zenoh key.
pub trait Encoder<T>: Send {
    /// The key expression it publishes on.
    fn key(&self) -> &str;
    /// The Zenoh encoding of its samples (empty: Zenoh's default).
    fn encoding(&self) -> String;
    /// The ROS 2 topic, for a ROS 2 encoder.
    fn ros2_topic(&self) -> Option<&str> {
        None
    }
    /// Put each sample in a Zenoh batch of its own, at once (`express`). The ROS 2 encoders
    /// say no: the three or four messages of one solution then share a batch when they are
    /// put while the link is busy, instead of taking one of Zenoh's (two, by default) batches
    /// each and being dropped when those are all in flight.
    fn express(&self) -> bool {
        true
    }
    /// The sample of `msg`, the `out_seq`-th put on this key since the start (`None`: nothing
    /// to publish for this message).
    fn encode(&mut self, msg: &T, out_seq: u64, every: u64) -> Option<Encoded>;
}

/// The native encoding ([`super::wire`]): the ABI bytes with the type name and the
/// [`NativeAttachment`].
#[derive(Debug, Clone)]
pub struct NativeEncoder {
    key: String,
}

impl NativeEncoder {
    /// Publishes on `key`.
    pub fn new(key: impl Into<String>) -> Self {
        Self { key: key.into() }
    }
}

impl<T: Wire> Encoder<T> for NativeEncoder {
    fn key(&self) -> &str {
        &self.key
    }
    fn encoding(&self) -> String {
        T::encoding()
    }
    fn encode(&mut self, msg: &T, out_seq: u64, every: u64) -> Option<Encoded> {
        let a = NativeAttachment {
            layout_version: msg.layout_version(),
            every: u32::try_from(every).unwrap_or(u32::MAX),
            out_seq,
        };
        Some(Encoded {
            payload: msg.as_bytes().to_vec(),
            attachment: Some(a.to_bytes().to_vec()),
            stamped_by_bridge: false,
        })
    }
}

/// The sequence numbers of one input topic: what arrived, what was missed.
#[derive(Debug, Clone, Default, Serialize)]
pub struct InputTracker {
    /// Messages received from iceoryx2.
    pub received: u64,
    /// Messages missed: the gaps in `seq` (iceoryx2's buffer overflowed while the bridge was
    /// behind, or navd dropped one).
    pub missed: u64,
    /// Times `seq` went back (navd restarted): not counted as missed.
    pub restarts: u64,
    /// The last `seq` received.
    pub last_seq: Option<u64>,
}

impl InputTracker {
    /// Counts `seq`; returns the gap before it (0 for the next expected one, or after a
    /// restart).
    pub fn observe(&mut self, seq: u64) -> u64 {
        self.received += 1;
        let gap = match self.last_seq {
            Some(prev) if seq > prev => seq - prev - 1,
            Some(_) => {
                self.restarts += 1;
                0
            }
            None => 0,
        };
        self.missed += gap;
        self.last_seq = Some(seq);
        gap
    }
}

/// Counters of one output.
#[derive(Debug, Clone, Default, Serialize)]
pub struct OutputCounters {
    /// The key.
    pub key: String,
    /// The ROS 2 topic (`null` for a native output).
    pub ros2_topic: Option<String>,
    /// Its decimation.
    pub every: u64,
    /// Samples put.
    pub published: u64,
    /// Puts Zenoh refused (counted, logged, the sample is lost).
    pub put_errors: u64,
    /// Messages the encoder had nothing for (a ROS 2 odometry before navd knows the heading).
    pub not_encoded: u64,
    /// Samples whose time is the bridge's clock (a ROS 2 message of a solution without GPS
    /// time; every diagnostics message).
    pub stamped_by_bridge: u64,
}

/// An encoder with its decimation and Zenoh publisher.
pub struct Output<T> {
    encoder: Box<dyn Encoder<T>>,
    publisher: zenoh::pubsub::Publisher<'static>,
    counters: OutputCounters,
    out_seq: u64,
    put_log: LogLimiter,
}

impl<T> Output<T> {
    /// Declares the publisher of `encoder`'s key on `session` (congestion control `Drop`;
    /// express, a sample is not held back to fill a batch, unless the encoder says not). An
    /// empty encoding leaves Zenoh's default (as rmw_zenoh's publishers do).
    pub fn new(
        session: &zenoh::Session,
        encoder: Box<dyn Encoder<T>>,
        every: u64,
    ) -> Result<Self, zenoh::Error> {
        let key = encoder.key().to_owned();
        let ros2_topic = encoder.ros2_topic().map(str::to_owned);
        let mut builder = session
            .declare_publisher(key.clone())
            .congestion_control(CongestionControl::Drop)
            .express(encoder.express());
        let encoding = encoder.encoding();
        if !encoding.is_empty() {
            builder = builder.encoding(Encoding::from(encoding));
        }
        let publisher = builder.wait()?;
        Ok(Self {
            encoder,
            publisher,
            counters: OutputCounters {
                ros2_topic,
                key,
                every,
                ..OutputCounters::default()
            },
            out_seq: 0,
            put_log: LogLimiter::new(3, 10.0),
        })
    }

    /// Publishes `msg` (sequence number `seq`) if it is one of the decimated ones.
    pub fn offer(&mut self, msg: &T, seq: u64, now_ns: i64) {
        let every = self.counters.every;
        if seq % every != 0 {
            return;
        }
        let Some(e) = self.encoder.encode(msg, self.out_seq, every) else {
            self.counters.not_encoded += 1;
            return;
        };
        if e.stamped_by_bridge {
            self.counters.stamped_by_bridge += 1;
        }
        let mut put = self.publisher.put(e.payload);
        if let Some(a) = e.attachment {
            put = put.attachment(a);
        }
        match put.wait() {
            Ok(()) => {
                self.counters.published += 1;
                self.out_seq += 1;
            }
            Err(err) => {
                self.counters.put_errors += 1;
                // The number is used up: subscribers see the loss as a gap in `out_seq`.
                self.out_seq += 1;
                if let Some(suppressed) = self.put_log.allow(now_ns) {
                    tracing::warn!(
                        key = %self.counters.key,
                        suppressed,
                        "Zenoh put failed, sample {seq} lost: {err}"
                    );
                }
            }
        }
    }

    /// Its counters.
    pub fn counters(&self) -> &OutputCounters {
        &self.counters
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ipc::abi::NavSolution;

    #[test]
    fn gaps_are_missed_and_a_restart_is_not() {
        let mut t = InputTracker::default();
        assert_eq!(t.observe(5), 0);
        assert_eq!(t.observe(6), 0);
        assert_eq!(t.observe(9), 2);
        assert_eq!(t.observe(0), 0);
        assert_eq!(t.observe(1), 0);
        assert_eq!((t.received, t.missed, t.restarts), (5, 2, 1));
    }

    #[test]
    fn the_native_encoder_carries_the_bytes_and_the_attachment() {
        let mut e = NativeEncoder::new("p/solution");
        let mut s = NavSolution::empty();
        s.seq = 30;
        let out = Encoder::<NavSolution>::encode(&mut e, &s, 3, 10).unwrap();
        assert_eq!(out.payload, s.as_bytes());
        let a = NativeAttachment::from_bytes(out.attachment.as_deref().unwrap()).unwrap();
        assert_eq!(
            a,
            NativeAttachment {
                layout_version: 2,
                every: 10,
                out_seq: 3
            }
        );
        assert_eq!(
            Encoder::<NavSolution>::encoding(&e),
            "application/octet-stream;navd::NavSolution_v2"
        );
    }
}
