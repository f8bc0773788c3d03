//! Inbound GNSS: fixes from another computer, as navd-native [`GnssFixMsg`] bytes on a Zenoh
//! key, checked, re-stamped into navd's clock and republished to `<prefix>/gnss` over
//! iceoryx2 (where navd's `[gnss] source = "iceoryx2"` reads them).
//!
//! A sample is forwarded only if it is exactly a `GnssFix_v1`: the size of the message, an
//! encoding schema (if the sender gives one) of `navd::GnssFix_v1`, `layout_version` 1,
//! `has_velocity` 0 or 1, a position on the Earth (finite, latitude within +-90 deg,
//! longitude within +-180 deg, height within -1000..=100000 m), positive finite sigmas (and a
//! finite velocity with positive sigmas when it has one). Anything else is counted by reason,
//! logged with the reason at a limited rate, and dropped.
//!
//! The sender's `t_meas_ns` is in the sender's clock, which means nothing here; it is
//! replaced ([`InboundClock`]):
//! - `gps_time`: through the latest solution that carries a GPS time (week and time of week)
//!   and its `t_imu_ns` (navd's IMU clock, the clock navd's fixes are in):
//!   `t_meas_ns = t_imu_ns + (gps_fix - gps_solution)`. A fix further than `max_offset_s`
//!   from the GPS time now (the solution's plus the time elapsed since it arrived) is
//!   rejected. A fix without GPS time, or one that arrives before any solution with a GPS
//!   time, is stamped as with `arrival` (counted, `stamped_at_arrival`).
//! - `arrival`: the bridge's `CLOCK_MONOTONIC` when the sample arrived minus `latency_s`.
//!
//! With `encoding = "ros2"` the samples are ROS 2 `sensor_msgs/msg/NavSatFix` messages (CDR,
//! as a ROS 2 GNSS driver publishes them through rmw_zenoh) on the topic's rmw_zenoh key,
//! decoded with [`crate::ros2::msg`] and turned into a `GnssFix_v1` ([`navsatfix_to_fix`]):
//! degrees to radians, `altitude` as the ellipsoidal height, the ENU covariance's diagonal
//! (m^2) to north, east, down sigmas, `header.stamp` (UTC) plus the leap seconds as the GPS
//! time (a zero stamp: no GPS time), `status` to the fix class (`STATUS_FIX` single,
//! `SBAS`/`GBAS` differential), no velocity, the sequence number of the rmw_zenoh attachment
//! (when there is one). A message that does not decode, a status below `STATUS_FIX` (no fix,
//! unknown) and an unknown covariance are rejected and counted like the native ones; then
//! the same checks and the same stamping as a native fix.
//!
//! The receiving end is a ring of 16 samples (Zenoh's `RingChannel`: a sender that floods the
//! key loses its oldest samples, it never slows Zenoh's receiving thread).

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use serde::Serialize;

use super::config::{InboundClock, InboundEncoding};
use super::wire::Wire;
use crate::daemon::clock::monotonic_ns;
use crate::daemon::ratelog::LogLimiter;
use crate::ipc::abi::{GnssFixMsg, LAYOUT_VERSION, NavSolution};
use crate::ros2::msg::{NavSatFix, NavSatStatus};

/// Seconds in a GPS week.
const WEEK_S: f64 = 604_800.0;

/// Why an inbound sample was not forwarded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Reject {
    /// Not the size of a `GnssFix_v1`.
    #[error("{0} bytes, a GnssFix_v1 has {size}", size = std::mem::size_of::<GnssFixMsg>())]
    Size(usize),
    /// The encoding names another type.
    #[error("encoding `{0}` is not navd::GnssFix_v1")]
    Encoding(String),
    /// Another layout version.
    #[error("layout_version {0}, expected {LAYOUT_VERSION}")]
    LayoutVersion(u32),
    /// `has_velocity` neither 0 nor 1.
    #[error("has_velocity {0}, expected 0 or 1")]
    HasVelocity(u32),
    /// A value out of its domain.
    #[error("{0}")]
    Value(String),
    /// Its GPS time is too far from now.
    #[error("its GPS time is {0:.3} s from now (more than max_offset_s)")]
    Time(f64),
    /// Not a ROS 2 `NavSatFix` (CDR).
    #[error("not a sensor_msgs/msg/NavSatFix: {0}")]
    Cdr(String),
    /// A `NavSatFix` whose status says there is no fix (or does not say).
    #[error("NavSatFix status {0} (no fix)")]
    NoFix(i8),
}

/// The GPS time of a solution and its `t_imu_ns`, with the bridge's time of its arrival.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsAnchor {
    /// GPS seconds (week * 604800 + time of week).
    pub gps_s: f64,
    /// The solution's `t_imu_ns` (navd's IMU clock).
    pub t_imu_ns: i64,
    /// When the bridge received it (`CLOCK_MONOTONIC`, ns).
    pub t_arrival_ns: i64,
}

impl GpsAnchor {
    /// The anchor of a solution that carries a GPS time.
    pub fn of(s: &NavSolution, t_arrival_ns: i64) -> Option<Self> {
        gps_seconds(s.gps_week, s.gps_tow_s).map(|gps_s| Self {
            gps_s,
            t_imu_ns: s.t_imu_ns,
            t_arrival_ns,
        })
    }
}

/// GPS seconds of a week and time of week, if both are known and in range.
fn gps_seconds(week: i32, tow_s: f64) -> Option<f64> {
    (week >= 0 && tow_s.is_finite() && (0.0..WEEK_S).contains(&tow_s))
        .then(|| f64::from(week) * WEEK_S + tow_s)
}

/// The fix in `bytes`, if it is a valid `GnssFix_v1`. `encoding` is the Zenoh encoding.
pub fn decode_fix(bytes: &[u8], encoding: &str) -> Result<GnssFixMsg, Reject> {
    if let Some((_, schema)) = encoding.split_once(';')
        && schema != GnssFixMsg::TYPE_NAME
    {
        return Err(Reject::Encoding(encoding.to_owned()));
    }
    let m = GnssFixMsg::from_bytes(bytes).ok_or(Reject::Size(bytes.len()))?;
    check_fix(m)
}

/// GPS seconds (week, time of week) of a UTC stamp, `None` for a zero stamp or one before
/// the GPS epoch.
pub fn gps_of_utc(sec: i32, nanosec: u32, leap_seconds: i32) -> Option<(i32, f64)> {
    if sec == 0 && nanosec == 0 {
        return None;
    }
    let ns = (i128::from(sec) - i128::from(crate::ros2::convert::GPS_EPOCH_UNIX_S)
        + i128::from(leap_seconds))
        * 1_000_000_000
        + i128::from(nanosec);
    if ns < 0 {
        return None;
    }
    let week_ns = WEEK_S as i128 * 1_000_000_000;
    let week = i32::try_from(ns / week_ns).ok()?;
    Some((week, (ns % week_ns) as f64 * 1e-9))
}

/// The `GnssFix_v1` of a ROS 2 `NavSatFix` payload (CDR with its encapsulation header);
/// `seq` is the driver's sequence number (the rmw_zenoh attachment's), `t_meas_ns` is left 0
/// (the caller stamps it).
pub fn navsatfix_to_fix(payload: &[u8], seq: u64, leap_seconds: i32) -> Result<GnssFixMsg, Reject> {
    let m: NavSatFix = crate::ros2::msg::decode(payload).map_err(|e| Reject::Cdr(e.to_string()))?;
    if m.status.status < NavSatStatus::STATUS_FIX {
        return Err(Reject::NoFix(m.status.status));
    }
    if m.position_covariance_type == NavSatFix::COVARIANCE_TYPE_UNKNOWN {
        return Err(Reject::Value(
            "position_covariance_type UNKNOWN: navd needs the position's sigmas".into(),
        ));
    }
    let c = &m.position_covariance;
    let sigma = |v: f64| if v > 0.0 { v.sqrt() } else { v };
    let (gps_week, gps_tow_s) =
        gps_of_utc(m.header.stamp.sec, m.header.stamp.nanosec, leap_seconds)
            .unwrap_or((-1, f64::NAN));
    let fix_quality = match m.status.status {
        NavSatStatus::STATUS_FIX => 1,
        _ => 2,
    };
    check_fix(GnssFixMsg {
        layout_version: LAYOUT_VERSION,
        has_velocity: 0,
        seq,
        t_meas_ns: 0,
        t_send_ns: 0,
        gps_week,
        fix_quality,
        gps_tow_s,
        lat_rad: m.latitude.to_radians(),
        lon_rad: m.longitude.to_radians(),
        h_m: m.altitude,
        // ENU rows: E, N, U; navd's sigmas are N, E, D.
        sigma_pos_n_m: [sigma(c[4]), sigma(c[0]), sigma(c[8])],
        v_n_mps: [0.0; 3],
        sigma_v_n_mps: [0.0; 3],
        num_satellites: 0,
        reserved0: 0,
    })
}

/// The checks of a fix's values.
fn check_fix(m: GnssFixMsg) -> Result<GnssFixMsg, Reject> {
    if m.layout_version != LAYOUT_VERSION {
        return Err(Reject::LayoutVersion(m.layout_version));
    }
    if m.has_velocity > 1 {
        return Err(Reject::HasVelocity(m.has_velocity));
    }
    let bad = |what: &str| Err(Reject::Value(what.to_owned()));
    let half_pi = std::f64::consts::FRAC_PI_2;
    let pi = std::f64::consts::PI;
    if !(m.lat_rad.is_finite() && m.lat_rad.abs() <= half_pi) {
        return bad(&format!("lat_rad {} is not within +-pi/2", m.lat_rad));
    }
    if !(m.lon_rad.is_finite() && m.lon_rad.abs() <= pi) {
        return bad(&format!("lon_rad {} is not within +-pi", m.lon_rad));
    }
    if !(m.h_m.is_finite() && (-1000.0..=100_000.0).contains(&m.h_m)) {
        return bad(&format!("h_m {} is not within -1000..=100000 m", m.h_m));
    }
    let positive = |v: &[f64; 3]| v.iter().all(|x| x.is_finite() && *x > 0.0);
    if !positive(&m.sigma_pos_n_m) {
        return bad(&format!(
            "sigma_pos_n_m {:?} is not positive and finite",
            m.sigma_pos_n_m
        ));
    }
    if m.has_velocity == 1 {
        if !m.v_n_mps.iter().all(|x| x.is_finite()) {
            return bad(&format!("v_n_mps {:?} is not finite", m.v_n_mps));
        }
        if !positive(&m.sigma_v_n_mps) {
            return bad(&format!(
                "sigma_v_n_mps {:?} is not positive and finite",
                m.sigma_v_n_mps
            ));
        }
    }
    Ok(m)
}

/// How a fix was stamped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stamp {
    /// From its GPS time.
    GpsTime,
    /// At arrival minus the latency.
    Arrival,
}

/// `t_meas_ns` of `fix` in navd's clock.
pub fn restamp(
    fix: &GnssFixMsg,
    clock: InboundClock,
    anchor: Option<GpsAnchor>,
    arrival_ns: i64,
    latency_s: f64,
    max_offset_s: f64,
) -> Result<(i64, Stamp), Reject> {
    if clock == InboundClock::GpsTime
        && let (Some(a), Some(gps)) = (anchor, gps_seconds(fix.gps_week, fix.gps_tow_s))
    {
        let since_fix = gps - a.gps_s;
        let gps_now = (arrival_ns - a.t_arrival_ns) as f64 * 1e-9;
        let offset = since_fix - gps_now;
        if offset.is_nan() || offset.abs() > max_offset_s {
            return Err(Reject::Time(offset));
        }
        return Ok((
            a.t_imu_ns + (since_fix * 1e9).round() as i64,
            Stamp::GpsTime,
        ));
    }
    Ok((
        arrival_ns - (latency_s * 1e9).round() as i64,
        Stamp::Arrival,
    ))
}

/// Counters of the inbound path (shared with the status).
#[derive(Debug, Default)]
pub struct GnssInCounters {
    /// Samples received on the key.
    pub received: AtomicU64,
    /// Fixes republished to `<prefix>/gnss`.
    pub forwarded: AtomicU64,
    /// ... of which stamped at arrival (`gps_time` without a GPS time or an anchor).
    pub stamped_at_arrival: AtomicU64,
    /// Rejected: wrong size.
    pub rejected_size: AtomicU64,
    /// Rejected: an encoding of another type.
    pub rejected_encoding: AtomicU64,
    /// Rejected: another layout version or `has_velocity`.
    pub rejected_layout: AtomicU64,
    /// Rejected: a value out of its domain.
    pub rejected_value: AtomicU64,
    /// Rejected: the GPS time too far from now.
    pub rejected_time: AtomicU64,
    /// Rejected: not a ROS 2 `NavSatFix`.
    pub rejected_decode: AtomicU64,
    /// Rejected: a `NavSatFix` without a fix.
    pub rejected_no_fix: AtomicU64,
    /// The iceoryx2 publish failed.
    pub publish_errors: AtomicU64,
}

/// A snapshot of [`GnssInCounters`] for the status.
#[derive(Debug, Clone, Default, Serialize)]
pub struct GnssInSnapshot {
    /// The key.
    pub key: String,
    /// See [`GnssInCounters`].
    pub received: u64,
    /// See [`GnssInCounters`].
    pub forwarded: u64,
    /// See [`GnssInCounters`].
    pub stamped_at_arrival: u64,
    /// Sum of the rejections.
    pub rejected: u64,
    /// See [`GnssInCounters`].
    pub rejected_size: u64,
    /// See [`GnssInCounters`].
    pub rejected_encoding: u64,
    /// See [`GnssInCounters`].
    pub rejected_layout: u64,
    /// See [`GnssInCounters`].
    pub rejected_value: u64,
    /// See [`GnssInCounters`].
    pub rejected_time: u64,
    /// See [`GnssInCounters`].
    pub rejected_decode: u64,
    /// See [`GnssInCounters`].
    pub rejected_no_fix: u64,
    /// See [`GnssInCounters`].
    pub publish_errors: u64,
}

impl GnssInCounters {
    /// A snapshot.
    pub fn snapshot(&self, key: &str) -> GnssInSnapshot {
        let g = |a: &AtomicU64| a.load(Ordering::Relaxed);
        let mut s = GnssInSnapshot {
            key: key.to_owned(),
            received: g(&self.received),
            forwarded: g(&self.forwarded),
            stamped_at_arrival: g(&self.stamped_at_arrival),
            rejected: 0,
            rejected_size: g(&self.rejected_size),
            rejected_encoding: g(&self.rejected_encoding),
            rejected_layout: g(&self.rejected_layout),
            rejected_value: g(&self.rejected_value),
            rejected_time: g(&self.rejected_time),
            rejected_decode: g(&self.rejected_decode),
            rejected_no_fix: g(&self.rejected_no_fix),
            publish_errors: g(&self.publish_errors),
        };
        s.rejected = s.rejected_size
            + s.rejected_encoding
            + s.rejected_layout
            + s.rejected_value
            + s.rejected_time
            + s.rejected_decode
            + s.rejected_no_fix;
        s
    }

    fn count(&self, r: &Reject) {
        let c = match r {
            Reject::Size(_) => &self.rejected_size,
            Reject::Encoding(_) => &self.rejected_encoding,
            Reject::LayoutVersion(_) | Reject::HasVelocity(_) => &self.rejected_layout,
            Reject::Value(_) => &self.rejected_value,
            Reject::Time(_) => &self.rejected_time,
            Reject::Cdr(_) => &self.rejected_decode,
            Reject::NoFix(_) => &self.rejected_no_fix,
        };
        c.fetch_add(1, Ordering::Relaxed);
    }
}

/// What the inbound thread needs.
pub struct GnssInParams {
    /// The Zenoh key.
    pub key: String,
    /// Native `GnssFix_v1` or ROS 2 `NavSatFix`.
    pub encoding: InboundEncoding,
    /// GPS - UTC (s), for the `NavSatFix` stamps.
    pub leap_seconds: i32,
    /// The clock.
    pub clock: InboundClock,
    /// `latency_s`.
    pub latency_s: f64,
    /// `max_offset_s`.
    pub max_offset_s: f64,
}

/// The inbound loop: runs in its own thread until `stop`, with its own iceoryx2 node and
/// GNSS publisher (iceoryx2 ports stay in the thread that made them). Returns an error if
/// the publisher or the subscriber cannot be created; `ready` is set once both exist.
pub fn run(
    settings: &crate::ipc::IpcSettings,
    session: &zenoh::Session,
    params: &GnssInParams,
    anchor: &Mutex<Option<GpsAnchor>>,
    counters: &GnssInCounters,
    stop: &AtomicBool,
    ready: &AtomicBool,
) -> Result<(), super::BridgeError> {
    use crate::ros2::rmw_zenoh::Attachment;
    use zenoh::Wait;
    let node = crate::ipc::NavdNode::new(settings, "navd-bridge-gnss")?;
    let publisher = crate::ipc::GnssPublisher::new(&node)?;
    let subscriber = session
        .declare_subscriber(params.key.clone())
        .with(zenoh::handlers::RingChannel::new(16))
        .wait()
        .map_err(|e| super::BridgeError::Zenoh {
            what: format!("cannot subscribe to `{}`", params.key),
            message: e.to_string(),
        })?;
    ready.store(true, Ordering::Release);
    tracing::info!(
        "inbound GNSS: Zenoh `{}` -> iceoryx2 `{}`",
        params.key,
        publisher.service()
    );
    let mut reject_log = LogLimiter::new(5, 10.0);
    let mut publish_log = LogLimiter::new(3, 10.0);
    let mut arrival_log = LogLimiter::new(1, 60.0);
    while !stop.load(Ordering::Relaxed) {
        let sample = match subscriber.recv_timeout(Duration::from_millis(100)) {
            Ok(Some(s)) => s,
            Ok(None) => continue,
            Err(e) => {
                tracing::error!("inbound GNSS: the Zenoh subscriber ended: {e}");
                break;
            }
        };
        let arrival_ns = monotonic_ns();
        counters.received.fetch_add(1, Ordering::Relaxed);
        let bytes = sample.payload().to_bytes();
        let encoding = sample.encoding().to_string();
        let a = *anchor.lock().unwrap_or_else(|p| p.into_inner());
        let decoded = match params.encoding {
            InboundEncoding::Native => decode_fix(&bytes, &encoding),
            InboundEncoding::Ros2 => {
                let seq = sample
                    .attachment()
                    .and_then(|a| Attachment::from_bytes(&a.to_bytes()).ok())
                    .map(|a| a.sequence_number as u64)
                    .unwrap_or_else(|| counters.received.load(Ordering::Relaxed));
                navsatfix_to_fix(&bytes, seq, params.leap_seconds)
            }
        };
        let checked = decoded.and_then(|fix| {
            restamp(
                &fix,
                params.clock,
                a,
                arrival_ns,
                params.latency_s,
                params.max_offset_s,
            )
            .map(|t| (fix, t))
        });
        let (mut fix, (t_meas_ns, stamp)) = match checked {
            Ok(x) => x,
            Err(why) => {
                counters.count(&why);
                if let Some(suppressed) = reject_log.allow(arrival_ns) {
                    tracing::warn!(
                        key = %sample.key_expr(),
                        suppressed,
                        "inbound GNSS sample rejected: {why}"
                    );
                }
                continue;
            }
        };
        if stamp == Stamp::Arrival && params.clock == InboundClock::GpsTime {
            counters.stamped_at_arrival.fetch_add(1, Ordering::Relaxed);
            if let Some(suppressed) = arrival_log.allow(arrival_ns) {
                tracing::info!(
                    suppressed,
                    "inbound GNSS: fix stamped at arrival (no GPS time in the fix, or no \
                     solution with a GPS time yet)"
                );
            }
        }
        fix.t_meas_ns = t_meas_ns;
        match publisher.publish_stamped(&fix) {
            Ok(_) => {
                counters.forwarded.fetch_add(1, Ordering::Relaxed);
            }
            Err(e) => {
                counters.publish_errors.fetch_add(1, Ordering::Relaxed);
                if let Some(suppressed) = publish_log.allow(arrival_ns) {
                    tracing::warn!(suppressed, "inbound GNSS: {e}");
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fix() -> GnssFixMsg {
        GnssFixMsg {
            layout_version: LAYOUT_VERSION,
            has_velocity: 1,
            seq: 7,
            t_meas_ns: 123,
            t_send_ns: 0,
            gps_week: 2300,
            fix_quality: 4,
            gps_tow_s: 100.25,
            lat_rad: 0.8,
            lon_rad: 0.1,
            h_m: 300.0,
            sigma_pos_n_m: [0.5, 0.5, 1.0],
            v_n_mps: [1.0, 2.0, 0.0],
            sigma_v_n_mps: [0.1; 3],
            num_satellites: 12,
            reserved0: 0,
        }
    }

    #[test]
    fn a_valid_fix_decodes_and_bad_ones_say_why() {
        let f = fix();
        let enc = GnssFixMsg::encoding();
        assert_eq!(decode_fix(f.as_bytes(), &enc), Ok(f));
        assert_eq!(decode_fix(f.as_bytes(), "zenoh/bytes"), Ok(f));
        assert_eq!(decode_fix(&[0u8; 7], &enc), Err(Reject::Size(7)));
        assert!(matches!(
            decode_fix(
                f.as_bytes(),
                "application/octet-stream;navd::NavSolution_v2"
            ),
            Err(Reject::Encoding(_))
        ));
        let with = |g: fn(&mut GnssFixMsg)| {
            let mut m = fix();
            g(&mut m);
            decode_fix(m.as_bytes(), &enc)
        };
        assert_eq!(
            with(|m| m.layout_version = 2),
            Err(Reject::LayoutVersion(2))
        );
        assert_eq!(with(|m| m.has_velocity = 3), Err(Reject::HasVelocity(3)));
        for g in [
            (|m: &mut GnssFixMsg| m.lat_rad = f64::NAN) as fn(&mut GnssFixMsg),
            |m| m.lat_rad = 2.0,
            |m| m.lon_rad = -4.0,
            |m| m.h_m = 1e7,
            |m| m.sigma_pos_n_m[1] = 0.0,
            |m| m.v_n_mps[2] = f64::INFINITY,
            |m| m.sigma_v_n_mps[0] = -1.0,
        ] {
            assert!(matches!(with(g), Err(Reject::Value(_))));
        }
        // Without a velocity, the velocity fields are not looked at.
        assert!(
            with(|m| {
                m.has_velocity = 0;
                m.v_n_mps = [f64::NAN; 3];
            })
            .is_ok()
        );
    }

    fn navsatfix(status: i8, cov_type: u8) -> Vec<u8> {
        use crate::ros2::msg::{Header, Time};
        crate::ros2::msg::encode(&NavSatFix {
            header: Header {
                // GPS week 2300, 100.25 s, in UTC (18 leap seconds).
                stamp: Time {
                    sec: 315_964_800 + 2300 * 604_800 + 100 - 18,
                    nanosec: 250_000_000,
                },
                frame_id: "gps".into(),
            },
            status: NavSatStatus { status, service: 1 },
            latitude: 45.0,
            longitude: -120.0,
            altitude: 300.0,
            position_covariance: [0.36, 0.0, 0.0, 0.0, 0.25, 0.0, 0.0, 0.0, 1.0],
            position_covariance_type: cov_type,
        })
        .unwrap()
    }

    #[test]
    fn a_ros2_navsatfix_becomes_a_gnss_fix_and_bad_ones_say_why() {
        let f = navsatfix_to_fix(&navsatfix(0, 2), 9, 18).unwrap();
        assert_eq!(
            (f.gps_week, f.seq, f.fix_quality, f.has_velocity),
            (2300, 9, 1, 0)
        );
        assert!((f.gps_tow_s - 100.25).abs() < 1e-9);
        assert!((f.lat_rad - 45f64.to_radians()).abs() < 1e-15);
        assert!((f.lon_rad + 120f64.to_radians()).abs() < 1e-15);
        assert_eq!(f.h_m, 300.0);
        // ENU variances E 0.36, N 0.25, U 1: sigmas N 0.5, E 0.6, D 1.
        for (a, b) in f.sigma_pos_n_m.iter().zip([0.5, 0.6, 1.0]) {
            assert!((a - b).abs() < 1e-15);
        }
        assert_eq!(
            navsatfix_to_fix(&navsatfix(1, 2), 9, 18)
                .unwrap()
                .fix_quality,
            2
        );
        assert_eq!(
            navsatfix_to_fix(&navsatfix(-1, 2), 9, 18),
            Err(Reject::NoFix(-1))
        );
        assert_eq!(
            navsatfix_to_fix(&navsatfix(-2, 2), 9, 18),
            Err(Reject::NoFix(-2))
        );
        assert!(matches!(
            navsatfix_to_fix(&navsatfix(0, 0), 9, 18),
            Err(Reject::Value(_))
        ));
        let good = navsatfix(0, 2);
        assert!(matches!(
            navsatfix_to_fix(&good[..30], 9, 18),
            Err(Reject::Cdr(_))
        ));
        assert!(matches!(
            navsatfix_to_fix(b"garbage", 9, 18),
            Err(Reject::Cdr(_))
        ));
        // A zero stamp: no GPS time.
        assert_eq!(gps_of_utc(0, 0, 18), None);
        assert_eq!(gps_of_utc(315_964_800 - 18, 0, 18), Some((0, 0.0)));
        assert_eq!(gps_of_utc(100, 0, 18), None);
    }

    #[test]
    fn gps_time_maps_through_the_solution_and_arrival_subtracts_the_latency() {
        let f = fix(); // week 2300, 100.25 s
        let anchor = GpsAnchor {
            gps_s: 2300.0 * WEEK_S + 100.0,
            t_imu_ns: 5_000_000_000,
            t_arrival_ns: 9_000_000_000,
        };
        // The fix is 0.25 s after the solution's epoch: 5.25 s in navd's IMU clock.
        let arrival = 9_400_000_000;
        assert_eq!(
            restamp(&f, InboundClock::GpsTime, Some(anchor), arrival, 0.05, 10.0),
            Ok((5_250_000_000, Stamp::GpsTime))
        );
        // A fix a week off (wrong week number) is rejected.
        let mut w = f;
        w.gps_week = 2301;
        assert!(matches!(
            restamp(&w, InboundClock::GpsTime, Some(anchor), arrival, 0.0, 10.0),
            Err(Reject::Time(_))
        ));
        // No anchor, or no GPS time in the fix: at arrival minus the latency.
        assert_eq!(
            restamp(&f, InboundClock::GpsTime, None, arrival, 0.05, 10.0),
            Ok((9_350_000_000, Stamp::Arrival))
        );
        let mut n = f;
        n.gps_tow_s = f64::NAN;
        assert_eq!(
            restamp(&n, InboundClock::GpsTime, Some(anchor), arrival, 0.0, 10.0),
            Ok((arrival, Stamp::Arrival))
        );
        assert_eq!(
            restamp(&f, InboundClock::Arrival, Some(anchor), arrival, 0.1, 10.0),
            Ok((9_300_000_000, Stamp::Arrival))
        );
    }
}
