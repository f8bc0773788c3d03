//! The daemon's configuration file (`navd --config FILE`, default `config/navd.toml`; the
//! commented reference is that file).
//!
//! Sections:
//! - `[daemon]` ([`DaemonSection`]), `[queues]` ([`QueuesSection`]), `[threads.ingest]`,
//!   `[threads.mechanization]`, `[threads.aiding]` ([`ThreadSettings`]), `[ipc]`
//!   ([`IpcSettings`]);
//! - `[imu]`: `source = "sim" | "replay" | "iceoryx2"` with the source's table
//!   (`[imu.sim]`, `[imu.replay]`, `[imu.iceoryx2]`), and the filter's model of the IMU (the
//!   keys of `navd-replay`'s `[imu]`: `rate_hz`, `max_rate_deg_s`, `max_accel_g`,
//!   `[imu.gyro]`, `[imu.accel]`; with the simulator they default to its scenario's IMU);
//! - `[gnss]`: `source = "sim" | "replay" | "iceoryx2" | "nmea" | "none"` (default `"sim"`
//!   with the simulated IMU, else `"none"`) with `[gnss.sim]`, `[gnss.replay]`,
//!   `[gnss.iceoryx2]`, `[gnss.nmea]`, and the filter's GNSS keys of `navd-replay`'s `[gnss]`
//!   (with the simulator the lever arm defaults to its scenario's);
//! - the filter sections exactly as `navd-replay` reads them: `[init]`, `[mechanization]`,
//!   `[filter]`, `[vehicle]`, `[zupt]`, `[nhc]`, `[alignment]`, `[altitude]`. The daemon
//!   always runs the filter (with `[filter]`'s defaults when the section is absent).
//!
//! The filter part is built by the same code as `navd-replay`'s ([`ReplayConfig`],
//! [`crate::config::aiding::AidingSections::build`]), so one set of filter sections gives both
//! programs the same filter. Unknown keys and bad values are errors naming the file, the line,
//! the dotted key and the reason.

pub(crate) mod table;

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::config::aiding::{BuiltAiding, GnssSection, ImuSection};
use crate::config::lines::key_line;
use crate::config::{ConfigError, ReplayConfig};
use crate::daemon::pipeline::QueueSizes;
use crate::daemon::rt::ThreadSettings;
use crate::daemon::source::ipc_gnss::IpcGnssOptions;
use crate::daemon::source::nmea::NmeaSourceConfig;
use crate::daemon::source::replay::{ReplayAidConfig, ReplayImuConfig};
use crate::daemon::source::sim::{SimGnssConfig, SimImuConfig};
use crate::daemon::wait::WaitKind;
use crate::filter::nominal::NominalConfig;
use crate::ipc::{IpcSettings, WaitMode};

use self::table::{join, section, take_table};

/// The default configuration file.
pub const DEFAULT_CONFIG: &str = "config/navd.toml";

/// A configuration that cannot be used: which file, where, what.
#[derive(Debug, thiserror::Error)]
pub enum ConfigFileError {
    /// The file could not be read.
    #[error("{file}: {source}")]
    Io {
        /// File name as given.
        file: String,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// Not TOML (toml's message gives line and column).
    #[error("{file}: {message}")]
    Syntax {
        /// File name as given.
        file: String,
        /// toml's message.
        message: String,
    },
    /// A key is unknown, of the wrong type, missing or out of its domain.
    #[error("{file}:{}: {key}: {reason}", line.map_or("?".to_owned(), |l| l.to_string()))]
    Key {
        /// File name as given.
        file: String,
        /// 1-based line of the key (of its section when the key is missing).
        line: Option<usize>,
        /// Dotted key (`queues.imu`, `imu.replay.file`).
        key: String,
        /// What is wrong.
        reason: String,
    },
}

impl ConfigFileError {
    /// An error at `key`, located in `text` (a missing key is located at its section).
    pub fn at(text: &str, file: &str, key: &str, reason: impl Into<String>) -> Self {
        let mut line = key_line(text, key);
        let mut k = key;
        while line.is_none() {
            match k.rsplit_once('.') {
                Some((parent, _)) => {
                    k = parent;
                    line = key_line(text, k);
                }
                None => break,
            }
        }
        Self::Key {
            file: file.to_owned(),
            line,
            key: key.to_owned(),
            reason: reason.into(),
        }
    }
}

/// `[daemon]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DaemonSection {
    /// Publish every Nth solution (1: every IMU sample). Reloaded on SIGHUP. Default 1.
    pub solution_every: u64,
    /// Period of `<prefix>/status`, the systemd STATUS line and the debug status log (s).
    /// Default 1.
    pub status_period_s: f64,
    /// The IMU counts as lost after this many nominal sample periods without a sample.
    /// Default 3.
    pub imu_silence_periods: f64,
    /// Log filter (tracing's `EnvFilter` syntax: `info`, `navd=debug,iceoryx2=warn`);
    /// `RUST_LOG` overrides it. Reloaded on SIGHUP. Default `info`.
    pub log: String,
    /// The aiding thread runs every this many ms (it takes every epoch record that arrived
    /// meanwhile); a correction is ready about this much after its epoch, so keep it well
    /// below `filter.apply_delay_s`. 0.1..=100. Default 5.
    pub aiding_period_ms: f64,
    /// Lock the process's memory (`mlockall`), so that no page fault delays a sample. Needs
    /// `LimitMEMLOCK`; refused: a warning. Default false.
    pub lock_memory: bool,
}

impl Default for DaemonSection {
    fn default() -> Self {
        Self {
            solution_every: 1,
            status_period_s: 1.0,
            imu_silence_periods: 3.0,
            aiding_period_ms: 5.0,
            log: "info".into(),
            lock_memory: false,
        }
    }
}

/// `[queues]`: capacities of the lock-free queues between the threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QueuesSection {
    /// IMU samples, ingest to mechanization. Default 1024 (1 s at 1 kHz).
    pub imu: usize,
    /// Epoch records, mechanization to aiding. Default 4096.
    pub records: usize,
    /// Corrections, aiding to mechanization. Default 64.
    pub corrections: usize,
}

impl Default for QueuesSection {
    fn default() -> Self {
        Self {
            imu: 1024,
            records: 4096,
            corrections: 64,
        }
    }
}

/// `[threads]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThreadsSection {
    /// `[threads.ingest]`: the IMU source's thread (its `wait` is also how an iceoryx2 IMU
    /// source waits for a sample).
    pub ingest: ThreadSettings,
    /// `[threads.mechanization]`.
    pub mechanization: ThreadSettings,
    /// `[threads.aiding]`.
    pub aiding: ThreadSettings,
}

/// `[imu.iceoryx2]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Iceoryx2ImuSection {
    /// The driver's fixed latency (s), subtracted from its `t_meas_ns`. Default 0.
    pub latency_s: f64,
}

/// Where the IMU samples come from.
#[derive(Debug, Clone, PartialEq)]
pub enum ImuSourceConfig {
    /// The built-in simulator.
    Sim(SimImuConfig),
    /// A file paced at real time times a factor.
    Replay(ReplayImuConfig),
    /// A driver publishing on `<prefix>/imu`.
    Iceoryx2 {
        /// Latency subtracted (s).
        latency_s: f64,
        /// The driver's rate (Hz), from `[imu] rate_hz`.
        rate_hz: f64,
        /// How the ingest thread waits (from `[threads.ingest]`).
        wait: WaitMode,
    },
}

/// Where the GNSS fixes (and, for replays, the other aids) come from.
#[derive(Debug, Clone, PartialEq)]
pub enum GnssSourceConfig {
    /// No GNSS.
    None,
    /// The simulator's fixes (with `[imu] source = "sim"`).
    Sim(SimGnssConfig),
    /// Files.
    Replay(ReplayAidConfig),
    /// A driver publishing on `<prefix>/gnss`.
    Iceoryx2(IpcGnssOptions),
    /// NMEA 0183 from a device, FIFO, file or standard input.
    Nmea(NmeaSourceConfig),
}

/// The checked configuration of the daemon.
#[derive(Debug, Clone)]
pub struct DaemonConfig {
    /// The file it was read from.
    pub file: String,
    /// `[daemon]`.
    pub daemon: DaemonSection,
    /// `[queues]`.
    pub queues: QueueSizes,
    /// `[threads.*]`, in the order ingest, mechanization, aiding.
    pub threads: [ThreadSettings; 3],
    /// `[ipc]`.
    pub ipc: IpcSettings,
    /// The IMU source.
    pub imu: ImuSourceConfig,
    /// The GNSS source.
    pub gnss: GnssSourceConfig,
    /// The filter sections, as `navd-replay` would read them.
    pub filter_sections: ReplayConfig,
    /// The checked filter configuration.
    pub built: BuiltAiding,
    /// The nominal navigator's settings (those of `navd-replay`).
    pub nominal: NominalConfig,
}

/// Top-level tables the daemon knows.
const SECTIONS: [&str; 14] = [
    "daemon",
    "queues",
    "threads",
    "ipc",
    "imu",
    "gnss",
    "init",
    "mechanization",
    "filter",
    "vehicle",
    "zupt",
    "nhc",
    "alignment",
    "altitude",
];

fn wait_mode(t: &ThreadSettings) -> WaitMode {
    match t.wait {
        WaitKind::Block => WaitMode::Block,
        WaitKind::Spin => WaitMode::BusyPoll,
        WaitKind::Hybrid => WaitMode::SpinThenBlock { spin_us: t.spin_us },
    }
}

/// The text of the configuration file at `path` and its name for errors.
pub fn read_config_text(path: &Path) -> Result<(String, String), ConfigFileError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ConfigFileError::Io {
        file: file.clone(),
        source,
    })?;
    Ok((text, file))
}

/// Parses configuration text into its top-level table, refusing a section not in `sections`
/// (with the file and line); `file` names the text in errors.
pub(crate) fn parse_sections(
    text: &str,
    file: &str,
    sections: &[&str],
) -> Result<toml::Table, ConfigFileError> {
    let root: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| ConfigFileError::Syntax {
            file: file.to_owned(),
            message: e.to_string().trim().to_owned(),
        })?;
    if let Some(k) = root.keys().find(|k| !sections.contains(&k.as_str())) {
        return Err(ConfigFileError::at(
            text,
            file,
            k,
            format!("unknown section (known: {})", sections.join(", ")),
        ));
    }
    Ok(root)
}

impl DaemonConfig {
    /// Reads and checks the file at `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ConfigFileError> {
        let (text, file) = read_config_text(path.as_ref())?;
        Self::parse(&text, &file)
    }

    /// Parses and checks configuration text; `file` names it in errors. Relative paths in it
    /// are relative to the working directory, as on the command line.
    pub fn parse(text: &str, file: &str) -> Result<Self, ConfigFileError> {
        let mut root = parse_sections(text, file, &SECTIONS)?;
        let mut table = |name: &str| -> Result<toml::Table, ConfigFileError> {
            Ok(take_table(&mut root, "", name, text, file)?.unwrap_or_default())
        };
        let daemon: DaemonSection = section(&table("daemon")?, "daemon", text, file)?;
        let queues: QueuesSection = section(&table("queues")?, "queues", text, file)?;
        let threads: ThreadsSection = section(&table("threads")?, "threads", text, file)?;
        let ipc_table = table("ipc")?;
        let ipc: IpcSettings = section(&ipc_table, "ipc", text, file)?;
        let mut imu = table("imu")?;
        let mut gnss = table("gnss")?;
        let imu_source = take_source(&mut imu, "imu", text, file)?;
        let gnss_source = take_source(&mut gnss, "gnss", text, file)?;
        let imu_sub = |imu: &mut toml::Table, name: &str| {
            take_table(imu, "imu", name, text, file).map(Option::unwrap_or_default)
        };
        let imu_sim = imu_sub(&mut imu, "sim")?;
        let imu_replay = imu_sub(&mut imu, "replay")?;
        let imu_ipc = imu_sub(&mut imu, "iceoryx2")?;
        let gnss_sub = |gnss: &mut toml::Table, name: &str| {
            take_table(gnss, "gnss", name, text, file).map(Option::unwrap_or_default)
        };
        let gnss_sim = gnss_sub(&mut gnss, "sim")?;
        let gnss_replay = gnss_sub(&mut gnss, "replay")?;
        let gnss_ipc = gnss_sub(&mut gnss, "iceoryx2")?;
        let gnss_nmea = gnss_sub(&mut gnss, "nmea")?;
        let mut imu_model: ImuSection = section(&imu, "imu", text, file)?;
        let mut gnss_model: GnssSection = section(&gnss, "gnss", text, file)?;
        let err = |key: &str, reason: String| ConfigFileError::at(text, file, key, reason);

        let threads_arr = [threads.ingest, threads.mechanization, threads.aiding];
        let imu_cfg = match imu_source.as_deref().unwrap_or("sim") {
            "sim" => {
                let c: SimImuConfig = section(&imu_sim, "imu.sim", text, file)?;
                let (scenario, _) = c
                    .scenario()
                    .map_err(|e| err("imu.sim.scenario", e.to_string()))?;
                // The filter's IMU model defaults to the simulated one.
                if !imu.contains_key("rate_hz") {
                    imu_model.rate_hz = Some(scenario.imu.rate_hz);
                }
                if !imu.contains_key("gyro") {
                    imu_model.gyro = scenario.imu.spec.gyro;
                }
                if !imu.contains_key("accel") {
                    imu_model.accel = scenario.imu.spec.accel;
                }
                if let Some(g) = &scenario.gnss
                    && gnss_model.lever_arm_m.is_none()
                {
                    gnss_model.lever_arm_m = Some(g.lever_arm_b.into());
                }
                ImuSourceConfig::Sim(c)
            }
            "replay" => {
                if imu_replay.is_empty() {
                    return Err(err(
                        "imu.replay",
                        "source \"replay\" needs [imu.replay]".into(),
                    ));
                }
                ImuSourceConfig::Replay(section(&imu_replay, "imu.replay", text, file)?)
            }
            "iceoryx2" => {
                let c: Iceoryx2ImuSection = section(&imu_ipc, "imu.iceoryx2", text, file)?;
                if !c.latency_s.is_finite() {
                    return Err(err("imu.iceoryx2.latency_s", "must be finite".into()));
                }
                let rate_hz = imu_model.rate_hz.ok_or_else(|| {
                    err("imu.rate_hz", "required with source \"iceoryx2\"".into())
                })?;
                ImuSourceConfig::Iceoryx2 {
                    latency_s: c.latency_s,
                    rate_hz,
                    wait: wait_mode(&threads.ingest),
                }
            }
            other => {
                return Err(err(
                    "imu.source",
                    format!("unknown source \"{other}\" (sim, replay or iceoryx2)"),
                ));
            }
        };
        let is_sim = matches!(imu_cfg, ImuSourceConfig::Sim(_));
        let default_gnss = if is_sim { "sim" } else { "none" };
        // `[gnss] latency_s` (navd-replay's key) is the replayed file's latency too; giving it
        // in both places would leave one of them unused.
        let latency_twice = |sub: &toml::Table, name: &str| {
            if gnss.contains_key("latency_s") && sub.contains_key("latency_s") {
                Err(err(
                    &format!("gnss.{name}.latency_s"),
                    "also given as gnss.latency_s: give one".into(),
                ))
            } else {
                Ok(())
            }
        };
        let gnss_cfg = match gnss_source.as_deref().unwrap_or(default_gnss) {
            "none" => GnssSourceConfig::None,
            "sim" => {
                if !is_sim {
                    return Err(err(
                        "gnss.source",
                        "\"sim\" needs the simulated IMU (imu.source = \"sim\")".into(),
                    ));
                }
                GnssSourceConfig::Sim(section(&gnss_sim, "gnss.sim", text, file)?)
            }
            "replay" => {
                latency_twice(&gnss_replay, "replay")?;
                let mut c: ReplayAidConfig = section(&gnss_replay, "gnss.replay", text, file)?;
                if let Some(l) = gnss_model.latency_s {
                    c.latency_s = l;
                }
                if let Some(o) = gnss_model.time_offset_s {
                    c.time_offset_s = o;
                }
                if let Some(l) = gnss_model.leap_seconds {
                    c.leap_seconds = l;
                }
                c.read_options().map_err(|e| err("gnss.replay.format", e))?;
                GnssSourceConfig::Replay(c)
            }
            "iceoryx2" => {
                latency_twice(&gnss_ipc, "iceoryx2")?;
                let mut c: IpcGnssOptions = section(&gnss_ipc, "gnss.iceoryx2", text, file)?;
                if let Some(l) = gnss_model.latency_s {
                    c.latency_s = l;
                }
                GnssSourceConfig::Iceoryx2(c)
            }
            "nmea" => {
                latency_twice(&gnss_nmea, "nmea")?;
                if !gnss_nmea.contains_key("device") {
                    return Err(err(
                        "gnss.nmea.device",
                        "required with source \"nmea\"".into(),
                    ));
                }
                let mut c: NmeaSourceConfig = section(&gnss_nmea, "gnss.nmea", text, file)?;
                if let Some(l) = gnss_model.latency_s {
                    c.latency_s = l;
                }
                if let Some(l) = gnss_model.leap_seconds {
                    c.leap_seconds = l;
                }
                c.nmea.options().map_err(|e| err("gnss.nmea.nmea", e))?;
                GnssSourceConfig::Nmea(c)
            }
            other => {
                return Err(err(
                    "gnss.source",
                    format!("unknown source \"{other}\" (sim, replay, iceoryx2, nmea or none)"),
                ));
            }
        };

        // The filter sections, read as navd-replay reads them.
        let filter_sections = ReplayConfig {
            init: opt_section(&mut root, "init", text, file)?,
            mechanization: opt_section(&mut root, "mechanization", text, file)?.unwrap_or_default(),
            filter: Some(opt_section(&mut root, "filter", text, file)?.unwrap_or_default()),
            imu: Some(imu_model),
            vehicle: opt_section(&mut root, "vehicle", text, file)?,
            gnss: Some(gnss_model),
            zupt: opt_section(&mut root, "zupt", text, file)?,
            nhc: opt_section(&mut root, "nhc", text, file)?,
            alignment: opt_section(&mut root, "alignment", text, file)?,
            altitude: opt_section(&mut root, "altitude", text, file)?,
        };
        let built = filter_sections
            .aiding(file)
            .map_err(|e| replay_error(text, file, e))?
            .expect("[filter] is always present");
        let nominal = NominalConfig::for_filter(filter_sections.mechanization.frame, &built.cfg);

        let period_ok = daemon.aiding_period_ms.is_finite()
            && (0.1..=100.0).contains(&daemon.aiding_period_ms)
            && daemon.aiding_period_ms * 1e-3 < built.cfg.apply_delay_s.max(1e-3);
        let daemon_checks: [(&str, bool, &str); 8] = [
            (
                "daemon.aiding_period_ms",
                period_ok,
                "must be in [0.1, 100] ms and below filter.apply_delay_s",
            ),
            (
                "daemon.solution_every",
                daemon.solution_every >= 1,
                "must be >= 1",
            ),
            (
                "daemon.status_period_s",
                daemon.status_period_s.is_finite()
                    && (0.01..=3600.0).contains(&daemon.status_period_s),
                "must be in [0.01, 3600] s",
            ),
            (
                "daemon.imu_silence_periods",
                daemon.imu_silence_periods.is_finite() && daemon.imu_silence_periods >= 1.0,
                "must be >= 1",
            ),
            (
                "queues.imu",
                (2..=1 << 20).contains(&queues.imu),
                "must be in 2..=1048576",
            ),
            (
                "queues.records",
                (2..=1 << 20).contains(&queues.records),
                "must be in 2..=1048576",
            ),
            (
                "queues.corrections",
                (2..=1 << 16).contains(&queues.corrections),
                "must be in 2..=65536",
            ),
            (
                "daemon.log",
                !daemon.log.trim().is_empty(),
                "must not be empty",
            ),
        ];
        if let Some((key, _, reason)) = daemon_checks.iter().find(|(_, ok, _)| !ok) {
            return Err(err(key, (*reason).to_owned()));
        }
        for (name, t) in ["ingest", "mechanization", "aiding"]
            .iter()
            .zip(&threads_arr)
        {
            if let Some(p) = t.rt_priority
                && !(1..=99).contains(&p)
            {
                return Err(err(
                    &format!("threads.{name}.rt_priority"),
                    "must be 1..=99".into(),
                ));
            }
        }
        ipc.validate().map_err(|e| err("ipc", e))?;
        Ok(Self {
            file: file.to_owned(),
            daemon,
            queues: QueueSizes {
                imu: queues.imu,
                records: queues.records,
                corrections: queues.corrections,
            },
            threads: threads_arr,
            ipc,
            imu: imu_cfg,
            gnss: gnss_cfg,
            filter_sections,
            built,
            nominal,
        })
    }

    /// Puts `prefix` in place of the file's `[ipc] prefix` (`navd --prefix`), checked as the
    /// file's would be.
    pub fn override_prefix(&mut self, prefix: &str) -> Result<(), String> {
        let mut ipc = self.ipc.clone();
        ipc.prefix = prefix.to_owned();
        ipc.validate()?;
        self.ipc = ipc;
        Ok(())
    }

    /// The lock-step's correction delay (`filter.apply_delay_s`) when the IMU source is a
    /// recording (no real-time deadline: the mechanization waits for the corrections due),
    /// else `None`.
    pub fn lockstep(&self) -> Option<f64> {
        match self.imu {
            ImuSourceConfig::Replay(_) => Some(self.built.cfg.apply_delay_s),
            _ => None,
        }
    }

    /// Timing combinations that cannot hold, with the numbers, for `--check-config` and the
    /// start-up log. Without the lock-step a correction must cross from the aiding thread
    /// within `apply_delay_s` of stream time, which is `apply_delay_s / speed` of wall time;
    /// the aiding thread takes records every `aiding_period_ms` of wall time, so a delay
    /// shorter than that period makes corrections late (the daemon then differs from the
    /// replay and `corrections_late` counts them).
    pub fn timing_warnings(&self) -> Vec<String> {
        if self.lockstep().is_some() {
            return Vec::new();
        }
        let speed = match &self.imu {
            ImuSourceConfig::Sim(c) if c.speed > 0.0 => c.speed,
            _ => 1.0,
        };
        let delay_wall_ms = self.built.cfg.apply_delay_s / speed * 1e3;
        let period_ms = self.daemon.aiding_period_ms;
        if delay_wall_ms <= period_ms {
            vec![format!(
                "filter.apply_delay_s = {} s of stream time is {delay_wall_ms:.2} ms of wall \
                 time at speed {speed}, not longer than daemon.aiding_period_ms = {period_ms} \
                 ms: corrections will arrive late (counted in corrections_late); raise \
                 apply_delay_s above {:.3} s or lower aiding_period_ms",
                self.built.cfg.apply_delay_s,
                period_ms * 1e-3 * speed * 2.0
            )]
        } else {
            Vec::new()
        }
    }

    /// A one-paragraph description for `--check-config` and the start-up log.
    pub fn summary(&self) -> String {
        let imu = match &self.imu {
            ImuSourceConfig::Sim(c) => format!(
                "sim ({}, speed {})",
                c.scenario
                    .as_ref()
                    .map_or("built-in drive15".to_owned(), |p| p.display().to_string()),
                c.speed
            ),
            ImuSourceConfig::Replay(c) => {
                format!("replay {} (speed {})", c.file.display(), c.speed)
            }
            ImuSourceConfig::Iceoryx2 { rate_hz, .. } => format!(
                "iceoryx2 {} at {rate_hz} Hz",
                self.ipc.service_name(crate::ipc::Topic::Imu)
            ),
        };
        let gnss = match &self.gnss {
            GnssSourceConfig::None => "none".to_owned(),
            GnssSourceConfig::Sim(_) => "sim".to_owned(),
            GnssSourceConfig::Replay(c) => format!(
                "replay {}{}",
                c.file
                    .as_ref()
                    .map_or("(no GNSS file)".to_owned(), |p| p.display().to_string()),
                if c.aid_files.is_empty() {
                    String::new()
                } else {
                    format!(" + {} aiding file(s)", c.aid_files.len())
                }
            ),
            GnssSourceConfig::Iceoryx2(_) => format!(
                "iceoryx2 {}",
                self.ipc.service_name(crate::ipc::Topic::Gnss)
            ),
            GnssSourceConfig::Nmea(c) => format!("nmea {}", c.device.display()),
        };
        format!(
            "IMU {imu}; GNSS {gnss}; filter {} states, {} mechanization; publishing every {} \
             sample(s) on {}; queues imu {} records {} corrections {}",
            self.built.states,
            format!("{:?}", self.nominal.mech).to_lowercase(),
            self.daemon.solution_every,
            self.ipc.service_name(crate::ipc::Topic::Solution),
            self.queues.imu,
            self.queues.records,
            self.queues.corrections,
        )
    }

    /// The keys that differ from `other` and need a restart to take effect (everything but
    /// `daemon.solution_every` and `daemon.log`).
    pub fn restart_needed(&self, other: &DaemonConfig) -> Vec<&'static str> {
        let mut keys = Vec::new();
        let a = DaemonSection {
            solution_every: 1,
            log: String::new(),
            ..self.daemon.clone()
        };
        let b = DaemonSection {
            solution_every: 1,
            log: String::new(),
            ..other.daemon.clone()
        };
        let checks: [(&'static str, bool); 8] = [
            ("daemon", a != b),
            ("queues", self.queues != other.queues),
            ("threads", self.threads != other.threads),
            ("ipc", self.ipc != other.ipc),
            ("imu", self.imu != other.imu),
            ("gnss", self.gnss != other.gnss),
            (
                "filter sections",
                self.filter_sections != other.filter_sections,
            ),
            ("nominal", self.nominal != other.nominal),
        ];
        for (k, differs) in checks {
            if differs {
                keys.push(k);
            }
        }
        keys
    }

    /// Paths the configuration refers to (scenario, replay files, NMEA device), for
    /// `--check-config` to check that they exist.
    pub fn paths(&self) -> Vec<(String, PathBuf)> {
        let mut v = Vec::new();
        match &self.imu {
            ImuSourceConfig::Sim(c) => {
                if let Some(p) = &c.scenario {
                    v.push(("imu.sim.scenario".into(), p.clone()));
                }
            }
            ImuSourceConfig::Replay(c) => v.push(("imu.replay.file".into(), c.file.clone())),
            ImuSourceConfig::Iceoryx2 { .. } => {}
        }
        match &self.gnss {
            GnssSourceConfig::Replay(c) => {
                if let Some(p) = &c.file {
                    v.push(("gnss.replay.file".into(), p.clone()));
                }
                for p in &c.aid_files {
                    v.push(("gnss.replay.aid_files".into(), p.clone()));
                }
            }
            GnssSourceConfig::Nmea(c) if c.device.as_os_str() != "-" => {
                v.push(("gnss.nmea.device".into(), c.device.clone()));
            }
            _ => {}
        }
        if let Some(p) = &self.ipc.iceoryx2_config {
            v.push(("ipc.iceoryx2_config".into(), p.clone()));
        }
        v
    }
}

/// Removes `imu.source` / `gnss.source` and returns it.
fn take_source(
    t: &mut toml::Table,
    path: &str,
    text: &str,
    file: &str,
) -> Result<Option<String>, ConfigFileError> {
    match t.remove("source") {
        None => Ok(None),
        Some(toml::Value::String(s)) => Ok(Some(s)),
        Some(v) => Err(ConfigFileError::at(
            text,
            file,
            &join(path, "source"),
            format!("must be a string, found {}", v.type_str()),
        )),
    }
}

/// An optional filter section.
fn opt_section<T: serde::de::DeserializeOwned>(
    root: &mut toml::Table,
    name: &str,
    text: &str,
    file: &str,
) -> Result<Option<T>, ConfigFileError> {
    match take_table(root, "", name, text, file)? {
        None => Ok(None),
        Some(t) => section(&t, name, text, file).map(Some),
    }
}

/// The filter builder's errors, located.
fn replay_error(text: &str, file: &str, e: ConfigError) -> ConfigFileError {
    match e {
        ConfigError::Invalid {
            key, value, reason, ..
        } => ConfigFileError::at(text, file, key, format!("{value}: {reason}")),
        ConfigError::Missing { key, .. } => ConfigFileError::at(text, file, key, "is required"),
        ConfigError::Imu { source, .. } => {
            let msg = source.to_string();
            let key = msg
                .split(|c: char| c == ':' || c.is_whitespace())
                .next()
                .map(|k| format!("imu.{k}"))
                .unwrap_or_else(|| "imu".into());
            ConfigFileError::at(text, file, &key, msg)
        }
        other => ConfigFileError::Key {
            file: file.to_owned(),
            line: None,
            key: "filter".into(),
            reason: other.to_string(),
        },
    }
}

#[cfg(test)]
mod tests;
