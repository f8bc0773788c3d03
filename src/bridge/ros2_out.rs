//! navd's solution and status as ROS 2 topics on Zenoh, under `rmw_zenoh`'s conventions
//! ([`crate::ros2`]), so that a ROS 2 Jazzy system with `rmw_zenoh_cpp` sees a node
//! (`navd_bridge`) publishing `NavSatFix`, `Odometry`, `Imu` and `DiagnosticArray`.
//!
//! - [`Ros2Graph`]: the node and its entities in the ROS 2 graph: the node's liveliness token,
//!   declared when the bridge starts, then one per publisher (and one for the inbound
//!   `NavSatFix` subscription), all undeclared when it stops.
//! - [`SolutionEncoder`] (fix, odom, imu) and [`DiagnosticsEncoder`]: [`Encoder`]s, decimated
//!   and put by [`super::outbound::Output`] like the native outputs (congestion control
//!   `Drop`, no queue): payload CDR little-endian with its encapsulation header, the 33-byte
//!   rmw_zenoh attachment (sequence number from 1, the bridge's system time at publish, the
//!   publisher's GID), Zenoh's default encoding (rmw_zenoh sets none).
//! - [`OdomAnchor`]: the origin of the odometry's world frame: configured, or the first
//!   aligned position, written to the anchor file and read back by the next start, so that
//!   the frame stays where it was across restarts of the bridge. It is fixed once per run.
//!
//! `header.stamp` is the solution's measurement time in UTC from its GPS time (`[ros2]
//! leap_seconds`); a solution without GPS time is stamped with the bridge's system clock when
//! it arrives (counted, `stamped_by_bridge`), and so is every diagnostics message (navd's
//! status has no GPS time).
//!
//! The publishers' QoS in their tokens is reliable, volatile, keep last 1 (`::,1:,:,:,,`):
//! what an rmw_zenoh publisher with that profile does on Zenoh (a reliable link, congestion
//! control `Drop`, no history), compatible with subscriptions of either reliability (a
//! best-effort publisher would be "incompatible" with the default, reliable, subscriptions).

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};
use zenoh::Wait;

use super::BridgeError;
use super::config::Ros2Section;
use super::outbound::{Encoded, Encoder};
use crate::earth::Geodetic;
use crate::ipc::abi::{NavSolution, NavStatus};
use crate::ros2::Ros2Error;
use crate::ros2::convert::{
    EnuAnchor, FrameIds, anchor_candidate, diagnostics, imu, nav_sat_fix, odometry, solution_stamp,
    time_from_unix_ns,
};
use crate::ros2::msg::{self, RosMessage, Time};
use crate::ros2::rmw_zenoh::{
    Durability, History, NodeEntity, PublisherEntity, Qos, Reliability, RmwDuration,
};

/// The QoS the bridge's publishers announce: reliable, volatile, keep last 1.
pub fn publisher_qos() -> Qos {
    Qos {
        reliability: Reliability::Reliable,
        durability: Durability::Volatile,
        history: History::KeepLast,
        depth: 1,
        deadline: RmwDuration::INFINITE,
        lifespan: RmwDuration::INFINITE,
        ..Qos::default()
    }
}

/// The bridge's system clock (ns since the Unix epoch).
pub fn unix_now_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
        .unwrap_or(0)
}

fn zenoh_err(what: String) -> impl FnOnce(zenoh::Error) -> BridgeError {
    move |e| BridgeError::Zenoh {
        what,
        message: e.to_string(),
    }
}

fn ros2_err(e: Ros2Error) -> BridgeError {
    BridgeError::Thread(format!("ROS 2: {e}"))
}

/// The node and its liveliness tokens.
pub struct Ros2Graph {
    node: NodeEntity,
    next_id: u64,
    tokens: Vec<(String, zenoh::liveliness::LivelinessToken)>,
}

impl Ros2Graph {
    /// The node of `[ros2]` in `session`, its token declared.
    pub fn new(session: &zenoh::Session, r: &Ros2Section) -> Result<Self, BridgeError> {
        let mut node = NodeEntity::new(
            r.domain_id,
            &session.zid().to_string(),
            0,
            r.namespace(),
            &r.node_name,
        )
        .map_err(ros2_err)?;
        node.enclave = r.enclave().to_owned();
        let mut g = Self {
            node,
            next_id: 1,
            tokens: Vec::new(),
        };
        let token = g.node.liveliness_token();
        g.declare(session, token)?;
        Ok(g)
    }

    /// The node.
    pub fn node(&self) -> &NodeEntity {
        &self.node
    }

    /// The next entity of the node: a publisher of `topic` with type `M` (its token is
    /// declared by [`Self::declare`] once its Zenoh publisher exists).
    pub fn publisher<M: RosMessage>(
        &mut self,
        topic: &str,
    ) -> Result<PublisherEntity, BridgeError> {
        let id = self.next_id;
        self.next_id += 1;
        PublisherEntity::new::<M>(&self.node, id, topic, publisher_qos()).map_err(ros2_err)
    }

    /// The token of a subscription of `topic` with type `M` (QoS: reliable, keep last 16,
    /// the inbound ring's depth), and the key its samples arrive on.
    pub fn subscription<M: RosMessage>(
        &mut self,
        topic: &str,
    ) -> Result<(String, String), BridgeError> {
        let id = self.next_id;
        self.next_id += 1;
        let qos = Qos {
            depth: 16,
            ..publisher_qos()
        };
        let e = PublisherEntity::new::<M>(&self.node, id, topic, qos).map_err(ros2_err)?;
        let token = self
            .node
            .subscription_token(id, &e.topic, &e.type_info, &qos)
            .map_err(ros2_err)?;
        Ok((token, e.key_expr))
    }

    /// Declares a liveliness token.
    pub fn declare(&mut self, session: &zenoh::Session, key: String) -> Result<(), BridgeError> {
        let t = session
            .liveliness()
            .declare_token(key.clone())
            .wait()
            .map_err(zenoh_err(format!(
                "cannot declare the liveliness token `{key}`"
            )))?;
        tracing::debug!("ROS 2: liveliness token `{key}`");
        self.tokens.push((key, t));
        Ok(())
    }

    /// The tokens declared, in order.
    pub fn tokens(&self) -> Vec<&str> {
        self.tokens.iter().map(|(k, _)| k.as_str()).collect()
    }

    /// Undeclares every token, the entities' before the node's.
    pub fn undeclare(mut self) {
        while let Some((key, t)) = self.tokens.pop() {
            if let Err(e) = t.undeclare().wait() {
                tracing::warn!("ROS 2: cannot undeclare the liveliness token `{key}`: {e}");
            }
        }
    }
}

/// The anchor file's content (TOML: its floats are written in the shortest form that reads
/// back to the same bits, and read back exactly).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnchorFile {
    /// `"navd-odom-anchor/1"`.
    pub format: String,
    /// Latitude (rad): the value used.
    pub lat_rad: f64,
    /// Longitude (rad): the value used.
    pub lon_rad: f64,
    /// Height above the ellipsoid (m).
    pub h_m: f64,
    /// Latitude (deg), for people.
    pub lat_deg: f64,
    /// Longitude (deg), for people.
    pub lon_deg: f64,
    /// GPS week of the solution that set it (-1: unknown).
    pub gps_week: i32,
    /// GPS time of week (s) of that solution (absent: unknown).
    pub gps_tow_s: Option<f64>,
}

/// The format name of [`AnchorFile`].
pub const ANCHOR_FORMAT: &str = "navd-odom-anchor/1";

impl AnchorFile {
    /// Reads and checks an anchor file.
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
        let a: Self = toml::from_str(&text).map_err(|e| e.message().to_owned())?;
        if a.format != ANCHOR_FORMAT {
            return Err(format!("format `{}`, expected `{ANCHOR_FORMAT}`", a.format));
        }
        EnuAnchor::new(a.geodetic()).map_err(|e| e.to_string())?;
        Ok(a)
    }

    /// The position.
    pub fn geodetic(&self) -> Geodetic {
        Geodetic {
            lat: self.lat_rad,
            lon: self.lon_rad,
            h: self.h_m,
        }
    }

    fn of(p: &Geodetic, sol: &NavSolution) -> Self {
        Self {
            format: ANCHOR_FORMAT.into(),
            lat_rad: p.lat,
            lon_rad: p.lon,
            h_m: p.h,
            lat_deg: p.lat.to_degrees(),
            lon_deg: p.lon.to_degrees(),
            gps_week: sol.gps_week,
            gps_tow_s: sol.gps_tow_s.is_finite().then_some(sol.gps_tow_s),
        }
    }

    /// Writes it to `path` whole or not at all (a temporary file beside it, renamed).
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        use std::io::Write;
        if let Some(dir) = path.parent()
            && !dir.as_os_str().is_empty()
        {
            std::fs::create_dir_all(dir)?;
        }
        let tmp = path.with_extension("toml.tmp");
        {
            let mut f = std::fs::File::create(&tmp)?;
            let text = toml::to_string(self).map_err(std::io::Error::other)?;
            f.write_all(
                b"# navd-bridge: the origin of the ROS 2 odometry's frame (the first aligned \
                  position).\n# Remove this file to anchor anew at the next start.\n",
            )?;
            f.write_all(text.as_bytes())?;
            f.sync_all()?;
        }
        std::fs::rename(&tmp, path)
    }
}

/// Where the anchor of this run comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnchorSource {
    /// `[ros2] anchor_lat_deg, anchor_lon_deg, anchor_h_m`.
    Configured,
    /// The anchor file of an earlier run.
    File,
    /// The first aligned position of this run (`None` until then).
    FirstAligned,
}

/// The odometry's origin for this run.
#[derive(Debug)]
pub struct OdomAnchor {
    anchor: Option<EnuAnchor>,
    source: AnchorSource,
    path: PathBuf,
}

impl OdomAnchor {
    /// The anchor of `[ros2]`: configured, else read from the anchor file if it exists, else
    /// to be set by the first aligned solution. An anchor file that exists but cannot be
    /// read is an error (the frame would move): remove it to re-anchor.
    pub fn load(r: &Ros2Section) -> Result<Self, BridgeError> {
        let path = r.anchor_path();
        if let Some(p) = r.configured_anchor() {
            let anchor = EnuAnchor::new(p).map_err(ros2_err)?;
            return Ok(Self {
                anchor: Some(anchor),
                source: AnchorSource::Configured,
                path,
            });
        }
        if path.exists() {
            let a = AnchorFile::read(&path).map_err(|e| {
                BridgeError::Thread(format!(
                    "ROS 2: the odometry anchor file {} cannot be used: {e} (remove it to \
                     anchor at the next aligned position)",
                    path.display()
                ))
            })?;
            tracing::info!(
                "ROS 2: odometry anchor {:.9} deg, {:.9} deg, {:.3} m from {}",
                a.lat_deg,
                a.lon_deg,
                a.h_m,
                path.display()
            );
            return Ok(Self {
                anchor: Some(EnuAnchor::new(a.geodetic()).map_err(ros2_err)?),
                source: AnchorSource::File,
                path,
            });
        }
        Ok(Self {
            anchor: None,
            source: AnchorSource::FirstAligned,
            path,
        })
    }

    /// Where it comes from.
    pub fn source(&self) -> AnchorSource {
        self.source
    }

    /// The anchor, set from `sol` (and written to the file) if there is none yet and `sol` is
    /// aligned with a valid position.
    pub fn get_or_set(&mut self, sol: &NavSolution) -> Option<&EnuAnchor> {
        if self.anchor.is_none() {
            let p = anchor_candidate(sol)?;
            let a = EnuAnchor::new(p).ok()?;
            let file = AnchorFile::of(&p, sol);
            match file.write(&self.path) {
                Ok(()) => tracing::info!(
                    "ROS 2: odometry anchored at the first aligned position {:.9} deg, \
                     {:.9} deg, {:.3} m (seq {}), kept in {}",
                    file.lat_deg,
                    file.lon_deg,
                    file.h_m,
                    sol.seq,
                    self.path.display()
                ),
                Err(e) => tracing::warn!(
                    "ROS 2: odometry anchored at {:.9} deg, {:.9} deg, {:.3} m, but it cannot \
                     be kept in {}: {e} (a restarted bridge will anchor anew)",
                    file.lat_deg,
                    file.lon_deg,
                    file.h_m,
                    self.path.display()
                ),
            }
            self.anchor = Some(a);
        }
        self.anchor.as_ref()
    }
}

/// Which message a [`SolutionEncoder`] makes.
#[derive(Debug)]
pub enum SolutionTopic {
    /// `sensor_msgs/msg/NavSatFix`.
    Fix,
    /// `nav_msgs/msg/Odometry` with its anchor.
    Odom(OdomAnchor),
    /// `sensor_msgs/msg/Imu`.
    Imu,
}

/// A ROS 2 topic of the solution.
pub struct SolutionEncoder {
    topic: SolutionTopic,
    entity: PublisherEntity,
    frames: FrameIds,
    leap_seconds: i32,
}

impl SolutionEncoder {
    /// The encoder of `entity` (made by [`Ros2Graph::publisher`] with the matching type).
    pub fn new(
        topic: SolutionTopic,
        entity: PublisherEntity,
        frames: FrameIds,
        leap_seconds: i32,
    ) -> Self {
        Self {
            topic,
            entity,
            frames,
            leap_seconds,
        }
    }
}

/// The stamp of a solution: its GPS time in UTC, else the bridge's clock (true).
fn stamp_of(sol: &NavSolution, leap_seconds: i32) -> (Time, bool) {
    match solution_stamp(sol, leap_seconds) {
        Some(t) => (t, false),
        None => (time_from_unix_ns(unix_now_ns()).unwrap_or_default(), true),
    }
}

fn sample<M: RosMessage>(
    m: &M,
    entity: &mut PublisherEntity,
    stamped_by_bridge: bool,
) -> Option<Encoded> {
    let payload = msg::encode(m).ok()?;
    Some(Encoded {
        payload,
        attachment: Some(entity.next_attachment(unix_now_ns()).to_vec()),
        stamped_by_bridge,
    })
}

impl Encoder<NavSolution> for SolutionEncoder {
    fn key(&self) -> &str {
        &self.entity.key_expr
    }
    fn ros2_topic(&self) -> Option<&str> {
        Some(&self.entity.topic)
    }
    fn express(&self) -> bool {
        false
    }
    fn encoding(&self) -> String {
        String::new()
    }
    fn encode(&mut self, sol: &NavSolution, _out_seq: u64, _every: u64) -> Option<Encoded> {
        let (stamp, by_bridge) = stamp_of(sol, self.leap_seconds);
        match &mut self.topic {
            SolutionTopic::Fix => {
                let m = nav_sat_fix(sol, stamp, &self.frames);
                sample(&m, &mut self.entity, by_bridge)
            }
            SolutionTopic::Imu => {
                let m = imu(sol, stamp, &self.frames);
                sample(&m, &mut self.entity, by_bridge)
            }
            SolutionTopic::Odom(anchor) => {
                let a = anchor.get_or_set(sol)?;
                let m = odometry(sol, stamp, a, &self.frames).ok()?;
                sample(&m, &mut self.entity, by_bridge)
            }
        }
    }
}

/// `/diagnostics` of the status.
pub struct DiagnosticsEncoder {
    entity: PublisherEntity,
    hardware_id: String,
}

impl DiagnosticsEncoder {
    /// The encoder of `entity` (a `DiagnosticArray` publisher).
    pub fn new(entity: PublisherEntity, hardware_id: String) -> Self {
        Self {
            entity,
            hardware_id,
        }
    }
}

impl Encoder<NavStatus> for DiagnosticsEncoder {
    fn key(&self) -> &str {
        &self.entity.key_expr
    }
    fn ros2_topic(&self) -> Option<&str> {
        Some(&self.entity.topic)
    }
    fn express(&self) -> bool {
        false
    }
    fn encoding(&self) -> String {
        String::new()
    }
    fn encode(&mut self, status: &NavStatus, _out_seq: u64, _every: u64) -> Option<Encoded> {
        let stamp = time_from_unix_ns(unix_now_ns()).unwrap_or_default();
        let m = diagnostics(status, stamp, &self.hardware_id);
        sample(&m, &mut self.entity, true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ipc::abi::{solution_flags, solution_valid};
    use crate::ros2::msg::{NavSatFix, Odometry};
    use crate::ros2::rmw_zenoh::Attachment;

    fn node() -> NodeEntity {
        NodeEntity::new(0, "ab12", 0, "/", "navd_bridge").unwrap()
    }

    fn solution(seq: u64) -> NavSolution {
        let mut s = NavSolution::empty();
        s.seq = seq;
        s.flags = solution_flags::ALIGNED;
        s.valid = solution_valid::ALL;
        s.lat_rad = 0.5;
        s.lon_rad = 0.2;
        s.h_m = 100.0;
        s.q_b_n = [1.0, 0.0, 0.0, 0.0];
        s.v_n_mps = [1.0, 0.0, 0.0];
        s.w_ib_b_rps = [0.0; 3];
        s.f_b_mps2 = [0.0, 0.0, -9.8];
        s.gps_week = 2300;
        s.gps_tow_s = 100.5;
        s
    }

    #[test]
    fn the_qos_string_is_reliable_keep_last_one() {
        assert_eq!(publisher_qos().to_token_string(), "::,1:,:,:,,");
    }

    #[test]
    fn fix_samples_carry_cdr_and_attachments_with_increasing_numbers() {
        let e = PublisherEntity::new::<NavSatFix>(&node(), 1, "navd/fix", publisher_qos()).unwrap();
        let gid = e.gid;
        let mut enc = SolutionEncoder::new(SolutionTopic::Fix, e, FrameIds::default(), 18);
        assert!(
            enc.key()
                .starts_with("0/navd/fix/sensor_msgs::msg::dds_::NavSatFix_/RIHS01_")
        );
        let a = enc.encode(&solution(1), 0, 1).unwrap();
        let b = enc.encode(&solution(2), 1, 1).unwrap();
        let (aa, ab) = (
            Attachment::from_bytes(a.attachment.as_deref().unwrap()).unwrap(),
            Attachment::from_bytes(b.attachment.as_deref().unwrap()).unwrap(),
        );
        assert_eq!((aa.sequence_number, ab.sequence_number), (1, 2));
        assert_eq!(aa.gid, gid);
        assert!(!a.stamped_by_bridge);
        let m: NavSatFix = msg::decode(&a.payload).unwrap();
        assert!((m.latitude - 0.5f64.to_degrees()).abs() < 1e-12);
        // GPS week 2300 + 100.5 s, 18 s leap: Unix 315964800 + 2300 * 604800 + 100.5 - 18.
        assert_eq!(m.header.stamp.sec, 315_964_800 + 2300 * 604_800 + 100 - 18);
        assert_eq!(m.header.stamp.nanosec, 500_000_000);
        // Without GPS time: the bridge's clock, counted.
        let mut s = solution(3);
        s.gps_week = -1;
        assert!(enc.encode(&s, 2, 1).unwrap().stamped_by_bridge);
    }

    #[test]
    fn the_odometry_waits_for_alignment_then_anchors_and_keeps_the_anchor() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("sub/anchor.toml");
        let r = Ros2Section {
            anchor_file: Some(file.clone()),
            ..Ros2Section::default()
        };
        let anchor = OdomAnchor::load(&r).unwrap();
        assert_eq!(anchor.source(), AnchorSource::FirstAligned);
        let e = PublisherEntity::new::<Odometry>(&node(), 2, "navd/odom", publisher_qos()).unwrap();
        let mut enc = SolutionEncoder::new(SolutionTopic::Odom(anchor), e, FrameIds::default(), 18);
        let mut s = solution(1);
        s.flags = 0;
        assert!(enc.encode(&s, 0, 1).is_none(), "not aligned yet");
        assert!(!file.exists());
        let first = solution(2);
        let o: Odometry = msg::decode(&enc.encode(&first, 0, 1).unwrap().payload).unwrap();
        let p = o.pose.pose.position;
        assert!(p.x.abs() < 1e-9 && p.y.abs() < 1e-9 && p.z.abs() < 1e-9);
        let saved = AnchorFile::read(&file).unwrap();
        assert_eq!((saved.lat_rad, saved.lon_rad, saved.h_m), (0.5, 0.2, 100.0));
        // Moving: the anchor stays.
        let mut later = solution(3);
        later.h_m = 110.0;
        let o: Odometry = msg::decode(&enc.encode(&later, 1, 1).unwrap().payload).unwrap();
        assert!((o.pose.pose.position.z - 10.0).abs() < 1e-6);
        // The next run reads it back; a configured anchor wins over it.
        let again = OdomAnchor::load(&r).unwrap();
        assert_eq!(again.source(), AnchorSource::File);
        let conf = Ros2Section {
            anchor_lat_deg: Some(1.0),
            anchor_lon_deg: Some(2.0),
            anchor_h_m: Some(3.0),
            ..r.clone()
        };
        assert_eq!(
            OdomAnchor::load(&conf).unwrap().source(),
            AnchorSource::Configured
        );
        // A broken file is an error naming it.
        std::fs::write(&file, "{").unwrap();
        let e = OdomAnchor::load(&r).err().unwrap().to_string();
        assert!(e.contains("anchor.toml cannot be used"), "{e}");
    }
}
