//! One publisher for whatever sensor kind a driver process is, fed with [`SensorSample`]s.
//!
//! Replay and serial sources produce samples of several kinds (an x-io row is an IMU and a
//! magnetometer sample); each driver process publishes only its own kind and passes over the rest.

use shm_types::{with_sensor_type, SensorKind, SensorPayload, SensorSample};
use shmfusion_runtime::{Bus, BusError, Publisher, Shutdown};

pub struct SensorPublisher {
    publisher: Box<dyn Publishes>,
}

/// A publisher of one payload type, behind the interface every kind shares.
trait Publishes {
    fn kind(&self) -> SensorKind;
    /// Publishes `sample` if it is of this publisher's payload type; returns whether it was.
    fn publish_sample(&mut self, sample: &SensorSample) -> Result<bool, BusError>;
    fn service(&self) -> &str;
    fn subscriber_count(&self) -> usize;
    fn next_seq(&self) -> u64;
}

impl<T: SensorPayload> Publishes for Publisher<T> {
    fn kind(&self) -> SensorKind {
        T::KIND
    }
    fn publish_sample(&mut self, sample: &SensorSample) -> Result<bool, BusError> {
        let Some(payload) = T::from_sample(sample) else {
            return Ok(false);
        };
        self.publish(*payload)?;
        Ok(true)
    }
    fn service(&self) -> &str {
        Publisher::service(self)
    }
    fn subscriber_count(&self) -> usize {
        Publisher::subscriber_count(self)
    }
    fn next_seq(&self) -> u64 {
        Publisher::next_seq(self)
    }
}

impl SensorPublisher {
    /// The publisher of this process's own channel of `kind`; with `lossless`, on a service
    /// that keeps every sample (see [`Publisher::create_lossless`]).
    pub fn create(
        bus: &Bus,
        kind: SensorKind,
        lossless: Option<&Shutdown>,
    ) -> Result<Self, BusError> {
        fn make<T: SensorPayload>(
            bus: &Bus,
            lossless: Option<&Shutdown>,
        ) -> Result<Box<dyn Publishes>, BusError> {
            Ok(Box::new(match lossless {
                Some(shutdown) => Publisher::<T>::create_lossless(bus, shutdown.clone())?,
                None => Publisher::<T>::create(bus)?,
            }))
        }
        let publisher = with_sensor_type!(kind, T => make::<T>(bus, lossless)?);
        Ok(SensorPublisher { publisher })
    }

    /// Whether `sample` is of this publisher's kind.
    pub fn accepts(&self, sample: &SensorSample) -> bool {
        sample.kind() == self.publisher.kind()
    }

    /// Publishes `sample` as it is (its `sample_ns` must be set) if it is of this kind; returns
    /// whether it was.
    pub fn publish(&mut self, sample: SensorSample) -> Result<bool, BusError> {
        self.publisher.publish_sample(&sample)
    }

    pub fn service(&self) -> &str {
        self.publisher.service()
    }

    pub fn subscribers(&self) -> usize {
        self.publisher.subscriber_count()
    }

    /// Samples published so far.
    pub fn published(&self) -> u64 {
        self.publisher.next_seq()
    }
}
