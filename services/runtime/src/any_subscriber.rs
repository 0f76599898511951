//! Subscribers of any payload type behind one interface, for the processes that treat every
//! channel alike: the logger and the live view (whole samples) and the health monitor (headers
//! only). They drain on their own schedule, so these subscribers are polling ones
//! ([`Subscriber::polling`]): publishers send them no wake-ups.

use shm_types::{
    Channel, ClimateSample, ControllerCommand, FusedState, GnssFix, Header, HealthReport,
    ImuSample, LogLine, MagSample, Payload, RangeSample, TruthSample,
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
    /// Drains the queue, handing a copy of each sample to `f`.
    fn drain_samples(&self, f: &mut dyn FnMut(AnySample)) -> Result<usize, BusError>;
}

/// A copy of one sample of any channel (payloads are plain data: copying one out of shared
/// memory lets another thread take it). The two large payloads are boxed, so that a queue of
/// samples costs what its samples do, not what the largest payload would.
#[derive(Debug, Clone)]
pub enum AnySample {
    Imu(ImuSample),
    Magnetometer(MagSample),
    Climate(ClimateSample),
    Ultrasonic(RangeSample),
    Gnss(GnssFix),
    Fused(FusedState),
    Command(ControllerCommand),
    Health(Box<HealthReport>),
    Truth(TruthSample),
    Log(Box<LogLine>),
}

impl AnySample {
    pub fn header(&self) -> &Header {
        match self {
            AnySample::Imu(s) => s.header(),
            AnySample::Magnetometer(s) => s.header(),
            AnySample::Climate(s) => s.header(),
            AnySample::Ultrasonic(s) => s.header(),
            AnySample::Gnss(s) => s.header(),
            AnySample::Fused(s) => s.header(),
            AnySample::Command(s) => s.header(),
            AnySample::Health(s) => s.header(),
            AnySample::Truth(s) => s.header(),
            AnySample::Log(s) => s.header(),
        }
    }
}

/// A payload that can be wrapped as an [`AnySample`].
pub trait IntoAny: Payload {
    fn into_any(self) -> AnySample;
}

macro_rules! into_any {
    ($($ty:ty => $variant:ident $(boxed $boxed:tt)?),* $(,)?) => {
        $(impl IntoAny for $ty {
            fn into_any(self) -> AnySample {
                AnySample::$variant(into_any!(@wrap self $($boxed)?))
            }
        })*
    };
    (@wrap $value:ident) => { $value };
    (@wrap $value:ident yes) => { Box::new($value) };
}

into_any! {
    ImuSample => Imu,
    MagSample => Magnetometer,
    ClimateSample => Climate,
    RangeSample => Ultrasonic,
    GnssFix => Gnss,
    FusedState => Fused,
    ControllerCommand => Command,
    HealthReport => Health boxed yes,
    TruthSample => Truth,
    LogLine => Log boxed yes,
}

struct Typed<T: Payload> {
    published: PublishedChannel,
    subscriber: Subscriber<T>,
}

impl<T: Payload + Plausible + IntoAny> AnySubscriber for Typed<T> {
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
    fn drain_samples(&self, f: &mut dyn FnMut(AnySample)) -> Result<usize, BusError> {
        self.subscriber.drain(|s| f((*s).into_any()))
    }
}

fn typed<T: Payload + Plausible + IntoAny>(
    bus: &Bus,
    published: &PublishedChannel,
) -> Result<Box<dyn AnySubscriber>, BusError> {
    Ok(Box::new(Typed::<T> {
        subscriber: Subscriber::polling(bus, &published.owner)?,
        published: published.clone(),
    }))
}

/// Subscribes to `published` with the payload type of its channel.
pub fn subscribe(
    bus: &Bus,
    published: &PublishedChannel,
) -> Result<Box<dyn AnySubscriber>, BusError> {
    match published.channel {
        Channel::Imu => typed::<ImuSample>(bus, published),
        Channel::Magnetometer => typed::<MagSample>(bus, published),
        Channel::Climate => typed::<ClimateSample>(bus, published),
        Channel::Ultrasonic => typed::<RangeSample>(bus, published),
        Channel::Gnss => typed::<GnssFix>(bus, published),
        Channel::Fused => typed::<FusedState>(bus, published),
        Channel::Command => typed::<ControllerCommand>(bus, published),
        Channel::Health => typed::<HealthReport>(bus, published),
        Channel::Truth => typed::<TruthSample>(bus, published),
        Channel::Log => typed::<LogLine>(bus, published),
    }
}
