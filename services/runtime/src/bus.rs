//! The iceoryx2 side of a shmfusion process: one node, and the services it opens.
//!
//! Every channel is a publish-subscribe service for the samples plus an event service of the same
//! name that wakes subscribers up, so that no process has to poll. All of them live under one
//! iceoryx2 configuration whose file prefix is derived from the pipeline prefix and the user:
//! two pipelines with different prefixes, or of different users, share no file and cannot see
//! each other's nodes or services. The static files (service and node details) are in a
//! directory of the user's own ([`iceoryx_root`], 0700), not in iceoryx2's shared
//! `/tmp/iceoryx2`, so one user's pipeline never locks another user out of theirs; and a file of
//! the domain that belongs to someone else is refused at once, naming it and its owner.

use iceoryx2::config::Config as IoxConfig;
use iceoryx2::node::NodeView;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::event::EventOpenOrCreateError;
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
use shm_types::{service_name, Channel, Payload, LAYOUT_VERSION};

/// How many samples a subscriber queues before the oldest is overwritten. At the default rates
/// this is more than a second of IMU data, so a subscriber that wakes up late loses nothing.
pub const SUBSCRIBER_BUFFER: usize = 512;
/// Publishers one service accepts: the driver plus room for fault-injection publishers.
pub const MAX_PUBLISHERS: usize = 4;
/// Subscribers one service accepts.
pub const MAX_SUBSCRIBERS: usize = 16;
/// Nodes (processes) that may open one service.
pub const MAX_NODES: usize = 24;

/// Why a port could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum BusError {
    #[error("prefix `{0}` cannot name iceoryx2 files (letters, digits, '_' and '-' only)")]
    BadPrefix(String),
    #[error("cannot create the iceoryx2 node `{name}`: {reason}")]
    Node { name: String, reason: String },
    #[error(
        "service `{found}` was created with payload layout v{found_version}, but this process \
         was built with layout v{ours}: rebuild every shmfusion process from the same source"
    )]
    LayoutMismatch {
        found: String,
        found_version: u32,
        ours: u32,
    },
    #[error(
        "service `{service}` holds a different payload type than this build's `{type_name}` \
         (the layout changed without a version bump?): {reason}"
    )]
    IncompatibleType {
        service: String,
        type_name: &'static str,
        reason: String,
    },
    #[error(
        "service `{service}` already exists with queues that overwrite their oldest sample (a \
         subscriber created it first), so it cannot be made lossless"
    )]
    Overwriting { service: String },
    #[error("cannot open service `{service}`: {reason}")]
    Service { service: String, reason: String },
    #[error("cannot create a port on `{service}`: {reason}")]
    Port { service: String, reason: String },
    #[error("`{service}`: {reason}")]
    Io { service: String, reason: String },
    #[error(
        "{path}: this pipeline's {what} belongs to user {owner}, not to this one; it was made by \
         someone else (remove it, or choose another --prefix)"
    )]
    Foreign {
        path: String,
        owner: u32,
        what: String,
    },
}

/// The iceoryx2 file prefix of a pipeline prefix, for this user. Every shared-memory and static
/// file of the pipeline starts with it, which is what lets tests check that nothing was left
/// behind.
pub fn file_prefix(prefix: &str) -> String {
    file_prefix_of(prefix, current_uid())
}

/// [`file_prefix`] of user `uid`: the user is part of every name, so two users' pipelines of
/// one prefix never meet in `/dev/shm`.
pub fn file_prefix_of(prefix: &str, uid: u32) -> String {
    format!("iox2_{prefix}_u{uid}_")
}

fn current_uid() -> u32 {
    // SAFETY: getuid cannot fail.
    unsafe { libc::getuid() }
}

/// The directory of this user's run-time state files (`shmfusion up` keeps one per prefix
/// there): `$XDG_RUNTIME_DIR/shmfusion`, or `/tmp/shmfusion-{uid}` where there is none.
pub fn state_dir() -> std::path::PathBuf {
    match std::env::var_os("XDG_RUNTIME_DIR").filter(|d| !d.is_empty()) {
        Some(dir) => std::path::PathBuf::from(dir).join("shmfusion"),
        None => std::path::PathBuf::from(format!("/tmp/shmfusion-{}", current_uid())),
    }
}

/// The directory of this user's iceoryx2 static files: `{state_dir}/iceoryx2/`.
pub fn iceoryx_root() -> std::path::PathBuf {
    state_dir().join("iceoryx2")
}

/// The iceoryx2 configuration of pipeline `prefix`, for this user. Its root directory is
/// created here, 0700, before iceoryx2 can create it with its own (group-readable) mode: every
/// use of the bus, a node listing included, comes through here.
pub fn iceoryx_config(prefix: &str) -> Result<IoxConfig, BusError> {
    iceoryx_config_of(prefix, current_uid(), &private_root()?)
}

/// [`iceoryx_root`], created 0700 (with its parent) if missing.
fn private_root() -> Result<std::path::PathBuf, BusError> {
    use std::os::unix::fs::DirBuilderExt;
    let root = iceoryx_root();
    std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(&root)
        .map_err(|e| BusError::Io {
            service: "(all)".to_string(),
            reason: format!("{}: cannot create: {e}", root.display()),
        })?;
    Ok(root)
}

/// The iceoryx2 configuration of pipeline `prefix` of user `uid`, whose static files are under
/// `root` (for a test that plays another user trying this user's pipeline).
pub fn iceoryx_config_of(
    prefix: &str,
    uid: u32,
    root: &std::path::Path,
) -> Result<IoxConfig, BusError> {
    let mut config = IoxConfig::default();
    config.global.prefix = FileName::new(file_prefix_of(prefix, uid).as_bytes())
        .map_err(|_| BusError::BadPrefix(prefix.to_string()))?;
    // iceoryx2 joins its directories onto the root: it must end with a separator.
    let root = format!("{}/", root.display());
    let root = iceoryx2::prelude::Path::new(root.as_bytes()).map_err(|_| BusError::Io {
        service: "(all)".to_string(),
        reason: format!("{root}: not a path iceoryx2 takes"),
    })?;
    config.global.set_root_path(&root);
    Ok(config)
}

/// Makes sure the domain of pipeline `prefix` is this user's alone before a node joins it: its
/// root directory exists, is ours and private (created 0700 if missing), and no shared-memory
/// file of its name belongs to anybody else (another user who created one first would own the
/// domain's node counter, or its samples).
pub fn check_domain_is_ours(prefix: &str) -> Result<(), BusError> {
    use std::os::unix::fs::MetadataExt;
    let uid = current_uid();
    let foreign = |path: &std::path::Path, owner: u32, what: &str| BusError::Foreign {
        path: path.display().to_string(),
        owner,
        what: what.to_string(),
    };
    let root = private_root()?;
    // The directory and the one it is in (`/tmp/shmfusion-{uid}` may be anybody's to create).
    for dir in [root.parent(), Some(root.as_path())].into_iter().flatten() {
        let meta = std::fs::metadata(dir).map_err(|e| BusError::Io {
            service: "(all)".to_string(),
            reason: format!("{}: {e}", dir.display()),
        })?;
        if meta.uid() != uid {
            return Err(foreign(dir, meta.uid(), "directory"));
        }
        if meta.mode() & 0o077 != 0 {
            return Err(BusError::Io {
                service: "(all)".to_string(),
                reason: format!(
                    "{}: mode {:o} lets other users in; make it 0700 (chmod 700)",
                    dir.display(),
                    meta.mode() & 0o777
                ),
            });
        }
    }
    let start = file_prefix(prefix);
    if let Ok(entries) = std::fs::read_dir("/dev/shm") {
        for entry in entries.flatten() {
            if !entry.file_name().to_string_lossy().starts_with(&start) {
                continue;
            }
            if let Ok(meta) = entry.metadata() {
                if meta.uid() != uid {
                    return Err(foreign(&entry.path(), meta.uid(), "shared-memory file"));
                }
            }
        }
    }
    Ok(())
}

/// A stable 32-bit id of a process name (FNV-1a), for [`shm_types::Header::source_id`].
pub fn source_id(process: &str) -> u32 {
    process.bytes().fold(0x811c_9dc5u32, |h, b| {
        (h ^ b as u32).wrapping_mul(0x0100_0193)
    })
}

/// The live nodes of the pipeline configured by `config`, as iceoryx2 lists them.
pub fn alive_node_views(
    config: &IoxConfig,
) -> Result<Vec<iceoryx2::node::AliveNodeView<ipc::Service>>, BusError> {
    let mut alive = Vec::new();
    Node::<ipc::Service>::list(config, |state| {
        if let NodeState::Alive(view) = state {
            alive.push(view);
        }
        CallbackProgression::Continue
    })
    .map_err(|e| BusError::Node {
        name: "(all)".to_string(),
        reason: format!("cannot list the nodes: {e:?}"),
    })?;
    Ok(alive)
}

/// Names of the live nodes of the pipeline configured by `config`.
pub fn alive_nodes(config: &IoxConfig) -> Result<Vec<String>, BusError> {
    Ok(alive_node_views(config)?
        .iter()
        .filter_map(|view| Some(view.details().as_ref()?.name().as_str().to_string()))
        .collect())
}

/// Removes the pipeline's global management segment (a 16-byte node counter iceoryx2 keeps per
/// domain) when no node of the pipeline is alive. The pipeline prefix makes the pipeline its
/// own iceoryx2 domain, so nothing outside it uses the segment; a process that starts at this
/// very moment creates a fresh one.
///
/// Why a function of `iceoryx2::testing`: iceoryx2 0.10 creates the segment without ownership
/// (it outlives every node on purpose, as a domain-wide counter) and offers no other way to
/// remove it; `GlobalManagementSegment::remove` is crate-private and exposed only there. Its
/// one condition, that no process uses the domain, is what the listing below checks. Without
/// it every pipeline would leave a file in `/dev/shm`.
pub fn remove_unused_domain_segment(config: &IoxConfig) {
    match alive_nodes(config) {
        Ok(nodes) if nodes.is_empty() => {
            // SAFETY: iceoryx2 requires that no process uses the domain any more: no node of
            // it is alive.
            if let Err(e) =
                unsafe { iceoryx2::testing::remove_global_mgmt_segment::<ipc::Service>(config) }
            {
                tracing::debug!("cannot remove the domain's management segment: {e:?}");
            }
        }
        Ok(_) => {}
        Err(e) => tracing::debug!("{e}"),
    }
}

/// What a new publish-subscribe service does when a subscriber's queue is full.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delivery {
    /// Overwrite the oldest queued sample (the default: a slow subscriber never stalls a
    /// driver); an existing service is opened as it was created.
    AsCreated,
    /// Keep every sample: a publisher with backpressure waits for the subscriber. For replay.
    Lossless,
}

/// Takes group and other access away from the pipeline's global management segment.
///
/// iceoryx2 0.10 creates every resource of a service owner-only (0600, static files 0400), but
/// it creates this one segment (a node counter per domain, `…global_mgmt` in /dev/shm) with
/// `enable_global_access(true)`, mode 0666, so that users of a shared domain could all count
/// nodes. A shmfusion prefix is a domain of its own, used by one user, so the segment is made
/// 0600 as soon as a node of the pipeline exists. (The window between its creation and this is
/// a few microseconds; a process of another user that opened it in that window could only
/// change the node counter.)
pub fn restrict_domain_segment(prefix: &str) {
    use std::os::unix::fs::PermissionsExt;
    let start = file_prefix(prefix);
    let Ok(entries) = std::fs::read_dir("/dev/shm") else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let name = name.to_string_lossy();
        if !(name.starts_with(&start) && name.ends_with(".global_mgmt")) {
            continue;
        }
        let Ok(metadata) = entry.metadata() else {
            continue;
        };
        // Only the owner may change the mode; another user's pipeline of the same prefix (it
        // cannot be ours) is left alone.
        if metadata.permissions().mode() & 0o077 != 0 {
            if let Err(e) =
                std::fs::set_permissions(entry.path(), std::fs::Permissions::from_mode(0o600))
            {
                tracing::debug!("{}: cannot make it private: {e}", entry.path().display());
            }
        }
    }
}

/// One process's connection to the pipeline.
pub struct Bus {
    node: Node<ipc::Service>,
    config: IoxConfig,
    prefix: String,
    process: String,
}

impl Bus {
    /// Creates the node of `process` in pipeline `prefix`. The node carries the process name,
    /// which is how the health monitor finds out whether a publisher is alive.
    pub fn open(prefix: &str, process: &str) -> Result<Self, BusError> {
        check_domain_is_ours(prefix)?;
        Self::open_in(iceoryx_config(prefix)?, prefix, process)
    }

    /// [`Bus::open`] in the iceoryx2 domain `config`, without the checks that it is this
    /// user's: for a test that plays another user trying to join.
    pub fn open_in(config: IoxConfig, prefix: &str, process: &str) -> Result<Self, BusError> {
        let node_error = |reason: String| BusError::Node {
            name: process.to_string(),
            reason,
        };
        let name = NodeName::new(process).map_err(|e| node_error(format!("{e:?}")))?;
        let node = NodeBuilder::new()
            .name(&name)
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| node_error(format!("{e:?}")))?;
        restrict_domain_segment(prefix);
        Ok(Self {
            node,
            config,
            prefix: prefix.to_string(),
            process: process.to_string(),
        })
    }

    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    pub fn config(&self) -> &IoxConfig {
        &self.config
    }

    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// Leaves the pipeline: drops the node, and when it was the pipeline's last one, removes
    /// the domain's management segment so that a stopped pipeline leaves no file behind.
    pub fn close(self) {
        let config = self.config.clone();
        drop(self.node);
        remove_unused_domain_segment(&config);
    }

    /// The name of this process.
    pub fn process(&self) -> &str {
        &self.process
    }

    /// The service name of `channel` as published by process `owner`, in this build's layout.
    pub fn service_name(&self, channel: Channel, owner: &str) -> String {
        service_name(&self.prefix, LAYOUT_VERSION, channel, owner)
    }

    /// Opens (or creates) the sample service and the wake-up event service of `T` published by
    /// `owner`, after checking that no service of that channel exists with another layout.
    pub(crate) fn open_channel<T: Payload>(
        &self,
        owner: &str,
    ) -> Result<ChannelServices<T>, BusError> {
        self.open_channel_with(owner, Delivery::AsCreated)
    }

    /// [`Bus::open_channel`] with the delivery behaviour `delivery` for a new service.
    pub(crate) fn open_channel_with<T: Payload>(
        &self,
        owner: &str,
        delivery: Delivery,
    ) -> Result<ChannelServices<T>, BusError> {
        let name = service_name(&self.prefix, T::LAYOUT, T::CHANNEL, owner);
        self.check_layout(T::CHANNEL, owner, T::LAYOUT)?;
        let service_error = |reason: String| BusError::Service {
            service: name.clone(),
            reason,
        };
        let iox_name = ServiceName::new(&name).map_err(|e| service_error(format!("{e:?}")))?;
        let builder = self
            .node
            .service_builder(&iox_name)
            .publish_subscribe::<T>();
        // Without an explicit setting, a new service overwrites (the iceoryx2 default) and an
        // existing one is taken as it was created, so a lossless replay's service can be opened.
        let builder = match delivery {
            Delivery::AsCreated => builder,
            Delivery::Lossless => builder.enable_safe_overflow(false),
        };
        let samples = builder
            .history_size(1)
            .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
            .subscriber_max_borrowed_samples(4)
            .max_publishers(MAX_PUBLISHERS)
            .max_subscribers(MAX_SUBSCRIBERS)
            .max_nodes(MAX_NODES)
            .open_or_create()
            .map_err(|e| match e {
                PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                    open @ PublishSubscribeOpenError::IncompatibleTypes,
                ) => BusError::IncompatibleType {
                    service: name.clone(),
                    // SAFETY: type_name returns the name given by the derive attribute.
                    type_name: unsafe { <T as ZeroCopySend>::type_name() },
                    reason: format!("{open:?}"),
                },
                PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                    PublishSubscribeOpenError::IncompatibleOverflowBehavior,
                ) => BusError::Overwriting {
                    service: name.clone(),
                },
                other => service_error(format!("{other:?}")),
            })?;
        let events = self
            .node
            .service_builder(&iox_name)
            .event()
            .max_notifiers(MAX_PUBLISHERS)
            .max_listeners(MAX_SUBSCRIBERS)
            .max_nodes(MAX_NODES)
            .open_or_create()
            .map_err(|e: EventOpenOrCreateError| service_error(format!("{e:?}")))?;
        Ok(ChannelServices {
            name,
            samples,
            events,
        })
    }

    /// Refuses to go on when a service of the same channel and owner exists under another
    /// layout version: that process and this one would never exchange a sample, and silence is
    /// the worst way to find out.
    fn check_layout(&self, channel: Channel, owner: &str, ours: u32) -> Result<(), BusError> {
        let version_marker = format!("{}/v", self.prefix);
        let suffix = format!("/{}/{owner}", channel.name());
        let mut mismatch = None;
        ipc::Service::list(&self.config, |service| {
            let name = service.static_details.name().as_str();
            if let Some(rest) = name.strip_prefix(&version_marker) {
                if let Some(version) = rest.strip_suffix(&suffix) {
                    if let Ok(found_version) = version.parse::<u32>() {
                        if found_version != ours {
                            mismatch = Some(BusError::LayoutMismatch {
                                found: name.to_string(),
                                found_version,
                                ours,
                            });
                            return CallbackProgression::Stop;
                        }
                    }
                }
            }
            CallbackProgression::Continue
        })
        .map_err(|e| BusError::Service {
            service: format!("{}/*{suffix}", self.prefix),
            reason: format!("cannot list services: {e:?}"),
        })?;
        match mismatch {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// A listener on the wake-up events of `T` published by `owner`, for a [`crate::Inbox`].
    pub(crate) fn listener(
        &self,
        channel: &ChannelServices<impl Payload>,
    ) -> Result<Listener<ipc::Service>, BusError> {
        channel
            .events
            .listener_builder()
            .create()
            .map_err(|e| BusError::Port {
                service: channel.name.clone(),
                reason: format!("{e:?}"),
            })
    }

    pub(crate) fn notifier(
        &self,
        channel: &ChannelServices<impl Payload>,
    ) -> Result<Notifier<ipc::Service>, BusError> {
        channel
            .events
            .notifier_builder()
            .create()
            .map_err(|e| BusError::Port {
                service: channel.name.clone(),
                reason: format!("{e:?}"),
            })
    }
}

/// The two services of one channel.
pub(crate) struct ChannelServices<T: Payload> {
    pub(crate) name: String,
    pub(crate) samples: PubSubFactory<ipc::Service, T, ()>,
    pub(crate) events: iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn source_ids_are_stable_and_distinct() {
        assert_eq!(source_id("imu"), source_id("imu"));
        assert_ne!(source_id("imu"), source_id("magnetometer"));
        // FNV-1a of the empty string is its offset basis.
        assert_eq!(source_id(""), 0x811c_9dc5);
    }

    #[test]
    fn the_file_prefix_is_derived_from_the_pipeline_prefix() {
        assert_eq!(file_prefix_of("sf-test_1", 1000), "iox2_sf-test_1_u1000_");
        assert!(file_prefix("sf-test_1").starts_with("iox2_sf-test_1_u"));
        assert!(iceoryx_config("sf-test_1").is_ok());
        assert!(matches!(iceoryx_config("a/b"), Err(BusError::BadPrefix(_))));
    }
}
