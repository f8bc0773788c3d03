//! The iceoryx2 node of a navd process, created with an explicit configuration, after the
//! stale resources of dead nodes are removed.
//!
//! iceoryx2 0.10 API used here: `NodeBuilder::new().name(&NodeName).config(&Config)
//! .signal_handling_mode(SignalHandlingMode::Disabled).create::<ipc::Service>()`;
//! `Node::<ipc::Service>::list(&Config, |NodeState| ...)`, where `NodeState::Dead(view)` is a
//! crashed process's node and `view.try_remove_stale_resources()` removes what it left (its
//! ports in every service it had open, its shared memory and files).

use iceoryx2::config::Config;
use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::prelude::{
    CallbackProgression, Node, NodeBuilder, NodeName, ServiceName, SignalHandlingMode, ipc,
};

use super::error::IpcError;
use super::settings::{IpcSettings, Topic};

/// A dead node found at start-up.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeadNode {
    /// iceoryx2's node id (hex).
    pub id: String,
    /// Process id of the dead process, when its node details are readable.
    pub pid: Option<i32>,
    /// Its executable's file name, when known.
    pub executable: Option<String>,
    /// Its node name, when known.
    pub name: Option<String>,
}

impl std::fmt::Display for DeadNode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "node {}", self.id)?;
        if let Some(n) = &self.name {
            write!(f, " `{n}`")?;
        }
        if let Some(e) = &self.executable {
            write!(f, " of {e}")?;
        }
        if let Some(p) = self.pid {
            write!(f, " (pid {p})")?;
        }
        Ok(())
    }
}

/// What [`cleanup_dead_nodes`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CleanupReport {
    /// Dead nodes whose resources were removed.
    pub cleaned: Vec<DeadNode>,
    /// Dead nodes that could not be cleaned (another process is cleaning them, permissions,
    /// another iceoryx2 version), with iceoryx2's reason.
    pub failed: Vec<(DeadNode, String)>,
}

/// Removes the stale resources of every dead node of the iceoryx2 instance `config` describes,
/// logging each (info for a cleaned node, warn for one that could not be).
pub fn cleanup_dead_nodes(config: &Config) -> Result<CleanupReport, IpcError> {
    let mut report = CleanupReport::default();
    Node::<ipc::Service>::list(config, |state| {
        if let NodeState::Dead(view) = state {
            let details = view.details().as_ref();
            let dead = DeadNode {
                id: view.id().to_string(),
                pid: details.map(|d| d.process_id().value()),
                executable: details.map(|d| d.executable().as_str().to_owned()),
                name: details
                    .map(|d| d.name().as_str().to_owned())
                    .filter(|n| !n.is_empty()),
            };
            match view.try_remove_stale_resources() {
                Ok(()) => {
                    tracing::info!("iceoryx2: removed the stale resources of dead {dead}");
                    report.cleaned.push(dead);
                }
                Err(e) => {
                    tracing::warn!("iceoryx2: cannot clean up dead {dead}: {e:?}");
                    report.failed.push((dead, format!("{e:?}")));
                }
            }
        }
        CallbackProgression::Continue
    })
    .map_err(IpcError::NodeList)?;
    Ok(report)
}

/// The iceoryx2 node of a navd process (or thread: iceoryx2 ports are not `Send`, so a thread
/// that publishes or subscribes creates its ports, and usually its node, itself).
///
/// Signal handling is disabled in the node (navd installs its own SIGINT/SIGTERM handlers).
#[derive(Debug)]
pub struct NavdNode {
    node: Node<ipc::Service>,
    settings: IpcSettings,
}

impl NavdNode {
    /// Validates `settings`, loads the iceoryx2 configuration they name (or the built-in
    /// defaults), removes dead nodes' resources if `settings.cleanup_dead_nodes`, and creates
    /// a node called `name`.
    pub fn new(settings: &IpcSettings, name: &str) -> Result<Self, IpcError> {
        settings.validate().map_err(|message| IpcError::Settings {
            file: "[ipc] settings".to_owned(),
            message,
        })?;
        let config = settings.iceoryx2_config()?;
        if settings.cleanup_dead_nodes {
            cleanup_dead_nodes(&config)?;
        }
        let node_name = NodeName::new(name).map_err(|e| IpcError::InvalidName {
            what: "node name",
            name: name.to_owned(),
            reason: format!("{e:?}"),
        })?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|source| IpcError::Node {
                name: name.to_owned(),
                source,
            })?;
        tracing::debug!(
            "iceoryx2 node `{name}` created (services under `{}/`)",
            settings.prefix
        );
        Ok(Self {
            node,
            settings: settings.clone(),
        })
    }

    /// The iceoryx2 node, for what this module does not wrap (e.g. `service_builder`).
    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    /// The settings the node was created with.
    pub fn settings(&self) -> &IpcSettings {
        &self.settings
    }

    /// The iceoryx2 service name of `topic`.
    pub fn service_name(&self, topic: Topic) -> Result<(String, ServiceName), IpcError> {
        let name = self.settings.service_name(topic);
        let sn = ServiceName::new(&name).map_err(|e| IpcError::InvalidName {
            what: "service name",
            name: name.clone(),
            reason: format!("{e:?}"),
        })?;
        Ok((name, sn))
    }
}
