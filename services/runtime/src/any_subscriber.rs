//! Subscribers of any payload type behind one interface, for the processes that treat every
//! channel alike: the logger (samples as JSON) and the health monitor (headers only). Both
//! drain on their own schedule, so these subscribers are polling ones ([`Subscriber::polling`]):
//! publishers send them no wake-ups.

use schemars::JsonSchema;
use serde::Serialize;
use shm_types::{
    Channel, ClimateSample, ControllerCommand, FusedState, GnssFix, Header, HealthReport,
    ImuSample, MagSample, Payload, RangeSample, TruthSample,
};

use crate::bus::{Bus, BusError};
use crate::clock::monotonic_ns;
use crate::screen::{screen, Fault, OrderCheck, Plausible};
use crate::subscriber::Subscriber;
use crate::topology::PublishedChannel;

/// A subscriber whose payload type is known only at run time.
pub trait AnySubscriber {
    fn published(&self) -> &PublishedChannel;
    /// Sequence numbers skipped so far.
    fn gaps(&self) -> u64;
    /// Drains the queue, handing each sample's header and its screening verdict
    /// ([`crate::screen`]) to `f`; `order` is the channel's order bookkeeping.
    fn drain_screened(
        &self,
        order: &mut OrderCheck,
        f: &mut dyn FnMut(&Header, Option<Fault>),
    ) -> Result<usize, BusError>;
    /// Drains the queue, handing each sample's header and its JSON encoding to `f`.
    fn drain_json(&self, f: &mut dyn FnMut(&Header, &[u8])) -> Result<usize, BusError>;
    /// The JSON Schema of the payload's JSON encoding.
    fn json_schema(&self) -> String;
    /// The schema's name: the payload's type name without the version.
    fn schema_name(&self) -> &'static str;
}

struct Typed<T: Payload> {
    published: PublishedChannel,
    subscriber: Subscriber<T>,
    schema_name: &'static str,
    buffer: std::cell::RefCell<Vec<u8>>,
}

impl<T: Payload + Plausible + Serialize + JsonSchema> AnySubscriber for Typed<T> {
    fn published(&self) -> &PublishedChannel {
        &self.published
    }
    fn gaps(&self) -> u64 {
        self.subscriber.gaps()
    }
    fn drain_screened(
        &self,
        order: &mut OrderCheck,
        f: &mut dyn FnMut(&Header, Option<Fault>),
    ) -> Result<usize, BusError> {
        // The clock is read per sample: one read for the whole drain would make samples
        // published during a long drain look as if they came from the future.
        self.subscriber
            .drain(|s| f(s.header(), screen(s, order, monotonic_ns())))
    }
    fn drain_json(&self, f: &mut dyn FnMut(&Header, &[u8])) -> Result<usize, BusError> {
        let mut buffer = self.buffer.borrow_mut();
        self.subscriber.drain(|s| {
            buffer.clear();
            // Serialising plain numbers and fixed names cannot fail; non-finite floats become
            // null in JSON, which the schema allows.
            if serde_json::to_writer(&mut *buffer, s).is_ok() {
                f(s.header(), &buffer);
            }
        })
    }
    fn json_schema(&self) -> String {
        let schema = schemars::generate::SchemaSettings::draft07()
            .into_generator()
            .into_root_schema_for::<T>();
        serde_json::to_string(&schema).unwrap_or_else(|_| "{}".to_string())
    }
    fn schema_name(&self) -> &'static str {
        self.schema_name
    }
}

fn typed<T: Payload + Plausible + Serialize + JsonSchema>(
    bus: &Bus,
    published: &PublishedChannel,
    schema_name: &'static str,
) -> Result<Box<dyn AnySubscriber>, BusError> {
    Ok(Box::new(Typed::<T> {
        subscriber: Subscriber::polling(bus, &published.owner)?,
        published: published.clone(),
        schema_name,
        buffer: Default::default(),
    }))
}

/// Subscribes to `published` with the payload type of its channel.
pub fn subscribe(
    bus: &Bus,
    published: &PublishedChannel,
) -> Result<Box<dyn AnySubscriber>, BusError> {
    match published.channel {
        Channel::Imu => typed::<ImuSample>(bus, published, "shmfusion.ImuSample"),
        Channel::Magnetometer => typed::<MagSample>(bus, published, "shmfusion.MagSample"),
        Channel::Climate => typed::<ClimateSample>(bus, published, "shmfusion.ClimateSample"),
        Channel::Ultrasonic => typed::<RangeSample>(bus, published, "shmfusion.RangeSample"),
        Channel::Gnss => typed::<GnssFix>(bus, published, "shmfusion.GnssFix"),
        Channel::Fused => typed::<FusedState>(bus, published, "shmfusion.FusedState"),
        Channel::Command => {
            typed::<ControllerCommand>(bus, published, "shmfusion.ControllerCommand")
        }
        Channel::Health => typed::<HealthReport>(bus, published, "shmfusion.HealthReport"),
        Channel::Truth => typed::<TruthSample>(bus, published, "shmfusion.TruthSample"),
    }
}
