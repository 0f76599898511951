//! The nodes of a pipeline, as iceoryx2 lists them.

use iceoryx2::config::Config;
use iceoryx2::prelude::*;

/// Names of the live nodes under `config`.
pub fn alive(config: &Config) -> anyhow::Result<Vec<String>> {
    Ok(shmfusion_runtime::bus::alive_nodes(config)?)
}

/// Removes what dead nodes of the pipeline left behind (a child that was killed). A node whose
/// process was killed a moment ago may still be listed half-gone: the listing is repeated
/// (a few times, 50 ms apart) until it shows no dead node. What iceoryx2's cleanup does not
/// reach (a child killed while it was creating its node or a service) is removed after it.
pub fn remove_dead(config: &Config) {
    sweep_dead(config);
    shmfusion_runtime::stale::remove(config);
}

fn sweep_dead(config: &Config) {
    for _ in 0..5 {
        let mut found = false;
        let _ = Node::<ipc::Service>::list(config, |state| {
            if let NodeState::Dead(view) = state {
                found = true;
                if let Err(e) =
                    view.blocking_remove_stale_resources(std::time::Duration::from_secs(1))
                {
                    tracing::warn!("cannot remove a dead node's resources: {e:?}");
                }
            }
            CallbackProgression::Continue
        });
        if !found {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}
