//! The Zenoh session: its configuration from the bridge's settings.

use shmfusion_config::{BridgeSettings, ZenohMode};
use zenoh::Wait;

/// Reconnection to a configured peer after its link dropped (a restarted bridge): first try
/// after this, then doubling up to [`RETRY_MAX_MS`]. (Zenoh's defaults, 1 s to 4 s, would keep
/// a restarted peer's channels stale for seconds.)
const RETRY_INIT_MS: u64 = 200;
const RETRY_MAX_MS: u64 = 1000;

/// The Zenoh configuration of `settings`: the `zenoh_config` file when given (TLS, access
/// control, anything else Zenoh has), then `mode`, `listen` and `connect` over it (always: the
/// file's endpoints are replaced by the bridge's). Multicast
/// scouting is off unless that file turns it on: a bridge talks to the endpoints it is given,
/// it does not announce itself on the network.
pub fn config(settings: &BridgeSettings) -> anyhow::Result<zenoh::Config> {
    let mut config = match &settings.zenoh_config {
        Some(path) => zenoh::Config::from_file(path).map_err(|e| {
            anyhow::anyhow!("{}: not a usable Zenoh configuration: {e}", path.display())
        })?,
        None => {
            let mut config = zenoh::Config::default();
            insert(&mut config, "scouting/multicast/enabled", "false")?;
            insert(
                &mut config,
                "connect/retry",
                &format!(
                    "{{ period_init_ms: {RETRY_INIT_MS}, period_max_ms: {RETRY_MAX_MS}, period_increase_factor: 2 }}"
                ),
            )?;
            config
        }
    };
    let mode = match settings.mode {
        ZenohMode::Peer => "peer",
        ZenohMode::Client => "client",
    };
    insert(&mut config, "mode", &format!("\"{mode}\""))?;
    // Always the bridge's own endpoints, the file's are replaced: so the default stays
    // "localhost only" whatever the file holds (Zenoh's own default listens on every interface).
    insert(
        &mut config,
        "listen/endpoints",
        &json_list(&settings.listen_endpoints()),
    )?;
    insert(
        &mut config,
        "connect/endpoints",
        &json_list(&settings.connect),
    )?;
    Ok(config)
}

fn insert(config: &mut zenoh::Config, key: &str, value: &str) -> anyhow::Result<()> {
    config
        .insert_json5(key, value)
        .map_err(|e| anyhow::anyhow!("Zenoh configuration {key} = {value}: {e}"))
}

fn json_list(items: &[String]) -> String {
    serde_json::to_string(items).unwrap_or_else(|_| "[]".to_string())
}

/// Opens the session (listening and connecting happen in the background, so a peer that is
/// not there yet is tried again, and again after its link drops).
pub fn open(settings: &BridgeSettings) -> anyhow::Result<zenoh::Session> {
    let config = config(settings)?;
    zenoh::open(config).wait().map_err(|e| {
        anyhow::anyhow!(
            "cannot open the Zenoh session (listen {:?}, connect {:?}): {e}",
            settings.listen_endpoints(),
            settings.connect
        )
    })
}
