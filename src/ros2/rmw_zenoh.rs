//! The conventions of `rmw_zenoh_cpp` (ros2/rmw_zenoh, the Jazzy release and the current
//! one): the key expression a topic's samples are put on, the liveliness tokens that make a
//! node and its publishers visible to the ROS 2 graph, the QoS string inside a publisher's
//! token, the attachment every sample carries, and the entity GID.
//!
//! **Data key expression**: `<domain_id>/<topic>/<type>/<type hash>`, the fully qualified
//! topic name without its leading `/` (its inner slashes stay), the DDS-style type name
//! (`sensor_msgs::msg::dds_::NavSatFix_`: `::` between the package and `msg`, `dds_::`, and a
//! trailing `_`) and the REP-2011 hash (`RIHS01_...`), e.g.
//! `0/navd/fix/sensor_msgs::msg::dds_::NavSatFix_/RIHS01_6222...`.
//!
//! **Liveliness token** (one per entity, declared with Zenoh's liveliness API):
//! `@ros2_lv/<domain_id>/<zid>/<node id>/<entity id>/<kind>/<enclave>/<namespace>/<node name>`
//! and, for a publisher (`MP`; a node is `NN`), `/<topic>/<type>/<type hash>/<qos>`.
//! `<zid>` is the Zenoh session id as the session writes it (`zid().to_string()`), the ids are
//! decimal counters of the session (rmw_zenoh gives the node and each of its entities a number
//! from one counter; a node's token has its own number in both places). In the enclave, the
//! namespace, the node name, the topic and the type every `/` is replaced by `%` (so the root
//! namespace and the default enclave `/` are `%`, and `/navd/fix` is `%navd%fix`).
//!
//! **QoS string**: `<reliability>:<durability>:<history>,<depth>:<deadline s>,<deadline ns>:
//! <lifespan s>,<lifespan ns>:<liveliness>,<lease s>,<lease ns>` with the `rmw_qos_*_policy`
//! enum numbers of `rmw/types.h`; a field equal to rmw_zenoh's default is left empty (defaults:
//! reliable, volatile, keep-last, depth 42, infinite durations `9223372036 s 854775807 ns`,
//! automatic liveliness). A reliable, volatile, keep-last-10 publisher writes `::,10:,:,:,,`.
//!
//! **Attachment** of each sample (a subscriber drops a sample without one), serialised with
//! Zenoh's `zenoh-ext` serializer: the sequence number (`i64`, from 1 per publisher), the
//! source timestamp (`i64`, ns since the Unix epoch, the publisher's system clock at publish),
//! then the 16-byte publisher GID as a sequence (a LEB128 length, `0x10`, then the bytes): 33
//! bytes, integers little-endian.
//!
//! **GID**: rmw_zenoh derives an entity's GID from its liveliness token, the XXH3 128-bit hash
//! of the token's bytes, stored as the low 64 bits then the high 64 bits, each little-endian.
//!
//! Sources: `liveliness_utils.cpp` (token layout, mangling, QoS string, GID),
//! `attachment_helpers.cpp` and `rmw_publisher_data.cpp` (attachment, sequence numbers,
//! timestamps), `qos.cpp` (defaults), `type_support_common.cpp` (type names), and
//! `docs/design.md` of ros2/rmw_zenoh; zenoh-cpp's `ext/serialization.hxx` for the
//! serializer's layout of `int64_t` and `std::array`.

use xxhash_rust::xxh3::xxh3_128;

use super::Ros2Error;
use super::msg::RosMessage;
use super::type_hash;

/// Prefix of every liveliness token.
pub const ADMIN_SPACE: &str = "@ros2_lv";

/// Length of an entity GID (`RMW_GID_STORAGE_SIZE` in Jazzy).
pub const GID_LEN: usize = 16;

/// Length of a sample attachment: two `i64`, the length byte and the GID.
pub const ATTACHMENT_LEN: usize = 8 + 8 + 1 + GID_LEN;

/// What a liveliness token announces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EntityKind {
    /// A node (`NN`).
    Node,
    /// A publisher (`MP`).
    Publisher,
    /// A subscription (`MS`).
    Subscription,
    /// A service server (`SS`).
    Service,
    /// A service client (`SC`).
    Client,
}

impl EntityKind {
    /// The token's code for the kind.
    pub fn code(self) -> &'static str {
        match self {
            Self::Node => "NN",
            Self::Publisher => "MP",
            Self::Subscription => "MS",
            Self::Service => "SS",
            Self::Client => "SC",
        }
    }
}

/// `rmw_qos_reliability_policy_e`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reliability {
    /// `RMW_QOS_POLICY_RELIABILITY_RELIABLE` (1).
    Reliable = 1,
    /// `RMW_QOS_POLICY_RELIABILITY_BEST_EFFORT` (2).
    BestEffort = 2,
}

/// `rmw_qos_durability_policy_e`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Durability {
    /// `RMW_QOS_POLICY_DURABILITY_TRANSIENT_LOCAL` (1): late joiners get the last `depth`
    /// samples (the publisher must keep a cache).
    TransientLocal = 1,
    /// `RMW_QOS_POLICY_DURABILITY_VOLATILE` (2).
    Volatile = 2,
}

/// `rmw_qos_history_policy_e`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum History {
    /// `RMW_QOS_POLICY_HISTORY_KEEP_LAST` (1).
    KeepLast = 1,
    /// `RMW_QOS_POLICY_HISTORY_KEEP_ALL` (2).
    KeepAll = 2,
}

/// `rmw_qos_liveliness_policy_e` (only automatic makes sense with liveliness tokens).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Liveliness {
    /// `RMW_QOS_POLICY_LIVELINESS_AUTOMATIC` (1).
    Automatic = 1,
    /// `RMW_QOS_POLICY_LIVELINESS_MANUAL_BY_TOPIC` (3).
    ManualByTopic = 3,
}

/// An `rmw_time_t`: whole seconds and nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RmwDuration {
    /// Seconds.
    pub sec: u64,
    /// Nanoseconds.
    pub nsec: u64,
}

impl RmwDuration {
    /// `RMW_DURATION_INFINITE`: `{9223372036, 854775807}` (`i64::MAX` ns).
    pub const INFINITE: Self = Self {
        sec: 9_223_372_036,
        nsec: 854_775_807,
    };
}

/// A publisher's QoS profile, as it appears in its liveliness token.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Reliability.
    pub reliability: Reliability,
    /// Durability.
    pub durability: Durability,
    /// History kind.
    pub history: History,
    /// History depth (samples).
    pub depth: u64,
    /// Deadline.
    pub deadline: RmwDuration,
    /// Lifespan.
    pub lifespan: RmwDuration,
    /// Liveliness kind.
    pub liveliness: Liveliness,
    /// Liveliness lease duration.
    pub liveliness_lease: RmwDuration,
}

impl Default for Qos {
    /// ROS 2's default profile (`rmw_qos_profile_default`): reliable, volatile, keep last 10,
    /// infinite durations, automatic liveliness.
    fn default() -> Self {
        Self {
            reliability: Reliability::Reliable,
            durability: Durability::Volatile,
            history: History::KeepLast,
            depth: 10,
            deadline: RmwDuration::INFINITE,
            lifespan: RmwDuration::INFINITE,
            liveliness: Liveliness::Automatic,
            liveliness_lease: RmwDuration::INFINITE,
        }
    }
}

impl Qos {
    /// `rmw_qos_profile_sensor_data`: best effort, volatile, keep last 5.
    pub fn sensor_data() -> Self {
        Self {
            reliability: Reliability::BestEffort,
            depth: 5,
            ..Self::default()
        }
    }

    /// rmw_zenoh's defaults, whose fields the QoS string leaves empty.
    pub fn rmw_zenoh_default() -> Self {
        Self {
            depth: 42,
            ..Self::default()
        }
    }

    /// The QoS string of a liveliness token (fields equal to rmw_zenoh's default left empty).
    pub fn to_token_string(&self) -> String {
        let d = Self::rmw_zenoh_default();
        let part = |differs: bool, v: u64| {
            if differs {
                v.to_string()
            } else {
                String::new()
            }
        };
        format!(
            "{}:{}:{},{}:{},{}:{},{}:{},{},{}",
            part(self.reliability != d.reliability, self.reliability as u64),
            part(self.durability != d.durability, self.durability as u64),
            part(self.history != d.history, self.history as u64),
            part(self.depth != d.depth, self.depth),
            part(self.deadline.sec != d.deadline.sec, self.deadline.sec),
            part(self.deadline.nsec != d.deadline.nsec, self.deadline.nsec),
            part(self.lifespan.sec != d.lifespan.sec, self.lifespan.sec),
            part(self.lifespan.nsec != d.lifespan.nsec, self.lifespan.nsec),
            part(self.liveliness != d.liveliness, self.liveliness as u64),
            part(
                self.liveliness_lease.sec != d.liveliness_lease.sec,
                self.liveliness_lease.sec
            ),
            part(
                self.liveliness_lease.nsec != d.liveliness_lease.nsec,
                self.liveliness_lease.nsec
            ),
        )
    }
}

/// A message type's names and hash as rmw_zenoh uses them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TypeInfo {
    /// `sensor_msgs/msg/NavSatFix`.
    pub ros_name: &'static str,
    /// `sensor_msgs::msg::dds_::NavSatFix_`.
    pub dds_name: String,
    /// `RIHS01_...`.
    pub hash: String,
}

impl TypeInfo {
    /// The names and hash of message type `M`.
    pub fn of<M: RosMessage>() -> Result<Self, Ros2Error> {
        Ok(Self {
            ros_name: M::TYPE_NAME,
            dds_name: dds_type_name(M::TYPE_NAME)?,
            hash: type_hash::type_hash(M::TYPE_NAME)?,
        })
    }
}

/// The DDS-style type name rmw_zenoh puts in keys and tokens: `pkg/msg/Name` becomes
/// `pkg::msg::dds_::Name_`.
pub fn dds_type_name(ros_name: &str) -> Result<String, Ros2Error> {
    let parts: Vec<&str> = ros_name.split('/').collect();
    let bad = |reason| Ros2Error::InvalidName {
        name: ros_name.into(),
        reason,
    };
    if parts.len() != 3 || parts.iter().any(|p| !is_token(p)) {
        return Err(bad("a type name is package/msg/Name"));
    }
    Ok(format!("{}::{}::dds_::{}_", parts[0], parts[1], parts[2]))
}

/// Replaces every `/` with `%` (rmw_zenoh's `mangle_name`).
pub fn mangle(name: &str) -> String {
    name.replace('/', "%")
}

/// A ROS name token: `[A-Za-z_][A-Za-z0-9_]*`.
fn is_token(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

/// Checks a node name (`[A-Za-z_][A-Za-z0-9_]*`, as ROS 2 requires).
pub fn validate_node_name(name: &str) -> Result<(), Ros2Error> {
    if is_token(name) {
        Ok(())
    } else {
        Err(Ros2Error::InvalidName {
            name: name.into(),
            reason: "a node name is letters, digits and '_', not starting with a digit",
        })
    }
}

/// Checks an absolute name (namespace, enclave, fully qualified topic): `/`, or `/` followed
/// by tokens separated by single `/`, no trailing `/`.
fn validate_absolute(name: &str, what: &'static str) -> Result<(), Ros2Error> {
    if name == "/" {
        return Ok(());
    }
    match name.strip_prefix('/') {
        Some(rest) if rest.split('/').all(is_token) => Ok(()),
        _ => Err(Ros2Error::InvalidName {
            name: name.into(),
            reason: what,
        }),
    }
}

/// Checks a namespace (`/` or `/a/b`).
pub fn validate_namespace(ns: &str) -> Result<(), Ros2Error> {
    validate_absolute(
        ns,
        "a namespace is '/' or '/'-separated tokens starting with '/', without a trailing '/'",
    )
}

/// The fully qualified name of `topic` for a node in `namespace`: an absolute topic
/// (`/navd/fix`) as it is, a relative one (`fix`) under the namespace. Private names (`~`) and
/// substitutions are not supported.
pub fn fully_qualified_topic(namespace: &str, topic: &str) -> Result<String, Ros2Error> {
    validate_namespace(namespace)?;
    let fq = if topic.starts_with('/') {
        topic.to_string()
    } else if namespace == "/" {
        format!("/{topic}")
    } else {
        format!("{namespace}/{topic}")
    };
    validate_absolute(
        &fq,
        "a topic is '/'-separated tokens (letters, digits, '_'; '~' and '{}' not supported)",
    )?;
    if fq == "/" {
        return Err(Ros2Error::InvalidName {
            name: topic.into(),
            reason: "a topic needs a name",
        });
    }
    Ok(fq)
}

/// The key expression of a topic's samples: `<domain>/<topic without leading '/'>/<dds
/// type>/<hash>`.
pub fn topic_key_expr(domain_id: u32, fq_topic: &str, ty: &TypeInfo) -> Result<String, Ros2Error> {
    validate_absolute(fq_topic, "the topic must be fully qualified")?;
    let t = fq_topic.trim_start_matches('/');
    if t.is_empty() {
        return Err(Ros2Error::InvalidName {
            name: fq_topic.into(),
            reason: "a topic needs a name",
        });
    }
    Ok(format!("{domain_id}/{t}/{}/{}", ty.dds_name, ty.hash))
}

/// The GID rmw_zenoh gives the entity of `liveliness_token`: XXH3-128 of the token, the low
/// 64 bits then the high 64 bits, little-endian.
pub fn gid_of_token(liveliness_token: &str) -> [u8; GID_LEN] {
    xxh3_128(liveliness_token.as_bytes()).to_le_bytes()
}

/// A ROS 2 node as rmw_zenoh announces it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeEntity {
    /// ROS domain id.
    pub domain_id: u32,
    /// The Zenoh session id, as `zid().to_string()` writes it.
    pub zid: String,
    /// The node's number in its session.
    pub node_id: u64,
    /// Security enclave (`/` when none).
    pub enclave: String,
    /// Namespace (`/` for the root).
    pub namespace: String,
    /// Node name (e.g. `navd_bridge`).
    pub name: String,
}

impl NodeEntity {
    /// A node in the default enclave `/`. `zid` must be a non-empty run of letters and digits
    /// (a Zenoh id is hex).
    pub fn new(
        domain_id: u32,
        zid: &str,
        node_id: u64,
        namespace: &str,
        name: &str,
    ) -> Result<Self, Ros2Error> {
        if zid.is_empty() || !zid.chars().all(|c| c.is_ascii_alphanumeric()) {
            return Err(Ros2Error::InvalidName {
                name: zid.into(),
                reason: "a Zenoh session id is a non-empty run of hex digits",
            });
        }
        validate_namespace(namespace)?;
        validate_node_name(name)?;
        Ok(Self {
            domain_id,
            zid: zid.into(),
            node_id,
            enclave: "/".into(),
            namespace: namespace.into(),
            name: name.into(),
        })
    }

    fn token_prefix(&self, entity_id: u64, kind: EntityKind) -> String {
        format!(
            "{ADMIN_SPACE}/{}/{}/{}/{entity_id}/{}/{}/{}/{}",
            self.domain_id,
            self.zid,
            self.node_id,
            kind.code(),
            mangle(&self.enclave),
            mangle(&self.namespace),
            mangle(&self.name)
        )
    }

    /// The node's liveliness token (`NN`, entity id = node id).
    pub fn liveliness_token(&self) -> String {
        self.token_prefix(self.node_id, EntityKind::Node)
    }

    /// The liveliness token of a subscription (`MS`) of this node, entity number
    /// `entity_id`, on the fully qualified topic `fq_topic`: the publisher's layout with the
    /// subscription's kind.
    pub fn subscription_token(
        &self,
        entity_id: u64,
        fq_topic: &str,
        ty: &TypeInfo,
        qos: &Qos,
    ) -> Result<String, Ros2Error> {
        validate_absolute(fq_topic, "the topic must be fully qualified")?;
        Ok(format!(
            "{}/{}/{}/{}/{}",
            self.token_prefix(entity_id, EntityKind::Subscription),
            mangle(fq_topic),
            mangle(&ty.dds_name),
            mangle(&ty.hash),
            qos.to_token_string()
        ))
    }

    /// The fully qualified node name (`/navd_bridge`, `/ns/navd_bridge`).
    pub fn fully_qualified_name(&self) -> String {
        if self.namespace == "/" {
            format!("/{}", self.name)
        } else {
            format!("{}/{}", self.namespace, self.name)
        }
    }
}

/// A publisher of one topic: what the bridge declares and what it puts with each sample.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PublisherEntity {
    /// Fully qualified topic (`/navd/fix`).
    pub topic: String,
    /// The message type.
    pub type_info: TypeInfo,
    /// Its QoS.
    pub qos: Qos,
    /// Key expression of the samples.
    pub key_expr: String,
    /// The publisher's liveliness token (`MP`).
    pub liveliness_token: String,
    /// Its GID (from the token).
    pub gid: [u8; GID_LEN],
    /// Sequence number of the next sample (rmw_zenoh starts at 1).
    pub next_seq: i64,
}

impl PublisherEntity {
    /// The publisher of `topic` (relative names resolve in the node's namespace) with message
    /// type `M`, entity number `entity_id` in the node's session.
    pub fn new<M: RosMessage>(
        node: &NodeEntity,
        entity_id: u64,
        topic: &str,
        qos: Qos,
    ) -> Result<Self, Ros2Error> {
        let type_info = TypeInfo::of::<M>()?;
        let fq = fully_qualified_topic(&node.namespace, topic)?;
        let key_expr = topic_key_expr(node.domain_id, &fq, &type_info)?;
        let liveliness_token = format!(
            "{}/{}/{}/{}/{}",
            node.token_prefix(entity_id, EntityKind::Publisher),
            mangle(&fq),
            mangle(&type_info.dds_name),
            mangle(&type_info.hash),
            qos.to_token_string()
        );
        let gid = gid_of_token(&liveliness_token);
        Ok(Self {
            topic: fq,
            type_info,
            qos,
            key_expr,
            liveliness_token,
            gid,
            next_seq: 1,
        })
    }

    /// The attachment of the next sample (taking the next sequence number), stamped
    /// `source_timestamp_ns` (ns since the Unix epoch: the bridge's system clock at publish,
    /// as rmw_zenoh stamps it).
    pub fn next_attachment(&mut self, source_timestamp_ns: i64) -> [u8; ATTACHMENT_LEN] {
        let a = Attachment {
            sequence_number: self.next_seq,
            source_timestamp_ns,
            gid: self.gid,
        };
        self.next_seq = self.next_seq.wrapping_add(1);
        a.to_bytes()
    }
}

/// The attachment of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Attachment {
    /// Per-publisher sequence number (from 1).
    pub sequence_number: i64,
    /// Publish time (ns since the Unix epoch).
    pub source_timestamp_ns: i64,
    /// The publisher's GID.
    pub gid: [u8; GID_LEN],
}

impl Attachment {
    /// The 33 bytes: `i64` LE, `i64` LE, `0x10`, the GID.
    pub fn to_bytes(&self) -> [u8; ATTACHMENT_LEN] {
        let mut b = [0u8; ATTACHMENT_LEN];
        b[..8].copy_from_slice(&self.sequence_number.to_le_bytes());
        b[8..16].copy_from_slice(&self.source_timestamp_ns.to_le_bytes());
        b[16] = GID_LEN as u8;
        b[17..].copy_from_slice(&self.gid);
        b
    }

    /// Reads an attachment written by rmw_zenoh (or [`Self::to_bytes`]).
    pub fn from_bytes(b: &[u8]) -> Result<Self, Ros2Error> {
        if b.len() != ATTACHMENT_LEN {
            return Err(Ros2Error::Attachment("not 33 bytes"));
        }
        if b[16] as usize != GID_LEN {
            return Err(Ros2Error::Attachment("the GID length is not 16"));
        }
        let i64_at = |i: usize| {
            let mut x = [0u8; 8];
            x.copy_from_slice(&b[i..i + 8]);
            i64::from_le_bytes(x)
        };
        let mut gid = [0u8; GID_LEN];
        gid.copy_from_slice(&b[17..]);
        Ok(Self {
            sequence_number: i64_at(0),
            source_timestamp_ns: i64_at(8),
            gid,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros2::msg::{NavSatFix, Odometry};

    const NAVSATFIX_HASH: &str =
        "RIHS01_62223ab3fe210a15976021da7afddc9e200dc9ec75231c1b6a557fc598a65404";

    #[test]
    fn dds_names_are_mangled_as_rmw_zenoh_does() {
        assert_eq!(
            dds_type_name("sensor_msgs/msg/NavSatFix").unwrap(),
            "sensor_msgs::msg::dds_::NavSatFix_"
        );
        assert!(dds_type_name("NavSatFix").is_err());
        assert!(dds_type_name("a/msg/b/c").is_err());
    }

    #[test]
    fn qos_strings_match_rmw_zenoh_tokens() {
        // A reliable, volatile, keep-last-10 publisher (ROS 2's default profile), as in the
        // tokens of rmw_zenoh's own publishers.
        assert_eq!(Qos::default().to_token_string(), "::,10:,:,:,,");
        // rmw_zenoh's defaults leave every field empty.
        // (the tokens of rmw_zenoh subscriptions with default QoS show this string).
        assert_eq!(Qos::rmw_zenoh_default().to_token_string(), "::,:,:,:,,");
        // Transient local, depth 1 (a latched map).
        let latched = Qos {
            durability: Durability::TransientLocal,
            depth: 1,
            ..Qos::default()
        };
        assert_eq!(latched.to_token_string(), ":1:,1:,:,:,,");
        // Best effort, keep last 5, a 0.5 s deadline.
        let q = Qos {
            deadline: RmwDuration {
                sec: 0,
                nsec: 500_000_000,
            },
            ..Qos::sensor_data()
        };
        assert_eq!(q.to_token_string(), "2::,5:0,500000000:,:,,");
    }

    #[test]
    fn names_are_checked_and_resolved() {
        assert_eq!(fully_qualified_topic("/", "navd/fix").unwrap(), "/navd/fix");
        assert_eq!(fully_qualified_topic("/car", "fix").unwrap(), "/car/fix");
        assert_eq!(
            fully_qualified_topic("/car", "/navd/fix").unwrap(),
            "/navd/fix"
        );
        for bad in ["", "/", "navd//fix", "navd/fix/", "~/fix", "1fix", "na-vd"] {
            assert!(fully_qualified_topic("/", bad).is_err(), "{bad:?}");
        }
        for bad in ["", "car", "/car/", "//", "/1car"] {
            assert!(validate_namespace(bad).is_err(), "{bad:?}");
        }
        assert!(validate_node_name("navd_bridge").is_ok());
        assert!(validate_node_name("navd/bridge").is_err());
        assert!(NodeEntity::new(0, "", 0, "/", "n").is_err());
        assert!(NodeEntity::new(0, "ab/cd", 0, "/", "n").is_err());
    }

    #[test]
    fn key_expression_and_tokens_have_rmw_zenoh_shape() {
        let node = NodeEntity::new(7, "e85f16b06c67dc0e", 3, "/", "navd_bridge").unwrap();
        assert_eq!(
            node.liveliness_token(),
            "@ros2_lv/7/e85f16b06c67dc0e/3/3/NN/%/%/navd_bridge"
        );
        let p = PublisherEntity::new::<NavSatFix>(&node, 4, "/navd/fix", Qos::default()).unwrap();
        assert_eq!(
            p.key_expr,
            format!("7/navd/fix/sensor_msgs::msg::dds_::NavSatFix_/{NAVSATFIX_HASH}")
        );
        assert_eq!(
            p.liveliness_token,
            format!(
                "@ros2_lv/7/e85f16b06c67dc0e/3/4/MP/%/%/navd_bridge/%navd%fix/\
                 sensor_msgs::msg::dds_::NavSatFix_/{NAVSATFIX_HASH}/::,10:,:,:,,"
            )
        );
        // A namespaced node: the namespace is mangled, relative topics resolve under it.
        let ns = NodeEntity::new(0, "1a", 0, "/car/one", "navd_bridge").unwrap();
        assert_eq!(
            ns.liveliness_token(),
            "@ros2_lv/0/1a/0/0/NN/%/%car%one/navd_bridge"
        );
        assert_eq!(ns.fully_qualified_name(), "/car/one/navd_bridge");
        let o = PublisherEntity::new::<Odometry>(&ns, 1, "odom", Qos::default()).unwrap();
        assert!(
            o.key_expr
                .starts_with("0/car/one/odom/nav_msgs::msg::dds_::Odometry_/RIHS01_")
        );
        assert!(
            o.liveliness_token
                .contains("/navd_bridge/%car%one%odom/nav_msgs::msg::dds_::")
        );
    }

    #[test]
    fn a_subscription_token_is_the_publishers_with_ms() {
        let node = NodeEntity::new(0, "ab", 0, "/", "navd_bridge").unwrap();
        let p = PublisherEntity::new::<NavSatFix>(&node, 5, "/fix", Qos::default()).unwrap();
        let s = node
            .subscription_token(5, "/fix", &p.type_info, &Qos::default())
            .unwrap();
        assert_eq!(s, p.liveliness_token.replace("/MP/", "/MS/"));
        assert!(
            node.subscription_token(5, "fix", &p.type_info, &Qos::default())
                .is_err()
        );
    }

    #[test]
    fn gid_is_xxh3_128_low_half_first() {
        // XXH3-128 of the empty input (seed 0) is 0x99aa06d3014798d86001c324468d497f
        // (xxHash's published test value): low 64 bits first, each half little-endian.
        let g = gid_of_token("");
        assert_eq!(g[..8], 0x6001c324468d497fu64.to_le_bytes());
        assert_eq!(g[8..], 0x99aa06d3014798d8u64.to_le_bytes());
        let node = NodeEntity::new(0, "ab", 0, "/", "n").unwrap();
        let p = PublisherEntity::new::<NavSatFix>(&node, 1, "fix", Qos::default()).unwrap();
        assert_eq!(p.gid, gid_of_token(&p.liveliness_token));
    }

    #[test]
    fn attachment_layout_and_round_trip() {
        let gid: [u8; 16] = std::array::from_fn(|i| i as u8);
        let a = Attachment {
            sequence_number: 9087,
            source_timestamp_ns: 1_794_462_698_332_690_994,
            gid,
        };
        let b = a.to_bytes();
        assert_eq!(b.len(), 33);
        // 9087 = 0x237f, little-endian.
        assert_eq!(b[..8], [0x7f, 0x23, 0, 0, 0, 0, 0, 0]);
        assert_eq!(b[16], 16);
        assert_eq!(b[17..], gid);
        assert_eq!(Attachment::from_bytes(&b).unwrap(), a);
        assert!(Attachment::from_bytes(&b[..32]).is_err());
        let mut bad = b;
        bad[16] = 15;
        assert!(Attachment::from_bytes(&bad).is_err());
    }

    #[test]
    fn sequence_numbers_start_at_one_and_increase() {
        let node = NodeEntity::new(0, "ab", 0, "/", "n").unwrap();
        let mut p = PublisherEntity::new::<NavSatFix>(&node, 1, "fix", Qos::default()).unwrap();
        let a1 = Attachment::from_bytes(&p.next_attachment(5)).unwrap();
        let a2 = Attachment::from_bytes(&p.next_attachment(6)).unwrap();
        assert_eq!((a1.sequence_number, a2.sequence_number), (1, 2));
        assert_eq!(a2.source_timestamp_ns, 6);
        assert_eq!(a1.gid, p.gid);
    }
}
