//! Export: the local channels the patterns name, each sample onto its Zenoh key.
//!
//! The pipeline side only drains its iceoryx2 queues and hands the encoded samples to a bounded
//! queue; a thread of its own puts them on Zenoh. A slow or dead network fills that queue, and
//! what does not fit is dropped and counted: the bridge never holds up a publisher of the
//! pipeline (iceoryx2 overwrites the oldest sample of a full subscriber queue; those losses show
//! as the bridge's sequence gaps).

use std::sync::atomic::Ordering;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::Arc;

use shmfusion_config::{BridgeSettings, Config, WireEncoding};
use shmfusion_runtime::any_subscriber::{self, AnySubscriber};
use shmfusion_runtime::Bus;
use zenoh::qos::CongestionControl;
use zenoh::Wait;

use crate::stats::Stats;
use crate::wire;

/// The export side: one subscriber per exported channel, and the queue to the sender thread.
pub struct Export {
    pub subscribers: Vec<Box<dyn AnySubscriber>>,
    queue: SyncSender<(usize, Vec<u8>)>,
    encoding: WireEncoding,
    stats: Arc<Stats>,
}

impl Export {
    /// Subscribes to every exported channel and starts the sender thread.
    pub fn start(
        bus: &Bus,
        session: &zenoh::Session,
        config: &Config,
        settings: &BridgeSettings,
        stats: Arc<Stats>,
    ) -> anyhow::Result<Self> {
        let channels = settings.exported(config);
        let mut subscribers = Vec::with_capacity(channels.len());
        let mut publishers = Vec::with_capacity(channels.len());
        for c in &channels {
            let subscriber = any_subscriber::subscribe_woken(bus, c)?;
            let key = wire::key(bus.prefix(), &c.path());
            let encoding = wire::encoding(settings.encoding, subscriber.type_name());
            // Reliable and not batched (express): a sample goes out as soon as it is put.
            // Block, not drop, at Zenoh's own queue: the bounded queue in front of this thread
            // is where samples are dropped, so every drop is counted.
            let publisher = session
                .declare_publisher(key.clone())
                .encoding(encoding.as_str())
                .congestion_control(CongestionControl::Block)
                .express(true)
                .wait()
                .map_err(|e| anyhow::anyhow!("cannot publish on Zenoh key {key}: {e}"))?;
            tracing::info!(key, encoding, "exporting");
            publishers.push(publisher);
            subscribers.push(subscriber);
        }
        let (queue, rx) = sync_channel(settings.queue_samples);
        let sender_stats = Arc::clone(&stats);
        std::thread::Builder::new()
            .name("zenoh-export".to_string())
            .spawn(move || send(rx, publishers, &sender_stats))?;
        Ok(Self {
            subscribers,
            queue,
            encoding: settings.encoding,
            stats,
        })
    }

    /// Drains every exported channel into the queue.
    pub fn drain(&self) -> anyhow::Result<()> {
        for (index, s) in self.subscribers.iter().enumerate() {
            let mut closed = false;
            let mut f = |_: &shm_types::Header, bytes: &[u8]| match self
                .queue
                .try_send((index, bytes.to_vec()))
            {
                Ok(()) => {}
                Err(TrySendError::Full(_)) => {
                    self.stats.export_dropped.fetch_add(1, Ordering::Relaxed);
                }
                Err(TrySendError::Disconnected(_)) => closed = true,
            };
            match self.encoding {
                WireEncoding::Bincode => s.drain_bincode(&mut f)?,
                WireEncoding::Json => s.drain_json(&mut f)?,
            };
            if closed {
                anyhow::bail!("the Zenoh export thread stopped");
            }
        }
        Ok(())
    }

    /// Samples the exporter's own iceoryx2 queues lost (sequence gaps).
    pub fn gaps(&self) -> u64 {
        self.subscribers.iter().map(|s| s.gaps()).sum()
    }
}

/// The sender thread: puts every queued sample on its key until the queue is closed.
fn send(
    rx: Receiver<(usize, Vec<u8>)>,
    publishers: Vec<zenoh::pubsub::Publisher<'static>>,
    stats: &Stats,
) {
    let mut warned = false;
    for (index, bytes) in rx {
        match publishers[index].put(bytes).wait() {
            Ok(()) => {
                stats.exported.fetch_add(1, Ordering::Relaxed);
            }
            Err(e) if !warned => {
                warned = true;
                tracing::warn!(key = %publishers[index].key_expr(), "cannot put a sample on Zenoh: {e}");
            }
            Err(_) => {}
        }
    }
}
