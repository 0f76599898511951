//! Import: Zenoh samples of another pipeline's channels, republished on this pipeline's bus.
//!
//! Zenoh hands each sample to a callback on one of its own threads; the callback only queues
//! it (bounded: what does not fit is dropped and counted). A thread of the bridge with its own
//! iceoryx2 node takes them off the queue, checks the encoding against the channel's payload
//! type and layout version, decodes, and republishes with the header as it came (the remote
//! publisher's sequence numbers and times). Anything else is refused and counted: nothing of
//! it reaches the bus.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use shmfusion_config::channels::PublishedChannel;
use shmfusion_config::BridgeSettings;
use shmfusion_runtime::any_publisher::{self, AnyForwarder, ForwardError};
use shmfusion_runtime::Bus;
use zenoh::Wait;

use crate::stats::Stats;
use crate::wire::{self, Refusal};

/// One sample as Zenoh delivered it.
struct Arrived {
    key: String,
    encoding: String,
    bytes: Vec<u8>,
}

/// The running import: Zenoh subscribers (kept declared) and the republishing thread.
pub struct Import {
    _subscribers: Vec<zenoh::pubsub::Subscriber<()>>,
    thread: Option<JoinHandle<anyhow::Result<()>>>,
    stop: Arc<AtomicBool>,
}

impl Import {
    /// Opens the local services of every imported channel (in a thread with its own node
    /// named `process`), then subscribes to the import patterns on Zenoh.
    pub fn start(
        prefix: &str,
        process: &str,
        channels: Vec<PublishedChannel>,
        session: &zenoh::Session,
        settings: &BridgeSettings,
        stats: Arc<Stats>,
    ) -> anyhow::Result<Self> {
        let (queue, rx) = sync_channel::<Arrived>(settings.queue_samples);
        let stop = Arc::new(AtomicBool::new(false));
        let (opened, opened_rx) = sync_channel(1);
        let thread = {
            let (prefix, process, stop, stats) = (
                prefix.to_string(),
                process.to_string(),
                Arc::clone(&stop),
                Arc::clone(&stats),
            );
            std::thread::Builder::new()
                .name("import".to_string())
                .spawn(move || republish(&prefix, &process, &channels, rx, opened, &stop, &stats))?
        };
        // The services exist before anything arrives, so the first sample is not lost.
        match opened_rx.recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(e),
            Err(_) => {
                return Err(match thread.join() {
                    Ok(Err(e)) => e,
                    _ => anyhow::anyhow!("the import thread stopped"),
                })
            }
        }
        let mut subscribers = Vec::new();
        for pattern in &settings.import {
            let (remote, rest) = pattern.split_once('/').unwrap_or((pattern, "**"));
            let key = wire::key(remote, rest);
            let queue = queue.clone();
            let stats = Arc::clone(&stats);
            let subscriber = session
                .declare_subscriber(key.clone())
                .callback(move |sample| {
                    let arrived = Arrived {
                        key: sample.key_expr().as_str().to_string(),
                        encoding: sample.encoding().to_string(),
                        bytes: sample.payload().to_bytes().into_owned(),
                    };
                    if let Err(TrySendError::Full(_)) = queue.try_send(arrived) {
                        stats.import_dropped.fetch_add(1, Ordering::Relaxed);
                    }
                })
                .wait()
                .map_err(|e| anyhow::anyhow!("cannot subscribe to Zenoh key {key}: {e}"))?;
            tracing::info!(key, "importing");
            subscribers.push(subscriber);
        }
        Ok(Self {
            _subscribers: subscribers,
            thread: Some(thread),
            stop,
        })
    }

    /// The import thread's error, once it has stopped with one.
    pub fn check(&mut self) -> anyhow::Result<()> {
        if self.thread.as_ref().is_some_and(|t| t.is_finished()) {
            return self.join();
        }
        Ok(())
    }

    /// Stops the import thread and waits for it.
    pub fn stop(mut self) -> anyhow::Result<()> {
        self.stop.store(true, Ordering::Relaxed);
        self.join()
    }

    fn join(&mut self) -> anyhow::Result<()> {
        match self.thread.take().map(|t| t.join()) {
            Some(Ok(result)) => result,
            Some(Err(_)) => anyhow::bail!("the import thread panicked"),
            None => Ok(()),
        }
    }
}

/// The import thread's body.
/// The local republisher of each imported key.
type Forwarders = HashMap<String, Box<dyn AnyForwarder>>;

fn republish(
    prefix: &str,
    process: &str,
    channels: &[PublishedChannel],
    rx: Receiver<Arrived>,
    opened: std::sync::mpsc::SyncSender<anyhow::Result<()>>,
    stop: &AtomicBool,
    stats: &Stats,
) -> anyhow::Result<()> {
    let open = || -> anyhow::Result<(Bus, Forwarders)> {
        let bus = Bus::open(prefix, process)?;
        let mut forwarders = HashMap::new();
        for c in channels {
            let remote = c.imported_from.as_deref().unwrap_or_default();
            forwarders.insert(
                wire::key(remote, &c.path()),
                any_publisher::forwarder(&bus, c)?,
            );
        }
        Ok((bus, forwarders))
    };
    let (bus, mut forwarders) = match open() {
        Ok(opened_ok) => {
            let _ = opened.send(Ok(()));
            opened_ok
        }
        Err(e) => {
            let _ = opened.send(Err(e));
            return Ok(());
        }
    };
    let mut first_of = HashMap::new();
    let mut result = Ok(());
    while !stop.load(Ordering::Relaxed) {
        let arrived = match rx.recv_timeout(Duration::from_millis(50)) {
            Ok(a) => a,
            Err(RecvTimeoutError::Timeout) => continue,
            Err(RecvTimeoutError::Disconnected) => break,
        };
        let refusal = match forwarders.get_mut(&arrived.key) {
            None => Some((Refusal::Key, "no channel this bridge imports".to_string())),
            Some(f) => match wire::check_encoding(&arrived.encoding, f.type_name()) {
                Err(refused) => Some(refused),
                Ok(form) => match f.forward(form, &arrived.bytes) {
                    Ok(_) => {
                        stats.imported.fetch_add(1, Ordering::Relaxed);
                        None
                    }
                    Err(ForwardError::Decode { type_name, reason }) => {
                        Some((Refusal::Decode, format!("not a {type_name}: {reason}")))
                    }
                    Err(ForwardError::Bus(e)) => {
                        result = Err(e.into());
                        break;
                    }
                },
            },
        };
        if let Some((why, reason)) = refusal {
            stats.refuse(why);
            // The first of each kind in full; the rest are counted (and logged as counts).
            if first_of.insert(why, ()).is_none() {
                tracing::warn!(key = %arrived.key, encoding = %arrived.encoding, bytes = arrived.bytes.len(), "refused: {reason}");
            }
        }
    }
    drop(forwarders);
    bus.close();
    result
}
