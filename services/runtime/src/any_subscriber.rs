//! Subscribers of any payload type behind one interface, for the processes that treat every
//! channel alike: the logger and the live view (whole samples), the health monitor (headers
//! only), `shmfusion echo` and the bridge (samples as JSON or bincode). All but the bridge drain
//! on their own schedule, so theirs are polling subscribers ([`Subscriber::polling`]):
//! publishers send them no wake-ups. The bridge forwards each sample as it comes
//! ([`subscribe_woken`]).

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::ipc;
use serde::Serialize;
use shm_types::{AnySample, Header, Payload};

use crate::bus::{Bus, BusError};
use crate::clock::monotonic_ns;
use crate::screen::{screen, Fault, OrderCheck, Plausible};
use crate::subscriber::Subscriber;
use shm_types::PublishedChannel;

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
    /// Drains the queue, handing each sample's header and its bincode encoding
    /// ([`crate::wire::BINCODE`]) to `f`.
    fn drain_bincode(&self, f: &mut dyn FnMut(&Header, &[u8])) -> Result<usize, BusError>;
    /// The wake-up listener of a [`subscribe_woken`] subscriber, for an [`crate::Inbox`].
    fn listener(&self) -> Option<&Listener<ipc::Service>>;
    /// The payload's iceoryx2 type name, which carries the layout version
    /// (`shmfusion/v3/FusedState`).
    fn type_name(&self) -> &'static str;
    /// Drains the queue, handing a copy of each sample to `f`.
    fn drain_samples(&self, f: &mut dyn FnMut(AnySample)) -> Result<usize, BusError>;
}

struct Typed<T: Payload> {
    published: PublishedChannel,
    subscriber: Subscriber<T>,
    buffer: std::cell::RefCell<Vec<u8>>,
}

impl<T: Payload + Plausible + Serialize> AnySubscriber for Typed<T> {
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
        // published during a long drain look as if they came from the future. An imported
        // sample's times are another host's clock: it cannot come from after its own publish
        // time, which is the check left for it.
        let imported = self.published.imported_from.is_some();
        self.subscriber.drain(|s| {
            let now = if imported {
                s.header().publish_ns
            } else {
                monotonic_ns()
            };
            f(s.header(), screen(s, order, now))
        })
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
    fn drain_bincode(&self, f: &mut dyn FnMut(&Header, &[u8])) -> Result<usize, BusError> {
        let mut buffer = self.buffer.borrow_mut();
        self.subscriber.drain(|s| {
            buffer.clear();
            if crate::wire::encode_bincode(s, &mut buffer).is_ok() {
                f(s.header(), &buffer);
            }
        })
    }
    fn listener(&self) -> Option<&Listener<ipc::Service>> {
        self.subscriber.listener()
    }
    fn type_name(&self) -> &'static str {
        // SAFETY: type_name only returns the name given by the derive attribute.
        unsafe { <T as iceoryx2::prelude::ZeroCopySend>::type_name() }
    }
    fn drain_samples(&self, f: &mut dyn FnMut(AnySample)) -> Result<usize, BusError> {
        self.subscriber.drain(|s| f((*s).into_any()))
    }
}

fn typed<T: Payload + Plausible + Serialize>(
    bus: &Bus,
    published: &PublishedChannel,
    woken: bool,
) -> Result<Box<dyn AnySubscriber>, BusError> {
    let subscriber = if woken {
        Subscriber::create(bus, &published.owner)?
    } else {
        Subscriber::polling(bus, &published.owner)?
    };
    Ok(Box::new(Typed::<T> {
        subscriber,
        published: published.clone(),
        buffer: Default::default(),
    }))
}

/// Subscribes to `published` with the payload type of its channel, as a polling subscriber.
pub fn subscribe(
    bus: &Bus,
    published: &PublishedChannel,
) -> Result<Box<dyn AnySubscriber>, BusError> {
    open(bus, published, false)
}

/// [`subscribe`] with a wake-up listener ([`AnySubscriber::listener`]), for a reader that
/// forwards every sample as soon as it comes.
pub fn subscribe_woken(
    bus: &Bus,
    published: &PublishedChannel,
) -> Result<Box<dyn AnySubscriber>, BusError> {
    open(bus, published, true)
}

fn open(
    bus: &Bus,
    published: &PublishedChannel,
    woken: bool,
) -> Result<Box<dyn AnySubscriber>, BusError> {
    shm_types::with_channel_type!(published.channel, T => typed::<T>(bus, published, woken))
}
