//! The network bridge: this pipeline's channels out over Zenoh, another pipeline's in.
//!
//! Export subscribes to the local channels its patterns name and publishes every sample on
//! `shmfusion/{prefix}/{channel}/{owner}` (bincode by default, or the MCAP log's JSON; the
//! Zenoh encoding names the payload type with its layout version, [`wire`]). Import subscribes
//! to another prefix's keys and republishes each sample on the local service of the same
//! `{channel}/{owner}`, header untouched. The imported channels are part of this pipeline's
//! configuration (resolved against the remote pipeline's), so the logger records them and the
//! health monitor watches them; both judge their age by when they arrived, since their header
//! times are the other host's clock (README, "Two machines").
//!
//! Both directions run beside the pipeline, never in its way: bounded queues each way, drops
//! counted, and garbage from the network refused and counted ([`stats`]).

pub mod export;
pub mod import;
pub mod session;
pub mod stats;
pub mod wire;

use std::sync::Arc;

use shmfusion_config::channels::published_channels;
use shmfusion_config::{BridgeSettings, Config, Role};
use shmfusion_runtime::clock::monotonic_ns;
use shmfusion_runtime::{Bus, Inbox, Shutdown, WaitParts};

use stats::Stats;

/// How often drops and refusals are logged, when there were new ones.
const REPORT_PERIOD_NS: u64 = 5_000_000_000;

/// One bridge to run.
pub struct Bridge<'a> {
    /// This process's node; the import side opens a node of the same name of its own.
    pub bus: &'a Bus,
    /// The local pipeline: what may be exported, and (for a configured bridge) what it imports.
    pub config: &'a Config,
    pub settings: &'a BridgeSettings,
    pub shutdown: Shutdown,
    /// `CLOCK_MONOTONIC` time to stop at (`--duration`).
    pub stop_at_ns: Option<u64>,
}

/// Runs `bridge` until shutdown or its stop time; `ready` is called once everything is
/// subscribed and declared, right before the loop. Returns the counts ([`Stats::json`]).
pub fn run(bridge: Bridge<'_>, ready: impl FnOnce()) -> anyhow::Result<serde_json::Value> {
    let Bridge {
        bus,
        config,
        settings,
        shutdown,
        stop_at_ns,
    } = bridge;
    let prefix = bus.prefix().to_string();
    let process = bus.process().to_string();
    if let Some(own) = settings.imported.iter().find(|i| i.remote_prefix == prefix) {
        anyhow::bail!(
            "import of `{}/{}`: that is this pipeline's own prefix (a bridge would republish its own samples)",
            own.remote_prefix,
            own.path()
        );
    }
    let session = session::open(settings)?;
    let stats = Arc::new(Stats::default());
    let exporter = export::Export::start(bus, &session, config, settings, Arc::clone(&stats))?;
    let imported = imported_channels(config, &process, settings);
    let mut importer = if imported.is_empty() {
        None
    } else {
        Some(import::Import::start(
            &prefix,
            &process,
            imported,
            &session,
            settings,
            Arc::clone(&stats),
        )?)
    };
    let wait_parts = WaitParts::new()?;
    let inbox = Inbox::new(&wait_parts, &shutdown)?;
    let mut guards = Vec::new();
    for s in &exporter.subscribers {
        if let Some(listener) = s.listener() {
            guards.push(inbox.watch(listener)?);
        }
    }
    tracing::info!(
        zenoh_id = %session.zid(),
        listen = ?settings.listen_endpoints(),
        connect = ?settings.connect,
        exported = exporter.subscribers.len(),
        imported = settings.imported.len(),
        "bridge up"
    );
    ready();
    let mut next_report = monotonic_ns() + REPORT_PERIOD_NS;
    let mut trouble_reported = 0;
    let mut result = Ok(());
    while !shutdown.requested() {
        let now = monotonic_ns();
        if stop_at_ns.is_some_and(|s| now >= s) {
            break;
        }
        let deadline = stop_at_ns.map_or(next_report, |s| s.min(next_report));
        if let Err(e) = inbox.wait_until(deadline) {
            result = Err(e);
            break;
        }
        if let Err(e) = exporter.drain() {
            result = Err(e);
            break;
        }
        if let Some(importer) = &mut importer {
            if let Err(e) = importer.check() {
                result = Err(e);
                break;
            }
        }
        if monotonic_ns() >= next_report {
            next_report += REPORT_PERIOD_NS;
            let trouble = stats.trouble();
            if trouble > trouble_reported {
                trouble_reported = trouble;
                tracing::warn!(counts = %stats.json(&process, exporter.gaps()), "bridge drops and refusals");
            }
        }
    }
    drop(guards);
    if let Some(importer) = importer {
        let stopped = importer.stop();
        if result.is_ok() {
            result = stopped;
        }
    }
    let counts = stats.json(&process, exporter.gaps());
    drop(exporter);
    if let Err(e) = zenoh::Wait::wait(session.close()) {
        tracing::debug!("closing the Zenoh session: {e}");
    }
    drop(inbox);
    result.map(|()| counts)
}

/// The channels `settings` imports as this process publishes them: from the configuration when
/// this bridge is one of its processes (so that they are exactly what the logger and health
/// monitor expect), else from the settings alone (`shmfusion bridge` on the command line).
fn imported_channels(
    config: &Config,
    process: &str,
    settings: &BridgeSettings,
) -> Vec<shmfusion_config::channels::PublishedChannel> {
    let configured = config
        .process(process)
        .is_some_and(|p| matches!(&p.role, Role::Bridge(b) if b == settings));
    if configured {
        return published_channels(config)
            .into_iter()
            .filter(|c| c.process == process && c.imported_from.is_some())
            .collect();
    }
    settings
        .imported
        .iter()
        .map(|i| shmfusion_config::channels::PublishedChannel {
            channel: i.channel,
            owner: i.owner.clone(),
            process: process.to_string(),
            rate_hz: i.rate_hz,
            imported_from: Some(i.remote_prefix.clone()),
        })
        .collect()
}
