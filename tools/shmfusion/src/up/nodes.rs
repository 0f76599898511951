//! The nodes of a pipeline, as iceoryx2 lists them.

use iceoryx2::config::Config;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;

/// Names of the live nodes under `config`.
pub fn alive(config: &Config) -> anyhow::Result<Vec<String>> {
    let mut names = Vec::new();
    Node::<ipc::Service>::list(config, |state| {
        if let NodeState::Alive(view) = state {
            if let Some(details) = view.details() {
                names.push(details.name().as_str().to_string());
            }
        }
        CallbackProgression::Continue
    })
    .map_err(|e| anyhow::anyhow!("cannot list the iceoryx2 nodes: {e:?}"))?;
    Ok(names)
}

/// Removes what dead nodes of the pipeline left behind (a child that was killed).
pub fn remove_dead(config: &Config) {
    let _ = Node::<ipc::Service>::list(config, |state| {
        if let NodeState::Dead(view) = state {
            if let Err(e) =
                view.blocking_remove_stale_resources(std::time::Duration::from_millis(100))
            {
                tracing::warn!("cannot remove a dead node's resources: {e:?}");
            }
        }
        CallbackProgression::Continue
    });
}

/// Removes the pipeline's global management segment (a 16-byte node counter iceoryx2 keeps per
/// domain) once no node of the pipeline is left, so a stopped pipeline leaves no file behind.
/// The prefix makes the pipeline its own iceoryx2 domain; nothing outside it uses the segment.
pub fn remove_global_segment(config: &Config) {
    match alive(config) {
        Ok(nodes) if nodes.is_empty() => {
            // SAFETY: iceoryx2 requires that no process uses the domain any more; we checked
            // that no node of it is alive, and every child of this pipeline has exited.
            if let Err(e) =
                unsafe { iceoryx2::testing::remove_global_mgmt_segment::<ipc::Service>(config) }
            {
                tracing::warn!("cannot remove the global management segment: {e:?}");
            }
        }
        Ok(nodes) => tracing::warn!(?nodes, "nodes still alive; leaving the management segment"),
        Err(e) => tracing::warn!("{e:#}"),
    }
}
