//! A publisher that stamps every header and wakes subscribers up.

use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher as IoxPublisher;
use iceoryx2::prelude::*;
use shm_types::Payload;

use crate::bus::{source_id, Bus, BusError, ChannelServices, Delivery};
use crate::shutdown::Shutdown;

use iceoryx2::port::backpressure_strategy::BackpressureStrategy;
use iceoryx2::port::{BackpressureAction, BackpressureInfo};

type PublisherBuilder<'a, T> =
    iceoryx2::service::port_factory::publisher::PortFactoryPublisher<'a, ipc::Service, T, ()>;

/// How long a lossless publisher waits for a full subscriber before it gives up on it.
pub const STUCK_SUBSCRIBER: std::time::Duration = std::time::Duration::from_secs(5);

/// Sleep between two delivery attempts to a full subscriber.
const BACKPRESSURE_POLL: std::time::Duration = std::time::Duration::from_micros(200);
use crate::clock::monotonic_ns;
use crate::wait_mode;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
use iceoryx2::service::port_factory::PortFactory;

/// Publishes `T` on this process's own channel of `T`'s kind.
pub struct Publisher<T: Payload> {
    service: String,
    publisher: IoxPublisher<ipc::Service, T, ()>,
    /// Kept for [`Publisher::subscriber_count`].
    samples: PubSubFactory<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
    next_seq: u64,
    source_id: u32,
    /// Spin mode: subscribers poll, so no wake-up event is sent.
    spin: bool,
}

impl<T: Payload> Publisher<T> {
    /// The publisher of `T` owned by this process (`{prefix}/v{N}/{channel}/{this process}`).
    pub fn create(bus: &Bus) -> Result<Self, BusError> {
        Self::create_for(bus, bus.process())
    }

    /// A publisher on the channel of another process: fault injection publishes into a driver's
    /// service this way. Its samples carry this process's source id, so subscribers can tell.
    pub fn create_for(bus: &Bus, owner: &str) -> Result<Self, BusError> {
        let channel = bus.open_channel::<T>(owner)?;
        Self::finish(bus, channel, |builder| builder)
    }

    /// The publisher of this process's own channel on a lossless service: when a subscriber's
    /// queue is full, `publish` waits (sleeping, not spinning) until it has room. It gives up on
    /// that subscriber for the one sample, with a warning, after [`STUCK_SUBSCRIBER`] or once
    /// `shutdown` is requested, so a dead subscriber cannot hang the publisher. Fails with
    /// [`BusError::Overwriting`] when the service already exists as an overwriting one.
    pub fn create_lossless(bus: &Bus, shutdown: Shutdown) -> Result<Self, BusError> {
        let channel = bus.open_channel_with::<T>(bus.process(), Delivery::Lossless)?;
        Self::finish(bus, channel, move |builder| {
            builder
                .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
                .set_backpressure_handler(move |info: &BackpressureInfo| {
                    if shutdown.requested() || info.elapsed_time >= STUCK_SUBSCRIBER {
                        tracing::warn!(
                            waited_ms = info.elapsed_time.as_millis() as u64,
                            "a subscriber's queue stayed full: one sample not delivered to it"
                        );
                        return BackpressureAction::DiscardData;
                    }
                    std::thread::sleep(BACKPRESSURE_POLL);
                    BackpressureAction::Retry
                })
        })
    }

    /// Creates the port on `channel`, with `configure` applied to its builder.
    fn finish(
        bus: &Bus,
        channel: ChannelServices<T>,
        configure: impl FnOnce(PublisherBuilder<'_, T>) -> PublisherBuilder<'_, T>,
    ) -> Result<Self, BusError> {
        let publisher = configure(channel.samples.publisher_builder())
            .max_loaned_samples(2)
            .create()
            .map_err(|e| BusError::Port {
                service: channel.name.clone(),
                reason: format!("{e:?}"),
            })?;
        let notifier = bus.notifier(&channel)?;
        Ok(Self {
            service: channel.name,
            publisher,
            samples: channel.samples,
            notifier,
            next_seq: 0,
            source_id: source_id(bus.process()),
            spin: wait_mode::spinning(),
        })
    }

    pub fn service(&self) -> &str {
        &self.service
    }

    /// Subscribers currently connected to this channel (from any process).
    pub fn subscriber_count(&self) -> usize {
        self.samples.dynamic_config().number_of_subscribers()
    }

    /// Sequence number the next sample will carry.
    pub fn next_seq(&self) -> u64 {
        self.next_seq
    }

    /// Makes the next sample carry the sequence number of the previous one again: a duplicate,
    /// as a broken driver would send. For fault injection only.
    pub fn repeat_last_seq(&mut self) {
        self.next_seq = self.next_seq.saturating_sub(1);
    }

    /// Sends `payload` with its header as it is: for the bridge's import, which republishes
    /// another pipeline's samples with that pipeline's sequence numbers, times and source id.
    pub fn forward(&mut self, payload: T) -> Result<(), BusError> {
        let io_error = |what: &str, reason: String| BusError::Io {
            service: self.service.clone(),
            reason: format!("{what}: {reason}"),
        };
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| io_error("loan", format!("{e:?}")))?;
        sample
            .write_payload(payload)
            .send()
            .map_err(|e| io_error("send", format!("{e:?}")))?;
        if !self.spin {
            self.notifier
                .notify()
                .map_err(|e| io_error("notify", format!("{e:?}")))?;
        }
        Ok(())
    }

    /// Sends `payload`. Its `header.sample_ns` must already hold the acquisition time; the
    /// sequence number, source id and publish time are filled in here, the publish time as
    /// late as possible, just before the sample is handed over. Returns that publish time.
    pub fn publish(&mut self, payload: T) -> Result<u64, BusError> {
        let io_error = |what: &str, reason: String| BusError::Io {
            service: self.service.clone(),
            reason: format!("{what}: {reason}"),
        };
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| io_error("loan", format!("{e:?}")))?;
        let mut sample = sample.write_payload(payload);
        let publish_ns = monotonic_ns();
        {
            let header = sample.payload_mut().header_mut();
            header.seq = self.next_seq;
            header.source_id = self.source_id;
            header.publish_ns = publish_ns;
        }
        sample
            .send()
            .map_err(|e| io_error("send", format!("{e:?}")))?;
        self.next_seq += 1;
        if !self.spin {
            self.notifier
                .notify()
                .map_err(|e| io_error("notify", format!("{e:?}")))?;
        }
        Ok(publish_ns)
    }
}
