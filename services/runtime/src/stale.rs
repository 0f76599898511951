//! What killed processes leave of a pipeline that iceoryx2's own cleanup does not reach.
//!
//! iceoryx2 0.10 removes a dead node's resources once a listing shows it dead, and a service
//! with its last user. Both are made in steps, and a process killed between two steps (a driver
//! killed again the moment it was restarted, as fault tests do) leaves what no listing shows:
//! - a node is created as its details directory, then the three files of its monitor token, and
//!   listed by the token: a node without one, or with one still marked as starting, is never
//!   listed, so never cleaned. A dead node whose details a killed cleaner already removed is
//!   listed, but its cleanup then looks for its files under iceoryx2's default configuration
//!   instead of the pipeline's, and removes nothing.
//! - a service is created as its static configuration (written, then made read-only), then its
//!   dynamic configuration. A service whose creator died before the end "hangs in creation"
//!   for good: every later process that opens it fails (`HangsInCreation`), and the pipeline
//!   cannot start again on that prefix.
//!
//! [`remove`] takes away both, for `shmfusion up` after it swept the dead nodes the supported
//! way. It removes only what belongs to the pipeline (every file bears its file prefix) and what
//! no live process uses or is making: a node of a live process (the node id carries its pid) is
//! kept, and so is every service such a node has tagged (a node tags a service before it creates
//! or opens it). Node files are removed by hand because iceoryx2's node removal is
//! crate-private; a finished service goes through `Node::force_remove_service`.

use std::collections::{BTreeMap, HashSet};
use std::ffi::OsStr;
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};

use iceoryx2::config::Config as IoxConfig;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use iceoryx2::service::messaging_pattern::MessagingPattern;
use iceoryx2::service::static_config::messaging_pattern::MessagingPattern as StaticPattern;
use iceoryx2_bb_posix::process::Process;
use iceoryx2_bb_posix::unique_system_id::UniqueSystemId;

/// Removes the stale nodes, then the stale services, of the pipeline configured by `config`.
pub fn remove(config: &IoxConfig) {
    // Nothing is judged stale when the nodes cannot be listed.
    let alive: HashSet<u128> = match crate::bus::alive_node_views(config) {
        Ok(views) => views.iter().map(|view| view.id().value()).collect(),
        Err(e) => {
            tracing::debug!("{e}");
            return;
        }
    };
    let domain = Domain::of(config);
    let (live, stale): (Vec<_>, Vec<_>) = domain
        .nodes()
        .into_iter()
        .partition(|node| node.is_live(&alive));
    for node in stale {
        node.remove();
    }
    domain.remove_stale_services(config, &live);
}

/// What one node of the pipeline has in its domain's node directory.
struct NodeFiles {
    id: u128,
    /// Its details directory (named by the id) and the names of the files in it.
    directory: Option<(PathBuf, Vec<std::ffi::OsString>)>,
    /// The files of its monitor token, `<prefix><id>.<suffix>`, beside the directories.
    monitor: Vec<PathBuf>,
}

impl NodeFiles {
    fn new(id: u128) -> Self {
        Self {
            id,
            directory: None,
            monitor: Vec::new(),
        }
    }

    /// Whether the node is live: listed alive, or its process still runs (a node being
    /// created is not listed yet).
    fn is_live(&self, alive: &HashSet<u128>) -> bool {
        alive.contains(&self.id)
            || Process::from_pid(UniqueSystemId::from(self.id).pid()).is_alive()
    }

    fn remove(&self) {
        if let Some((dir, _)) = &self.directory {
            removed(std::fs::remove_dir_all(dir), dir);
        }
        for file in &self.monitor {
            removed(std::fs::remove_file(file), file);
        }
    }
}

/// Where a pipeline keeps its iceoryx2 files, and the names they bear.
struct Domain {
    node_dir: PathBuf,
    service_dir: PathBuf,
    prefix: Vec<u8>,
    service_tag_suffix: Vec<u8>,
    static_config_suffix: Vec<u8>,
}

impl Domain {
    fn of(config: &IoxConfig) -> Self {
        let path = |bytes: &[u8]| Path::new(OsStr::from_bytes(bytes)).to_path_buf();
        Self {
            node_dir: path(config.global.node_dir().as_bytes()),
            service_dir: path(config.global.service_dir().as_bytes()),
            prefix: config.global.prefix.as_bytes().to_vec(),
            service_tag_suffix: config.global.node.service_tag_suffix.as_bytes().to_vec(),
            static_config_suffix: config
                .global
                .service
                .static_config_storage_suffix
                .as_bytes()
                .to_vec(),
        }
    }

    /// `name` without the pipeline's prefix and `suffix`, when it has both.
    fn stem<'a>(&self, name: &'a OsStr, suffix: &[u8]) -> Option<&'a [u8]> {
        name.as_bytes()
            .strip_prefix(self.prefix.as_slice())?
            .strip_suffix(suffix)
    }

    /// The pipeline's nodes, from one reading of the node directory (shared by every pipeline
    /// of the user). A details directory holding a file of another prefix is not the
    /// pipeline's and is left out.
    fn nodes(&self) -> Vec<NodeFiles> {
        let Ok(entries) = std::fs::read_dir(&self.node_dir) else {
            return Vec::new();
        };
        let mut nodes = BTreeMap::<u128, NodeFiles>::new();
        for entry in entries.flatten() {
            let (name, path) = (entry.file_name(), entry.path());
            if path.is_dir() {
                let Some(id) = name.to_str().and_then(|n| n.parse::<u128>().ok()) else {
                    continue;
                };
                let Ok(files) = std::fs::read_dir(&path) else {
                    continue;
                };
                let files: Vec<_> = files.flatten().map(|file| file.file_name()).collect();
                if files.iter().all(|f| f.as_bytes().starts_with(&self.prefix)) {
                    nodes
                        .entry(id)
                        .or_insert_with(|| NodeFiles::new(id))
                        .directory = Some((path, files));
                }
            } else if let Some(rest) = name.as_bytes().strip_prefix(self.prefix.as_slice()) {
                let id = rest
                    .split(|&b| b == b'.')
                    .next()
                    .and_then(|id| std::str::from_utf8(id).ok()?.parse::<u128>().ok());
                if let Some(id) = id {
                    nodes
                        .entry(id)
                        .or_insert_with(|| NodeFiles::new(id))
                        .monitor
                        .push(path);
                }
            }
        }
        nodes.into_values().collect()
    }

    fn remove_stale_services(&self, config: &IoxConfig, live: &[NodeFiles]) {
        // The services a live node has tagged: it uses them, or is creating or opening them.
        let in_use: HashSet<&[u8]> = live
            .iter()
            .filter_map(|node| node.directory.as_ref())
            .flat_map(|(_, files)| files)
            .filter_map(|f| self.stem(f, &self.service_tag_suffix))
            .collect();
        let Ok(entries) = std::fs::read_dir(&self.service_dir) else {
            return;
        };
        let mut finished = HashSet::new();
        for entry in entries.flatten() {
            let name = entry.file_name();
            let Some(hash) = self.stem(&name, &self.static_config_suffix) else {
                continue;
            };
            if in_use.contains(hash) {
                continue;
            }
            let Ok(metadata) = entry.metadata() else {
                continue;
            };
            // iceoryx2 makes a static configuration read-only when it is written in full; one
            // still writable was being written when its creator died, before any other part
            // of the service existed.
            if metadata.permissions().mode() & 0o200 != 0 {
                removed(std::fs::remove_file(entry.path()), &entry.path());
            } else {
                finished.insert(hash.to_vec());
            }
        }
        if !finished.is_empty() {
            force_remove(config, &finished);
        }
    }
}

/// Removes the finished services with hashes `stale` (no live node uses them) with all their
/// parts, through iceoryx2.
fn force_remove(config: &IoxConfig, stale: &HashSet<Vec<u8>>) {
    let mut services = Vec::new();
    let listed = ipc::Service::list(config, |service| {
        let details = &service.static_details;
        let hash = details.service_hash().to_string();
        if stale.contains(hash.as_bytes()) {
            services.push((*details.name(), *details.messaging_pattern()));
        }
        CallbackProgression::Continue
    });
    if let Err(e) = listed {
        tracing::debug!("cannot list the services: {e:?}");
        return;
    }
    if services.is_empty() {
        return;
    }
    let node = match NodeBuilder::new()
        .config(config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
    {
        Ok(node) => node,
        Err(e) => {
            tracing::warn!("cannot create a node to remove stale services: {e:?}");
            return;
        }
    };
    for (name, pattern) in services {
        let pattern = match pattern {
            StaticPattern::PublishSubscribe(_) => MessagingPattern::PublishSubscribe,
            StaticPattern::Event(_) => MessagingPattern::Event,
            StaticPattern::RequestResponse(_) => MessagingPattern::RequestResponse,
            StaticPattern::Blackboard(_) => MessagingPattern::Blackboard,
            _ => continue,
        };
        // SAFETY: no live node has tagged the service, and every node tags a service before it
        // creates or opens it: no process uses it.
        match unsafe { node.force_remove_service(&name, pattern) } {
            Ok(_) => tracing::debug!("removed the stale service `{name}`"),
            Err(e) => tracing::warn!("cannot remove the stale service `{name}`: {e:?}"),
        }
    }
}

fn removed(result: std::io::Result<()>, path: &Path) {
    match result {
        Ok(()) => tracing::debug!("removed {}: left by a dead process", path.display()),
        Err(e) => tracing::warn!("cannot remove {}: {e}", path.display()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bus::{file_prefix, iceoryx_config};

    /// A node id of process `pid`: iceoryx2's `UniqueSystemId` (repr(C): seconds, nanoseconds,
    /// pid, counter) read as a little-endian u128.
    fn node_id(pid: u32, counter: u32) -> u128 {
        ((counter as u128) << 96) | ((pid as u128) << 64) | 7
    }

    fn dead_pid() -> u32 {
        let mut child = std::process::Command::new("true").spawn().unwrap();
        child.wait().unwrap();
        child.id()
    }

    #[test]
    fn what_dead_processes_of_the_pipeline_left_is_removed_and_nothing_else() {
        let prefix = format!("stale{}", std::process::id());
        let config = iceoryx_config(&prefix).unwrap();
        let domain = Domain::of(&config);
        std::fs::create_dir_all(&domain.service_dir).unwrap();
        let ours = file_prefix(&prefix);
        let write = |path: PathBuf, mode: u32| {
            std::fs::write(&path, b"x").unwrap();
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(mode)).unwrap();
            path
        };
        // A node: its details directory with a service tag, and monitor files beside it.
        let node = |id: u128, prefix: &str, tag: &str, monitor: &[&str]| {
            let dir = domain.node_dir.join(id.to_string());
            std::fs::create_dir_all(&dir).unwrap();
            let mut files = vec![
                dir.clone(),
                write(dir.join(format!("{prefix}node.details")), 0o600),
                write(dir.join(format!("{prefix}{tag}.service_tag")), 0o400),
            ];
            for suffix in monitor {
                files.push(write(
                    domain.node_dir.join(format!("{prefix}{id}.{suffix}")),
                    0o600,
                ));
            }
            files
        };
        let dead = node(
            node_id(dead_pid(), 1),
            &ours,
            "deadtag",
            &["node_monitor", "node_monitor_context"],
        );
        let live = node(
            node_id(std::process::id(), 2),
            &ours,
            "livetag",
            &["node_monitor_owner_lock"],
        );
        let foreign = node(node_id(dead_pid(), 3), "iox2_someone-else_u0_", "x", &[]);
        // Services being created when their creators died, one tagged by a live node.
        let hung = write(
            domain.service_dir.join(format!("{ours}deadtag.service")),
            0o600,
        );
        let in_use = write(
            domain.service_dir.join(format!("{ours}livetag.service")),
            0o600,
        );

        remove(&config);
        let left = |files: &[PathBuf]| files.iter().filter(|f| f.exists()).count();
        let (dead_left, live_left, foreign_left) = (left(&dead), left(&live), left(&foreign));
        let (hung_left, in_use_left) = (hung.exists(), in_use.exists());
        for path in dead
            .iter()
            .chain(&live)
            .chain(&foreign)
            .chain([&hung, &in_use])
        {
            let _ = std::fs::remove_dir_all(path).or_else(|_| std::fs::remove_file(path));
        }
        assert_eq!(
            dead_left, 0,
            "a dead process's node of this pipeline was kept"
        );
        assert_eq!(live_left, live.len(), "a live process's node was removed");
        assert_eq!(
            foreign_left,
            foreign.len(),
            "another pipeline's node was removed"
        );
        assert!(!hung_left, "a service whose creator died was kept");
        assert!(in_use_left, "a service a live node tagged was removed");
    }
}
