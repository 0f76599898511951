//! Publishers of any payload type behind one interface, for the bridge's import: bytes from the
//! network in, the decoded sample republished on the local service with its header as it came
//! (sequence number, sample and publish times, source id), so that every local reader sees the
//! remote publisher's own sequence and times.

use serde::de::DeserializeOwned;
use shm_types::{Header, Payload};

use crate::bus::{Bus, BusError};
use crate::publisher::Publisher;
use shm_types::PublishedChannel;

/// Why bytes were not republished.
#[derive(Debug, thiserror::Error)]
pub enum ForwardError {
    /// They are not one payload of the channel's type.
    #[error("not a {type_name}: {reason}")]
    Decode {
        type_name: &'static str,
        reason: String,
    },
    #[error("{0}")]
    Bus(#[from] BusError),
}

/// How the bytes are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    Bincode,
    Json,
}

/// A republisher whose payload type is known only at run time.
pub trait AnyForwarder {
    fn published(&self) -> &PublishedChannel;
    /// The payload's iceoryx2 type name (`shmfusion/v3/FusedState`).
    fn type_name(&self) -> &'static str;
    /// Decodes `bytes` as one payload and publishes it with its header untouched; returns
    /// that header.
    fn forward(&mut self, form: Form, bytes: &[u8]) -> Result<Header, ForwardError>;
}

struct Typed<T: Payload> {
    published: PublishedChannel,
    publisher: Publisher<T>,
}

impl<T: Payload + DeserializeOwned> AnyForwarder for Typed<T> {
    fn published(&self) -> &PublishedChannel {
        &self.published
    }
    fn type_name(&self) -> &'static str {
        // SAFETY: type_name only returns the name given by the derive attribute.
        unsafe { <T as iceoryx2::prelude::ZeroCopySend>::type_name() }
    }
    fn forward(&mut self, form: Form, bytes: &[u8]) -> Result<Header, ForwardError> {
        let decoded = match form {
            Form::Bincode => crate::wire::decode_bincode::<T>(bytes),
            Form::Json => crate::wire::decode_json::<T>(bytes),
        };
        let payload = decoded.map_err(|reason| ForwardError::Decode {
            type_name: self.type_name(),
            reason,
        })?;
        self.publisher.forward(payload)?;
        Ok(*payload.header())
    }
}

fn typed<T: Payload + DeserializeOwned>(
    bus: &Bus,
    published: &PublishedChannel,
) -> Result<Box<dyn AnyForwarder>, BusError> {
    Ok(Box::new(Typed::<T> {
        publisher: Publisher::create_for(bus, &published.owner)?,
        published: published.clone(),
    }))
}

/// A republisher on the local service of `published` (`{prefix}/v{N}/{channel}/{owner}`).
pub fn forwarder(
    bus: &Bus,
    published: &PublishedChannel,
) -> Result<Box<dyn AnyForwarder>, BusError> {
    shm_types::with_channel_type!(published.channel, T => typed::<T>(bus, published))
}
