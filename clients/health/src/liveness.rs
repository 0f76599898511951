//! Which publishers' nodes are alive, as iceoryx2 sees them (not only whether they are silent),
//! and the clean-up after dead ones.

use std::collections::HashMap;

use iceoryx2::config::Config;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;

/// What iceoryx2 says about a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeLiveness {
    Alive,
    /// Its process died without cleaning up.
    Dead,
}

/// The state of every node of the pipeline by node name, or `None` when the listing failed.
/// Only looks: removing a dead node's resources takes tens of milliseconds, so the monitor
/// first publishes what it saw and then calls [`remove_dead`].
pub fn alive_nodes(config: &Config) -> Option<HashMap<String, NodeLiveness>> {
    let mut nodes = HashMap::new();
    let listed = Node::<ipc::Service>::list(config, |state| {
        match state {
            NodeState::Alive(view) => {
                if let Some(details) = view.details() {
                    nodes.insert(details.name().as_str().to_string(), NodeLiveness::Alive);
                }
            }
            NodeState::Dead(view) => {
                if let Some(details) = view.details() {
                    // A live node of the same name (the restarted process) wins.
                    nodes
                        .entry(details.name().as_str().to_string())
                        .or_insert(NodeLiveness::Dead);
                }
            }
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => {}
        }
        CallbackProgression::Continue
    });
    match listed {
        Ok(()) => Some(nodes),
        Err(e) => {
            tracing::warn!("cannot list the nodes: {e:?}");
            None
        }
    }
}

/// Removes the stale resources of every dead node (its ports and its connections), so that the
/// services stay usable: a restarted process takes a free publisher slot, and subscribers stop
/// waiting for a publisher that is gone.
pub fn remove_dead(config: &Config) {
    let _ = Node::<ipc::Service>::list(config, |state| {
        if let NodeState::Dead(view) = state {
            let name = view
                .details()
                .as_ref()
                .map(|d| d.name().as_str().to_string());
            tracing::warn!(node = ?name, "dead node; removing its stale resources");
            if let Err(e) =
                view.blocking_remove_stale_resources(std::time::Duration::from_millis(100))
            {
                tracing::warn!("cannot remove a dead node's resources: {e:?}");
            }
        }
        CallbackProgression::Continue
    });
}
