//! The settings every navd process opens its iceoryx2 services with.
//!
//! iceoryx2 fixes a service's properties (buffer sizes, history, port counts, overflow) when the
//! first process creates it; a later process that asks for more, or for a different overflow
//! behaviour, fails to open it. navd, its drivers, clients, tools and tests therefore all build
//! their services from one [`IpcSettings`], and the defaults below are what every program uses
//! unless it is given the same settings file as the daemon.
//!
//! In a TOML file the settings are the `[ipc]` table (see [`IpcSettings::from_toml_file`]):
//!
//! ```toml
//! [ipc]
//! prefix = "navd"                       # services navd/imu, navd/gnss, navd/solution, navd/status
//! # iceoryx2_config = "/etc/navd/iceoryx2.toml"   # absent: iceoryx2's built-in defaults
//! cleanup_dead_nodes = true
//!
//! [ipc.solution]
//! subscriber_buffer = 64
//! history = 1
//! max_publishers = 2
//! max_subscribers = 16
//! max_nodes = 20
//! overflow = "discard_oldest"
//! ```

use std::path::{Path, PathBuf};

use iceoryx2::config::Config;
use serde::Deserialize;

use super::error::IpcError;

/// The default service-name prefix.
pub const DEFAULT_PREFIX: &str = "navd";

/// The four navd services (each a publish-subscribe service and an event service of the same
/// name).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Topic {
    /// `<prefix>/imu`: [`super::abi::ImuSampleMsg`] from the IMU driver.
    Imu,
    /// `<prefix>/gnss`: [`super::abi::GnssFixMsg`] from the GNSS driver.
    Gnss,
    /// `<prefix>/solution`: [`super::abi::NavSolution`] from navd, one per IMU epoch.
    Solution,
    /// `<prefix>/status`: [`super::abi::NavStatus`] from navd, once per second.
    Status,
}

impl Topic {
    /// Every topic.
    pub const ALL: [Topic; 4] = [Topic::Imu, Topic::Gnss, Topic::Solution, Topic::Status];

    /// The last component of the service name (`imu`, `gnss`, `solution`, `status`).
    pub fn suffix(self) -> &'static str {
        match self {
            Topic::Imu => "imu",
            Topic::Gnss => "gnss",
            Topic::Solution => "solution",
            Topic::Status => "status",
        }
    }
}

/// What a publisher does when a subscriber's buffer is full. Neither choice ever blocks the
/// publisher: a stalled or dead consumer loses samples, the producer goes on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Overflow {
    /// The newest sample replaces the oldest one in the full buffer (iceoryx2 "safe overflow").
    /// A consumer that falls behind sees the most recent samples and a gap in `seq`.
    DiscardOldest,
    /// The new sample is not delivered to the full buffer (safe overflow off, backpressure
    /// strategy `DiscardData`). The consumer keeps the old samples.
    DiscardNewest,
}

/// Properties of one publish-subscribe service (and of its event service: notifiers =
/// `max_publishers`, listeners = `max_subscribers`, the same `max_nodes`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PubSubSettings {
    /// Samples a subscriber's queue holds (and the most a subscriber may ask for).
    pub subscriber_buffer: usize,
    /// Samples the publisher keeps for subscribers that connect later (0: none).
    pub history: usize,
    /// Publishers the service admits at once.
    pub max_publishers: usize,
    /// Subscribers the service admits at once.
    pub max_subscribers: usize,
    /// Processes (iceoryx2 nodes) that may have the service open at once.
    pub max_nodes: usize,
    /// What happens when a subscriber's queue is full.
    pub overflow: Overflow,
}

impl PubSubSettings {
    /// `<prefix>/imu`: 256 samples (12.8 ms at 20 kHz) per subscriber, no history (a late
    /// daemon must not integrate a stale sample), 2 publishers, 8 subscribers, 20 nodes, discard
    /// the oldest.
    pub const IMU: PubSubSettings = PubSubSettings {
        subscriber_buffer: 256,
        history: 0,
        max_publishers: 2,
        max_subscribers: 8,
        max_nodes: 20,
        overflow: Overflow::DiscardOldest,
    };
    /// `<prefix>/gnss`: 16 fixes, no history, 2 publishers, 8 subscribers, 20 nodes, discard
    /// the oldest.
    pub const GNSS: PubSubSettings = PubSubSettings {
        subscriber_buffer: 16,
        history: 0,
        ..Self::IMU
    };
    /// `<prefix>/solution`: 64 solutions, history 1 (a client that joins late gets the latest
    /// one), 2 publishers, 16 subscribers, 20 nodes, discard the oldest.
    pub const SOLUTION: PubSubSettings = PubSubSettings {
        subscriber_buffer: 64,
        history: 1,
        max_publishers: 2,
        max_subscribers: 16,
        max_nodes: 20,
        overflow: Overflow::DiscardOldest,
    };
    /// `<prefix>/status`: 4 messages, history 1, 2 publishers, 16 subscribers, 20 nodes,
    /// discard the oldest.
    pub const STATUS: PubSubSettings = PubSubSettings {
        subscriber_buffer: 4,
        ..Self::SOLUTION
    };

    fn check(&self, topic: Topic) -> Result<(), String> {
        let t = topic.suffix();
        for (name, v) in [
            ("subscriber_buffer", self.subscriber_buffer),
            ("max_publishers", self.max_publishers),
            ("max_subscribers", self.max_subscribers),
            ("max_nodes", self.max_nodes),
        ] {
            if v == 0 {
                return Err(format!("[ipc.{t}] {name} must be at least 1"));
            }
        }
        if self.history > self.subscriber_buffer {
            return Err(format!(
                "[ipc.{t}] history {} exceeds subscriber_buffer {}",
                self.history, self.subscriber_buffer
            ));
        }
        Ok(())
    }
}

/// Settings of navd's iceoryx2 services, shared by every program that opens them.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IpcSettings {
    /// Service-name prefix: the services are `<prefix>/imu`, `<prefix>/gnss`,
    /// `<prefix>/solution`, `<prefix>/status`. Default [`DEFAULT_PREFIX`]. Tests use a prefix
    /// of their own so that they can run in parallel.
    pub prefix: String,
    /// An iceoryx2 configuration file (its TOML format), loaded explicitly. `None` (the
    /// default): iceoryx2's built-in defaults (`Config::default()`), never the files iceoryx2
    /// would look up by itself (`./config/iceoryx2.toml`, the user's and `/etc`'s).
    pub iceoryx2_config: Option<PathBuf>,
    /// Remove the resources of dead iceoryx2 nodes (crashed processes) when a node is created,
    /// logging each. Default true.
    pub cleanup_dead_nodes: bool,
    /// `<prefix>/imu`, default [`PubSubSettings::IMU`].
    pub imu: PubSubSettings,
    /// `<prefix>/gnss`, default [`PubSubSettings::GNSS`].
    pub gnss: PubSubSettings,
    /// `<prefix>/solution`, default [`PubSubSettings::SOLUTION`].
    pub solution: PubSubSettings,
    /// `<prefix>/status`, default [`PubSubSettings::STATUS`].
    pub status: PubSubSettings,
}

impl Default for IpcSettings {
    fn default() -> Self {
        Self {
            prefix: DEFAULT_PREFIX.to_owned(),
            iceoryx2_config: None,
            cleanup_dead_nodes: true,
            imu: PubSubSettings::IMU,
            gnss: PubSubSettings::GNSS,
            solution: PubSubSettings::SOLUTION,
            status: PubSubSettings::STATUS,
        }
    }
}

/// A TOML file whose `[ipc]` table holds the settings; other tables are someone else's (the
/// daemon's configuration can be given as is).
#[derive(Deserialize)]
struct IpcFile {
    #[serde(default)]
    ipc: IpcSettings,
    #[serde(flatten)]
    _rest: toml::Table,
}

impl IpcSettings {
    /// The default settings with another prefix.
    pub fn with_prefix(prefix: impl Into<String>) -> Self {
        Self {
            prefix: prefix.into(),
            ..Self::default()
        }
    }

    /// Reads the `[ipc]` table of a TOML file (absent: the defaults). Unknown keys inside
    /// `[ipc]` are rejected; toml's message (with line and column) is reported with the file.
    pub fn from_toml_file(path: impl AsRef<Path>) -> Result<Self, IpcError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| IpcError::Settings {
            file: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// [`IpcSettings::from_toml_file`] for text already read; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, IpcError> {
        let parsed: IpcFile = toml::from_str(text).map_err(|e| IpcError::Settings {
            file: file.to_owned(),
            message: e.to_string(),
        })?;
        parsed
            .ipc
            .validate()
            .map_err(|message| IpcError::Settings {
                file: file.to_owned(),
                message,
            })?;
        Ok(parsed.ipc)
    }

    /// Checks the prefix and every service's numbers.
    pub fn validate(&self) -> Result<(), String> {
        let p = &self.prefix;
        if p.is_empty() || p.starts_with('/') || p.ends_with('/') {
            return Err(format!(
                "[ipc] prefix `{p}` must be non-empty and neither start nor end with `/`"
            ));
        }
        if p.chars().any(|c| c.is_control() || c.is_whitespace()) {
            return Err(format!(
                "[ipc] prefix `{p}` contains whitespace or a control character"
            ));
        }
        for t in Topic::ALL {
            self.topic(t).check(t)?;
        }
        Ok(())
    }

    /// The settings of one service.
    pub fn topic(&self, topic: Topic) -> &PubSubSettings {
        match topic {
            Topic::Imu => &self.imu,
            Topic::Gnss => &self.gnss,
            Topic::Solution => &self.solution,
            Topic::Status => &self.status,
        }
    }

    /// The service name of `topic`: `<prefix>/<topic>`.
    pub fn service_name(&self, topic: Topic) -> String {
        format!("{}/{}", self.prefix, topic.suffix())
    }

    /// The iceoryx2 configuration to build nodes with: the file [`IpcSettings::iceoryx2_config`]
    /// when set (parsed as `iceoryx2::config::Config::from_file` does, with toml's line and
    /// column in errors), else `Config::default()` (iceoryx2's built-in defaults). Never
    /// `Config::global_config()`, which would look for `./config/iceoryx2.toml`.
    pub fn iceoryx2_config(&self) -> Result<Config, IpcError> {
        let Some(path) = &self.iceoryx2_config else {
            return Ok(Config::default());
        };
        let err = |message: String| IpcError::Iceoryx2Config {
            file: path.display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
        toml::from_str::<Config>(&text).map_err(|e| err(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_name_the_services() {
        let s = IpcSettings::default();
        s.validate().unwrap();
        assert_eq!(s.service_name(Topic::Imu), "navd/imu");
        assert_eq!(s.service_name(Topic::Gnss), "navd/gnss");
        assert_eq!(s.service_name(Topic::Solution), "navd/solution");
        assert_eq!(s.service_name(Topic::Status), "navd/status");
        assert_eq!(s.solution.history, 1);
        assert_eq!(s.status.history, 1);
        assert_eq!(s.imu.history, 0);
    }

    #[test]
    fn the_ipc_table_is_read_and_other_tables_are_ignored() {
        let text = "[init]\nt_s = 0.0\n[ipc]\nprefix = \"abc\"\n[ipc.status]\n\
                    subscriber_buffer = 8\nhistory = 1\nmax_publishers = 1\n\
                    max_subscribers = 3\nmax_nodes = 5\noverflow = \"discard_newest\"\n";
        let s = IpcSettings::from_toml_str(text, "x.toml").unwrap();
        assert_eq!(s.prefix, "abc");
        assert_eq!(s.status.max_subscribers, 3);
        assert_eq!(s.status.overflow, Overflow::DiscardNewest);
        assert_eq!(s.solution, PubSubSettings::SOLUTION);
        // No [ipc] table: the defaults.
        assert_eq!(
            IpcSettings::from_toml_str("[init]\n", "y.toml").unwrap(),
            IpcSettings::default()
        );
    }

    #[test]
    fn unknown_keys_and_bad_values_are_rejected_with_the_file() {
        let e = IpcSettings::from_toml_str("[ipc]\nprefx = \"a\"\n", "bad.toml").unwrap_err();
        let m = e.to_string();
        assert!(m.contains("bad.toml") && m.contains("prefx"), "{m}");
        assert!(m.contains("line 2"), "{m}");
        for text in [
            "[ipc]\nprefix = \"\"\n",
            "[ipc]\nprefix = \"a/\"\n",
            "[ipc]\nprefix = \"a b\"\n",
            "[ipc.imu]\nsubscriber_buffer = 0\nhistory = 0\nmax_publishers = 1\n\
             max_subscribers = 1\nmax_nodes = 1\noverflow = \"discard_oldest\"\n",
            "[ipc.imu]\nsubscriber_buffer = 1\nhistory = 2\nmax_publishers = 1\n\
             max_subscribers = 1\nmax_nodes = 1\noverflow = \"discard_oldest\"\n",
        ] {
            let e = IpcSettings::from_toml_str(text, "bad.toml").unwrap_err();
            assert!(e.to_string().contains("bad.toml"), "{e}");
        }
    }

    #[test]
    fn iceoryx2_config_is_explicit() {
        let s = IpcSettings::default();
        assert_eq!(s.iceoryx2_config().unwrap(), Config::default());
        let dir = std::env::temp_dir().join(format!("navd-ipc-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("iceoryx2.toml");
        std::fs::write(&f, "[defaults.publish-subscribe]\nmax-publishers = 7\n").unwrap();
        let s = IpcSettings {
            iceoryx2_config: Some(f.clone()),
            ..IpcSettings::default()
        };
        let c = s.iceoryx2_config().unwrap();
        assert_eq!(c.defaults.publish_subscribe.max_publishers, 7);
        std::fs::write(&f, "[defaults.publish-subscribe]\nmax-publishers = \"x\"\n").unwrap();
        let m = s.iceoryx2_config().unwrap_err().to_string();
        assert!(m.contains("iceoryx2.toml") && m.contains("line 2"), "{m}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
