//! Which publishers' nodes are alive, as iceoryx2 sees them (not only whether they are silent).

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
/// Dead nodes are reported here and their stale resources removed, so that the services stay
/// usable for a restarted process.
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
                    let name = details.name().as_str().to_string();
                    // A live node of the same name (the restarted process) wins.
                    nodes.entry(name.clone()).or_insert(NodeLiveness::Dead);
                    tracing::warn!(node = %name, "dead node found; removing its stale resources");
                }
                if let Err(e) =
                    view.blocking_remove_stale_resources(std::time::Duration::from_millis(100))
                {
                    tracing::warn!("cannot remove a dead node's resources: {e:?}");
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
