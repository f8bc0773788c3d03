//! The bridge's configuration file (`navd-bridge --config FILE`; the commented reference is
//! `config/navd-bridge.toml`).
//!
//! Sections: `[bridge]` ([`BridgeSection`]), `[ipc]` (navd's [`IpcSettings`], exactly as navd
//! and its tools read them), `[zenoh]` ([`ZenohSection`], with `[zenoh.tls]`,
//! [`TlsSection`]), `[solution]` and `[status]` ([`OutputSection`]: the native outputs),
//! `[gnss_in]` ([`GnssInSection`]), `[ros2]` ([`Ros2Section`], with `[ros2.fix]`,
//! `[ros2.odom]`, `[ros2.imu]`, `[ros2.diagnostics]`: [`Ros2TopicSection`]). Unknown sections
//! and keys, values of the wrong type and
//! values out of their domain are errors naming the file, the line, the dotted key and the
//! reason ([`ConfigFileError`], as navd's own configuration).

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::daemon::config::table::{section, take_table};
use crate::daemon::config::{ConfigFileError, parse_sections, read_config_text};
use crate::ipc::IpcSettings;
use crate::ros2::rmw_zenoh;

/// The endpoint the bridge listens on when the file names none: the loopback only.
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7447";

/// The top-level sections.
const SECTIONS: [&str; 7] = [
    "bridge", "ipc", "zenoh", "solution", "status", "gnss_in", "ros2",
];

/// The anchor file's name in the state directory when `[ros2] anchor_file` is not set.
pub const ANCHOR_FILE_NAME: &str = "odom_anchor.toml";

/// The state directory when systemd gives none (`$STATE_DIRECTORY`).
pub const DEFAULT_STATE_DIR: &str = "/var/lib/navd-bridge";

/// `[bridge]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BridgeSection {
    /// Log filter (tracing's `EnvFilter` syntax); `RUST_LOG` overrides it. Default
    /// `info,zenoh=warn` (Zenoh's own crates log through `tracing` too).
    pub log: String,
    /// Period of the bridge's own status (`<key_prefix>/bridge/status`, the systemd `STATUS=`
    /// line) (s). 0.1..=3600. Default 1.
    pub status_period_s: f64,
    /// Publish the bridge's status as JSON on `<key_prefix>/bridge/status`. Default true.
    pub publish_status: bool,
    /// Period of the counters line in the log (s); 0: never. Default 60.
    pub log_period_s: f64,
}

impl Default for BridgeSection {
    fn default() -> Self {
        Self {
            log: "info,zenoh=warn".into(),
            status_period_s: 1.0,
            publish_status: true,
            log_period_s: 60.0,
        }
    }
}

/// Zenoh's role for this process.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Listens and connects; talks directly to other peers (the default).
    Peer,
    /// Connects to one router (`connect`), listens on nothing.
    Client,
    /// Routes for others (clients connect to it).
    Router,
}

impl Mode {
    /// Zenoh's name of the mode.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Peer => "peer",
            Mode::Client => "client",
            Mode::Router => "router",
        }
    }
}

/// `[zenoh.tls]`: Zenoh's `transport/link/tls` keys, for `tls/...` endpoints.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TlsSection {
    /// The certificate authority (PEM) that signed the other side's certificate.
    pub root_ca_certificate: Option<PathBuf>,
    /// This side's private key (PEM) for its `listen` endpoints.
    pub listen_private_key: Option<PathBuf>,
    /// This side's certificate (PEM) for its `listen` endpoints.
    pub listen_certificate: Option<PathBuf>,
    /// Require a certificate signed by `root_ca_certificate` from every connecting side
    /// (mutual TLS). Default false (Zenoh's default); the README's setup sets it.
    pub enable_mtls: bool,
    /// This side's private key (PEM) for its `connect` endpoints (mutual TLS).
    pub connect_private_key: Option<PathBuf>,
    /// This side's certificate (PEM) for its `connect` endpoints (mutual TLS).
    pub connect_certificate: Option<PathBuf>,
    /// Check that the certificate of a side we connect to names the host connected to.
    /// Default true.
    pub verify_name_on_connect: Option<bool>,
}

/// `[zenoh]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ZenohSection {
    /// `"peer"` (default), `"client"` or `"router"`.
    pub mode: Mode,
    /// Endpoints to listen on. Default `["tcp/127.0.0.1:7447"]` (peer, router), `[]` (client).
    pub listen: Option<Vec<String>>,
    /// Endpoints to connect to (a client needs one). Default none.
    pub connect: Vec<String>,
    /// UDP multicast scouting (discovering peers on the LAN). Default false.
    pub multicast_scouting: bool,
    /// Gossip scouting (peers learn each other through the sessions they have). Default true.
    pub gossip_scouting: bool,
    /// The key prefix of every key the bridge publishes. Default: `[ipc] prefix`.
    pub key_prefix: Option<String>,
    /// A Zenoh configuration file (JSON5) for what the keys here do not set (access control,
    /// TLS options, buffers); the keys here are applied on top of it.
    pub config_file: Option<PathBuf>,
    /// `[zenoh.tls]`.
    pub tls: TlsSection,
}

impl Default for ZenohSection {
    fn default() -> Self {
        Self {
            mode: Mode::Peer,
            listen: None,
            connect: Vec::new(),
            multicast_scouting: false,
            gossip_scouting: true,
            key_prefix: None,
            config_file: None,
            tls: TlsSection::default(),
        }
    }
}

/// `[solution]`, `[status]`: one native output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSection {
    /// Publish this topic. Default true.
    pub enabled: bool,
    /// Decimation: publish the messages whose `seq` is a multiple of `every` (1: all). A
    /// 1 kHz solution with `every = 10` goes out at 100 Hz, the same messages whenever the
    /// bridge starts. 1..=1000000. Default 1.
    pub every: u64,
}

impl Default for OutputSection {
    fn default() -> Self {
        Self {
            enabled: true,
            every: 1,
        }
    }
}

/// How an inbound fix is stamped into navd's clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InboundClock {
    /// From the fix's GPS time, through the latest solution that carries a GPS time (its
    /// `t_imu_ns` is in navd's IMU clock): `t_meas_ns = t_imu_ns + (gps_fix - gps_sol)`.
    /// Until such a solution arrives (or for a fix without GPS time): as `arrival`, counted.
    GpsTime,
    /// The bridge's `CLOCK_MONOTONIC` at arrival minus `latency_s` (right when navd's IMU
    /// source stamps in `CLOCK_MONOTONIC`, the default).
    Arrival,
}

/// What the inbound fixes are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InboundEncoding {
    /// navd's `GnssFix_v1` bytes on `key`.
    Native,
    /// ROS 2 `sensor_msgs/msg/NavSatFix` (CDR) on the rmw_zenoh key of `topic` (domain and
    /// namespace from `[ros2]`).
    Ros2,
}

/// `[gnss_in]`: fixes from another computer, republished to `<prefix>/gnss`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GnssInSection {
    /// Subscribe and republish. Default false.
    pub enabled: bool,
    /// `"native"` (default) or `"ros2"`.
    pub encoding: InboundEncoding,
    /// The Zenoh key (expression) the native fixes arrive on. Default `<key_prefix>/gnss_in`.
    /// Not with `encoding = "ros2"` (the key is the topic's).
    pub key: Option<String>,
    /// The ROS 2 topic of the `NavSatFix` messages (`encoding = "ros2"`); a relative name
    /// resolves in `[ros2] namespace`. Default `/fix`.
    pub topic: String,
    /// `"gps_time"` (default) or `"arrival"`.
    pub clock: InboundClock,
    /// Subtracted from the arrival time when a fix is stamped at arrival (s): the receiver's
    /// and the network's delay. 0..=10. Default 0.
    pub latency_s: f64,
    /// A fix whose stamped time is further than this from now is rejected (a wrong GPS week,
    /// a stale mapping, a replayed file) (s). Default 10.
    pub max_offset_s: f64,
}

impl Default for GnssInSection {
    fn default() -> Self {
        Self {
            enabled: false,
            encoding: InboundEncoding::Native,
            key: None,
            topic: "/fix".into(),
            clock: InboundClock::GpsTime,
            latency_s: 0.0,
            max_offset_s: 10.0,
        }
    }
}

/// `[ros2.fix]`, `[ros2.odom]`, `[ros2.imu]`, `[ros2.diagnostics]`: one ROS 2 topic.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ros2TopicSection {
    /// Publish this topic (when `[ros2] enabled`). Default true.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Decimation, as the native outputs': the messages whose `seq` is a multiple of `every`.
    /// 1..=1000000. Default 1.
    #[serde(default = "one")]
    pub every: u64,
    /// The topic name; a relative name resolves in `[ros2] namespace`.
    #[serde(default)]
    pub topic: Option<String>,
}

fn yes() -> bool {
    true
}

fn one() -> u64 {
    1
}

impl Ros2TopicSection {
    fn with_topic(topic: &str) -> Self {
        Self {
            enabled: true,
            every: 1,
            topic: Some(topic.into()),
        }
    }

    /// The topic as configured (relative or absolute).
    pub fn topic(&self) -> &str {
        self.topic.as_deref().unwrap_or_default()
    }
}

/// `[ros2]`: navd's solution and status as ROS 2 topics under rmw_zenoh's conventions.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ros2Section {
    /// Publish the ROS 2 topics. Default false.
    pub enabled: bool,
    /// ROS domain id (`ROS_DOMAIN_ID` of the ROS 2 side). 0..=232. Default 0.
    pub domain_id: u32,
    /// The node's namespace: `""` (default) is the root, else `/a/b`.
    pub namespace: String,
    /// The node's name. Default `navd_bridge`.
    pub node_name: String,
    /// The security enclave in the liveliness tokens: `""` (default) is `/`.
    pub enclave: String,
    /// Frame of the odometry's pose (REP-105: `odom`, or `map`). Default `odom`.
    pub world_frame: String,
    /// The vehicle body: the odometry's child frame and the fix's frame. Default `base_link`.
    pub body_frame: String,
    /// The `Imu` message's frame. Default `base_link` (navd's body frame is the IMU's).
    pub imu_frame: String,
    /// GPS - UTC (s) for `header.stamp`. 0..=60. Default 18.
    pub leap_seconds: i32,
    /// `hardware_id` of the diagnostics. Default `navd`.
    pub hardware_id: String,
    /// The odometry frame's origin: latitude (deg). With `anchor_lon_deg` and `anchor_h_m`
    /// (all three or none); none: the first aligned position, kept in `anchor_file`.
    pub anchor_lat_deg: Option<f64>,
    /// Longitude (deg) of the origin.
    pub anchor_lon_deg: Option<f64>,
    /// Height above the ellipsoid (m) of the origin.
    pub anchor_h_m: Option<f64>,
    /// Where the first aligned position is kept (TOML), so that a restarted bridge reuses it.
    /// Default `$STATE_DIRECTORY/odom_anchor.toml` (systemd's `StateDirectory=`), else
    /// `/var/lib/navd-bridge/odom_anchor.toml`.
    pub anchor_file: Option<PathBuf>,
    /// `[ros2.fix]`: `sensor_msgs/msg/NavSatFix`, default topic `navd/fix`.
    pub fix: Ros2TopicSection,
    /// `[ros2.odom]`: `nav_msgs/msg/Odometry`, default topic `navd/odom`.
    pub odom: Ros2TopicSection,
    /// `[ros2.imu]`: `sensor_msgs/msg/Imu`, default topic `navd/imu`.
    pub imu: Ros2TopicSection,
    /// `[ros2.diagnostics]`: `diagnostic_msgs/msg/DiagnosticArray` of the status, default
    /// topic `/diagnostics`.
    pub diagnostics: Ros2TopicSection,
}

impl Default for Ros2Section {
    fn default() -> Self {
        Self {
            enabled: false,
            domain_id: 0,
            namespace: String::new(),
            node_name: "navd_bridge".into(),
            enclave: String::new(),
            world_frame: "odom".into(),
            body_frame: "base_link".into(),
            imu_frame: "base_link".into(),
            leap_seconds: crate::ros2::convert::LEAP_SECONDS,
            hardware_id: "navd".into(),
            anchor_lat_deg: None,
            anchor_lon_deg: None,
            anchor_h_m: None,
            anchor_file: None,
            fix: Ros2TopicSection::with_topic("navd/fix"),
            odom: Ros2TopicSection::with_topic("navd/odom"),
            imu: Ros2TopicSection::with_topic("navd/imu"),
            diagnostics: Ros2TopicSection::with_topic("/diagnostics"),
        }
    }
}

impl Ros2Section {
    /// The namespace as ROS writes it (`/` for the root).
    pub fn namespace(&self) -> &str {
        if self.namespace.is_empty() {
            "/"
        } else {
            &self.namespace
        }
    }

    /// The enclave as ROS writes it (`/` by default).
    pub fn enclave(&self) -> &str {
        if self.enclave.is_empty() {
            "/"
        } else {
            &self.enclave
        }
    }

    /// The frame ids.
    pub fn frames(&self) -> crate::ros2::convert::FrameIds {
        crate::ros2::convert::FrameIds {
            world: self.world_frame.clone(),
            body: self.body_frame.clone(),
            imu: self.imu_frame.clone(),
        }
    }

    /// The configured anchor (degrees and metres), if any.
    pub fn configured_anchor(&self) -> Option<crate::earth::Geodetic> {
        match (self.anchor_lat_deg, self.anchor_lon_deg, self.anchor_h_m) {
            (Some(lat), Some(lon), Some(h)) => {
                Some(crate::earth::Geodetic::from_degrees(lat, lon, h))
            }
            _ => None,
        }
    }

    /// The anchor file: `anchor_file`, else in the state directory (`$STATE_DIRECTORY`, the
    /// first one if systemd gives several, else [`DEFAULT_STATE_DIR`]).
    pub fn anchor_path(&self) -> PathBuf {
        if let Some(p) = &self.anchor_file {
            return p.clone();
        }
        let dir = std::env::var("STATE_DIRECTORY")
            .ok()
            .and_then(|v| v.split(':').next().map(str::to_owned))
            .filter(|d| !d.is_empty())
            .unwrap_or_else(|| DEFAULT_STATE_DIR.to_owned());
        Path::new(&dir).join(ANCHOR_FILE_NAME)
    }

    /// The topic sections with their names in the file and their message types.
    pub fn topics(&self) -> [(&'static str, &Ros2TopicSection, &'static str); 4] {
        use crate::ros2::msg::{DiagnosticArray, Imu, NavSatFix, Odometry, RosMessage};
        [
            ("fix", &self.fix, NavSatFix::TYPE_NAME),
            ("odom", &self.odom, Odometry::TYPE_NAME),
            ("imu", &self.imu, Imu::TYPE_NAME),
            ("diagnostics", &self.diagnostics, DiagnosticArray::TYPE_NAME),
        ]
    }

    /// The fully qualified name of a topic of this node.
    pub fn fq_topic(&self, topic: &str) -> String {
        crate::ros2::rmw_zenoh::fully_qualified_topic(self.namespace(), topic)
            .unwrap_or_else(|_| topic.to_owned())
    }
}

/// The bridge's configuration, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeConfig {
    /// `[bridge]`.
    pub bridge: BridgeSection,
    /// `[ipc]`.
    pub ipc: IpcSettings,
    /// `[zenoh]` (with `listen` resolved and `key_prefix` set).
    pub zenoh: ZenohSection,
    /// `[solution]`.
    pub solution: OutputSection,
    /// `[status]`.
    pub status: OutputSection,
    /// `[gnss_in]` (with `key` set).
    pub gnss_in: GnssInSection,
    /// `[ros2]`.
    pub ros2: Ros2Section,
}

impl BridgeConfig {
    /// Reads and checks the file at `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ConfigFileError> {
        let (text, file) = read_config_text(path.as_ref())?;
        Self::parse(&text, &file)
    }

    /// Parses and checks configuration text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, ConfigFileError> {
        let mut root = parse_sections(text, file, &SECTIONS)?;
        let mut table = |name: &str| -> Result<toml::Table, ConfigFileError> {
            Ok(take_table(&mut root, "", name, text, file)?.unwrap_or_default())
        };
        let bridge: BridgeSection = section(&table("bridge")?, "bridge", text, file)?;
        let ipc: IpcSettings = section(&table("ipc")?, "ipc", text, file)?;
        let mut zenoh_t = table("zenoh")?;
        let tls_t = take_table(&mut zenoh_t, "zenoh", "tls", text, file)?.unwrap_or_default();
        let mut zenoh: ZenohSection = section(&zenoh_t, "zenoh", text, file)?;
        zenoh.tls = section(&tls_t, "zenoh.tls", text, file)?;
        let solution: OutputSection = section(&table("solution")?, "solution", text, file)?;
        let status: OutputSection = section(&table("status")?, "status", text, file)?;
        let mut gnss_in: GnssInSection = section(&table("gnss_in")?, "gnss_in", text, file)?;
        let mut ros2_t = table("ros2")?;
        let mut ros2_topics = Vec::new();
        for name in ["fix", "odom", "imu", "diagnostics"] {
            ros2_topics.push(take_table(&mut ros2_t, "ros2", name, text, file)?);
        }
        let mut ros2: Ros2Section = section(&ros2_t, "ros2", text, file)?;
        for (name, t) in ["fix", "odom", "imu", "diagnostics"]
            .into_iter()
            .zip(ros2_topics)
        {
            let Some(t) = t else { continue };
            let path = format!("ros2.{name}");
            let mut s: Ros2TopicSection = section(&t, &path, text, file)?;
            let slot = match name {
                "fix" => &mut ros2.fix,
                "odom" => &mut ros2.odom,
                "imu" => &mut ros2.imu,
                _ => &mut ros2.diagnostics,
            };
            if s.topic.is_none() {
                s.topic = slot.topic.clone();
            }
            *slot = s;
        }
        let err = |key: &str, reason: String| ConfigFileError::at(text, file, key, reason);

        ipc.validate().map_err(|m| err("ipc", m))?;
        if !(0.1..=3600.0).contains(&bridge.status_period_s) {
            return Err(err(
                "bridge.status_period_s",
                format!("{} is not within 0.1..=3600 s", bridge.status_period_s),
            ));
        }
        if !(bridge.log_period_s == 0.0 || (1.0..=86400.0).contains(&bridge.log_period_s)) {
            return Err(err(
                "bridge.log_period_s",
                format!(
                    "{} is neither 0 nor within 1..=86400 s",
                    bridge.log_period_s
                ),
            ));
        }
        for (name, o) in [("solution", &solution), ("status", &status)] {
            if !(1..=1_000_000).contains(&o.every) {
                return Err(err(
                    &format!("{name}.every"),
                    format!("{} is not within 1..=1000000", o.every),
                ));
            }
        }

        let listen = zenoh.listen.clone().unwrap_or_else(|| match zenoh.mode {
            Mode::Client => Vec::new(),
            Mode::Peer | Mode::Router => vec![DEFAULT_LISTEN.to_owned()],
        });
        if zenoh.mode == Mode::Client {
            if !listen.is_empty() {
                return Err(err(
                    "zenoh.listen",
                    "a client listens on nothing: remove `listen` or use mode \"peer\"".into(),
                ));
            }
            if zenoh.connect.is_empty() {
                return Err(err(
                    "zenoh.connect",
                    "mode \"client\" needs the endpoint of a router or peer to connect to".into(),
                ));
            }
        }
        for (key, list) in [("zenoh.listen", &listen), ("zenoh.connect", &zenoh.connect)] {
            for e in list {
                check_endpoint(e).map_err(|m| err(key, format!("endpoint `{e}`: {m}")))?;
            }
        }
        zenoh.listen = Some(listen);
        let key_prefix = zenoh.key_prefix.clone().unwrap_or(ipc.prefix.clone());
        check_key(&key_prefix).map_err(|m| err("zenoh.key_prefix", m))?;
        zenoh.key_prefix = Some(key_prefix.clone());

        if !(0.0..=10.0).contains(&gnss_in.latency_s) {
            return Err(err(
                "gnss_in.latency_s",
                format!("{} is not within 0..=10 s", gnss_in.latency_s),
            ));
        }
        if !(gnss_in.max_offset_s > 0.0 && gnss_in.max_offset_s <= 3600.0) {
            return Err(err(
                "gnss_in.max_offset_s",
                format!("{} is not within (0, 3600] s", gnss_in.max_offset_s),
            ));
        }
        check_ros2(&ros2).map_err(|(k, m)| err(&k, m))?;
        let key = match gnss_in.encoding {
            InboundEncoding::Native => gnss_in
                .key
                .clone()
                .unwrap_or_else(|| format!("{key_prefix}/gnss_in")),
            InboundEncoding::Ros2 => {
                if gnss_in.key.is_some() {
                    return Err(err(
                        "gnss_in.key",
                        "with encoding \"ros2\" the key is the topic's: set `topic`".into(),
                    ));
                }
                let fq = rmw_zenoh::fully_qualified_topic(ros2.namespace(), &gnss_in.topic)
                    .map_err(|e| err("gnss_in.topic", e.to_string()))?;
                if ros2.enabled && ros2.fix.enabled && fq == ros2.fq_topic(ros2.fix.topic()) {
                    return Err(err(
                        "gnss_in.topic",
                        format!("`{fq}` is the topic of [ros2.fix], which the bridge publishes"),
                    ));
                }
                let ty = rmw_zenoh::TypeInfo::of::<crate::ros2::msg::NavSatFix>()
                    .map_err(|e| err("gnss_in.topic", e.to_string()))?;
                rmw_zenoh::topic_key_expr(ros2.domain_id, &fq, &ty)
                    .map_err(|e| err("gnss_in.topic", e.to_string()))?
            }
        };
        if gnss_in.encoding == InboundEncoding::Native {
            check_key(&key).map_err(|m| err("gnss_in.key", m))?;
        }
        let own = [
            format!("{key_prefix}/solution"),
            format!("{key_prefix}/status"),
            format!("{key_prefix}/bridge/status"),
        ];
        if gnss_in.enabled && own.contains(&key) {
            return Err(err(
                "gnss_in.key",
                format!("`{key}` is a key the bridge publishes"),
            ));
        }
        gnss_in.key = Some(key);

        let cfg = Self {
            bridge,
            ipc,
            zenoh,
            solution,
            status,
            gnss_in,
            ros2,
        };
        // What only Zenoh can tell (a key it does not accept, a JSON5 file it cannot read).
        cfg.zenoh_config().map_err(|(key, m)| err(key, m))?;
        Ok(cfg)
    }

    /// The key prefix of the published keys.
    pub fn key_prefix(&self) -> &str {
        self.zenoh.key_prefix.as_deref().unwrap_or(&self.ipc.prefix)
    }

    /// The endpoints listened on.
    pub fn listen(&self) -> &[String] {
        self.zenoh.listen.as_deref().unwrap_or_default()
    }

    /// The inbound GNSS key.
    pub fn gnss_in_key(&self) -> String {
        self.gnss_in
            .key
            .clone()
            .unwrap_or_else(|| format!("{}/gnss_in", self.key_prefix()))
    }

    /// Files the configuration names, with their keys (`--check-config` checks they exist).
    pub fn paths(&self) -> Vec<(&'static str, &Path)> {
        let t = &self.zenoh.tls;
        [
            ("ipc.iceoryx2_config", self.ipc.iceoryx2_config.as_deref()),
            ("zenoh.config_file", self.zenoh.config_file.as_deref()),
            (
                "zenoh.tls.root_ca_certificate",
                t.root_ca_certificate.as_deref(),
            ),
            (
                "zenoh.tls.listen_private_key",
                t.listen_private_key.as_deref(),
            ),
            (
                "zenoh.tls.listen_certificate",
                t.listen_certificate.as_deref(),
            ),
            (
                "zenoh.tls.connect_private_key",
                t.connect_private_key.as_deref(),
            ),
            (
                "zenoh.tls.connect_certificate",
                t.connect_certificate.as_deref(),
            ),
        ]
        .into_iter()
        .filter_map(|(k, p)| p.map(|p| (k, p)))
        .collect()
    }

    /// The Zenoh configuration: `[zenoh] config_file` (or Zenoh's defaults) with the keys of
    /// `[zenoh]` applied on top. On error: the dotted key of this file and the reason.
    pub fn zenoh_config(&self) -> Result<zenoh::Config, (&'static str, String)> {
        let z = &self.zenoh;
        let mut c = match &z.config_file {
            Some(p) => zenoh::Config::from_file(p)
                .map_err(|e| ("zenoh.config_file", format!("{}: {e}", p.display())))?,
            None => zenoh::Config::default(),
        };
        let json = |v: &str| serde_json::to_string(v).unwrap_or_default();
        let list = |v: &[String]| serde_json::to_string(v).unwrap_or_default();
        let mut set = |key: &'static str, k: &str, v: String| {
            c.insert_json5(k, &v)
                .map_err(|e| (key, format!("Zenoh rejects {k} = {v}: {e}")))
        };
        set("zenoh.mode", "mode", json(z.mode.as_str()))?;
        set("zenoh.listen", "listen/endpoints", list(self.listen()))?;
        set("zenoh.connect", "connect/endpoints", list(&z.connect))?;
        set(
            "zenoh.multicast_scouting",
            "scouting/multicast/enabled",
            z.multicast_scouting.to_string(),
        )?;
        set(
            "zenoh.gossip_scouting",
            "scouting/gossip/enabled",
            z.gossip_scouting.to_string(),
        )?;
        let t = &z.tls;
        let tls = "transport/link/tls/";
        for (key, name, p) in [
            (
                "zenoh.tls.root_ca_certificate",
                "root_ca_certificate",
                &t.root_ca_certificate,
            ),
            (
                "zenoh.tls.listen_private_key",
                "listen_private_key",
                &t.listen_private_key,
            ),
            (
                "zenoh.tls.listen_certificate",
                "listen_certificate",
                &t.listen_certificate,
            ),
            (
                "zenoh.tls.connect_private_key",
                "connect_private_key",
                &t.connect_private_key,
            ),
            (
                "zenoh.tls.connect_certificate",
                "connect_certificate",
                &t.connect_certificate,
            ),
        ] {
            if let Some(p) = p {
                set(key, &format!("{tls}{name}"), json(&p.display().to_string()))?;
            }
        }
        if t.enable_mtls {
            set(
                "zenoh.tls.enable_mtls",
                "transport/link/tls/enable_mtls",
                "true".into(),
            )?;
        }
        if let Some(v) = t.verify_name_on_connect {
            set(
                "zenoh.tls.verify_name_on_connect",
                "transport/link/tls/verify_name_on_connect",
                v.to_string(),
            )?;
        }
        Ok(c)
    }

    /// One paragraph for `--check-config` and the start-up log.
    pub fn summary(&self) -> String {
        let out = |o: &OutputSection| {
            if o.enabled {
                format!("every {}", o.every)
            } else {
                "off".to_owned()
            }
        };
        let p = self.key_prefix();
        let mut s = format!(
            "iceoryx2 `{}/solution`, `{}/status` -> Zenoh {} listen {:?} connect {:?} \
             (multicast scouting {}): `{p}/solution` {}, `{p}/status` {}",
            self.ipc.prefix,
            self.ipc.prefix,
            self.zenoh.mode.as_str(),
            self.listen(),
            self.zenoh.connect,
            if self.zenoh.multicast_scouting {
                "on"
            } else {
                "off"
            },
            out(&self.solution),
            out(&self.status),
        );
        if self.bridge.publish_status {
            s += &format!(
                ", `{p}/bridge/status` every {} s",
                self.bridge.status_period_s
            );
        }
        if self.ros2.enabled {
            let r = &self.ros2;
            let topics: Vec<String> = r
                .topics()
                .iter()
                .filter(|(_, t, _)| t.enabled)
                .map(|(_, t, ty)| format!("{} ({ty}) every {}", r.fq_topic(t.topic()), t.every))
                .collect();
            let anchor = match r.configured_anchor() {
                Some(a) => format!(
                    "anchor {:.9} deg, {:.9} deg, {} m (configured)",
                    a.lat.to_degrees(),
                    a.lon.to_degrees(),
                    a.h
                ),
                None => format!(
                    "anchor the first aligned position, kept in (and read back from) {}",
                    r.anchor_path().display()
                ),
            };
            s += &format!(
                "; ROS 2 (rmw_zenoh) node {} domain {}: {}; frames {}/{}/{}; {anchor}",
                crate::ros2::rmw_zenoh::NodeEntity::new(
                    r.domain_id,
                    "0",
                    0,
                    r.namespace(),
                    &r.node_name
                )
                .map(|n| n.fully_qualified_name())
                .unwrap_or_default(),
                r.domain_id,
                if topics.is_empty() {
                    "no topics".to_owned()
                } else {
                    topics.join(", ")
                },
                r.world_frame,
                r.body_frame,
                r.imu_frame,
            );
        }
        if self.gnss_in.enabled {
            s += &format!(
                "; Zenoh `{}` ({}) -> iceoryx2 `{}/gnss` (clock {:?})",
                self.gnss_in_key(),
                match self.gnss_in.encoding {
                    InboundEncoding::Native => "navd::GnssFix_v1".to_owned(),
                    InboundEncoding::Ros2 => format!(
                        "ROS 2 {} sensor_msgs/msg/NavSatFix",
                        self.ros2.fq_topic(&self.gnss_in.topic)
                    ),
                },
                self.ipc.prefix,
                self.gnss_in.clock
            );
        }
        s
    }
}

/// The checks of `[ros2]`: on error the dotted key and the reason.
fn check_ros2(r: &Ros2Section) -> Result<(), (String, String)> {
    let bad = |k: &str, m: String| Err((format!("ros2.{k}"), m));
    if r.domain_id > 232 {
        return bad(
            "domain_id",
            format!("{} is not within 0..=232", r.domain_id),
        );
    }
    if !r.namespace.is_empty()
        && let Err(e) = rmw_zenoh::validate_namespace(&r.namespace)
    {
        return bad("namespace", format!("{e} (\"\" is the root)"));
    }
    if let Err(e) = rmw_zenoh::validate_node_name(&r.node_name) {
        return bad("node_name", e.to_string());
    }
    if !r.enclave.is_empty()
        && let Err(e) = rmw_zenoh::validate_namespace(&r.enclave)
    {
        return bad("enclave", format!("{e} (\"\" is the default enclave `/`)"));
    }
    for (k, id) in [
        ("world_frame", &r.world_frame),
        ("body_frame", &r.body_frame),
        ("imu_frame", &r.imu_frame),
    ] {
        if let Err(e) = crate::ros2::convert::validate_frame_id(id) {
            return bad(k, e.to_string());
        }
    }
    if !(0..=60).contains(&r.leap_seconds) {
        return bad(
            "leap_seconds",
            format!("{} is not within 0..=60 s", r.leap_seconds),
        );
    }
    if r.hardware_id.contains('\0') {
        return bad("hardware_id", "contains a NUL character".into());
    }
    let anchor = [
        ("anchor_lat_deg", r.anchor_lat_deg, -90.0, 90.0),
        ("anchor_lon_deg", r.anchor_lon_deg, -180.0, 180.0),
        ("anchor_h_m", r.anchor_h_m, -1000.0, 100_000.0),
    ];
    let given = anchor.iter().filter(|a| a.1.is_some()).count();
    if given != 0 && given != 3 {
        let missing = anchor.iter().find(|a| a.1.is_none()).map(|a| a.0);
        return bad(
            anchor
                .iter()
                .find(|a| a.1.is_some())
                .map(|a| a.0)
                .unwrap_or("anchor_lat_deg"),
            format!(
                "the anchor needs anchor_lat_deg, anchor_lon_deg and anchor_h_m together \
                 ({} is missing)",
                missing.unwrap_or_default()
            ),
        );
    }
    for (k, v, lo, hi) in anchor {
        if let Some(v) = v
            && !(v.is_finite() && (lo..=hi).contains(&v))
        {
            return bad(k, format!("{v} is not within {lo}..={hi}"));
        }
    }
    let mut seen: Vec<(String, &str)> = Vec::new();
    for (name, t, _) in r.topics() {
        if !(1..=1_000_000).contains(&t.every) {
            return bad(
                &format!("{name}.every"),
                format!("{} is not within 1..=1000000", t.every),
            );
        }
        let fq = match rmw_zenoh::fully_qualified_topic(r.namespace(), t.topic()) {
            Ok(fq) => fq,
            Err(e) => return bad(&format!("{name}.topic"), e.to_string()),
        };
        if t.enabled {
            if let Some((_, other)) = seen.iter().find(|(f, _)| *f == fq) {
                return bad(
                    &format!("{name}.topic"),
                    format!("`{fq}` is also the topic of [ros2.{other}]"),
                );
            }
            seen.push((fq, name));
        }
    }
    Ok(())
}

/// A Zenoh endpoint (`<protocol>/<address>[?metadata][#config]`) with a protocol this build
/// has (tcp, tls).
fn check_endpoint(e: &str) -> Result<(), String> {
    let ep: zenoh::config::EndPoint = e.parse().map_err(|err| format!("{err}"))?;
    match ep.protocol().as_str() {
        "tcp" | "tls" => Ok(()),
        other => Err(format!(
            "protocol `{other}` is not built into navd-bridge (tcp, tls)"
        )),
    }
}

/// A key without wildcards that Zenoh accepts.
fn check_key(k: &str) -> Result<(), String> {
    if k.contains('*') || k.contains('$') {
        return Err(format!("`{k}` has a wildcard: give a plain key"));
    }
    zenoh::key_expr::KeyExpr::try_from(k.to_owned())
        .map(|_| ())
        .map_err(|e| format!("`{k}` is not a Zenoh key: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<BridgeConfig, String> {
        BridgeConfig::parse(text, "b.toml").map_err(|e| e.to_string())
    }

    #[test]
    fn defaults_are_loopback_peer_without_multicast() {
        let c = parse("").unwrap();
        assert_eq!(c.zenoh.mode, Mode::Peer);
        assert_eq!(c.listen(), [DEFAULT_LISTEN.to_owned()]);
        assert!(c.zenoh.connect.is_empty());
        assert!(!c.zenoh.multicast_scouting);
        assert_eq!(c.key_prefix(), "navd");
        assert_eq!(c.gnss_in_key(), "navd/gnss_in");
        assert!(c.solution.enabled && c.solution.every == 1);
        assert!(!c.gnss_in.enabled);
        let z = c.zenoh_config().unwrap();
        assert_eq!(z.get_json("scouting/multicast/enabled").unwrap(), "false");
        assert_eq!(
            z.get_json("listen/endpoints").unwrap(),
            "[\"tcp/127.0.0.1:7447\"]"
        );
    }

    #[test]
    fn keys_are_read() {
        let c = parse(
            "[ipc]\nprefix = \"p\"\n[zenoh]\nmode = \"client\"\nconnect = [\"tcp/10.0.0.1:7447\"]\n\
             key_prefix = \"veh/1\"\n[solution]\nevery = 10\n[status]\nenabled = false\n\
             [gnss_in]\nenabled = true\nclock = \"arrival\"\nlatency_s = 0.05\n",
        )
        .unwrap();
        assert_eq!(c.zenoh.mode, Mode::Client);
        assert!(c.listen().is_empty());
        assert_eq!(c.key_prefix(), "veh/1");
        assert_eq!(c.solution.every, 10);
        assert!(!c.status.enabled);
        assert_eq!(c.gnss_in.clock, InboundClock::Arrival);
        assert_eq!(c.gnss_in_key(), "veh/1/gnss_in");
    }

    #[test]
    fn errors_name_the_file_line_key_and_reason() {
        for (text, start) in [
            (
                "[zenoh]\nmode = \"peer\"\nlisten_on = []\n",
                "b.toml:3: zenoh.listen_on: unknown field",
            ),
            ("[brige]\n", "b.toml:1: brige: unknown section"),
            (
                "[solution]\n\nevery = 0\n",
                "b.toml:3: solution.every: 0 is not within",
            ),
            (
                "[zenoh]\nlisten = [\"udp/1.2.3.4:7447\"]\n",
                "b.toml:2: zenoh.listen: endpoint `udp/1.2.3.4:7447`: protocol `udp`",
            ),
            (
                "[zenoh]\nconnect = [\"nonsense\"]\n",
                "b.toml:2: zenoh.connect: endpoint `nonsense`:",
            ),
            (
                "[zenoh]\nmode = \"client\"\n",
                "b.toml:1: zenoh.connect: mode \"client\" needs",
            ),
            (
                "[zenoh]\nmode = \"client\"\nconnect = [\"tcp/1.2.3.4:1\"]\nlisten = [\"tcp/127.0.0.1:1\"]\n",
                "b.toml:4: zenoh.listen: a client",
            ),
            (
                "[zenoh]\nmode = \"bridge\"\n",
                "b.toml:2: zenoh.mode: unknown variant",
            ),
            (
                "[zenoh.tls]\nenable_mtls = \"yes\"\n",
                "b.toml:2: zenoh.tls.enable_mtls:",
            ),
            (
                "[gnss_in]\nenabled = true\nkey = \"navd/solution\"\n",
                "b.toml:3: gnss_in.key:",
            ),
            (
                "[gnss_in]\nkey = \"navd/**\"\n",
                "b.toml:2: gnss_in.key: `navd/**` has a wildcard",
            ),
            ("[ipc]\nprefix = \"a b\"\n", "b.toml:1: ipc:"),
            (
                "[bridge]\nstatus_period_s = 0.0\n",
                "b.toml:2: bridge.status_period_s",
            ),
        ] {
            let e = parse(text).unwrap_err();
            assert!(
                e.starts_with(start),
                "{text:?}:\n{e}\ndoes not start with\n{start}"
            );
        }
    }

    #[test]
    fn ros2_is_off_by_default_and_its_keys_are_read() {
        let c = parse("").unwrap();
        assert!(!c.ros2.enabled);
        assert_eq!(c.ros2.namespace(), "/");
        assert_eq!(c.ros2.fq_topic(c.ros2.fix.topic()), "/navd/fix");
        assert_eq!(c.ros2.fq_topic(c.ros2.diagnostics.topic()), "/diagnostics");
        assert_eq!(c.ros2.leap_seconds, 18);
        assert!(c.ros2.configured_anchor().is_none());
        let c = parse(
            "[ros2]\nenabled = true\ndomain_id = 7\nnamespace = \"/car\"\n\
             world_frame = \"map\"\nanchor_file = \"/tmp/a.toml\"\n\
             anchor_lat_deg = 48.1\nanchor_lon_deg = 11.5\nanchor_h_m = 500.0\n\
             [ros2.odom]\nevery = 10\n[ros2.imu]\nenabled = false\n\
             [ros2.fix]\ntopic = \"/gps/filtered\"\n",
        )
        .unwrap();
        let r = &c.ros2;
        assert_eq!(r.domain_id, 7);
        assert_eq!(r.fq_topic(r.odom.topic()), "/car/navd/odom");
        assert_eq!(r.odom.every, 10);
        assert!(r.odom.enabled && !r.imu.enabled);
        assert_eq!(r.fq_topic(r.fix.topic()), "/gps/filtered");
        assert_eq!(r.frames().world, "map");
        assert_eq!(r.anchor_path(), PathBuf::from("/tmp/a.toml"));
        assert!((r.configured_anchor().unwrap().lat.to_degrees() - 48.1).abs() < 1e-12);
        assert!(
            c.summary()
                .contains("/car/navd/odom (nav_msgs/msg/Odometry) every 10")
        );
        // Inbound NavSatFix on the rmw_zenoh key of its topic.
        let c = parse(
            "[ros2]\ndomain_id = 3\n[gnss_in]\nenabled = true\nencoding = \"ros2\"\n\
             topic = \"/gnss/fix\"\n",
        )
        .unwrap();
        assert!(
            c.gnss_in_key()
                .starts_with("3/gnss/fix/sensor_msgs::msg::dds_::NavSatFix_/RIHS01_6222")
        );
    }

    #[test]
    fn ros2_errors_name_the_file_line_and_key() {
        for (text, start) in [
            (
                "[ros2]\nenabled = true\nfix = 1\n",
                "b.toml:3: ros2.fix: must be a table",
            ),
            (
                "[ros2]\ndomian_id = 1\n",
                "b.toml:2: ros2.domian_id: unknown field",
            ),
            (
                "[ros2]\n\ndomain_id = 233\n",
                "b.toml:3: ros2.domain_id: 233 is not within",
            ),
            ("[ros2]\nnamespace = \"car\"\n", "b.toml:2: ros2.namespace:"),
            (
                "[ros2]\nnode_name = \"navd-bridge\"\n",
                "b.toml:2: ros2.node_name:",
            ),
            (
                "[ros2]\nworld_frame = \"/map\"\n",
                "b.toml:2: ros2.world_frame:",
            ),
            (
                "[ros2]\nleap_seconds = -1\n",
                "b.toml:2: ros2.leap_seconds:",
            ),
            (
                "[ros2]\nanchor_lat_deg = 48.0\n",
                "b.toml:2: ros2.anchor_lat_deg: the anchor needs",
            ),
            (
                "[ros2]\nanchor_lat_deg = 91.0\nanchor_lon_deg = 0.0\nanchor_h_m = 0.0\n",
                "b.toml:2: ros2.anchor_lat_deg: 91 is not within",
            ),
            (
                "[ros2.odom]\nevery = 0\n",
                "b.toml:2: ros2.odom.every: 0 is not within",
            ),
            (
                "[ros2.imu]\nrate = 5\n",
                "b.toml:2: ros2.imu.rate: unknown field",
            ),
            (
                "[ros2.imu]\ntopic = \"na-vd\"\n",
                "b.toml:2: ros2.imu.topic:",
            ),
            (
                "[ros2.imu]\ntopic = \"/navd/fix\"\n",
                "b.toml:2: ros2.imu.topic: `/navd/fix` is also the topic of [ros2.fix]",
            ),
            (
                "[gnss_in]\nencoding = \"ros2\"\nkey = \"a/b\"\n",
                "b.toml:3: gnss_in.key: with encoding \"ros2\"",
            ),
            (
                "[gnss_in]\nencoding = \"cdr\"\n",
                "b.toml:2: gnss_in.encoding: unknown variant",
            ),
            (
                "[ros2]\nenabled = true\n[gnss_in]\nenabled = true\nencoding = \"ros2\"\n\
                 topic = \"navd/fix\"\n",
                "b.toml:6: gnss_in.topic: `/navd/fix` is the topic of [ros2.fix]",
            ),
        ] {
            let e = parse(text).unwrap_err();
            assert!(
                e.starts_with(start),
                "{text:?}:\n{e}\ndoes not start with\n{start}"
            );
        }
    }

    #[test]
    fn tls_keys_go_to_zenohs_tls_section() {
        let c = parse(
            "[zenoh]\nlisten = [\"tls/127.0.0.1:7448\"]\n[zenoh.tls]\n\
             root_ca_certificate = \"/x/ca.pem\"\nlisten_private_key = \"/x/k.pem\"\n\
             listen_certificate = \"/x/c.pem\"\nenable_mtls = true\n",
        )
        .unwrap();
        let z = c.zenoh_config().unwrap();
        assert_eq!(
            z.get_json("transport/link/tls/root_ca_certificate")
                .unwrap(),
            "\"/x/ca.pem\""
        );
        assert_eq!(
            z.get_json("transport/link/tls/enable_mtls").unwrap(),
            "true"
        );
        assert_eq!(c.paths().len(), 3);
    }
}
